"""``vs-gym evaluate``: run one policy on a fixed suite of initial conditions.

A suite (``configs/suites/*.yaml``) names ``env_id``, ``env_kwargs`` (which may name a ``scenario``) and either a
seed range (``seed``, ``episodes``: the starts are the env's own samples after ``reset(seed=seed+i)``) or an explicit
list of starts (``starts: file.json|file.npz``, relative to the suite file: 4x4 ``initial_pose`` matrices ``cTo``,
optionally with ``goal_pose``). Either way episode ``i`` resets with ``seed + i`` and
``options={"initial_pose": cTo}`` (plus ``goal_pose``), so every policy sees the same starts, and every episode
record carries its ``initial_pose``: it can be replayed alone. :func:`evaluate_policy` is a pure function of
(suite, policy): same inputs, same outputs (up to the measured compute time).
"""

from __future__ import annotations

import contextlib
import csv
import functools
import io
import json
import math
import os
import re
import socket
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from agents.atomic import atomic_write
from agents.policyspec import PolicySpec, label_of
from agents.seeds import SUITE

try:
    import fcntl
except ImportError:  # not POSIX: the lock is the lock file's existence (O_EXCL), removed by hand after a crash
    fcntl = None  # type: ignore[assignment]

#: suite YAMLs shipped with the package (agents/suites links to configs/suites in a checkout)
SUITE_DIR = Path(__file__).resolve().parent / "suites"
OUTCOMES = ("success", "fov", "occlusion", "self_occlusion", "collision", "timeout")
EPISODE_FIELDS = (
    "episode", "seed", "outcome", "termination_reason", "success", "steps", "time_to_success_s", "initial_error_px",
    "final_error_px", "final_pose_error_m", "final_pose_error_rad", "path_length_m", "straight_line_m", "path_ratio",
    "min_fov_margin_px", "step_time_ms", "first_step_time_ms", "initial_pose", "goal_pose", "policy_info",
)
#: the episode fields that depend on the machine (measured compute time), not on the suite and policy
EPISODE_TIMING_FIELDS = ("step_time_ms", "first_step_time_ms", "step_times_ms")
#: a precise success: the episode succeeds and ends within these of the goal pose (camera centre, rotation)
PRECISE_POSE_M, PRECISE_POSE_DEG = 0.005, 1.0
#: difficulty tiers, in leaderboard order; a suite's tier is its ``tier`` key, else the last ``-`` part of its name
#: when that is a tier (``pointsface-free-hard``), else ``easy``
TIERS = ("easy", "hard", "occluded", "rendered")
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

    @property
    def robot(self) -> str:
        return str(self.env_kwargs.get("robot", "panda"))

    @property
    def tier_name(self) -> str:
        if self.tier:
            return self.tier
        last = self.name.rsplit("-", 1)[-1]
        return last if last in TIERS else "easy"


SUITE_KEYS = ("name", "description", "env_id", "env_kwargs", "seed", "episodes", "max_steps", "starts", "tier")


def available_suites() -> list[str]:
    """Names of the shipped suites (:data:`SUITE_DIR`)."""
    return sorted(q.stem for q in SUITE_DIR.glob("*.yaml"))


def check_name(name: str, what: str = "suite name") -> str:
    """``name`` if it is a plain file name (letters, digits, ``_ . + -``; no path components), else ValueError: a
    name becomes a file or folder name under an output directory and must not escape it."""
    if not isinstance(name, str) or not _SAFE_NAME.fullmatch(name) or ".." in name:
        raise ValueError(f"{what} {name!r} must be a plain file name (letters, digits, _ . + -; no '/' or '..')")
    return name


