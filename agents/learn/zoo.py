"""Shipped agents and loading saved agents as policies.

The zoo is laid out by env and robot: ``agents/zoo/<env-short>/<robot>/<algo>.json`` + ``<algo>.safetensors``
(:mod:`agents.learn.safemodel`: loaded without unpickling), with ``<algo>.config.yaml`` and ``<algo>.metadata.json``.
``zoo:<algo>`` resolves by the env id and the env's robot. A ``PATH.zip`` (SB3) is unpickled on load: it can run
code, so load only models you trust.
"""

from __future__ import annotations

import argparse
import json
import pickle
import sys
import zipfile
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

import vs_gym
from agents import ALGOS, algo_class, checkpoint_sidecar, checkpoint_steps
from agents.atomic import atomic_write
from agents.configfile import env_wrappers
from agents.learn import curves
from agents.learn.safemodel import export, load_policy, read_description
from agents.learn.wrappers import action_map_of, build_action_map
from agents.policyspec import ZOO_NAMES, PolicySpec
from vs_gym.env import ROBOTS

ZOO_DIR = Path(__file__).resolve().parents[1] / "zoo"
#: env keyword arguments an agent description may set for what it observes (``observation_kwargs``): they change
#: the observation only, never the task (starts, dynamics, features, success test)
OBSERVATION_KWARGS = ("obs_mode", "image_size", "obstacle_obs")


def env_short(env_id: str) -> str:
    """Short name of an env id: ``vs_gym/PointsFace-v2`` -> ``pointsface``."""

    if env_id in vs_gym.ENV_SCENARIOS:
        return vs_gym.ENV_SCENARIOS[env_id]
    return env_id.split("/")[-1].split("-v")[0].lower()


#: the tiers with agents of their own: ``agents/zoo/<env>/<robot>/<algo>-<tier>.json`` (the training splits of
#: :mod:`agents.learn.splits` other than easy, whose agent is the plain ``<algo>.json``)
TIER_AGENTS = ("hard", "occluded", "robust")


def zoo_path(env_id: str, algo: str, robot: str = "free", tier: str | None = None) -> Path:
    """Path of the shipped ``algo`` agent description for ``env_id`` and ``robot`` (``algo``: one of
    :data:`ZOO_NAMES`): ``<algo>-<tier>.json`` where ``tier`` is one of :data:`TIER_AGENTS` and that file is
    shipped, else the plain ``<algo>.json`` (``tier`` None: the plain file; see
    :attr:`agents.bench.suites.Suite.agent_tier`)."""
    if algo not in ZOO_NAMES:
        raise ValueError(f"unknown algorithm {algo!r} in zoo:{algo}; choose one of {list(ZOO_NAMES)}")
    base = ZOO_DIR / env_short(env_id) / robot
    if tier in TIER_AGENTS and (base / f"{algo}-{tier}.json").is_file():
        return base / f"{algo}-{tier}.json"
    return base / f"{algo}.json"


def shipped_agents(env_id: str) -> list[str]:
    """``<robot>/<algo>`` of every agent shipped for ``env_id``."""
    base = ZOO_DIR / env_short(env_id)
    return sorted(f"{p.parent.name}/{p.stem}" for p in base.glob("*/*.json")
                  if not p.name.endswith(".metadata.json")) if base.is_dir() else []


def resolve_model_path(spec: str | PolicySpec, env_id: str, robot: str = "free", tier: str | None = None) -> Path:
    """``zoo:ALGO`` (for ``tier``: :func:`zoo_path`), ``PATH.json`` or ``PATH.zip`` -> an existing model file
    (FileNotFoundError with a clear message if not, naming what the zoo has for this env; ValueError for a spec
    that names no agent)."""
    ps = PolicySpec.parse(spec)
    if ps.kind == "zoo":
        path = zoo_path(env_id, ps.name, robot, tier)
        if not path.is_file():
            have = shipped_agents(env_id)
            raise FileNotFoundError(f"no shipped agent {ps.text!r} for {env_id} with robot {robot!r} ({path} does "
                                    f"not exist); shipped for this env: {', '.join(have) if have else 'none'}")
        return path
    if ps.path is None:
        raise ValueError(f"policy {ps.text!r} is an analytic policy, not a saved agent (zoo:ALGO, PATH.zip or "
                         "PATH.json)")
    return ps.path


