"""The one place where seed ranges are assigned (README, "Seeds").

Every seeded run of the benchmark draws its reset seeds from one of these disjoint half-open ranges, so that no
number reported on a suite was tuned or selected on the same starts:

==============  ====================  =========================================================================
range           seeds                 used by
==============  ====================  =========================================================================
``training``    ``[0, 1000)``         ``vs-gym train --seed S``: the training envs reset with ``S + i``
``suite``       ``[1000, 10000)``     evaluation suites (``agents/suites/matrix.yaml``: ``seed`` .. ``seed+episodes-1``)
``validation``  ``[10000, 20000)``    training-time evaluation (``agents/learn/train.py``: eval env seed ``S + 10000``)
``tuning``      ``[100000, 200000)``  ``vs-gym tune`` (gain search of the analytic policies)
==============  ====================  =========================================================================

An explicit-start suite (``starts: file``) still resets episode ``i`` with ``seed + i`` (sensor noise, planners'
random restarts), so its ``seed`` lies in the suite range too.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SeedRange:
    """Half-open ``[start, stop)``."""

    name: str
    start: int
    stop: int

    def __contains__(self, seed: object) -> bool:
        return isinstance(seed, int) and self.start <= seed < self.stop

    def contains_range(self, seed: int, count: int) -> bool:
        return self.start <= seed and seed + count <= self.stop

    def overlaps(self, seed: int, count: int) -> bool:
        return seed < self.stop and seed + count > self.start


TRAINING = SeedRange("training", 0, 1_000)
SUITE = SeedRange("suite", 1_000, 10_000)
VALIDATION = SeedRange("validation", 10_000, 20_000)
TUNING = SeedRange("tuning", 100_000, 200_000)
RANGES: dict[str, SeedRange] = {r.name: r for r in (TRAINING, SUITE, VALIDATION, TUNING)}


def check_seed_range(seed: int, count: int, purpose: str) -> None:
    """ValueError unless ``seed .. seed+count-1`` lies inside the range of ``purpose`` (a key of :data:`RANGES`)
    and overlaps no other range."""
    if purpose not in RANGES:
        raise ValueError(f"unknown seed purpose {purpose!r}; one of {sorted(RANGES)}")
    if isinstance(seed, bool) or not isinstance(seed, int) or isinstance(count, bool) or not isinstance(count, int) \
            or count < 1:
        raise ValueError(f"seed range needs an integer seed and a positive count, got seed={seed!r} count={count!r}")
    own = RANGES[purpose]
    if not own.contains_range(seed, count):
        raise ValueError(f"{purpose} seeds {seed}..{seed + count - 1} leave the {purpose} range "
                         f"[{own.start}, {own.stop}) (agents/seeds.py)")
    for other in RANGES.values():
        if other is not own and other.overlaps(seed, count):
            raise ValueError(f"{purpose} seeds {seed}..{seed + count - 1} overlap the {other.name} range "
                             f"[{other.start}, {other.stop}) (agents/seeds.py)")


__all__ = ["RANGES", "SUITE", "SeedRange", "TRAINING", "TUNING", "VALIDATION", "check_seed_range"]
