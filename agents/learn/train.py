"""``vs-gym train``: Stable-Baselines3 training from RL Baselines3 Zoo hyperparameter files.

``agents/configs/<algo>.yaml`` is in the Zoo's own format (one complete entry per env id; ``default`` only a
fallback), so ``python -m rl_zoo3.train --conf-file agents/configs/sac.yaml ...`` reads the same file. Keys handled
here (as the Zoo does): ``policy`` (SB3 name or dotted class), ``n_timesteps``, ``n_envs``, ``normalize`` (bool, dict
or Python-expression string of VecNormalize kwargs), ``env_wrapper`` (dotted class, ``{class: kwargs}`` or a list),
``env_kwargs``, ``policy_kwargs`` / ``replay_buffer_class`` / ``replay_buffer_kwargs`` (Python-expression strings),
``noise_type`` / ``noise_std``; everything else goes to the algorithm's constructor.

Layout of an output directory::

    DIR/model.zip  DIR/config.yaml  DIR/metadata.json  [DIR/vecnormalize.pkl]
    DIR/best_model.zip [DIR/best_model.vecnormalize.pkl]
    DIR/checkpoints/ckpt_<N>_steps.zip (+ ckpt_replay_buffer_<N>_steps.pkl, ckpt_vecnormalize_<N>_steps.pkl)
    DIR/eval/evaluations.npz  DIR/tb/

Everything is checked before anything is written (the numbers, the config, the env kwargs: one env is built in
this process before any worker starts); a refused run is one line and leaves nothing behind. SIGINT (Ctrl-C) and
SIGTERM, to this process or to its whole process group (Slurm; subprocess workers ignore them), stop training at
the next step and save a checkpoint (exit status 128 + the signal under ``vs-gym train``); ``vs-gym train ...
--resume`` continues it. ``metadata.json`` is rewritten at each checkpoint and evaluation, so after a ``kill -9``
the resumed run's wall clock goes on from its checkpoint's; ``eval/evaluations.npz`` and ``best_model.zip`` are
replaced atomically.
"""

from __future__ import annotations

# Lazy (inside the functions that need them; python3 -X importtime on top of `import agents.cli`): torch (~1.7 s),
# stable_baselines3 (~2.2 s with torch), agents.learn.policies and agents.learn.vector (SB3),
# agents.learn.curves.ValidationCurve (an SB3 class). Every vs-gym command imports this module at start-up.
import copy
import functools
import inspect
import json
import os
import platform
import shlex
import shutil
import signal
import sys
import threading
import time
import types
import typing
import warnings
from multiprocessing import resource_tracker
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

import vs_gym  # noqa: F401
from agents import ALGOS, algo_class, checkpoint_sidecar, checkpoint_steps
from agents.atomic import atomic_write
from agents.configfile import env_wrappers, import_dotted  # noqa: F401 (import_dotted: re-exported)
from agents.learn import curves
from agents.learn.curves import truncate_curve
from agents.learn.splits import DEFAULT_TIER, check_tier, train_split
from agents.learn.warmstart import WarmStart, check_critic_warmup, critic_warmup_callback, read_init
from agents.learn.wrappers import action_maps
from agents.learn.zoo import env_short
from agents.seeds import VALIDATION
from vs_gym.env import failure_mask
from vs_gym.vector_env import unbatchable

#: hyperparameter YAMLs shipped with the package (package data: the same folder in a checkout and an installed wheel)
CONFIG_DIR = Path(__file__).resolve().parents[1] / "configs"
#: keys of the old vs-gym-only format and what replaces them
LEGACY_KEYS = {
    "her": "replay_buffer_class: HerReplayBuffer and replay_buffer_kwargs: \"dict(n_sampled_goal=4, "
           "goal_selection_strategy='future')\"",
    "reward_shaping": "env_wrapper: [{agents.learn.train.ShapedReward: {...}}]",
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
                         "agents.learn.policies.<SAC|TD3|PPO>ErrorPolicy (ErrorFeatures extractor)")
    if old:
        raise ValueError(f"{source}: key(s) {old} are not RL Zoo keys; use "
                         + "; ".join(f"{k} -> {LEGACY_KEYS[k]}" for k in old))
    if hp.get("frame_stack"):
        raise ValueError(f"{source}: frame_stack is not supported by vs-gym train")
    rb = hp.get("replay_buffer_class")  # a config's name, or the class given through the Python API
    if str(getattr(rb, "__name__", rb)).rsplit(".", 1)[-1] == "HerReplayBuffer":
        for cls, kwargs in env_wrappers(hp.get("env_wrapper")):
            goal_free = [k for k in ShapedReward.GOAL_FREE_TERMS if kwargs.get(k)]
            if isinstance(cls, type) and issubclass(cls, ShapedReward) and goal_free:
                raise ValueError(f"{source}: ShapedReward's {goal_free} read the pose error and the success of the "
                                 "episode's own goal from info, which HER's goal relabelling cannot change (its "
                                 "relabelled rewards would be wrong): drop them, or drop replay_buffer_class "
                                 "HerReplayBuffer")


def _eval_namespace() -> dict[str, Any]:
    """Names a Zoo config's Python-expression strings may use (the Zoo evaluates them among its own imports)."""
    import torch
    from stable_baselines3 import HerReplayBuffer

    return {"__builtins__": {}, "dict": dict, "list": list, "tuple": tuple, "float": float, "int": int,
            "True": True, "False": False, "None": None, "nn": torch.nn, "th": torch, "np": np,
            "HerReplayBuffer": HerReplayBuffer}


def _expr(value: Any, ns: dict[str, Any], key: str = "value") -> Any:
    if not isinstance(value, str):
        return value
    try:
        return eval(value, ns)  # noqa: S307 (config files are code, as in the Zoo)
    except Exception as e:  # noqa: BLE001 (a config's expression may raise anything)
        raise ValueError(f"{key}: cannot evaluate {value!r} ({type(e).__name__}: {_one_line(e)})") from None


def _one_line(e: BaseException) -> str:
    """An exception's message on one line (a one-line error never carries a multi-line message)."""
    return " ".join(str(e).split()) or type(e).__name__


def normalize_kwargs(hp: dict[str, Any]) -> dict[str, Any] | None:
    """VecNormalize kwargs of ``normalize`` by the Zoo's own rule (rl_zoo3's ExperimentManager: true, a dict or a
    string; gamma from the algo), or None (:func:`agents.learn.zoo_manager.zoo_normalize_kwargs`)."""
    norm = hp.get("normalize", False)
    if isinstance(norm, str):  # checked here first: a bad string is a ValueError naming the key
        _expr(norm, {"__builtins__": {}, "dict": dict, "True": True, "False": False}, "normalize")
    if not norm:
        return None
    from agents.learn.zoo_manager import zoo_normalize_kwargs

    return zoo_normalize_kwargs(hp)