def trained_task_version(spec: str | PolicySpec, env_id: str, robot: str = "free",
                         tier: str | None = None) -> int | None:
    """The task version (the ``-vN`` of the id in its ``<algo>.config.yaml`` sidecar) a saved agent was trained on,
    or None when it records none (an analytic policy, a file without the sidecar)."""
    ps = PolicySpec.parse(spec)
    if not ps.is_agent:
        return None
    try:
        path = resolve_model_path(ps, env_id, robot, tier)
    except (FileNotFoundError, ValueError):
        return None
    side = path.with_name(f"{path.stem}.config.yaml")
    if not side.is_file():
        return None
    try:
        trained = str((yaml.safe_load(side.read_text()) or {}).get("env_id", ""))
    except yaml.YAMLError:
        return None
    _, sep, version = trained.rpartition("-v")
    return int(version) if sep and version.isdigit() else None


def observation_kwargs(spec: str | PolicySpec, env_id: str, robot: str = "free",
                       tier: str | None = None) -> dict[str, Any]:
    """The env keyword arguments the agent ``spec`` observes through (its description's ``observation_kwargs``,
    e.g. the pixel agent's ``obs_mode="pixels"`` and ``image_size``; for a ``.zip`` model, those of its run's
    config, e.g. ``obstacle_obs``, :func:`run_observation_kwargs`); ``{}`` for analytic policies and agents
    without. ValueError for a key outside :data:`OBSERVATION_KWARGS` (and for a bad spec)."""
    ps = PolicySpec.parse(spec)
    if ps.kind == "zip":
        path, kw = ps.path, run_observation_kwargs(read_run_config(ps.path))
    elif ps.has_description:
        path = resolve_model_path(ps, env_id, robot, tier)
        kw = read_description(path).get("observation_kwargs") or {}
    else:
        return {}
    if not isinstance(kw, dict) or set(kw) - set(OBSERVATION_KWARGS):
        raise ValueError(f"{path}: observation_kwargs may set only {list(OBSERVATION_KWARGS)}, got {kw!r}")
    return {k: tuple(v) if isinstance(v, list) else v for k, v in kw.items()}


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


class _ZooLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that also reads the one python tag the RL Zoo writes (an ``OrderedDict`` as a list of
    pairs), as a plain dict; any other python tag is still refused."""


_ZooLoader.add_constructor(
    "tag:yaml.org,2002:python/object/apply:collections.OrderedDict",
    lambda loader, node: dict(loader.construct_sequence(node.value[0], deep=True)) if node.value else {})


def zoo_run_folder(model_path: Path) -> Path | None:
    """The RL Zoo's config folder of a model it saved (``<run>/<env>.zip``, ``<run>/best_model.zip`` or
    ``<run>/rl_model_<N>_steps.zip`` beside ``<run>/<env>/config.yml``), or None."""
    run = Path(model_path).parent
    candidates = [run / Path(model_path).stem] + sorted(p for p in run.iterdir() if p.is_dir()) if run.is_dir() else []
    for folder in candidates:
        if (folder / "config.yml").is_file() and (folder / "args.yml").is_file():
            return folder
    return None


def read_run_config(model_path: Path) -> dict[str, Any]:
    """The run config of a model: the ``config.yaml`` ``vs-gym train`` saves beside it, else the RL Zoo's
    ``<env>/config.yml`` + ``args.yml`` (as ``{"algo", "env_id", "env_kwargs", "hyperparams"}``), else an empty dict."""
    path = sidecar(model_path, "config.yaml")
    if path.is_file():
        with open(path) as f:
            return yaml.safe_load(f) or {}
    folder = zoo_run_folder(model_path)
    if folder is None:
        return {}
    try:
        hyper = yaml.load((folder / "config.yml").read_text(), Loader=_ZooLoader) or {}  # noqa: S506 (restricted)
        args = yaml.load((folder / "args.yml").read_text(), Loader=_ZooLoader) or {}  # noqa: S506
    except yaml.YAMLError as e:
        raise ValueError(f"{folder}: the RL Zoo's run config cannot be read safely ({str(e).splitlines()[0]})") from e
    return {"algo": args.get("algo"), "env_id": args.get("env"), "env_kwargs": args.get("env_kwargs") or {},
            "hyperparams": hyper, "zoo_folder": str(folder)}


class AgentPolicy:
    """A saved SB3 agent with the common policy interface (``reset``, ``observe_info``, ``predict``)."""

    def __init__(self, model: Any, obs_rms: Any = None, name: str = "agent", action_map: Any = None,
                 path: Path | None = None) -> None:
        self.model = model
        self.path = path  # the file it was loaded from
        self.obs_rms = obs_rms
        self.name = name
        self.action_map = action_map  # agents.learn.wrappers: the agent's own action map (None: actions as they are)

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
        action = np.clip(action, -1.0, 1.0)
        if self.action_map is not None:
            action = self.action_map.transform(action, obs)
        return action, state


def _action_map(spec: dict[str, Any] | None, env: Any, env_id: str, robot: str) -> Any:
    """The agent's action map around ``env`` (a fresh ``gym.make(env_id, robot=robot)`` when none is given)."""
    if not spec:
        return None

    if env is None:

        env = gym.make(env_id, robot=robot)
    return build_action_map(spec, env)


