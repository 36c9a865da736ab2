"""Failed resets leave the env needing a reset and change no random stream (single env and native batch), and the
batch's bad arguments are refused naming the value."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vs_gym  # noqa: F401
from vs_gym.env import VisualServoEnv
from vs_gym.geometry import make_pose

ID = "vs_gym/PointsFace-v2"


@pytest.mark.parametrize("seed", [-1, 1.5, "a", [1, 2], True])
def test_single_env_bad_seed_needs_a_reset_and_keeps_the_stream(seed: object) -> None:
    env = VisualServoEnv(robot="free")
    env.reset(seed=3)
    env.step(np.zeros(6))
    state = env.np_random.bit_generator.state
    with pytest.raises(ValueError, match="seed="):
        env.reset(seed=seed)
    assert env.np_random.bit_generator.state == state
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(6))
    ref = VisualServoEnv(robot="free")
    ref.reset(seed=3)
    ref.step(np.zeros(6))
    a, _ = env.reset()
    b, _ = ref.reset()
    assert np.array_equal(a["observation"], b["observation"])


def _batch(n: int = 4, **kw: object) -> gym.vector.VectorEnv:
    return gym.make_vec(ID, num_envs=n, vectorization_mode="vector_entry_point", robot="free", **kw)


def test_batch_reset_with_options_needs_a_reset() -> None:
    env = _batch()
    env.reset(seed=0)
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"initial_pose": np.eye(4)})
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((4, 6)))


@pytest.mark.parametrize("seed", [[0, 1, 2, -1], 1.5, [0, 1, 2, "x"], "7"])
def test_batch_bad_seeds_change_no_stream(seed: object) -> None:
    env, ref = _batch(), _batch()
    env.reset(seed=10)
    ref.reset(seed=10)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=seed)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros((4, 6)))
    a, _ = env.reset()
    b, _ = ref.reset()
    assert np.array_equal(a["observation"], b["observation"])


@pytest.mark.parametrize("rows", [[4], [], [-1], [0.5], [[0, 1]]])
def test_batch_reset_envs_refuses_bad_rows(rows: list) -> None:
    env = _batch().unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="reset_envs"):
        env.reset_envs(rows)


def test_batch_max_episode_steps_must_be_positive() -> None:
    from vs_gym.vector_env import VisualServoVectorEnv

    with pytest.raises(ValueError, match="max_episode_steps=0"):
        VisualServoVectorEnv(num_envs=2, max_episode_steps=0, robot="free")


def test_rendered_env_refuses_a_start_beyond_the_far_plane() -> None:
    env = VisualServoEnv(robot="free", obs_mode="pixels", image_size=(64, 48))
    far = env.camera.far
    with pytest.raises(ValueError, match="far plane"):
        env.reset(seed=0, options={"initial_pose": make_pose(np.eye(3), [0.0, 0.0, 2.0 * far])})
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(6))
    env.close()


@pytest.mark.parametrize("bad, match", [(np.nan, "NaN or inf"), (np.inf, "NaN or inf"), (2.0, r"\[-1, 1\]")])
def test_batch_bad_action_names_the_sub_env_and_changes_nothing(bad: float, match: str) -> None:
    env = _batch(5)
    env.reset(seed=0)
    a = np.zeros((5, 6))
    a[3, 2] = bad
    with pytest.raises(ValueError, match=rf"(?s)sub-env.*\b3\b.*{match}|{match}.*sub-env.*\b3\b"):
        env.step(a)
    ref = _batch(5)
    ref.reset(seed=0)
    o1 = env.step(np.zeros((5, 6)))[0]
    o2 = ref.step(np.zeros((5, 6)))[0]
    assert np.array_equal(o1["observation"], o2["observation"])  # the refused step moved nothing
