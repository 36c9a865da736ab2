"""Starts of the native batch (issue #11): the samplers' batched draws, and starts sampled ahead in bulk
(:class:`vs_gym.start_queue.StartQueue`) that equal the single env's starts whatever the order of resets."""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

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
    """A deterministic stand-in for a batch's start sampler: row ``i``'s ``k``-th start holds ``(i, k)``; the
    ``(row, k)`` pairs in ``fail`` cannot be sampled."""

    def __init__(self, n: int, fail: set[tuple[int, int]] = frozenset()) -> None:
        self.next = np.zeros(n, dtype=np.int64)
        self.calls: list[int] = []
        self.fail = set(fail)

    def __call__(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        self.calls.append(len(rows))
        out = np.zeros((len(rows), 4, 4))
        out[:, 0, 0], out[:, 0, 1] = rows, self.next[rows]
        ok = np.array([(int(r), int(k)) not in self.fail for r, k in zip(rows, self.next[rows])], dtype=bool)
        self.next[rows] += 1
        return out, ok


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


def test_a_start_that_cannot_be_sampled_fails_its_row_only() -> None:
    """Only the rows whose next start failed raise; they use it up (their next call goes on, as a single env's
    reset after a failed one does); the other rows keep theirs; re-seeding (clear) starts a row again."""
    sample = CountingSampler(4, fail={(1, 1), (3, 0)})
    q = StartQueue(4, sample, depth=2, threshold=1, failure="could not sample")
    with pytest.raises(RuntimeError, match=r"sub-envs \[3\] cannot be reset: could not sample"):
        q.take(np.arange(4))
    assert q.take(np.arange(4))[:, 0, 1].tolist() == [0, 0, 0, 1]  # rows 0-2 kept their first start
    with pytest.raises(RuntimeError, match=r"sub-envs \[1\] cannot be reset"):
        q.take(np.array([0, 1, 2]))
    assert q.take(np.array([2, 1, 0]))[:, 0, 1].tolist() == [1, 2, 1]
    q.clear(np.array([2]))
    sample.next[2] = 0  # re-seeded: its sequence starts again
    assert q.take(np.array([2, 3]))[:, 0, 1].tolist() == [0, 2]
    with pytest.raises(ValueError, match="depth"):
        StartQueue(4, sample, depth=0)


def test_batch_starts_follow_each_generator_across_resets() -> None:
    """Consecutive starts of every sub-env (reset() without a seed, a partial re-seed, SB3-style reset_envs) equal
    those of single envs given the same calls, although the batch samples them ahead."""
    n, scenario = 6, "pointsface-hard"
    vec = gym.make_vec("vs_gym/PointsFace-v2", num_envs=n, vectorization_mode="vector_entry_point", robot="free",
                       scenario=scenario)
    singles = [gym.make("vs_gym/PointsFace-v2", robot="free", scenario=scenario) for _ in range(n)]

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
        gym.make("vs_gym/PointsFace-v2", robot="free", scenario=sc).reset(seed=0)
    vec = gym.make_vec("vs_gym/PointsFace-v2", num_envs=2, vectorization_mode="vector_entry_point", robot="free",
                       scenario=sc)
    with pytest.raises(RuntimeError, match=r"sub-envs \[0, 1\] cannot be reset: could not sample a valid initial"):
        vec.reset(seed=0)
    with pytest.raises(RuntimeError, match="call reset"):
        vec.step(np.zeros((2, 6)))


def test_failed_starts_match_single_envs_row_by_row() -> None:
    """With 8 candidates allowed per start and a strict margin, some resets fail. Sub-env by sub-env, the batch's
    resets fail where the single env's do, for that sub-env only, and its next reset goes on as the single env's."""
    sc = load_scenario("pointsface")
    sc = dataclasses.replace(sc, sampler=dataclasses.replace(sc.sampler, min_margin_px=80.0))
    n = 8
    vec = gym.make_vec("vs_gym/PointsFace-v2", num_envs=n, vectorization_mode="vector_entry_point", robot="free",
                       scenario=sc).unwrapped
    vec._starts._sample = functools.partial(vec._sample_starts, max_tries=8)
    singles = [gym.make("vs_gym/PointsFace-v2", robot="free", scenario=sc).unwrapped for _ in range(n)]
    for s in singles:
        s._sample_initial_pose = functools.partial(s._sample_initial_pose, max_tries=8)

    def start(reset: Any) -> np.ndarray | None:
        try:
            return np.asarray(reset()[1]["target_pose_cam"])
        except RuntimeError:
            return None

    def all_start(base: int) -> list[np.ndarray] | None:
        firsts = [start(lambda s=s, i=i: s.reset(seed=base + i)) for i, s in enumerate(singles)]
        return None if any(f is None for f in firsts) else firsts

    base, firsts = next((b, f) for b in range(300, 600, n) if (f := all_start(b)) is not None)
    _, info = vec.reset(seed=base)
    np.testing.assert_allclose(info["target_pose_cam"], np.stack(firsts), atol=1e-12)
    outcomes = []
    for _ in range(10):
        for i in range(n):
            a, b = start(lambda i=i: vec.reset_envs(np.array([i]))), start(singles[i].reset)
            assert (a is None) == (b is None), i
            if a is not None:
                np.testing.assert_allclose(a[0], b, atol=1e-12)
            outcomes.append(a is None)
    assert 0 < sum(outcomes) < len(outcomes)  # both kinds happened
    with pytest.raises(ValueError, match="distinct"):
        vec.reset_envs(np.array([1, 1]))
