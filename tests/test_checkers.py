"""The README's checker advice: SB3's ``check_env`` passes on ``env.unwrapped`` for every id (it calls
``compute_reward`` on the env it is given, which the ``TimeLimit`` wrapper of ``gym.make`` does not forward)."""

from __future__ import annotations

import gymnasium as gym
import pytest

import vs_gym


@pytest.mark.parametrize("env_id", vs_gym.ENV_IDS)
def test_sb3_check_env_passes_on_the_unwrapped_env(env_id: str) -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id)
    try:
        sb3_checker.check_env(env.unwrapped, warn=False)
    finally:
        env.close()


def test_obs_mode_keys_are_as_documented() -> None:
    keys = {}
    for mode in ("features", "pixels", "features+pixels"):
        env = gym.make("vs_gym/PointsFace-v2", robot="free", obs_mode=mode, image_size=(32, 32))
        obs, _ = env.reset(seed=0)
        assert set(obs) == set(env.observation_space.spaces)
        keys[mode] = sorted(obs)
        env.close()
    assert keys == {"features": ["achieved_goal", "desired_goal", "observation"],
                    "pixels": ["achieved_goal", "desired_goal", "pixels"],
                    "features+pixels": ["achieved_goal", "desired_goal", "observation", "pixels"]}
