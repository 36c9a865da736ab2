"""Evaluation suites: the suite type, its YAML loader and the starts files it may name.

A suite (a YAML file; the shipped ones are the cells of ``agents/suites/matrix.yaml``, :func:`suite_matrix`) names
``env_id``, ``env_kwargs`` (which may name a ``scenario``) and either a seed range (``seed``, ``episodes``: the starts
are the env's own samples after ``reset(seed=seed+i)``) or an explicit list of starts (``starts: file.json|file.npz``,
relative to the suite file: 4x4 ``initial_pose`` matrices ``cTo``, optionally with ``goal_pose``). Either way episode
``i`` resets with ``seed + i`` and ``options={"initial_pose": cTo}`` (plus ``goal_pose``), so every policy sees the
same starts, and every episode record carries its ``initial_pose``: it can be replayed alone.
:func:`agents.bench.episodes.evaluate_policy` is a pure function of (suite, policy): same inputs, same outputs (up to
the measured compute time).
"""

from __future__ import annotations

import copy
import difflib
import functools
import json
import re
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import vs_gym
from agents.configfile import env_wrappers, import_dotted, read_mapping
from agents.learn.zoo import env_short
from agents.seeds import SUITE
from vs_gym.certificates import validate_suite_starts
from vs_gym.env import ROBOTS
from vs_gym.geometry import as_rigid_pose
from vs_gym.scenarios import ScenarioError, load_scenario
from vs_gym.schema import (
    at,
    build,
    items,
    keys_of,
    mapping,
    non_negative_int,
    optional,
    positive_int,
    refused,
    section,
    spec,
    text,
    values,
)

#: the shipped suites' folder: their matrix (:data:`MATRIX`) and explicit starts (``starts/``)
SUITE_DIR = Path(__file__).resolve().parents[1] / "suites"
#: difficulty tiers, in leaderboard order; a suite's tier is its ``tier`` key, else the last ``-`` part of its name
#: when that is a tier (``pointsface-free-hard``), else ``easy``
TIERS = ("easy", "hard", "occluded", "wide", "robust", "rendered")
_SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")


@dataclass(frozen=True)
class Suite:
    """A fixed evaluation set: env id and kwargs, base seed, episode count, optionally an explicit starts file."""

    name: str
    env_id: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    episodes: int = 50
    max_steps: int | None = None
    description: str = ""
    starts: str | None = None  # resolved path of the starts file (.json/.npz); None: seeded env samples
    tier: str = ""
    #: wrappers around the env, innermost first: ``((dotted class, kwargs), ...)`` (the robust tier's gaps)
    env_wrapper: tuple[tuple[str, tuple[tuple[str, Any], ...]], ...] = ()

    @property
    def robot(self) -> str:
        return str(self.env_kwargs.get("robot", "panda"))

    @property
    def tier_name(self) -> str:
        if self.tier:
            return self.tier
        last = self.name.rsplit("-", 1)[-1]
        return last if last in TIERS else "easy"

    @property
    def certified(self) -> bool | None:
        """For an occluded suite, whether every start carries a checked certificate (the free camera's explicit
        starts, validated on load); False for the Panda's seeded occluded starts (no certificate covers the arm's
        reachability and link occlusion); None for other tiers."""
        if self.tier_name != "occluded":
            return None
        return self.starts is not None and self.robot == "free"

    @property
    def agent_tier(self) -> str | None:
        """The tier whose shipped agent ``zoo:ALGO`` plays here (:func:`agents.learn.zoo.zoo_path`): the suite's
        tier; a rendered suite's base tier (``pointsface-free-hard-rendered``: hard); None (the plain agent) for
        the easy and wide tiers."""
        tier = self.tier_name
        if tier == "rendered":
            parts = self.name.rsplit("-", 2)
            tier = parts[-2] if len(parts) == 3 and parts[-2] in TIERS else "easy"
        return None if tier in ("easy", "wide") else tier


def _env_id(v: Any) -> str:
    if not isinstance(v, str) or v not in gym.registry:
        raise ValueError(f"{v!r} is not a registered env id")
    return v