def load_suite(path: str | Path) -> Suite:
    """Read and validate a suite YAML, or a shipped suite by name (:data:`SUITE_DIR`): FileNotFoundError (naming
    the shipped suites) when there is no such file or its starts file is missing, ValueError (ScenarioError for a
    bad scenario) with the file name and the key on any other problem."""
    from agents.configfile import read_mapping

    # a shipped suite by name (e.g. "pointsface-free-easy") or a path
    path, data = read_mapping(path, SUITE_DIR, "suite", "suite file", sorted(SUITE_KEYS), available_suites,
                              "env_id, env_kwargs, seed, episodes")
    import vs_gym  # noqa: F401  (registers the ids)

    env_id = data.get("env_id")
    if not isinstance(env_id, str) or env_id not in gym.registry:
        raise ValueError(f"suite {path}: env_id {env_id!r} is not a registered env id")
    kw = data.get("env_kwargs") or {}
    if not isinstance(kw, dict):
        raise ValueError(f"suite {path}: env_kwargs must be a mapping, got {kw!r}")
    if "scenario" in kw:
        from vs_gym.scenarios import ScenarioError, load_scenario

        sc = kw["scenario"]
        if isinstance(sc, str) and Path(sc).suffix in (".yaml", ".yml") and not Path(sc).is_absolute() \
                and (path.parent / sc).is_file():
            kw = {**kw, "scenario": str((path.parent / sc).resolve())}  # a scenario file beside the suite

        try:
            load_scenario(kw["scenario"])
        except ScenarioError as e:
            raise ScenarioError(f"suite {path}: env_kwargs.scenario: {e}") from e
    name = data.get("name", path.stem)
    try:
        check_name(name)
    except ValueError as e:
        raise ValueError(f"suite {path}: name: {e}") from e
    tier = data.get("tier", "")
    if tier and tier not in TIERS:
        raise ValueError(f"suite {path}: tier {tier!r} is not one of {list(TIERS)}")
    starts = None
    n_starts = None
    if data.get("starts") is not None:
        if not isinstance(data["starts"], str):
            raise ValueError(f"suite {path}: starts must be a file name (.json or .npz), got {data['starts']!r}")
        sp = (path.parent / data["starts"]).resolve()
        if not sp.is_file():
            raise FileNotFoundError(f"suite {path}: starts file {sp} does not exist")
        starts = str(sp)
        n_starts = len(_load_starts(starts, sp.stat().st_mtime_ns)[0])
    if starts is not None and "occluded" in (tier or name) and kw.get("robot") == "free":
        from vs_gym.certificates import validate_suite_starts  # every start certified (docs/visibility-planner.md)

        validate_suite_starts(starts, env_id, kw)
    counts = {}
    for key in ("seed", "episodes"):
        default = n_starts if (key == "episodes" and n_starts is not None) else Suite.__dataclass_fields__[key].default
        v = counts[key] = data.get(key, default)
        if isinstance(v, bool) or not isinstance(v, int) or v < (1 if key == "episodes" else 0):
            raise ValueError(f"suite {path}: {key} must be a {'positive' if key == 'episodes' else 'non-negative'}"
                             f" integer, got {v!r}")
    if n_starts is not None and counts["episodes"] > n_starts:
        raise ValueError(f"suite {path}: episodes {counts['episodes']} exceeds the {n_starts} starts in {starts}")
    ms = data.get("max_steps")
    if ms is not None and (isinstance(ms, bool) or not isinstance(ms, int) or ms < 1):
        raise ValueError(f"suite {path}: max_steps must be a positive integer, got {ms!r}")
    return Suite(name=name, env_id=env_id, env_kwargs=dict(kw), seed=counts["seed"], episodes=counts["episodes"],
                 max_steps=ms, description=str(data.get("description", "")), starts=starts, tier=str(tier))


def _check_pose(p: Any, where: str) -> np.ndarray:
    """A start's pose, checked like every user-given pose (:func:`vs_gym.geometry.as_rigid_pose`)."""
    from vs_gym.geometry import as_rigid_pose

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
    import vs_gym
    from agents.zoo import env_short
    from vs_gym.env import ROBOTS

    if not isinstance(env_id, str) or env_id not in gym.registry:
        import difflib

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
    """The suite's env; ``observation``: what a policy observes through (:func:`agents.zoo.observation_kwargs`,
    e.g. pixels), over the suite's kwargs (the task stays the suite's)."""
    import vs_gym  # noqa: F401

    kw = {} if suite.max_steps is None else {"max_episode_steps": suite.max_steps}
    return gym.make(suite.env_id, **{**suite.env_kwargs, **(observation or {})}, **kw)


def policy_observation(spec: str, suite: Suite) -> dict[str, Any]:
    """The env keyword arguments the policy ``spec`` observes through (``{}`` for most). ValueError where they
    would change the suite's task: an ``image_size`` on a suite that measures its features in the rendered image."""
    from agents.zoo import observation_kwargs

    kw = observation_kwargs(spec, suite.env_id, suite.robot)
    size = kw.get("image_size")
    if size is not None and suite.env_kwargs.get("feature_source") == "rendered" \
            and tuple(suite.env_kwargs.get("image_size") or ()) != tuple(size):
        raise ValueError(f"{spec} observes {size[0]}x{size[1]} images, but suite {suite.name!r} measures its "
                         "features in the rendered image (feature_source='rendered'): another image size would "
                         "change the task")
    return kw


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
    import vs_gym  # noqa: F401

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


