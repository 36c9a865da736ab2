"""Start candidates from uniforms, as kernels (the samplers of :mod:`vs_gym.samplers` call them).

* :func:`goal_offset_poses`: the camera offset ``p = (t, rpy) = lo + u span`` from the goal camera,
  ``cTo = inv([R(rpy), t]) cTo*`` with ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (conventions, 'Rotations').
"""

from __future__ import annotations

import math

import numpy as np

from vs_gym.core.jit import kernel


@kernel
def goal_offset_poses(u: np.ndarray, lo: np.ndarray, span: np.ndarray, goal: np.ndarray, out: np.ndarray) -> None:
    """``out (M, 4, 4)``: the candidates of uniforms ``u (M, 6)`` (``R^T`` applied to the goal's rotation and to
    ``t* - t``)."""
    p = np.empty(6)
    R = np.empty((3, 3))
    for i in range(u.shape[0]):
        for k in range(6):
            p[k] = lo[k] + u[i, k] * span[k]
        cr, sr, cp, sp = math.cos(p[3]), math.sin(p[3]), math.cos(p[4]), math.sin(p[4])
        cy, sy = math.cos(p[5]), math.sin(p[5])
        R[0, 0], R[0, 1], R[0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
        R[1, 0], R[1, 1], R[1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
        R[2, 0], R[2, 1], R[2, 2] = -sp, cp * sr, cp * cr
        d0, d1, d2 = goal[0, 3] - p[0], goal[1, 3] - p[1], goal[2, 3] - p[2]
        for r in range(3):
            for c in range(3):
                out[i, r, c] = R[0, r] * goal[0, c] + R[1, r] * goal[1, c] + R[2, r] * goal[2, c]
            out[i, r, 3] = R[0, r] * d0 + R[1, r] * d1 + R[2, r] * d2
            out[i, 3, r] = 0.0
        out[i, 3, 3] = 1.0
