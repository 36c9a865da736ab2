"""Ellipses: the image of a circle (SPEC II.2-II.3, seed 001 eqs. (2)-(5)) and of a sphere (SPEC II.4).

A conic is stored as ``K = (K0, K1, K2, K3, K4, K5)`` for
``K0 X^2 + K1 Y^2 + 2 K2 X Y + 2 K3 X + 2 K4 Y + K5 = 0`` in normalised coordinates (seed 001 eq. (3)).
Moments are Chaumette's area-normalised centred moments ``n_ij`` (``mu_ij`` of seed 001 is ``4 n_ij``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def circle_conic(center_c: ArrayLike, normal_c: ArrayLike, radius: float) -> tuple[Array, Array]:
    """Image conic ``K`` of a circle given in the camera frame and its plane ``(A, B, C)`` with ``1/Z = AX+BY+C``.

    Seed 001 eqs. (3)-(4): ``a = alpha / delta`` etc., ``lambda = |x0|^2 - r^2``, ``delta = n . x0``.
    """
    x0, y0, z0 = np.asarray(center_c, dtype=float)
    al, be, ga = np.asarray(normal_c, dtype=float)
    delta = al * x0 + be * y0 + ga * z0
    if abs(delta) < 1e-12:
        raise ValueError("the circle's plane passes through the pinhole: its image is degenerate")
    a, b, c = al / delta, be / delta, ga / delta
    lam = x0 * x0 + y0 * y0 + z0 * z0 - radius * radius
    K = np.array(
        [
            a * a * lam + 1.0 - 2.0 * a * x0,
            b * b * lam + 1.0 - 2.0 * b * y0,
            a * b * lam - b * x0 - a * y0,
            a * c * lam - c * x0 - a * z0,
            b * c * lam - c * y0 - b * z0,
            c * c * lam + 1.0 - 2.0 * c * z0,
        ]
    )
    return K, np.array([a, b, c])


def sphere_conic(center_c: ArrayLike, radius: float) -> tuple[Array, Array]:
    """Image conic ``K`` of a sphere and its limb plane ``(A, B, C) = c / (|c|^2 - r^2)`` (SPEC II.4, II.5)."""
    x0, y0, z0 = np.asarray(center_c, dtype=float)
    r2 = radius * radius
    lam = x0 * x0 + y0 * y0 + z0 * z0 - r2
    K = np.array(
        [y0 * y0 + z0 * z0 - r2, x0 * x0 + z0 * z0 - r2, -x0 * y0, -x0 * z0, -y0 * z0, x0 * x0 + y0 * y0 - r2]
    )
    return K, np.array([x0, y0, z0]) / lam


def conic_moments(K: ArrayLike) -> Array:
    """Centroid and moments ``(xg, yg, n20, n11, n02)`` of the ellipse ``K`` (SPEC II.3, singularity-free form).

    ``[[mu20, mu11], [mu11, mu02]] = kappa M0^{-1}`` with ``mu = 4 n``.
    """
    K0, K1, K2, K3, K4, K5 = np.asarray(K, dtype=float)
    det = K0 * K1 - K2 * K2
    if det <= 0:
        raise ValueError("conic is not an ellipse (K0 K1 - K2^2 <= 0)")
    xg = (K2 * K4 - K1 * K3) / det
    yg = (K2 * K3 - K0 * K4) / det
    kappa = K0 * xg * xg + 2.0 * K2 * xg * yg + K1 * yg * yg - K5
    s = kappa / (4.0 * det)
    return np.array([xg, yg, s * K1, -s * K2, s * K0])


def ellipse_extremes(m: ArrayLike) -> Array:
    """``(x_min, x_max, y_min, y_max)`` of an ellipse from its moments: ``X +- sqrt(mu20)`` (SPEC II.3)."""
    xg, yg, n20, _, n02 = np.asarray(m, dtype=float)[..., :5].T
    hx, hy = 2.0 * np.sqrt(np.maximum(n20, 0.0)), 2.0 * np.sqrt(np.maximum(n02, 0.0))
    return np.stack([xg - hx, xg + hx, yg - hy, yg + hy], axis=-1)


def ellipse_keypoints(m: ArrayLike) -> Array:
    """Centroid and the four bounding-box tangency points of ellipses ``(..., 5)`` -> ``(..., 5, 2)``.

    The point of largest X is ``(xg + sqrt(mu20), yg + mu11 / sqrt(mu20))`` with ``mu = 4 n``.
    """
    m = np.asarray(m, dtype=float)
    if m.ndim == 1:  # one ellipse (a controller's step): the same operations in scalar arithmetic, the same bits
        xg, yg, n20, n11, n02 = m.tolist()
        s20, s02 = math.sqrt(max(n20, 1e-300)), math.sqrt(max(n02, 1e-300))
        dx0, dy0, dx1, dy1 = 2.0 * s20, 2.0 * n11 / s20, 2.0 * n11 / s02, 2.0 * s02
        return np.array([[xg, yg], [xg + dx0, yg + dy0], [xg - dx0, yg - dy0], [xg + dx1, yg + dy1],
                         [xg - dx1, yg - dy1]])
    n11 = m[..., 3]
    s20 = np.sqrt(np.maximum(m[..., 2], 1e-300))
    s02 = np.sqrt(np.maximum(m[..., 4], 1e-300))
    off = np.empty(m.shape[:-1] + (2, 2))
    off[..., 0, 0] = 2.0 * s20  # x-extreme point - centroid
    off[..., 0, 1] = 2.0 * n11 / s20
    off[..., 1, 0] = 2.0 * n11 / s02  # y-extreme point - centroid
    off[..., 1, 1] = 2.0 * s02
    # rows: centroid, centroid +- x-offset, centroid +- y-offset
    return m[..., None, 0:2] + KEYPOINT_SIGNS @ off


KEYPOINT_SIGNS = np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


def ellipse_interaction(m: ArrayLike, plane: ArrayLike) -> Array:
    """``(5, 6)`` interaction matrix of ``(xg, yg, n20, n11, n02)`` for the plane ``1/Z = AX + BY + C``.

    SPEC II.5 (Chaumette 2004, centred moments with vanishing third-order moments). For a sphere use its limb
    plane (:func:`sphere_conic`).
    """
    xg, yg, n20, n11, n02 = np.asarray(m, dtype=float)
    A, B, C = np.asarray(plane, dtype=float)
    izg = A * xg + B * yg + C
    L = np.zeros((5, 6))
    L[0] = [-izg, 0.0, xg * izg + 4 * (A * n20 + B * n11), xg * yg + 4 * n11, -(1 + xg * xg + 4 * n20), yg]
    L[1] = [0.0, -izg, yg * izg + 4 * (A * n11 + B * n02), 1 + yg * yg + 4 * n02, -xg * yg - 4 * n11, -xg]
    L[2] = [
        -2 * (A * n20 + B * n11),
        0.0,
        2 * ((izg + A * xg) * n20 + B * xg * n11),
        2 * (yg * n20 + xg * n11),
        -4 * xg * n20,
        2 * n11,
    ]
    L[3] = [
        -(A * n11 + B * n02),
        -(A * n20 + B * n11),
        n11 * (3 * A * xg + 3 * B * yg + 2 * C) + A * yg * n20 + B * xg * n02,
        3 * yg * n11 + xg * n02,
        -3 * xg * n11 - yg * n20,
        n02 - n20,
    ]
    L[4] = [
        0.0,
        -2 * (A * n11 + B * n02),
        2 * ((izg + B * yg) * n02 + A * yg * n11),
        4 * yg * n02,
        -2 * (yg * n11 + xg * n02),
        -2 * n11,
    ]
    return L
