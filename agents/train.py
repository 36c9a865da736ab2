"""``vs-gym train``: Stable-Baselines3 training with RL-Zoo-style hyperparameter files.

Layout of an output directory::

    DIR/model.zip  DIR/config.yaml  DIR/metadata.json  [DIR/vecnormalize.pkl]  DIR/best_model.zip
    DIR/checkpoints/ckpt_<N>_steps.zip (+ _replay_buffer.pkl, _vecnormalize.pkl)  DIR/eval/evaluations.npz  DIR/tb/
"""

from __future__ import annotations

import copy
import functools
import json
import platform
import shutil
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

from agents import ALGOS, algo_class, checkpoint_sidecar, checkpoint_steps
from vs_gym.env import failure_mask

#: hyperparameter YAMLs shipped with the package (agents/configs links to configs/agents in a checkout)
CONFIG_DIR = Path(__file__).resolve().parent / "configs"
#: keys of a hyperparameter entry that this module handles (everything else goes to the algorithm's constructor)
SPECIAL_KEYS = ("n_timesteps", "policy", "normalize", "her", "n_envs", "eval_freq", "eval_episodes",
                "checkpoint_freq", "env_kwargs", "reward_shaping", "frame_stack")
ACTIVATIONS = {"relu": "ReLU", "tanh": "Tanh", "elu": "ELU", "leaky_relu": "LeakyReLU"}