def _tier(v: Any) -> str:
    if v != "" and v not in TIERS:
        raise ValueError(f"{v!r} is not one of {list(TIERS)}")
    return str(v)


@dataclass(frozen=True)
class SuiteConfig:
    """The schema of a suite YAML (or a cell of the matrix) as written, before :func:`load_suite` resolves its
    files: the module docstring says what each key means."""

    env_id: str = spec(_env_id)
    name: str | None = spec(optional(text), default=None)  # default: the file's stem
    description: str = spec(text, default="")
    env_kwargs: dict[str, Any] = spec(mapping, default_factory=dict)
    seed: int = spec(non_negative_int, default=0)
    episodes: int | None = spec(optional(positive_int), default=None)  # default: the starts file's count, else 50
    max_steps: int | None = spec(optional(positive_int), default=None)
    starts: str | None = spec(optional(text), default=None)  # a .json or .npz file beside the suite
    tier: str = spec(_tier, default="")
    env_wrapper: Any = None  # checked by agents.configfile.env_wrappers


#: the shipped suites' matrix (env x robot x tier; :func:`suite_matrix`)
MATRIX = SUITE_DIR / "matrix.yaml"


@dataclass(frozen=True)
class MatrixDefaults:
    """What a seeded cell gets unless it says otherwise."""

    seed: int = spec(non_negative_int, default=SUITE.start)
    episodes: int = spec(positive_int, default=50)


@dataclass(frozen=True)
class MatrixEnv:
    """One env's row of the matrix: its id, title, the cells it has (``CELL`` or ``CELL-rendered``) and its
    overrides per cell."""

    env_id: str = spec(_env_id)
    title: str | None = spec(optional(text), default=None)
    suites: tuple[str, ...] = spec(items(text), default=())
    override: dict[str, Any] = spec(values(mapping), default_factory=dict)


@dataclass(frozen=True)
class MatrixFile:
    """The schema of ``agents/suites/matrix.yaml``: the cells (robot-tier rules, each with a suite YAML's keys),
    the rendered variant's extra keys, and the envs."""

    defaults: MatrixDefaults = spec(section(MatrixDefaults), default_factory=MatrixDefaults)
    cells: dict[str, Any] = spec(values(mapping), default_factory=dict)
    rendered: dict[str, Any] = spec(mapping, default_factory=dict)
    envs: dict[str, MatrixEnv] = spec(values(section(MatrixEnv)), default_factory=dict)


def _fill(value: Any, fields: dict[str, str]) -> Any:
    """``value`` with ``{env}``, ``{title}``, ``{base}`` filled in its strings (mappings and lists recursed)."""
    if isinstance(value, str):
        return value.format(**fields)
    if isinstance(value, dict):
        return {k: _fill(v, fields) for k, v in value.items()}
    if isinstance(value, list):
        return [_fill(v, fields) for v in value]
    return value


def _cell_of(name: str, cells: dict[str, Any]) -> str:
    """The base cell of a matrix entry ``CELL`` or ``CELL-rendered`` (ValueError naming the cells otherwise)."""
    base, _, variant = name.partition("-rendered")
    if base not in cells or variant:
        raise ValueError(f"{name!r} is not a cell of {sorted(cells)} (or CELL-rendered)")
    return base


def _overrides(entry: MatrixEnv, cells: dict[str, Any]) -> None:
    unknown = sorted(set(entry.override) - set(cells))
    if unknown:
        raise ValueError(f"names cells {unknown} not in cells {sorted(cells)}")


