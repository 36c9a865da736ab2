"""``vs-gym train``: Stable-Baselines3 training from RL Baselines3 Zoo hyperparameter files.

``configs/agents/<algo>.yaml`` is in the Zoo's own format (one complete entry per env id; ``default`` only a
fallback), so ``python -m rl_zoo3.train --conf-file configs/agents/sac.yaml ...`` reads the same file. Keys handled
here (as the Zoo does): ``policy`` (SB3 name or dotted class), ``n_timesteps``, ``n_envs``, ``normalize`` (bool, dict
or Python-expression string of VecNormalize kwargs), ``env_wrapper`` (dotted class, ``{class: kwargs}`` or a list),
``env_kwargs``, ``policy_kwargs`` / ``replay_buffer_class`` / ``replay_buffer_kwargs`` (Python-expression strings),
``noise_type`` / ``noise_std``; everything else goes to the algorithm's constructor.

Layout of an output directory::

    DIR/model.zip  DIR/config.yaml  DIR/metadata.json  [DIR/vecnormalize.pkl]
    DIR/best_model.zip [DIR/best_model.vecnormalize.pkl]
    DIR/checkpoints/ckpt_<N>_steps.zip (+ ckpt_replay_buffer_<N>_steps.pkl, ckpt_vecnormalize_<N>_steps.pkl)
    DIR/eval/evaluations.npz  DIR/tb/

SIGINT (Ctrl-C) and SIGTERM stop training at the next step and save a checkpoint; ``--resume`` continues it.
"""

from __future__ import annotations

import copy
import functools
import importlib
import json
import platform
import shutil
import signal
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from agents import ALGOS, algo_class, checkpoint_sidecar, checkpoint_steps
from agents.atomic import atomic_write
from agents.seeds import VALIDATION
from vs_gym.env import failure_mask

#: hyperparameter YAMLs shipped with the package (agents/configs links to configs/agents in a checkout)
CONFIG_DIR = Path(__file__).resolve().parent / "configs"
#: Zoo keys handled here (everything else goes to the algorithm's constructor)
SPECIAL_KEYS = ("n_timesteps", "policy", "normalize", "n_envs", "env_kwargs", "env_wrapper", "noise_type",
                "noise_std", "frame_stack")
#: keys of the old vs-gym-only format and what replaces them
LEGACY_KEYS = {
    "her": "replay_buffer_class: HerReplayBuffer and replay_buffer_kwargs: \"dict(n_sampled_goal=4, "
           "goal_selection_strategy='future')\"",
    "reward_shaping": "env_wrapper: [{agents.train.ShapedReward: {...}}]",
    "eval_freq": "vs-gym train --eval-freq (python -m rl_zoo3.train --eval-freq)",
    "eval_episodes": "vs-gym train --eval-episodes (python -m rl_zoo3.train --eval-episodes)",
    "checkpoint_freq": "vs-gym train --save-freq (python -m rl_zoo3.train --save-freq)",
}
#: defaults of the run settings that are not hyperparameters
EVAL_FREQ, EVAL_EPISODES, SAVE_FREQ = 10_000, 20, 10_000


# ---------------------------------------------------------------------------------------------- configuration
def load_hyperparams(algo: str, env_id: str, config: str | Path | None = None) -> dict[str, Any]:
    """The hyperparameter entry of ``env_id`` (the Zoo's rule: the env id's entry, else ``default``).

    ``config`` may also be a ``config.yaml`` saved by a previous run (it has a ``hyperparams`` key).
    """
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {list(ALGOS)}")
    path = Path(config) if config else CONFIG_DIR / f"{algo}.yaml"
    if not path.is_file():
        raise FileNotFoundError(f"hyperparameter file {path} does not exist")
    with open(path) as f:
        data = yaml.safe_load(f) or {}
    if not isinstance(data, dict):
        raise ValueError(f"{path}: expected a mapping of env ids to hyperparameters")
    if "hyperparams" in data:  # a saved run config
        hp = copy.deepcopy(data["hyperparams"])
    elif env_id in data:
        hp = copy.deepcopy(data[env_id] or {})
    elif "default" in data:
        hp = copy.deepcopy(data["default"] or {})
    else:
        raise ValueError(f"{path}: no entry for {env_id} and no 'default'")
    check_hyperparams(hp, path)
    return hp