# ---------------------------------------------------------------------------------------------- configuration
def load_hyperparams(algo: str, env_id: str, config: str | Path | None = None) -> dict[str, Any]:
    """Hyperparameters for ``env_id``: the file's ``default`` entry updated by the ``env_id`` entry.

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
        return copy.deepcopy(data["hyperparams"])
    hp = copy.deepcopy(data.get("default", {}))
    hp.update(copy.deepcopy(data.get(env_id, {})))
    return hp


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


def _error_features_class() -> Any:
    import torch
    from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, NatureCNN

    class ErrorFeatures(BaseFeaturesExtractor):
        """Goal-error features computed inside the network (so HER relabelling stays consistent)::

            [sign(e) log(1 + |e| / zoom_px), 3 s, 3 s*, extra observation, CNN(pixels)],  e = (s - s*) * error_scale

        (``e`` in px). The log zoom makes a 2 px error an O(1) input change; raw normalised features are ~0.01 per
        pixel. With pixel observations (``obs_mode="pixels"`` / ``"features+pixels"``), SB3's NatureCNN on the image
        (``cnn_dim`` outputs) is appended, so a goal-conditioned agent also sees the camera image.
        """

        def __init__(
            self, observation_space: Any, scale: list[float], zoom_px: float = 2.0, cnn_dim: int = 256
        ) -> None:
            dim = observation_space["achieved_goal"].shape[0]
            has_obs = "observation" in observation_space.spaces
            self._extra = observation_space["observation"].shape[0] - dim if has_obs else 0
            has_pixels = "pixels" in observation_space.spaces
            super().__init__(observation_space, features_dim=3 * dim + self._extra + (cnn_dim if has_pixels else 0))
            self.register_buffer("scale", torch.as_tensor(scale, dtype=torch.float32))
            self.zoom_px = float(zoom_px)
            if has_pixels and min(observation_space["pixels"].shape[-2:]) < 36:
                raise ValueError(f"the CNN on 'pixels' needs images of at least 36x36 (NatureCNN), got shape "
                                 f"{observation_space['pixels'].shape}: raise image_size")
            self.cnn = NatureCNN(observation_space["pixels"], features_dim=cnn_dim) if has_pixels else None

        def forward(self, obs: dict[str, Any]) -> Any:
            s, g = obs["achieved_goal"], obs["desired_goal"]
            e = (s - g) * self.scale
            parts = [torch.sign(e) * torch.log1p(e.abs() / self.zoom_px), 3.0 * s, 3.0 * g]
            if self._extra:
                parts.append(obs["observation"][:, -self._extra:])
            if self.cnn is not None:
                parts.append(self.cnn(obs["pixels"]))
            return torch.cat(parts, dim=1)

    ErrorFeatures.__module__ = __name__  # pickled by reference: agents.train.ErrorFeatures (module __getattr__)
    ErrorFeatures.__qualname__ = "ErrorFeatures"
    return ErrorFeatures


_ERROR_FEATURES: Any = None


def error_features_class() -> Any:
    """The ``ErrorFeatures`` extractor class (built lazily: torch is imported only when training/loading)."""
    global _ERROR_FEATURES
    if _ERROR_FEATURES is None:
        _ERROR_FEATURES = _error_features_class()
    return _ERROR_FEATURES


def __getattr__(name: str) -> Any:
    if name == "ErrorFeatures":
        return error_features_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _policy_kwargs(pk: dict[str, Any] | None, env: Any = None) -> dict[str, Any]:
    import torch.nn as nn

    pk = dict(pk or {})
    fe = pk.pop("features_extractor", None)
    if fe == "error":
        pk["features_extractor_class"] = error_features_class()
        pk["features_extractor_kwargs"] = {"scale": error_scale(env), "zoom_px": float(pk.pop("zoom_px", 2.0))}
    elif fe is not None:
        raise ValueError(f"unknown features_extractor {fe!r}; known: 'error'")
    if isinstance(pk.get("activation_fn"), str):
        name = pk["activation_fn"]
        pk["activation_fn"] = getattr(nn, ACTIVATIONS.get(name, name))
    return pk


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


def make_env(env_id: str, env_kwargs: dict[str, Any] | None = None, reward_shaping: dict[str, Any] | None = None,
             seed: int | None = None) -> gym.Env:
    """One env (``import vs_gym`` first so the ids are registered in subprocesses too)."""
    from stable_baselines3.common.monitor import Monitor

    import vs_gym  # noqa: F401

    env = gym.make(env_id, **(env_kwargs or {}))
    if reward_shaping:
        env = ShapedReward(env, **reward_shaping)
    env = Monitor(env, info_keywords=("is_success",))
    if seed is not None:
        env.reset(seed=seed)
        env.action_space.seed(seed)
    return env


def make_vec(env_id: str, env_kwargs: dict, n_envs: int, seed: int, reward_shaping: dict | None = None) -> Any:
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [functools.partial(make_env, env_id, env_kwargs, reward_shaping, seed + i) for i in range(n_envs)]
    return SubprocVecEnv(fns) if n_envs > 1 else DummyVecEnv(fns)


# ---------------------------------------------------------------------------------------------- checkpoints
def latest_checkpoint(out: Path) -> tuple[Path, int] | None:
    """The newest ``checkpoints/ckpt_<N>_steps.zip`` (largest N)."""
    found = [(p, n) for p in (out / "checkpoints").glob("ckpt_*_steps.zip") if (n := checkpoint_steps(p)) is not None]
    return max(found, key=lambda pn: pn[1]) if found else None


def _prepare_out(out: Path, resume: bool, overwrite: bool) -> None:
    if resume:
        if not (out / "config.yaml").is_file():
            raise FileNotFoundError(f"--resume: {out} has no config.yaml of an earlier run")
        return
    if out.exists() and any(out.iterdir()):
        if not overwrite:
            raise FileExistsError(f"output directory {out} exists and is not empty; use --overwrite or --resume")
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)


# ---------------------------------------------------------------------------------------------- training
def train(algo: str, env_id: str, n_timesteps: int | None = None, seed: int = 0,
          env_kwargs: dict[str, Any] | None = None, config: str | Path | None = None, out: str | Path | None = None,
          n_envs: int | None = None, resume: bool = False, overwrite: bool = False, progress_bar: bool = True,
          verbose: int = 0, n_threads: int = 1) -> Path:
    """Train ``algo`` on ``env_id``; return the path of the saved ``model.zip``."""
    if algo not in ALGOS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {list(ALGOS)}")
    import vs_gym

    if env_id not in gym.registry:
        raise ValueError(f"unknown env id {env_id!r}; known: {list(vs_gym.ENV_IDS)}")
    from agents.zoo import env_short

    out = Path(out) if out else Path("runs") / f"{env_short(env_id)}-{algo}-s{seed}"
    _prepare_out(out, resume, overwrite)
    if resume:
        with open(out / "config.yaml") as f:
            run = yaml.safe_load(f)
        if run["algo"] != algo or run["env_id"] != env_id:
            raise ValueError(f"--resume: {out} holds a {run['algo']} run on {run['env_id']}, not {algo} on {env_id}")
        if n_timesteps is not None:
            run["n_timesteps"] = int(n_timesteps)
    else:
        hp = load_hyperparams(algo, env_id, config)
        run = {
            "algo": algo, "env_id": env_id,
            "env_kwargs": {**hp.get("env_kwargs", {}), **(env_kwargs or {})},
            "seed": int(seed),
            "n_timesteps": int(n_timesteps if n_timesteps is not None else hp.get("n_timesteps", 100_000)),
            "n_envs": int(n_envs if n_envs is not None else hp.get("n_envs", 1)),
            "hyperparams": hp,
        }
        run["env_kwargs"].setdefault("robot", "free")
        run["versions"] = _versions()
        with open(out / "config.yaml", "w") as f:
            yaml.safe_dump(run, f, sort_keys=False)
    return _run(run, out, resume, progress_bar, verbose, n_threads)


def _versions() -> dict[str, str]:
    import stable_baselines3
    import torch

    import vs_gym

    return {"vs_gym": vs_gym.__version__, "stable_baselines3": stable_baselines3.__version__,
            "torch": str(torch.__version__), "python": platform.python_version()}


def _run(run: dict[str, Any], out: Path, resume: bool, progress_bar: bool, verbose: int, n_threads: int) -> Path:
    import torch
    from stable_baselines3.common.callbacks import CallbackList, CheckpointCallback, EvalCallback
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(max(1, n_threads))
    algo, env_id, hp = run["algo"], run["env_id"], dict(run["hyperparams"])
    n_envs, seed, total = run["n_envs"], run["seed"], run["n_timesteps"]
    shaping = hp.get("reward_shaping")
    venv = make_vec(env_id, run["env_kwargs"], n_envs, seed, shaping)
    eval_env = make_vec(env_id, run["env_kwargs"], 1, seed + 10_000)  # the env's own reward
    norm = hp.get("normalize", False)
    if norm and (hp.get("policy_kwargs") or {}).get("features_extractor") == "error":
        raise ValueError("normalize must be false with features_extractor 'error' (it reads raw features)")
    norm_kw = norm if isinstance(norm, dict) else {}
    if norm:
        norm_kw = {"norm_obs": True, "norm_reward": False, "gamma": hp.get("gamma", 0.99), **norm_kw}
        norm_kw.setdefault("norm_obs_keys", [k for k in venv.observation_space.spaces if k != "pixels"])
        venv = VecNormalize(venv, **norm_kw)
        eval_env = VecNormalize(eval_env, training=False, norm_obs=norm_kw["norm_obs"], norm_reward=False,
                                norm_obs_keys=norm_kw["norm_obs_keys"])

    if "pixels" in eval_env.observation_space.spaces:  # SB3 wraps the training env the same way
        from stable_baselines3.common.vec_env import VecTransposeImage

        eval_env = VecTransposeImage(eval_env)
    cls = algo_class(algo)
    kwargs = {k: v for k, v in hp.items() if k not in SPECIAL_KEYS}
    probe = make_env(env_id, run["env_kwargs"])
    kwargs["policy_kwargs"] = _policy_kwargs(kwargs.get("policy_kwargs"), probe)
    probe.close()
    if algo == "td3" and isinstance(kwargs.get("action_noise"), (int, float)):
        from stable_baselines3.common.noise import NormalActionNoise

        n = venv.action_space.shape[0]
        kwargs["action_noise"] = NormalActionNoise(np.zeros(n), float(kwargs["action_noise"]) * np.ones(n))
    if hp.get("her") and algo in ("sac", "td3"):
        from stable_baselines3 import HerReplayBuffer

        her = hp["her"] if isinstance(hp["her"], dict) else {}
        kwargs["replay_buffer_class"] = HerReplayBuffer
        kwargs["replay_buffer_kwargs"] = {"n_sampled_goal": 4, "goal_selection_strategy": "future", **her}
    policy = hp.get("policy", "MultiInputPolicy")

    done_steps = 0
    ckpt = latest_checkpoint(out) if resume else None
    if resume and ckpt is None:
        raise FileNotFoundError(f"--resume: no checkpoint in {out / 'checkpoints'}")
    if ckpt is not None:
        path, done_steps = ckpt
        vn_path = checkpoint_sidecar(path, "vecnormalize")
        if norm and vn_path.is_file():
            venv = VecNormalize.load(str(vn_path), venv.venv)
        model = cls.load(str(path), env=venv, device="cpu", tensorboard_log=str(out / "tb"))
        rb = checkpoint_sidecar(path, "replay_buffer")
        if hasattr(model, "load_replay_buffer") and rb.is_file():
            model.load_replay_buffer(str(rb))
    else:
        model = cls(policy, venv, seed=seed, verbose=verbose, device="cpu", tensorboard_log=str(out / "tb"), **kwargs)

    freq = max(1, int(hp.get("eval_freq", 10_000)) // n_envs)
    cfreq = max(1, int(hp.get("checkpoint_freq", 20_000)) // n_envs)
    callbacks = CallbackList([
        CheckpointCallback(cfreq, str(out / "checkpoints"), name_prefix="ckpt",
                           save_replay_buffer=algo != "ppo", save_vecnormalize=bool(norm)),
        EvalCallback(eval_env, n_eval_episodes=int(hp.get("eval_episodes", 20)), eval_freq=freq,
                     log_path=str(out / "eval"), best_model_save_path=str(out), deterministic=True, verbose=verbose),
    ])
    t0 = time.time()
    remaining = max(0, total - done_steps)
    model.learn(total_timesteps=remaining, callback=callbacks, progress_bar=progress_bar,
                reset_num_timesteps=not resume, tb_log_name=algo)
    wall = time.time() - t0
    model.save(str(out / "model.zip"))
    if norm:
        venv.save(str(out / "vecnormalize.pkl"))
    meta_path = out / "metadata.json"
    meta = json.loads(meta_path.read_text()) if meta_path.is_file() else {"wall_clock_s": 0.0}
    meta.update({"algo": algo, "env_id": env_id, "timesteps": int(model.num_timesteps),
                 "wall_clock_s": round(float(meta.get("wall_clock_s", 0.0)) + wall, 1), "seed": seed,
                 "n_envs": n_envs, "resumed_from": done_steps or None})
    ev = out / "eval" / "evaluations.npz"
    if ev.is_file():
        d = np.load(ev)
        if "successes" in d and len(d["successes"]):
            meta["eval_success_rate_last"] = float(np.mean(d["successes"][-1]))
            meta["eval_success_rate_best"] = float(np.max(np.mean(d["successes"], axis=1)))
    meta_path.write_text(json.dumps(meta, indent=2))
    venv.close()
    eval_env.close()
    return out / "model.zip"
