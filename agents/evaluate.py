"""``vs-gym evaluate``: run one policy on a fixed, seeded suite of initial conditions.

A suite (``configs/suites/*.yaml``) names ``env_id``, ``env_kwargs``, ``seed`` and ``episodes``. The initial poses
``cTo`` are generated once from the seed (:func:`suite_starts`) and handed to every policy through
``reset(options={"initial_pose": cTo})``, so every policy sees the same starts. :func:`evaluate_policy` is a pure
function of (suite, policy): same inputs, same outputs (up to the measured compute time).
"""

from __future__ import annotations

import csv
import functools
import json
import math
import re
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

#: suite YAMLs shipped with the package (agents/suites links to configs/suites in a checkout)
SUITE_DIR = Path(__file__).resolve().parent / "suites"
OUTCOMES = ("success", "fov", "occlusion", "self_occlusion", "collision", "timeout")
EPISODE_FIELDS = (
    "episode", "seed", "outcome", "termination_reason", "success", "steps", "initial_error_px", "final_error_px",
    "path_length_m", "straight_line_m", "path_ratio", "min_fov_margin_px", "step_time_ms",
)


@dataclass(frozen=True)
class Suite:
    """A fixed evaluation set: env id and kwargs, base seed, episode count."""

    name: str
    env_id: str
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    seed: int = 0
    episodes: int = 50
    max_steps: int | None = None
    description: str = ""


def load_suite(path: str | Path) -> Suite:
    """Read and validate a suite YAML, or a shipped suite by name (:data:`SUITE_DIR`): FileNotFoundError (naming
    the shipped suites) when there is no such file, ValueError with the file name on any other problem."""
    path = Path(path)
    if not path.is_file() and path.suffix == "" and len(path.parts) == 1 and (SUITE_DIR / f"{path}.yaml").is_file():
        path = SUITE_DIR / f"{path}.yaml"  # a shipped suite by name, e.g. "pointsface-free"
    if not path.is_file():
        shipped = sorted(q.stem for q in SUITE_DIR.glob("*.yaml"))
        raise FileNotFoundError(f"suite file {path} does not exist (shipped suites: {shipped})")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise ValueError(f"suite {path}: not valid YAML ({e})") from e
    if not isinstance(data, dict):
        raise ValueError(f"suite {path}: expected a mapping with env_id, env_kwargs, seed, episodes")
    allowed = {f for f in Suite.__dataclass_fields__}
    extra = set(data) - allowed
    if extra:
        raise ValueError(f"suite {path}: unknown key(s) {sorted(extra)}; allowed: {sorted(allowed)}")
    import vs_gym  # noqa: F401  (registers the ids)

    env_id = data.get("env_id")
    if not isinstance(env_id, str) or env_id not in gym.registry:
        raise ValueError(f"suite {path}: env_id {env_id!r} is not a registered env id")
    kw = data.get("env_kwargs") or {}
    if not isinstance(kw, dict):
        raise ValueError(f"suite {path}: env_kwargs must be a mapping, got {kw!r}")
    counts = {}
    for key in ("seed", "episodes"):
        v = counts[key] = data.get(key, Suite.__dataclass_fields__[key].default)
        if isinstance(v, bool) or not isinstance(v, int) or v < (1 if key == "episodes" else 0):
            raise ValueError(f"suite {path}: {key} must be a {'positive' if key == 'episodes' else 'non-negative'}"
                             f" integer, got {v!r}")
    ms = data.get("max_steps")
    if ms is not None and (isinstance(ms, bool) or not isinstance(ms, int) or ms < 1):
        raise ValueError(f"suite {path}: max_steps must be a positive integer, got {ms!r}")
    return Suite(name=str(data.get("name", path.stem)), env_id=env_id, env_kwargs=dict(kw),
                 seed=counts["seed"], episodes=counts["episodes"], max_steps=ms,
                 description=str(data.get("description", "")))


def make_suite(env_id: str, episodes: int = 50, seed: int = 0, env_kwargs: dict[str, Any] | None = None) -> Suite:
    """An ad-hoc suite (``vs-gym evaluate --env ID``)."""
    from agents.zoo import env_short

    kw = {"robot": "free", **(env_kwargs or {})}
    return Suite(name=f"{env_short(env_id)}-{kw['robot']}-s{seed}", env_id=env_id, env_kwargs=kw, seed=seed,
                 episodes=episodes)


def make_suite_env(suite: Suite) -> gym.Env:
    import vs_gym  # noqa: F401

    kw = {} if suite.max_steps is None else {"max_episode_steps": suite.max_steps}
    return gym.make(suite.env_id, **suite.env_kwargs, **kw)


def suite_starts(suite: Suite) -> list[np.ndarray]:
    """Initial poses ``cTo`` of the suite: ``info['target_pose_cam']`` after ``reset(seed=seed+i)`` of a fresh env."""
    return [p.copy() for p in _starts(suite.env_id, _freeze(suite.env_kwargs), suite.seed, suite.episodes)]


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
def policy_label(spec: str) -> str:
    """A file-name-safe label of a policy spec (``runs/x/model.zip`` -> ``runs_x_model``)."""
    s = spec[:-4] if spec.endswith(".zip") else spec
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", s).strip("_") or "policy"


