"""Obstacles: occluding bodies of a scenario (``obstacles:`` in a scenario YAML), given in the target frame.

:func:`vs_gym.core.task.obstacle_arrays` packs them for the task core, which runs the ray and collision tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True, eq=False)
class Obstacle:
    """An occluding body, given in the target frame: a ``box`` (``size`` full extents) or a ``sphere``."""

    shape: str
    position: np.ndarray
    size: np.ndarray | None = None
    radius: float | None = None
    rgba: tuple[float, float, float, float] = (0.5, 0.5, 0.5, 1.0)

    def distance(self, p_o: np.ndarray) -> Any:
        """Distance (m) from the target-frame point ``p_o`` to the body (0 inside): a float, or ``(...)`` for points
        ``(..., 3)``."""
        if np.ndim(p_o) > 1:
            p = np.asarray(p_o, dtype=float)
            if self.shape == "box":
                q = np.maximum(np.abs(p - self.position) - 0.5 * self.size, 0.0)
                return np.sqrt(np.sum(q * q, axis=-1))
            return np.maximum(0.0, np.sqrt(np.sum((p - self.position) ** 2, axis=-1)) - float(self.radius))
        if self.shape == "box":
            q = np.maximum(np.abs(np.asarray(p_o) - self.position) - 0.5 * self.size, 0.0)
            return float(np.sqrt(q @ q))
        return max(0.0, float(np.linalg.norm(np.asarray(p_o) - self.position)) - float(self.radius))