@functools.lru_cache(maxsize=4)
def _matrix(path: str, mtime_ns: int) -> dict[str, dict[str, Any]]:
    where = f"suite matrix {path}"
    _, data = read_mapping(path, SUITE_DIR, "suite matrix", "suite matrix", keys_of(MatrixFile), lambda: [],
                           ", ".join(keys_of(MatrixFile)))
    m = build(MatrixFile, data, where)
    out: dict[str, dict[str, Any]] = {}
    with refused(where):
        for env, row in m.envs.items():
            at(f"envs.{env}.override", _overrides, row, m.cells)
            fields = {"env": env, "title": str(row.title or env)}
            for i, cell in enumerate(row.suites):
                base = at(f"envs.{env}.suites[{i}]", _cell_of, cell, m.cells)
                entry = {"env_id": row.env_id, **_fill({**m.cells[base], **row.override.get(base, {})}, fields)}
                if entry.get("starts") is None:
                    entry.pop("starts", None)
                    entry.setdefault("episodes", m.defaults.episodes)
                entry.setdefault("seed", m.defaults.seed)
                if cell != base:
                    extra = _fill(m.rendered, {**fields, "base": entry.get("description", "")})
                    entry = {**entry, **extra, "env_kwargs": {**entry.get("env_kwargs", {}),
                                                              **extra.get("env_kwargs", {})}}
                name = f"{env}-{cell}"
                out[name] = {"name": name, **entry}
    return out


def suite_matrix() -> dict[str, dict[str, Any]]:
    """The shipped suites (:data:`MATRIX`): name -> its mapping, with the keys of a suite YAML (``starts``
    relative to :data:`SUITE_DIR`; a copy: the parsed matrix is cached); ValueError naming the matrix file and key
    on a malformed matrix."""
    return copy.deepcopy(_matrix(str(MATRIX), MATRIX.stat().st_mtime_ns))


def available_suites() -> list[str]:
    """Names of the shipped suites (:data:`MATRIX`)."""
    return sorted(suite_matrix())


def check_name(name: str, what: str = "suite name") -> str:
    """``name`` if it is a plain file name (letters, digits, ``_ . + -``; no path components), else ValueError: a
    name becomes a file or folder name under an output directory and must not escape it."""
    if not isinstance(name, str) or not _SAFE_NAME.fullmatch(name) or ".." in name:
        raise ValueError(f"{what} {name!r} must be a plain file name (letters, digits, _ . + -; no '/' or '..')")
    return name


def load_suite(path: str | Path) -> Suite:
    """Read and validate a suite YAML, or a shipped suite by name (:data:`MATRIX`): FileNotFoundError (naming
    the shipped suites) when there is no such file or its starts file is missing, ValueError (ScenarioError for a
    bad scenario) with the file name and the key on any other problem."""

    # a shipped suite by name (e.g. "pointsface-free-easy": a cell of the matrix) or a path
    shipped = suite_matrix() if isinstance(path, str) and not Path(path).is_file() else {}
    if path in shipped:
        path, data = MATRIX, shipped[path]
    else:
        path, data = read_mapping(path, SUITE_DIR, "suite", "suite file", None, available_suites,
                                  "env_id, env_kwargs, seed, episodes")

    where = f"suite {path}"
    cfg = build(SuiteConfig, data, where)
    env_id, kw = cfg.env_id, cfg.env_kwargs
    if "scenario" in kw:
        sc = kw["scenario"]
        if isinstance(sc, str) and Path(sc).suffix in (".yaml", ".yml") and not Path(sc).is_absolute() \
                and (path.parent / sc).is_file():
            kw = {**kw, "scenario": str((path.parent / sc).resolve())}  # a scenario file beside the suite

        try:
            load_scenario(kw["scenario"])
        except ScenarioError as e:
            raise ScenarioError(f"{where}: env_kwargs.scenario: {e}") from e
    name = path.stem if cfg.name is None else cfg.name
    try:
        check_name(name)
    except ValueError as e:
        raise ValueError(f"{where}: name: {e}") from e
    starts = None
    n_starts = None
    if cfg.starts is not None:
        sp = (path.parent / cfg.starts).resolve()
        if not sp.is_file():
            raise FileNotFoundError(f"{where}: starts file {sp} does not exist")
        starts = str(sp)
        n_starts = len(_load_starts(starts, sp.stat().st_mtime_ns)[0])
    episodes = cfg.episodes if cfg.episodes is not None else (n_starts if n_starts is not None else Suite.episodes)
    if n_starts is not None and episodes > n_starts:
        raise ValueError(f"{where}: episodes {episodes} exceeds the {n_starts} starts in {starts}")
    try:
        wrappers = tuple((f"{cls.__module__}.{cls.__qualname__}", tuple(sorted(kwargs.items())))
                         for cls, kwargs in env_wrappers(cfg.env_wrapper))
    except (ValueError, TypeError) as e:
        raise ValueError(f"{where}: env_wrapper: {e}") from None
    suite = Suite(name=name, env_id=env_id, env_kwargs=dict(kw), seed=cfg.seed, episodes=episodes,
                  max_steps=cfg.max_steps, description=cfg.description, starts=starts, tier=cfg.tier,
                  env_wrapper=wrappers)
    if starts is not None and suite.tier_name == "occluded" and suite.robot == "free":
        validate_suite_starts(starts, env_id, kw)  # every start certified (docs/visibility-planner.md)
    return suite


