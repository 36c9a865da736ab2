"""Balls: per ball ``[xg, yg, a]`` with ``a = (n20 + n02) / 2`` (seed 001 eq. (9), AMB-001-5)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vs_gym.camera import Camera
from vs_gym.features.ellipse import conic_moments, ellipse_interaction, sphere_conic
from vs_gym.features.points import transform_points
from vs_gym.features.spheres import SpheresFeature
from vs_gym.geometry import inv_pose
from vs_gym.imaging import blob_measurement
from vs_gym.targets.base import Array, Ball, Part, Target, color_list, distinct_rows, frozen_array


class SpheresTarget(Target):
    """k balls: ``centers`` (k x 3) and ``radii`` (k,), coloured ``colors.spheres``, each on a thin post down to
    the table."""

    body_shapes = ("spheres_on_posts",)

    kind = "spheres"

    def __init__(self, centers: ArrayLike, radii: ArrayLike, body: Mapping[str, Any] | None = None) -> None:
        super().__init__(body)
        cs = frozen_array(centers, name="centers")
        if cs.ndim != 2 or cs.shape[1] != 3 or cs.shape[0] < 1:
            raise ValueError(f"target centers must be k x 3 with k >= 1, got shape {cs.shape}")
        distinct_rows(cs, "centers")
        rs = frozen_array(radii, (cs.shape[0],), "radii")
        if np.any(rs <= 0):
            raise ValueError(f"target radii must be > 0, got {rs.tolist()}")
        self.centers, self.radii = cs, rs
        self.extent = float(np.max(np.linalg.norm(cs, axis=1) + rs))

    def make_features(self) -> SpheresFeature:
        return SpheresFeature(self.centers, self.radii)

    # ------------------------------------------------------------------ IBVS depth model
    def depth_model(self, cTo: ArrayLike) -> tuple[Array, Array]:
        """The limb planes ``(k, 3)`` ``c / (|c|^2 - r^2)`` and the moments ``(n20, n11, n02)`` ``(k, 3)``
        (SPEC II.4)."""
        planes, moms = [], []
        for c, r in zip(transform_points(cTo, self.centers), self.radii):
            K, plane = sphere_conic(c, r)
            m = conic_moments(K)
            planes.append(plane)
            moms.append(m[2:5])
        return np.array(planes), np.array(moms)

    def constant_depth_model(self, depth: float) -> tuple[Array, None]:
        return np.tile(np.array([0.0, 0.0, 1.0 / float(depth)]), (len(self.radii), 1)), None

    def interaction_from(self, s: ArrayLike, depth: Array, moments: Array | None = None) -> Array:
        """``(3k, 6)`` rows ``[L_xg; L_yg; (L_n20 + L_n02)/2]`` for limb planes ``(k, 3)`` (SPEC II.5, sphere rows);
        without ``moments`` ``n20 = n02 = a, n11 = 0`` (exact on the optical axis)."""
        blk = np.asarray(s, dtype=float).reshape(-1, 3)
        planes = np.broadcast_to(np.asarray(depth, dtype=float), (blk.shape[0], 3))
        rows = []
        for i, (xg, yg, a) in enumerate(blk):
            n = (a, 0.0, a) if moments is None else moments[i]
            L = ellipse_interaction((xg, yg, n[0], n[1], n[2]), planes[i])
            rows += [L[0], L[1], 0.5 * (L[2] + L[4])]
        return np.array(rows)

    # ------------------------------------------------------------------ measurement
    def feature_colors(self, colors: Mapping[str, Any]) -> dict[str, list[float]]:
        cols = color_list(colors, "spheres", len(self.centers), (1.0, 0.0, 0.0, 1.0))
        return {f"sphere{i}": c for i, c in enumerate(cols)}

    def blob_kind(self, name: str) -> tuple[str, int | None]:
        return "ellipse", None

    def assemble(self, blobs: list[blob_measurement.Blob], camera: Camera) -> Array:
        out = []
        for b in blobs:
            m = blob_measurement.normalized_moments(b, camera)
            out += [m[0], m[1], 0.5 * (m[2] + m[4])]
        return np.array(out)

    def feature_blocks(self) -> list[NDArray[np.int64]]:
        return [np.arange(i, i + 3) for i in range(0, 3 * len(self.radii), 3)]

    # ------------------------------------------------------------------ bodies
    def parts(self, colors: Mapping[str, Any]) -> list[Part]:
        return [Ball(name, self.centers[i], float(self.radii[i]), tuple(c))
                for i, (name, c) in enumerate(self.feature_colors(colors).items())]

    def post_segments(self, wTo: ArrayLike, table_height: float) -> list[tuple[Array, Array]]:
        """World ``(top, bottom)`` of the vertical post under each ball (top inside the ball, so they overlap)."""
        wTo = np.asarray(wTo, dtype=float)
        out = []
        for c, r in zip(self.centers, self.radii):
            cw = wTo[:3, :3] @ c + wTo[:3, 3]
            top = cw - np.array([0.0, 0.0, 0.5 * r])
            bottom = np.array([cw[0], cw[1], table_height])
            if top[2] > bottom[2]:
                out.append((top, bottom))
        return out

    def outline_samples(self, wTo: ArrayLike, table_height: float) -> Array:
        """The ends of the posts (the balls are ray-cast)."""
        oTw = inv_pose(wTo)
        ends = [q for seg in self.post_segments(wTo, table_height) for q in seg]
        return np.array([oTw[:3, :3] @ q + oTw[:3, 3] for q in ends]).reshape(-1, 3)
