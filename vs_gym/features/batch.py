"""Vectorised versions of the feature math for poses with leading batch axes ``cTo`` ``(..., 4, 4)``.

Same formulas as :mod:`vs_gym.features.points` and :mod:`vs_gym.features.ellipse` (SPEC I.1, II.2-II.5, seed 001
eqs. (2)-(5)), evaluated with numpy broadcasting and no Python loop over the batch. The single-pose methods keep
their own (scalar) code paths, so single-pose results are unchanged; the batched results agree with them to a few
ulp (the camera-frame transform sums in a different order).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]


def is_batch(cTo: Array) -> bool:
    """True for ``(..., 4, 4)`` with at least one leading axis."""
    return cTo.ndim > 2


def transform(cTo: Array, points_o: ArrayLike) -> Array:
    """Camera-frame points ``(..., N, 3)`` of target-frame points ``(N, 3)`` at poses ``(..., 4, 4)``: one matrix
    product ``[cTo rows] @ [p; 1]`` over all poses (a stacked 4 x 4 product is ~8x slower in numpy)."""
    P = np.asarray(points_o, dtype=float)
    T = np.ascontiguousarray(cTo[..., :3, :])
    Ph = np.empty((P.shape[0], 4))
    Ph[:, :3], Ph[:, 3] = P, 1.0
    out = T.reshape(-1, 4) @ Ph.T  # (M * 3, N)
    return np.swapaxes(out.reshape(cTo.shape[:-2] + (3, P.shape[0])), -1, -2)


def amin(x: Array) -> Array:
    """``x.min(axis=-1)`` as pairwise minima over the (short) last axis: exact, and much faster for batches."""
    out = x[..., 0].copy()
    for k in range(1, x.shape[-1]):
        np.minimum(out, x[..., k], out=out)
    return out


def rotate(cTo: Array, v_o: ArrayLike) -> Array:
    """Camera-frame direction ``(..., 3)`` of a target-frame direction ``(3,)``."""
    return (np.asarray(v_o, dtype=float)[None] @ np.swapaxes(cTo[..., :3, :3], -1, -2))[..., 0, :]


def point_interaction(xy: Array, Z: Array) -> Array:
    """``(..., 2N, 6)`` interaction of normalised points ``(..., N, 2)`` at depths ``(..., N)`` (SPEC II.5, point)."""
    x, y = xy[..., 0], xy[..., 1]
    iz = 1.0 / Z
    L = np.zeros(xy.shape[:-1] + (2, 6))
    L[..., 0, 0] = -iz
    L[..., 0, 2] = x * iz
    L[..., 0, 3] = x * y
    L[..., 0, 4] = -(1.0 + x * x)
    L[..., 0, 5] = y
    L[..., 1, 1] = -iz
    L[..., 1, 2] = y * iz
    L[..., 1, 3] = 1.0 + y * y
    L[..., 1, 4] = -x * y
    L[..., 1, 5] = -x
    return L.reshape(xy.shape[:-2] + (-1, 6))


def circle_conic(c: Array, n: Array, r: float) -> tuple[Array, Array]:
    """Conics ``(..., 6)`` and planes ``(..., 3)`` of circles (centres, normals ``(..., 3)``), seed 001 eqs. (3)-(4)."""
    x0, y0, z0 = c[..., 0], c[..., 1], c[..., 2]
    al, be, ga = n[..., 0], n[..., 1], n[..., 2]
    delta = al * x0 + be * y0 + ga * z0
    a, b, cc = al / delta, be / delta, ga / delta
    lam = x0 * x0 + y0 * y0 + z0 * z0 - r * r
    K = np.stack([a * a * lam + 1.0 - 2.0 * a * x0, b * b * lam + 1.0 - 2.0 * b * y0,
                  a * b * lam - b * x0 - a * y0, a * cc * lam - cc * x0 - a * z0,
                  b * cc * lam - cc * y0 - b * z0, cc * cc * lam + 1.0 - 2.0 * cc * z0], axis=-1)
    return K, np.stack([a, b, cc], axis=-1)


def sphere_conic(c: Array, r: ArrayLike) -> tuple[Array, Array]:
    """Conics ``(..., 6)`` and limb planes ``(..., 3)`` of spheres (centres ``(..., 3)``, radii), SPEC II.4, II.5."""
    x0, y0, z0 = c[..., 0], c[..., 1], c[..., 2]
    r2 = np.asarray(r, dtype=float) ** 2
    lam = x0 * x0 + y0 * y0 + z0 * z0 - r2
    K = np.stack([y0 * y0 + z0 * z0 - r2, x0 * x0 + z0 * z0 - r2, -x0 * y0, -x0 * z0, -y0 * z0, x0 * x0 + y0 * y0 - r2],
                 axis=-1)
    return K, c / lam[..., None]


def conic_moments(K: Array) -> Array:
    """``(xg, yg, n20, n11, n02)`` ``(..., 5)`` of ellipses ``(..., 6)`` (SPEC II.3; no ellipse check)."""
    K0, K1, K2, K3, K4, K5 = np.moveaxis(K, -1, 0)
    det = K0 * K1 - K2 * K2
    xg = (K2 * K4 - K1 * K3) / det
    yg = (K2 * K3 - K0 * K4) / det
    kappa = K0 * xg * xg + 2.0 * K2 * xg * yg + K1 * yg * yg - K5
    s = kappa / (4.0 * det)
    return np.stack([xg, yg, s * K1, -s * K2, s * K0], axis=-1)


def ellipse_interaction(m: Array, plane: Array) -> Array:
    """``(..., 5, 6)`` interaction of ``(xg, yg, n20, n11, n02)`` ``(..., 5)`` for planes ``(..., 3)`` (SPEC II.5)."""
    xg, yg, n20, n11, n02 = np.moveaxis(m, -1, 0)
    A, B, C = np.moveaxis(plane, -1, 0)
    izg = A * xg + B * yg + C
    z = np.zeros_like(xg)
    rows = [
        [-izg, z, xg * izg + 4 * (A * n20 + B * n11), xg * yg + 4 * n11, -(1 + xg * xg + 4 * n20), yg],
        [z, -izg, yg * izg + 4 * (A * n11 + B * n02), 1 + yg * yg + 4 * n02, -xg * yg - 4 * n11, -xg],
        [-2 * (A * n20 + B * n11), z, 2 * ((izg + A * xg) * n20 + B * xg * n11), 2 * (yg * n20 + xg * n11),
         -4 * xg * n20, 2 * n11],
        [-(A * n11 + B * n02), -(A * n20 + B * n11),
         n11 * (3 * A * xg + 3 * B * yg + 2 * C) + A * yg * n20 + B * xg * n02,
         3 * yg * n11 + xg * n02, -3 * xg * n11 - yg * n20, n02 - n20],
        [z, -2 * (A * n11 + B * n02), 2 * ((izg + B * yg) * n02 + A * yg * n11), 4 * yg * n02,
         -2 * (yg * n11 + xg * n02), -2 * n11],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)