def _check_pose(p: Any, where: str) -> np.ndarray:
    """A start's pose, checked like every user-given pose (:func:`vs_gym.geometry.as_rigid_pose`)."""

    return as_rigid_pose(p, where)


@functools.lru_cache(maxsize=32)
def _load_starts(path: str, mtime_ns: int) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray | None, ...]]:
    """(initial poses, goal poses or None) of a starts file; ValueError naming the file and entry."""
    p = Path(path)
    inits: list[Any]
    goals: list[Any]
    if p.suffix == ".npz":
        try:
            with np.load(p, allow_pickle=False) as z:
                arrs = {k: z[k] for k in z.files}
        except (OSError, ValueError) as e:
            raise ValueError(f"starts file {p}: cannot read ({e})") from e
        unknown = set(arrs) - {"initial_pose", "goal_pose"}
        if "initial_pose" not in arrs or unknown:
            raise ValueError(f"starts file {p}: expected arrays initial_pose (N,4,4) [and goal_pose (N,4,4)], "
                             f"got {sorted(arrs)}")
        inits = list(arrs["initial_pose"]) if arrs["initial_pose"].ndim == 3 else [arrs["initial_pose"]]
        g = arrs.get("goal_pose")
        goals = [None] * len(inits) if g is None else (list(g) if g.ndim == 3 else [g] * len(inits))
        if len(goals) != len(inits):
            raise ValueError(f"starts file {p}: {len(goals)} goal_pose for {len(inits)} initial_pose")
    elif p.suffix == ".json":
        try:
            data = json.loads(p.read_text())
        except json.JSONDecodeError as e:
            raise ValueError(f"starts file {p}: not valid JSON ({e})") from e
        except RecursionError as e:
            raise ValueError(f"starts file {p}: nested too deeply to be a list of starts") from e
        if isinstance(data, dict):
            data = data.get("starts")
        if not isinstance(data, list):
            raise ValueError(f"starts file {p}: expected a list of starts (or {{\"starts\": [...]}})")
        inits, goals = [], []
        for i, e in enumerate(data):
            if isinstance(e, dict):
                if "initial_pose" not in e:
                    raise ValueError(f"starts file {p}: start {i} has no initial_pose")
                inits.append(e["initial_pose"])
                goals.append(e.get("goal_pose"))
            else:
                inits.append(e)
                goals.append(None)
    else:
        raise ValueError(f"starts file {p}: must be .json or .npz")
    if not inits:
        raise ValueError(f"starts file {p}: holds no starts")
    ini = tuple(_check_pose(x, f"starts file {p}: start {i} initial_pose") for i, x in enumerate(inits))
    gl = tuple(None if x is None else _check_pose(x, f"starts file {p}: start {i} goal_pose")
               for i, x in enumerate(goals))
    return ini, gl


def with_episodes(suite: Suite, episodes: int | None) -> Suite:
    """The suite's first ``episodes`` starts (``--episodes N``); the whole suite when None."""
    if episodes is None:
        return suite
    if isinstance(episodes, bool) or not isinstance(episodes, int) or not 1 <= episodes <= suite.episodes:
        raise ValueError(f"--episodes must be an integer in 1..{suite.episodes} (the suite {suite.name!r} has "
                         f"{suite.episodes} starts), got {episodes!r}")
    return replace(suite, episodes=episodes)


