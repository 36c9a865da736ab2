"""``env.unwrapped.model``: everything a controller designer is allowed to know, frozen."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vs_gym.camera import Camera
from vs_gym.targets import Target


@dataclass(frozen=True, eq=False)
class TaskModel:
    """Calibrated camera, target geometry (target frame), goal, timing and speed limits.

    ``goal_pose`` is ``cTo*``; ``desired_features`` is ``s*`` (normalised, see :mod:`vs_gym.conventions`).
    """

    camera: Camera
    target: Target
    goal_pose: np.ndarray
    desired_features: np.ndarray
    feature_names: tuple[str, ...]
    dt: float
    max_linear_speed: float
    max_angular_speed: float
    success_threshold_px: float
    success_hold_steps: int
    fov_margin_px: float
    max_episode_steps: int

    @property
    def speed_limits(self) -> np.ndarray:
        """Per-component twist limits ``(v, v, v, w, w, w)``."""
        return np.array([self.max_linear_speed] * 3 + [self.max_angular_speed] * 3)