def load_agent(spec: str | PolicySpec, env_id: str, env: Any = None, robot: str | None = None,
               tier: str | None = None) -> AgentPolicy:
    """Load ``zoo:ALGO`` (for the env's robot and ``tier``: :func:`zoo_path`), an agent description ``PATH.json``
    (no unpickling) or a ``.zip`` saved by ``vs-gym train`` (unpickled: trusted files only). A file that is not a
    model: ValueError naming it. The policy's ``path`` is the file it loaded."""
    if robot is None:
        robot = getattr(getattr(env, "unwrapped", None), "robot", None) or "free"
    ps = PolicySpec.parse(spec)
    spec = ps.text
    path = resolve_model_path(ps, env_id, robot, tier)
    if ps.has_description:
        policy, obs_rms, desc = load_policy(path)
        return AgentPolicy(policy, obs_rms, name=spec, path=path,
                           action_map=_action_map(desc.get("action_map"), env, env_id, robot))
    cfg = read_run_config(path)
    algo = cfg.get("algo") or _guess_algo(path)
    if algo not in ALGOS:
        raise ValueError(f"cannot tell the algorithm of {path} (config.yaml says {algo!r})")
    cls = algo_class(algo)
    kw: dict[str, Any] = {"device": "cpu"}
    if algo in ("sac", "td3"):
        kw["custom_objects"] = {"replay_buffer_class": None, "replay_buffer_kwargs": {}}

    if not zipfile.is_zipfile(path):
        raise ValueError(f"{path} is not a model: not an SB3 zip file")
    try:
        model = cls.load(str(path), **kw)
    except (AssertionError, KeyError, zipfile.BadZipFile, EOFError, pickle.UnpicklingError, ValueError) as e:
        raise ValueError(f"{path} is not a readable {algo} model: {type(e).__name__}: {e}") from e
    if not cfg:
        print(f"warning: no run config beside {path} (config.yaml of vs-gym train, or the RL Zoo's <env>/config.yml): "
              "an action map or normalisation it was trained with is not applied", file=sys.stderr)
    obs_rms = None
    norm = checkpoint_sidecar(path, "vecnormalize") or sidecar(path, "vecnormalize.pkl")
    if not norm.is_file() and cfg.get("zoo_folder"):
        norm = Path(cfg["zoo_folder"]) / "vecnormalize.pkl"
    if norm.is_file():
        with open(norm, "rb") as f:
            vn = pickle.load(f)
        obs_rms = (vn.obs_rms, vn.clip_obs, vn.epsilon)
    return AgentPolicy(model, obs_rms, name=spec, path=path,
                       action_map=_action_map(run_action_map(cfg), env, env_id, robot))


