"""SE(3) helpers: skew, exponential and logarithm of twists, adjoint (twist order (v, w); see conventions)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def skew(w: ArrayLike) -> Array:
    """Skew-symmetric matrix ``[w]x`` with ``[w]x @ u = w x u``."""
    wx, wy, wz = np.asarray(w, dtype=float)
    return np.array([[0.0, -wz, wy], [wz, 0.0, -wx], [-wy, wx, 0.0]])


def rot_exp(w: ArrayLike) -> Array:
    """Rodrigues' formula: ``exp([w]x)`` for a rotation vector ``w`` (radians)."""
    w = np.asarray(w, dtype=float)
    th = float(np.sqrt(w @ w))
    W = skew(w)
    if th < 1e-8:
        return np.eye(3) + W + 0.5 * W @ W
    return np.eye(3) + (np.sin(th) / th) * W + ((1.0 - np.cos(th)) / th**2) * (W @ W)


def rot_log(R: ArrayLike) -> Array:
    """Rotation vector ``w`` with ``rot_exp(w) = R`` and ``|w| <= pi``."""
    R = np.asarray(R, dtype=float)
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    th = float(np.arccos(c))
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if th < 1e-8:
        return 0.5 * v
    if np.pi - th < 1e-6:
        # near pi: axis from the symmetric part
        B = (R + np.eye(3)) / 2.0
        i = int(np.argmax(np.diag(B)))
        a = B[:, i] / np.sqrt(max(B[i, i], 1e-300))
        a = a / np.linalg.norm(a)
        if a @ v < 0:
            a = -a
        return th * a
    return th / (2.0 * np.sin(th)) * v


def _left_jacobian(w: Array) -> Array:
    th = float(np.sqrt(w @ w))
    W = skew(w)
    if th < 1e-6:
        return np.eye(3) + 0.5 * W + (W @ W) / 6.0
    return (
        np.eye(3)
        + ((1.0 - np.cos(th)) / th**2) * W
        + ((th - np.sin(th)) / th**3) * (W @ W)
    )


