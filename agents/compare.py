"""``vs-gym compare``: the leaderboard of several policies on one suite (Markdown table, JSON, CSV, plots)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from agents.evaluate import Suite, evaluate_policy, policy_label, prepare_out, write_result

#: (column header, summary key, decimals)
COLUMNS = (
    ("success %", "success_pct", 1),
    ("FOV-loss %", "fov_pct", 1),
    ("occlusion %", "occlusion_pct", 1),
    ("self-occlusion %", "self_occlusion_pct", 1),
    ("median steps to success", "median_steps_success", 1),
    ("final error px", "median_final_error_px", 2),
    ("path ratio", "median_path_ratio_success", 3),
    ("step time ms", "mean_step_time_ms", 3),
)


def _fmt(v: Any, d: int) -> str:
    return "-" if v is None else f"{float(v):.{d}f}"


def leaderboard_markdown(suite: Suite, results: list[dict[str, Any]]) -> str:
    """The Markdown table; every number is the JSON summary's, rounded to the column's decimals."""
    lines = [
        f"# Leaderboard: {suite.name}",
        "",
        f"{suite.env_id} {suite.env_kwargs}, {suite.episodes} episodes, seed {suite.seed}. "
        "Rates over all episodes; steps and path ratio (camera path / straight line) are medians over successes; "
        "final error is the median over all episodes; step time is the mean policy compute time.",
        "",
        "| policy | " + " | ".join(c[0] for c in COLUMNS) + " |",
        "|---|" + "---:|" * len(COLUMNS),
    ]
    for r in results:
        s = r["summary"]
        lines.append(f"| {r['policy']} | " + " | ".join(_fmt(s[k], d) for _, k, d in COLUMNS) + " |")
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
def plot_success(results: list[dict[str, Any]], path: Path) -> None:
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
    ax.set_title("Outcomes")
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_image_trajectories(results: list[dict[str, Any]], episode: int, width: int, height: int,
                            path: Path) -> None:
    """Image-plane key-point trajectories of one episode, one panel per policy (o start, x end, * goal)."""
    import matplotlib.pyplot as plt

    n = len(results)
    fig, axes = plt.subplots(1, n, figsize=(3.6 * n, 3.2), squeeze=False)
    for ax, r in zip(axes[0], results):
        tr = r["trajectories"][episode]
        kp = tr["keypoints_px"]
        for j in range(kp.shape[1]):
            line, = ax.plot(kp[:, j, 0], kp[:, j, 1], lw=1)
            ax.plot(kp[0, j, 0], kp[0, j, 1], "o", color=line.get_color(), ms=4)
            ax.plot(kp[-1, j, 0], kp[-1, j, 1], "x", color=line.get_color(), ms=5)
        g = tr["goal_keypoints_px"]
        ax.plot(g[:, 0], g[:, 1], "k*", ms=6)
        ax.plot([0, width, width, 0, 0], [0, 0, height, height, 0], "k-", lw=0.8)
        ax.set_xlim(-0.1 * width, 1.1 * width)
        ax.set_ylim(1.1 * height, -0.1 * height)  # image y points down
        ax.set_aspect("equal")
        e = r["episodes"][episode]
        ax.set_title(f"{r['policy']}: {e['outcome']} ({e['steps']} steps)", fontsize=9)
    fig.suptitle(f"image-plane trajectories, episode {episode}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_camera_paths(results: list[dict[str, Any]], episode: int, path: Path) -> None:
    """3D camera paths (target frame) of one episode for every policy; the target is at the origin."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(6, 5))
    ax = fig.add_subplot(projection="3d")
    for r in results:
        c = r["trajectories"][episode]["camera"]
        line, = ax.plot(c[:, 0], c[:, 1], c[:, 2], lw=1.2, label=r["policy"])
        ax.scatter(*c[-1], color=line.get_color(), marker="x")
    tr = results[0]["trajectories"][episode]
    ax.scatter(*tr["camera"][0], color="k", marker="o", label="start")
    ax.scatter(*tr["goal_camera"], color="k", marker="*", s=60, label="goal")
    ax.plot(*np.stack([tr["camera"][0], tr["goal_camera"]]).T, "k:", lw=0.8)
    ax.scatter(0, 0, 0, color="tab:orange", marker="s", label="target")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(f"camera paths (target frame), episode {episode}")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------- driver
def compare(suite: Suite, specs: list[str], out: Path, episode: int = 0, overwrite: bool = False) -> dict[str, Path]:
    """Evaluate every policy on ``suite``; write per-policy JSON/CSV, leaderboard.{md,json} and plots."""
    if not specs:
        raise ValueError("--policies is empty")
    if len(set(specs)) != len(specs):
        raise ValueError(f"--policies lists a policy twice: {specs}")
    if not 0 <= episode < suite.episodes:
        raise ValueError(f"--episode {episode} is outside the suite's {suite.episodes} episodes")
    from agents.evaluate import make_policy, make_suite_env

    env = make_suite_env(suite)  # fail early on a bad name or a missing model, before any long run
    try:
        for spec in specs:
            make_policy(spec, env, suite.env_id)
        cam = env.unwrapped.camera
    finally:
        env.close()
    out = prepare_out(out, overwrite)
    results = [evaluate_policy(suite, spec, record=True) for spec in specs]
    for r in results:
        write_result(r, out, policy_label(r["policy"]))
    md = leaderboard_markdown(suite, results)
    paths = {"markdown": out / "leaderboard.md", "json": out / "leaderboard.json",
             "success_plot": out / "success.png", "image_plot": out / f"image_trajectories_ep{episode}.png",
             "camera_plot": out / f"camera_paths_ep{episode}.png"}
    paths["markdown"].write_text(md)
    from agents.evaluate import _jsonable

    board = {"suite": results[0]["suite"], "episode_plotted": episode,
             "policies": {r["policy"]: r["summary"] for r in results}}
    paths["json"].write_text(json.dumps(_jsonable(board), indent=2))
    import matplotlib

    matplotlib.use("Agg")
    plot_success(results, paths["success_plot"])
    plot_image_trajectories(results, episode, cam.width, cam.height, paths["image_plot"])
    plot_camera_paths(results, episode, paths["camera_plot"])
    return paths
