"""The free camera's pose update and the pose error to the goal, as kernels over rows.

* :func:`move`: ``cTo <- exp(-xi^ dt) cTo`` for camera twists ``xi`` (SPEC I.8; the closed form of
  :func:`vs_gym.geometry.exp_se3`, docs/conventions.md 'Twists').
* :func:`pose_error_row`: distance of the camera centres and angle of the relative rotation to the goal camera
  (docs/conventions.md, 'Pose error'; :func:`vs_gym.geometry.camera_pose_error`).
"""

from __future__ import annotations

import math

import numpy as np

from vs_gym.core.jit import allocating, kernel, row


@row
def exp_coefficients(th2: float) -> tuple[float, float, float]:
    """``a = sin th / th``, ``b = (1 - cos th) / th^2``, ``c = (th - sin th) / th^3`` (Taylor series below
    ``th^2 = 1e-10``)."""
    if th2 < 1e-10:
        return 1.0 - th2 / 6.0, 0.5 - th2 / 24.0, 1.0 / 6.0 - th2 / 120.0
    th = math.sqrt(th2)
    st, ct = math.sin(th), math.cos(th)
    return st / th, (1.0 - ct) / th2, (th - st) / (th2 * th)


@row
def move_row(C: np.ndarray, xi: np.ndarray, dt: float, out: np.ndarray) -> None:
    """``out = exp(-xi^ dt) C`` for one pose ``C (4, 4)`` and camera twist ``xi = (v, w)``; ``exp`` in closed form,
    ``R = I + a W + b W^2``, ``t = (I + b W + c W^2) v`` (SPEC I.8, :func:`vs_gym.geometry.exp_se3`). ``out`` may
    not alias ``C``."""
    vx, vy, vz = -xi[0] * dt, -xi[1] * dt, -xi[2] * dt
    wx, wy, wz = -xi[3] * dt, -xi[4] * dt, -xi[5] * dt
    xx, yy, zz, xy, xz, yz = wx * wx, wy * wy, wz * wz, wx * wy, wx * wz, wy * wz
    th2 = xx + yy + zz
    a, b, c = exp_coefficients(th2)
    e00, e01, e02 = 1.0 + b * (xx - th2), -a * wz + b * xy, a * wy + b * xz
    e10, e11, e12 = a * wz + b * xy, 1.0 + b * (yy - th2), -a * wx + b * yz
    e20, e21, e22 = -a * wy + b * xz, a * wx + b * yz, 1.0 + b * (zz - th2)
    j00, j01, j02 = 1.0 + c * (xx - th2), -b * wz + c * xy, b * wy + c * xz
    j10, j11, j12 = b * wz + c * xy, 1.0 + c * (yy - th2), -b * wx + c * yz
    j20, j21, j22 = -b * wy + c * xz, b * wx + c * yz, 1.0 + c * (zz - th2)
    t0 = j00 * vx + j01 * vy + j02 * vz
    t1 = j10 * vx + j11 * vy + j12 * vz
    t2 = j20 * vx + j21 * vy + j22 * vz
    for k in range(4):
        c0, c1, c2 = C[0, k], C[1, k], C[2, k]
        out[0, k] = e00 * c0 + e01 * c1 + e02 * c2
        out[1, k] = e10 * c0 + e11 * c1 + e12 * c2
        out[2, k] = e20 * c0 + e21 * c1 + e22 * c2
    out[0, 3] += t0
    out[1, 3] += t1
    out[2, 3] += t2
    out[3, 0], out[3, 1], out[3, 2], out[3, 3] = 0.0, 0.0, 0.0, 1.0


@kernel
def move_rows(cTo: np.ndarray, xi: np.ndarray, dt: float, out: np.ndarray) -> None:
    """:func:`move` with its workspace ``out (4, 4)``."""
    for i in range(cTo.shape[0]):
        move_row(cTo[i], xi[i], dt, out)
        for r in range(4):  # element by element: a slice copy would allocate
            for c in range(4):
                cTo[i, r, c] = out[r, c]


@allocating
def move(cTo: np.ndarray, xi: np.ndarray, dt: float) -> None:
    """Move every pose ``cTo (N, 4, 4)`` in place by its camera twist ``xi (N, 6)`` for ``dt`` seconds (SPEC I.8)."""
    move_rows(cTo, xi, dt, np.empty((4, 4)))


@allocating
def moved(C: np.ndarray, xi: np.ndarray, dt: float) -> np.ndarray:
    """``exp(-xi^ dt) C`` as a new pose (one pose ``C (4, 4)``, one twist ``xi (6,)``; SPEC I.8)."""
    out = np.empty((4, 4))
    move_row(C, xi, dt, out)
    return out


@row
def pose_error_row(C: np.ndarray, g_center: np.ndarray, g_R: np.ndarray) -> tuple[float, float]:
    """``(|c - c*|, angle(R R*^T))``: camera centres ``c = -R^T t`` (target frame) and the relative rotation's angle
    ``acos((tr(R R*^T) - 1) / 2)`` (docs/conventions.md, 'Pose error')."""
    tx, ty, tz = C[0, 3], C[1, 3], C[2, 3]
    dx = -(C[0, 0] * tx + C[1, 0] * ty + C[2, 0] * tz) - g_center[0]
    dy = -(C[0, 1] * tx + C[1, 1] * ty + C[2, 1] * tz) - g_center[1]
    dz = -(C[0, 2] * tx + C[1, 2] * ty + C[2, 2] * tz) - g_center[2]
    tr = 0.0
    for r in range(3):
        for c in range(3):
            tr += C[r, c] * g_R[r, c]
    cos = 0.5 * (tr - 1.0)
    cos = min(1.0, max(-1.0, cos))
    return math.sqrt(dx * dx + dy * dy + dz * dz), math.acos(cos)
