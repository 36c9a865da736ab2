"""The common policy interface: the same ``predict`` signature as Stable-Baselines3 models."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from vs_gym.targets import Target

Array = NDArray[np.float64]


class BasePolicy(ABC):
    """An analytic controller that maps an observation to a camera twist ``(v, w)`` (camera frame).

    It may read only the observation and ``env.unwrapped.model``. With ``oracle_pose=True`` (an explicit ablation,
    off by default) it may also read the true pose ``info["target_pose_cam"]`` handed to :meth:`observe_info`.
    Every policy takes ``settle_px`` / ``settle_scale``, the settle gain schedule of :meth:`scheduled` (tuned for
    the robust tier, whose feature noise a full-gain law turns into motion that fails success v2's settle test).
    """

    name: str = "base"
    #: the :class:`vs_gym.targets.Target` classes the policy handles (an ``isinstance`` test, :meth:`supports`)
    supported_targets: tuple[type, ...] = (Target,)

    @classmethod
    def supports(cls, target: Any) -> bool:
        """Whether the policy handles ``target`` (an instance of one of :attr:`supported_targets`)."""
        return isinstance(target, cls.supported_targets)

    def __init__(self, env: gym.Env, oracle_pose: bool = False, settle_px: float | None = None,
                 settle_scale: float = 1.0, **kwargs: Any) -> None:
        if kwargs:
            raise ValueError(f"unknown option(s) {sorted(kwargs)} for policy {self.name!r}")
        if settle_px is not None and (isinstance(settle_px, bool) or not isinstance(settle_px, (int, float))
                                      or not (np.isfinite(settle_px) and settle_px > 0)):
            raise ValueError(f"settle_px must be a positive number of pixels or None, got {settle_px!r}")
        if isinstance(settle_scale, bool) or not isinstance(settle_scale, (int, float)) \
                or not (np.isfinite(settle_scale) and 0.0 < settle_scale <= 1.0):
            raise ValueError(f"settle_scale must be a number in (0, 1], got {settle_scale!r}")
        self.env = env
        self.unwrapped = env.unwrapped
        self.oracle_pose = bool(oracle_pose)
        self.settle_px = None if settle_px is None else float(settle_px)
        self.settle_scale = float(settle_scale)
        self._info: dict[str, Any] | None = None
        self._goal_keypoints: tuple[bytes, Array] | None = None  # (desired_goal's bytes, its key points)

    @property
    def memoryless(self) -> bool:
        """Whether :meth:`twist` depends on the current observation only (no plan, filter or history), so the
        policy can label any state it did not visit itself (DAgger, :mod:`agents.learn.imitate`)."""
        return False

    @property
    def can_label(self) -> bool:
        """Whether :meth:`label` can give the policy's action at a state it did not reach itself (DAgger,
        :mod:`agents.learn.imitate`): every memoryless policy, and planners that follow their path from the
        nearest point (:class:`baselines.visibility_planner.VisibilityPlannerPolicy`)."""
        return self.memoryless

    def label(self, observation: dict[str, Array]) -> Array:
        """The action this policy would take at ``observation``, a state another policy (a learning student) may
        have led to: a memoryless policy forgets its state and acts (the ``info`` last handed to
        :meth:`observe_info` is kept, for ``oracle_pose``)."""
        if not self.can_label:
            raise RuntimeError(f"policy {self.name!r} keeps state (a plan or a filter): it cannot label a state it "
                               "did not reach")
        info = self._info
        self.reset()
        self._info = info
        return self.predict(observation)[0]

    @property
    def model(self) -> Any:
        """The env's ``model`` (read live: a ``goal_pose`` reset option replaces it)."""
        return self.unwrapped.model

    # ------------------------------------------------------------------ interface
    def reset(self) -> None:
        """Forget any internal state (called at the start of each episode)."""
        self._info = None

    def observe_info(self, info: dict[str, Any]) -> None:
        """Hand the latest ``info`` to the policy; used only by ``oracle_pose`` ablations."""
        self._info = info

    def policy_info(self) -> dict[str, Any]:
        """Diagnostics of the current (or just finished) episode for the evaluation records; {} by default."""
        return {}

    def true_pose(self) -> Array:
        """The true ``cTo`` from ``info`` (only with ``oracle_pose=True``)."""
        if not self.oracle_pose:
            raise RuntimeError("the true pose is only available with oracle_pose=True")
        if self._info is None or "target_pose_cam" not in self._info:
            raise RuntimeError("oracle_pose=True needs observe_info(info) before predict()")
        return np.asarray(self._info["target_pose_cam"], dtype=float)

    @abstractmethod
    def twist(self, obs: dict[str, Array]) -> Array:
        """Camera twist ``(v, w)`` (m/s, rad/s, camera frame) for one observation."""

    def predict(
        self,
        observation: dict[str, Array],
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[Array, Any]:
        """SB3-style ``predict``: returns ``(action, state)``; the action saturates the speed limits."""
        if episode_start is not None and bool(np.any(episode_start)):
            self.reset()
        obs = {k: np.asarray(v, dtype=float) for k, v in observation.items()}
        if obs["achieved_goal"].ndim == 2:  # a batch of one (VecEnv style)
            if obs["achieved_goal"].shape[0] != 1:
                raise ValueError("analytic policies act on one environment at a time")
            action, _ = self.predict({k: v[0] for k, v in obs.items()}, state, None, deterministic)
            return action[None], state
        return self.action_of(self.scheduled(self.twist(obs), obs)), state

    def image_error_px(self, obs: dict[str, Array]) -> float:
        """The largest key-point distance (pixels, through ``model.camera``) between ``obs["achieved_goal"]`` and
        ``obs["desired_goal"]``: the success test's error (docs/conventions.md, 'Key points') as the controller
        measures it."""
        m, desired = self.model, np.asarray(obs["desired_goal"], dtype=float)
        features = m.target.features
        key = desired.tobytes()
        if self._goal_keypoints is None or self._goal_keypoints[0] != key:  # the goal's key points, once per goal
            self._goal_keypoints = (key, features.keypoints(desired))
        return float(features.error_px_to(obs["achieved_goal"], self._goal_keypoints[1], m.camera))

    def scheduled(self, twist: Array, obs: dict[str, Array]) -> Array:
        """The settle gain schedule (docs/conventions.md, 'Settle gain schedule'): ``twist * settle_scale`` where
        :meth:`image_error_px` is under ``settle_px``, else ``twist`` (off by default: ``settle_px=None``)."""
        if self.settle_px is None or self.image_error_px(obs) >= self.settle_px:
            return twist
        return np.asarray(twist, dtype=float) * self.settle_scale

    def action_of(self, twist: Array) -> Array:
        """The env action of a camera twist (saturated at the speed limits; a malformed twist is a stop)."""
        try:
            return self.unwrapped.twist_to_action(twist).astype(np.float32)
        except (TypeError, ValueError):  # not 6 finite numbers: a stop
            return np.zeros(6, dtype=np.float32)
