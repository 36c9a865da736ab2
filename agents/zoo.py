"""Shipped agents (``agents/zoo/<env-short>/<algo>.zip``) and loading saved agents as policies."""

from __future__ import annotations

import json
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents import ALGOS, algo_class, checkpoint_sidecar, checkpoint_steps

ZOO_DIR = Path(__file__).resolve().parent / "zoo"


def env_short(env_id: str) -> str:
    """Short name of an env id: ``vs_gym/PointsFace-v1`` -> ``pointsface``."""
    import vs_gym

    if env_id in vs_gym.ENV_SCENARIOS:
        return vs_gym.ENV_SCENARIOS[env_id]
    return env_id.split("/")[-1].split("-v")[0].lower()


def zoo_path(env_id: str, algo: str) -> Path:
    """Path of the shipped ``algo`` agent for ``env_id`` (free camera)."""
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r} in zoo:{algo}; choose one of {list(ALGOS)}")
    return ZOO_DIR / env_short(env_id) / f"{algo}.zip"


def resolve_model_path(spec: str, env_id: str) -> Path:
    """``zoo:ALGO`` or ``PATH.zip`` -> an existing model file (FileNotFoundError with a clear message if not)."""
    if spec.startswith("zoo:"):
        path = zoo_path(env_id, spec[4:])
        if not path.is_file():
            raise FileNotFoundError(f"no shipped agent {spec!r} for {env_id}: {path} does not exist")
        return path
    path = Path(spec)
    if not path.is_file():
        raise FileNotFoundError(f"model file {spec!r} does not exist")
    return path


def sidecar(model_path: Path, name: str) -> Path:
    """A file stored beside a model: ``run/model.zip`` -> ``run/<name>``; ``zoo/x/sac.zip`` -> ``zoo/x/sac.<name>``;
    ``run/best_model.zip`` -> the run's ``config.yaml`` / ``metadata.json`` and its own
    ``best_model.vecnormalize.pkl``."""
    model_path = Path(model_path)
    if model_path.stem == "best_model" and name != "vecnormalize.pkl":
        return model_path.parent / name
    if model_path.stem == "model" or model_path.parent.name == "checkpoints":
        base = model_path.parent.parent if model_path.parent.name == "checkpoints" else model_path.parent
        return base / name
    return model_path.with_name(f"{model_path.stem}.{name}")


def read_run_config(model_path: Path) -> dict[str, Any]:
    """The ``config.yaml`` saved beside a model (empty dict if absent)."""
    path = sidecar(model_path, "config.yaml")
    if not path.is_file():
        return {}
    with open(path) as f:
        return yaml.safe_load(f) or {}


class AgentPolicy:
    """A saved SB3 agent with the common policy interface (``reset``, ``observe_info``, ``predict``)."""

    def __init__(self, model: Any, obs_rms: Any = None, name: str = "agent") -> None:
        self.model = model
        self.obs_rms = obs_rms
        self.name = name

    def reset(self) -> None:
        """Agents here are stateless (MLP policies)."""

    def observe_info(self, info: dict[str, Any]) -> None:
        """Learned agents never read the info dict."""

    def _normalize(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        if self.obs_rms is None:
            return obs
        rms, clip, eps = self.obs_rms
        out = dict(obs)
        for k, r in rms.items():
            if k in out:
                out[k] = np.clip((out[k] - r.mean) / np.sqrt(r.var + eps), -clip, clip).astype(np.float32)
        return out

    def predict(self, observation: dict[str, Any], state: Any = None, episode_start: Any = None,
                deterministic: bool = True) -> tuple[np.ndarray, Any]:
        obs = {k: np.asarray(v) for k, v in observation.items()}
        action, state = self.model.predict(self._normalize(obs), state, episode_start, deterministic)
        return np.clip(action, -1.0, 1.0), state


def load_agent(spec: str, env_id: str, env: Any = None) -> AgentPolicy:
    """Load ``zoo:ALGO`` or a ``.zip`` saved by ``vs-gym train`` (algorithm read from its config, or guessed)."""
    path = resolve_model_path(spec, env_id)
    cfg = read_run_config(path)
    algo = cfg.get("algo") or (spec[4:] if spec.startswith("zoo:") else _guess_algo(path))
    if algo not in ALGOS:
        raise ValueError(f"cannot tell the algorithm of {path} (config.yaml says {algo!r})")
    cls = algo_class(algo)
    kw: dict[str, Any] = {"device": "cpu"}
    if algo in ("sac", "td3"):
        kw["custom_objects"] = {"replay_buffer_class": None, "replay_buffer_kwargs": {}}
    model = cls.load(str(path), **kw)
    obs_rms = None
    norm = checkpoint_sidecar(path, "vecnormalize") or sidecar(path, "vecnormalize.pkl")
    if norm.is_file():
        with open(norm, "rb") as f:
            vn = pickle.load(f)
        obs_rms = (vn.obs_rms, vn.clip_obs, vn.epsilon)
    return AgentPolicy(model, obs_rms, name=spec)


def _guess_algo(path: Path) -> str:
    """Algorithm of a model zip without a config: from its name (``sac.zip``) or its parent folders."""
    for part in (path.stem, *(p.name for p in path.parents)):
        for algo in ALGOS:
            if algo in part.lower().split("-") or part.lower() == algo:
                return algo
    return ""


def read_metadata(model_path: Path) -> dict[str, Any]:
    """The metadata JSON (timesteps, wall clock) saved beside a model."""
    path = sidecar(model_path, "metadata.json")
    return json.loads(path.read_text()) if path.is_file() else {}


def ship_agent(run_dir: str | Path, checkpoint: str | Path | None = None, extra: dict[str, Any] | None = None,
               zoo_dir: Path | None = None) -> Path:
    """Copy a run's model (or one of its checkpoints, with its VecNormalize stats) into the zoo as
    ``<zoo>/<env-short>/<algo>.zip`` with ``<algo>.config.yaml``, ``<algo>.vecnormalize.pkl`` and
    ``<algo>.metadata.json`` beside it."""
    import shutil

    run_dir = Path(run_dir)
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text())
    algo, env_id = cfg["algo"], cfg["env_id"]
    dest = (zoo_dir or ZOO_DIR) / env_short(env_id)
    dest.mkdir(parents=True, exist_ok=True)
    meta = read_metadata(run_dir / "model.zip")
    if checkpoint is None:
        src, norm = run_dir / "model.zip", run_dir / "vecnormalize.pkl"
    else:
        src = Path(checkpoint)
        steps = checkpoint_steps(src)
        if steps is None:
            raise ValueError(f"{src} is not a checkpoint (expected checkpoints/ckpt_<N>_steps.zip)")
        norm = checkpoint_sidecar(src, "vecnormalize")
        meta["timesteps_shipped"] = steps
        # wall clock from the run's start (config.yaml written) to this checkpoint
        meta["wall_clock_to_checkpoint_s"] = round(src.stat().st_mtime - (run_dir / "config.yaml").stat().st_mtime, 1)
    shutil.copyfile(src, dest / f"{algo}.zip")
    if norm.is_file():
        shutil.copyfile(norm, dest / f"{algo}.vecnormalize.pkl")
    shutil.copyfile(run_dir / "config.yaml", dest / f"{algo}.config.yaml")
    meta.update(extra or {})
    (dest / f"{algo}.metadata.json").write_text(json.dumps(meta, indent=2))
    return dest / f"{algo}.zip"
