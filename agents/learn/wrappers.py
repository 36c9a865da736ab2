"""Agent-side action maps: part of a learned agent, not of the task (the env, its reward and its success test stay
v1). Named in a Zoo config's ``env_wrapper`` list, so ``vs-gym train`` and ``python -m rl_zoo3.train`` train with
them; a shipped agent records them (``action_map`` in its ``.json``) and ``zoo:<algo>`` applies the same map when it
is evaluated, so the policy is always scored on the unwrapped env.

:class:`ErrorScaledAction` -- the velocity command is the policy's action times a gain that falls with the image
error (docs/agents.md, "Why the agents scale their actions")::

    v = a * g(e),  g(e) = clip(e / ref_px, floor, 1),  e = max key-point distance to the goal (px)

so the same action resolution means centimetres far from the goal and sub-millimetre steps inside the 2 px set.

:class:`LearnedGainAction` -- for agents that must not read the current features (the pixel agent): the policy
outputs the gain itself as a seventh action component (docs/agents.md, "A pixel agent")::

    v = a[:6] * floor ** ((1 - a[6]) / 2)     (a[6] = 1: full speed; a[6] = -1: the floor)
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np


class ErrorScaledAction(gym.Wrapper):
    """``v = a * clip(e / ref_px, floor, 1)`` with ``e`` the current observation's key-point error (px).

    :meth:`transform` is the map itself (vectorised over leading axes, a pure function of the action and the
    observation); the wrapper applies it to the observation it last returned. The goal is the observation's
    ``desired_goal``, so relabelling a goal (HER) would change the gain: train these agents without HER.
    """

    def __init__(self, env: gym.Env, ref_px: float = 100.0, floor: float = 0.05) -> None:
        super().__init__(env)
        self.ref_px, self.floor = float(ref_px), float(floor)
        if not (np.isfinite(self.ref_px) and self.ref_px > 0):
            raise ValueError(f"ErrorScaledAction: ref_px must be a positive number, got {ref_px!r}")
        if not (0 < self.floor <= 1):
            raise ValueError(f"ErrorScaledAction: floor must lie in (0, 1], got {floor!r}")
        self._obs: dict[str, Any] | None = None

    @staticmethod
    def gain(error_px: Any, ref_px: float, floor: float) -> np.ndarray:
        """``clip(e / ref_px, floor, 1)``."""
        return np.clip(np.asarray(error_px, dtype=float) / ref_px, floor, 1.0)

    def transform(self, action: Any, obs: dict[str, Any], error_px: Any = None) -> np.ndarray:
        """The velocity command of ``action`` at observation ``obs`` (leading axes allowed; ``error_px`` may be
        given, else computed with the env's ``error_px``)."""
        if error_px is None:
            error_px = self.env.unwrapped.error_px(obs["achieved_goal"], obs["desired_goal"])
        g = self.gain(error_px, self.ref_px, self.floor)
        a = np.asarray(action, dtype=np.float32)
        return (a * np.asarray(g, dtype=np.float32)[..., None]).astype(np.float32)

    def inverse(self, velocity: Any, obs: dict[str, Any], error_px: Any = None) -> np.ndarray:
        """The action in ``[-1, 1]`` whose :meth:`transform` at ``obs`` is ``velocity`` (clipped where the gain
        is below ``|velocity|``): ``clip(v / g(e), -1, 1)``, the label of an imitated command
        (:mod:`agents.learn.imitate`)."""
        if error_px is None:
            error_px = self.env.unwrapped.error_px(obs["achieved_goal"], obs["desired_goal"])
        g = self.gain(error_px, self.ref_px, self.floor)
        v = np.asarray(velocity, dtype=np.float64)
        return np.clip(v / np.asarray(g, dtype=np.float64)[..., None], -1.0, 1.0).astype(np.float32)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self._obs = obs
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        if self._obs is None:
            raise RuntimeError("ErrorScaledAction: step() before reset()")
        obs, reward, term, trunc, info = self.env.step(self.transform(action, self._obs))
        self._obs = obs
        return obs, reward, term, trunc, info


class LearnedGainAction(gym.Wrapper):
    """A 7-D action ``[a_1..a_6, c]`` -> the env's 6-D ``v = a[:6] * floor ** ((1 - c) / 2)``: the agent chooses its
    own gain (log-uniform between ``floor`` and 1), so the map reads nothing from the observation.
    :meth:`transform` is vectorised over leading axes; :meth:`gain_code` is its inverse on the gain."""

    def __init__(self, env: gym.Env, floor: float = 0.05) -> None:
        super().__init__(env)
        self.floor = float(floor)
        if not (0 < self.floor < 1):
            raise ValueError(f"LearnedGainAction: floor must lie in (0, 1), got {floor!r}")
        n = int(np.prod(env.action_space.shape))
        self.action_space = gym.spaces.Box(-1.0, 1.0, shape=(n + 1,), dtype=np.float32)

    def gain(self, code: Any) -> np.ndarray:
        """``floor ** ((1 - c) / 2)`` of the gain component ``c`` (clipped to [-1, 1])."""
        c = np.clip(np.asarray(code, dtype=float), -1.0, 1.0)
        return self.floor ** ((1.0 - c) / 2.0)

    def gain_code(self, gain: Any) -> np.ndarray:
        """The component ``c`` whose :meth:`gain` is ``gain`` (clipped to [floor, 1])."""
        g = np.clip(np.asarray(gain, dtype=float), self.floor, 1.0)
        return 1.0 - 2.0 * np.log(g) / np.log(self.floor)

    def transform(self, action: Any, obs: Any = None) -> np.ndarray:
        """The 6-D velocity command of a 7-D ``action`` (``obs`` is not read; leading axes allowed)."""
        a = np.clip(np.asarray(action, dtype=np.float32), -1.0, 1.0)
        if a.shape[-1] != self.action_space.shape[0]:
            raise ValueError(f"LearnedGainAction: expected actions of {self.action_space.shape[0]} components, "
                             f"got shape {a.shape}")
        return (a[..., :-1] * self.gain(a[..., -1]).astype(np.float32)[..., None]).astype(np.float32)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        return self.env.step(self.transform(action))


#: action maps a shipped agent may name (``action_map`` in its ``.json``): class name -> class
ACTION_MAPS: dict[str, type] = {"ErrorScaledAction": ErrorScaledAction, "LearnedGainAction": LearnedGainAction}


def action_maps(wrappers: list[tuple[type, dict[str, Any]]]) -> list[tuple[type, dict[str, Any]]]:
    """The action maps (:data:`ACTION_MAPS` classes) among a config's ``env_wrapper`` entries, in order."""
    return [(cls, kw) for cls, kw in wrappers if cls in ACTION_MAPS.values()]


def with_action_maps(env: gym.Env, wrappers: list[tuple[type, dict[str, Any]]]) -> gym.Env:
    """``env`` inside the action maps among ``wrappers`` (how an agent is scored on the env's own reward)."""
    for cls, kw in action_maps(wrappers):
        env = cls(env, **kw)
    return env


def action_map_of(wrappers: list[tuple[type, dict[str, Any]]]) -> dict[str, Any] | None:
    """The one action map among a config's ``env_wrapper`` classes, as ``{"class": name, "kwargs": {...}}``
    (None if there is none; ValueError for two)."""
    found = action_maps(wrappers)
    if len(found) > 1:
        raise ValueError(f"at most one action map per agent, got {[c.__name__ for c, _ in found]}")
    if not found:
        return None
    cls, kw = found[0]
    return {"class": cls.__name__, "kwargs": {k: float(v) for k, v in kw.items()}}


def build_action_map(spec: dict[str, Any] | None, env: gym.Env) -> gym.Wrapper | None:
    """The wrapper object of an ``action_map`` record around ``env`` (only :data:`ACTION_MAPS` classes)."""
    if not spec:
        return None
    name = spec.get("class")
    if name not in ACTION_MAPS:
        raise ValueError(f"unknown action map {name!r}; known: {sorted(ACTION_MAPS)}")
    kwargs = spec.get("kwargs") or {}
    if not isinstance(kwargs, dict) or not all(isinstance(v, (int, float)) for v in kwargs.values()):
        raise ValueError(f"action map {name}: kwargs must be a mapping of numbers, got {kwargs!r}")
    try:
        return ACTION_MAPS[name](env, **kwargs)
    except TypeError as e:
        raise ValueError(f"action map {name}: {e}") from e
