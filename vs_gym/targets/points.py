"""Planar points on a face: ``s = [x1, y1, ..., xN, yN]`` (seed 000, SPEC I.1)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vs_gym.camera import Camera
from vs_gym.features.points import point_interaction, transform_points
from vs_gym.features.pointset import PointsFeature
from vs_gym.imaging import blob_measurement
from vs_gym.targets.base import (
    DEFAULT_BOX_SIZE,
    POINT_MARKER_RADIUS,
    Array,
    Disc,
    FaceBody,
    Part,
    Target,
    color_list,
    distinct_rows,
    frozen_array,
    positive_number,
)


class PointsTarget(Target):
    """N >= 3 distinct points ``p_i`` (N x 3) on the face plane ``z = 0``; the face normal ``+z`` points into the
    body. Body: a box of ``body.size`` (default 0.12 x 0.12 x 0.06) behind the face and a disc of radius
    ``body.marker_radius`` (default 8 mm) per point, coloured ``colors.points``."""

    body_shapes = ("box",)

    kind = "points"
    planar_face = True

    def __init__(self, points: ArrayLike, body: Mapping[str, Any] | None = None) -> None:
        super().__init__(body)
        pts = frozen_array(points, name="points")
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 3:
            raise ValueError(f"target points must be an N x 3 list with N >= 3, got shape {pts.shape}")
        distinct_rows(pts, "points")
        self.points = pts
        self.extent = float(np.max(np.linalg.norm(pts, axis=1)))
        self.marker_radius = positive_number(self.body.get("marker_radius", POINT_MARKER_RADIUS), "body.marker_radius")
        self.body_size = frozen_array(self.body.get("size", DEFAULT_BOX_SIZE), (3,), "body.size")
        if np.any(self.body_size <= 0):
            raise ValueError(f"target body.size must be > 0, got {self.body_size.tolist()}")

    @property
    def coplanar(self) -> bool:
        """All points on ``z = 0`` (what NF's chart needs)."""
        return bool(np.allclose(self.points[:, 2], 0.0))

    def make_features(self) -> PointsFeature:
        return PointsFeature(self.points)

    # ------------------------------------------------------------------ IBVS depth model
    def depth_model(self, cTo: ArrayLike) -> tuple[Array, None]:
        """Per-point depths ``Z_i`` at ``cTo``."""
        return transform_points(cTo, self.points)[:, 2], None

    def constant_depth_model(self, depth: float) -> tuple[Array, None]:
        return np.full(len(self.points), float(depth)), None

    def interaction_from(self, s: ArrayLike, depth: Array, moments: Array | None = None) -> Array:
        """``(2N, 6)`` interaction of ``[x1, y1, ...]`` with depths ``Z`` (scalar or ``(N,)``) (SPEC II.5)."""
        return point_interaction(np.asarray(s, dtype=float).reshape(-1, 2), depth)

    # ------------------------------------------------------------------ measurement
    def feature_colors(self, colors: Mapping[str, Any]) -> dict[str, list[float]]:
        cols = color_list(colors, "points", len(self.points), (1.0, 0.0, 0.0, 1.0))
        return {f"point{i}": c for i, c in enumerate(cols)}

    def blob_kind(self, name: str) -> tuple[str, int | None]:
        return "point", None

    def assemble(self, blobs: list[blob_measurement.Blob], camera: Camera) -> Array:
        return np.concatenate([blob_measurement.normalized_point(b, camera) for b in blobs])

    def feature_blocks(self) -> list[NDArray[np.int64]]:
        return [np.arange(i, i + 2) for i in range(0, 2 * len(self.points), 2)]

    # ------------------------------------------------------------------ bodies
    def parts(self, colors: Mapping[str, Any]) -> list[Part]:
        out: list[Part] = [FaceBody("body", self.body_size, self.body_rgba)]
        out_o = np.array([0.0, 0.0, -1.0])
        for name, c in self.feature_colors(colors).items():
            i = int(name[5:])
            out.append(Disc(name, self.points[i], out_o, self.marker_radius, tuple(c)))
        return out

    def outline_samples(self, wTo: ArrayLike, table_height: float) -> Array:
        ang = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
        ring = np.column_stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)])
        r = 1.15 * self.marker_radius
        return (self.points[:, None, :] + r * ring[None]).reshape(-1, 3)
