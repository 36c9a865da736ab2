"""``vs-gym compare``: the leaderboard of several policies on one suite (Markdown table, JSON, CSV, plots)."""

from __future__ import annotations

# Lazy (inside the functions that need them; python3 -X importtime on top of `import agents.cli`): matplotlib.pyplot
# (~0.5 s), only when plotting. Every vs-gym command imports this module at start-up.
import contextlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from agents.atomic import atomic_write
from agents.bench.backends import Cell, TasksFailed, evaluate_cells
from agents.bench.episodes import display_name, evaluate_policy, make_policy, policy_label
from agents.bench.results import check_no_results, jsonable, prepare_out, result_lock, result_paths, write_result
from agents.bench.suites import Suite, make_suite_env
from agents.policyspec import PolicySpec

#: the label of the leaderboard's own files (``leaderboard.md``, ``leaderboard.json``): no policy may take it
BOARD_LABEL = "leaderboard"

#: (column header, summary key, decimals)
COLUMNS = (
    ("success %", "success_pct", 1),
    ("precise success %", "precise_success_pct", 1),
    ("success % (first 20)", "success_first20_pct", 1),
    ("precise % (first 20)", "precise_success_first20_pct", 1),
    ("FOV-loss %", "fov_pct", 1),
    ("occlusion %", "occlusion_pct", 1),
    ("self-occlusion %", "self_occlusion_pct", 1),
    ("collision %", "collision_pct", 1),
    ("median time to success s", "median_time_to_success_s", 2),
    ("median final pose error mm", "median_final_pose_error_mm", 2),
    ("median final pose error deg", "median_final_pose_error_deg", 3),
    ("final error px", "median_final_error_px", 2),
    ("path ratio", "median_path_ratio_success", 3),
    ("planning ms", "planning_time_ms", 3),
    ("step time ms (median)", "median_step_time_ms", 3),
)
#: the summary keys whose values depend on the machine (measured compute time), not on the suite and policy
TIMING_KEYS = ("mean_step_time_ms", "planning_time_ms", "median_step_time_ms")
#: a colour no policy line takes (the policies cycle through matplotlib's tab10)
TARGET_COLOR = "black"


def _fmt(v: Any, d: int) -> str:
    return "-" if v is None else f"{float(v):.{d}f}"


COLUMN_NOTE = ("Rates over all episodes (the first-20 columns: over the suite's first 20 starts); time to success "
               "(steps x dt, the success hold included) and path ratio (camera path / straight line) are medians "
               "over successes; final errors (pose: camera-centre distance and rotation angle to the goal pose; "
               "features: px) are medians over all episodes; planning: the median over episodes of the policy's own "
               "planning time where it reports one (the visibility planner's, which on CirclePoint plans after its "
               "probing steps), else of its compute time at the first step (where planned IBVS plans); step time: "
               "the median policy compute time over every step after the first.")


def table_rows(results: list[dict[str, Any]], first: str = "policy") -> list[str]:
    """Header, separator and one row per result of the :data:`COLUMNS` table."""
    lines = [f"| {first} | " + " | ".join(c[0] for c in COLUMNS) + " |", "|---|" + "---:|" * len(COLUMNS)]
    for r in results:
        s = r["summary"]
        lines.append(f"| {display_name(r)} | " + " | ".join(_fmt(s.get(k), d) for _, k, d in COLUMNS) + " |")
    return lines


def leaderboard_markdown(suite: Suite, results: list[dict[str, Any]]) -> str:
    """The Markdown table; every number is the JSON summary's, rounded to the column's decimals."""
    lines = [
        f"# Leaderboard: {suite.name}",
        "",
        f"{suite.env_id} {suite.env_kwargs}, {suite.episodes} episodes, seed {suite.seed}"
        + (f", starts {Path(suite.starts).name}" if suite.starts else "") + ". " + COLUMN_NOTE,
        "",
        *table_rows(results),
    ]
    return "\n".join(lines) + "\n"


