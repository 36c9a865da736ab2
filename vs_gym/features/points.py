"""Point features: projection and interaction matrix (SPEC I.1, II.5; Chaumette 1998)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def transform_points(cTo: ArrayLike, points_o: ArrayLike) -> Array:
    """Camera-frame coordinates ``(N, 3)`` of target-frame points ``(N, 3)``."""
    cTo = np.asarray(cTo, dtype=float)
    return np.asarray(points_o, dtype=float) @ cTo[:3, :3].T + cTo[:3, 3]


def project_points(cTo: ArrayLike, points_o: ArrayLike) -> tuple[Array, Array]:
    """Normalised image coordinates ``(N, 2)`` and depths ``(N,)``: ``y_i = pi(R p_i + T)`` (SPEC I.1)."""
    pc = transform_points(cTo, points_o)
    Z = pc[:, 2]
    return pc[:, :2] / Z[:, None], Z


def point_interaction(xy: ArrayLike, Z: ArrayLike) -> Array:
    """Stacked ``(2N, 6)`` interaction matrix of normalised points at depths ``Z`` (SPEC II.5, point)."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    Z = np.broadcast_to(np.asarray(Z, dtype=float), (xy.shape[0],))
    x, y = xy[:, 0], xy[:, 1]
    iz = 1.0 / Z
    L = np.zeros((xy.shape[0], 2, 6))
    L[:, 0, 0] = -iz
    L[:, 0, 2] = x * iz
    L[:, 0, 3] = x * y
    L[:, 0, 4] = -(1.0 + x * x)
    L[:, 0, 5] = y
    L[:, 1, 1] = -iz
    L[:, 1, 2] = y * iz
    L[:, 1, 3] = 1.0 + y * y
    L[:, 1, 4] = -x * y
    L[:, 1, 5] = -x
    return L.reshape(-1, 6)