#: the robot of an ad-hoc suite (``vs-gym evaluate --env``) whose kwargs name none (that of ``vs-gym train``)
ADHOC_ROBOT = "free"


def make_suite(env_id: str, episodes: int = 50, seed: int = SUITE.start, env_kwargs: dict[str, Any] | None = None
               ) -> Suite:
    """An ad-hoc suite (``vs-gym evaluate --env ID``): ``episodes`` seeded starts from ``seed`` (default the start
    of the suites' seed range, :data:`agents.seeds.SUITE`), robot :data:`ADHOC_ROBOT` unless ``env_kwargs`` names
    one. ValueError for an unregistered env id, a non-positive count, a negative seed or an unknown robot."""

    if not isinstance(env_id, str) or env_id not in gym.registry:
        close = difflib.get_close_matches(str(env_id), vs_gym.ENV_IDS, n=1)
        raise ValueError(f"unknown env id {env_id!r}" + (f" (did you mean {close[0]!r}?)" if close else "")
                         + f"; known: {list(vs_gym.ENV_IDS)}")
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"--episodes must be a positive integer, got {episodes!r}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"--seed must be a non-negative integer, got {seed!r}")

    kw = {"robot": ADHOC_ROBOT, **(env_kwargs or {})}
    if kw["robot"] not in ROBOTS:
        raise ValueError(f"robot {kw['robot']!r} is not one of {list(ROBOTS)}")
    return Suite(name=f"{env_short(env_id)}-{kw['robot']}-s{seed}", env_id=env_id, env_kwargs=kw, seed=seed,
                 episodes=episodes)


def make_suite_env(suite: Suite, observation: dict[str, Any] | None = None) -> gym.Env:
    """The suite's env; ``observation``: what a policy observes through (:func:`agents.learn.zoo.observation_kwargs`,
    e.g. pixels), over the suite's kwargs (the task stays the suite's)."""

    kw = {} if suite.max_steps is None else {"max_episode_steps": suite.max_steps}
    env = gym.make(suite.env_id, **{**suite.env_kwargs, **(observation or {})}, **kw)
    for name, kwargs in suite.env_wrapper:  # checked by load_suite
        env = import_dotted(name)(env, **dict(kwargs))
    return env


def suite_starts(suite: Suite) -> list[np.ndarray]:
    """Initial poses ``cTo`` of the suite: the starts file's first ``episodes``, or ``info['target_pose_cam']``
    after ``reset(seed=seed+i)`` of a fresh env."""
    if suite.starts is not None:
        return [p.copy() for p in _load_starts(suite.starts, Path(suite.starts).stat().st_mtime_ns)[0][:suite.episodes]]
    return [p.copy() for p in _starts(suite.env_id, _freeze(suite.env_kwargs), suite.seed, suite.episodes)]


def suite_goals(suite: Suite) -> list[np.ndarray | None]:
    """Goal poses of the suite's episodes (None: the scenario's goal)."""
    if suite.starts is None:
        return [None] * suite.episodes
    goals = _load_starts(suite.starts, Path(suite.starts).stat().st_mtime_ns)[1][:suite.episodes]
    return [None if g is None else g.copy() for g in goals]


def _freeze(d: dict[str, Any]) -> tuple:
    return tuple(sorted((k, tuple(v) if isinstance(v, list) else v) for k, v in d.items()))


@functools.lru_cache(maxsize=32)
def _starts(env_id: str, kwargs: tuple, seed: int, episodes: int) -> tuple[np.ndarray, ...]:

    env = gym.make(env_id, **{k: list(v) if isinstance(v, tuple) else v for k, v in kwargs})
    try:
        poses = []
        for i in range(episodes):
            _, info = env.reset(seed=seed + i)
            poses.append(np.array(info["target_pose_cam"], dtype=float))
    finally:
        env.close()
    for p in poses:
        p.setflags(write=False)
    return tuple(poses)

