"""A circle with one marked point: ``s = [xg, yg, n20, n11, n02, xm, ym]`` (seed 001 eq. (7), SPEC II.4)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from vs_gym.features.base import Array, FeatureSet
from vs_gym.features.ellipse import circle_conic, conic_moments, ellipse_interaction, ellipse_keypoints
from vs_gym.features.points import point_interaction


class CircleFeature(FeatureSet):
    """Ellipse moments of a circle's image plus the marked point on the circle."""

    names = ("xg", "yg", "n20", "n11", "n02", "xm", "ym")
    kinds = ("x", "y", "n20", "n11", "n02", "x", "y")

    def __init__(self, center: ArrayLike, normal: ArrayLike, radius: float, marker: ArrayLike) -> None:
        self.center = np.asarray(center, dtype=float)
        self.normal = np.asarray(normal, dtype=float)
        self.radius = float(radius)
        self.marker = np.asarray(marker, dtype=float)
        e1 = (self.marker - self.center) / self.radius
        e2 = np.cross(self.normal, e1)
        ang = np.linspace(0.0, 2.0 * np.pi, 8, endpoint=False)
        self._samples = np.vstack([self.center + self.radius * (np.outer(np.cos(ang), e1) + np.outer(np.sin(ang), e2))])

    def _camera_frame(self, cTo: ArrayLike) -> tuple[Array, Array, Array]:
        cTo = np.asarray(cTo, dtype=float)
        R, t = cTo[:3, :3], cTo[:3, 3]
        return R @ self.center + t, R @ self.normal, R @ self.marker + t

    def project(self, cTo: ArrayLike) -> Array:
        c, n, m = self._camera_frame(cTo)
        K, _ = circle_conic(c, n, self.radius)
        return np.concatenate([conic_moments(K), m[:2] / m[2]])

    def interaction(self, cTo: ArrayLike) -> Array:
        c, n, m = self._camera_frame(cTo)
        K, plane = circle_conic(c, n, self.radius)
        Le = ellipse_interaction(conic_moments(K), plane)
        Lp = point_interaction((m[:2] / m[2])[None], m[2:3])
        return np.vstack([Le, Lp])

    def keypoints(self, s: ArrayLike) -> Array:
        s = np.asarray(s, dtype=float)
        return np.concatenate([ellipse_keypoints(s[..., :5]), s[..., None, 5:7]], axis=-2)

    def min_depth(self, cTo: ArrayLike) -> float:
        c, n, _ = self._camera_frame(cTo)
        return float(c[2] - self.radius * np.sqrt(max(0.0, 1.0 - n[2] * n[2])))

    def occlusion_samples(self, cTo: ArrayLike) -> Array:
        """The marker and eight contour points (the marker is the first contour point)."""
        return self._samples

    def facing(self, cTo: ArrayLike) -> bool:
        c, n, _ = self._camera_frame(cTo)
        return bool(c @ n > 0.0)