def _spec_id(env: gym.Env) -> str:
    """The registered id of ``env`` (the Zoo's manager looks its entry point up)."""
    spec = getattr(env, "spec", None) or getattr(env.unwrapped, "spec", None)
    if spec is None:
        raise ValueError("the env has no registered id: give env_id")
    return str(spec.id)


def __getattr__(name: str) -> Any:
    if name == "error_scale":  # lives with the extractor that uses it
        from agents.learn.policies import error_scale

        return error_scale
    if name == "ErrorFeatures":  # older pickles and tests name agents.learn.train.ErrorFeatures
        from agents.learn.policies import ErrorFeatures

        return ErrorFeatures
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# ---------------------------------------------------------------------------------------------- environments
class ShapedReward(gym.Wrapper):
    """Training-only reward (vectorised; HER-safe without the pose terms)::

        -linear_weight*min(err/scale_px, cap) - log_weight*min(log(1 + err/log_px) / log(1 + log_cap_px/log_px), 1)
        - penalty*failed + bonus*(err < bonus_px)
        - pose_weight*min(log(1 + q/0.1) / log(1 + 100), 1) + (precise_bonus if q <= 1 else imprecise_bonus)*succeeded

    with ``bonus_px`` the success threshold (2 px) unless given (a smaller one pays only for being deeper inside), and
    ``q = max(pose_error_m / precise_m, pose_error_rad / precise_rad)`` the simulator's pose error (``info``)
    over the precision bounds (q <= 1: precise) and ``succeeded`` the success termination: optional terms (default
    off) for agents that must stop settled and precise (success v2), not just inside the 2 px set. Those
    (:attr:`GOAL_FREE_TERMS`) read the episode's own goal from ``info``, so HER cannot relabel them: a config that
    combines them with ``HerReplayBuffer`` is refused (:func:`check_hyperparams`).

    The log term is bounded by 1 per step (so a failure, ``penalty``, stays worse than a slow episode) and is
    steep near the goal (2 px vs 10 px: 0.22 per step, against 0.08 for the linear term), which the strict 2 px
    success criterion needs.

    The env's dense reward saturates at 200 px (100 px before); most PointsFace starts are 80-260 px away, so a
    saturated reward is flat there. Evaluation always uses the unwrapped env's own reward and success criterion.
    """

    #: the terms computed from ``info`` (the episode's own goal) rather than from the goal given to compute_reward
    GOAL_FREE_TERMS = ("pose_weight", "precise_bonus", "imprecise_bonus")

    def __init__(self, env: gym.Env, scale_px: float = 100.0, cap: float = 3.0, bonus: float = 0.0,
                 penalty: float | None = None, log_weight: float = 0.0, log_px: float = 2.0,
                 log_cap_px: float = 300.0, linear_weight: float = 1.0, pose_weight: float = 0.0,
                 precise_bonus: float = 0.0, imprecise_bonus: float = 0.0, precise_m: float = 0.005,
                 precise_rad: float = 0.017453292519943295, bonus_px: float | None = None) -> None:
        super().__init__(env)
        u = env.unwrapped
        self.scale_px, self.cap, self.bonus = float(scale_px), float(cap), float(bonus)
        self.log_weight, self.log_px, self.log_cap_px = float(log_weight), float(log_px), float(log_cap_px)
        self.linear_weight = float(linear_weight)
        self.pose_weight, self.precise_bonus, self.imprecise_bonus = (float(pose_weight), float(precise_bonus),
                                                                      float(imprecise_bonus))
        self.precise_m, self.precise_rad = float(precise_m), float(precise_rad)
        self.penalty = float(u.scenario.failure_penalty if penalty is None else penalty)
        if bonus_px is not None and (isinstance(bonus_px, bool) or not isinstance(bonus_px, (int, float))
                                     or not (np.isfinite(bonus_px) and bonus_px > 0)):
            raise ValueError(f"bonus_px must be a positive number of pixels or None, got {bonus_px!r}")
        self.bonus_px = None if bonus_px is None else float(bonus_px)

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        err = self.env.unwrapped.error_px(achieved_goal, desired_goal)
        failed = failure_mask(info, np.shape(err))
        thr = self.env.unwrapped.scenario.success_threshold_px if self.bonus_px is None else self.bonus_px
        r = -self.linear_weight * np.minimum(err / self.scale_px, self.cap) - self.penalty * failed
        if self.log_weight:
            log_err = np.log1p(err / self.log_px) / np.log1p(self.log_cap_px / self.log_px)
            r = r - self.log_weight * np.minimum(log_err, 1.0)
        if self.pose_weight or self.precise_bonus or self.imprecise_bonus:
            q = np.maximum(info_values(info, "pose_error_m", np.shape(err)) / self.precise_m,
                           info_values(info, "pose_error_rad", np.shape(err)) / self.precise_rad)
            r = r - self.pose_weight * np.minimum(np.log1p(q / 0.1) / np.log1p(100.0), 1.0)
            r = r + success_mask(info, np.shape(err)) * np.where(q <= 1.0, self.precise_bonus, self.imprecise_bonus)
        return r + self.bonus * ((err < thr) & (failed == 0))

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        obs, _, term, trunc, info = self.env.step(action)
        return obs, float(self.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)), term, trunc, info


def success_mask(info: Any, shape: tuple[int, ...]) -> np.ndarray:
    """1.0 where ``info`` reports a success termination (dict, or a sequence/array of dicts)."""
    def one(d: Any) -> float:
        return float(isinstance(d, dict) and d.get("termination_reason") == "success")

    if isinstance(info, dict) or info is None:
        return np.full(shape, one(info) if info else 0.0)
    return np.array([one(d) for d in np.asarray(info, dtype=object).ravel()]).reshape(shape)


def info_values(info: Any, key: str, shape: tuple[int, ...]) -> np.ndarray:
    """``info[key]`` as floats of ``shape`` (dict, or a sequence/array of dicts; 0 where absent)."""
    if isinstance(info, dict) or info is None:
        return np.full(shape, float((info or {}).get(key, 0.0)))
    return np.array([float(d.get(key, 0.0)) if isinstance(d, dict) else 0.0
                     for d in np.asarray(info, dtype=object).ravel()]).reshape(shape)


#: the signals a training run handles (:class:`_SignalGuard`) and its subprocess workers ignore
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _ignore_stop_signals() -> None:
    """In a subprocess worker: ignore SIGINT/SIGTERM (a Ctrl-C or a Slurm SIGTERM reaches the whole process group;
    the trainer stops, saves and closes the workers itself), then unblock them (:func:`make_vec` starts the workers
    with them blocked, so one sent before this point is discarded instead of killing the worker)."""
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    if hasattr(signal, "pthread_sigmask"):
        signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_SIGNALS)


