"""Reproduce seed paper 001 (Shen & Chesi), Fig. 3 (circle + point, SPEC II.14) and Fig. 5 (three balls).

Everything runs through the environment with the free camera (``robot="free"``), from the paper's initial poses
(``reset(options={"initial_pose": ...})``):

* Fig. 3, ``vs_gym/CirclePoint-v2`` (the paper's scenario scaled by 10 to metres: circle radius 0.05 m seen from
  0.2 m, ``F° = {exp([pi/12, pi/4, -pi/6]x), [-0.35, 0.1, 0.1] m}`` in ``F*``, AMB-001-11):
  plain IBVS leaves the straight line; the straight plan with ``b = 0`` (reading II, AMB-001-7) leaves the image;
  the optimised plan keeps the ellipse inside with ``g* > 0``, and tracking it stays on the segment and converges.
  Reading I with ``b = 0`` (already inside the image, SPEC II.11) is shown for completeness.
* Fig. 5, ``vs_gym/ThreeSpheres-v2``: the experiment's pose ``p° = R p* + t`` (SPEC II.14, AMB-001-13), in metres.
* Random starts of both envs (``--episodes`` seeds): success rate and the largest deviation from the segment.

Writes to ``--out`` (default ``benchmarks/figures/``): ``fig001_circle_paths.png`` (3D camera paths in ``F*``),
``fig001_circle_image.png`` (image trajectories: ellipse outlines, centroid and marker), ``fig001_circle_margin.png``
(geometric FOV margin along the path, ``b = 0`` vs optimised), ``fig001_balls_paths.png``, ``fig001_balls_image.png``.
Prints an outcome table, the median planning time (VVS + plan + per-step tables; target < 2 s) and the median
tracking step time (``predict()``).

Usage: ``python3 benchmarks/reproduce_001.py [--out DIR] [--episodes 20] [--repeats 5] [--no-figures]``
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import gymnasium as gym  # noqa: E402

import baselines  # noqa: E402
import vs_gym  # noqa: E402, F401
from baselines import planning  # noqa: E402
from vs_gym.geometry import inv_pose, make_pose, rot_exp  # noqa: E402
from vs_gym.targets import CircleTarget  # noqa: E402

CIRCLE_ID, BALLS_ID = "vs_gym/CirclePoint-v2", "vs_gym/ThreeSpheres-v2"
RHO = np.array([np.pi / 12, np.pi / 4, -np.pi / 6])
T0_CIRCLE = make_pose(rot_exp(RHO), [-0.35, 0.1, 0.1])  # F° in F* (SPEC II.14)
_R = np.array([[0.9399, 0.3415, -0.0000], [-0.3415, 0.9399, 0.0001], [0.0001, -0.0001, 1.0000]])
_u, _, _vt = np.linalg.svd(_R)
BALLS_POSE = make_pose(_u @ _vt, np.array([-44.2772, -0.0353, -0.0020]) / 1000.0)  # F* in F° (AMB-001-13)
IBVS_KW = {"interaction": "current", "depth": "estimated", "gain": 3.0}  # 0.15 per 0.05 s step, as the paper


@dataclass
class Run:
    label: str
    policy: baselines.BasePolicy
    poses: list[np.ndarray] = field(default_factory=list)
    feats: list[np.ndarray] = field(default_factory=list)
    reason: str | None = None
    err_px: float = float("nan")
    min_margin_px: float = float("inf")
    step_times: list[float] = field(default_factory=list)
    first_time: float = float("nan")

    def positions(self, goal: np.ndarray) -> np.ndarray:
        """Camera positions in the goal-camera frame ``F*``."""
        return np.array([(goal @ inv_pose(T))[:3, 3] for T in self.poses])


def run_env(env: gym.Env, policy: baselines.BasePolicy, label: str, initial_pose: np.ndarray | None = None,
            seed: int | None = None) -> Run:
    """One episode through the env (terminates on success, FOV loss, or the step limit)."""
    options = None if initial_pose is None else {"initial_pose": initial_pose}
    obs, info = env.reset(seed=seed, options=options)
    policy.reset()
    run = Run(label, policy, [info["target_pose_cam"]], [info["features_px_true"]])
    run.min_margin_px = info["min_fov_margin_px"]
    for k in range(env.unwrapped.model.max_episode_steps):
        policy.observe_info(info)
        t0 = time.perf_counter()
        action, _ = policy.predict(obs)
        dt = time.perf_counter() - t0
        if k == 0:
            run.first_time = dt
        else:
            run.step_times.append(dt)
        obs, _, term, trunc, info = env.step(action)
        run.poses.append(info["target_pose_cam"])
        run.feats.append(info["features_px_true"])
        run.min_margin_px = min(run.min_margin_px, info["min_fov_margin_px"])
        if term or trunc:
            break
    run.reason = info["termination_reason"] or "timeout"
    run.err_px = info["feature_error_px"]
    return run


def segment_deviation(run: Run, goal: np.ndarray) -> tuple[float, float]:
    """Largest distance (m) of the camera from the segment start -> goal, and the segment length (m)."""
    p = run.positions(goal)
    d = -p[0]
    length = float(np.linalg.norm(d))
    return float(np.max(np.linalg.norm(np.cross(p - p[0], d), axis=1)) / length), length


def describe(run: Run, goal: np.ndarray) -> str:
    dev, length = segment_deviation(run, goal)
    pol = run.policy
    extra = ""
    if getattr(pol, "plan", None) is not None:
        extra = (f"  g*(b=0) {pol.plan.g_star_b0:+.3g}  g* {pol.g_star:+.3g}  margin {pol.plan.margin:+.3f}"
                 f"  b {np.array2string(pol.b, precision=3)}")
    return (f"  {run.label:<34s} {run.reason:<8s} {len(run.poses) - 1:4d} steps  err {run.err_px:7.2f} px  "
            f"min FOV margin {run.min_margin_px:7.1f} px  max dev {1000 * dev:6.2f} mm ({100 * dev / length:5.2f}% "
            f"of {1000 * length:.0f} mm){extra}")


# ------------------------------------------------------------------------------------------------ plotting
def ellipse_outline_px(m: np.ndarray, camera, n: int = 90) -> np.ndarray:
    """Outline (pixels) of the ellipse with moments ``(xg, yg, n20, n11, n02)`` (``Sigma = 4 N``, SPEC II.3)."""
    C = np.linalg.cholesky(4.0 * np.array([[m[2], m[3]], [m[3], m[4]]]))
    th = np.linspace(0, 2 * np.pi, n)
    return camera.to_pixels(m[:2] + np.stack([np.cos(th), np.sin(th)], 1) @ C.T)


def image_frame(ax, camera, title: str) -> None:
    ax.plot([0, camera.width, camera.width, 0, 0], [0, 0, camera.height, camera.height, 0], "k-", lw=1)
    ax.set_xlim(-150, camera.width + 250)
    ax.set_ylim(camera.height + 150, -150)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("u (px)")
    ax.set_ylabel("v (px)")


def moments_of(env: gym.Env, cTo: np.ndarray) -> list[np.ndarray]:
    """Full ellipse moments of every imaged body at ``cTo`` (circle: 1, spheres: k)."""
    fs = env.unwrapped.features
    if isinstance(env.unwrapped.model.target, CircleTarget):
        return [fs.project(cTo)[:5]]
    return list(fs.moments(cTo))


def plot_image_run(ax, env: gym.Env, poses: list[np.ndarray], color: str, n_outlines: int = 6,
                   planned: bool = False) -> None:
    cam = env.unwrapped.camera
    idx = np.unique(np.linspace(0, len(poses) - 1, n_outlines).astype(int))
    for i in idx:
        for m in moments_of(env, poses[i]):
            o = ellipse_outline_px(m, cam)
            ax.plot(o[:, 0], o[:, 1], color=color, lw=0.8, ls="--" if planned else "-")
    cents = np.array([[cam.to_pixels(m[:2]) for m in moments_of(env, T)] for T in poses])
    for j in range(cents.shape[1]):
        ax.plot(cents[:, j, 0], cents[:, j, 1], color=color, lw=1.2, ls="--" if planned else "-")
    if isinstance(env.unwrapped.model.target, CircleTarget):
        mk = np.array([cam.to_pixels(env.unwrapped.features.project(T)[5:7]) for T in poses])
        ax.plot(mk[:, 0], mk[:, 1], ":", color=color, lw=1.2)
        ax.plot(mk[-1, 0], mk[-1, 1], "*", color=color, ms=8)


def plot_paths(runs: list[Run], goal: np.ndarray, plans: list[tuple[str, baselines.BasePolicy]], path: Path,
               title: str) -> None:
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot(projection="3d")
    for run, c in zip(runs, ("tab:red", "tab:orange", "tab:blue", "tab:green")):
        p = 1000 * run.positions(goal)
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color=c, lw=1.5, label=f"{run.label} ({run.reason})")
    for label, pol in plans:
        p = 1000 * pol.planned_camera_path
        ax.plot(p[:, 0], p[:, 1], p[:, 2], "k--", lw=1, label=label)
    ax.scatter([0], [0], [0], color="k", marker="o")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_margins(plan_b0: planning.Plan, plan_opt: planning.Plan, path: Path) -> None:
    import matplotlib.pyplot as plt

    w = np.linspace(0, 1, 401)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    names = ("depth (z0-r)/r", "X_min - x_lo", "x_hi - X_max", "Y_min - y_lo", "y_hi - Y_max")
    for plan, ls, tag in ((plan_b0, "--", "b = 0"), (plan_opt, "-", "optimised b")):
        m = planning.margins_along(plan.path, plan.bodies, plan.bounds, w)[:, 0, 1:]
        for j in range(4):
            ax.plot(1 - w, m[:, j], ls, color=f"C{j}", lw=1, label=f"{names[j + 1]} ({tag})")
    ax.axhline(0, color="k", lw=0.8)
    ax.set_xlabel("elapsed fraction sigma = 1 - w (reading II)")
    ax.set_ylabel("margin (normalised image units)")
    ax.set_title(f"circle: image-border margins along the plan; g*(b=0) = {plan_b0.g_star:.3g}, "
                 f"g*(opt) = {plan_opt.g_star:.3g}", fontsize=8)
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ------------------------------------------------------------------------------------------------ experiments
def time_planning(env: gym.Env, policy: baselines.BasePolicy, initial_pose: np.ndarray, repeats: int
                  ) -> tuple[float, float]:
    """Median time of the planning ``predict()`` calls and of :func:`planning.plan_path` alone (final plan).

    The first call estimates the pose (VVS; for a circle both poses of the ambiguity) and plans; for a circle the
    second call, after the probe step, plans again from the resolved pose (with the optimisation of ``b``).
    """
    ts, tp = [], []
    for _ in range(repeats):
        obs, _ = env.reset(options={"initial_pose": initial_pose})
        policy.reset()
        t0 = time.perf_counter()
        action, _ = policy.predict(obs)
        t = time.perf_counter() - t0
        if policy._hyp:  # a second planning call follows the probe step
            obs, *_ = env.step(action)
            t0 = time.perf_counter()
            policy.predict(obs)
            t += time.perf_counter() - t0
        ts.append(t)
        m, plan = env.unwrapped.model, policy.plan
        t0 = time.perf_counter()
        planning.plan_path(plan.path.cTo_sigma(0.0), m.goal_pose, m.target, plan.bounds, plan.path.reading)
        tp.append(time.perf_counter() - t0)
    return float(np.median(ts)), float(np.median(tp))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=Path("results") / "figures",
                    help="folder of the PNGs (default results/figures; the tracked ones: --out benchmarks/figures)")
    ap.add_argument("--episodes", type=int, default=20, help="random starts per env")
    ap.add_argument("--repeats", type=int, default=5, help="repeats of the planning-time measurement")
    ap.add_argument("--no-figures", action="store_true")
    args = ap.parse_args(argv)
    if not args.no_figures:
        import matplotlib

        matplotlib.use("Agg")
        args.out.mkdir(parents=True, exist_ok=True)
    ok = True
    step_times: list[float] = []
    plan_times: dict[str, float] = {}

    # ---------------------------------------------------------------- Fig. 3: circle + point
    env = gym.make(CIRCLE_ID, robot="free")
    goal = env.unwrapped.model.goal_pose
    init = inv_pose(T0_CIRCLE) @ goal
    print("Fig. 3 (circle + point, SPEC II.14, scaled to metres), through vs_gym/CirclePoint-v2, robot='free'")
    specs = [
        ("plain IBVS (6), current L", "ibvs", IBVS_KW),
        ("planned, b = 0 (reading II)", "planned-ibvs", {"optimise": False}),
        ("planned, optimised b (reading II)", "planned-ibvs", {}),
        ("planned, b = 0 (reading I)", "planned-ibvs", {"reading": "I"}),
    ]
    runs = [run_env(env, baselines.make(name, env, **kw), label, init) for label, name, kw in specs]
    for r in runs:
        print(describe(r, goal))
    ibvs, b0, opt, rI = runs
    dev_ibvs, length = segment_deviation(ibvs, goal)
    dev_opt, _ = segment_deviation(opt, goal)
    checks = {
        "IBVS leaves the straight line (> 1% of the segment)": dev_ibvs > 0.01 * length,
        "b = 0 plan (reading II) has g* < 0 and loses the FOV": b0.policy.plan.g_star < 0 and b0.reason == "fov",
        "optimised plan: g* > 0, FOV kept, success": opt.policy.g_star > 0 and opt.reason == "success"
        and opt.min_margin_px > 0,
        "tracking stays within 1% of the segment length": dev_opt < 0.01 * length,
    }
    step_times += opt.step_times + rI.step_times
    plan_times["circle (reading II, optimised)"] = time_planning(env, opt.policy, init, args.repeats)
    if not args.no_figures:
        import matplotlib.pyplot as plt

        plot_paths(runs, goal, [("planned segment", opt.policy)], args.out / "fig001_circle_paths.png",
                   "Fig. 3(a): camera paths in F* (circle + point)")
        fig, axes = plt.subplots(2, 2, figsize=(11, 8.5))
        cam = env.unwrapped.camera
        sig = np.linspace(0, 1, 60)
        for ax, run, c, title in zip(axes.ravel(), runs, ("tab:red", "tab:orange", "tab:blue", "tab:green"),
                                     [r.label for r in runs]):
            image_frame(ax, cam, f"{title}: {run.reason}")
            plan = getattr(run.policy, "plan", None)
            if plan is not None:
                plot_image_run(ax, env, list(plan.path.cTo_sigma(sig)), "k", planned=True)
            plot_image_run(ax, env, run.poses, c)
        fig.suptitle("Fig. 3: image trajectories (solid: executed; dashed: planned; dotted: marker)", fontsize=10)
        fig.tight_layout()
        fig.savefig(args.out / "fig001_circle_image.png", dpi=110)
        plt.close(fig)
        plot_margins(b0.policy.plan, opt.policy.plan, args.out / "fig001_circle_margin.png")

    # ---------------------------------------------------------------- Fig. 5: three balls
    env_b = gym.make(BALLS_ID, robot="free")
    goal_b = env_b.unwrapped.model.goal_pose
    init_b = BALLS_POSE @ goal_b
    print("\nFig. 5 (three balls, SPEC II.14 experiment pose), through vs_gym/ThreeSpheres-v2, robot='free'")
    runs_b = [run_env(env_b, baselines.make("ibvs", env_b, **IBVS_KW), "plain IBVS (6), current L", init_b),
              run_env(env_b, baselines.make("planned-ibvs", env_b), "planned (reading II)", init_b)]
    for r in runs_b:
        print(describe(r, goal_b))
    dev_b, length_b = segment_deviation(runs_b[1], goal_b)
    checks["balls: planned g* > 0, success, within 1% of the segment"] = (
        runs_b[1].policy.g_star > 0 and runs_b[1].reason == "success" and dev_b < 0.01 * length_b)
    step_times += runs_b[1].step_times
    plan_times["three balls (reading II)"] = time_planning(env_b, runs_b[1].policy, init_b, args.repeats)
    if not args.no_figures:
        import matplotlib.pyplot as plt

        plot_paths(runs_b, goal_b, [("planned segment", runs_b[1].policy)], args.out / "fig001_balls_paths.png",
                   "Fig. 5: camera paths in F* (three balls)")
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
        cam = env_b.unwrapped.camera
        for ax, run, c in zip(axes, runs_b, ("tab:red", "tab:blue")):
            image_frame(ax, cam, f"{run.label}: {run.reason}")
            plan = getattr(run.policy, "plan", None)
            if plan is not None:
                plot_image_run(ax, env_b, list(plan.path.cTo_sigma(np.linspace(0, 1, 40))), "k", planned=True)
            plot_image_run(ax, env_b, run.poses, c)
        fig.suptitle("Fig. 5: image trajectories of the three balls (solid: executed; dashed: planned)", fontsize=10)
        fig.tight_layout()
        fig.savefig(args.out / "fig001_balls_image.png", dpi=110)
        plt.close(fig)

    # ---------------------------------------------------------------- random starts
    print(f"\nRandom starts ({args.episodes} seeds per env), planned-ibvs with default gains:")
    for env_id, e in ((CIRCLE_ID, env), (BALLS_ID, env_b)):
        pol = baselines.make("planned-ibvs", e)
        g = e.unwrapped.model.goal_pose
        rr = [run_env(e, pol, "random", seed=s) for s in range(args.episodes)]
        devs = [segment_deviation(r, g) for r in rr]
        rel = [d / length for d, length in devs]
        n_ok = sum(r.reason == "success" for r in rr)
        print(f"  {env_id:<24s} success {n_ok}/{len(rr)}  max dev {100 * max(rel):.2f}% of the segment (median "
              f"{100 * np.median(rel):.3f}%)  min FOV margin {min(r.min_margin_px for r in rr):.1f} px  "
              f"median steps {np.median([len(r.poses) - 1 for r in rr]):.0f}")
        step_times += [t for r in rr for t in r.step_times]

    print("\nTiming:")
    for k, (v, vp) in plan_times.items():
        print(f"  median planning time, {k}: {1000 * v:.1f} ms in predict() (VVS, plan(s), per-step tables; target "
              f"< 2000 ms), of which plan_path {1000 * vp:.1f} ms")
    print(f"  median tracking step (predict): {1e6 * np.median(step_times):.0f} us over {len(step_times)} steps")
    print("\nChecks:")
    for name, passed in checks.items():
        print(f"  {'PASS' if passed else 'FAIL'}  {name}")
        ok &= bool(passed)
    if not args.no_figures:
        print(f"\nfigures written to {args.out}")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
