"""A circle with one marked point: ``s = [xg, yg, n20, n11, n02, xm, ym]`` (seed 001 eq. (7), SPEC II.4)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vs_gym.camera import Camera
from vs_gym.features.circle import CircleFeature
from vs_gym.features.ellipse import circle_conic, ellipse_interaction
from vs_gym.features.points import point_interaction
from vs_gym.imaging import blob_measurement
from vs_gym.targets.base import (
    CIRCLE_MARKER_RADIUS,
    DEFAULT_PLATE_SIZE,
    Array,
    Disc,
    FaceBody,
    Part,
    Target,
    frozen_array,
    positive_number,
    rgba,
)


class CircleTarget(Target):
    """``center``, unit ``normal`` (into the body), ``radius`` and a ``marker`` point on the circle. Body: a plate of
    ``body.size`` (default 0.16 x 0.16 x 0.01), the disc (``colors.circle``) and a marker dot of radius
    ``body.marker_radius`` (default 4 mm, ``colors.marker``)."""

    body_shapes = ("plate", "box")

    kind = "circle"
    planar_face = True

    def __init__(self, center: ArrayLike, normal: ArrayLike, radius: float, marker: ArrayLike,
                 body: Mapping[str, Any] | None = None) -> None:
        super().__init__(body)
        c = frozen_array(center, (3,), "center")
        n = np.array(normal, dtype=float)
        if n.shape != (3,) or not np.isfinite(n).all() or np.linalg.norm(n) < 1e-9:
            raise ValueError(f"target normal must be a non-zero 3-vector, got {normal!r}")
        n = frozen_array(n / np.linalg.norm(n), (3,), "normal")
        r = positive_number(radius, "radius")
        m = frozen_array(marker, (3,), "marker")
        if abs(np.linalg.norm(m - c) - r) > 1e-6 * max(r, 1.0) or abs((m - c) @ n) > 1e-6 * max(r, 1.0):
            raise ValueError(f"target marker {m.tolist()} must lie on the circle (centre {c.tolist()}, radius {r})")
        self.center, self.normal, self.radius, self.marker = c, n, r, m
        self.extent = float(np.linalg.norm(c) + r)
        self.marker_radius = positive_number(self.body.get("marker_radius", CIRCLE_MARKER_RADIUS), "body.marker_radius")
        self.body_size = frozen_array(self.body.get("size", DEFAULT_PLATE_SIZE), (3,), "body.size")
        if np.any(self.body_size <= 0):
            raise ValueError(f"target body.size must be > 0, got {self.body_size.tolist()}")

    def make_features(self) -> CircleFeature:
        return CircleFeature(self.center, self.normal, self.radius, self.marker)

    # ------------------------------------------------------------------ IBVS depth model
    def depth_model(self, cTo: ArrayLike) -> tuple[Array, None]:
        """The circle plane ``(A, B, C)``, ``1/Z = A x + B y + C`` (seed 001 eqs. (3)-(4))."""
        cTo = np.asarray(cTo, dtype=float)
        R, t = cTo[:3, :3], cTo[:3, 3]
        return circle_conic(R @ self.center + t, R @ self.normal, self.radius)[1], None

    def constant_depth_model(self, depth: float) -> tuple[Array, None]:
        return np.array([0.0, 0.0, 1.0 / float(depth)]), None

    def interaction_from(self, s: ArrayLike, depth: Array, moments: Array | None = None) -> Array:
        """``(7, 6)``: :func:`ellipse_interaction` of the moments with the plane, and the marked point's row at the
        plane's depth ``1/Z = A xm + B ym + C``."""
        s = np.asarray(s, dtype=float)
        A, B, C = depth
        inv_zm = A * s[5] + B * s[6] + C
        Lp = point_interaction(s[None, 5:7], 1.0 / inv_zm)
        return np.vstack([ellipse_interaction(s[:5], depth), Lp])

    # ------------------------------------------------------------------ measurement
    def feature_colors(self, colors: Mapping[str, Any]) -> dict[str, list[float]]:
        return {"circle": rgba(colors.get("circle"), (1, 0, 0, 1)), "marker": rgba(colors.get("marker"), (0, 0, 1, 1))}

    def blob_kind(self, name: str) -> tuple[str, int | None]:
        return ("ellipse", 1) if name == "circle" else ("point", None)

    def assemble(self, blobs: list[blob_measurement.Blob], camera: Camera) -> Array:
        bm = blob_measurement
        return np.concatenate([bm.normalized_moments(blobs[0], camera), bm.normalized_point(blobs[1], camera)])

    def feature_blocks(self) -> list[NDArray[np.int64]]:
        return [np.arange(0, 5), np.arange(5, 7)]

    # ------------------------------------------------------------------ bodies
    def parts(self, colors: Mapping[str, Any]) -> list[Part]:
        cols = self.feature_colors(colors)
        n_out = -self.normal
        return [
            FaceBody("body", self.body_size, self.body_rgba),
            Disc("circle", self.center, n_out, self.radius, tuple(cols["circle"]), layer=0, raycast=True),
            Disc("marker", self.marker, n_out, self.marker_radius, tuple(cols["marker"]), layer=1),
        ]

    def outline_samples(self, wTo: ArrayLike, table_height: float) -> Array:
        ang = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
        ring = np.column_stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)])
        e1 = (self.marker - self.center) / self.radius
        e2 = np.cross(self.normal, e1)
        basis = np.column_stack([e1, e2, self.normal])
        return self.marker + 1.15 * self.marker_radius * ring @ basis.T
