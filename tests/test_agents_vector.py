"""SB3 on the native batch (:mod:`agents.learn.vector`): SB3 VecEnv semantics against DummyVecEnv, PPO and SAC+HER learn
a few hundred steps, ``vs-gym train --vec native``."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from stable_baselines3 import PPO, SAC, HerReplayBuffer  # noqa: E402
from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

import vs_gym  # noqa: E402, F401
from agents import cli  # noqa: E402
from agents.learn.vector import INFO_KEYS, NativeVecEnv, make_vec_env  # noqa: E402

ENV = "vs_gym/PointsFace-v2"


def test_same_step_reset_terminal_observation_equal_dummy_vec_env() -> None:
    n = 6
    native = make_vec_env(ENV, n, max_episode_steps=25)
    dummy = DummyVecEnv([lambda: gym.make(ENV, robot="free", max_episode_steps=25) for _ in range(n)])
    native.seed(11)
    dummy.seed(11)
    o1, o2 = native.reset(), dummy.reset()
    for k in o1:
        np.testing.assert_allclose(o1[k], o2[k], atol=2e-6)
    rng = np.random.default_rng(0)
    dones = 0
    for _ in range(150):
        a = rng.uniform(-0.4, 0.4, (n, 6)).astype(np.float32)
        o1, r1, d1, i1 = native.step(a)
        o2, r2, d2, i2 = dummy.step(a)
        np.testing.assert_allclose(r1, r2, atol=1e-5)
        assert (d1 == d2).all()
        for k in o1:
            np.testing.assert_allclose(o1[k], o2[k], atol=2e-6)
        for a1, a2 in zip(i1, i2):
            for key in INFO_KEYS:
                assert a1[key] == pytest.approx(a2[key], abs=1e-4) if isinstance(a2[key], float) else a1[key] == a2[key]
            assert ("terminal_observation" in a1) == ("terminal_observation" in a2)
            if "terminal_observation" in a2:
                dones += 1
                assert a1["TimeLimit.truncated"] == a2.get("TimeLimit.truncated", False)
                for k in a2["terminal_observation"]:
                    np.testing.assert_allclose(a1["terminal_observation"][k], a2["terminal_observation"][k], atol=2e-6)
                assert "episode" in a1
    assert dones > 5


def test_reward_wrapper_applied_to_the_batch_equals_the_wrapped_single_env() -> None:
    from agents.learn.train import ShapedReward

    kw = {"scale_px": 100.0, "cap": 2.0, "log_weight": 1.0, "bonus": 10.0, "penalty": 100.0}
    n = 4
    native = make_vec_env(ENV, n, reward_wrappers=[(ShapedReward, kw)], max_episode_steps=30)
    dummy = DummyVecEnv([lambda: ShapedReward(gym.make(ENV, robot="free", max_episode_steps=30), **kw)
                         for _ in range(n)])
    native.seed(2)
    dummy.seed(2)
    native.reset()
    dummy.reset()
    rng = np.random.default_rng(1)
    for _ in range(80):
        a = rng.uniform(-0.5, 0.5, (n, 6)).astype(np.float32)
        _, r1, d1, _ = native.step(a)
        _, r2, d2, _ = dummy.step(a)
        np.testing.assert_allclose(r1, r2, atol=1e-4)
        assert (d1 == d2).all()
    # HER relabels with the wrapper's reward, not the env's (as through DummyVecEnv's wrapper stack)
    obs, r1, _, infos = native.step(np.zeros((n, 6), dtype=np.float32))
    goal = obs["achieved_goal"][::-1].copy()
    her = native.env_method("compute_reward", obs["achieved_goal"], goal, infos, indices=[0])[0]
    ref = dummy.env_method("compute_reward", obs["achieved_goal"], goal, infos, indices=[0])[0]
    np.testing.assert_allclose(her, ref, atol=1e-5)
    assert native.get_attr("compute_reward")[0] is not native.batch.compute_reward
    with pytest.raises(ValueError, match="subproc"):
        make_vec_env(ENV, 2, reward_wrappers=[(gym.wrappers.ClipAction, {})])


def test_her_helpers_through_env_method_and_get_attr() -> None:
    venv = make_vec_env(ENV, 4, reward_type="sparse")
    venv.reset()
    obs, rew, done, infos = venv.step(np.zeros((4, 6), dtype=np.float32))
    r = venv.env_method("compute_reward", obs["achieved_goal"], obs["desired_goal"], infos, indices=[0])[0]
    np.testing.assert_allclose(r, rew)
    assert venv.get_attr("num_envs") == [4] * 4
    assert venv.get_attr("compute_reward", indices=[0])[0] == venv.batch.compute_reward
    assert venv.env_is_wrapped(gym.Wrapper) == [False] * 4


def test_ppo_learns_on_the_native_batch() -> None:
    venv = make_vec_env(ENV, 16, seed=0)
    model = PPO("MultiInputPolicy", venv, n_steps=16, batch_size=64, n_epochs=1, seed=0,
                policy_kwargs={"net_arch": [16]})
    model.learn(512)
    assert model.num_timesteps >= 512


def test_sac_her_learns_on_the_native_batch() -> None:
    venv = make_vec_env(ENV, 4, seed=0, reward_type="sparse")
    model = SAC("MultiInputPolicy", venv, replay_buffer_class=HerReplayBuffer,
                replay_buffer_kwargs={"n_sampled_goal": 2, "goal_selection_strategy": "future"},
                learning_starts=100, batch_size=32, buffer_size=2000, seed=0, policy_kwargs={"net_arch": [16]})
    model.learn(300)
    assert model.num_timesteps >= 300


def test_cli_train_vec_native(tmp_path: Path) -> None:
    cfg = tmp_path / "ppo.yaml"  # the shipped config's policy and reward wrapper, small rollouts
    cfg.write_text(yaml.safe_dump({ENV: {
        "policy": "agents.learn.policies.PPOErrorPolicy", "normalize": False, "n_steps": 8, "batch_size": 64,
        "n_epochs": 1, "policy_kwargs": "dict(net_arch=[16], features_extractor_kwargs=dict(env_id='" + ENV + "'))",
        "env_wrapper": [{"agents.learn.train.ShapedReward": {"scale_px": 100.0, "cap": 2.0, "log_weight": 1.0}}]}}))
    out = tmp_path / "run"
    rc = cli.main(["train", "--algo", "ppo", "--env", ENV, "--n-envs", "32", "--vec", "native", "-n", "512",
                   "--config", str(cfg), "--out", str(out), "--eval-freq", "256", "--eval-episodes", "1",
                   "--no-progress"])
    assert rc == 0 and (out / "model.zip").is_file()
    assert yaml.safe_load((out / "config.yaml").read_text())["run"]["vec"] == "native"


def test_native_vec_env_is_a_vec_env() -> None:
    from stable_baselines3.common.vec_env import VecEnv

    assert issubclass(NativeVecEnv, VecEnv)