def make_env(env_id: str, env_kwargs: dict[str, Any] | None = None, wrappers: list | None = None,
             seed: int | None = None, task_wrappers: list | None = None) -> gym.Env:
    """One env: ``gym.make``, the task wrappers of the tier's training split (``task_wrappers``:
    :meth:`agents.learn.splits.TrainSplit.task_wrappers`, the start pool and the robust tier's gaps), Monitor, then
    the ``env_wrapper`` classes (the Zoo's order). ``import vs_gym`` first so the ids are registered in subprocesses
    too. A bad env kwarg or wrapper kwarg is a one-line ValueError naming it."""
    from stable_baselines3.common.monitor import Monitor


    kw = dict(env_kwargs or {})
    try:
        env = gym.make(env_id, **kw)
    except (ValueError, TypeError) as e:
        raise ValueError(f"{env_id} refuses env kwargs {kw}: {_one_line(e)}") from None
    for cls, wkw in task_wrappers or []:
        try:
            env = cls(env, **wkw)
        except (ValueError, TypeError) as e:
            raise ValueError(f"training split wrapper {cls.__module__}.{cls.__qualname__} {wkw}: "
                             f"{_one_line(e)}") from None
    env = Monitor(env, info_keywords=("is_success",))
    for cls, wkw in wrappers or []:
        try:
            env = cls(env, **wkw)
        except (ValueError, TypeError) as e:
            raise ValueError(f"env_wrapper {cls.__module__}.{cls.__qualname__} {wkw}: {_one_line(e)}") from None
    if seed is not None:
        env.reset(seed=seed)
        env.action_space.seed(seed)
    return env


def _worker_env(*args: Any) -> gym.Env:
    """:func:`make_env` in a ``SubprocVecEnv`` worker, which ignores SIGINT/SIGTERM (the trainer handles them)."""
    _ignore_stop_signals()
    return make_env(*args)


#: the ``vec`` choices of :func:`train`
VEC_KINDS = ("auto", "native", "subproc", "dummy")


def resolve_vec(vec: str | None, env_kwargs: dict[str, Any], wrappers: list | None = None) -> str:
    """``auto`` (or None) -> ``native`` where the native batch runs these env kwargs (free camera, features) and
    every ``env_wrapper`` is a reward wrapper or an action map (what it applies), else ``subproc``; ``native``,
    ``subproc`` and ``dummy`` as given."""
    if vec in (None, "auto"):
        batchable = all("compute_reward" in vars(c) or "transform" in vars(c) for c, _ in wrappers or [])
        return "native" if batchable and unbatchable({"robot": "free", **env_kwargs}) is None else "subproc"
    if vec not in ("native", "subproc", "dummy"):
        raise ValueError(f"unknown vec {vec!r}; one of auto, native, subproc, dummy")
    return vec