def camera_position(cTo: np.ndarray) -> np.ndarray:
    """Camera centre in the target frame: ``-R^T t`` of ``cTo``."""
    cTo = np.asarray(cTo, dtype=float)
    return -cTo[:3, :3].T @ cTo[:3, 3]


def keypoints_px(env: Any, cTo: np.ndarray) -> np.ndarray:
    """Image key points (k, 2) in pixels of the true pose ``cTo`` (conventions, 'Key points'); NaN if not imaged."""
    with np.errstate(all="ignore"):
        try:
            kp = env.camera.to_pixels(env.features.keypoints(env.features.project(np.asarray(cTo, dtype=float))))
        except (ValueError, FloatingPointError, np.linalg.LinAlgError):
            kp = None
    if kp is None or not np.all(np.isfinite(kp)):
        n = env.features.keypoints(env.model.desired_features).shape[0]
        return np.full((n, 2), np.nan)
    return kp


# ---------------------------------------------------------------------------------------------- policies
def policy_label(spec: str | PolicySpec) -> str:
    """A file-name-safe label of a policy spec (``runs/x/model.zip`` -> ``runs_x_model``; ``.json`` alike); see
    :func:`agents.policyspec.label_of` (also used for other names, e.g. suites)."""
    return spec.label if isinstance(spec, PolicySpec) else label_of(spec)


def make_policy(spec: str | PolicySpec, env: gym.Env, env_id: str, policy_kwargs: dict[str, Any] | None = None
                ) -> Any:
    """``NAME`` (``baselines.make``, with ``policy_kwargs``), ``PATH.zip``, ``PATH.json`` (a safe agent) or
    ``zoo:ALGO`` (:meth:`agents.policyspec.PolicySpec.parse`) -> an object with ``reset`` and ``predict``."""
    ps = PolicySpec.parse(spec)
    if ps.is_agent:
        from agents.zoo import load_agent

        if policy_kwargs:
            raise ValueError(f"policy options {sorted(policy_kwargs)} apply to analytic policies, not {ps.text!r}")
        return load_agent(ps, env_id, env)
    import baselines

    try:
        return baselines.make(ps.name, env, **(policy_kwargs or {}))
    except ImportError as e:
        raise ValueError(f"policy {ps.text!r} is not available: {e}") from e