def run_action_map(cfg: dict[str, Any]) -> dict[str, Any] | None:
    """The action map (``{"class", "kwargs"}``) among a run config's ``env_wrapper`` classes, or None."""

    return action_map_of(env_wrappers((cfg.get("hyperparams") or {}).get("env_wrapper")))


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


def _robot_of(cfg: dict[str, Any]) -> str:
    return str((cfg.get("env_kwargs") or {}).get("robot", "free"))


def ship_agent(run_dir: str | Path, checkpoint: str | Path | None = None, extra: dict[str, Any] | None = None,
               zoo_dir: Path | None = None, fmt: str = "safe", robot: str | None = None,
               tier: str | None = None) -> Path:
    """Put a run's model into the zoo as ``<zoo>/<env-short>/<robot>/<name>.json`` + ``.safetensors``, ``name``
    ``<algo>`` for a run on the easy tier and ``<algo>-<tier>`` for one on a tier of :data:`TIER_AGENTS` (the
    run's ``tier``, or ``tier`` given: ``"easy"`` ships as the plain ``<algo>``, e.g. a generalist)
    (``fmt="safe"``; ``fmt="zip"``: the SB3 zip and ``.vecnormalize.pkl`` instead, for SB3/RL Zoo users; ``zoo:``
    never loads those), with ``<algo>.config.yaml`` and ``<algo>.metadata.json`` beside it. ``checkpoint``: None
    for the final ``model.zip``, ``"best"`` for the run's ``best_model.zip`` (the evaluation with the best mean
    return on the validation starts; an imitation run's best validation success: ``curves.best_row``), or a
    ``checkpoints/ckpt_<N>_steps.zip``; each with its own VecNormalize
    statistics. ``robot``: ship under another robot than the one trained on (a transferred agent; its metadata says
    ``trained_on_robot``). Returns the model file written."""

    run_dir = Path(run_dir)
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text())
    algo, env_id = cfg["algo"], cfg["env_id"]
    tier = str(cfg.get("tier") or "easy") if tier is None else tier
    if tier != "easy" and tier not in TIER_AGENTS:
        raise ValueError(f"unknown tier {tier!r} to ship for; one of {['easy', *TIER_AGENTS]}")
    name = algo if tier == "easy" else f"{algo}-{tier}"
    trained_on = _robot_of(cfg)
    if robot is not None and robot not in ROBOTS:
        raise ValueError(f"unknown robot {robot!r}; one of {list(ROBOTS)}")
    dest = (zoo_dir or ZOO_DIR) / env_short(env_id) / (robot or trained_on)
    dest.mkdir(parents=True, exist_ok=True)
    meta = read_metadata(run_dir / "model.zip")
    meta["trained_on_robot"] = trained_on
    if checkpoint is None:
        src, norm = run_dir / "model.zip", run_dir / "vecnormalize.pkl"
    elif str(checkpoint) == "best" or Path(checkpoint).name == "best_model.zip":
        src = run_dir / "best_model.zip" if str(checkpoint) == "best" else Path(checkpoint)
        norm = src.with_name("best_model.vecnormalize.pkl")
        if not src.is_file():
            raise FileNotFoundError(f"{src} does not exist (the run made no evaluation?)")
        meta["shipped_checkpoint"] = src.name
        rows = curves.run_rows(run_dir) if (run_dir / "eval" / "curve.csv").is_file() else []
        if rows:  # the evaluation best_model.zip was saved at (curves.best_row: the run's own rule)
            meta["timesteps_shipped"] = int(curves.best_row(run_dir, rows)["timesteps"])
    else:
        src = Path(checkpoint)
        steps = checkpoint_steps(src)
        if steps is None:
            raise ValueError(f"{src} is not a checkpoint (expected checkpoints/ckpt_<N>_steps.zip)")
        norm = checkpoint_sidecar(src, "vecnormalize")
        meta["timesteps_shipped"] = steps
        # wall clock from the run's start (config.yaml written) to this checkpoint
        meta["wall_clock_to_checkpoint_s"] = round(src.stat().st_mtime - (run_dir / "config.yaml").stat().st_mtime, 1)
    if fmt not in ("safe", "zip"):
        raise ValueError(f"unknown format {fmt!r}; 'safe' or 'zip'")
    meta.update(extra or {})
    # sidecars first, the model last (each file atomic): where the model is, the agent is complete
    atomic_write(dest / f"{name}.config.yaml", (run_dir / "config.yaml").read_bytes())
    atomic_write(dest / f"{name}.metadata.json", json.dumps(meta, indent=2))
    if fmt == "safe":
        return convert_zip(src, dest / f"{name}.json", algo, norm if norm.is_file() else None,
                           action_map=run_action_map(cfg), observation=run_observation_kwargs(cfg))
    if norm.is_file():
        atomic_write(dest / f"{name}.vecnormalize.pkl", norm.read_bytes())
    return atomic_write(dest / f"{name}.zip", src.read_bytes())


