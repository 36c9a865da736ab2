"""Starts of the native batch (issue #11): the samplers' batched draws, and starts sampled ahead in bulk
(:class:`vs_gym.start_queue.StartQueue`) that equal the single env's starts whatever the order of resets."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import numpy as np
import pytest

from vs_gym.env import VisualServoEnv
from vs_gym.scenarios import load_scenario
from vs_gym.start_queue import StartQueue


@pytest.mark.parametrize("scenario", ["pointsface", "circlepoint", "threespheres", "pointsface-hard",
                                      "threespheres-hard"])
def test_batched_draws_consume_and_map_as_candidates(scenario: str) -> None:
    """``draw_batch`` leaves each generator where ``candidates`` does, and ``poses_from`` of its draws are the
    valid ``candidates`` poses (both samplers, every tier's settings)."""
    sc = load_scenario(scenario)
    sampler, goal = sc.sampler, VisualServoEnv(robot="free", scenario=scenario).model.goal_pose
    batched = [np.random.default_rng(s) for s in range(20)]
    draws = sampler.draw_batch(batched)
    assert draws.shape[:2] == (20, sampler.batch)
    poses, valid = sampler.poses_from(draws, goal, sc.camera)
    for s in range(20):
        single = np.random.default_rng(s)
        cands = sampler.candidates(single, goal, sc.camera)
        np.testing.assert_allclose(poses[s][valid[s]], cands, rtol=0, atol=1e-12)
        assert single.random() == batched[s].random()  # the same next draw: the same amount consumed


class CountingSampler:
    """A deterministic stand-in for a batch's start sampler: row ``i``'s ``k``-th start holds ``(i, k)``."""

    def __init__(self, n: int, fail_at: int | None = None) -> None:
        self.next = np.zeros(n, dtype=np.int64)
        self.calls: list[int] = []
        self.fail_at = fail_at

    def __call__(self, rows: np.ndarray) -> np.ndarray:
        if self.fail_at is not None and len(self.calls) == self.fail_at:
            self.calls.append(-1)
            raise RuntimeError("could not sample")
        self.calls.append(len(rows))
        out = np.zeros((len(rows), 4, 4))
        out[:, 0, 0], out[:, 0, 1] = rows, self.next[rows]
        self.next[rows] += 1
        return out


def test_start_queue_returns_each_rows_starts_in_order_in_bulk() -> None:
    n, rng = 64, np.random.default_rng(0)
    sample = CountingSampler(n)
    q = StartQueue(n, sample)
    taken = np.zeros(n, dtype=np.int64)
    for _ in range(300):
        rows = np.flatnonzero(rng.random(n) < 0.05)
        out = q.take(rows)
        assert (out[:, 0, 0] == rows).all() and (out[:, 0, 1] == taken[rows]).all()  # row i's next start
        taken[rows] += 1
    assert taken.sum() > 900
    assert len(sample.calls) < taken.sum() / 8  # sampled in bulk, not once per reset
    assert np.median(sample.calls) >= q.threshold / 2


def test_start_queue_clear_and_failed_refill_leave_it_consistent() -> None:
    sample = CountingSampler(4, fail_at=2)
    q = StartQueue(4, sample, depth=2, threshold=1)
    assert q.take(np.arange(4))[:, 0, 1].tolist() == [0] * 4  # call 0
    assert q.take(np.array([0]))[:, 0, 1].tolist() == [1]  # call 1 gave every row its second start
    assert q.take(np.array([1]))[:, 0, 1].tolist() == [1]  # call 2 fails; row 1 still held a start
    with pytest.raises(RuntimeError, match=r"sub-envs \[0\] cannot be reset: could not sample"):
        q.take(np.array([0]))
    with pytest.raises(RuntimeError, match=r"sub-envs \[1\] cannot be reset"):
        q.take(np.array([2, 1]))  # nothing is taken: row 2 keeps its start
    assert q.take(np.array([2]))[:, 0, 1].tolist() == [1]
    sample.fail_at = None
    q.clear(np.array([0, 2]))  # re-seeded: they sample again, from the start of their sequences
    sample.next[[0, 2]] = 0
    assert q.take(np.array([2, 0]))[:, 0, 1].tolist() == [0, 0]
    assert q.take(np.array([3]))[:, 0, 1].tolist() == [1]
    with pytest.raises(RuntimeError, match="cannot be reset"):
        q.take(np.array([3]))
    with pytest.raises(ValueError, match="depth"):
        StartQueue(4, sample, depth=0)


def test_batch_starts_follow_each_generator_across_resets() -> None:
    """Consecutive starts of every sub-env (reset() without a seed, a partial re-seed, SB3-style reset_envs) equal
    those of single envs given the same calls, although the batch samples them ahead."""
    n, scenario = 6, "pointsface-hard"
    vec = gym.make_vec("vs_gym/PointsFace-v1", num_envs=n, vectorization_mode="vector_entry_point", robot="free",
                       scenario=scenario)
    singles = [gym.make("vs_gym/PointsFace-v1", robot="free", scenario=scenario) for _ in range(n)]

    def check(info: dict, rows: range | list[int], single_infos: list[dict]) -> None:
        for k in range(len(rows)):  # info arrays run over ``rows``
            np.testing.assert_allclose(info["target_pose_cam"][k], single_infos[k]["target_pose_cam"], atol=1e-12)

    _, info = vec.reset(seed=10)
    check(info, range(n), [singles[i].reset(seed=10 + i)[1] for i in range(n)])
    for _ in range(5):
        _, info = vec.reset()
        check(info, range(n), [s.reset()[1] for s in singles])
    _, info = vec.reset(seed=[None, 50, None, None, 7, None])
    check(info, range(n), [singles[i].reset(seed={1: 50, 4: 7}.get(i))[1] for i in range(n)])
    for rows in ([0, 3], [3], [1, 2, 5], [3, 4]):
        _, info = vec.unwrapped.reset_envs(np.array(rows))
        check(info, rows, [singles[i].reset()[1] for i in rows])


def test_unsamplable_starts_raise_and_change_nothing() -> None:
    """A start distribution that yields no acceptable start: reset raises (as the single env's), names the sub-envs,
    and leaves the batch un-reset."""
    sc = load_scenario("pointsface")
    sc = dataclasses.replace(sc, sampler=dataclasses.replace(sc.sampler, min_margin_px=1e4))
    with pytest.raises(RuntimeError, match="could not sample a valid initial pose"):
        gym.make("vs_gym/PointsFace-v1", robot="free", scenario=sc).reset(seed=0)
    vec = gym.make_vec("vs_gym/PointsFace-v1", num_envs=2, vectorization_mode="vector_entry_point", robot="free",
                       scenario=sc)
    with pytest.raises(RuntimeError, match=r"sub-envs \[0, 1\] cannot be reset: could not sample a valid initial"):
        vec.reset(seed=0)
    with pytest.raises(RuntimeError, match="call reset"):
        vec.step(np.zeros((2, 6)))
