"""Stable-Baselines3 on the native batch: :func:`make_vec_env` wraps :class:`vs_gym.vector_env.VisualServoVectorEnv`
in a ``stable_baselines3.common.vec_env.VecEnv``.

SB3's semantics: a finished sub-env is reset in the same ``step`` (its last observation in
``infos[i]["terminal_observation"]``, ``infos[i]["TimeLimit.truncated"]`` for a time-out), Monitor's
``infos[i]["episode"]`` and ``is_success`` at the end of an episode, Dict observations, and ``get_attr`` /
``env_method("compute_reward", ...)`` for HER (the batch's vectorised reward, SPEC reward of ``VisualServoEnv``).
vs_gym itself does not import SB3 or torch.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

import vs_gym  # noqa: F401  (registers the ids)

#: the per-env info keys copied into SB3's list of info dicts (the scalars of VisualServoEnv's info)
INFO_KEYS = ("is_success", "termination_reason", "feature_error_px", "min_fov_margin_px", "hold_steps",
             "pose_error_m", "pose_error_rad", "steps")


class NativeVecEnv(VecEnv):
    """SB3 ``VecEnv`` over the native batch (module docstring). ``get_attr`` / ``env_method`` reach the batch
    itself (one object shared by every index): ``compute_reward`` and ``error_px`` are vectorised; with reward
    wrappers, ``compute_reward`` is the last wrapper's, as through a stack of ``gym.Wrapper``."""

    def __init__(self, env_id: str, n_envs: int, seed: int | None = None,
                 reward_wrappers: Sequence[tuple[type, dict[str, Any]]] = (), **env_kwargs: Any) -> None:
        self.venv = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **env_kwargs)
        self.batch = self.venv.unwrapped
        super().__init__(n_envs, self.batch.single_observation_space, self.batch.single_action_space)
        self._reward_fns, self._action_maps = [], []
        for cls, kw in reward_wrappers:
            if "transform" in vars(cls):  # an agent-side action map (agents.learn.wrappers), vectorised
                self._action_maps.append(cls(_BatchView(self.batch), **kw).transform)
            elif "compute_reward" in vars(cls):
                self._reward_fns.append(cls(_BatchView(self.batch), **kw).compute_reward)
            else:
                raise ValueError(f"env_wrapper {cls.__name__} has neither a vectorised compute_reward nor an action "
                                 "transform: the native batch applies only those; use vec='subproc'")
        self._actions: np.ndarray | None = None
        self._obs: dict[str, np.ndarray] | None = None
        self._first_seed = seed
        self._ep_ret = np.zeros(n_envs)
        self._ep_len = np.zeros(n_envs, dtype=np.int64)
        self._t0 = time.time()

    # ------------------------------------------------------------------ VecEnv API
    def reset(self) -> VecEnvObs:
        seeds = list(self._seeds)
        if self._first_seed is not None and all(s is None for s in seeds):
            seeds, self._first_seed = [self._first_seed + i for i in range(self.num_envs)], None
        obs, info = self.venv.reset(seed=None if all(s is None for s in seeds) else seeds)
        self._reset_seeds()
        self._reset_options()
        self._ep_ret[:] = 0.0
        self._ep_len[:] = 0
        self.reset_infos = self._infos(info)
        self._obs = obs
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)
        for fn in self._action_maps:  # the map of the observation the policy acted on
            self._actions = fn(self._actions, self._obs)

    def step_wait(self) -> VecEnvStepReturn:
        obs, rew, term, trunc, info = self.venv.step(self._actions)
        done = term | trunc
        self._ep_ret += rew  # the env's own reward (Monitor sits inside the reward wrappers)
        self._ep_len += 1
        infos = self._infos(info)
        for fn in self._reward_fns:  # a reward wrapper's step: reward = compute_reward(obs, info)
            rew = np.asarray(fn(obs["achieved_goal"], obs["desired_goal"], infos), dtype=float)
        if done.any():
            rows = np.flatnonzero(done)
            new_obs, _ = self.batch.reset_envs(rows)
            now = round(time.time() - self._t0, 6)
            for i in rows:
                infos[i]["terminal_observation"] = {k: v[i].copy() for k, v in obs.items()}
                infos[i]["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                infos[i]["episode"] = {"r": round(float(self._ep_ret[i]), 6), "l": int(self._ep_len[i]), "t": now}
            for k in obs:
                obs[k][rows] = new_obs[k]
            self._ep_ret[rows] = 0.0
            self._ep_len[rows] = 0
        self._obs = obs
        return obs, rew.astype(np.float32), done, infos

    def close(self) -> None:
        self.venv.close()

    def _lookup(self, name: str) -> Any:
        """An attribute as the outermost env wrapper sees it: ``compute_reward`` is the last reward wrapper's
        (what HER relabels with, as it would find through a wrapper stack), everything else the batch's."""
        if name == "compute_reward" and self._reward_fns:
            return self._reward_fns[-1]
        return getattr(self.batch, name)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [self._lookup(attr_name) for _ in self._get_indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        setattr(self.batch, attr_name, value)

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None,
                   **method_kwargs: Any) -> list[Any]:
        method = self._lookup(method_name)
        return [method(*method_args, **method_kwargs) for _ in self._get_indices(indices)]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]

    def _get_indices(self, indices: VecEnvIndices) -> Iterable[int]:
        if indices is None:
            return range(self.num_envs)
        return [indices] if isinstance(indices, (int, np.integer)) else list(indices)

    # ------------------------------------------------------------------ helpers
    def _infos(self, info: dict[str, Any]) -> list[dict[str, Any]]:
        """SB3's list of per-env dicts from the vector-format info (the scalar keys)."""
        cols = [(k, info[k].tolist()) for k in INFO_KEYS]
        return [{k: v[i] for k, v in cols} for i in range(self.num_envs)]


class _BatchView(gym.Env):
    """What a reward wrapper (e.g. :class:`agents.learn.train.ShapedReward`) or an action map
    (:class:`agents.learn.wrappers.ErrorScaledAction`) reads of its env, for the batch: the single spaces, ``scenario``
    and the vectorised ``error_px``."""

    def __init__(self, batch: Any) -> None:
        self.observation_space = batch.single_observation_space
        self.action_space = batch.single_action_space
        self.scenario = batch.scenario
        self.error_px = batch.error_px


def make_vec_env(env_id: str, n_envs: int, seed: int | None = None,
                 reward_wrappers: Sequence[tuple[type, dict[str, Any]]] = (), **env_kwargs: Any) -> NativeVecEnv:
    """An SB3 ``VecEnv`` of ``n_envs`` free-camera envs stepped as one native batch (``robot="free"`` by default;
    sub-env ``i`` seeded with ``seed + i`` at the first reset, as SB3's ``make_vec_env`` does). ``reward_wrappers``:
    ``[(class, kwargs)]`` of reward-only wrappers with a vectorised ``compute_reward`` (the config's
    ``env_wrapper``), applied to the batch."""
    env_kwargs.setdefault("robot", "free")
    return NativeVecEnv(env_id, n_envs, seed=seed, reward_wrappers=reward_wrappers, **env_kwargs)


def episode_returns(infos: Sequence[dict[str, Any]]) -> list[float]:
    """Returns of the episodes that ended in one step's infos (Monitor's ``episode`` entries)."""
    return [d["episode"]["r"] for d in infos if "episode" in d]
