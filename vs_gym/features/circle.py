"""A circle with one marked point: ``s = [xg, yg, n20, n11, n02, xm, ym]`` (seed 001 eq. (7), SPEC II.4)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

import vs_gym.features.batch as batch
from vs_gym.core import circle as kernels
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
        self._core_G = np.concatenate([self.center, self.normal, self.marker, [self.radius]])
        self._samples = np.vstack([self.center + self.radius * (np.outer(np.cos(ang), e1) + np.outer(np.sin(ang), e2))])

    def _camera_frame(self, cTo: ArrayLike) -> tuple[Array, Array, Array]:
        cTo = np.asarray(cTo, dtype=float)
        R, t = cTo[:3, :3], cTo[:3, 3]
        return R @ self.center + t, R @ self.normal, R @ self.marker + t

    def _camera_frame_b(self, cTo: Array) -> tuple[Array, Array, Array]:
        """Batched :meth:`_camera_frame`: ``(..., 3)`` each."""
        c = batch.transform(cTo, self.center[None])[..., 0, :]
        m = batch.transform(cTo, self.marker[None])[..., 0, :]
        return c, batch.rotate(cTo, self.normal), m

    def project(self, cTo: ArrayLike) -> Array:
        cTo = np.asarray(cTo, dtype=float)
        if batch.is_batch(cTo):
            return self.project_depth_batch(cTo)[0]
        return self.project_depth_batch(cTo[None])[0][0]  # one pose: the batched formulas (no scalar twin)

    def project_depth_batch(self, cTo: Array) -> tuple[Array, Array]:
        c, n, m = self._camera_frame_b(cTo)
        mom = batch.conic_moments(batch.circle_conic(c, n, self.radius)[0])
        depth = c[..., 2] - self.radius * np.sqrt(np.maximum(0.0, 1.0 - n[..., 2] * n[..., 2]))
        return np.concatenate([mom, m[..., :2] / m[..., 2:3]], axis=-1), depth

    def interaction(self, cTo: ArrayLike) -> Array:
        cTo = np.asarray(cTo, dtype=float)
        if batch.is_batch(cTo):
            c, n, m = self._camera_frame_b(cTo)
            K, plane = batch.circle_conic(c, n, self.radius)
            Le = batch.ellipse_interaction(batch.conic_moments(K), plane)
            Lp = batch.point_interaction((m[..., :2] / m[..., 2:3])[..., None, :], m[..., 2:3])
            return np.concatenate([Le, Lp], axis=-2)
        c, n, m = self._camera_frame(cTo)
        K, plane = circle_conic(c, n, self.radius)
        Le = ellipse_interaction(conic_moments(K), plane)
        Lp = point_interaction((m[:2] / m[2])[None], m[2:3])
        return np.vstack([Le, Lp])

    def keypoints(self, s: ArrayLike) -> Array:
        s = np.asarray(s, dtype=float)
        if s.ndim == 1:  # one observation: ellipse_keypoints' scalar path, no batched assembly
            return np.concatenate((ellipse_keypoints(s[:5]), s[None, 5:7]))
        out = np.empty(s.shape[:-1] + (6, 2))
        out[..., :5, :] = ellipse_keypoints(s[..., :5])
        out[..., 5, :] = s[..., 5:7]
        return out

    def min_depth(self, cTo: ArrayLike) -> float | Array:
        cTo = np.asarray(cTo, dtype=float)
        if batch.is_batch(cTo):
            return self.project_depth_batch(cTo)[1]
        c, n, _ = self._camera_frame(cTo)
        return float(c[2] - self.radius * np.sqrt(max(0.0, 1.0 - n[2] * n[2])))

    def occlusion_samples(self, cTo: ArrayLike) -> Array:
        """The marker and eight contour points (the marker is the first contour point)."""
        return self._samples

    def facing(self, cTo: ArrayLike) -> bool | NDArray[np.bool_]:
        """The circle's face is seen from its front: ``c . n > 0`` (camera frame); batched over ``cTo``."""
        cTo = np.asarray(cTo, dtype=float)
        if batch.is_batch(cTo):
            c, n, _ = self._camera_frame_b(cTo)
            return np.einsum("...i,...i->...", c, n) > 0.0
        c, n, _ = self._camera_frame(cTo)
        return bool(c @ n > 0.0)

    # --------------------------------------------------------------- the task core's kernels (vs_gym.core.circle)
    def core_view(self, cTo: Array, s_prev: Array, delta: Array, noisy: bool, quantize: bool, cfg: Array,
                  boxes: Array, balls: Array, collide: bool, initial: Any, ext_code: Any, *out: Any) -> None:
        kernels.view(cTo, s_prev, delta, noisy, quantize, self._core_G, cfg, boxes, balls, collide, initial, ext_code,
                     *out)

    def core_accept(self, cTo: Array, cfg: Array, boxes: Array, balls: Array, collide: bool, cone: Array,
                    ok: Any) -> None:
        kernels.accept(cTo, self._core_G, cfg, boxes, balls, collide, cone, ok)

    def core_sample(self, bitgens: Any, rows: Any, layout: Any, mode: int, prm: Array, goal: Array, max_tries: int,
                    cfg: Array, boxes: Array, balls: Array, collide: bool, cone: Array, out: Array,
                    found: Any) -> None:
        kernels.sample(bitgens, rows, layout, mode, prm, goal, max_tries, self._core_G, cfg, boxes, balls,
                       collide, cone, out, found)

    def core_keypoints(self, s: Array, kp: Array) -> None:
        kernels.keypoints(s, kp)
