"""Exact images of the render scene's quadric primitives (balls, flat discs) by casting one ray per pixel centre.

TinyRenderer's cost grows with the pixels a triangle covers (~0.2 us per covered pixel, against ~20 ns per pixel
for clearing its buffers), and a tessellated sphere renders ~7 % too small. Balls and the circle disc cover most of
the pixels of their targets, so the render scene (:mod:`vs_gym.imaging.render_scene`) does not rasterise them: it
casts the rays of the pixels in their image bounding boxes here, in numpy, and composites the hits with
TinyRenderer's depth buffer
(``z < z_rasterised``, camera-frame depths), so that meshes (arm stand-ins, obstacle boxes, posts, markers) still
hide them and are hidden by them exactly. The result is what a rasteriser with pixel-centre sampling would draw of
the exact surfaces (conventions: pixel ``(u, v)`` is the centre of column ``u``, row ``v``):

* a ball of centre ``c`` and radius ``r`` (camera frame): first root ``t`` of ``|t d - c|^2 = r^2`` along the ray
  ``d = (x, y, 1)`` through the pixel; its image is the sphere's conic (SPEC II.3);
* a disc (centre ``c``, unit normal ``n`` towards its visible side, radius ``r``): the ray meets the plane at
  ``t = (n . c) / (n . d)``, inside when ``|t d - c| <= r``; only its front side is drawn (``n . c < 0``);
* shading is TinyRenderer's (no specular): ``k = ambient + diffuse * max(0, n . l)`` of the colour, per pixel with
  the sphere's normal, once per disc.

Pure functions; the caller passes camera-frame geometry.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vs_gym.camera import Camera
from vs_gym.geometry import plane_basis

Array = NDArray[np.float64]
#: ``(u0, v0, u1, v1)``: the pixels ``u0 <= u < u1``, ``v0 <= v < v1``
Box = tuple[int, int, int, int]


def whole_image(camera: Camera) -> Box:
    return 0, 0, int(camera.width), int(camera.height)


def clip_box(camera: Camera, lo: ArrayLike, hi: ArrayLike, pad: float = 1.0) -> Box | None:
    """Integer pixel box holding the continuous range ``lo..hi`` (px) plus ``pad``, cut to the image; None if empty."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    u0, v0 = max(0, math.floor(lo[0] - pad)), max(0, math.floor(lo[1] - pad))
    u1 = min(int(camera.width), math.ceil(hi[0] + pad) + 1)
    v1 = min(int(camera.height), math.ceil(hi[1] + pad) + 1)
    return (u0, v0, u1, v1) if u1 > u0 and v1 > v0 else None


def _tangent_slopes(a: float, z: float, r: float) -> tuple[float, float]:
    """Slopes ``m`` (``a = m z``) of the two lines through the origin tangent to the circle ``(a, z), r``, ``z > r``:
    roots of ``m^2 (z^2 - r^2) - 2 m a z + a^2 - r^2 = 0``."""
    s = r * math.sqrt(max(a * a + z * z - r * r, 0.0))
    q = z * z - r * r
    return (a * z - s) / q, (a * z + s) / q


def sphere_box(camera: Camera, c: ArrayLike, r: float) -> Box | None:
    """Pixel box of the image of the ball ``(c, r)`` (camera frame): exact extremes of its conic (the planes through
    the pinhole tangent to the ball and parallel to an image axis), the whole image when the ball reaches the plane
    ``z = near``, None when it is behind the camera or out of the image."""
    c = np.asarray(c, dtype=float)
    if c[2] + r <= camera.near:
        return None
    if c[2] - r <= camera.near:
        return whole_image(camera)
    mx = _tangent_slopes(float(c[0]), float(c[2]), r)
    my = _tangent_slopes(float(c[1]), float(c[2]), r)
    lo = camera.to_pixels([mx[0], my[0]])
    hi = camera.to_pixels([mx[1], my[1]])
    return clip_box(camera, lo, hi)


def disc_box(camera: Camera, c: ArrayLike, n: ArrayLike, r: float, sides: int = 32) -> Box | None:
    """Pixel box of the image of the disc ``(c, n, r)`` (camera frame): the projected circumscribed ``sides``-gon
    (it contains the disc); the whole image when the disc reaches the plane ``z = near``; None when behind."""
    c = np.asarray(c, dtype=float)
    e1, e2, _ = plane_basis(n)
    ang = 2.0 * math.pi * np.arange(sides) / sides
    R = r / math.cos(math.pi / sides)
    ring = c + R * (np.outer(np.cos(ang), e1) + np.outer(np.sin(ang), e2))
    if np.all(ring[:, 2] <= camera.near):
        return None
    if np.any(ring[:, 2] <= camera.near):
        return whole_image(camera)
    uv = camera.project(ring)
    return clip_box(camera, uv.min(axis=0), uv.max(axis=0))


