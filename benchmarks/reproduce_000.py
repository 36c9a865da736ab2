"""Reproduce seed paper 000, Figs. 4/5 (SPEC I.9): a body very close to the camera, inside ``V'``.

The NF (eq. (7)/(8)) reaches the goal without leaving the image or self-occluding; the image potential (9) and the
barrier potential (10), driven by the same gradient flow in the same chart (AMB-000-7), fail. The paper gives no
numbers: the start poses below are ours [MINE] (SPEC I.9 uses ``q1 ≈ 0.05 q1*``; here ``q1 ≈ 0.06 q1*``, i.e. the face
centre about 1 cm from the apex of the admissible cone, 18 cm from the camera).

Each controller runs twice from each start:

* through the environment (``vs_gym/PointsFace-v2``, ``robot="free"``): its termination reason ends the episode;
* in the pure-numpy plant ``cTo <- exp(-xi^ dt) cTo`` with exact features, continued past an FOV exit or a
  self-occlusion (as the paper's simulations were, "of course, we are able to allow the simulation to continue"),
  until convergence, a feature reaching the camera plane, or ``--horizon`` seconds. These runs give the figures.

Writes to ``--out`` (default ``benchmarks/figures/``): ``fig000_image_<start>.png`` (image-plane trajectories of
the four points per controller, as Fig. 4/5 left), ``fig000_camera_paths_<start>.png`` (3D camera paths in the target
frame) and ``fig000_potentials_<start>.png`` (feature error and NF value over time). Prints an outcome table and the
median NF step time (``predict()``, pose estimation included; target < 200 us).

Usage: ``python3 benchmarks/reproduce_000.py [--out DIR] [--horizon 60] [--no-figures]``
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import gymnasium as gym  # noqa: E402

import baselines  # noqa: E402
import vs_gym  # noqa: E402, F401
from baselines import nf_math as nm  # noqa: E402
from vs_gym.geometry import inv_pose, pose_distance  # noqa: E402

CONTROLLERS = (("nf", "NF (7)"), ("image-potential", "image potential (9)"), ("barrier-potential", "barrier (10)"))

#: start poses in chart coordinates, relative to the goal's q1* and the box half-widths (alpha, beta, pi/2)
STARTS = {
    "A": (0.07, -0.61, -0.54, -0.36, 0.19, 2.11),  # (9): self-occlusion, then stuck in a valley (Fig. 5)
    "B": (0.06, -0.70, 0.10, -0.40, 0.68, -2.74),  # (9): immediate self-occlusion
    "C": (0.06, 0.60, -0.50, 0.70, 0.66, -3.02),  # (9): too slow for the time limit
}


@dataclass
class Run:
    """One closed-loop run: the camera-frame target poses and what happened."""

    poses: list[np.ndarray] = field(default_factory=list)
    fov_step: int | None = None
    occl_step: int | None = None
    hit_camera: bool = False
    converged_step: int | None = None
    env_reason: str | None = None
    env_steps: int = 0


def start_pose(policy: baselines.BasePolicy, rel: tuple[float, ...]) -> np.ndarray:
    q = np.array(rel, dtype=float)
    q[0] *= policy.qstar[0]
    q[1] *= policy.alpha
    q[2] *= policy.gamma
    q[3:5] *= math.pi / 2
    H = nm.chart_h(q, policy.d)
    if not nm.in_v_prime(H, policy.alpha, policy.beta, policy.d):
        raise ValueError(f"start {rel} is not in V'")
    return H


def feature_error_px(env: gym.Env, H: np.ndarray) -> float:
    m = env.unwrapped.model
    y, _ = nm.project(H, m.target.points)
    ys = m.desired_features.reshape(-1, 2)
    return float(np.max(np.linalg.norm(m.camera.to_pixels(y) - m.camera.to_pixels(ys), axis=1)))


def run_numpy(env: gym.Env, policy: baselines.BasePolicy, H0: np.ndarray, horizon_s: float) -> Run:
    """Pure-numpy closed loop, continued past FOV exits and self-occlusions (SPEC I.9)."""
    m = env.unwrapped.model
    cam, pts = m.camera, m.target.points
    run = Run(poses=[H0.copy()])
    H = H0.copy()
    policy.reset()
    for k in range(int(round(horizon_s / m.dt))):
        y, Z = nm.project(H, pts)
        if np.min(Z) <= cam.near:
            run.hit_camera = True
            break
        if run.fov_step is None and np.min(cam.fov_margin_px(cam.to_pixels(y))) < m.fov_margin_px:
            run.fov_step = k
        if run.occl_step is None and float(H[:3, 3] @ H[:3, 2]) <= 0.0:
            run.occl_step = k
        if feature_error_px(env, H) < 0.05 * m.success_threshold_px:
            run.converged_step = k
            break
        policy.observe_info({"target_pose_cam": H})
        action, _ = policy.predict({"achieved_goal": y.reshape(-1)})
        xi = env.unwrapped.action_to_twist(np.asarray(action, dtype=float))
        H = nm.apply_camera_twist(H, xi, m.dt)
        run.poses.append(H.copy())
    return run


def run_env(env: gym.Env, policy: baselines.BasePolicy, H0: np.ndarray) -> tuple[str, int]:
    obs, info = env.reset(options={"initial_pose": H0})
    policy.reset()
    for k in range(100_000):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return info["termination_reason"] or "time limit", k + 1
    return "running", 100_000


def outcome(env: gym.Env, run: Run) -> str:
    m = env.unwrapped.model
    parts = []
    if run.fov_step is not None:
        parts.append(f"leaves FOV at {run.fov_step * m.dt:.2f}s")
    if run.occl_step is not None:
        parts.append(f"self-occludes at {run.occl_step * m.dt:.2f}s")
    if run.hit_camera:
        parts.append("a feature reaches the camera plane")
    if run.converged_step is not None:
        parts.append(f"converges at {run.converged_step * m.dt:.2f}s")
    elif not run.hit_camera:
        dt, dr = pose_distance(run.poses[-1], m.goal_pose)
        err = feature_error_px(env, run.poses[-1])
        parts.append(f"not converged: {err:.0f}px, {dt * 100:.1f}cm, {math.degrees(dr):.0f}deg")
    return "; ".join(parts)


def time_nf_step(env: gym.Env, n: int = 3000) -> float:
    """Median wall time (us) of ``NavigationFunctionPolicy.predict`` on env observations (pose estimation included)."""
    policy = baselines.make("nf", env)
    obs, _ = env.reset(seed=0)
    samples = []
    for k in range(n):
        t0 = time.perf_counter()
        action, _ = policy.predict(obs)
        samples.append(time.perf_counter() - t0)
        obs, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            obs, _ = env.reset(seed=k)
            policy.reset()
    return float(np.median(samples) * 1e6)


# ---------------------------------------------------------------------- figures
def plot_image(env: gym.Env, runs: dict[str, Run], policy: baselines.BasePolicy, path: Path, title: str) -> None:
    import matplotlib.pyplot as plt

    m = env.unwrapped.model
    cam, pts = m.camera, m.target.points
    ys = cam.to_pixels(m.desired_features.reshape(-1, 2))
    ta, tb = math.tan(policy.alpha), math.tan(policy.beta) / math.cos(policy.alpha)
    wc = cam.to_pixels(np.array([[-ta, -tb], [ta, -tb], [ta, tb], [-ta, tb], [-ta, -tb]]))
    fig, axes = plt.subplots(1, len(runs), figsize=(5.2 * len(runs), 4.4))
    colors = ("tab:red", "tab:green", "tab:blue", "tab:orange")
    for ax, (name, label) in zip(np.atleast_1d(axes), CONTROLLERS):
        run = runs[name]
        uv = np.array([cam.to_pixels(nm.project(H, pts)[0]) for H in run.poses])  # (T, 4, 2)
        ax.add_patch(plt.Rectangle((-0.5, -0.5), cam.width, cam.height, fill=False, lw=1.5, color="k"))
        ax.plot(wc[:, 0], wc[:, 1], "k:", lw=1, label="W_c (NF's FOV cone)")
        for i in range(pts.shape[0]):
            ax.plot(uv[:, i, 0], uv[:, i, 1], "-", color=colors[i % 4], lw=1.2)
        ax.plot(uv[0, :, 0], uv[0, :, 1], "ko", ms=6, label="initial image")
        ax.plot(ys[:, 0], ys[:, 1], "o", mfc="w", mec="k", ms=7, label="goal image")
        for step, mk, lab in ((run.fov_step, "x", "leaves FOV"), (run.occl_step, "s", "self-occlusion")):
            if step is not None:
                ax.plot(uv[step, :, 0], uv[step, :, 1], mk, color="m", ms=8, mfc="none", label=lab)
        ax.set_xlim(-80, cam.width + 80)
        ax.set_ylim(cam.height + 80, -80)
        ax.set_aspect("equal")
        ax.set_title(f"{label}\n{outcome(env, run)}", fontsize=8)
        ax.set_xlabel("u (px)")
        ax.set_ylabel("v (px)")
        ax.legend(fontsize=6, loc="lower right")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_paths(env: gym.Env, runs: dict[str, Run], path: Path, title: str) -> None:
    import matplotlib.pyplot as plt

    m = env.unwrapped.model
    pts = m.target.points
    fig = plt.figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot(projection="3d")
    sq = np.vstack([pts, pts[:1]])
    ax.plot(sq[:, 0], sq[:, 1], sq[:, 2], "k-", lw=2, label="target face")
    for (name, label), col in zip(CONTROLLERS, ("tab:green", "tab:red", "tab:blue")):
        c = np.array([inv_pose(H)[:3, 3] for H in runs[name].poses])  # camera position in the target frame
        ax.plot(c[:, 0], c[:, 1], c[:, 2], "-", color=col, lw=1.5, label=label)
        ax.plot(*c[-1], "o", color=col, ms=4)
    c0, cg = inv_pose(runs["nf"].poses[0])[:3, 3], inv_pose(m.goal_pose)[:3, 3]
    ax.plot(*c0, "ko", ms=6, label="initial camera")
    ax.plot(*cg, "*", color="gold", mec="k", ms=12, label="goal camera")
    ax.set_xlabel("x_o (m)")
    ax.set_ylabel("y_o (m)")
    ax.set_zlabel("z_o (m)")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_potentials(env: gym.Env, runs: dict[str, Run], policy: baselines.BasePolicy, path: Path, title: str) -> None:
    import matplotlib.pyplot as plt

    m = env.unwrapped.model
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.6))
    for (name, label), col in zip(CONTROLLERS, ("tab:green", "tab:red", "tab:blue")):
        t = np.arange(len(runs[name].poses)) * m.dt
        a1.semilogy(t, [max(feature_error_px(env, H), 1e-3) for H in runs[name].poses], color=col, label=label)
        a2.plot(t, [policy.value(H) for H in runs[name].poses], color=col, label=label)
    a1.axhline(m.success_threshold_px, color="k", ls=":", lw=1)
    a1.set_xlabel("t (s)")
    a1.set_ylabel("feature error (px)")
    a2.set_xlabel("t (s)")
    a2.set_ylabel("NF value phi (1 = boundary of V')")
    a1.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=Path, default=Path("results") / "figures",
                    help="folder of the PNGs (default results/figures; the tracked ones: --out benchmarks/figures)")
    ap.add_argument("--horizon", type=float, default=60.0, help="numpy-plant horizon (s)")
    ap.add_argument("--no-figures", action="store_true")
    ap.add_argument("--timing-steps", type=int, default=3000, help="predict() calls timed")
    args = ap.parse_args(argv)

    import matplotlib

    matplotlib.use("Agg")
    env = gym.make("vs_gym/PointsFace-v2", robot="free")
    m = env.unwrapped.model
    policies = {name: baselines.make(name, env) for name, _ in CONTROLLERS}
    nf = policies["nf"]
    print(f"PointsFace: alpha={nf.alpha:.4f} beta=gamma={nf.beta:.4f} rad, rho={nf.rho:.4f} m, d_safe={nf.d:.4f} m, "
          f"ell=q1*={nf.nf.ell:.4f} m, dt={m.dt}s, limit {m.max_episode_steps} steps")
    if not args.no_figures:
        args.out.mkdir(parents=True, exist_ok=True)

    rows = []
    nf_ok = others_fail = True
    for key, rel in STARTS.items():
        H0 = start_pose(nf, rel)
        q0 = nm.chart_h_inv(H0, nf.d)
        runs: dict[str, Run] = {}
        for name, label in CONTROLLERS:
            run = run_numpy(env, policies[name], H0, args.horizon)
            run.env_reason, run.env_steps = run_env(env, policies[name], H0)
            runs[name] = run
            rows.append((key, label, f"{run.env_reason} ({run.env_steps} steps)", outcome(env, run)))
        n = runs["nf"]
        nf_ok &= n.env_reason == "success" and n.fov_step is None and n.occl_step is None
        nf_ok &= n.converged_step is not None
        others_fail &= all(runs[k].env_reason != "success" for k in ("image-potential", "barrier-potential"))
        if not args.no_figures:
            title = (f"start {key}: T = {np.round(H0[:3, 3], 3).tolist()} m, q = {np.round(q0, 3).tolist()} "
                     f"(q1* = {nf.qstar[0]:.3f})")
            plot_image(env, runs, nf, args.out / f"fig000_image_{key}.png", title)
            plot_paths(env, runs, args.out / f"fig000_camera_paths_{key}.png", f"camera paths, start {key}")
            plot_potentials(env, runs, nf, args.out / f"fig000_potentials_{key}.png", f"start {key}")

    w = (5, 20, 26)
    print(f"\n{'start':<{w[0]}} {'controller':<{w[1]}} {'env (robot=free)':<{w[2]}} numpy plant, continued")
    for key, label, env_out, np_out in rows:
        print(f"{key:<{w[0]}} {label:<{w[1]}} {env_out:<{w[2]}} {np_out}")
    us = time_nf_step(env, args.timing_steps)
    print(f"\nNF step (predict, pose estimation included): median {us:.0f} us (target < 200 us)")
    if not args.no_figures:
        print(f"figures written to {args.out}")
    print(f"NF succeeds without FOV exit or self-occlusion: {nf_ok}; (9) and (10) fail: {others_fail}")
    return 0 if nf_ok and others_fail else 1


if __name__ == "__main__":
    raise SystemExit(main())
