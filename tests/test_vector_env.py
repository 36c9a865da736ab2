"""The native batch (``vectorization_mode="vector_entry_point"``) against ``SyncVectorEnv`` of single envs (issue #11).

Long rollouts on the same seeds and actions: every termination reason (fov, self_occlusion, occlusion by balls and
by obstacles, collision, success v1), truncation by the TimeLimit, NEXT_STEP autoreset, both reward types.
"""

from __future__ import annotations

import collections
import dataclasses
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from scipy import stats

import vs_gym
from vs_gym.geometry import inv_pose, log_se3
from vs_gym.scenarios import Obstacle, load_scenario
from vs_gym.vector_env import VisualServoVectorEnv

#: tolerances: float32 rounding for what goes through the observation, a few ulp of float64 for poses
TOL = {"features_px": 1e-4, "features_px_true": 1e-4, "feature_error_px": 1e-4, "pose_error_rad": 1e-5}


def collision_scenario() -> Any:
    """pointsface with a ball just behind the goal camera: backing away hits it (``collision``)."""
    sc = load_scenario("pointsface")
    G = sc.goal_pose
    center, axis = -G[:3, :3].T @ G[:3, 3], G[2, :3]
    ball = Obstacle(shape="sphere", position=center - 0.07 * axis, radius=0.03)
    return dataclasses.replace(sc, obstacles=(ball,))


def _close(a: Any, b: Any, name: str, tol: float) -> None:
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype, (name, a.shape, b.shape, a.dtype, b.dtype)
    if a.dtype == object or a.dtype == bool:
        assert (a == b).all(), (name, a, b)
    else:
        np.testing.assert_allclose(a, b, rtol=0, atol=tol, err_msg=name)


def rollout(env_id: str, steps: int, n: int = 8, seed: int = 3, **kw: Any) -> collections.Counter:
    """Step a SyncVectorEnv and the native batch with the same actions; compare everything; count the endings.
    Actions: a pose controller toward the goal (success), a biased random walk (fov, collision, self-occlusion),
    uniform noise and near-stillness (truncation), re-drawn per episode."""
    sync = gym.make_vec(env_id, num_envs=n, vectorization_mode="sync", robot="free", **kw)
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", robot="free", **kw)
    assert isinstance(vec.unwrapped, VisualServoVectorEnv)
    o1, i1 = sync.reset(seed=seed)
    o2, i2 = vec.reset(seed=seed)
    base = sync.envs[0].unwrapped
    keys = set(gym.make(env_id, robot="free", **kw).reset(seed=0)[1])
    G, lim, dt = base.model.goal_pose, base._limits, base.model.dt
    rng = np.random.default_rng(seed)
    mode, bias = rng.integers(0, 4, n), rng.uniform(-1, 1, (n, 6))
    ends: collections.Counter = collections.Counter()

    def compare() -> None:
        for key in o1:
            _close(o1[key], o2[key], key, 2e-6)
        # every key of the env's info and its mask (keys other wrappers may add, e.g. an rl_zoo3 patch's
        # TimeLimit.truncated after another test imported it, are not the env's)
        assert set(i2) == {k for key in keys for k in (key, "_" + key)} and set(i2) <= set(i1)
        for key in i2:
            _close(i1[key], i2[key], key, TOL.get(key, 1e-7))

    compare()
    for _ in range(steps):
        acts = np.empty((n, 6))
        for k in range(n):
            if mode[k] == 0:
                acts[k] = np.clip(-log_se3(G @ inv_pose(i1["target_pose_cam"][k])) / dt * 0.2 / lim, -1, 1)
            elif mode[k] == 1:
                acts[k] = np.clip(bias[k] + 0.3 * rng.normal(size=6), -1, 1)
            elif mode[k] == 2:
                acts[k] = rng.uniform(-1, 1, 6)
            else:  # nearly still: the episode runs into the time limit
                acts[k] = 0.02 * rng.uniform(-1, 1, 6)
        o1, r1, te1, tr1, i1 = sync.step(acts)
        o2, r2, te2, tr2, i2 = vec.step(acts)
        np.testing.assert_allclose(r1, r2, rtol=0, atol=1e-5)
        # truncation is compared where the episode did not also terminate at the time limit: importing rl_zoo3
        # (another test does) patches Gymnasium's TimeLimit to report truncated=False there, the batch keeps
        # Gymnasium's own rule (truncated whenever the limit is reached)
        assert (te1 == te2).all() and (tr1[~te1] == tr2[~te1]).all()
        compare()
        for k in np.flatnonzero(te1 | tr1):
            ends[i1["termination_reason"][k] if te1[k] else "truncated"] += 1
            mode[k], bias[k] = rng.integers(0, 4), rng.uniform(-1, 1, 6)
    sync.close()
    vec.close()
    return ends


CASES = [
    ("vs_gym/PointsFace-v2", {}, {"fov", "success", "truncated"}),
    ("vs_gym/CirclePoint-v2", {"reward_type": "sparse"}, {"fov", "success", "truncated"}),
    ("vs_gym/ThreeSpheres-v2", {}, {"fov", "success", "truncated"}),
    ("vs_gym/ThreeSpheres-v2", {"scenario": "threespheres-hard"}, {"fov", "success", "occlusion", "truncated"}),
    ("vs_gym/PointsFace-v2", {"scenario": "pointsface-occluded"}, {"fov", "success", "occlusion"}),
    ("vs_gym/ThreeSpheres-v2", {"scenario": "threespheres-occluded", "reward_type": "sparse"},
     {"fov", "success", "occlusion"}),
    ("vs_gym/PointsFace-v2", {"scenario": "pointsface-hard"}, {"fov", "success", "self_occlusion"}),
]


