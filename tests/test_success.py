"""Success test v2 (held inside the threshold, settled over the hold) and the pose error, for every id and robot.

A pass through the goal set must never count, along single axes and along the goal's weakest image directions
(constant actions with ``max |a_i| >= 0.05``, the construction of :mod:`vs_gym.success_set`); settling in it
counts exactly at the ``success_hold_steps``-th step inside; a hold that drifts past the settle bounds starts over;
the pose errors are checked against an independent computation (``inv_pose`` and ``rot_log``).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vs_gym
import vs_gym.success_set as SUCCESS_SET
from tests.conftest import ROBOTS
from vs_gym.geometry import camera_pose_error, exp_se3, inv_pose, make_pose, rot_log, rpy_to_matrix
from vs_gym.scenarios import DEFAULT_SUCCESS_HOLD_STEPS, ScenarioError, load_scenario


def _independent_pose_error(cTo: np.ndarray, goal: np.ndarray) -> tuple[float, float]:
    oTc, oTg = inv_pose(cTo), inv_pose(goal)
    return float(np.linalg.norm(oTc[:3, 3] - oTg[:3, 3])), float(np.linalg.norm(rot_log(oTc[:3, :3].T @ oTg[:3, :3])))


@pytest.mark.parametrize("env_id", vs_gym.ENV_IDS)
@pytest.mark.parametrize("axis", range(6))
@pytest.mark.parametrize("sign", (1.0, -1.0))
def test_crossing_the_goal_at_half_speed_along_one_axis_never_counts(env_id: str, axis: int, sign: float) -> None:
    env = gym.make(env_id, robot="free")
    u = env.unwrapped
    xi = np.zeros(6)
    xi[axis] = 0.5 * sign * u.model.speed_limits[axis]
    a = u.twist_to_action(xi).astype(np.float32)
    longest = 0
    for phase in np.linspace(0.0, 1.0, 8, endpoint=False):
        start = exp_se3(xi * u.model.dt * (15 + phase)) @ u.model.goal_pose  # 15 + phase steps before the goal
        try:
            env.reset(seed=0, options={"initial_pose": start})
        except ValueError:
            continue  # that side of the goal is not visible (e.g. the target reaches the camera plane)
        run = 0
        for _ in range(32):
            _, _, term, trunc, info = env.step(a)
            run = run + 1 if info["feature_error_px"] < u.model.success_threshold_px else 0
            longest = max(longest, run)
            assert info["termination_reason"] != "success" and not info["is_success"]
            if term or trunc:
                break
    assert longest < u.model.success_hold_steps  # the property the default hold was chosen for


@pytest.mark.parametrize("env_id", vs_gym.ENV_IDS)
@pytest.mark.parametrize("robot", ROBOTS)
def test_settling_in_the_goal_set_succeeds_exactly_at_the_hold_step(env_id: str, robot: str) -> None:
    env = gym.make(env_id, robot=robot)
    u = env.unwrapped
    goal = u.model.goal_pose
    start = make_pose(np.eye(3), [0.0, 0.0, 0.004]) @ goal  # 4 mm further away: a few px of error
    env.reset(seed=0, options={"initial_pose": start})
    hold = u.model.success_hold_steps
    xi_in = np.array([0.0, 0.0, 0.004 / u.model.dt, 0.0, 0.0, 0.0])  # one step back to the goal
    zero = np.zeros(6, dtype=np.float32)
    _, _, term, _, info = env.step(u.twist_to_action(xi_in).astype(np.float32))
    assert info["feature_error_px"] < u.model.success_threshold_px and info["hold_steps"] == 1 and not term
    for k in range(2, hold + 1):
        obs, reward, term, trunc, info = env.step(zero)
        assert info["hold_steps"] == k
        assert term == (k == hold) and info["is_success"] == (k == hold) and not trunc
        # the reward stays the instantaneous test (HER relabels with it)
        assert reward == float(u.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
    assert info["termination_reason"] == "success" and info["steps"] == hold


def test_leaving_the_set_resets_the_hold_and_reset_clears_it() -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot="free")
    u = env.unwrapped
    start = make_pose(np.eye(3), [0.0, 0.0, 0.004]) @ u.model.goal_pose
    back = u.twist_to_action(np.array([0.0, 0.0, 0.004 / u.model.dt, 0, 0, 0])).astype(np.float32)
    away = u.twist_to_action(np.array([0.0, 0.0, -0.03 / u.model.dt, 0, 0, 0])).astype(np.float32)
    zero = np.zeros(6, dtype=np.float32)
    env.reset(seed=0, options={"initial_pose": start})
    env.step(back)
    for _ in range(3):
        _, _, _, _, info = env.step(zero)
    assert info["hold_steps"] == 4
    _, _, term, _, info = env.step(away)  # 3 cm out: ~13 px
    assert info["hold_steps"] == 0 and not term
    _, info = env.reset(seed=0, options={"initial_pose": start})
    assert info["hold_steps"] == 0


@pytest.mark.parametrize("env_id", vs_gym.ENV_IDS)
@pytest.mark.parametrize("robot", ROBOTS)
def test_pose_error_matches_an_independent_computation(env_id: str, robot: str) -> None:
    env = gym.make(env_id, robot=robot)
    u = env.unwrapped
    rng = np.random.default_rng(3)
    for seed in range(3):
        _, info = env.reset(seed=seed)
        for _ in range(5):
            d, r = _independent_pose_error(info["target_pose_cam"], u.model.goal_pose)
            assert info["pose_error_m"] == pytest.approx(d, abs=1e-12)
            assert info["pose_error_rad"] == pytest.approx(r, abs=1e-7)
            _, _, term, trunc, info = env.step(rng.uniform(-0.3, 0.3, 6).astype(np.float32))
            if term or trunc:
                break
    _, info = env.reset(seed=0, options={"initial_pose": u.model.goal_pose})
    assert info["pose_error_m"] < 1e-12 and info["pose_error_rad"] < 1e-7


def test_batched_pose_error_equals_the_single_pose_one() -> None:
    rng = np.random.default_rng(0)
    goal = make_pose(rpy_to_matrix([0.1, -0.2, 0.3]), [0.01, 0.02, 0.35])
    poses = np.array([make_pose(rpy_to_matrix(rng.uniform(-3, 3, 3)), rng.uniform(-0.3, 0.3, 3)) for _ in range(24)])
    oTg = inv_pose(goal)
    d, r = camera_pose_error(poses.reshape(2, 3, 4, 4, 4), oTg[:3, 3], goal[:3, :3])
    assert d.shape == r.shape == (2, 3, 4)
    for T, dd, rr in zip(poses, d.ravel(), r.ravel()):
        di, ri = _independent_pose_error(T, goal)
        assert dd == pytest.approx(di, abs=1e-12) and rr == pytest.approx(ri, abs=1e-7)


def test_success_hold_steps_is_validated(tmp_path) -> None:
    base = load_scenario("pointsface")
    assert base.success_hold_steps == DEFAULT_SUCCESS_HOLD_STEPS
    text = open(base.path).read()
    for bad in ("0", "-3", "2.5", "true", "'ten'"):
        p = tmp_path / "bad.yaml"
        p.write_text(text.replace("success_hold_steps: 10", f"success_hold_steps: {bad}"))
        with pytest.raises(ScenarioError, match="success_hold_steps"):
            load_scenario(p)


@pytest.mark.parametrize("env_id", vs_gym.ENV_IDS)
@pytest.mark.parametrize("robot", ROBOTS)
def test_a_constant_action_through_the_goal_along_its_weakest_directions_never_succeeds(env_id: str,
                                                                                        robot: str) -> None:
    """The binding rule of success v2: twists ``a * speed_limits`` with ``max |a_i|`` from 0.06 to 1 along the
    right singular vectors of ``d(features_px)/d(action)`` at the goal with the two smallest singular values, both
    signs, crossing the goal 12 steps after the start, never give ``is_success``."""
    env = gym.make(env_id, robot=robot)
    u = env.unwrapped
    m = u.model
    crossed = tried = 0
    for _, v in SUCCESS_SET.weak_directions(u, m.goal_pose):
        direction = v / np.max(np.abs(v))
        for sign in (1.0, -1.0):
            for speed in (0.06, 0.1, 0.25, 0.5, 1.0):
                a = sign * speed * direction
                start = SUCCESS_SET.start_before_goal(m.goal_pose, a * m.speed_limits, m.dt, SUCCESS_SET.LEAD_STEPS)
                env.reset(seed=0, options={"initial_pose": start})  # every such start is accepted (the rule)
                tried += 1
                inside = 0
                for _ in range(3 * SUCCESS_SET.LEAD_STEPS):
                    _, _, term, trunc, info = env.step(a.astype(np.float32))
                    assert not info["is_success"], (speed, sign, info["steps"])
                    inside += info["feature_error_px"] < m.success_threshold_px
                    if term or trunc:
                        break
                crossed += inside >= m.success_hold_steps  # v1 would have counted these
    # the construction is not vacuous: all 20 starts (2 directions x 2 signs x 5 speeds) are accepted and stepped,
    # and slow passes stay in the goal set for a whole hold
    assert tried == 20 and crossed >= 4


def _walk(env: gym.Env, xi: np.ndarray, steps: int) -> list[dict]:
    u = env.unwrapped
    a = u.twist_to_action(xi).astype(np.float32)
    return [env.step(a)[4] for _ in range(steps)]


@pytest.mark.parametrize("robot", ROBOTS)
def test_a_hold_that_drifts_past_the_settle_bound_starts_over(robot: str) -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot=robot)
    u = env.unwrapped
    m = u.model
    # along the optical axis at 0.6 mm/step: 2 mm is passed on the 5th step of a hold, under 2 px all along
    step_m = 0.0006
    env.reset(seed=0, options={"initial_pose": make_pose(np.eye(3), [0.0, 0.0, 0.006]) @ m.goal_pose})
    infos = _walk(env, np.array([0.0, 0.0, step_m / m.dt, 0, 0, 0]), 18)
    inside = [i for i in infos if i["feature_error_px"] < m.success_threshold_px]
    assert len(inside) >= m.success_hold_steps and not any(i["is_success"] for i in infos)
    holds = [i["hold_steps"] for i in inside]
    assert max(holds) <= int(m.success_settle_m / step_m) + 1 < m.success_hold_steps
    assert holds.count(1) >= 2  # the hold restarted from the pose that left the bound


def test_settle_bounds_are_validated(tmp_path) -> None:
    text = open(load_scenario("pointsface").path).read()
    for key in ("success_settle_m", "success_settle_rad"):
        for bad in ("0", "-0.001", "'x'"):
            p = tmp_path / "bad.yaml"
            p.write_text(text + f"\n{key}: {bad}\n")
            with pytest.raises(ScenarioError, match=key):
                load_scenario(p)
        p = tmp_path / "ok.yaml"
        p.write_text(text + f"\n{key}: 0.01\n")
        assert getattr(load_scenario(p), key) == 0.01