# ---------------------------------------------------------------------------------------------- evaluation
def run_episode(env: gym.Env, policy: Any, cTo0: np.ndarray, seed: int, goal_pose: np.ndarray | None = None,
                on_step: Callable[[gym.Env, dict[str, Any]], None] | None = None,
                ) -> tuple[dict[str, Any], dict[str, Any]]:
    """One episode from ``cTo0`` (and ``goal_pose``, default the scenario's): (metrics, trajectory with
    ``keypoints_px`` (T+1,k,2) and ``camera`` (T+1,3)). ``metrics["initial_pose"]`` (and ``goal_pose``) with
    ``seed`` replay the episode: ``run_episode(env, policy, metrics["initial_pose"], metrics["seed"])``.
    ``on_step(env, info)`` is called after the reset and after every step (e.g. :class:`agents.video.EpisodeVideo`)."""
    options: dict[str, Any] = {"initial_pose": np.array(cTo0, dtype=float)}
    if goal_pose is not None:
        options["goal_pose"] = np.array(goal_pose, dtype=float)
    obs, info = env.reset(seed=seed, options=options)
    if hasattr(policy, "reset"):
        policy.reset()
    if hasattr(policy, "observe_info"):
        policy.observe_info(info)
    u = env.unwrapped
    if on_step is not None:
        on_step(env, info)
    feats, cams = [keypoints_px(u, info["target_pose_cam"])], [camera_position(info["target_pose_cam"])]
    err0 = float(info["feature_error_px"])
    margin = float(info["min_fov_margin_px"])
    compute, steps, reason, truncated = 0.0, 0, None, False
    step_times: list[float] = []
    while True:
        t0 = time.perf_counter()
        action, _ = policy.predict(obs, deterministic=True)
        dt_compute = time.perf_counter() - t0
        compute += dt_compute
        step_times.append(dt_compute)
        action = np.clip(np.asarray(action, dtype=np.float32).reshape(env.action_space.shape), -1.0, 1.0)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        if hasattr(policy, "observe_info"):
            policy.observe_info(info)
        if on_step is not None:
            on_step(env, info)
        feats.append(keypoints_px(u, info["target_pose_cam"]))
        cams.append(camera_position(info["target_pose_cam"]))
        margin = min(margin, float(info["min_fov_margin_px"]))
        if terminated or truncated:
            reason = info.get("termination_reason") if terminated else None
            break
    cams_a = np.array(cams)
    goal_cam = camera_position(u.model.goal_pose)
    path = float(np.sum(np.linalg.norm(np.diff(cams_a, axis=0), axis=1)))
    straight = float(np.linalg.norm(goal_cam - cams_a[0]))
    success = bool(info.get("is_success", False))
    pinfo = policy.policy_info() if hasattr(policy, "policy_info") else {}
    metrics = {
        "seed": int(seed),
        "outcome": reason if reason is not None else "timeout",
        "termination_reason": reason,
        "success": success,
        "steps": steps,
        "time_to_success_s": steps * float(u.model.dt) if success else None,  # the hold steps included
        "initial_error_px": err0,
        "final_error_px": float(info["feature_error_px"]),
        "final_pose_error_m": float(info["pose_error_m"]),
        "final_pose_error_rad": float(info["pose_error_rad"]),
        "path_length_m": path,
        "straight_line_m": straight,
        "path_ratio": path / straight if straight > 1e-9 else float("nan"),
        "min_fov_margin_px": margin,
        "step_time_ms": 1e3 * compute / max(steps, 1),
        "first_step_time_ms": 1e3 * step_times[0],  # a planner plans here
        "step_times_ms": [round(1e3 * t, 4) for t in step_times[1:]],  # every later step (the pooled median)
        "initial_pose": np.array(cTo0, dtype=float).tolist(),
    }
    if goal_pose is not None:
        metrics["goal_pose"] = np.array(goal_pose, dtype=float).tolist()
    if pinfo:
        metrics["policy_info"] = _jsonable(pinfo)
    goal_kp = keypoints_px(u, u.model.goal_pose)
    traj = {"keypoints_px": np.array(feats), "camera": cams_a, "goal_camera": goal_cam, "goal_keypoints_px": goal_kp}
    return metrics, traj


def evaluate_policy(suite: Suite, spec: str, record: bool = False, policy_kwargs: dict[str, Any] | None = None,
                    video: str | Path | None = None, video_episode: int = 0) -> dict[str, Any]:
    """Run the policy ``spec`` on every start of ``suite``; ``{"suite", "policy", "summary", "episodes"}``
    (plus ``"trajectories"`` when ``record``). ``video``: a folder; episode ``video_episode`` is filmed to
    ``video/<policy label>_ep<K>.mp4`` (:mod:`agents.video`; its path is ``result["video"]``).
    :mod:`agents.backends` runs the same episodes in parallel chunks (:func:`run_episodes`) and assembles the same
    result (:func:`make_result`)."""
    if video is not None and (isinstance(video_episode, bool) or not isinstance(video_episode, int)
                              or not 0 <= video_episode < suite.episodes):
        raise ValueError(f"--video-episode {video_episode} is outside the suite's {suite.episodes} episodes")
    films: list[str] = []
    episodes, trajs = run_episodes(suite, spec, range(suite.episodes), record, policy_kwargs,
                                   video=video, video_episode=video_episode, films=films)
    result = make_result(suite, spec, episodes, trajs, record, policy_kwargs)
    if films:
        result["video"] = films[0]
    return result


