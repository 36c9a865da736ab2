"""Upcoming episode starts of a batch of sub-envs, sampled ahead in large batches (the native batch's resets).

A sub-env's starts depend only on its own generator: the ``k``-th start of sub-env ``i`` is the ``k``-th one its
sampler accepts from ``np_random`` seeded with its seed, whatever the episodes in between did. So they can be sampled
before they are needed, in order, many sub-envs at once: one sampling call costs about a millisecond of fixed numpy
overhead plus a few microseconds per start, and with random actions ~4 % of 4096 sub-envs reset at every step.
Sampling each step's few resets alone was most of the batch's step time (issue #11); sampled ahead, the fixed cost
is paid every few steps instead of every step, and the starts are the same.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


class StartQueue:
    """Per sub-env, up to ``depth`` starts ``(4, 4)`` sampled ahead by ``sample(rows) -> (len(rows), 4, 4)``, which
    must draw each row's next start from that row's generator.

    :meth:`take` returns each row's next start. It refills first when a row asked for has none left, or when at
    least ``threshold`` sub-envs hold fewer than ``depth``: one sampling call then adds the next start of every
    sub-env below ``depth`` (so each sub-env's starts are sampled in order, and every call is a large batch).

    If a sampling call fails, the sub-envs it was for keep the starts they hold and raise that error when they
    need one more (as the single env raises at the reset whose sampling fails), until :meth:`clear` (re-seeding).
    """

    def __init__(self, num_envs: int, sample: Callable[[NDArray[np.int64]], Array], depth: int = 4,
                 threshold: int | None = None) -> None:
        if depth < 1:
            raise ValueError(f"depth={depth!r} must be >= 1")
        self.num_envs, self.depth, self._sample = int(num_envs), int(depth), sample
        self.threshold = max(1, self.num_envs // 2) if threshold is None else int(threshold)
        self._q = np.empty((self.num_envs, self.depth, 4, 4))
        self._count = np.zeros(self.num_envs, dtype=np.int64)
        self._failed = np.zeros(self.num_envs, dtype=bool)
        self._error: Exception | None = None

    def clear(self, rows: NDArray[np.int64] | None = None) -> None:
        """Forget the sampled-ahead starts (and failures) of ``rows`` (all if None): their generators were
        re-seeded."""
        sel = slice(None) if rows is None else rows
        self._count[sel] = 0
        self._failed[sel] = False

    def take(self, rows: NDArray[np.int64]) -> Array:
        """The next start of each of ``rows`` (distinct indices), ``(len(rows), 4, 4)``. Nothing is taken if one
        of them cannot be sampled (the error is raised)."""
        rows = np.asarray(rows, dtype=np.int64)
        count = self._count
        if (count[rows] == 0).any() or int(np.count_nonzero(count < self.depth)) >= self.threshold:
            self._refill()
        empty = rows[count[rows] == 0]
        if empty.size:
            raise RuntimeError(f"sub-envs {empty.tolist()} cannot be reset: {self._error}") from self._error
        out = self._q[rows, 0]
        if self.depth > 1:
            self._q[rows, :-1] = self._q[rows, 1:]
        count[rows] -= 1
        return out

    def _refill(self) -> None:
        """Sample the next start of every sub-env below ``depth`` (one call)."""
        rows = np.flatnonzero((self._count < self.depth) & ~self._failed)
        if not rows.size:
            return
        try:
            starts = self._sample(rows)
        except Exception as e:  # noqa: BLE001 - re-raised by take() for the sub-envs that need a start
            self._failed[rows], self._error = True, e
            return
        self._q[rows, self._count[rows]] = starts
        self._count[rows] += 1
