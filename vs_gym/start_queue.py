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
    least ``threshold`` sub-envs hold fewer than ``depth``: every sub-env is then topped up to ``depth``, one
    sampling call per missing level (so a sub-env's starts are sampled in order)."""

    def __init__(self, num_envs: int, sample: Callable[[NDArray[np.int64]], Array], depth: int = 2,
                 threshold: int | None = None) -> None:
        if depth < 1:
            raise ValueError(f"depth={depth!r} must be >= 1")
        self.num_envs, self.depth, self._sample = int(num_envs), int(depth), sample
        self.threshold = max(1, self.num_envs // 4) if threshold is None else int(threshold)
        self._q = np.empty((self.num_envs, self.depth, 4, 4))
        self._count = np.zeros(self.num_envs, dtype=np.int64)

    def clear(self, rows: NDArray[np.int64] | None = None) -> None:
        """Forget the sampled-ahead starts of ``rows`` (all if None): their generators were re-seeded."""
        if rows is None:
            self._count[:] = 0
        else:
            self._count[rows] = 0

    def take(self, rows: NDArray[np.int64]) -> Array:
        """The next start of each of ``rows`` (distinct indices), ``(len(rows), 4, 4)``."""
        rows = np.asarray(rows, dtype=np.int64)
        count = self._count
        if (count[rows] == 0).any() or int(np.count_nonzero(count < self.depth)) >= self.threshold:
            self._refill()
        out = self._q[rows, 0]
        if self.depth > 1:
            self._q[rows, :-1] = self._q[rows, 1:]
        count[rows] -= 1
        return out

    def _refill(self) -> None:
        """Top every sub-env up to ``depth`` starts, level by level (the next start of each is sampled first)."""
        count = self._count
        while True:
            rows = np.flatnonzero(count < self.depth)
            if not rows.size:
                return
            self._q[rows, count[rows]] = self._sample(rows)
            count[rows] += 1