def exp_se3(xi: ArrayLike) -> Array:
    """Exponential of the twist ``xi = (v, w)``: the 4x4 pose reached by moving with ``xi`` for unit time.

    ``R = I + a W + b W^2``, ``t = (I + b W + c W^2) v`` with ``a = sin th / th``, ``b = (1 - cos th) / th^2``,
    ``c = (th - sin th) / th^3`` (closed form, scalar arithmetic for speed; Taylor series near ``th = 0``).
    """
    vx, vy, vz, wx, wy, wz = np.asarray(xi, dtype=float).reshape(6).tolist()
    th2 = wx * wx + wy * wy + wz * wz
    if th2 < 1e-10:
        a, b, c = 1.0 - th2 / 6.0, 0.5 - th2 / 24.0, 1.0 / 6.0 - th2 / 120.0
    else:
        th = math.sqrt(th2)
        st, ct = math.sin(th), math.cos(th)
        a, b, c = st / th, (1.0 - ct) / th2, (th - st) / (th2 * th)
    # W^2 = w w^T - th2 I
    xx, yy, zz, xy, xz, yz = wx * wx, wy * wy, wz * wz, wx * wy, wx * wz, wy * wz
    r00, r01, r02 = 1.0 + b * (xx - th2), -a * wz + b * xy, a * wy + b * xz
    r10, r11, r12 = a * wz + b * xy, 1.0 + b * (yy - th2), -a * wx + b * yz
    r20, r21, r22 = -a * wy + b * xz, a * wx + b * yz, 1.0 + b * (zz - th2)
    j00, j01, j02 = 1.0 + c * (xx - th2), -b * wz + c * xy, b * wy + c * xz
    j10, j11, j12 = b * wz + c * xy, 1.0 + c * (yy - th2), -b * wx + c * yz
    j20, j21, j22 = -b * wy + c * xz, b * wx + c * yz, 1.0 + c * (zz - th2)
    return np.array(
        [
            [r00, r01, r02, j00 * vx + j01 * vy + j02 * vz],
            [r10, r11, r12, j10 * vx + j11 * vy + j12 * vz],
            [r20, r21, r22, j20 * vx + j21 * vy + j22 * vz],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def log_se3(T: ArrayLike) -> Array:
    """Logarithm of a pose: the twist ``(v, w)`` with ``exp_se3(xi) = T``."""
    T = np.asarray(T, dtype=float)
    w = rot_log(T[:3, :3])
    v = np.linalg.solve(_left_jacobian(w), T[:3, 3])
    return np.concatenate([v, w])


def plane_basis(normal: ArrayLike) -> tuple[Array, Array, Array]:
    """Right-handed orthonormal ``(e1, e2, n)`` with ``n`` the unit ``normal`` (``e1 = helper x n``, normalised,
    with ``helper`` the x axis unless ``n`` is nearly along it, then the y axis; ``e2 = n x e1``)."""
    n = np.asarray(normal, dtype=float)
    n = n / np.linalg.norm(n)
    helper = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(helper, n)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1), n


def make_pose(R: ArrayLike, t: ArrayLike) -> Array:
    """4x4 pose from a rotation matrix and a translation."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=float)
    T[:3, 3] = np.asarray(t, dtype=float)
    return T


def as_rigid_pose(value: Any, name: str) -> Array:
    """``value`` as a 4x4 float rigid transform, or a ``ValueError`` naming ``name``: not numeric, not a finite 4x4
    matrix, or not rigid (rotation block orthonormal with det +1 to 1e-6, last row ``0 0 0 1`` to 1e-9). The one
    check of user-given poses (reset options, suites' starts files)."""
    try:
        T = np.array(value, dtype=float)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: not a 4x4 numeric matrix ({e})") from e
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"{name}: expected a finite 4x4 matrix, got shape {T.shape}")
    R = T[:3, :3]
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-6 or np.linalg.det(R) < 0 or np.abs(T[3] - [0, 0, 0, 1]).max() > 1e-9:
        raise ValueError(f"{name}: not a rigid transform (rotation block must be orthonormal with det +1, last row "
                         "0 0 0 1)")
    return T


def inv_pose(T: ArrayLike) -> Array:
    """Inverse of a rigid transform, using ``R^T``."""
    T = np.asarray(T, dtype=float)
    R, t = T[:3, :3], T[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ t
    return out


def adjoint(T: ArrayLike) -> Array:
    """Adjoint of ``aTb`` acting on twists ``(v, w)``: ``xi_a = adjoint(aTb) @ xi_b``."""
    T = np.asarray(T, dtype=float)
    R, t = T[:3, :3], T[:3, 3]
    A = np.zeros((6, 6))
    A[:3, :3] = R
    A[:3, 3:] = skew(t) @ R
    A[3:, 3:] = R
    return A


def rpy_to_matrix(rpy: ArrayLike) -> Array:
    """Rotation ``Rz(yaw) @ Ry(pitch) @ Rx(roll)`` from ``(roll, pitch, yaw)`` in radians; ``(..., 3)`` angles give
    ``(..., 3, 3)`` (the same products, elementwise)."""
    if np.ndim(rpy) > 1:
        a = np.asarray(rpy, dtype=float)
        cr, sr, cp, sp = np.cos(a[..., 0]), np.sin(a[..., 0]), np.cos(a[..., 1]), np.sin(a[..., 1])
        cy, sy = np.cos(a[..., 2]), np.sin(a[..., 2])
        out = np.empty(a.shape[:-1] + (3, 3))
        out[..., 0, 0], out[..., 0, 1], out[..., 0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
        out[..., 1, 0], out[..., 1, 1], out[..., 1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
        out[..., 2, 0], out[..., 2, 1], out[..., 2, 2] = -sp, cp * sr, cp * cr
        return out
    r, p, y = np.asarray(rpy, dtype=float).reshape(3).tolist()
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def pose_distance(Ta: ArrayLike, Tb: ArrayLike) -> tuple[float, float]:
    """Translation distance (m) and rotation angle (rad) between two poses."""
    Ta, Tb = np.asarray(Ta, dtype=float), np.asarray(Tb, dtype=float)
    dt = float(np.linalg.norm(Ta[:3, 3] - Tb[:3, 3]))
    dR = Ta[:3, :3].T @ Tb[:3, :3]
    return dt, float(np.linalg.norm(rot_log(dR)))


def camera_pose_error(cTo: ArrayLike, goal_center_o: ArrayLike, goal_R: ArrayLike) -> tuple[Array, Array]:
    """Distance (m) between the camera centres and angle (rad) of the relative rotation of the camera at ``cTo``
    and at the goal, from the goal's camera centre ``goal_center_o = -R*^T t*`` (target frame) and rotation
    ``goal_R = R*`` (docs/conventions.md, 'Pose error'). Vectorised over leading axes of ``cTo`` ``(..., 4, 4)``.

    The angle is ``acos((tr(R R*^T) - 1) / 2)`` with ``tr(R R*^T) = sum(R * R*)``; its resolution is ~1e-8 rad."""
    T = np.asarray(cTo, dtype=float)
    R, t = T[..., :3, :3], T[..., :3, 3]
    g = np.asarray(goal_center_o, dtype=float)
    d2 = 0.0
    for i in range(3):  # component-wise: reductions over short axes are slow for large batches
        ci = -(R[..., 0, i] * t[..., 0] + R[..., 1, i] * t[..., 1] + R[..., 2, i] * t[..., 2]) - g[i]
        d2 = d2 + ci * ci
    tr = np.ascontiguousarray(R).reshape(R.shape[:-2] + (9,)) @ np.asarray(goal_R, dtype=float).reshape(9)
    cos = 0.5 * (tr - 1.0)
    return np.sqrt(d2), np.arccos(np.clip(cos, -1.0, 1.0))
