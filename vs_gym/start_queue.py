"""Upcoming episode starts of a batch of sub-envs, sampled ahead in large batches (the native batch's resets).

In the native batch a sub-env's generator is used for its starts only (feature noise has its own), so the ``k``-th
start of sub-env ``i`` is the ``k``-th one its sampler accepts from the generator seeded with its seed, whatever the
episodes in between did: the ``k``-th start of ``gym.make(...)`` reset ``k`` times from that seed (without feature
noise, which single envs draw from the same generator). So starts can be sampled before they are needed, in order,
many sub-envs at once: a sampling call (one compiled kernel, :meth:`vs_gym.core.task.TaskCore.sample`) has a
fixed cost besides its cost per start, and with random actions ~5 % of 4096 sub-envs reset at every step
(``benchmarks/vector_throughput.py --profile`` prints both); sampled ahead, the fixed cost is paid every few steps.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]
#: ``sample(rows) -> (starts (len(rows), 4, 4), ok (len(rows),))``: each row's next start from its own generator;
#: ``ok`` False where that start could not be sampled (its draws are used up, as in the single env's failed reset)
Sampler = Callable[[NDArray[np.int64]], tuple[Array, NDArray[np.bool_]]]


class StartQueue:
    """Per sub-env, up to ``depth`` upcoming starts ``(4, 4)``, each a start or a failure to sample one.

    :meth:`take` returns each row's next start. It refills first when a row asked for has none left, or when at
    least ``threshold`` sub-envs hold fewer than ``depth``: one sampling call then adds the next start of every
    sub-env below ``depth`` (so each sub-env's starts are sampled in order, and every call is a large batch).
    ``failure`` says why a start could not be sampled, in the error :meth:`take` raises."""

    def __init__(self, num_envs: int, sample: Sampler, depth: int = 4, threshold: int | None = None,
                 failure: str = "no start could be sampled") -> None:
        if depth < 1:
            raise ValueError(f"depth={depth!r} must be >= 1")
        self.num_envs, self.depth, self._sample, self.failure = int(num_envs), int(depth), sample, failure
        self.threshold = max(1, self.num_envs // 2) if threshold is None else int(threshold)
        self._q = np.empty((self.num_envs, self.depth, 4, 4))
        self._ok = np.ones((self.num_envs, self.depth), dtype=bool)
        self._count = np.zeros(self.num_envs, dtype=np.int64)

    def clear(self, rows: NDArray[np.int64] | None = None) -> None:
        """Forget the sampled-ahead starts of ``rows`` (all if None): their generators were re-seeded."""
        self._count[slice(None) if rows is None else rows] = 0

    def take(self, rows: NDArray[np.int64]) -> Array:
        """The next start of each of ``rows`` (distinct indices), ``(len(rows), 4, 4)``.

        Where a row's next start could not be sampled, RuntimeError names those rows and consumes their failed
        starts only (a later call goes on with their next ones, as a single env's reset after a failed one does);
        the other rows keep theirs, so nothing else changes."""
        rows = np.asarray(rows, dtype=np.int64)
        count = self._count
        if (count[rows] == 0).any() or int(np.count_nonzero(count < self.depth)) >= self.threshold:
            self._refill()
        bad = ~self._ok[rows, 0]
        if bad.any():
            self._pop(rows[bad])
            raise RuntimeError(f"sub-envs {rows[bad].tolist()} cannot be reset: {self.failure}")
        out = self._q[rows, 0]
        self._pop(rows)
        return out

    def _pop(self, rows: NDArray[np.int64]) -> None:
        if self.depth > 1:
            self._q[rows, :-1] = self._q[rows, 1:]
            self._ok[rows, :-1] = self._ok[rows, 1:]
        self._count[rows] -= 1

    def _refill(self) -> None:
        """Sample the next start of every sub-env below ``depth`` (one call)."""
        rows = np.flatnonzero(self._count < self.depth)
        if not rows.size:
            return
        starts, ok = self._sample(rows)
        slot = self._count[rows]
        self._q[rows, slot] = starts
        self._ok[rows, slot] = ok
        self._count[rows] += 1