def run_observation_kwargs(cfg: dict[str, Any]) -> dict[str, Any]:
    """The env kwargs of a run's ``config.yaml`` that set what its agent observes (:data:`OBSERVATION_KWARGS`, e.g.
    ``obstacle_obs: true``): its description's ``observation_kwargs``, so evaluation observes the same."""
    kw = cfg.get("env_kwargs") or {}
    return {k: list(v) if isinstance(v, tuple) else v for k, v in kw.items() if k in OBSERVATION_KWARGS}


def convert_zip(model_zip: str | Path, dest: str | Path, algo: str, vecnormalize: str | Path | None = None,
                action_map: dict[str, Any] | None = None, observation: dict[str, Any] | None = None) -> Path:
    """A trusted SB3 zip (+ its VecNormalize pickle) -> ``dest`` (``<algo>.json`` + ``<algo>.safetensors``), with
    the agent's ``action_map`` (:func:`run_action_map`) and ``observation_kwargs`` (``observation``:
    :func:`run_observation_kwargs`) recorded. This unpickles the inputs: run it only on your own models."""

    kw: dict[str, Any] = {"device": "cpu"}
    if algo in ("sac", "td3"):
        kw["custom_objects"] = {"replay_buffer_class": None, "replay_buffer_kwargs": {}}
    model = algo_class(algo).load(str(model_zip), **kw)
    obs_rms = None
    if vecnormalize is not None:
        with open(vecnormalize, "rb") as f:
            vn = pickle.load(f)
        obs_rms = (vn.obs_rms, vn.clip_obs, vn.epsilon)
    extra = {**({"action_map": action_map} if action_map else {}),
             **({"observation_kwargs": observation} if observation else {})}
    return export(model, algo, dest, obs_rms, extra=extra or None)


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    """``python -m agents.learn.zoo ship RUN_DIR [--checkpoint best|CKPT] [--format safe|zip]`` or
    ``python -m agents.learn.zoo convert MODEL.zip --algo sac --out DIR/sac.json [--vecnormalize PKL]``."""

    parser = argparse.ArgumentParser(prog=prog or "python -m agents.learn.zoo")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("ship", help="put a run's model into agents/zoo/<env>/<robot>/")
    p.add_argument("run_dir")
    p.add_argument("--checkpoint", default=None,
                   help="'best' (the run's best_model.zip) or checkpoints/ckpt_<N>_steps.zip (default: model.zip)")
    p.add_argument("--format", choices=("safe", "zip"), default="safe")
    p.add_argument("--robot", default=None, help="ship for this robot (a transferred agent; default: the run's)")
    p.add_argument("--tier", default=None, help="ship as this tier's agent (<algo>-<tier>.json; 'easy': the plain "
                                                "<algo>.json, e.g. a generalist; default: the run's tier)")
    p = sub.add_parser("convert", help="a trusted SB3 zip -> JSON description + safetensors")
    p.add_argument("model_zip")
    p.add_argument("--algo", required=True, choices=ALGOS)
    p.add_argument("--out", required=True, help="the .json to write (the .safetensors goes beside it)")
    p.add_argument("--vecnormalize", default=None)
    a = parser.parse_args(argv)
    if a.command == "ship":
        print(ship_agent(a.run_dir, a.checkpoint, fmt=a.format, robot=a.robot, tier=a.tier))
    else:
        print(convert_zip(a.model_zip, a.out, a.algo, a.vecnormalize))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
