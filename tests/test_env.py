"""The Gymnasium contract, driven by the registry: every id in ``vs_gym.ENV_IDS`` and both robots."""

from __future__ import annotations

import hashlib
import pickle
import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import vs_gym
from tests.conftest import ROBOTS, panda_available


def _make(env_id: str, robot: str, **kw):
    if robot == "panda" and not panda_available():
        pytest.fail("vs_gym.plants.panda is missing")
    return gym.make(env_id, robot=robot, **kw)


def _rollout_digest(env_id: str, robot: str, seed: int, n: int = 40) -> str:
    env = _make(env_id, robot)
    env.action_space.seed(seed)
    h = hashlib.sha256()
    obs, info = env.reset(seed=seed)
    for _ in range(n):
        obs, r, term, trunc, info = env.step(env.action_space.sample() * 0.3)
        for k in sorted(obs):
            h.update(np.ascontiguousarray(obs[k]).tobytes())
        h.update(np.float64(r).tobytes())
        h.update(info["target_pose_cam"].tobytes())
        if term or trunc:
            obs, info = env.reset()
    env.close()
    return h.hexdigest()


def test_ids_registered() -> None:
    assert set(vs_gym.ENV_IDS) == {"vs_gym/PointsFace-v2", "vs_gym/CirclePoint-v2", "vs_gym/ThreeSpheres-v2"}
    for env_id in vs_gym.ENV_IDS:
        assert env_id in gym.registry
        assert gym.spec(env_id).max_episode_steps == 200


@pytest.mark.parametrize("robot", ROBOTS)
def test_gymnasium_check_env(env_id: str, robot: str) -> None:
    env = _make(env_id, robot)
    gym_check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("robot", ROBOTS)
def test_sb3_check_env(env_id: str, robot: str) -> None:
    from stable_baselines3.common.env_checker import check_env

    env = _make(env_id, robot)
    check_env(env.unwrapped, warn=False)
    env.close()


@pytest.mark.parametrize("robot", ROBOTS)
def test_equal_seeds_equal_rollouts(env_id: str, robot: str) -> None:
    a = _rollout_digest(env_id, robot, seed=3)
    b = _rollout_digest(env_id, robot, seed=3)
    c = _rollout_digest(env_id, robot, seed=4)
    assert a == b and a != c


