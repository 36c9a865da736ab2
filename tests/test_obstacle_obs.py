"""``obstacle_obs=True``: the scenario's obstacles in the camera frame, single env and native batch alike."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vs_gym  # noqa: F401  (registers the ids)
from vs_gym.geometry import inv_pose
from vs_gym.obstacles import MAX_OBSTACLES, OBSTACLE_FIELDS

ID = "vs_gym/PointsFace-v2"


def _independent(obstacles, cTo: np.ndarray) -> np.ndarray:
    """Row by row from the camera's pose in the target frame ``oTc = [Rc, c]``: a target point ``p`` is
    ``Rc^T (p - c)`` in the camera frame, a target axis ``e`` is ``Rc^T e`` (no use of ``cTo`` itself)."""
    oTc = inv_pose(cTo)
    Rc, c = oTc[:3, :3], oTc[:3, 3]
    rows = np.zeros((MAX_OBSTACLES, len(OBSTACLE_FIELDS)))
    for k, ob in enumerate(obstacles):
        centre = Rc.T @ (ob.position - c)
        half = 0.5 * ob.size if ob.shape == "box" else np.full(3, ob.radius)
        rows[k] = [1, ob.shape != "box", *centre, *half, *(Rc.T @ [1.0, 0, 0]), *(Rc.T @ [0, 1.0, 0])]
    return rows


@pytest.mark.parametrize("scenario", ["pointsface-occluded", "threespheres-occluded"])
def test_obstacles_in_the_camera_frame_single_and_batch(scenario: str) -> None:
    env = gym.make(ID, robot="free", scenario=scenario, obstacle_obs=True)
    vec = gym.make_vec(ID, num_envs=3, vectorization_mode="vector_entry_point", robot="free", scenario=scenario,
                       obstacle_obs=True)
    obs, info = env.reset(seed=7)
    vobs, vinfo = vec.reset(seed=7)
    assert env.observation_space["obstacles"].shape == (MAX_OBSTACLES, len(OBSTACLE_FIELDS))
    assert env.observation_space.contains(obs)
    rng = np.random.default_rng(1)
    for _ in range(5):
        u = env.unwrapped
        expect = _independent(u.scenario.obstacles, info["target_pose_cam"])
        assert np.allclose(obs["obstacles"], expect, atol=1e-6)
        assert not obs["obstacles"][len(u.scenario.obstacles):].any()  # padding rows are zero
        assert np.array_equal(vobs["obstacles"][0], obs["obstacles"])  # the batch's row 0 is the same env
        a = rng.uniform(-0.2, 0.2, 6).astype(np.float32)
        obs, _, term, trunc, info = env.step(a)
        vobs, *_ = vec.step(np.tile(a, (3, 1)))
        if term or trunc:
            break


def test_obstacle_obs_is_off_by_default_and_validated() -> None:
    assert "obstacles" not in gym.make(ID, robot="free").observation_space.spaces
    with pytest.raises(ValueError, match="obstacle_obs"):
        gym.make(ID, robot="free", obstacle_obs="yes")
    obs, _ = gym.make(ID, robot="free", obstacle_obs=True).reset(seed=0)  # no obstacles: all padding
    assert obs["obstacles"].shape == (MAX_OBSTACLES, len(OBSTACLE_FIELDS)) and not obs["obstacles"].any()