@pytest.mark.parametrize(("env_id", "kw", "expect"), CASES, ids=lambda v: str(v) if isinstance(v, str) else None)
def test_equal_to_sync(env_id: str, kw: dict, expect: set) -> None:
    ends = rollout(env_id, 500, max_episode_steps=60, **kw)
    assert expect <= set(ends), ends


def test_equal_to_sync_collision_and_default_time_limit() -> None:
    ends = rollout("vs_gym/PointsFace-v2", 600, scenario=collision_scenario())
    assert {"collision", "fov", "success"} <= set(ends), ends


def test_every_reason_is_covered() -> None:
    """The cases above reach every termination reason of the env (ball-on-ball occlusion: threespheres-hard)."""
    covered = set().union(*(c[2] for c in CASES)) | {"collision"}
    assert set(vs_gym.env.TERMINATION_REASONS) <= covered


def test_compute_reward_matches_step_reward() -> None:
    for reward_type in ("dense", "sparse"):
        vec = gym.make_vec("vs_gym/PointsFace-v2", num_envs=64, vectorization_mode="vector_entry_point",
                           robot="free", reward_type=reward_type)
        vec.reset(seed=0)
        for _ in range(40):
            o, r, te, tr, info = vec.step(vec.action_space.sample())
            stepped = info["steps"] > 0
            her = vec.unwrapped.compute_reward(o["achieved_goal"], o["desired_goal"], info)
            np.testing.assert_allclose(her[stepped], r[stepped], atol=1e-12)
            assert np.all(r[~stepped] == 0.0)


def test_vector_info_format_and_autoreset() -> None:
    vec = gym.make_vec("vs_gym/CirclePoint-v2", num_envs=5, vectorization_mode="vector_entry_point", robot="free")
    obs, info = vec.reset(seed=1)
    assert vec.observation_space.contains(obs)
    for key in ("is_success", "termination_reason", "features_px", "hold_steps", "pose_error_m", "steps"):
        assert info["_" + key].all() and len(info[key]) == 5
    done = np.zeros(5, dtype=bool)
    for _ in range(100):
        obs, r, te, tr, info = vec.step(np.ones((5, 6)))
        assert np.all(info["steps"][done] == 0) and np.all(r[done] == 0.0)  # NEXT_STEP: reset on the next call
        done = te | tr
    with pytest.raises(ValueError, match="shape"):
        vec.step(np.zeros((4, 6)))
    with pytest.raises(ValueError, match="lie in"):
        vec.step(np.full((5, 6), 2.0))


@pytest.mark.parametrize("kw", [{"robot": "panda"}, {}, {"robot": "free", "obs_mode": "pixels"},
                                {"robot": "free", "feature_source": "rendered"},
                                {"robot": "free", "render_mode": "rgb_array"}])
def test_unbatchable_options_name_the_alternative(kw: dict) -> None:
    with pytest.raises(ValueError, match="vectorization_mode='async'"):
        gym.make_vec("vs_gym/PointsFace-v2", num_envs=2, vectorization_mode="vector_entry_point", **kw)


def test_control_joints_refused() -> None:
    with pytest.raises(ValueError, match="sync"):
        VisualServoVectorEnv(2, robot="free", control="joints")


def test_feature_noise_equal_in_distribution_and_deterministic() -> None:
    """Noise from one generator: per-component pixel residuals ~ N(0, sigma) as in the single env (KS test against
    the single envs' residuals), and the same seed gives the same rollout."""
    sigma, n = 2.0, 400
    kw = dict(robot="free", feature_noise_px=sigma)

    def residuals(mode: str) -> np.ndarray:
        env = gym.make_vec("vs_gym/PointsFace-v2", num_envs=n, vectorization_mode=mode, **kw)
        _, info = env.reset(seed=5)
        out = [info["features_px"] - info["features_px_true"]]
        for _ in range(3):
            _, _, _, _, info = env.step(np.zeros((n, 6)))
            out.append(info["features_px"] - info["features_px_true"])
        env.close()
        return np.concatenate(out).ravel()

    rv, rs = residuals("vector_entry_point"), residuals("sync")
    assert abs(rv.mean()) < 0.05 and abs(rv.std() - sigma) < 0.05
    assert stats.ks_2samp(rv, rs).pvalue > 1e-3

    def run(seed: int) -> np.ndarray:
        env = gym.make_vec("vs_gym/PointsFace-v2", num_envs=16, vectorization_mode="vector_entry_point", **kw)
        obs, _ = env.reset(seed=seed)
        out = [obs["observation"]]
        for t in range(50):
            obs, *_ = env.step(np.full((16, 6), 0.3 * np.sin(t)))
            out.append(obs["observation"])
        return np.stack(out)

    assert np.array_equal(run(7), run(7)) and not np.array_equal(run(7), run(8))


def test_starts_equal_single_env_starts() -> None:
    """Sub-env i seeded with seed + i starts where gym.make(...).reset(seed=seed + i) does."""
    vec = gym.make_vec("vs_gym/PointsFace-v2", num_envs=4, vectorization_mode="vector_entry_point",
                       robot="free", scenario="pointsface-hard")
    _, info = vec.reset(seed=100)
    for i in range(4):
        env = gym.make("vs_gym/PointsFace-v2", robot="free", scenario="pointsface-hard")
        _, single = env.reset(seed=100 + i)
        np.testing.assert_allclose(info["target_pose_cam"][i], single["target_pose_cam"], atol=1e-12)