def parse_markdown_table(text: str) -> dict[str, dict[str, float | None]]:
    """Inverse of :func:`leaderboard_markdown` for the numbers: policy -> summary key -> value."""
    rows = [ln for ln in text.splitlines() if ln.startswith("| ") and not ln.startswith("| policy")]
    out: dict[str, dict[str, float | None]] = {}
    for ln in rows:
        cells = [c.strip() for c in ln.strip().strip("|").split("|")]
        out[cells[0]] = {k: (None if c == "-" else float(c)) for (_, k, _), c in zip(COLUMNS, cells[1:])}
    return out


# ---------------------------------------------------------------------------------------------- plots
def plot_success(results: list[dict[str, Any]], path: Path, title: str = "") -> None:
    """Stacked outcome bars (success, FOV loss, occlusion, self-occlusion, collision, timeout) per policy."""
    import matplotlib.pyplot as plt

    keys = [("success_pct", "success", "tab:green"), ("fov_pct", "FOV loss", "tab:red"),
            ("occlusion_pct", "occlusion", "tab:purple"), ("self_occlusion_pct", "self-occlusion", "tab:brown"),
            ("collision_pct", "collision", "black"), ("timeout_pct", "timeout", "tab:gray")]
    names = [r["policy"] for r in results]
    fig, ax = plt.subplots(figsize=(1.2 * len(names) + 3, 4))
    bottom = np.zeros(len(names))
    for k, label, color in keys:
        vals = np.array([r["summary"][k] for r in results])
        ax.bar(names, vals, bottom=bottom, label=label, color=color)
        bottom += vals
    for i, r in enumerate(results):
        ax.text(i, r["summary"]["success_pct"] / 2, f"{r['summary']['success_pct']:.0f}%", ha="center", color="white")
    ax.set_ylabel("episodes (%)")
    ax.set_ylim(0, 100)
    ax.set_title(f"{title}: outcomes" if title else "Outcomes")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def image_trajectories_figure(results: list[dict[str, Any]], episode: int, width: int, height: int,
                              title: str = "") -> Any:
    """The figure of :func:`plot_image_trajectories`: one panel per policy, each key point in its own colour (the
    same in every panel, named in the legend: ``key point 1`` ...)."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    n = len(results)
    fig, axes = plt.subplots(1, n, figsize=(3.6 * n, 3.8), squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key().get("color") or ["C0"]
    n_kp = 0
    for ax, r in zip(axes[0], results):
        tr = r["trajectories"][episode]
        kp = tr["keypoints_px"]
        n_kp = max(n_kp, kp.shape[1])
        for j in range(kp.shape[1]):
            c = colors[j % len(colors)]
            ax.plot(kp[:, j, 0], kp[:, j, 1], lw=1, color=c)
            ax.plot(kp[0, j, 0], kp[0, j, 1], "o", color=c, ms=4)
            ax.plot(kp[-1, j, 0], kp[-1, j, 1], "x", color=c, ms=5)
        g = tr["goal_keypoints_px"]
        ax.plot(g[:, 0], g[:, 1], "k*", ms=6)
        ax.plot([0, width, width, 0, 0], [0, 0, height, height, 0], "k-", lw=0.8)
        ax.set_xlim(-0.1 * width, 1.1 * width)
        ax.set_ylim(1.1 * height, -0.1 * height)  # image y points down
        ax.set_aspect("equal")
        ax.set_xlabel("u (px)")
        ax.set_ylabel("v (px)")
        e = r["episodes"][episode]
        ax.set_title(f"{r['policy']}: {e['outcome']} ({e['steps']} steps)", fontsize=9)
    handles = [Line2D([], [], color=colors[j % len(colors)], lw=1.5, label=f"key point {j + 1}") for j in range(n_kp)]
    handles += [Line2D([], [], color="gray", marker="o", ls="", label="start"),
                Line2D([], [], color="gray", marker="x", ls="", label="end"),
                Line2D([], [], color="k", marker="*", ls="", label="goal"),
                Line2D([], [], color="k", lw=0.8, label="image border")]
    ncol = min(len(handles), max(4, 2 * n))
    rows = -(-len(handles) // ncol)
    fig.legend(handles=handles, loc="lower center", ncol=ncol, fontsize=8, frameon=False, bbox_to_anchor=(0.5, 0.0))
    fig.suptitle(f"{title + ': ' if title else ''}image-plane trajectories, episode {episode}")
    fig.tight_layout(rect=(0, 0.06 + 0.05 * rows, 1, 1))
    return fig


def plot_image_trajectories(results: list[dict[str, Any]], episode: int, width: int, height: int,
                            path: Path, title: str = "") -> None:
    """Image-plane key-point trajectories of one episode, one panel per policy (o start, x end, * goal; a colour
    per key point)."""
    import matplotlib.pyplot as plt

    fig = image_trajectories_figure(results, episode, width, height, title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def set_equal_3d(ax: Any, points: np.ndarray) -> None:
    """Equal scales on the three axes of a 3D plot (a cube around ``points``), so straight paths look straight."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) == 0:
        return
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre, half = (lo + hi) / 2, max(float(np.max(hi - lo)) / 2, 1e-3) * 1.05
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))


