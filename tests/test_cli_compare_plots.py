"""``vs-gym compare``'s figures: the 3D path plot's legend leaves the tick labels readable, and the image-plane plot
names the colour of every key point."""

from __future__ import annotations

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import to_rgba  # noqa: E402

from agents.bench.compare import camera_paths_figure, image_trajectories_figure  # noqa: E402


def _results(n_policies: int = 3, k: int = 4, steps: int = 6) -> list[dict]:
    rng = np.random.default_rng(0)
    out = []
    for i in range(n_policies):
        cam = np.linspace([0.02 * i, -0.1, -0.35], [0.0, 0.0, -0.3], steps + 1)
        kp = np.linspace(rng.uniform(100, 500, (k, 2)), rng.uniform(100, 400, (k, 2)), steps + 1)
        out.append({"policy": f"p{i}", "episodes": [{"outcome": "success", "steps": steps}],
                    "trajectories": [{"camera": cam, "goal_camera": np.array([0.0, 0.0, -0.3]), "keypoints_px": kp,
                                      "goal_keypoints_px": kp[-1]}]})
    return out


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


@pytest.mark.parametrize("n", [1, 3, 6])
def test_camera_path_legend_covers_no_tick_label(n) -> None:
    fig = camera_paths_figure(_results(n), 0, "suite")
    try:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        (legend,) = fig.legends
        box = legend.get_window_extent(renderer)
        ax = fig.axes[0]
        labels = [t for axis in (ax.xaxis, ax.yaxis, ax.zaxis) for t in axis.get_ticklabels() if t.get_text()]
        labels += [axis.label for axis in (ax.xaxis, ax.yaxis, ax.zaxis)]
        assert labels
        hidden = [t.get_text() for t in labels if _overlap(box, t.get_window_extent(renderer))]
        assert not hidden, f"the legend covers {hidden}"
        assert box.y0 >= 0 and box.x0 >= 0 and box.x1 <= fig.bbox.x1, "the legend lies inside the figure"
    finally:
        plt.close(fig)


def test_image_plot_names_every_key_point_colour() -> None:
    res = _results(2, k=4)
    fig = image_trajectories_figure(res, 0, 640, 480, "suite")
    try:
        (legend,) = fig.legends
        entries = {t.get_text(): h for t, h in zip(legend.get_texts(), legend.legend_handles)}
        names = [f"key point {j}" for j in range(1, 5)]
        assert all(name in entries for name in names)
        colours = [to_rgba(entries[name].get_color()) for name in names]
        assert len(set(colours)) == 4, "one colour per key point"
        for ax in fig.axes:
            paths = [ln for ln in ax.get_lines() if ln.get_linestyle() == "-" and len(ln.get_xdata()) == 7]
            assert [to_rgba(ln.get_color()) for ln in paths] == colours, "the same colour in every panel"
    finally:
        plt.close(fig)
