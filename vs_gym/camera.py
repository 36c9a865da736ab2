"""Pinhole camera model; the one place that converts to PyBullet's OpenGL matrices (see conventions)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vs_gym.geometry import inv_pose

Array = NDArray[np.float64]

# OpenCV camera (x right, y down, z forward) -> OpenGL camera (x right, y up, z backward).
_CV_TO_GL = np.diag([1.0, -1.0, -1.0, 1.0])
#: largest image side (px) of any camera (a 4096x4096 RGB frame is 48 MiB)
MAX_IMAGE_SIDE = 4096
#: smallest image side (px): below it no feature can be measured (OpenCV's blob moments need a few pixels)
MIN_IMAGE_SIDE = 16


@dataclass(frozen=True)
class Camera:
    """Intrinsics ``fx, fy, cx, cy`` (pixels), image size ``width x height`` and clipping planes (metres)."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int
    near: float = 0.01
    far: float = 10.0

    def __post_init__(self) -> None:
        for name in ("fx", "fy", "cx", "cy", "near", "far"):
            val = getattr(self, name)
            if not isinstance(val, (int, float)) or not math.isfinite(val):
                raise ValueError(f"camera {name} must be a finite number, got {val!r}")
        if self.fx <= 0 or self.fy <= 0:
            raise ValueError(f"camera focal lengths must be > 0, got fx={self.fx}, fy={self.fy}")
        if int(self.width) != self.width or int(self.height) != self.height or self.width < 1 or self.height < 1:
            raise ValueError(f"camera image size must be positive integers, got {self.width}x{self.height}")
        if not MIN_IMAGE_SIDE <= min(self.width, self.height) <= max(self.width, self.height) <= MAX_IMAGE_SIDE:
            raise ValueError(f"camera image size {self.width}x{self.height}: each side must be between "
                             f"{MIN_IMAGE_SIDE} and {MAX_IMAGE_SIDE} pixels")
        if not (0.0 <= self.cx <= self.width and 0.0 <= self.cy <= self.height):
            raise ValueError(
                f"principal point (cx, cy)=({self.cx}, {self.cy}) must lie inside the "
                f"{self.width}x{self.height} image"
            )
        if not (0.0 < self.near < self.far):
            raise ValueError(f"clipping planes need 0 < near < far, got near={self.near}, far={self.far}")

    # ------------------------------------------------------------------ intrinsics
    @property
    def K(self) -> Array:
        """3x3 intrinsic matrix (seed 001 eq. (1))."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @cached_property
    def normalized_bounds(self) -> tuple[float, float, float, float]:
        """Image borders in normalised coordinates: ``(x_min, x_max, y_min, y_max)``."""
        return (
            (-0.5 - self.cx) / self.fx,
            (self.width - 0.5 - self.cx) / self.fx,
            (-0.5 - self.cy) / self.fy,
            (self.height - 0.5 - self.cy) / self.fy,
        )

    def scaled(self, width: int, height: int) -> Camera:
        """The same camera at another resolution (intrinsics scaled with the image)."""
        sx, sy = width / self.width, height / self.height
        return Camera(
            self.fx * sx,
            self.fy * sy,
            (self.cx + 0.5) * sx - 0.5,
            (self.cy + 0.5) * sy - 0.5,
            int(width),
            int(height),
            self.near,
            self.far,
        )

    # ------------------------------------------------------------------ projection
    def to_pixels(self, xy: ArrayLike) -> Array:
        """Normalised ``(..., 2)`` -> pixel coordinates ``(..., 2)``."""
        xy = np.asarray(xy, dtype=float)
        out = np.empty_like(xy)
        out[..., 0] = self.fx * xy[..., 0] + self.cx
        out[..., 1] = self.fy * xy[..., 1] + self.cy
        return out

    def to_normalized(self, uv: ArrayLike) -> Array:
        """Pixel ``(..., 2)`` -> normalised coordinates ``(..., 2)``."""
        uv = np.asarray(uv, dtype=float)
        out = np.empty_like(uv)
        out[..., 0] = (uv[..., 0] - self.cx) / self.fx
        out[..., 1] = (uv[..., 1] - self.cy) / self.fy
        return out

    def project(self, p_cam: ArrayLike) -> Array:
        """Pixel coordinates of camera-frame points ``(..., 3)`` (pinhole, z > 0 assumed)."""
        p = np.asarray(p_cam, dtype=float)
        return self.to_pixels(p[..., :2] / p[..., 2:3])

    def fov_margin_px(self, uv: ArrayLike) -> Array:
        """Signed distance (pixels) of each pixel point to the nearest image border (> 0 inside)."""
        uv = np.asarray(uv, dtype=float)
        u, v = uv[..., 0], uv[..., 1]
        return np.minimum(
            np.minimum(u + 0.5, self.width - 0.5 - u), np.minimum(v + 0.5, self.height - 0.5 - v)
        )

    def min_margin_px(self, xy: ArrayLike) -> Any:
        """``min(fov_margin_px(to_pixels(xy)))`` for normalised points ``(k, 2)``, from their bounding box in
        normalised coordinates (no per-point conversion: this runs at every step). Points ``(..., k, 2)`` give
        ``(...)`` margins (the same operations, elementwise)."""
        xmin, xmax, ymin, ymax = self.normalized_bounds
        xy = np.asarray(xy, dtype=float)
        if xy.ndim > 2:
            lo, hi = xy[..., 0, :].copy(), xy[..., 0, :].copy()  # pairwise: exact, faster than min(axis=-2)
            for k in range(1, xy.shape[-2]):
                np.minimum(lo, xy[..., k, :], out=lo)
                np.maximum(hi, xy[..., k, :], out=hi)
            return np.minimum(np.minimum(lo[..., 0] - xmin, xmax - hi[..., 0]) * self.fx,
                              np.minimum(lo[..., 1] - ymin, ymax - hi[..., 1]) * self.fy)
        (x0, y0), (x1, y1) = xy.min(axis=0).tolist(), xy.max(axis=0).tolist()
        return min(min(x0 - xmin, xmax - x1) * self.fx, min(y0 - ymin, ymax - y1) * self.fy)

    def in_image(self, uv: ArrayLike, margin_px: float = 0.0) -> Array:
        """True where a pixel point lies inside the image with at least ``margin_px`` to spare."""
        return self.fov_margin_px(uv) >= margin_px

    # ------------------------------------------------------------------ PyBullet (OpenGL) conversion
    def opengl_view_matrix(self, wTc: ArrayLike) -> list[float]:
        """PyBullet ``viewMatrix`` (16 floats, column-major) for the camera pose ``wTc`` (CV convention)."""
        view = _CV_TO_GL @ inv_pose(wTc)
        return view.flatten(order="F").tolist()

    def opengl_projection_matrix(self, window: tuple[int, int, int, int] | None = None) -> list[float]:
        """PyBullet ``projectionMatrix`` (16 floats, column-major) reproducing ``fx, fy, cx, cy``.

        PyBullet's TinyRenderer samples pixel ``(i, j)`` at window coordinates ``(i, H - 1 - j)``, i.e. at the pixel
        *corner* rather than at its centre as OpenGL does. With pixel centres at integer coordinates (conventions),
        the principal-point terms are therefore ``1 - 2 cx / W`` and ``2 (cy + 1) / H - 1`` (measured: the
        OpenGL-centre form renders every image shifted by (+0.5, -0.5) px; ``tests/test_render.py``).

        ``window = (u0, v0, w, h)`` renders only the pixels ``[u0, u0 + w) x [v0, v0 + h)`` of this camera's image,
        into a ``w x h`` image (the same pixel positions: the principal point moves to ``(cx - u0, cy - v0)``).
        """
        u0, v0, w, h = (0, 0, self.width, self.height) if window is None else window
        cx, cy = self.cx - u0, self.cy - v0
        W, H, n, f = float(w), float(h), self.near, self.far
        P = np.array(
            [
                [2.0 * self.fx / W, 0.0, 1.0 - 2.0 * cx / W, 0.0],
                [0.0, 2.0 * self.fy / H, 2.0 * (cy + 1.0) / H - 1.0, 0.0],
                [0.0, 0.0, -(f + n) / (f - n), -2.0 * f * n / (f - n)],
                [0.0, 0.0, -1.0, 0.0],
            ]
        )
        return P.flatten(order="F").tolist()