def camera_paths_figure(results: list[dict[str, Any]], episode: int, title: str = "") -> Any:
    """The figure of :func:`plot_camera_paths`; its legend lies below the axes, clear of the tick labels."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(6, 5.6))
    ax = fig.add_subplot(projection="3d")
    for r in results:
        c = r["trajectories"][episode]["camera"]
        line, = ax.plot(c[:, 0], c[:, 1], c[:, 2], lw=1.2, label=r["policy"])
        ax.scatter(*c[-1], color=line.get_color(), marker="x")
    tr = results[0]["trajectories"][episode]
    ax.scatter(*tr["camera"][0], color="k", marker="o", label="start")
    ax.scatter(*tr["goal_camera"], color="k", marker="*", s=60, label="goal")
    ax.plot(*np.stack([tr["camera"][0], tr["goal_camera"]]).T, "k:", lw=0.8)
    ax.scatter(0, 0, 0, color=TARGET_COLOR, marker="s", label="target")
    allpts = [r["trajectories"][episode]["camera"] for r in results] + [tr["goal_camera"][None], np.zeros((1, 3))]
    set_equal_3d(ax, np.concatenate(allpts))
    ax.tick_params(labelsize=7)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(f"{title + ': ' if title else ''}camera paths (target frame), episode {episode}", fontsize=9)
    handles, labels = ax.get_legend_handles_labels()
    ncol = min(len(handles), 5)
    rows = -(-len(handles) // ncol)
    fig.legend(handles, labels, loc="lower center", ncol=ncol, fontsize=7, frameon=False,
               bbox_to_anchor=(0.5, 0.0))
    fig.subplots_adjust(left=0.02, right=0.9, top=0.95, bottom=0.04 + 0.045 * rows)
    return fig


def plot_camera_paths(results: list[dict[str, Any]], episode: int, path: Path, title: str = "") -> None:
    """3D camera paths (target frame) of one episode for every policy; the target is at the origin."""
    import matplotlib.pyplot as plt

    fig = camera_paths_figure(results, episode, title)
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------- driver
def check_labels(specs: Sequence[str]) -> dict[str, str]:
    """``label -> spec`` of the policies (their output files are ``<label>.json``/``.csv``). ValueError for an
    empty list, a policy listed twice, two policies whose labels collide (``a/sac.json`` and ``a_sac.json`` both
    write ``a_sac.json``) or a label that is the leaderboard's own (``leaderboard``); a spec that names no policy
    (:meth:`agents.policyspec.PolicySpec.parse`; whether its file exists is checked when it is loaded)."""
    if not specs:
        raise ValueError("--policies is empty")
    if len(set(specs)) != len(specs):
        raise ValueError(f"--policies lists a policy twice: {list(specs)}")
    labels: dict[str, str] = {}
    for spec in specs:
        label = PolicySpec.parse(spec, check_file=False).label
        if label == BOARD_LABEL:
            raise ValueError(f"policy {spec!r} would write {label}.json, the leaderboard's own file: rename it")
        if label in labels:
            raise ValueError(f"policies {labels[label]!r} and {spec!r} would both write {label}.json and {label}.csv: "
                             "rename one of them")
        labels[label] = spec
    return labels


def compare(suite: Suite, specs: list[str], out: Path, episode: int = 0, overwrite: bool = False,
            backend: Any = None, video: str | Path | None = None) -> dict[str, Path]:
    """Evaluate every policy on ``suite``; write per-policy JSON/CSV, leaderboard.{md,json} and plots (``episode``
    is the one drawn in the trajectory plots; with ``video``, also filmed: ``video/<policy>_ep<episode>.mp4``).
    Nothing is written, and no folder created, when a check fails. ``backend``: an
    :class:`agents.bench.backends.BackendSpec` (default local); ``video`` needs the local backend."""
    labels = check_labels(specs)
    if isinstance(episode, bool) or not isinstance(episode, int) or not 0 <= episode < suite.episodes:
        raise ValueError(f"--plot-episode {episode} is outside the suite's {suite.episodes} episodes")

    out = prepare_out(out, overwrite)
    env = make_suite_env(suite)  # fail early on a bad name or a missing model, before any long run
    try:
        for spec in specs:
            make_policy(spec, env, suite.env_id, tier=suite.agent_tier)
        cam = env.unwrapped.camera
    finally:
        env.close()
    paths = {"markdown": out / "leaderboard.md", "json": out / "leaderboard.json",
             "success_plot": out / "success.png", "image_plot": out / f"image_trajectories_ep{episode}.png",
             "camera_plot": out / f"camera_paths_ep{episode}.png"}
    owned = [*paths.values(), *(p for label in labels for p in result_paths(out, label))]
    check_no_results(owned, overwrite)
    if video is not None and backend is not None and backend.name != "local":
        raise ValueError("--video films in this process: use it with --backend local")
    with contextlib.ExitStack() as locks:
        # every label's lock and the leaderboard's, for the whole run: a concurrent compare or evaluate writing
        # the same files is refused now (ResultLockedError), and a refused run leaves no folder behind
        for label in (BOARD_LABEL, *labels):
            locks.enter_context(result_lock(out, label))
        check_no_results(owned, overwrite)
        partial = None
        if video is not None:
            results = [evaluate_policy(suite, spec, record=True, video=video, video_episode=episode)
                       for spec in specs]
        else:
            try:
                results = evaluate_cells([Cell(suite, spec, record=True) for spec in specs], backend)[0]
            except TasksFailed as e:  # write what finished, then name what did not
                results = [r for r in e.results if r is not None]
                if not results:
                    raise
                partial = e
        for r in results:
            write_result(r, out, policy_label(r["policy"]), overwrite=overwrite)

        board = {"suite": results[0]["suite"], "episode_plotted": episode,
                 "policies": {r["policy"]: r["summary"] for r in results}}
        atomic_write(paths["json"], json.dumps(jsonable(board), indent=2))
        import matplotlib

        matplotlib.use("Agg")
        plot_success(results, paths["success_plot"], suite.name)
        plot_image_trajectories(results, episode, cam.width, cam.height, paths["image_plot"], suite.name)
        plot_camera_paths(results, episode, paths["camera_plot"], suite.name)
        atomic_write(paths["markdown"], leaderboard_markdown(suite, results))
        if partial is not None:
            raise partial
    for r in results:
        if "video" in r:
            paths[f"video:{r['policy']}"] = Path(r["video"])
    return paths
