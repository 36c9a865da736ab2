"""Rendered image -> measured features (OpenCV): coloured blobs, their centroids and moments.

Correspondence is by colour: each feature block of the target has its own saturated colour (``scenario.colors``).
A blob is the set of pixels whose HSV hue lies within :data:`HUE_TOL` of the feature's hue, with saturation at
least :data:`MIN_SAT` and value at least :data:`MIN_VAL` (hue does not change with the renderer's shading, and the
table, the target body and the arm are unsaturated).

Moments (Chaumette 2004; :mod:`vs_gym.features.ellipse`): with the raw moments of the blob's pixel centres,
``xg = m10 / m00``, ``n_ij = mu_ij / m00``; the pixel-centre sums are a point sampling of the region, so the
continuous moments are ``n20 + 1/12`` and ``n02 + 1/12`` (Sheppard's correction for unit pixels). Pixel moments are
converted to normalised units with the measuring camera's intrinsics: ``x = (u - cx) / fx``,
``n20 = n20_px / fx^2``, ``n11 = n11_px / (fx fy)``, ``n02 = n02_px / fy^2``.

A blob that touches the image border is cut (lost, reason ``"fov"``); a blob that is missing is lost
(``"occlusion"``, or ``"fov"`` when the caller knows it is outside the image).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vs_gym.camera import Camera

Array = NDArray[np.float64]


def _cv2() -> Any:
    """OpenCV, imported on first use: ``import cv2`` adds about 34 MB of resident memory and 50 ms to
    ``import vs_gym``, which envs with analytic features never need (docs/benchmarks.md, "Compilation", memory)."""
    import cv2

    return cv2

#: half width of the hue band (OpenCV hue units, 0..180 = 0..360 degrees)
HUE_TOL = 12
#: minimum saturation and value (0..255) of a feature pixel
MIN_SAT = 150
MIN_VAL = 50
#: Sheppard's correction (px^2) of second moments measured on pixel centres
SHEPPARD = 1.0 / 12.0


@dataclass(frozen=True)
class Blob:
    """One segmented region, in pixels of the measuring camera: area ``m00`` (px), centroid ``(u, v)``, centred
    normalised moments ``(n20, n11, n02)`` (px^2, Sheppard-corrected), and whether it touches the image border."""

    m00: float
    u: float
    v: float
    n20: float
    n11: float
    n02: float
    on_border: bool


def hue_of(rgb: ArrayLike) -> int:
    """OpenCV hue (0..179) of an RGB colour with components in [0, 1]; ``ValueError`` if it is not saturated."""
    cv2 = _cv2()
    c = np.clip(np.asarray(rgb, dtype=float)[:3], 0.0, 1.0)
    px = np.round(c * 255.0).astype(np.uint8).reshape(1, 1, 3)
    h, s, v = cv2.cvtColor(px, cv2.COLOR_RGB2HSV)[0, 0]
    if s < MIN_SAT + 20 or v < MIN_VAL + 20:
        raise ValueError(f"feature colour {c.tolist()} is not saturated enough to be segmented by hue")
    return int(h)


def to_hsv(rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """HSV image (OpenCV ranges) of an RGB image."""
    cv2 = _cv2()
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)


def colour_mask(hsv: NDArray[np.uint8], hue: int) -> NDArray[np.uint8]:
    """255 where a pixel has the feature hue (band wraps around red), 0 elsewhere."""
    cv2 = _cv2()
    lo, hi = hue - HUE_TOL, hue + HUE_TOL
    mask = cv2.inRange(hsv, (max(lo, 0), MIN_SAT, MIN_VAL), (min(hi, 179), 255, 255))
    if lo < 0:
        mask |= cv2.inRange(hsv, (180 + lo, MIN_SAT, MIN_VAL), (179, 255, 255))
    if hi > 179:
        mask |= cv2.inRange(hsv, (0, MIN_SAT, MIN_VAL), (hi - 180, 255, 255))
    return mask


def blob_of(mask: NDArray[np.uint8]) -> Blob | None:
    """Moments of all non-zero pixels of ``mask`` (None if there are none)."""
    cv2 = _cv2()
    x, y, w, h = cv2.boundingRect(mask)
    if w == 0 or h == 0:
        return None
    H, W = mask.shape
    m = cv2.moments(mask[y:y + h, x:x + w], binaryImage=True)
    a = m["m00"]
    if a <= 0:
        return None
    return Blob(
        m00=float(a),
        u=x + m["m10"] / a,
        v=y + m["m01"] / a,
        n20=m["mu20"] / a + SHEPPARD,
        n11=m["mu11"] / a,
        n02=m["mu02"] / a + SHEPPARD,
        on_border=bool(x == 0 or y == 0 or x + w == W or y + h == H),
    )


def fill_dent(mask: NDArray[np.uint8], other: NDArray[np.uint8]) -> NDArray[np.uint8]:
    """``mask`` plus the pixels of ``other`` inside the convex hull of ``mask``: a marker dot drawn over the rim of
    the circle takes a bite out of the circle's blob; the bite is convex-hull-filled from the dot's own pixels."""
    cv2 = _cv2()
    pts = cv2.findNonZero(mask)
    if pts is None or len(pts) < 3:
        return mask
    hull = cv2.convexHull(pts)
    x, y, w, h = cv2.boundingRect(hull)
    inside = np.zeros((h, w), dtype=np.uint8)
    cv2.fillConvexPoly(inside, hull - np.array([x, y], dtype=hull.dtype), 255)
    out = mask.copy()
    roi = out[y:y + h, x:x + w]
    roi |= other[y:y + h, x:x + w] & inside
    return out


def normalized_point(blob: Blob, camera: Camera) -> Array:
    """Normalised image coordinates of the blob's centroid."""
    return camera.to_normalized((blob.u, blob.v))


def normalized_moments(blob: Blob, camera: Camera) -> Array:
    """``[xg, yg, n20, n11, n02]`` in normalised units (module docstring): the centroid through
    :meth:`Camera.to_normalized`, the moments divided by ``fx^2``, ``fx fy``, ``fy^2``."""
    fx, fy = camera.fx, camera.fy
    return np.concatenate([normalized_point(blob, camera), [blob.n20 / (fx * fx), blob.n11 / (fx * fy),
                                                            blob.n02 / (fy * fy)]])


@dataclass(frozen=True)
class BlobSpec:
    """A feature block to measure: its colour's hue, ``kind`` ``"point"`` (centroid) or ``"ellipse"`` (moments),
    and optionally the index of another block whose dot may overlap this blob's rim (:func:`fill_dent`)."""

    name: str
    hue: int
    kind: str
    dent_from: int | None = None


def measure_blobs(rgb: NDArray[np.uint8], specs: tuple[BlobSpec, ...]) -> list[Blob | None]:
    """Blob of every spec in the image (None where no pixel has its colour)."""
    hsv = to_hsv(rgb)
    masks = [colour_mask(hsv, s.hue) for s in specs]
    out: list[Blob | None] = []
    for s, m in zip(specs, masks):
        if s.dent_from is not None:
            m = fill_dent(m, masks[s.dent_from])
        out.append(blob_of(m))
    return out
