"""The free-flying camera: the kinematic plant of both seed papers (pure numpy, no PyBullet)."""

from __future__ import annotations

from typing import Any

import numpy as np

from vs_gym.core import se3
from vs_gym.obstacles import Obstacle
from vs_gym.plants.base import Array, Plant


class FreeCameraPlant(Plant):
    """``cTo <- exp(-xi^ dt) @ cTo``: the exact pose update for a constant camera twist over ``dt`` (SPEC I.8).

    The camera body is a ball of ``radius`` (m) at the camera centre; it collides with the scenario's obstacles
    (boxes and balls, target frame), so nothing flies through a post."""

    def __init__(self, obstacles: tuple[Obstacle, ...] = (), radius: float = 0.02) -> None:
        self._cTo = np.eye(4)
        self.obstacles, self.radius = tuple(obstacles), float(radius)

    @property
    def cTo(self) -> Array:
        return self._cTo

    def reset(self, cTo: Array) -> None:
        self._cTo = np.array(cTo, dtype=float)

    def apply_twist(self, xi: Array, dt: float) -> None:
        self._cTo = se3.moved(self._cTo, np.asarray(xi, dtype=float), float(dt))  # the task core's (SPEC I.8)

    def in_collision(self) -> bool:
        """The camera ball touches an obstacle (exact distances to boxes and balls)."""
        if not self.obstacles:
            return False
        R, t = self._cTo[:3, :3], self._cTo[:3, 3]
        return any(ob.distance(-(R.T @ t)) < self.radius for ob in self.obstacles)

    def get_state(self) -> dict[str, Any]:
        return {"cTo": self._cTo.copy()}

    def set_state(self, state: dict[str, Any]) -> None:
        self._cTo = np.array(state["cTo"], dtype=float)