def pixel_rays(camera: Camera, box: Box) -> tuple[Array, Array]:
    """Normalised coordinates ``x (1, w)`` and ``y (h, 1)`` of the pixel centres of ``box`` (rays ``(x, y, 1)``)."""
    u0, v0, u1, v1 = box
    x = (np.arange(u0, u1, dtype=float) - camera.cx) / camera.fx
    y = (np.arange(v0, v1, dtype=float) - camera.cy) / camera.fy
    return x[None, :], y[:, None]


def sphere_hits(x: Array, y: Array, c: ArrayLike, r: float, near: float) -> tuple[Array, Array]:
    """Camera depth ``z`` of the first visible point of the ball ``(c, r)`` on each ray ``(x, y, 1)`` (``inf`` where
    the ray misses it; where the front point is closer than ``near``, the back one, as clipping draws it), and the
    sign of the outward normal seen (+1 front, -1 inside of the back). Broadcasts ``x (1, w)`` and ``y (h, 1)``."""
    c = np.asarray(c, dtype=float)
    b = x * c[0] + y * c[1] + c[2]
    dd = x * x + y * y + 1.0
    disc = b * b - dd * (float(c @ c) - r * r)
    hit = disc >= 0.0
    root = np.sqrt(np.where(hit, disc, 0.0))
    t1 = (b - root) / dd
    t2 = (b + root) / dd
    front = t1 >= near
    z = np.where(front, t1, t2)
    z = np.where(hit & (z >= near), z, np.inf)
    return z, np.where(front, 1.0, -1.0)


def sphere_normals(x: Array, y: Array, z: Array, c: ArrayLike, r: float) -> tuple[Array, Array, Array]:
    """Unit outward normal components of the ball ``(c, r)`` at the points ``z (x, y, 1)``."""
    c = np.asarray(c, dtype=float)
    return (x * z - c[0]) / r, (y * z - c[1]) / r, (z - c[2]) / r


def disc_hits(x: Array, y: Array, c: ArrayLike, n: ArrayLike, r: float, near: float) -> Array:
    """Camera depth ``z`` where each ray ``(x, y, 1)`` meets the disc ``(c, n, r)`` (``inf`` where it misses it, the
    point is closer than ``near``, or the disc shows its back: ``n . c >= 0``)."""
    c, n = np.asarray(c, dtype=float), np.asarray(n, dtype=float)
    nc = float(n @ c)
    if nc >= 0.0:
        return np.broadcast_to(np.inf, np.broadcast_shapes(x.shape, y.shape))
    nd = x * n[0] + y * n[1] + n[2]
    front = nd < 0.0
    t = nc / np.where(front, nd, -1.0)  # rays parallel to or away from the plane: masked out below
    with np.errstate(over="ignore", invalid="ignore"):  # nearly parallel rays: huge t, outside the rim anyway
        dx, dy, dz = x * t - c[0], y * t - c[1], t - c[2]
        inside = front & (dx * dx + dy * dy + dz * dz <= r * r) & (t >= near)
    return np.where(inside, t, np.inf)


def eye_depth(depth_buffer: ArrayLike, near: float, far: float) -> NDArray[np.float32]:
    """Camera depth (m) of PyBullet's depth buffer values (OpenGL window depth in ``[0, 1]``; 1 = nothing, mapped
    to ``inf``)."""
    d = np.asarray(depth_buffer, dtype=np.float32)
    with np.errstate(divide="ignore"):
        z = np.float32(far * near) / (np.float32(far) - np.float32(far - near) * d)
    return np.where(d < 1.0, z, np.float32(np.inf)).astype(np.float32)


def shade(rgb: ArrayLike, k: Array) -> NDArray[np.uint8]:
    """``rgb`` (0..1) lit by the factors ``k`` (any shape): uint8 ``k.shape + (3,)`` (TinyRenderer's rounding)."""
    col = np.asarray(rgb[:3], dtype=np.float32) * np.float32(255.0)
    return np.clip(np.asarray(k, dtype=np.float32)[..., None] * col, 0, 255).astype(np.uint8)
