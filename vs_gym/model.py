"""``env.unwrapped.model``: everything a controller designer is allowed to know, frozen."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vs_gym.camera import Camera
from vs_gym.obstacles import Obstacle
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
    #: success v2's settle bound: every pose of the hold within this camera-centre distance (m) and rotation angle
    #: (rad) of the hold's first pose (docs/conventions.md, 'Success test')
    success_settle_m: float = 0.002
    success_settle_rad: float = 0.0035
    #: the scenario's occluding bodies (target frame): a controller may know them (the visibility planner does)
    obstacles: tuple[Obstacle, ...] = ()

    @property
    def speed_limits(self) -> np.ndarray:
        """Per-component twist limits ``(v, v, v, w, w, w)``."""
        return np.array([self.max_linear_speed] * 3 + [self.max_angular_speed] * 3)