@pytest.mark.parametrize("robot", ROBOTS)
def test_rollouts_identical_across_processes(robot: str) -> None:
    env_id = "vs_gym/PointsFace-v2"
    code = textwrap.dedent(
        f"""
        from tests.test_env import _rollout_digest
        print(_rollout_digest({env_id!r}, {robot!r}, seed=11))
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == _rollout_digest(env_id, robot, seed=11)


@pytest.mark.parametrize("robot", ROBOTS)
def test_env_pickles_and_continues_identically(env_id: str, robot: str) -> None:
    env = _make(env_id, robot)
    env.reset(seed=5)
    for _ in range(3):
        env.step(np.full(6, 0.1, dtype=np.float32))
    clone = pickle.loads(pickle.dumps(env))
    a = np.array([0.2, -0.1, 0.05, 0.1, 0.0, -0.2], dtype=np.float32)
    for _ in range(5):
        o1, r1, t1, _, i1 = env.step(a)
        o2, r2, t2, _, i2 = clone.step(a)
        assert r1 == r2 and t1 == t2
        assert np.array_equal(i1["target_pose_cam"], i2["target_pose_cam"])
        for k in o1:
            assert np.array_equal(o1[k], o2[k])
    env.close()
    clone.close()


def test_async_vector_env_steps() -> None:
    venv = gym.make_vec("vs_gym/PointsFace-v2", num_envs=2, vectorization_mode="async", robot="free")
    obs, _ = venv.reset(seed=0)
    assert obs["achieved_goal"].shape == (2, 8)
    for _ in range(5):
        obs, r, term, trunc, info = venv.step(venv.action_space.sample() * 0.2)
    assert r.shape == (2,) and np.all(np.isfinite(r))
    assert not np.array_equal(obs["achieved_goal"][0], obs["achieved_goal"][1])
    venv.close()


def test_observation_layout_and_info_keys(env_id: str) -> None:
    env = gym.make(env_id, robot="free")
    obs, info = env.reset(seed=0)
    model = env.unwrapped.model
    assert set(obs) == {"observation", "achieved_goal", "desired_goal"}
    assert obs["achieved_goal"].dtype == np.float32
    assert np.allclose(obs["desired_goal"], model.desired_features, atol=1e-6)
    assert np.allclose(obs["achieved_goal"], env.unwrapped.features.project(info["target_pose_cam"]), atol=1e-6)
    obs, r, term, trunc, info = env.step(np.zeros(6, dtype=np.float32))
    for key in ("is_success", "termination_reason", "features_px", "feature_error_px", "target_pose_cam"):
        assert key in info
    assert info["target_pose_cam"].shape == (4, 4)
    assert len(model.feature_names) == obs["achieved_goal"].shape[0]


def test_pointsface_features_px_are_u_v_pairs() -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot="free")
    _, info = env.reset(seed=1)
    cam = env.unwrapped.model.camera
    cTo = info["target_pose_cam"]
    pc = env.unwrapped.model.target.points @ cTo[:3, :3].T + cTo[:3, 3]
    assert np.allclose(info["features_px"], cam.project(pc).reshape(-1))


def test_compute_reward_is_vectorised_and_matches_step(env_id: str) -> None:
    for reward_type in ("dense", "sparse"):
        env = gym.make(env_id, robot="free", reward_type=reward_type)
        obs, _ = env.reset(seed=2)
        ach, des, rewards, infos = [], [], [], []
        for _ in range(6):
            obs, r, term, trunc, info = env.step(env.action_space.sample() * 0.1)
            ach.append(obs["achieved_goal"])
            des.append(obs["desired_goal"])
            rewards.append(r)
            infos.append(info)
            if term:
                break
        batch = env.unwrapped.compute_reward(np.array(ach), np.array(des), np.array(infos))
        assert batch.shape == (len(rewards),)
        assert np.array_equal(batch, np.array(rewards))  # bit-identical: HER relabels with compute_reward
        # HER relabelling: a goal equal to the achieved features is a success (reward 0)
        same = env.unwrapped.compute_reward(np.array(ach), np.array(ach), np.array([{}] * len(ach)))
        assert np.all(same == 0.0)


def test_twist_action_round_trip_and_saturation() -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot="free").unwrapped
    a = np.array([0.5, -0.2, 0.1, 0.3, -1.0, 0.0])
    assert np.allclose(env.twist_to_action(env.action_to_twist(a)), a)
    big = env.twist_to_action(np.array([10.0, 0.0, 0.0, 0.0, 0.0, 5.0]))
    assert np.max(np.abs(big)) == pytest.approx(1.0)
    assert big[5] / big[0] == pytest.approx((5.0 / 1.0) / (10.0 / 0.2))  # direction kept
    # the array expression it implements, bit for bit, on random twists inside and beyond the limits
    lim, rng = env.model.speed_limits, np.random.default_rng(3)
    for xi in rng.normal(0.0, 1.0, (300, 6)) * rng.choice([1e-3, 0.1, 1.0, 10.0, 1e300], (300, 1)):
        ref = xi / lim
        peak = np.max(np.abs(ref))
        np.testing.assert_array_equal(env.twist_to_action(xi), ref / peak if peak > 1.0 else ref)
    for bad in ([0.0] * 5, [np.nan, 0, 0, 0, 0, 0], [0, 0, np.inf, 0, 0, 0], "abcdef"):
        with pytest.raises(ValueError, match="twist must be 6 finite numbers"):
            env.twist_to_action(bad)


def test_initial_and_goal_pose_options() -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot="free")
    goal = np.eye(4)
    goal[:3, 3] = [0.01, 0.0, 0.4]
    start = np.eye(4)
    start[:3, 3] = [0.0, 0.02, 0.45]
    obs, info = env.reset(seed=0, options={"initial_pose": start, "goal_pose": goal})
    assert np.allclose(info["target_pose_cam"], start)
    assert np.allclose(env.unwrapped.model.goal_pose, goal)
    assert np.allclose(obs["desired_goal"], env.unwrapped.features.project(goal), atol=1e-6)
    obs, _ = env.reset(seed=0)  # the default goal comes back
    assert np.allclose(env.unwrapped.model.goal_pose, env.unwrapped.scenario.goal_pose)


def test_sampled_starts_are_visible_and_vary(env_id: str) -> None:
    env = gym.make(env_id, robot="free")
    poses = []
    for seed in range(20):
        _, info = env.reset(seed=seed)
        assert info["min_fov_margin_px"] >= env.unwrapped.scenario.init_min_margin_px
        poses.append(info["target_pose_cam"])
    assert len({p.tobytes() for p in poses}) == 20


def test_free_camera_never_touches_pybullet() -> None:
    code = textwrap.dedent(
        """
        import sys, numpy as np, gymnasium as gym, vs_gym
        env = gym.make("vs_gym/CirclePoint-v2", robot="free")
        env.reset(seed=0)
        for _ in range(20):
            env.step(np.zeros(6, dtype=np.float32))
        print("pybullet" in sys.modules)
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "False"


def test_pointsface_starts_lie_in_the_nf_domain() -> None:
    """The env's V' sampler (vs_gym.visibility) agrees with the NF's own chart domain (baselines.nf_math)."""
    import baselines
    from baselines import nf_math as nm

    env = gym.make("vs_gym/PointsFace-v2", robot="free")
    pol = baselines.make("nf", env)
    for seed in range(100):
        _, info = env.reset(seed=seed)
        q = nm.chart_h_inv(info["target_pose_cam"], pol.d)
        assert nm.in_chart_box(q, pol.alpha, pol.gamma)