def check_hyperparams(hp: dict[str, Any], source: Any = "config") -> None:
    """ValueError naming the replacement of any key of the old vs-gym-only format."""
    pk = hp.get("policy_kwargs")
    old = [k for k in hp if k in LEGACY_KEYS]
    if isinstance(pk, dict) and "features_extractor" in pk:
        raise ValueError(f"{source}: policy_kwargs features_extractor is gone; use policy: "
                         "agents.policies.<SAC|TD3|PPO>ErrorPolicy (ErrorFeatures extractor)")
    if old:
        raise ValueError(f"{source}: key(s) {old} are not RL Zoo keys; use "
                         + "; ".join(f"{k} -> {LEGACY_KEYS[k]}" for k in old))
    if hp.get("frame_stack"):
        raise ValueError(f"{source}: frame_stack is not supported by vs-gym train")


def _eval_namespace() -> dict[str, Any]:
    """Names a Zoo config's Python-expression strings may use (the Zoo evaluates them among its own imports)."""
    import torch
    from stable_baselines3 import HerReplayBuffer

    return {"__builtins__": {}, "dict": dict, "list": list, "tuple": tuple, "float": float, "int": int,
            "True": True, "False": False, "None": None, "nn": torch.nn, "th": torch, "np": np,
            "HerReplayBuffer": HerReplayBuffer}


def _expr(value: Any, ns: dict[str, Any]) -> Any:
    return eval(value, ns) if isinstance(value, str) else value  # noqa: S307 (config files are code, as in the Zoo)


def import_dotted(name: str) -> Any:
    """``package.module.Class`` -> the class (as the Zoo's ``get_class_by_name``)."""
    module, _, attr = name.rpartition(".")
    if not module:
        raise ValueError(f"{name!r} is not a dotted path module.Class")
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as e:
        raise ValueError(f"cannot import {name!r}: {e}") from e


def env_wrappers(spec: Any) -> list[tuple[Any, dict[str, Any]]]:
    """``env_wrapper`` (dotted name, ``{name: kwargs}`` or a list of those) -> [(class, kwargs)]."""
    if spec is None:
        return []
    out = []
    for item in spec if isinstance(spec, list) else [spec]:
        if isinstance(item, dict):
            if len(item) != 1:
                raise ValueError(f"env_wrapper entry {item!r} must have one key (the class)")
            (name, kw), = item.items()
        else:
            name, kw = item, {}
        out.append((import_dotted(str(name)), dict(kw or {})))
    return out


def normalize_kwargs(hp: dict[str, Any]) -> dict[str, Any] | None:
    """VecNormalize kwargs of ``normalize`` (the Zoo's rule: true, a dict or a string; gamma from the algo), or None."""
    norm = hp.get("normalize", False)
    if isinstance(norm, str):
        norm = _expr(norm, {"__builtins__": {}, "dict": dict, "True": True, "False": False})
    if not norm:
        return None
    kw = dict(norm) if isinstance(norm, dict) else {}
    if "gamma" in hp:
        kw["gamma"] = hp["gamma"]
    return kw


def error_scale(env: gym.Env) -> list[float]:
    """Per-component factor turning a feature error into (roughly) pixels: ``fx``/``fy`` for coordinates,
    ``f / sqrt(n*)`` for moments (a disc of radius ``r = 2 f sqrt(n)`` px changes ``n`` by ``sqrt(n) dr / f``)."""
    u = env.unwrapped
    scale, _ = u.features.pixel_affine(u.camera)
    kinds = list(u.features.kinds)
    goal = np.abs(np.asarray(u.model.desired_features, dtype=float))
    moments = [i for i, k in enumerate(kinds) if k in ("n20", "n02", "a")]
    typical = float(np.median(goal[moments])) if moments else 1.0
    out = []
    for i, k in enumerate(kinds):
        if k in ("x", "y"):
            out.append(float(scale[i]))
        else:
            f = float(np.sqrt(scale[i]))
            out.append(f / float(np.sqrt(max(goal[i], typical, 1e-9))))
    return out


