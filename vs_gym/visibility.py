"""What is seen: features inside the image, facing, mutual occlusion, occlusion by obstacles (ray tests)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from vs_gym.camera import Camera
from vs_gym.features.base import FeatureSet
from vs_gym.scenarios import Obstacle

Array = NDArray[np.float64]


def segment_hits_box(p0: Array, p1: Array, center: Array, half: Array) -> bool:
    """True if the open segment ``p0 -> p1`` meets the axis-aligned box ``center +- half`` (slab test)."""
    d = p1 - p0
    lo, hi = center - half - p0, center + half - p0
    t0, t1 = 1e-9, 1.0 - 1e-9
    for k in range(3):
        if abs(d[k]) < 1e-15:
            if lo[k] > 0.0 or hi[k] < 0.0:
                return False
            continue
        a, b = lo[k] / d[k], hi[k] / d[k]
        if a > b:
            a, b = b, a
        t0, t1 = max(t0, a), min(t1, b)
        if t0 > t1:
            return False
    return True


def segment_hits_sphere(p0: Array, p1: Array, center: Array, radius: float) -> bool:
    """True if the open segment ``p0 -> p1`` meets the ball ``|p - center| < radius``."""
    d = p1 - p0
    dd = d @ d
    t = np.clip((center - p0) @ d / dd, 0.0, 1.0)
    q = p0 + t * d - center
    return bool(q @ q < radius * radius)


def occluded_by_obstacles(cTo: Array, samples_o: Array, obstacles: tuple[Obstacle, ...]) -> bool:
    """True if an obstacle lies between the pinhole and any target sample point (all in the target frame)."""
    if not obstacles:
        return False
    R, t = cTo[:3, :3], cTo[:3, 3]
    eye = -R.T @ t
    for ob in obstacles:
        for p in samples_o:
            if ob.shape == "box":
                hit = segment_hits_box(eye, p, ob.position, 0.5 * ob.size)
            else:
                hit = segment_hits_sphere(eye, p, ob.position, float(ob.radius))
            if hit:
                return True
    return False


def segments_hit_box(p0: Array, p1: Array, center: Array, half: Array) -> NDArray[np.bool_]:
    """:func:`segment_hits_box` over leading axes: segments ``p0 -> p1`` ``(..., 3)`` (broadcast) -> ``(...)``."""
    d = p1 - p0
    lo, hi = center - half - p0, center + half - p0
    flat = np.abs(d) < 1e-15
    with np.errstate(divide="ignore", invalid="ignore"):
        a, b = lo / d, hi / d
    a, b = np.minimum(a, b), np.maximum(a, b)
    a = np.where(flat, -np.inf, a)
    b = np.where(flat, np.inf, b)
    t0 = np.maximum(1e-9, a.max(axis=-1))
    t1 = np.minimum(1.0 - 1e-9, b.min(axis=-1))
    miss_flat = (flat & ((lo > 0.0) | (hi < 0.0))).any(axis=-1)
    return (t0 <= t1) & ~miss_flat


def segments_hit_sphere(p0: Array, p1: Array, center: Array, radius: float) -> NDArray[np.bool_]:
    """:func:`segment_hits_sphere` over leading axes (broadcast ``(..., 3)``) -> ``(...)``."""
    d = p1 - p0
    dd = np.sum(d * d, axis=-1)
    t = np.clip(np.sum((center - p0) * d, axis=-1) / dd, 0.0, 1.0)
    q = p0 + t[..., None] * d - center
    return np.sum(q * q, axis=-1) < radius * radius


def occluded_by_obstacles_batch(cTo: Array, samples_o: Array, obstacles: tuple[Obstacle, ...]) -> NDArray[np.bool_]:
    """:func:`occluded_by_obstacles` for poses ``(..., 4, 4)``, samples ``(k, 3)`` or ``(..., k, 3)`` -> ``(...)``."""
    out = np.zeros(cTo.shape[:-2], dtype=bool)
    if not obstacles:
        return out
    R, t = cTo[..., :3, :3], cTo[..., :3, 3]
    eye = -np.einsum("...ji,...j->...i", R, t)[..., None, :]  # (..., 1, 3)
    for ob in obstacles:
        if ob.shape == "box":
            hit = segments_hit_box(eye, samples_o, ob.position, 0.5 * ob.size)
        else:
            hit = segments_hit_sphere(eye, samples_o, ob.position, float(ob.radius))
        out |= hit.any(axis=-1)
    return out


#: reason codes of :func:`observe_view_batch` (index -> :attr:`View.reason`)
VIEW_REASONS: tuple[str | None, ...] = (None, "fov", "self_occlusion", "occlusion")


class View(NamedTuple):
    """What the camera sees at one pose: the first failed check, the FOV margin, features and their key points."""

    reason: str | None  # None, "fov", "self_occlusion" or "occlusion"
    margin_px: float  # smallest distance of a key point to the image border (negative outside)
    s: Array | None  # exact features (None when the target reaches the camera plane: "fov")
    keypoints: Array | None


def observe_view(
    features: FeatureSet,
    cTo: Array,
    camera: Camera,
    margin_px: float,
    obstacles: tuple[Obstacle, ...] = (),
    quantize: bool = False,
) -> View:
    """Project and check, in order: in front of the camera, inside the image (with ``margin_px``), facing,
    mutual occlusion, obstacles. ``quantize`` rounds ``s`` to float32 first (the observation's precision), so that
    everything computed from it equals what a consumer of the observation computes."""
    s, _ = features.project_checked(cTo, camera.near)
    if s is None:
        return View("fov", -np.inf, None, None)
    if quantize:
        s = s.astype(np.float32).astype(np.float64)
    kp = features.keypoints(s)
    margin = camera.min_margin_px(kp)
    if margin < margin_px:
        return View("fov", margin, s, kp)
    if not features.facing(cTo):
        return View("self_occlusion", margin, s, kp)
    if features.mutual_occlusion(cTo) or (
        obstacles and occluded_by_obstacles(cTo, features.occlusion_samples(cTo), obstacles)
    ):
        return View("occlusion", margin, s, kp)
    return View(None, margin, s, kp)


class ViewBatch(NamedTuple):
    """:class:`View` for a batch of poses ``(N, 4, 4)``: reason codes (index into :data:`VIEW_REASONS`), margins
    (``-inf`` where the target reaches the camera plane), features and key points (undefined where ``front`` is
    False), and ``front``."""

    code: NDArray[np.int8]
    margin_px: Array
    s: Array
    keypoints: Array
    front: NDArray[np.bool_]


def observe_view_batch(
    features: FeatureSet,
    cTo: Array,
    camera: Camera,
    margin_px: float,
    obstacles: tuple[Obstacle, ...] = (),
    quantize: bool = False,
) -> ViewBatch:
    """:func:`observe_view` over poses ``(N, 4, 4)`` with the features' batched methods: the same checks in the same
    order of precedence (in front, inside the image, facing, mutual occlusion, obstacles), no loop over poses."""
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        s, depth = features.project_depth_batch(cTo)
        front = depth > camera.near
        if quantize:
            s = s.astype(np.float32).astype(np.float64)
        kp = features.keypoints(s)
        margin = np.where(front, camera.min_margin_px(kp), -np.inf)
        fov = ~front | (margin < margin_px)
        occluded = features.mutual_occlusion(cTo)
        if obstacles:
            occluded = occluded | occluded_by_obstacles_batch(cTo, features.occlusion_samples(cTo), obstacles)
        code = np.where(occluded, np.int8(3), np.int8(0))  # the first failed check wins: fov, facing, occlusion
        code[~features.facing(cTo)] = 2
        code[fov] = 1
    return ViewBatch(code, margin, s, kp, front)


def check_visibility(
    features: FeatureSet,
    cTo: Array,
    camera: Camera,
    margin_px: float,
    obstacles: tuple[Obstacle, ...] = (),
) -> tuple[str | None, float, Array | None]:
    """``(reason, min_margin_px, s)`` of :func:`observe_view`: reason is None, ``"fov"``, ``"self_occlusion"`` or
    ``"occlusion"``; ``s`` is None when the target reaches the camera plane (which counts as ``"fov"``)."""
    v = observe_view(features, cTo, camera, margin_px, obstacles)
    return v.reason, v.margin_px, v.s


def in_admissible_set_batch(cTo: Array, alpha: float, beta: float, d: float) -> NDArray[np.bool_]:
    """:func:`in_admissible_set` over poses ``(..., 4, 4)`` (SPEC I.5) -> ``(...)``."""
    T, r3 = cTo[..., :3, 3], cTo[..., :3, 2]
    w = T - np.array([0.0, 0.0, d])
    n = np.sqrt(np.sum(w * w, axis=-1))
    with np.errstate(divide="ignore", invalid="ignore"):
        u = w / n[..., None]
        return (
            (n > 0.0)
            & (np.abs(np.arctan2(u[..., 0], u[..., 2])) < alpha)
            & (np.abs(np.arcsin(np.clip(u[..., 1], -1.0, 1.0))) < beta)
            & (np.sum(u * r3, axis=-1) > 0.0)
            & (np.sum(T * r3, axis=-1) > 0.0)
        )


def admissible_cone(camera: Camera, rho: float, margin_px: float = 0.5) -> tuple[float, float, float]:
    """``(alpha, beta, d)`` of seed 000's modelled visible set ``V'`` for this camera and a target of radius ``rho``.

    ``W_c`` is the normalised rectangle ``|x| < tan(alpha)``, ``|y| < tan(beta) / cos(alpha)`` inside the image with
    ``margin_px`` to spare (SPEC I.2, AMB-000-1); the apex offset is ``d = rho / min(sin alpha, sin beta')``,
    ``tan beta' = tan beta / cos alpha`` (SPEC FIX-000-1).
    """
    xmin, xmax, ymin, ymax = camera.normalized_bounds
    margin = margin_px / max(camera.fx, camera.fy)
    tx, ty = min(-xmin, xmax) - margin, min(-ymin, ymax) - margin
    if tx <= 0.0 or ty <= 0.0:
        raise ValueError(f"the image {camera.width}x{camera.height} with principal point ({camera.cx}, {camera.cy}) "
                         f"does not contain the optical axis with a margin of {margin_px} px")
    alpha = float(np.arctan(tx))
    beta = float(np.arctan(ty * np.cos(alpha)))
    beta_p = float(np.arctan(np.tan(beta) / np.cos(alpha)))
    return alpha, beta, float(rho) / min(np.sin(alpha), np.sin(beta_p))


def in_admissible_set(cTo: Array, alpha: float, beta: float, d: float) -> bool:
    """True when ``cTo`` lies in the domain of seed 000's chart (SPEC I.5, Table 1 with ``gamma = beta``) and faces
    the camera: with ``u = (T - d e3) / |T - d e3|``, ``|atan2(u_x, u_z)| < alpha``, ``|asin(u_y)| < beta``,
    ``u . r3 > 0`` (``|q4|, |q5| < pi/2``) and ``T . r3 > 0`` (``F``)."""
    T, r3 = cTo[:3, 3], cTo[:3, 2]
    w = T - np.array([0.0, 0.0, d])
    n = float(np.linalg.norm(w))
    if not n > 0.0:
        return False
    u = w / n
    return bool(
        abs(np.arctan2(u[0], u[2])) < alpha
        and abs(np.arcsin(np.clip(u[1], -1.0, 1.0))) < beta
        and u @ r3 > 0.0
        and T @ r3 > 0.0
    )
