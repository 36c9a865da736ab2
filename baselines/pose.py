"""Pose of a planar target from its image: ``H = c^{-1}(y)`` (SPEC I.1, seed 000 section 3).

Four or more coplanar points in general position determine ``cTo`` uniquely on ``V'``. We use OpenCV's IPPE
(infinitesimal plane-based pose estimation, ``cv2.SOLVEPNP_IPPE``), which returns the two planar solutions; with
normalised image coordinates the camera matrix is the identity. The solution kept has every point in front of the
camera and the smallest reprojection error, with ties broken towards the facing one (``T . r3 > 0``, SPEC I.2).
An optional Levenberg-Marquardt refinement (``cv2.solvePnPRefineLM``) polishes noisy data (costs about 0.3 ms).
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
    tie: float = 1.5,
) -> tuple[Array | None, float]:
    """``(cTo, rms reprojection error)`` from normalised image points ``y`` (N, 2) of the planar target points
    ``points_o`` (N, 3, ``z = 0``), or ``(None, inf)`` when no solution lies in front of the camera.

    The solution with the smallest reprojection error wins (the true pose on exact data); a facing solution whose
    error is within ``tie`` times the best one is preferred over a non-facing best one.
    """
    img = np.ascontiguousarray(np.asarray(y, dtype=np.float64).reshape(-1, 2))
    obj = np.ascontiguousarray(np.asarray(points_o, dtype=np.float64).reshape(-1, 3))
    if img.shape[0] != obj.shape[0] or img.shape[0] < 4 or not np.all(np.isfinite(img)):
        return None, float("inf")
    try:
        n, rvecs, tvecs, errs = cv2.solvePnPGeneric(obj, img, _K_IDENTITY, None, flags=cv2.SOLVEPNP_IPPE)
    except cv2.error:
        return None, float("inf")
    # keep the smallest reprojection error among the solutions in front of the camera; on a near tie (the two-fold
    # planar ambiguity of a far or fronto-parallel view) prefer the facing one (V' is facing, SPEC I.2)
    cands: list[tuple[float, bool, Array, Array]] = []
    for k in range(int(n)):
        R, _ = cv2.Rodrigues(rvecs[k])
        t = tvecs[k].reshape(3)
        if float(np.min(obj @ R[2])) + float(t[2]) <= 0.0:
            continue
        err = float(errs[k, 0]) if errs is not None else 0.0
        cands.append((err, float(t @ R[:, 2]) > 0.0, R, t))
    if not cands:
        return None, float("inf")
    cands.sort(key=lambda c: c[0])
    err, _, R, t = cands[0]
    if not cands[0][1]:
        for c in cands[1:]:
            if c[1] and c[0] <= tie * err + 1e-12:
                err, _, R, t = c
                break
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
