"""What the success test lets through (docs/conventions.md, 'Success test'): constant twists through the goal, and the
largest pose error inside the goal set, for any env (the free camera's construction).

At the goal pose: the Jacobian ``J = d(info["features_px"]) / d(action)`` of one step (central differences), its
right singular vectors for the smallest singular values (the goal's weakest image directions), then

* **pass-through** (:func:`passes`): a constant action ``a = +-speed * v / max|v|`` (twist ``a * speed_limits``)
  started 12 steps before the goal, so that it crosses the goal at step 12; does the episode report
  ``info["is_success"]``?
* **success set** (:func:`largest_inside`): the largest camera pose error at which the feature error is still
  under the success threshold, by bisection along a weak direction (the pose moved by ``exp(-k xi dt)``).

``benchmarks/success_set.py`` prints both tables, ``tests/test_success.py`` asserts the pass-through rule and the
leaderboard page states the success set's size per env (:func:`success_set_size`).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np

from vs_gym.geometry import exp_se3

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




def success_set_size(env_id: str) -> tuple[float, float]:
    """The largest ``(pose error mm, deg)`` inside the success threshold along the two weakest image directions at
    the goal of ``env_id`` (free camera), both signs: how far from the goal pose a success may end."""
    env = gym.make(env_id, robot="free").unwrapped
    try:
        m = env.model
        mm = deg = 0.0
        for _, v in weak_directions(env, m.goal_pose):
            direction = v / np.max(np.abs(v))
            for sgn in (1.0, -1.0):
                e_m, e_rad = largest_inside(env, m.goal_pose, sgn * direction * m.speed_limits, m.dt,
                                            m.success_threshold_px)
                mm, deg = max(mm, 1e3 * e_m), max(deg, float(np.degrees(e_rad)))
        return mm, deg
    finally:
        env.close()