def __getattr__(name: str) -> Any:
    if name == "ErrorFeatures":  # older pickles and tests name agents.train.ErrorFeatures
        from agents.policies import ErrorFeatures

        return ErrorFeatures
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ---------------------------------------------------------------------------------------------- environments
class ShapedReward(gym.Wrapper):
    """Training-only reward (vectorised, HER-safe)::

        -linear_weight*min(err/scale_px, cap) - log_weight*min(log(1 + err/log_px) / log(1 + log_cap_px/log_px), 1)
        - penalty*failed + bonus*success

    The log term is bounded by 1 per step (so a failure, ``penalty``, stays worse than a slow episode) and is
    steep near the goal (2 px vs 10 px: 0.22 per step, against 0.08 for the linear term), which the strict 2 px
    success criterion needs.

    The env's dense reward saturates at 200 px (100 px before); most PointsFace starts are 80-260 px away, so a
    saturated reward is flat there. Evaluation always uses the unwrapped env's own reward and success criterion.
    """

    def __init__(self, env: gym.Env, scale_px: float = 100.0, cap: float = 3.0, bonus: float = 0.0,
                 penalty: float | None = None, log_weight: float = 0.0, log_px: float = 2.0,
                 log_cap_px: float = 300.0, linear_weight: float = 1.0) -> None:
        super().__init__(env)
        u = env.unwrapped
        self.scale_px, self.cap, self.bonus = float(scale_px), float(cap), float(bonus)
        self.log_weight, self.log_px, self.log_cap_px = float(log_weight), float(log_px), float(log_cap_px)
        self.linear_weight = float(linear_weight)
        self.penalty = float(u.scenario.failure_penalty if penalty is None else penalty)

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        err = self.env.unwrapped.error_px(achieved_goal, desired_goal)
        failed = failure_mask(info, np.shape(err))
        thr = self.env.unwrapped.scenario.success_threshold_px
        r = -self.linear_weight * np.minimum(err / self.scale_px, self.cap) - self.penalty * failed
        if self.log_weight:
            log_err = np.log1p(err / self.log_px) / np.log1p(self.log_cap_px / self.log_px)
            r = r - self.log_weight * np.minimum(log_err, 1.0)
        return r + self.bonus * ((err < thr) & (failed == 0))

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        obs, _, term, trunc, info = self.env.step(action)
        return obs, float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)), term, trunc, info


def make_env(env_id: str, env_kwargs: dict[str, Any] | None = None, wrappers: list | None = None,
             seed: int | None = None) -> gym.Env:
    """One env: ``gym.make``, Monitor, then the ``env_wrapper`` classes (the Zoo's order). ``import vs_gym`` first
    so the ids are registered in subprocesses too; subprocess workers ignore SIGINT (the trainer handles Ctrl-C)."""
    import multiprocessing

    from stable_baselines3.common.monitor import Monitor

    import vs_gym  # noqa: F401

    if multiprocessing.parent_process() is not None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    env = Monitor(gym.make(env_id, **(env_kwargs or {})), info_keywords=("is_success",))
    for cls, kw in wrappers or []:
        env = cls(env, **kw)
    if seed is not None:
        env.reset(seed=seed)
        env.action_space.seed(seed)
    return env


#: the ``vec`` choices of :func:`train`
VEC_KINDS = ("auto", "native", "subproc", "dummy")


def resolve_vec(vec: str | None, env_kwargs: dict[str, Any], wrappers: list | None = None) -> str:
    """``auto`` (or None) -> ``native`` where the native batch runs these env kwargs (free camera, features) and
    every ``env_wrapper`` is a reward wrapper or an action map (what it applies), else ``subproc``; ``native``,
    ``subproc`` and ``dummy`` as given."""
    if vec in (None, "auto"):
        from vs_gym.vector_env import unbatchable

        batchable = all("compute_reward" in vars(c) or "transform" in vars(c) for c, _ in wrappers or [])
        return "native" if batchable and unbatchable({"robot": "free", **env_kwargs}) is None else "subproc"
    if vec not in ("native", "subproc", "dummy"):
        raise ValueError(f"unknown vec {vec!r}; one of auto, native, subproc, dummy")
    return vec


