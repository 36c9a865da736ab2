"""Training splits: what ``vs-gym train --tier T`` trains on (docs/agents.md, "Training protocol").

A tier's training split is its suite (``<env>-<robot>-<tier>``, a cell of ``agents/suites/matrix.yaml``) with the
suite's starts replaced by starts from the same distribution or the same selection procedure, drawn from the training
seed range (:data:`agents.seeds.TRAINING`), never a suite's:

* a **seeded** suite (easy, robust, PointsFace hard, the Panda's occluded): the same env kwargs and ``env_wrapper``;
  the training envs reset with the training seeds ``S + i`` (``vs-gym train --seed S``), so their starts are the
  scenario's own samples, as the suite's are with the suite seeds;
* an **explicit-start** suite (hard CirclePoint/ThreeSpheres, the free occluded tier): a pool of starts selected by
  the suite's own script run on training candidates (``benchmarks/select_hard_starts.py --split train``,
  ``benchmarks/select_occluded_starts.py --split train``), ``agents/splits/starts/<suite>-train.json``; each reset
  draws one (:class:`StartPool` around single envs; the native batch's ``start_pool``, the same draws).

The validation curve of a run uses the validation split of the same tier: the validation seeds (``S + 10000``) and,
for an explicit-start tier, the pool ``agents/splits/starts/<suite>-validation.json`` (``--split validation``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

#: the tiers ``vs-gym train --tier`` trains on (the wide and rendered tiers have no training split of their own:
#: wide is the hard scenarios' distribution, rendered the easy/hard starts seen through pixels)
TRAIN_TIERS = ("easy", "hard", "occluded", "robust")
DEFAULT_TIER = "easy"
#: the training and validation pools of the explicit-start tiers (``agents/splits/starts/``)
SPLIT_DIR = Path(__file__).resolve().parents[1] / "splits"
#: the command that writes a missing pool, per tier
SELECT_COMMANDS = {"hard": "python3 benchmarks/select_hard_starts.py --env {env} --robot {robot} --split {split}",
                   "occluded": "python3 benchmarks/select_occluded_starts.py --env {env} --split {split}"}


@dataclass(frozen=True)
class TrainSplit:
    """One tier's training split: the suite it mirrors, its env kwargs and task wrappers, and where its starts come
    from (``train_starts`` / ``validation_starts``: pool files; None: the env's seeded starts)."""

    tier: str
    suite: str
    env_id: str
    env_kwargs: dict[str, Any]
    #: the suite's ``env_wrapper`` (the robust tier's gaps), innermost first: ``((dotted class, kwargs), ...)``
    env_wrapper: tuple[tuple[str, tuple[tuple[str, Any], ...]], ...] = ()
    train_starts: str | None = None
    validation_starts: str | None = None

    @property
    def seeded(self) -> bool:
        return self.train_starts is None

    def record(self) -> dict[str, Any]:
        """What a run's ``config.yaml`` records (``split``), paths relative to the checkout."""
        def rel(p: str | None) -> str | None:
            return None if p is None else f"agents/splits/starts/{Path(p).name}"
        return {"tier": self.tier, "suite": self.suite, "starts": "seeded" if self.seeded else "pool",
                "train_starts": rel(self.train_starts), "validation_starts": rel(self.validation_starts)}

    @property
    def batchable(self) -> bool:
        """Whether the native batch runs this split: no single-env wrappers (a pool is its ``start_pool``)."""
        return not self.env_wrapper

    def batch_kwargs(self, validation: bool = False) -> dict[str, Any]:
        """The native batch's keyword arguments for this split: ``start_pool`` (the pool's poses) for an
        explicit-start tier, else none (:class:`vs_gym.vector_env.VisualServoVectorEnv`)."""
        pool = self.validation_starts if validation else self.train_starts
        return {} if pool is None else {"start_pool": load_pool(pool)}

    def task_wrappers(self, validation: bool = False) -> list[tuple[type, dict[str, Any]]]:
        """``[(class, kwargs), ...]`` around ``gym.make``, innermost first: the start pool, then the suite's
        wrappers (which reseed from the reset seed the pool passes on)."""
        from agents.configfile import import_dotted

        out: list[tuple[type, dict[str, Any]]] = []
        pool = self.validation_starts if validation else self.train_starts
        if pool is not None:
            out.append((StartPool, {"starts": pool}))
        out += [(import_dotted(name), dict(kw)) for name, kw in self.env_wrapper]
        return out


def check_tier(tier: Any) -> str:
    """``tier`` if it is one of :data:`TRAIN_TIERS`, else a one-line ValueError."""
    if tier not in TRAIN_TIERS:
        raise ValueError(f"unknown tier {tier!r}; --tier is one of {', '.join(TRAIN_TIERS)}")
    return str(tier)


def train_split(env_id: str, tier: str = DEFAULT_TIER, robot: str = "free") -> TrainSplit:
    """The training split of ``tier`` for ``env_id`` and ``robot`` (module docstring). ValueError for an unknown
    tier or a tier without a suite for this robot; FileNotFoundError (naming the command that writes it) for a
    missing pool."""
    from agents.bench.suites import available_suites, load_suite
    from agents.learn.zoo import env_short

    check_tier(tier)
    name = f"{env_short(env_id)}-{robot}-{tier}"
    if tier == DEFAULT_TIER:  # the scenario's own seeded starts, whatever the kwargs (vs-gym train as before)
        return TrainSplit(tier=tier, suite=name, env_id=env_id, env_kwargs={})
    shipped = available_suites()
    if name not in shipped:
        prefix = f"{env_short(env_id)}-{robot}-"
        have = sorted(n[len(prefix):] for n in shipped if n.startswith(prefix) and n[len(prefix):] in TRAIN_TIERS)
        raise ValueError(f"--tier {tier}: no suite {name} to train for ({env_id}, robot {robot}); tiers with one: "
                         f"{', '.join(have) or 'none'}")
    suite = load_suite(name)
    pools: dict[str, str | None] = {"train": None, "validation": None}
    if suite.starts is not None:
        for split in pools:
            path = SPLIT_DIR / "starts" / f"{name}-{split}.json"
            if not path.is_file():
                cmd = SELECT_COMMANDS.get(tier, "the tier's selection script with --split {split}").format(
                    env=env_short(env_id), robot=robot, split=split)
                raise FileNotFoundError(f"--tier {tier}: the {split} pool {path} of {name} does not exist; write it "
                                        f"with: {cmd}")
            pools[split] = str(path)
    kw = {k: v for k, v in suite.env_kwargs.items()}
    return TrainSplit(tier=tier, suite=name, env_id=suite.env_id, env_kwargs=kw, env_wrapper=suite.env_wrapper,
                      train_starts=pools["train"], validation_starts=pools["validation"])


def load_pool(path: str | Path) -> list[np.ndarray]:
    """The initial poses ``cTo`` of a pool file (the suites' starts-file format, checked the same way)."""
    from agents.bench.suites import _load_starts

    p = Path(path).resolve()
    return [x.copy() for x in _load_starts(str(p), p.stat().st_mtime_ns)[0]]


class StartPool(gym.Wrapper):
    """Each reset starts from a pose drawn uniformly from a pool (``starts``: a starts file, or a list of 4x4
    ``cTo``), with ``options={"initial_pose": cTo}``.

    The draw uses the env's own generator (``env.unwrapped.np_random``): ``reset(seed=s)`` seeds it with ``s``
    first (as the env's reset would), draws, and resets the env with that seed's generator as it stands, so the
    draws are a pure function of the seed sequence. A reset given its own ``initial_pose`` keeps it."""

    def __init__(self, env: gym.Env, starts: str | Path | list[Any]) -> None:
        super().__init__(env)
        if isinstance(starts, (str, Path)):
            self.starts = load_pool(starts)
            self.source = str(starts)
        else:
            self.starts = [np.asarray(s, dtype=float) for s in starts]
            self.source = "<list>"
        if not self.starts:
            raise ValueError("StartPool: the pool holds no starts")
        self.last_index: int | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        options = dict(options or {})
        if "initial_pose" in options:
            self.last_index = None
            return self.env.reset(seed=seed, options=options)
        u = self.env.unwrapped
        if seed is not None:
            from gymnasium.utils import seeding

            u._np_random, u._np_random_seed = seeding.np_random(seed)
        i = int(u.np_random.integers(len(self.starts)))
        self.last_index = i
        options["initial_pose"] = self.starts[i].copy()
        obs, info = self.env.reset(seed=None, options=options)  # the env's generator as drawn from
        info["start_index"] = i
        return obs, info


__all__ = ["DEFAULT_TIER", "SPLIT_DIR", "StartPool", "TRAIN_TIERS", "TrainSplit", "check_tier", "load_pool",
           "train_split"]