def run_episodes(suite: Suite, spec: str, indices: Any, record: bool = False,
                 policy_kwargs: dict[str, Any] | None = None, video: str | Path | None = None,
                 video_episode: int = 0, films: list[str] | None = None
                 ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Episodes ``indices`` of ``suite`` with a fresh env and policy: (episode records, trajectories if ``record``).
    Every episode resets with its own seed and start, so any split of the indices gives the same records. With
    ``video``, episode ``video_episode`` (if among ``indices``) is filmed; its path is appended to ``films``."""
    starts, goals = suite_starts(suite), suite_goals(suite)
    env = make_suite_env(suite, policy_observation(spec, suite))
    film = None
    try:
        policy = make_policy(spec, env, suite.env_id, policy_kwargs)
        episodes, trajs = [], []
        for i in indices:
            on_step = None
            if video is not None and i == video_episode:
                from agents.video import EpisodeVideo, video_path

                label = policy_label(spec)
                film = on_step = EpisodeVideo(video_path(video, label, i), label, 1.0 / float(env.unwrapped.model.dt))
            m, tr = run_episode(env, policy, starts[i], suite.seed + i, goals[i], on_step=on_step)
            if on_step is not None:
                path = film.close()
                film = None
                if films is not None:
                    films.append(str(path))
            episodes.append({"episode": i, **m})
            if record:
                trajs.append(tr)
    except BaseException:
        if film is not None:
            film.abort()
        raise
    finally:
        env.close()
    return episodes, trajs


def make_result(suite: Suite, spec: str, episodes: list[dict[str, Any]], trajs: list[dict[str, Any]],
                record: bool = False, policy_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """The result dict of :func:`evaluate_policy` from its episode records (in episode order)."""
    result = {"suite": asdict(suite), "policy": str(spec), "summary": summarize(episodes), "episodes": episodes}
    if policy_kwargs:
        result["policy_kwargs"] = dict(policy_kwargs)
    if record:
        result["trajectories"] = trajs
    return result


def _median(xs: list[float]) -> float | None:
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    return float(np.median(xs)) if xs else None


def summarize(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """Leaderboard numbers of a list of episode metrics (rates in percent)."""
    n = len(episodes)
    pct = lambda k: 100.0 * sum(e["outcome"] == k for e in episodes) / n if n else 0.0  # noqa: E731
    succ = [e for e in episodes if e["success"]]
    precise = [e for e in succ if e["final_pose_error_m"] <= PRECISE_POSE_M
               and math.degrees(e["final_pose_error_rad"]) <= PRECISE_POSE_DEG]
    later = [t for e in episodes for t in e.get("step_times_ms", ())]
    return {
        "episodes": n,
        **{f"{k}_pct": pct(k) for k in OUTCOMES},
        "precise_success_pct": 100.0 * len(precise) / n if n else 0.0,
        "median_steps_success": _median([e["steps"] for e in succ]),
        "median_time_to_success_s": _median([e["time_to_success_s"] for e in succ]),
        "median_final_error_px": _median([e["final_error_px"] for e in episodes]),
        "median_final_pose_error_mm": _median([1e3 * e["final_pose_error_m"] for e in episodes]),
        "median_final_pose_error_deg": _median([math.degrees(e["final_pose_error_rad"]) for e in episodes]),
        "median_path_ratio_success": _median([e["path_ratio"] for e in succ]),
        "mean_step_time_ms": float(np.mean([e["step_time_ms"] for e in episodes])) if n else None,
        "planning_time_ms": _median([e.get("first_step_time_ms") for e in episodes]),
        "median_step_time_ms": _median(later),
        "min_fov_margin_px": float(min(e["min_fov_margin_px"] for e in episodes)) if n else None,
    }


# ---------------------------------------------------------------------------------------------- output
def _jsonable(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, np.generic):
        return _jsonable(x.item())
    return x


def result_paths(out: Path, label: str) -> tuple[Path, Path]:
    """``out/<label>.json`` and ``out/<label>.csv``."""
    check_name(label, "result label")
    return Path(out) / f"{label}.json", Path(out) / f"{label}.csv"


def check_no_results(paths: list[Path], overwrite: bool) -> None:
    """FileExistsError naming the first existing file unless ``overwrite``."""
    if overwrite:
        return
    for p in paths:
        if Path(p).exists():
            raise FileExistsError(f"{p} exists; use --overwrite to replace it (or --out elsewhere)")


def _csv_cell(v: Any) -> Any:
    return json.dumps(_jsonable(v)) if isinstance(v, (list, dict)) else v


class ResultLockedError(FileExistsError):
    """Another writer holds the lock of a result label (:func:`result_lock`)."""


#: lock files this process holds: absolute path -> open descriptor (a held lock is re-entered, not re-taken)
_HELD_LOCKS: dict[str, int] = {}


def lock_path(out: Path, label: str) -> Path:
    """The lock file of ``out/<label>.json`` and ``.csv``: ``out/.<label>.lock`` (never ``*.json``)."""
    check_name(label, "result label")
    return Path(out) / f".{label}.lock"


def _holder(fd: int) -> str:
    with contextlib.suppress(OSError):
        text = os.pread(fd, 200, 0).decode(errors="replace").strip()
        if text:
            return f" (held by {text})"
    return ""


def _take_lock(path: Path) -> int:
    """An open descriptor of ``path`` holding its exclusive lock; ResultLockedError at once if another holds it.
    With ``fcntl`` the lock is an ``flock`` (the kernel drops it when its holder dies, even by ``kill -9``; a lock
    file left behind then is free to take); the path must still name the locked file after locking, since a
    holder unlinks it on release."""
    for _ in range(20):
        if fcntl is None:
            try:
                fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644)
            except FileExistsError:
                raise ResultLockedError(f"{path} exists: another writer is writing these results (remove the "
                                        "file if no vs-gym command is running)") from None
        else:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                holder = _holder(fd)
                os.close(fd)
                raise ResultLockedError(f"another writer is writing these results: {path} is locked{holder}; wait "
                                        "for it, or use another --out") from None
            try:
                same = os.stat(path).st_ino == os.fstat(fd).st_ino
            except FileNotFoundError:
                same = False
            if not same:  # the holder released (and unlinked) it between our open and our lock: take it anew
                os.close(fd)
                continue
        os.ftruncate(fd, 0)
        os.write(fd, f"pid {os.getpid()} on {socket.gethostname()}\n".encode())
        return fd
    raise ResultLockedError(f"{path}: cannot take the lock (it keeps changing hands)")


@contextlib.contextmanager
def result_lock(out: str | Path, label: str) -> Iterator[Path]:
    """Hold the lock of ``out/<label>.json`` and ``.csv`` (:func:`lock_path`): a second writer, in another process,
    gets ResultLockedError at once, so two writers of one label cannot both succeed. Re-entrant in this process.
    Creates ``out`` if needed; on leaving, the lock file is removed, and on an error so are the folders it created
    when they are empty (a refused command leaves nothing behind)."""
    path = lock_path(Path(out), label)
    key = os.path.abspath(path)
    if key in _HELD_LOCKS:
        yield path
        return
    created = []
    for d in reversed([Path(out), *Path(out).parents]):
        if not d.exists():
            d.mkdir(exist_ok=True)
            created.append(d)
    try:
        fd = _take_lock(path)
    except BaseException:
        _remove_empty(created)
        raise
    _HELD_LOCKS[key] = fd
    ok = False
    try:
        yield path
        ok = True
    finally:
        del _HELD_LOCKS[key]
        try:
            path.unlink(missing_ok=True)
        finally:
            os.close(fd)
        if not ok:
            _remove_empty(created)


def _remove_empty(dirs: list[Path]) -> None:
    for d in reversed(dirs):
        with contextlib.suppress(OSError):
            d.rmdir()


def write_result(result: dict[str, Any], out: Path, label: str, overwrite: bool = True) -> tuple[Path, Path]:
    """``out/<label>.json`` (suite, policy, summary, episodes) and ``out/<label>.csv`` (one row per episode; pose
    matrices and ``policy_info`` as JSON), each written atomically, both under the label's lock
    (:func:`result_lock`; ResultLockedError when another writer holds it) and checked for existing files under
    it (``overwrite``): the two files always come from one writer."""
    jpath, cpath = result_paths(out, label)
    body = {k: v for k, v in result.items() if k != "trajectories"}
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=EPISODE_FIELDS, lineterminator="\n")
    w.writeheader()
    for e in result["episodes"]:
        w.writerow({k: _csv_cell(e.get(k)) for k in EPISODE_FIELDS})
    json_text = json.dumps(_jsonable(body), indent=2)
    with result_lock(out, label):
        check_no_results([jpath, cpath], overwrite)
        atomic_write(jpath, json_text)
        atomic_write(cpath, buf.getvalue())
    return jpath, cpath


def prepare_out(out: Path, overwrite: bool) -> Path:
    """Check that ``out`` may be written: an existing non-empty directory (or a file) is an error unless
    ``overwrite``. Creates nothing: writers create the folder when they have something to write."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"output path {out} exists and is not a directory")
    if out.exists() and any(out.iterdir()) and not overwrite:
        raise FileExistsError(f"output directory {out} exists and is not empty; use --overwrite")
    return out