def make_policy(spec: str, env: gym.Env, env_id: str) -> Any:
    """``NAME`` (``baselines.make``), ``PATH.zip`` or ``zoo:ALGO`` -> an object with ``reset`` and ``predict``."""
    if spec.startswith("zoo:") or spec.endswith((".zip", ".json")):
        from agents.zoo import load_agent

        return load_agent(spec, env_id, env)
    import baselines

    if spec not in baselines.POLICIES:
        raise ValueError(f"unknown policy {spec!r}; use one of {sorted(baselines.POLICIES)}, zoo:ALGO or PATH.zip")
    try:
        return baselines.make(spec, env)
    except ImportError as e:
        raise ValueError(f"policy {spec!r} is not available: {e}") from e


# ---------------------------------------------------------------------------------------------- evaluation
def run_episode(env: gym.Env, policy: Any, cTo0: np.ndarray, seed: int) -> tuple[dict[str, Any], dict[str, Any]]:
    """One episode from ``cTo0``: (metrics, trajectory with ``keypoints_px`` (T+1,k,2) and ``camera`` (T+1,3))."""
    obs, info = env.reset(seed=seed, options={"initial_pose": np.array(cTo0)})
    if hasattr(policy, "reset"):
        policy.reset()
    if hasattr(policy, "observe_info"):
        policy.observe_info(info)
    u = env.unwrapped
    feats, cams = [keypoints_px(u, info["target_pose_cam"])], [camera_position(info["target_pose_cam"])]
    err0 = float(info["feature_error_px"])
    margin = float(info["min_fov_margin_px"])
    compute, steps, reason, truncated = 0.0, 0, None, False
    while True:
        t0 = time.perf_counter()
        action, _ = policy.predict(obs, deterministic=True)
        compute += time.perf_counter() - t0
        action = np.clip(np.asarray(action, dtype=np.float32).reshape(env.action_space.shape), -1.0, 1.0)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        if hasattr(policy, "observe_info"):
            policy.observe_info(info)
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
    metrics = {
        "seed": int(seed),
        "outcome": reason if reason is not None else "timeout",
        "termination_reason": reason,
        "success": bool(info.get("is_success", False)),
        "steps": steps,
        "initial_error_px": err0,
        "final_error_px": float(info["feature_error_px"]),
        "path_length_m": path,
        "straight_line_m": straight,
        "path_ratio": path / straight if straight > 1e-9 else float("nan"),
        "min_fov_margin_px": margin,
        "step_time_ms": 1e3 * compute / max(steps, 1),
    }
    goal_kp = keypoints_px(u, u.model.goal_pose)
    traj = {"keypoints_px": np.array(feats), "camera": cams_a, "goal_camera": goal_cam, "goal_keypoints_px": goal_kp}
    return metrics, traj


def evaluate_policy(suite: Suite, spec: str, record: bool = False) -> dict[str, Any]:
    """Run the policy ``spec`` on every start of ``suite``; ``{"suite", "policy", "summary", "episodes"}``
    (plus ``"trajectories"`` when ``record``)."""
    starts = suite_starts(suite)
    env = make_suite_env(suite)
    try:
        policy = make_policy(spec, env, suite.env_id)
        episodes, trajs = [], []
        for i, cTo0 in enumerate(starts):
            m, tr = run_episode(env, policy, cTo0, suite.seed + i)
            episodes.append({"episode": i, **m})
            if record:
                trajs.append(tr)
    finally:
        env.close()
    result = {"suite": asdict(suite), "policy": spec, "summary": summarize(episodes), "episodes": episodes}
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
    return {
        "episodes": n,
        **{f"{k}_pct": pct(k) for k in OUTCOMES},
        "median_steps_success": _median([e["steps"] for e in succ]),
        "median_final_error_px": _median([e["final_error_px"] for e in episodes]),
        "median_path_ratio_success": _median([e["path_ratio"] for e in succ]),
        "mean_step_time_ms": float(np.mean([e["step_time_ms"] for e in episodes])) if n else None,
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
    if isinstance(x, np.generic):
        return _jsonable(x.item())
    return x


def write_result(result: dict[str, Any], out: Path, label: str) -> tuple[Path, Path]:
    """``out/<label>.json`` (suite, policy, summary, episodes) and ``out/<label>.csv`` (one row per episode)."""
    out.mkdir(parents=True, exist_ok=True)
    jpath, cpath = out / f"{label}.json", out / f"{label}.csv"
    body = {k: v for k, v in result.items() if k != "trajectories"}
    jpath.write_text(json.dumps(_jsonable(body), indent=2))
    with open(cpath, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=EPISODE_FIELDS)
        w.writeheader()
        for e in result["episodes"]:
            w.writerow({k: e.get(k) for k in EPISODE_FIELDS})
    return jpath, cpath


def prepare_out(out: Path, overwrite: bool) -> Path:
    """Create ``out``; an existing non-empty directory is an error unless ``overwrite``."""
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())) and not overwrite:
        raise FileExistsError(f"output directory {out} exists and is not empty; use --overwrite")
    out.mkdir(parents=True, exist_ok=True)
    return out
