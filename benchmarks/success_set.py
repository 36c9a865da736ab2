"""What the success test lets through: constant twists through the goal, and the largest pose error inside it.

For every id (free camera), at the goal pose: the Jacobian ``J = d(info["features_px"]) / d(action)`` of one step
(central differences), its right singular vectors for the two smallest singular values (the goal's weakest image
directions), then

* **pass-through**: a constant action ``a = +-speed * v / max|v|`` (twist ``a * speed_limits``) started 12 steps
  before the goal, so that it crosses the goal at step 12; does the episode report ``info["is_success"]``?
* **success set**: the largest camera pose error (mm, deg) at which the feature error is still under the success
  threshold, by bisection along each weak direction (the pose moved by ``exp(-k xi dt)``).

    python3 benchmarks/success_set.py [--ids ID ...] [--speeds 0.06 0.1 0.25 0.5 1.0]

Prints one table per part with the command line. The test of the success rule (tests/test_success.py) uses the
same construction.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import vs_gym  # noqa: E402  (registers the ids)
from vs_gym.geometry import exp_se3  # noqa: E402

SPEEDS = (0.06, 0.1, 0.25, 0.5, 1.0)
LEAD_STEPS = 12


def step_jacobian(env: gym.Env, goal: np.ndarray, h: float = 1e-4) -> np.ndarray:
    """``d(features_px) / d(action)`` of one step from the goal (central differences, ``(dim, 6)``)."""
    cols = []
    for k in range(6):
        a = np.zeros(6)
        out = []
        for sgn in (1.0, -1.0):
            env.reset(options={"initial_pose": goal})
            a[k] = sgn * h
            out.append(env.step(a.copy())[4]["features_px"])
        cols.append((out[0] - out[1]) / (2 * h))
    return np.stack(cols, axis=1)


def weak_directions(env: gym.Env, goal: np.ndarray, count: int = 2) -> list[tuple[float, np.ndarray]]:
    """``(singular value, unit right singular vector)`` of the ``count`` smallest singular values of the step
    Jacobian at the goal."""
    _, sv, vt = np.linalg.svd(step_jacobian(env, goal))
    return [(float(sv[-1 - i]), vt[-1 - i]) for i in range(count)]


def start_before_goal(goal: np.ndarray, xi: np.ndarray, dt: float, steps: int) -> np.ndarray:
    """The pose from which the constant twist ``xi`` reaches ``goal`` after ``steps`` steps
    (``cTo <- exp(-xi dt) cTo``)."""
    return exp_se3(xi * dt * steps) @ goal


def passes(env: gym.Env, goal: np.ndarray, action: np.ndarray, limits: np.ndarray, dt: float) -> bool | None:
    """Whether a constant ``action`` crossing the goal at step ``LEAD_STEPS`` is counted as a success (None if its
    start is not a valid reset)."""
    try:
        env.reset(options={"initial_pose": start_before_goal(goal, action * limits, dt, LEAD_STEPS)})
    except ValueError:
        return None
    for _ in range(3 * LEAD_STEPS):
        _, _, term, trunc, info = env.step(action)
        if info["is_success"]:
            return True
        if term or trunc:
            return False
    return False


def largest_inside(env: gym.Env, goal: np.ndarray, xi: np.ndarray, dt: float, thr: float) -> tuple[float, float]:
    """Largest ``(pose error m, rad)`` along ``exp(-s xi dt) goal`` with the feature error still below ``thr``
    (bisection on ``s`` from the last inside point of a coarse scan)."""
    def err(s: float) -> tuple[float, float, float]:
        pose = exp_se3(-xi * dt * s) @ goal
        try:
            _, info = env.reset(options={"initial_pose": pose})
        except ValueError:
            return np.inf, 0.0, 0.0
        return info["feature_error_px"], info["pose_error_m"], info["pose_error_rad"]

    s_in, s = 0.0, 0.01
    while err(s)[0] < thr and s < 1e4:
        s_in, s = s, 2 * s
    lo, hi = s_in, s
    for _ in range(50):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if err(mid)[0] < thr else (lo, mid)
    _, m, rad = err(lo)
    return m, rad


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ids", nargs="*", default=list(vs_gym.ENV_IDS))
    p.add_argument("--speeds", nargs="*", type=float, default=list(SPEEDS))
    a = p.parse_args(argv)
    print("# command: python3 benchmarks/success_set.py " + shlex.join(argv if argv is not None else sys.argv[1:]))
    rows_pass, rows_set = [], []
    for env_id in a.ids:
        env = gym.make(env_id, robot="free").unwrapped
        m = env.model
        goal, limits, dt, thr = m.goal_pose, m.speed_limits, m.dt, m.success_threshold_px
        for rank, (sv, v) in enumerate(weak_directions(env, goal)):
            direction = v / np.max(np.abs(v))
            for sgn in (1.0, -1.0):
                hits = [passes(env, goal, sgn * speed * direction, limits, dt) for speed in a.speeds]
                rows_pass.append((env_id, rank, sv, sgn, hits))
            mm, deg = 0.0, 0.0
            for sgn in (1.0, -1.0):
                e_m, e_rad = largest_inside(env, goal, sgn * direction * limits, dt, thr)
                mm, deg = max(mm, 1e3 * e_m), max(deg, float(np.degrees(e_rad)))
            rows_set.append((env_id, rank, sv, mm, deg))
        env.close()
    speeds = " | ".join(f"{s:g}" for s in a.speeds)
    print(f"\n| id | weak direction | singular value (px per unit action) | sign | passes at speed {speeds} |")
    print("|---|---:|---:|---:|" + "---|" * len(a.speeds))
    for env_id, rank, sv, sgn, hits in rows_pass:
        cells = " | ".join({True: "**success**", False: "no", None: "start refused"}[h] for h in hits)
        print(f"| {env_id} | {rank + 1} | {sv:.3g} | {'+' if sgn > 0 else '-'} | {cells} |")
    print("\n| id | weak direction | singular value | largest pose error inside the success threshold |")
    print("|---|---:|---:|---|")
    for env_id, rank, sv, mm, deg in rows_set:
        print(f"| {env_id} | {rank + 1} | {sv:.3g} | {mm:.1f} mm / {deg:.2f} deg |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
