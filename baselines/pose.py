"""Pose of a planar target from its image: ``H = c^{-1}(y)`` (SPEC I.1, seed 000 section 3).

Four or more coplanar points in general position determine ``cTo`` uniquely on ``V'``. We use OpenCV's IPPE
(infinitesimal plane-based pose estimation, ``cv2.SOLVEPNP_IPPE``), which returns the two planar solutions; with
normalised image coordinates the camera matrix is the identity. The solution kept is the one with every point in
front of the camera, facing (``T . r3 > 0``, SPEC I.2) and the smallest reprojection error. An optional
Levenberg-Marquardt refinement (``cv2.solvePnPRefineLM``) polishes noisy data (costs about 0.3 ms).
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

_K_IDENTITY = np.eye(3)


def pose_from_normalized_points(
    y: ArrayLike,
    points_o: ArrayLike,
    refine: bool = False,
) -> tuple[Array | None, float]:
    """``(cTo, rms reprojection error)`` from normalised image points ``y`` (N, 2) of the planar target points
    ``points_o`` (N, 3, ``z = 0``), or ``(None, inf)`` when no solution lies in front of the camera.

    The facing solution is preferred; if neither IPPE solution faces the camera, the best one in front is returned.
    """
    img = np.ascontiguousarray(np.asarray(y, dtype=np.float64).reshape(-1, 2))
    obj = np.ascontiguousarray(np.asarray(points_o, dtype=np.float64).reshape(-1, 3))
    if img.shape[0] != obj.shape[0] or img.shape[0] < 4 or not np.all(np.isfinite(img)):
        return None, float("inf")
    try:
        n, rvecs, tvecs, errs = cv2.solvePnPGeneric(obj, img, _K_IDENTITY, None, flags=cv2.SOLVEPNP_IPPE)
    except cv2.error:
        return None, float("inf")
    # IPPE sorts its solutions by reprojection error: take the first one in front and facing, else the first in front
    best: tuple[float, Array, Array] | None = None
    for k in range(int(n)):
        R, _ = cv2.Rodrigues(rvecs[k])
        t = tvecs[k].reshape(3)
        if float(np.min(obj @ R[2])) + float(t[2]) <= 0.0:
            continue
        err = float(errs[k, 0]) if errs is not None else 0.0
        if float(t @ R[:, 2]) > 0.0:
            best = (err, R, t)
            break
        if best is None:
            best = (err, R, t)
    if best is None:
        return None, float("inf")
    err, R, t = best
    if refine:
        rvec, _ = cv2.Rodrigues(R)
        rvec, tvec = cv2.solvePnPRefineLM(obj, img, _K_IDENTITY, None, rvec, t.reshape(3, 1).copy())
        R, _ = cv2.Rodrigues(rvec)
        t = tvec.reshape(3)
        P = obj @ R.T + t
        err = float(np.sqrt(np.mean(np.sum((P[:, :2] / P[:, 2:3] - img) ** 2, axis=1))))
    H = np.eye(4)
    H[:3, :3] = R
    H[:3, 3] = t
    return H, err


def pose_from_pixels(
    uv: ArrayLike, points_o: ArrayLike, K: ArrayLike, refine: bool = False
) -> tuple[Array | None, float]:
    """Same as :func:`pose_from_normalized_points` for pixel points and the model camera matrix ``K``."""
    K = np.asarray(K, dtype=float)
    uv = np.asarray(uv, dtype=float).reshape(-1, 2)
    y = np.column_stack([(uv[:, 0] - K[0, 2]) / K[0, 0], (uv[:, 1] - K[1, 2]) / K[1, 1]])
    return pose_from_normalized_points(y, points_o, refine)