def make_vec(env_id: str, env_kwargs: dict, n_envs: int, seed: int, wrappers: list | None = None,
             kind: str = "subproc", task_wrappers: list | None = None) -> Any:
    """SB3's ``SubprocVecEnv`` (``kind="subproc"``, more than one env) or ``DummyVecEnv`` (``"dummy"``: the envs
    stepped in turn in this process) of :func:`make_env` envs seeded ``seed + i``.

    The subprocess workers are spawned with SIGINT/SIGTERM blocked (the signal mask survives ``exec``) and ignore
    them from their first step on, so a signal to the whole process group (Ctrl-C, Slurm's SIGTERM) leaves them
    running for the trainer to save a checkpoint; one that reaches the trainer meanwhile is delivered once they
    have started."""
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    if not (n_envs > 1 and kind == "subproc"):
        return DummyVecEnv([functools.partial(make_env, env_id, env_kwargs, wrappers, seed + i, task_wrappers)
                            for i in range(n_envs)])
    fns = [functools.partial(_worker_env, env_id, env_kwargs, wrappers, seed + i, task_wrappers) for i in range(n_envs)]
    if not hasattr(signal, "pthread_sigmask"):
        return SubprocVecEnv(fns, start_method="spawn")

    resource_tracker.ensure_running()  # starting it unblocks SIGINT/SIGTERM in this thread: start it first
    old = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        return SubprocVecEnv(fns, start_method="spawn")
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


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
        """Atomic checkpoints every ``save_freq`` calls (the model's steps are ``n_envs`` times the calls); with a
        ``session``, the wall clock at each checkpoint goes to ``metadata.json`` first (a resume after a kill
        continues the clock from it)."""

        def __init__(self, out: Path, save_freq: int, session: Any = None) -> None:
            super().__init__()
            self.out, self.save_freq, self.last, self.session = Path(out), int(save_freq), None, session

        def _on_step(self) -> bool:
            if self.save_freq > 0 and self.n_calls % self.save_freq == 0:
                if self.session is not None:
                    self.session.record_checkpoint(self.num_timesteps)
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

    class SaveBest(BaseCallback):
        """``callback_on_new_best``: ``best_model.zip`` and its VecNormalize statistics, each written atomically
        (SB3's own save writes the zip in place)."""

        def __init__(self, out: Path) -> None:
            super().__init__()
            self.out = Path(out)

        def _on_step(self) -> bool:
            vn = self.model.get_vec_normalize_env()
            if vn is not None:
                atomic_write(self.out / "best_model.vecnormalize.pkl", vn.save, binary_file=False)
            atomic_write(self.out / "best_model.zip", self.model.save)
            return True

    class Stopped(Exception):
        """Raised inside an evaluation once a signal has been received (the evaluation is dropped)."""

    class ValidationEval(EvalCallback):
        """SB3's EvalCallback on the same validation starts every time (the eval env reseeded with
        ``validation_seed`` before each evaluation, so a curve's points differ by the policy only); it also
        keeps each episode's final feature error (``last_final_errors``, px) for
        :class:`agents.learn.curves.ValidationCurve`. ``evaluations.npz`` is replaced atomically after each evaluation
        (SB3 writes it in place, so a kill could truncate it); an evaluation under way when a signal arrives
        (``stop_flag``) is dropped and training stops. ``session``: its ``metadata.json`` is written after each
        evaluation."""

        def __init__(self, *args: Any, validation_seed: int, stop_flag: dict[str, Any] | None = None,
                     session: Any = None, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.validation_seed = int(validation_seed)
            self.stop_flag = {} if stop_flag is None else stop_flag
            self.session = session
            self.last_final_errors: list[float] = []

        def _on_step(self) -> bool:
            if not (self.eval_freq > 0 and self.n_calls % self.eval_freq == 0):
                return True
            self.eval_env.seed(self.validation_seed)
            self.last_final_errors = []
            final = None if self.log_path is None else Path(self.log_path + ".npz")
            partial = None if final is None else final.with_name(".evaluations.partial.npz")
            log_path = self.log_path
            if partial is not None:
                partial.unlink(missing_ok=True)
                self.log_path = str(partial)  # SB3 writes here; the complete file then replaces evaluations.npz
            try:
                cont = super()._on_step()
            except Stopped:
                return False
            finally:
                self.log_path = log_path
            if partial is not None and partial.is_file():
                atomic_write(final, partial.read_bytes())
                partial.unlink()
            if self.session is not None:
                self.session.write(self.num_timesteps, interrupted=True)
            return cont

        def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
            if self.stop_flag.get("signum") is not None:
                raise Stopped
            super()._log_success_callback(locals_, globals_)
            if locals_["done"] and "feature_error_px" in locals_["info"]:
                self.last_final_errors.append(float(locals_["info"]["feature_error_px"]))

    return {"Checkpointer": Checkpointer, "StopOnSignal": StopOnSignal, "SaveBest": SaveBest,
            "SaveBestNormalization": SaveBest, "ValidationEval": ValidationEval}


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


def resume_command(algo: str, env_id: str, out: str | Path) -> str:
    """The ``vs-gym train ... --resume`` command line that continues the run in ``out``."""
    return " ".join(shlex.quote(str(p)) for p in ("vs-gym", "train", "--algo", algo, "--env", env_id, "--out", out,
                                                  "--resume"))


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
        if threading.current_thread() is threading.main_thread():
            for sig in STOP_SIGNALS:
                self.old[sig] = signal.signal(sig, self._handler)
        return self

    def __exit__(self, *exc: Any) -> None:
        for sig, h in self.old.items():
            signal.signal(sig, h)


# ---------------------------------------------------------------------------------------------- validation
def _count(name: str, value: Any, minimum: int = 1) -> int:
    """``value`` as an int >= ``minimum``, else a one-line ValueError naming ``name`` (a flag or a config key)."""
    integral = isinstance(value, (int, np.integer)) or (isinstance(value, float) and value.is_integer())
    if isinstance(value, bool) or not integral or value < minimum:
        raise ValueError(f"{name} must be an integer >= {minimum}, got {value!r}")
    return int(value)


def _check_out(out: Path, overwrite: bool) -> None:
    """Refuse an ``out`` that is a file, or a non-empty directory without ``overwrite``; writes nothing."""
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"output directory {out} exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and not overwrite:
        hint = " (it holds a checkpoint: --resume continues it)" if latest_checkpoint(out) else ""
        raise FileExistsError(f"output directory {out} exists and is not empty{hint}; use --overwrite or --resume")


def _prepare_out(out: Path) -> Path | None:
    """Empty ``out`` (checked by :func:`_check_out`) or create it; the topmost directory created, else None."""
    if out.is_dir():
        for child in out.iterdir():
            shutil.rmtree(child) if child.is_dir() and not child.is_symlink() else child.unlink()
        return None
    top = out
    while not top.parent.exists():
        top = top.parent
    out.mkdir(parents=True, exist_ok=True)
    return top


def _discard(out: Path, created: Path | None) -> None:
    """Undo :func:`_prepare_out` for a run refused before it trained: a refused run leaves nothing behind."""
    if created is not None:
        shutil.rmtree(created, ignore_errors=True)
    elif out.is_dir():
        for child in out.iterdir():
            shutil.rmtree(child, ignore_errors=True) if child.is_dir() and not child.is_symlink() else \
                child.unlink(missing_ok=True)


def _differences(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    keys = sorted(set(old) | set(new))
    missing = object()
    return [f"{k}: {old.get(k, '<unset>')!r} (run) vs {new.get(k, '<unset>')!r} (now)" for k in keys
            if old.get(k, missing) != new.get(k, missing)]


def _read_metadata(path: Path) -> dict[str, Any]:
    """``metadata.json`` of a run to resume ({} if absent), its clock fields checked; a corrupt file is a one-line
    ValueError naming it."""
    if not path.is_file():
        return {}
    try:
        meta = json.loads(path.read_text())
        if not isinstance(meta, dict):
            raise ValueError(f"expected a JSON object, got {type(meta).__name__}")
        for key in ("wall_clock_s", "wall_clock_total_s"):
            if key in meta:
                float(meta[key])
        int(meta.get("sessions", 0))
        {int(k): float(v) for k, v in (meta.get("checkpoint_wall_clock_s") or {}).items()}
    except (OSError, UnicodeDecodeError, ValueError, TypeError, AttributeError) as e:
        raise ValueError(f"--resume: {path} is corrupt ({type(e).__name__}: {_one_line(e)}); repair or delete it "
                         "(deleting it loses the wall clock of the earlier sessions)") from None
    return meta


def _resume_settings(out: Path, algo: str, env_id: str, config: str | Path | None, env_kwargs: dict[str, Any] | None,
                     n_envs: int | None, n_timesteps: int | None, given: dict[str, int | None],
                     vec: str | None, tier: str | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
    """(run config, metadata) of the run in ``out`` with this call's new target and run settings; refuses (one-line
    errors, nothing written) another algo, env, tier, config, env kwargs or n_envs, a corrupt config.yaml or
    metadata.json, a run without a checkpoint and a target below the steps already trained."""
    cfg_path = out / "config.yaml"
    if not cfg_path.is_file():
        raise FileNotFoundError(f"--resume: {out} has no config.yaml of an earlier run")
    try:
        run = yaml.safe_load(cfg_path.read_text())
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as e:
        raise ValueError(f"--resume: {cfg_path} is unreadable ({type(e).__name__}: {_one_line(e)})") from None
    if not isinstance(run, dict) or not isinstance(run.get("hyperparams"), dict) \
            or "n_timesteps" not in run["hyperparams"] or not isinstance(run.get("run"), dict):
        raise ValueError(f"--resume: {cfg_path} is not a run config of this vs-gym (written by an older one?); "
                         "start a new run")
    if run.get("algo") != algo or run.get("env_id") != env_id:
        raise ValueError(f"--resume: {out} holds a {run.get('algo')} run on {run.get('env_id')}, not {algo} on "
                         f"{env_id}")
    run_tier = run.get("tier", DEFAULT_TIER)  # a run of an older vs-gym trained on the easy tier
    if tier is not None and tier != run_tier:
        raise ValueError(f"--resume: --tier {tier} differs from the run's tier {run_tier} (one run trains on one "
                         "training split)")
    latest = latest_checkpoint(out)
    if latest is None:
        raise FileNotFoundError(f"--resume: no checkpoint in {out / 'checkpoints'}")
    meta = _read_metadata(out / "metadata.json")
    hp_run = run["hyperparams"]
    if config is not None:
        hp = load_hyperparams(algo, env_id, config)
        diff = _differences({k: v for k, v in hp_run.items() if k not in ("n_timesteps", "n_envs")},
                            {k: v for k, v in hp.items() if k not in ("n_timesteps", "n_envs")})
        if diff:
            raise ValueError(f"--resume: the hyperparameters of {config} differ from the run's: {'; '.join(diff)}")
    if env_kwargs:
        split_kw = (run.get("split") or {}).get("env_kwargs") or {}
        kw = {"robot": "free", **hp_run.get("env_kwargs", {}), **split_kw, **env_kwargs}
        diff = _differences(run["env_kwargs"], kw)
        if diff:
            raise ValueError(f"--resume: --env-kwargs differ from the run's: {'; '.join(diff)}")
    if n_envs is not None and int(n_envs) != int(hp_run["n_envs"]):
        raise ValueError(f"--resume: --n-envs {n_envs} differs from the run's {hp_run['n_envs']} (its replay buffer "
                         "and checkpoints hold that many envs)")
    episodes = given.get("eval_episodes")
    if episodes is not None and int(episodes) != int(run["run"].get("eval_episodes", EVAL_EPISODES)):
        raise ValueError(f"--resume: --eval-episodes {episodes} differs from the run's "
                         f"{run['run'].get('eval_episodes')} (one validation curve has one episode count)")
    if n_timesteps is not None:
        if int(n_timesteps) < latest[1]:
            raise ValueError(f"--resume: -n/--n-timesteps {n_timesteps} is below the {latest[1]} steps the run has "
                             f"already trained ({latest[0].name})")
        hp_run["n_timesteps"] = int(n_timesteps)
    run["run"].update({k: int(v) for k, v in given.items() if v is not None})
    if vec is not None:
        run["run"]["vec"] = vec
    return run, meta


#: the plain types a constructor argument's annotation may name that :func:`_check_constructor` checks a value against
_PLAIN = {int: "an integer", float: "a number", bool: "true or false", str: "a string", type(None): "null"}


def _members(annotation: Any) -> tuple[Any, ...]:
    """The types a (union) annotation names."""
    union = isinstance(annotation, types.UnionType) or typing.get_origin(annotation) is typing.Union
    return typing.get_args(annotation) if union else (annotation,)


def _admits(annotation: Any, value: Any) -> bool | None:
    """Whether ``value`` fits ``annotation`` (None: the annotation names something other than plain types, e.g. a
    schedule or a class, which the constructor checks itself). An integer fits ``float``; a bool fits only
    ``bool``."""
    members = _members(annotation)
    if not all(m in _PLAIN for m in members):
        return None
    if isinstance(value, bool):
        return bool in members
    return any(isinstance(value, m) or (m is float and isinstance(value, int)) for m in members)


def _check_constructor(cls: Any, kwargs: dict[str, Any], source: Any) -> None:
    """ValueError naming hyperparameters the algorithm's constructor does not take, or a value its annotation does
    not admit (``n_steps: many``; the constructor's signature is the schema of a Zoo entry's algorithm keys), instead
    of a TypeError after the envs are built."""
    params = inspect.signature(cls.__init__).parameters
    if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values()):
        return
    reserved = sorted(k for k in kwargs if k in ("env", "seed", "verbose", "device", "tensorboard_log"))
    if reserved:
        raise ValueError(f"{source}: {reserved} are set by vs-gym train, not by the config")
    unknown = sorted(k for k in kwargs if k not in params)
    if unknown:
        raise ValueError(f"{source}: {unknown} are neither RL Zoo keys nor {cls.__name__} arguments")
    for k, v in kwargs.items():
        annotation = params[k].annotation
        if _admits(annotation, v) is False:
            want = " or ".join(_PLAIN[m] for m in _members(annotation))
            raise ValueError(f"{source}: {k} must be {want} ({cls.__name__}'s argument), got {v!r}")


# ---------------------------------------------------------------------------------------------- training
def train(algo: str, env_id: str, n_timesteps: int | None = None, seed: int = 0,
          env_kwargs: dict[str, Any] | None = None, config: str | Path | None = None, out: str | Path | None = None,
          n_envs: int | None = None, resume: bool = False, overwrite: bool = False, progress_bar: bool = True,
          verbose: int = 0, n_threads: int = 1, eval_freq: int | None = None, eval_episodes: int | None = None,
          save_freq: int | None = None, vec: str | None = None, tier: str | None = None,
          init_from: str | Path | None = None, critic_warmup: int | None = None) -> Path:
    """Train ``algo`` on ``env_id``; return the path of the saved ``model.zip``.

    Everything is checked before anything is written (numbers, config, env kwargs and wrappers: one env is built
    here, before any worker starts); a refused run raises a one-line ValueError (or FileNotFoundError /
    FileExistsError) and leaves ``out`` as it found it, and so does a failure before the first step.

    ``eval_freq`` / ``save_freq`` are in total env steps (over all ``n_envs``). SIGINT/SIGTERM (to this process
    or to its whole process group, subprocess workers included): a checkpoint is saved and
    :class:`TrainingInterrupted` raised. ``resume``: continue from the newest readable checkpoint (an unreadable
    one is skipped with a warning) with a new ``n_timesteps`` target, ``save_freq``, ``eval_freq`` or ``vec``
    if given; another ``algo``, ``env_id``, ``config``, ``env_kwargs``, ``n_envs`` or ``eval_episodes`` than the
    run's is refused (ValueError naming the difference). ``vec``: the training envs' vector env
    (:func:`resolve_vec`): ``"auto"`` (default: the native batch, :func:`agents.learn.vector.make_vec_env`, where it
    applies, else subprocesses), ``"native"``, ``"subproc"`` or ``"dummy"``.

    ``tier``: the training split (:func:`agents.learn.splits.train_split`; default ``easy``, the scenario's seeded
    starts as before): its env kwargs and task wrappers, its starts from the training seed range (a start pool for
    the explicit-start tiers), the validation curve on the same tier's validation split; recorded as ``tier`` (and
    ``split``) in ``config.yaml`` and ``metadata.json``. Env kwargs that contradict the split's are refused.

    ``init_from``: start from the weights of a trained agent (a shipped ``<algo>.json``, read without unpickling, or
    a run's ``.zip``; the Zoo's ``--trained-agent``): every network weight is copied into the new run's model, which
    the config builds (so the two networks must match: a mismatch is refused naming the file before the first
    step); PPO's state-independent exploration ``log_std`` is the exception, it comes from the config's
    ``log_std_init`` (how much the fine-tuning explores is the new run's choice). Recorded in ``config.yaml``
    (``init_from`` with the file's SHA-256). Not with ``resume``. ``critic_warmup``: SAC and TD3 hold the actor
    still for that many gradient updates (:func:`agents.learn.warmstart.critic_warmup_callback`; a run setting,
    kept on resume).

    Prints the final validation success (the last evaluation's success rate) and warns (one line) when no
    gradient step was taken (``n_timesteps`` not past ``learning_starts``).
    """
    if vec not in (None, *VEC_KINDS):
        raise ValueError(f"vec={vec!r}: choose one of {', '.join(VEC_KINDS)}")
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {list(ALGOS)}")
    if tier is not None:
        check_tier(tier)

    if env_id not in gym.registry:
        raise ValueError(f"unknown env id {env_id!r}; known: {list(vs_gym.ENV_IDS)}")
    flags = {"-n/--n-timesteps": n_timesteps, "--n-envs": n_envs, "--eval-freq": eval_freq,
             "--eval-episodes": eval_episodes, "--save-freq": save_freq}
    for name, value in flags.items():
        if value is not None:
            _count(name, value)
    _count("--threads", n_threads)
    _count("--seed", seed, minimum=0)
    if env_kwargs is not None and not isinstance(env_kwargs, dict):
        raise ValueError(f"--env-kwargs must be a mapping, got {env_kwargs!r}")

    if init_from is not None and resume:
        raise ValueError("--init-from starts a new run from trained weights; --resume continues a run from its own "
                         "checkpoint: give one of them")
    init = None if init_from is None else read_init(init_from, algo)
    if critic_warmup is not None:
        check_critic_warmup(algo, critic_warmup)
        if resume:
            raise ValueError("--critic-warmup is a setting of a new run; --resume keeps the run's")
    out = Path(out) if out else Path("runs") / f"{env_short(env_id)}-{algo}-s{seed}"
    given = {"eval_freq": eval_freq, "eval_episodes": eval_episodes, "save_freq": save_freq}
    meta: dict[str, Any] = {}
    if resume:
        run, meta = _resume_settings(out, algo, env_id, config, env_kwargs, n_envs, n_timesteps, given, vec, tier)
        source: Any = out / "config.yaml"
        split = train_split(env_id, run.get("tier", DEFAULT_TIER), run["env_kwargs"].get("robot", "free"))
    else:
        _check_out(out, overwrite)
        source = config or CONFIG_DIR / f"{algo}.yaml"
        hp = load_hyperparams(algo, env_id, config)
        hp["n_timesteps"] = _count("-n/--n-timesteps" if n_timesteps is not None else f"n_timesteps of {source}",
                                   n_timesteps if n_timesteps is not None else hp.get("n_timesteps", 100_000))
        hp["n_envs"] = _count("--n-envs" if n_envs is not None else f"n_envs of {source}",
                              n_envs if n_envs is not None else hp.get("n_envs", 1))
        if not isinstance(hp.get("env_kwargs", {}), dict):
            raise ValueError(f"{source}: env_kwargs must be a mapping, got {hp['env_kwargs']!r}")
        base_kw = {"robot": "free", **hp.get("env_kwargs", {}), **(env_kwargs or {})}
        split = train_split(env_id, tier or DEFAULT_TIER, base_kw["robot"])
        clash = sorted(k for k, v in split.env_kwargs.items() if k in base_kw and base_kw[k] != v)
        if clash:
            given = ", ".join(f"{k}={base_kw[k]!r}" for k in clash)
            theirs = ", ".join(f"{k}={split.env_kwargs[k]!r}" for k in clash)
            raise ValueError(f"--tier {split.tier}: env kwargs {given} contradict the training split's ({theirs}, "
                             f"suite {split.suite})")
        run = {
            "algo": algo, "env_id": env_id, "tier": split.tier,
            "split": {**split.record(), "env_kwargs": dict(split.env_kwargs)},
            "env_kwargs": {**base_kw, **split.env_kwargs, **(env_kwargs or {})},
            "seed": int(seed),
            "run": {"eval_freq": int(EVAL_FREQ if eval_freq is None else eval_freq),
                    "eval_episodes": int(EVAL_EPISODES if eval_episodes is None else eval_episodes),
                    "save_freq": int(SAVE_FREQ if save_freq is None else save_freq), "vec": vec or "auto",
                    "critic_warmup": int(critic_warmup or 0)},
            "hyperparams": hp,  # the Zoo entry as run: n_timesteps / n_envs are the effective values
            "versions": _versions(),
        }
        if init is not None:
            run["init_from"] = {"path": str(init_from), "sha256": init.sha256}
    hp = run["hyperparams"]
    wrappers = env_wrappers(hp.get("env_wrapper"))
    task = split.task_wrappers()
    kind = resolve_vec(run["run"].get("vec"), run["env_kwargs"], wrappers)
    if kind == "native" and not split.batchable:
        if run["run"].get("vec") == "native":
            names = ", ".join(n.rsplit(".", 1)[-1] for n, _ in split.env_wrapper)
            raise ValueError(f"--vec native: the {split.tier} tier's training split needs wrappers around the single "
                             f"env ({names}); use --vec subproc or dummy")
        kind = "subproc"
    if kind == "native":
        why = unbatchable({"robot": "free", **run["env_kwargs"]})
        if why is not None:
            raise ValueError(f"--vec native: {why}")
    # from here on a SIGINT/SIGTERM stops the run at its first step, with a checkpoint
    with _SignalGuard() as guard:
        # one env built here, before anything is written or any worker starts: a bad env kwarg is one line
        probe = make_env(env_id, run["env_kwargs"], wrappers, task_wrappers=task)
        try:
            cls = algo_class(algo)
            policy, kwargs = build_model_kwargs(algo, hp, probe)
            _check_constructor(cls, kwargs, source)
            created = None if resume else _prepare_out(out)
            state = {"stepping": False}
            try:
                return _run(run, out, resume, progress_bar, verbose, n_threads, guard,
                            (kind, wrappers, probe, policy, kwargs, split), meta, state, init)
            except Exception:
                if not resume and not state["stepping"]:
                    _discard(out, created)
                raise
        finally:
            probe.close()


def _final_report(model: Any, eval_cb: Any, total: int) -> None:
    """The last lines of a run: a one-line warning when no gradient step was taken, then the final validation
    success (the last evaluation's success rate)."""
    if int(getattr(model, "_n_updates", 0)) == 0:
        steps, why = int(model.num_timesteps), ""
        if hasattr(model, "learning_starts"):
            why = f", not past learning_starts={model.learning_starts}"
        print(f"warning: no gradient step was taken: the run ends at {steps} steps (-n {total}){why}; model.zip is "
              "the untrained initial policy (raise -n or lower learning_starts)", file=sys.stderr, flush=True)
    succ, times = eval_cb.evaluations_successes, eval_cb.evaluations_timesteps
    if succ:
        best = max(float(np.mean(s)) for s in succ)
        print(f"final validation success: {100 * float(np.mean(succ[-1])):.1f}% ({int(np.sum(succ[-1]))}/"
              f"{len(succ[-1])} episodes at {times[-1] if times else model.num_timesteps} steps; best "
              f"{100 * best:.1f}%)", flush=True)
    else:
        print("final validation success: - (no validation evaluation)", flush=True)


def _versions() -> dict[str, str]:
    import stable_baselines3
    import torch


    return {"vs_gym": vs_gym.__version__, "stable_baselines3": stable_baselines3.__version__,
            "torch": str(torch.__version__), "python": platform.python_version()}


class LinearSchedule:
    """The Zoo's ``lin_<value>`` as vs-gym built it before it used the Zoo's own preprocessing (rl_zoo3's
    ``SimpleLinearSchedule`` now): kept so that checkpoints pickled with it still load (``--resume``)."""

    def __init__(self, value: float) -> None:
        self.value = float(value)

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.value

    def __repr__(self) -> str:
        return f"lin_{self.value:g}"


def check_schedule(value: Any, key: str) -> None:
    """ValueError naming ``key`` unless ``value`` is a number or a Zoo schedule string ``lin_<number>`` (the Zoo
    itself would fail on anything else with an unnamed error)."""
    if isinstance(value, str):
        head, _, number = value.partition("_")
        try:
            if head == "lin":
                float(number)
                return
        except ValueError:
            pass
        raise ValueError(f"{key}: {value!r} is neither a number nor a Zoo schedule 'lin_<number>'")


def build_model_kwargs(algo: str, hp: dict[str, Any], probe: gym.Env) -> tuple[Any, dict[str, Any]]:
    """(policy, constructor kwargs) of a Zoo entry for training on ``probe``'s env (its id, action space and feature
    scale), preprocessed by rl_zoo3's own ExperimentManager (:func:`agents.learn.zoo_manager.zoo_preprocess`:
    schedules, Python-expression strings, the dotted policy, action noise); added here, what the Zoo lacks:
    :class:`~agents.learn.policies.ErrorFeatures` given the scale of the env actually trained on. The entry's
    strings and schedules are checked first, so a bad one is a ValueError naming its key."""
    from agents.learn.zoo_manager import zoo_preprocess

    ns = _eval_namespace()
    for key in ("policy_kwargs", "replay_buffer_class", "replay_buffer_kwargs"):
        if key in hp:
            _expr(hp[key], ns, key)
    for key in ("learning_rate", "clip_range"):
        if key in hp:
            check_schedule(hp[key], key)
    if "noise_type" in hp and not any(k in str(hp["noise_type"]) for k in ("normal", "ornstein-uhlenbeck")):
        raise ValueError(f"noise_type: {hp['noise_type']!r} is neither 'normal' nor 'ornstein-uhlenbeck'")
    entry = zoo_preprocess(algo, _spec_id(probe), hp, probe)
    policy, kwargs = entry.policy, entry.kwargs
    pk = dict(kwargs.get("policy_kwargs") or {})
    from agents.learn.policies import ErrorFeatures, error_scale

    uses_error = pk.get("features_extractor_class") is ErrorFeatures or (
        isinstance(policy, type) and policy.__module__ == "agents.learn.policies")
    if uses_error and pk.get("features_extractor_class", ErrorFeatures) is ErrorFeatures:
        fek = dict(pk.get("features_extractor_kwargs") or {})
        if "scale" not in fek:  # the env actually trained on (its kwargs included), not the config's env_id
            fek.pop("env_id", None)
            fek.pop("env_kwargs", None)
            fek["scale"] = error_scale(probe)
        pk["features_extractor_class"] = ErrorFeatures
        pk["features_extractor_kwargs"] = fek
        if entry.normalize_kwargs is not None:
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
    """Preload ``eval/evaluations.npz`` (entries up to the checkpoint) so the resumed run appends to it. An
    unreadable file (truncated by a kill while SB3 wrote it in place) is moved to ``evaluations.unreadable.npz``
    with a one-line warning: the resumed run starts a new ``evaluations.npz``, ``eval/curve.csv`` keeps the whole
    validation history (its best mean return still guards ``best_model.zip``)."""
    path = out / "eval" / "evaluations.npz"
    if not path.is_file():
        return
    try:
        with np.load(path) as d:
            data = {k: d[k] for k in ("timesteps", "results", "ep_lengths")}
            successes = d["successes"] if "successes" in d.files else None
    except Exception as e:  # noqa: BLE001 (a truncated zip raises many kinds)
        backup = path.with_name("evaluations.unreadable.npz")
        os.replace(path, backup)
        print(f"warning: {path} is unreadable ({type(e).__name__}: {_one_line(e)}); moved to {backup.name}, the "
              f"resumed run starts a new evaluations.npz (eval/curve.csv keeps the validation history)",
              file=sys.stderr, flush=True)
        _best_from_curve(eval_cb, out, steps)
        return
    keep = [i for i, t in enumerate(data["timesteps"]) if t <= steps]
    eval_cb.evaluations_timesteps = [int(data["timesteps"][i]) for i in keep]
    eval_cb.evaluations_results = [list(data["results"][i]) for i in keep]
    eval_cb.evaluations_length = [list(data["ep_lengths"][i]) for i in keep]
    if successes is not None:
        eval_cb.evaluations_successes = [list(successes[i]) for i in keep]
    if keep:
        eval_cb.best_mean_reward = float(max(np.mean(r) for r in eval_cb.evaluations_results))


def _best_from_curve(eval_cb: Any, out: Path, steps: int) -> None:
    """``best_mean_reward`` from ``eval/curve.csv`` (rows up to ``steps``) when ``evaluations.npz`` is lost."""

    try:
        rows = [r for r in curves.run_rows(out) if r["timesteps"] <= steps]
    except (OSError, ValueError):
        return
    if rows:
        eval_cb.best_mean_reward = float(max(r["mean_return"] for r in rows))


def _drop_partial_line(path: Path) -> None:
    """Drop a last line without its newline (``curve.csv`` is appended row by row: a kill can cut one short)."""
    if path.is_file():
        data = path.read_bytes()
        if data and not data.endswith(b"\n"):
            atomic_write(path, data[: data.rfind(b"\n") + 1])


class _Session:
    """The clock and ``metadata.json`` of one training session.

    ``wall_clock_s``: training seconds up to ``timesteps`` over every session (the validation curve's clock): a
    resumed session continues from the clock recorded at its checkpoint (``checkpoint_wall_clock_s``, written
    before each checkpoint, so a ``kill -9`` loses only the steps after it, which are trained again).
    ``wall_clock_total_s``: every session's seconds, those lost to a kill included (as of the last checkpoint or
    evaluation). ``interrupted``: true until the run has finished (a killed run's file says so too)."""

    def __init__(self, out: Path, run: dict[str, Any], meta: dict[str, Any], done_steps: int) -> None:
        self.out, self.run, self.done, self.meta = Path(out), run, int(done_steps), dict(meta)
        walls = {int(k): float(v) for k, v in (meta.get("checkpoint_wall_clock_s") or {}).items()}
        self.walls = {k: v for k, v in walls.items() if k <= self.done}
        if not self.done:
            self.wall_before = 0.0
        elif self.done in self.walls:
            self.wall_before = self.walls[self.done]
        else:  # a run of an older vs-gym: its clock as last written
            self.wall_before = float(meta.get("wall_clock_s", 0.0))
        self.total_before = float(meta.get("wall_clock_total_s", meta.get("wall_clock_s", 0.0)))
        self.sessions = int(meta.get("sessions", 0)) + 1
        self.t0 = time.time()
        self.eval_cb: Any = None

    def start(self) -> float:
        self.t0 = time.time()
        return self.t0

    def wall(self) -> float:
        return self.wall_before + time.time() - self.t0

    def record_checkpoint(self, steps: int) -> None:
        """The clock at checkpoint ``steps`` into ``metadata.json`` (before the checkpoint is written)."""
        self.walls[int(steps)] = round(self.wall(), 3)
        self.write(steps, interrupted=True)

    def write(self, steps: int, interrupted: bool) -> None:
        meta = self.meta
        now = time.time()  # one reading for both clocks; the total never falls below this run's own clock (a
        wall = self.wall_before + now - self.t0  # resume starts from the checkpoint's, the total from the last write)
        total = max(self.total_before + now - self.t0, wall)
        meta.update({"algo": self.run["algo"], "env_id": self.run["env_id"],
                     "tier": self.run.get("tier", DEFAULT_TIER), "timesteps": int(steps),
                     "wall_clock_s": round(wall, 2), "wall_clock_total_s": round(total, 2),
                     "checkpoint_wall_clock_s": {str(k): self.walls[k] for k in sorted(self.walls)},
                     "seed": self.run["seed"], "n_envs": int(self.run["hyperparams"]["n_envs"]),
                     "resumed_from": self.done or None, "sessions": self.sessions, "interrupted": bool(interrupted)})
        succ = getattr(self.eval_cb, "evaluations_successes", None)
        if succ:
            meta["eval_success_rate_last"] = float(np.mean(succ[-1]))
            meta["eval_success_rate_best"] = float(max(np.mean(s) for s in succ))
        atomic_write(self.out / "metadata.json", json.dumps(meta, indent=2))


def _run(run: dict[str, Any], out: Path, resume: bool, progress_bar: bool, verbose: int, n_threads: int,
         guard: _SignalGuard, prepared: tuple, meta: dict[str, Any], state: dict[str, bool],
         init: WarmStart | None = None) -> Path:
    import torch
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.learn.curves import ValidationCurve  # an SB3 callback: built on first use (imports SB3)

    torch.set_num_threads(int(n_threads))
    kind, wrappers, probe, policy, kwargs, split = prepared
    venv = eval_env = None
    try:
        algo, env_id, hp = run["algo"], run["env_id"], dict(run["hyperparams"])
        n_envs, seed, total = int(hp["n_envs"]), run["seed"], int(hp["n_timesteps"])
        settings = run["run"]
        if kind == "native":
            from agents.learn.vector import make_vec_env

            venv = make_vec_env(env_id, n_envs, seed=seed, reward_wrappers=wrappers, **split.batch_kwargs(),
                                **run["env_kwargs"])
        else:
            venv = make_vec(env_id, run["env_kwargs"], n_envs, seed, wrappers, kind=kind,
                            task_wrappers=split.task_wrappers())
        # the env's own reward, with the agent's action map (part of the policy, agents.learn.wrappers), on the
        # tier's validation split (validation seeds; the validation pool of an explicit-start tier)
        eval_env = make_vec(env_id, run["env_kwargs"], 1, seed + VALIDATION.start, action_maps(wrappers),
                            task_wrappers=split.task_wrappers(validation=True))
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
        done_steps = 0
        if resume:
            model, venv, done_steps = _load_checkpoint(cls, out, venv, norm_kw)
        else:
            model = cls(policy, venv, seed=seed, verbose=verbose, device="cpu", tensorboard_log=str(out / "tb"),
                        **kwargs)
            if init is not None:
                init.apply(model.policy)
        atomic_write(out / "config.yaml", yaml.safe_dump(run, sort_keys=False))
        session = _Session(out, run, meta, done_steps)
        cb = _callbacks()
        ckpt_cb = cb["Checkpointer"](out, max(1, int(settings["save_freq"]) // n_envs), session)
        curve_path = out / "eval" / "curve.csv"
        if resume:
            _drop_partial_line(curve_path)  # a row cut short by a kill -9
            truncate_curve(curve_path, done_steps)
        else:
            curve_path.unlink(missing_ok=True)
        (out / "eval").mkdir(parents=True, exist_ok=True)
        curve_cb = ValidationCurve(curve_path, {
            "env_id": env_id, "robot": run["env_kwargs"].get("robot", "free"), "tier": run.get("tier", DEFAULT_TIER),
            "algo": algo, "seed": seed, "run": out.name}, wall_offset_s=session.wall_before)
        # SB3 warns when the eval env is not the training env's class: here it never is (native batch vs one env)
        warnings.filterwarnings("ignore", message="Training and eval env are not of the same type")
        eval_cb = cb["ValidationEval"](
            eval_env, n_eval_episodes=int(settings["eval_episodes"]), validation_seed=seed + VALIDATION.start,
            eval_freq=max(1, int(settings["eval_freq"]) // n_envs), log_path=str(out / "eval"),
            best_model_save_path=None, deterministic=True, verbose=verbose, callback_after_eval=curve_cb,
            callback_on_new_best=cb["SaveBest"](out), stop_flag=guard.flag, session=session)
        session.eval_cb = eval_cb
        if resume:
            _restore_history(eval_cb, out, done_steps)
        curve_cb.t0 = session.start()  # one clock for the curve and metadata.json
        remaining = max(0, total - done_steps)
        state["stepping"] = True
        if remaining:
            # the evaluation at step N before the checkpoint at N: a resume from N keeps that evaluation, and its
            # time is on the checkpoint's clock
            extra = [critic_warmup_callback(int(settings["critic_warmup"]))] if settings.get("critic_warmup") else []
            model.learn(total_timesteps=remaining, callback=CallbackList([*extra, eval_cb, ckpt_cb, cb["StopOnSignal"](
                guard.flag)]), progress_bar=progress_bar, reset_num_timesteps=not resume, tb_log_name=algo)
        steps = int(model.num_timesteps)
        last_eval = eval_cb.evaluations_timesteps[-1] if eval_cb.evaluations_timesteps else None
        if remaining and last_eval != steps and guard.flag["signum"] is None:
            eval_cb.eval_freq = 1  # a run shorter than eval_freq (or ending between two) still ends evaluated
            eval_cb.on_step()
        signum = guard.flag["signum"]
        if signum is not None:
            t1 = time.time()
            session.record_checkpoint(steps)
            ckpt = save_checkpoint(model, out, steps)
            save_s = time.time() - t1
            raise TrainingInterrupted(signum, ckpt, steps, resume_command(algo, env_id, out), save_s)
        latest = latest_checkpoint(out)
        if ckpt_cb.last != steps and not (latest and latest[1] == steps):
            session.record_checkpoint(steps)
            save_checkpoint(model, out, steps)
        atomic_write(out / "model.zip", model.save)
        if norm_kw is not None:
            atomic_write(out / "vecnormalize.pkl", venv.save, binary_file=False)
        session.write(steps, interrupted=False)
    finally:
        for env in (venv, eval_env):
            if env is not None:
                env.close()
    _final_report(model, eval_cb, total)
    return out / "model.zip"
