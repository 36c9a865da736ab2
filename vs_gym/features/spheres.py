"""Spheres: per sphere ``[xg, yg, a]`` with ``a = (n20 + n02) / 2`` (seed 001 eq. (9), AMB-001-5)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

import vs_gym.features.batch as batch
from vs_gym.core import spheres as kernels
from vs_gym.features.base import Array, FeatureSet
from vs_gym.features.ellipse import KEYPOINT_SIGNS, conic_moments, ellipse_interaction, sphere_conic
from vs_gym.features.points import transform_points


class SpheresFeature(FeatureSet):
    """k spheres; occlusion when two image discs overlap (sphere behind sphere, exact cone test)."""

    def __init__(self, centers: ArrayLike, radii: ArrayLike) -> None:
        self.centers = np.array(centers, dtype=float)
        self.radii = np.array(radii, dtype=float)
        k = self.centers.shape[0]
        self._core_B = np.ascontiguousarray(np.column_stack([self.centers, self.radii]))
        self._pairs = [(i, j) for i in range(k) for j in range(i + 1, k)]
        self._radii_list = self.radii.tolist()
        self._r2_list = (self.radii**2).tolist()
        self._centers_list = self.centers.tolist()
        self.names = tuple(f"{c}{i + 1}" for i in range(k) for c in ("xg", "yg", "a"))
        self.kinds = ("x", "y", "a") * k

    def moments(self, cTo: ArrayLike) -> Array:
        """Full ellipse moments ``(k, 5)`` of every sphere's image."""
        cc = transform_points(cTo, self.centers)
        return np.array([conic_moments(sphere_conic(c, r)[0]) for c, r in zip(cc, self.radii)])

    def _centers_cam(self, cTo: ArrayLike) -> list[list[float]]:
        """Camera-frame centres as Python floats (three balls: scalar arithmetic beats array calls)."""
        (r00, r01, r02, tx), (r10, r11, r12, ty), (r20, r21, r22, tz) = np.asarray(cTo, dtype=float)[:3].tolist()
        return [
            [r00 * x + r01 * y + r02 * z + tx, r10 * x + r11 * y + r12 * z + ty, r20 * x + r21 * y + r22 * z + tz]
            for x, y, z in self._centers_list
        ]

    def _closed_form(self, cc: list[list[float]]) -> Array:
        """``[xg, yg, a]`` per sphere from the closed forms of SPEC II.4 (``mu = 4 n``)."""
        out_list = []
        for (x0, y0, z0), r2 in zip(cc, self._r2_list):
            den = z0 * z0 - r2
            a = r2 * (x0 * x0 + y0 * y0 + 2.0 * (z0 * z0 - r2)) / (8.0 * den * den)
            out_list += [x0 * z0 / den, y0 * z0 / den, a]
        return np.array(out_list)

    def _closed_form_b(self, cc: Array) -> Array:
        """Batched :meth:`_closed_form`: camera-frame centres ``(..., k, 3)`` -> ``(..., 3k)``."""
        x0, y0, z0 = cc[..., 0], cc[..., 1], cc[..., 2]
        r2 = self.radii**2
        den = z0 * z0 - r2
        a = r2 * (x0 * x0 + y0 * y0 + 2.0 * (z0 * z0 - r2)) / (8.0 * den * den)
        return np.stack([x0 * z0 / den, y0 * z0 / den, a], axis=-1).reshape(cc.shape[:-2] + (-1,))

    def project(self, cTo: ArrayLike) -> Array:
        cTo = np.asarray(cTo, dtype=float)
        if batch.is_batch(cTo):
            return self.project_depth_batch(cTo)[0]
        return self._closed_form(self._centers_cam(cTo))

    def project_depth_batch(self, cTo: Array) -> tuple[Array, Array]:
        cc = batch.transform(cTo, self.centers)
        return self._closed_form_b(cc), batch.amin(cc[..., 2] - self.radii)

    def interaction(self, cTo: ArrayLike) -> Array:
        cTo = np.asarray(cTo, dtype=float)
        if batch.is_batch(cTo):
            K, plane = batch.sphere_conic(batch.transform(cTo, self.centers), self.radii)
            L = batch.ellipse_interaction(batch.conic_moments(K), plane)  # (..., k, 5, 6)
            rows = np.stack([L[..., 0, :], L[..., 1, :], 0.5 * (L[..., 2, :] + L[..., 4, :])], axis=-2)
            return rows.reshape(cTo.shape[:-2] + (-1, 6))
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
        if s.ndim == 1:  # one observation (the step loop): scalar arithmetic is faster than array calls
            v, out_list = s.tolist(), []
            for i in range(0, len(v), 3):
                x, y, a = v[i], v[i + 1], v[i + 2]
                h = 2.0 * math.sqrt(a) if a > 0.0 else 0.0
                out_list += [x, y, x + h, y, x - h, y, x, y + h, x, y - h]
            return np.array(out_list).reshape(-1, 2)
        blk = s.reshape(*s.shape[:-1], -1, 3)
        h = 2.0 * np.sqrt(np.maximum(blk[..., 2:3], 0.0))  # image radius, as (..., k, 1)
        out = blk[..., None, :2] + KEYPOINT_SIGNS * h[..., None]
        return out.reshape(*s.shape[:-1], -1, 2)

    def min_depth(self, cTo: ArrayLike) -> float | Array:
        cTo = np.asarray(cTo, dtype=float)
        if batch.is_batch(cTo):
            return self.project_depth_batch(cTo)[1]
        cc = transform_points(cTo, self.centers)
        return float(np.min(cc[:, 2] - self.radii))

    def occlusion_samples(self, cTo: ArrayLike) -> Array:
        """For each ball, its surface point nearest to the camera: ``(k, 3)``, or ``(..., k, 3)`` for poses
        ``(..., 4, 4)``."""
        cTo = np.asarray(cTo, dtype=float)
        if batch.is_batch(cTo):
            eye_b = -np.einsum("...ji,...j->...i", cTo[..., :3, :3], cTo[..., :3, 3])[..., None, :]
            d_b = eye_b - self.centers
            return self.centers + self.radii[:, None] * d_b / np.sqrt(np.sum(d_b * d_b, axis=-1, keepdims=True))
        eye = -cTo[:3, :3].T @ cTo[:3, 3]
        d = eye - self.centers
        return self.centers + self.radii[:, None] * d / np.linalg.norm(d, axis=1, keepdims=True)

    def mutual_occlusion(self, cTo: ArrayLike) -> bool:
        """Two image discs overlap iff the angle between the centres' rays is below the sum of the angular radii
        ``h = asin(r / d)``: ``cos(angle) > cos(h_i + h_j) = sqrt(1 - s_i^2) sqrt(1 - s_j^2) - s_i s_j``,
        ``s = r / d``."""
        cTo = np.asarray(cTo, dtype=float)
        if batch.is_batch(cTo):
            return self._mutual_occlusion_b(cTo)
        cc = self._centers_cam(cTo)
        dist, sn, cs = [], [], []
        for (x, y, z), r in zip(cc, self._radii_list):
            d = math.sqrt(x * x + y * y + z * z)
            si = min(r / d, 1.0)
            dist.append(d)
            sn.append(si)
            cs.append(math.sqrt(1.0 - si * si))
        for i, j in self._pairs:
            a, b = cc[i], cc[j]
            cos_ang = (a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) / (dist[i] * dist[j])
            # h_i + h_j >= pi (the camera inside a ball) also counts as overlap: cos(h_i + h_j) <= -1 then
            if cs[i] * cs[j] - sn[i] * sn[j] < cos_ang or (cs[i] == 0.0 and cs[j] == 0.0):
                return True
        return False

    def _mutual_occlusion_b(self, cTo: Array) -> NDArray[np.bool_]:
        """Batched :meth:`mutual_occlusion` (same cone test) over poses ``(..., 4, 4)``."""
        out = np.zeros(cTo.shape[:-2], dtype=bool)
        if not self._pairs:
            return out
        cc = batch.transform(cTo, self.centers)
        d = np.sqrt(np.einsum("...i,...i->...", cc, cc))
        sn = np.minimum(self.radii / d, 1.0)
        cs = np.sqrt(1.0 - sn * sn)
        i, j = np.array(self._pairs).T
        cos_ang = np.einsum("...i,...i->...", cc[..., i, :], cc[..., j, :]) / (d[..., i] * d[..., j])
        hit = cs[..., i] * cs[..., j] - sn[..., i] * sn[..., j] < cos_ang
        hit |= (cs[..., i] == 0.0) & (cs[..., j] == 0.0)
        return hit.any(axis=-1)


    # --------------------------------------------------------------- the task core's kernels (vs_gym.core.spheres)
    def core_view(self, cTo: Array, s_prev: Array, delta: Array, noisy: bool, quantize: bool, cfg: Array,
                  boxes: Array, balls: Array, collide: bool, initial: Any, ext_code: Any, *out: Any) -> None:
        kernels.view(cTo, s_prev, delta, noisy, quantize, self._core_B, cfg, boxes, balls, collide, initial, ext_code,
                     *out)

    def core_accept(self, cTo: Array, cfg: Array, boxes: Array, balls: Array, collide: bool, cone: Array,
                    ok: Any) -> None:
        kernels.accept(cTo, self._core_B, cfg, boxes, balls, collide, cone, ok)

    def core_sample(self, bitgens: Any, rows: Any, layout: Any, mode: int, prm: Array, goal: Array, max_tries: int,
                    cfg: Array, boxes: Array, balls: Array, collide: bool, cone: Array, out: Array,
                    found: Any) -> None:
        kernels.sample(bitgens, rows, layout, mode, prm, goal, max_tries, self._core_B, cfg, boxes, balls,
                       collide, cone, out, found)

    def core_keypoints(self, s: Array, kp: Array) -> None:
        kernels.keypoints(s, kp)