def make_vec(env_id: str, env_kwargs: dict, n_envs: int, seed: int, wrappers: list | None = None,
             kind: str = "subproc") -> Any:
    """SB3's ``SubprocVecEnv`` (``kind="subproc"``, more than one env) or ``DummyVecEnv`` (``"dummy"``: the envs
    stepped in turn in this process) of :func:`make_env` envs seeded ``seed + i``."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [functools.partial(make_env, env_id, env_kwargs, wrappers, seed + i) for i in range(n_envs)]
    return SubprocVecEnv(fns) if n_envs > 1 and kind == "subproc" else DummyVecEnv(fns)


# ---------------------------------------------------------------------------------------------- checkpoints
def checkpoints(out: Path) -> list[tuple[Path, int]]:
    """``checkpoints/ckpt_<N>_steps.zip`` of a run, newest (largest N) first."""
    found = [(p, n) for p in (Path(out) / "checkpoints").glob("ckpt_*_steps.zip")
             if (n := checkpoint_steps(p)) is not None]
    return sorted(found, key=lambda pn: -pn[1])


def latest_checkpoint(out: Path) -> tuple[Path, int] | None:
    """The newest ``checkpoints/ckpt_<N>_steps.zip`` (largest N)."""
    found = checkpoints(out)
    return found[0] if found else None


def save_checkpoint(model: Any, out: Path, steps: int) -> Path:
    """``checkpoints/ckpt_<steps>_steps.zip`` with its replay buffer and VecNormalize sidecars, each written
    atomically; the model zip last, so its presence means the checkpoint is complete."""
    zpath = Path(out) / "checkpoints" / f"ckpt_{int(steps)}_steps.zip"
    zpath.parent.mkdir(parents=True, exist_ok=True)
    if getattr(model, "replay_buffer", None) is not None:
        atomic_write(checkpoint_sidecar(zpath, "replay_buffer"), model.save_replay_buffer)
    vn = model.get_vec_normalize_env()
    if vn is not None:
        atomic_write(checkpoint_sidecar(zpath, "vecnormalize"), vn.save, binary_file=False)
    return atomic_write(zpath, model.save)


def _callbacks() -> dict[str, Any]:
    from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

    class Checkpointer(BaseCallback):
        """Atomic checkpoints every ``save_freq`` calls (the model's steps are ``n_envs`` times the calls)."""

        def __init__(self, out: Path, save_freq: int) -> None:
            super().__init__()
            self.out, self.save_freq, self.last = Path(out), int(save_freq), None

        def _on_step(self) -> bool:
            if self.save_freq > 0 and self.n_calls % self.save_freq == 0:
                save_checkpoint(self.model, self.out, self.num_timesteps)
                self.last = self.num_timesteps
            return True

    class StopOnSignal(BaseCallback):
        """Stops ``learn`` at the next step once a signal has been received."""

        def __init__(self, flag: dict[str, Any]) -> None:
            super().__init__()
            self.flag = flag

        def _on_step(self) -> bool:
            return self.flag.get("signum") is None

    class SaveBestNormalization(BaseCallback):
        """``callback_on_new_best``: the VecNormalize statistics of ``best_model.zip``."""

        def __init__(self, path: Path) -> None:
            super().__init__()
            self.path = Path(path)

        def _on_step(self) -> bool:
            vn = self.model.get_vec_normalize_env()
            if vn is not None:
                atomic_write(self.path, vn.save, binary_file=False)
            return True

    class ValidationEval(EvalCallback):
        """SB3's EvalCallback on the same validation starts every time (the eval env reseeded with
        ``validation_seed`` before each evaluation, so a curve's points differ by the policy only); it also
        keeps each episode's final feature error (``last_final_errors``, px) for
        :class:`agents.curves.ValidationCurve`."""

        def __init__(self, *args: Any, validation_seed: int, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.validation_seed = int(validation_seed)
            self.last_final_errors: list[float] = []

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self.eval_env.seed(self.validation_seed)
                self.last_final_errors = []
            return super()._on_step()

        def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
            super()._log_success_callback(locals_, globals_)
            if locals_["done"] and "feature_error_px" in locals_["info"]:
                self.last_final_errors.append(float(locals_["info"]["feature_error_px"]))

    return {"Checkpointer": Checkpointer, "StopOnSignal": StopOnSignal, "SaveBestNormalization": SaveBestNormalization,
            "ValidationEval": ValidationEval}


class TrainingInterrupted(Exception):
    """Training stopped by SIGINT/SIGTERM after saving a checkpoint; ``str()`` says how to resume."""

    def __init__(self, signum: int, checkpoint: Path, steps: int, resume_command: str, save_s: float) -> None:
        self.signum, self.checkpoint, self.steps, self.save_s = signum, Path(checkpoint), int(steps), float(save_s)
        self.resume_command = resume_command
        name = signal.Signals(signum).name
        parts = ["model"] + [what for kind, what in (("replay_buffer", "replay buffer"),
                                                     ("vecnormalize", "VecNormalize statistics"))
                             if checkpoint_sidecar(checkpoint, kind).is_file()]
        super().__init__(f"{name}: training stopped at {steps} steps; checkpoint {checkpoint} saved in {save_s:.2f} s "
                         f"({', '.join(parts)}). Resume with: {resume_command}")

    @property
    def exit_status(self) -> int:
        """128 + signal number (the shell's convention for a job ended by a signal)."""
        return 128 + self.signum


class _SignalGuard:
    """SIGINT/SIGTERM set ``flag['signum']`` (training stops at the next step); a second signal acts as usual."""

    def __init__(self) -> None:
        self.flag: dict[str, Any] = {"signum": None}
        self.old: dict[int, Any] = {}

    def _handler(self, signum: int, frame: Any) -> None:
        self.flag["signum"] = signum
        print(f"\n{signal.Signals(signum).name} received: saving a checkpoint at the next step "
              "(send it again to abort without saving)", file=sys.stderr, flush=True)
        signal.signal(signum, self.old.get(signum, signal.SIG_DFL))

    def __enter__(self) -> _SignalGuard:
        import threading

        if threading.current_thread() is threading.main_thread():
            for sig in (signal.SIGINT, signal.SIGTERM):
                self.old[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc: Any) -> None:
        for sig, h in self.old.items():
            signal.signal(sig, h)


def _prepare_out(out: Path, resume: bool, overwrite: bool) -> None:
    if resume:
        if not (out / "config.yaml").is_file():
            raise FileNotFoundError(f"--resume: {out} has no config.yaml of an earlier run")
        return
    if out.exists() and any(out.iterdir()):
        if not overwrite:
            hint = " (it holds a checkpoint: --resume continues it)" if latest_checkpoint(out) else ""
            raise FileExistsError(f"output directory {out} exists and is not empty{hint}; use --overwrite or --resume")
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)


def _differences(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    keys = sorted(set(old) | set(new))
    missing = object()
    return [f"{k}: {old.get(k, '<unset>')!r} (run) vs {new.get(k, '<unset>')!r} (now)" for k in keys
            if old.get(k, missing) != new.get(k, missing)]


# ---------------------------------------------------------------------------------------------- training
def train(algo: str, env_id: str, n_timesteps: int | None = None, seed: int = 0,
          env_kwargs: dict[str, Any] | None = None, config: str | Path | None = None, out: str | Path | None = None,
          n_envs: int | None = None, resume: bool = False, overwrite: bool = False, progress_bar: bool = True,
          verbose: int = 0, n_threads: int = 1, eval_freq: int | None = None, eval_episodes: int | None = None,
          save_freq: int | None = None, vec: str | None = None) -> Path:
    """Train ``algo`` on ``env_id``; return the path of the saved ``model.zip``.

    ``eval_freq`` / ``save_freq`` are in total env steps (over all ``n_envs``). SIGINT/SIGTERM: a checkpoint is
    saved and :class:`TrainingInterrupted` raised. ``resume``: continue from the newest readable checkpoint (an
    unreadable one is skipped with a warning); a ``config``, ``env_kwargs`` or ``n_envs`` differing from the run's
    is refused (ValueError naming the difference); ``n_timesteps`` sets a new target. ``vec``: the training envs'
    vector env (:func:`resolve_vec`): ``"auto"`` (default: the native batch, :func:`agents.vector.make_vec_env`,
    where it applies, else subprocesses), ``"native"``, ``"subproc"`` or ``"dummy"``.
    """
    if vec not in (None, *VEC_KINDS):
        raise ValueError(f"vec={vec!r}: choose one of {', '.join(VEC_KINDS)}")
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {list(ALGOS)}")
    import vs_gym

    if env_id not in gym.registry:
        raise ValueError(f"unknown env id {env_id!r}; known: {list(vs_gym.ENV_IDS)}")
    from agents.zoo import env_short

    out = Path(out) if out else Path("runs") / f"{env_short(env_id)}-{algo}-s{seed}"
    _prepare_out(out, resume, overwrite)
    given = {"eval_freq": eval_freq, "eval_episodes": eval_episodes, "save_freq": save_freq}
    if resume:
        with open(out / "config.yaml") as f:
            run = yaml.safe_load(f)
        if run["algo"] != algo or run["env_id"] != env_id:
            raise ValueError(f"--resume: {out} holds a {run['algo']} run on {run['env_id']}, not {algo} on {env_id}")
        if "hyperparams" not in run or "n_timesteps" not in run["hyperparams"] or "run" not in run:
            raise ValueError(f"--resume: {out / 'config.yaml'} was written by an older vs-gym; start a new run")
        hp_run = run["hyperparams"]
        if config is not None:
            hp = load_hyperparams(algo, env_id, config)
            diff = _differences({k: v for k, v in hp_run.items() if k not in ("n_timesteps", "n_envs")},
                                {k: v for k, v in hp.items() if k not in ("n_timesteps", "n_envs")})
            if diff:
                raise ValueError(f"--resume: the hyperparameters of {config} differ from the run's: {'; '.join(diff)}")
        if env_kwargs:
            kw = {"robot": "free", **hp_run.get("env_kwargs", {}), **env_kwargs}
            diff = _differences(run["env_kwargs"], kw)
            if diff:
                raise ValueError(f"--resume: --env-kwargs differ from the run's: {'; '.join(diff)}")
        if n_envs is not None and int(n_envs) != int(hp_run["n_envs"]):
            raise ValueError(f"--resume: n_envs {n_envs} differs from the run's {hp_run['n_envs']}")
        if n_timesteps is not None:
            hp_run["n_timesteps"] = int(n_timesteps)
        run["run"].update({k: int(v) for k, v in given.items() if v is not None})
        if vec is not None:
            run["run"]["vec"] = vec
    else:
        hp = load_hyperparams(algo, env_id, config)
        hp["n_timesteps"] = int(n_timesteps if n_timesteps is not None else hp.get("n_timesteps", 100_000))
        hp["n_envs"] = int(n_envs if n_envs is not None else hp.get("n_envs", 1))
        run = {
            "algo": algo, "env_id": env_id,
            "env_kwargs": {"robot": "free", **hp.get("env_kwargs", {}), **(env_kwargs or {})},
            "seed": int(seed),
            "run": {"eval_freq": int(eval_freq or EVAL_FREQ), "eval_episodes": int(eval_episodes or EVAL_EPISODES),
                    "save_freq": int(save_freq or SAVE_FREQ), "vec": vec or "auto"},
            "hyperparams": hp,  # the Zoo entry as run: n_timesteps / n_envs are the effective values
            "versions": _versions(),
        }
    atomic_write(out / "config.yaml", yaml.safe_dump(run, sort_keys=False))
    return _run(run, out, resume, progress_bar, verbose, n_threads)


def _versions() -> dict[str, str]:
    import stable_baselines3
    import torch

    import vs_gym

    return {"vs_gym": vs_gym.__version__, "stable_baselines3": stable_baselines3.__version__,
            "torch": str(torch.__version__), "python": platform.python_version()}


class LinearSchedule:
    """The Zoo's ``lin_<value>``: ``value * progress_remaining`` (1 at the start of training, 0 at its end)."""

    def __init__(self, value: float) -> None:
        self.value = float(value)

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.value

    def __repr__(self) -> str:
        return f"lin_{self.value:g}"


def schedule(value: Any, key: str) -> Any:
    """A Zoo schedule string (``lin_0.0005``) -> :class:`LinearSchedule`; numbers as they are; anything else is a
    ValueError naming ``key``."""
    if isinstance(value, str):
        if value.startswith("lin_"):
            try:
                return LinearSchedule(float(value[4:]))
            except ValueError:
                pass
        raise ValueError(f"{key}: {value!r} is neither a number nor a Zoo schedule 'lin_<number>'")
    return value


def build_model_kwargs(algo: str, hp: dict[str, Any], probe: gym.Env, n_actions: int) -> tuple[Any, dict[str, Any]]:
    """(policy, constructor kwargs) of a Zoo entry: the Python-expression strings evaluated, the dotted policy
    imported, noise built, and :class:`~agents.policies.ErrorFeatures` given the env's own ``scale``."""
    ns = _eval_namespace()
    kwargs = {k: v for k, v in hp.items() if k not in SPECIAL_KEYS}
    for key in ("policy_kwargs", "replay_buffer_class", "replay_buffer_kwargs"):
        if key in kwargs:
            kwargs[key] = _expr(kwargs[key], ns)
    if isinstance(kwargs.get("replay_buffer_class"), str):
        kwargs["replay_buffer_class"] = import_dotted(kwargs["replay_buffer_class"])
    for key in ("learning_rate", "clip_range"):
        if key in kwargs:
            kwargs[key] = schedule(kwargs[key], key)
    if isinstance(kwargs.get("train_freq"), list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    if "noise_type" in hp:
        from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

        std = float(hp.get("noise_std", 0.1)) * np.ones(n_actions)
        noise = NormalActionNoise if "normal" in hp["noise_type"] else OrnsteinUhlenbeckActionNoise
        kwargs["action_noise"] = noise(np.zeros(n_actions), std)
    policy = hp.get("policy", "MultiInputPolicy")
    if isinstance(policy, str) and "." in policy:
        policy = import_dotted(policy)
    pk = dict(kwargs.get("policy_kwargs") or {})
    from agents.policies import ErrorFeatures

    uses_error = pk.get("features_extractor_class") is ErrorFeatures or (
        isinstance(policy, type) and policy.__module__ == "agents.policies")
    if uses_error and pk.get("features_extractor_class", ErrorFeatures) is ErrorFeatures:
        fek = dict(pk.get("features_extractor_kwargs") or {})
        if "scale" not in fek:  # the env actually trained on (its kwargs included), not the config's env_id
            fek.pop("env_id", None)
            fek.pop("env_kwargs", None)
            fek["scale"] = error_scale(probe)
        pk["features_extractor_class"] = ErrorFeatures
        pk["features_extractor_kwargs"] = fek
        if normalize_kwargs(hp):
            raise ValueError("normalize must be false with the ErrorFeatures extractor (it reads raw features)")
    kwargs["policy_kwargs"] = pk
    return policy, kwargs


def _load_checkpoint(cls: Any, out: Path, venv: Any, norm_kw: dict | None) -> tuple[Any, Any, int]:
    """(model, venv, steps) of the newest readable checkpoint; unreadable ones are skipped with a warning."""
    from stable_baselines3.common.vec_env import VecNormalize

    found = checkpoints(out)
    if not found:
        raise FileNotFoundError(f"--resume: no checkpoint in {out / 'checkpoints'}")
    base = venv.venv if isinstance(venv, VecNormalize) else venv
    for path, steps in found:
        try:
            env = venv
            vn_path = checkpoint_sidecar(path, "vecnormalize")
            if norm_kw is not None:
                env = VecNormalize.load(str(vn_path), base)
            model = cls.load(str(path), env=env, device="cpu", tensorboard_log=str(out / "tb"))
            rb = checkpoint_sidecar(path, "replay_buffer")
            if hasattr(model, "load_replay_buffer"):
                model.load_replay_buffer(str(rb))
            return model, env, steps
        except Exception as e:  # noqa: BLE001 (a truncated zip/pickle raises many kinds)
            msg = f"checkpoint {path.name} is unreadable ({type(e).__name__}: {e}); falling back to the previous one"
            warnings.warn(msg, RuntimeWarning, stacklevel=2)
            print(f"warning: {msg}", file=sys.stderr)
    raise FileNotFoundError(f"--resume: no readable checkpoint in {out / 'checkpoints'}")


def _restore_history(eval_cb: Any, out: Path, steps: int) -> None:
    """Preload ``eval/evaluations.npz`` (entries up to the checkpoint) so the resumed run appends to it."""
    path = out / "eval" / "evaluations.npz"
    if not path.is_file():
        return
    d = np.load(path)
    keep = [i for i, t in enumerate(d["timesteps"]) if t <= steps]
    eval_cb.evaluations_timesteps = [int(d["timesteps"][i]) for i in keep]
    eval_cb.evaluations_results = [list(d["results"][i]) for i in keep]
    eval_cb.evaluations_length = [list(d["ep_lengths"][i]) for i in keep]
    if "successes" in d:
        eval_cb.evaluations_successes = [list(d["successes"][i]) for i in keep]
    if keep:
        eval_cb.best_mean_reward = float(max(np.mean(r) for r in eval_cb.evaluations_results))


def _run(run: dict[str, Any], out: Path, resume: bool, progress_bar: bool, verbose: int, n_threads: int) -> Path:
    import torch
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(max(1, n_threads))
    with _SignalGuard() as guard:
        algo, env_id, hp = run["algo"], run["env_id"], dict(run["hyperparams"])
        n_envs, seed, total = int(hp["n_envs"]), run["seed"], int(hp["n_timesteps"])
        settings = run["run"]
        wrappers = env_wrappers(hp.get("env_wrapper"))
        kind = resolve_vec(settings.get("vec"), run["env_kwargs"], wrappers)
        if kind == "native":
            from agents.vector import make_vec_env

            venv = make_vec_env(env_id, n_envs, seed=seed, reward_wrappers=wrappers, **run["env_kwargs"])
        else:
            venv = make_vec(env_id, run["env_kwargs"], n_envs, seed, wrappers, kind=kind)
        # the env's own reward, with the agent's action map (part of the policy, agents.wrappers)
        from agents.wrappers import action_maps

        eval_env = make_vec(env_id, run["env_kwargs"], 1, seed + VALIDATION.start, action_maps(wrappers))
        norm_kw = normalize_kwargs(hp)
        if norm_kw is not None:
            norm_kw.setdefault("norm_obs_keys", [k for k in venv.observation_space.spaces if k != "pixels"])
            venv = VecNormalize(venv, **norm_kw)
            eval_env = VecNormalize(eval_env, training=False, norm_obs=norm_kw.get("norm_obs", True),
                                    norm_reward=False, norm_obs_keys=norm_kw["norm_obs_keys"])
        if "pixels" in eval_env.observation_space.spaces:  # SB3 wraps the training env the same way
            from stable_baselines3.common.vec_env import VecTransposeImage

            eval_env = VecTransposeImage(eval_env)
        cls = algo_class(algo)
        probe = make_env(env_id, run["env_kwargs"])
        policy, kwargs = build_model_kwargs(algo, hp, probe, venv.action_space.shape[0])
        probe.close()

        done_steps = 0
        if resume:
            model, venv, done_steps = _load_checkpoint(cls, out, venv, norm_kw)
        else:
            model = cls(policy, venv, seed=seed, verbose=verbose, device="cpu", tensorboard_log=str(out / "tb"),
                        **kwargs)
        cb = _callbacks()
        ckpt_cb = cb["Checkpointer"](out, max(1, int(settings["save_freq"]) // n_envs))
        from agents.curves import ValidationCurve, truncate_curve

        curve_path = out / "eval" / "curve.csv"
        if resume:
            truncate_curve(curve_path, done_steps)
        else:
            curve_path.unlink(missing_ok=True)
        (out / "eval").mkdir(parents=True, exist_ok=True)
        meta_path = out / "metadata.json"
        wall_before = json.loads(meta_path.read_text()).get("wall_clock_s", 0.0) if resume and meta_path.is_file() \
            else 0.0
        curve_cb = ValidationCurve(curve_path, {
            "env_id": env_id, "robot": run["env_kwargs"].get("robot", "free"), "algo": algo, "seed": seed,
            "run": out.name}, wall_offset_s=wall_before)
        # SB3 warns when the eval env is not the training env's class: here it never is (native batch vs one env)
        warnings.filterwarnings("ignore", message="Training and eval env are not of the same type")
        eval_cb = cb["ValidationEval"](
            eval_env, n_eval_episodes=int(settings["eval_episodes"]), validation_seed=seed + VALIDATION.start,
            eval_freq=max(1, int(settings["eval_freq"]) // n_envs), log_path=str(out / "eval"),
            best_model_save_path=str(out), deterministic=True, verbose=verbose, callback_after_eval=curve_cb,
            callback_on_new_best=cb["SaveBestNormalization"](out / "best_model.vecnormalize.pkl"))
        if resume:
            _restore_history(eval_cb, out, done_steps)
        t0 = time.time()
        remaining = max(0, total - done_steps)
        if remaining:
            model.learn(total_timesteps=remaining, callback=CallbackList([ckpt_cb, eval_cb, cb["StopOnSignal"](
                guard.flag)]), progress_bar=progress_bar, reset_num_timesteps=not resume, tb_log_name=algo)
        signum = guard.flag["signum"]
        steps = int(model.num_timesteps)
        if signum is not None:
            t1 = time.time()
            ckpt = save_checkpoint(model, out, steps)
            save_s = time.time() - t1
            _write_metadata(out, run, steps, time.time() - t0, done_steps, interrupted=True)
            venv.close()
            eval_env.close()
            cmd = (f"python3 -m agents.cli train --algo {algo} --env {env_id} --out {out} --resume"
                   + ("" if run["seed"] == 0 else f" --seed {run['seed']}"))
            raise TrainingInterrupted(signum, ckpt, steps, cmd, save_s)
        last_eval = eval_cb.evaluations_timesteps[-1] if eval_cb.evaluations_timesteps else None
        if remaining and last_eval != steps:
            eval_cb.eval_freq = 1  # a run shorter than eval_freq (or ending between two) still ends evaluated
            eval_cb.on_step()
        if ckpt_cb.last != steps and not (checkpoints(out) and checkpoints(out)[0][1] == steps):
            save_checkpoint(model, out, steps)
        atomic_write(out / "model.zip", model.save)
        if norm_kw is not None:
            atomic_write(out / "vecnormalize.pkl", venv.save, binary_file=False)
        _write_metadata(out, run, steps, time.time() - t0, done_steps, interrupted=False)
        venv.close()
        eval_env.close()
    return out / "model.zip"


def _write_metadata(out: Path, run: dict[str, Any], steps: int, wall: float, resumed_from: int,
                    interrupted: bool) -> None:
    """``metadata.json``: wall clock accumulated over every session of the run."""
    meta_path = out / "metadata.json"
    meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {"wall_clock_s": 0.0}
    meta.update({"algo": run["algo"], "env_id": run["env_id"], "timesteps": steps,
                 "wall_clock_s": round(float(meta.get("wall_clock_s", 0.0)) + wall, 2), "seed": run["seed"],
                 "n_envs": int(run["hyperparams"]["n_envs"]), "resumed_from": resumed_from or None,
                 "sessions": int(meta.get("sessions", 0)) + 1, "interrupted": interrupted})
    ev = out / "eval" / "evaluations.npz"
    if ev.is_file():
        d = np.load(ev)
        if "successes" in d and len(d["successes"]):
            meta["eval_success_rate_last"] = float(np.mean(d["successes"][-1]))
            meta["eval_success_rate_best"] = float(np.max(np.mean(d["successes"], axis=1)))
    atomic_write(meta_path, json.dumps(meta, indent=2))
