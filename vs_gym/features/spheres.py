"""Spheres: per sphere ``[xg, yg, a]`` with ``a = (n20 + n02) / 2`` (seed 001 eq. (9), AMB-001-5)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from vs_gym.features.base import Array, FeatureSet
from vs_gym.features.ellipse import conic_moments, ellipse_interaction, ellipse_keypoints, sphere_conic
from vs_gym.features.points import transform_points


class SpheresFeature(FeatureSet):
    """k spheres; occlusion when two image discs overlap (sphere behind sphere, exact cone test)."""

    def __init__(self, centers: ArrayLike, radii: ArrayLike) -> None:
        self.centers = np.array(centers, dtype=float)
        self.radii = np.array(radii, dtype=float)
        k = self.centers.shape[0]
        self.names = tuple(f"{c}{i + 1}" for i in range(k) for c in ("xg", "yg", "a"))
        self.kinds = ("x", "y", "a") * k

    def moments(self, cTo: ArrayLike) -> Array:
        """Full ellipse moments ``(k, 5)`` of every sphere's image."""
        cc = transform_points(cTo, self.centers)
        return np.array([conic_moments(sphere_conic(c, r)[0]) for c, r in zip(cc, self.radii)])

    def project(self, cTo: ArrayLike) -> Array:
        m = self.moments(cTo)
        return np.column_stack([m[:, 0], m[:, 1], 0.5 * (m[:, 2] + m[:, 4])]).reshape(-1)

    def interaction(self, cTo: ArrayLike) -> Array:
        cc = transform_points(cTo, self.centers)
        rows = []
        for c, r in zip(cc, self.radii):
            K, plane = sphere_conic(c, r)
            L = ellipse_interaction(conic_moments(K), plane)
            rows += [L[0], L[1], 0.5 * (L[2] + L[4])]
        return np.array(rows)

    def keypoints(self, s: ArrayLike) -> Array:
        """Centre and the four extreme points of each image disc, using ``n20 = n02 = a``, ``n11 = 0``.

        Exact for spheres on the optical axis, and a close proxy elsewhere (the image of a sphere is an
        ellipse whose elongation is second order in the off-axis angle).
        """
        s = np.asarray(s, dtype=float)
        blk = s.reshape(*s.shape[:-1], -1, 3)
        m = np.stack([blk[..., 0], blk[..., 1], blk[..., 2], np.zeros_like(blk[..., 2]), blk[..., 2]], axis=-1)
        kp = ellipse_keypoints(m)
        return kp.reshape(*s.shape[:-1], -1, 2)

    def min_depth(self, cTo: ArrayLike) -> float:
        cc = transform_points(cTo, self.centers)
        return float(np.min(cc[:, 2] - self.radii))

    def occlusion_samples(self, cTo: ArrayLike) -> Array:
        """For each ball, its surface point nearest to the camera."""
        cTo = np.asarray(cTo, dtype=float)
        eye = -cTo[:3, :3].T @ cTo[:3, 3]
        d = eye - self.centers
        return self.centers + self.radii[:, None] * d / np.linalg.norm(d, axis=1, keepdims=True)

    def mutual_occlusion(self, cTo: ArrayLike) -> bool:
        cc = transform_points(cTo, self.centers)
        d = np.linalg.norm(cc, axis=1)
        half = np.arcsin(np.clip(self.radii / d, 0.0, 1.0))
        u = cc / d[:, None]
        k = len(self.radii)
        for i in range(k):
            for j in range(i + 1, k):
                ang = np.arccos(np.clip(u[i] @ u[j], -1.0, 1.0))
                if ang < half[i] + half[j]:
                    return True
        return False
