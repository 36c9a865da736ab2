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



#: rows of the ``obstacles`` observation (``obstacle_obs=True``): scenarios with more obstacles refuse the option
MAX_OBSTACLES = 8
#: columns of one row, in the camera frame (metres): the validity flag (1 for a real obstacle, 0 for padding), the
#: shape flag (0 box, 1 ball), the centre, the half extents along the box's axes (a ball: its radius three times), and
#: the box's first two axes (unit vectors; the third is their cross product; a ball: the target's axes)
OBSTACLE_FIELDS = ("valid", "is_ball", "cx", "cy", "cz", "hx", "hy", "hz", "ux", "uy", "uz", "vx", "vy", "vz")


def obstacle_table(obstacles: tuple[Obstacle, ...]) -> np.ndarray:
    """``(MAX_OBSTACLES, 8)`` target-frame rows ``valid, is_ball, centre (3), half extents (3)``, zero-padded."""
    if len(obstacles) > MAX_OBSTACLES:
        raise ValueError(f"obstacle_obs=True supports at most {MAX_OBSTACLES} obstacles; the scenario has "
                         f"{len(obstacles)}")
    table = np.zeros((MAX_OBSTACLES, 8))
    for k, ob in enumerate(obstacles):
        half = 0.5 * np.asarray(ob.size, dtype=float) if ob.shape == "box" else np.full(3, float(ob.radius))
        table[k] = [1.0, 0.0 if ob.shape == "box" else 1.0, *ob.position, *half]
    return table


def obstacle_observation(table: np.ndarray, cTo: np.ndarray) -> np.ndarray:
    """The ``obstacles`` observation ``(N, MAX_OBSTACLES, 14)`` float32 (:data:`OBSTACLE_FIELDS`) of the poses
    ``cTo (N, 4, 4)``: centres ``R p + t`` and axes ``R e_x, R e_y`` in the camera frame (docs/conventions.md,
    'Obstacle observation'); padding rows stay zero."""
    C = np.asarray(cTo, dtype=float).reshape(-1, 4, 4)
    R, t = C[:, :3, :3], C[:, :3, 3]
    out = np.zeros((C.shape[0], MAX_OBSTACLES, 14))
    valid = table[:, 0] > 0
    out[:, :, :2] = table[None, :, :2]
    out[:, :, 2:5] = np.einsum("nij,kj->nki", R, table[:, 2:5]) + t[:, None, :]
    out[:, :, 5:8] = table[None, :, 5:8]
    out[:, :, 8:11] = R[:, None, :, 0]
    out[:, :, 11:14] = R[:, None, :, 1]
    out[:, ~valid, :] = 0.0
    return out.astype(np.float32)
