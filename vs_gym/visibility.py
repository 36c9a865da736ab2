"""What is seen: features inside the image, facing, mutual occlusion, occlusion by obstacles (ray tests), from the
task core's kernels (:mod:`vs_gym.core.view` and each kind's); seed 000's admissible set ``V'``."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from vs_gym.camera import Camera
from vs_gym.core import view as core_view
from vs_gym.core.reasons import CODE, REASONS
from vs_gym.core.task import obstacle_arrays
from vs_gym.features.base import FeatureSet
from vs_gym.obstacles import Obstacle

Array = NDArray[np.float64]


def occluded_by_obstacles(cTo: Array, samples_o: Array, obstacles: tuple[Obstacle, ...]) -> bool:
    """True if an obstacle lies between the pinhole and any target sample point (all in the target frame; the task
    core's segment tests, :func:`vs_gym.core.view.occluded_from`)."""
    if not obstacles:
        return False
    boxes, balls = obstacle_arrays(obstacles)
    e0, e1, e2 = core_view.eye_of(np.ascontiguousarray(cTo, dtype=float))
    return bool(core_view.occluded_from(e0, e1, e2, np.ascontiguousarray(samples_o, dtype=float), boxes, balls))


#: reason codes of :func:`observe_view_batch` (index -> :attr:`View.reason`)
VIEW_REASONS: tuple[str | None, ...] = (None, "fov", "self_occlusion", "occlusion")
_VIEW_CODE = np.zeros(len(REASONS), dtype=np.int8)  # core reason code -> VIEW_REASONS index
for _i, _r in enumerate(VIEW_REASONS):
    _VIEW_CODE[CODE[_r]] = _i


class View(NamedTuple):
    """What the camera sees at one pose: the first failed check, the FOV margin, features and their key points."""

    reason: str | None  # None, "fov", "self_occlusion" or "occlusion"
    margin_px: float  # smallest distance of a key point to the image border (negative outside)
    s: Array | None  # exact features (None when the target reaches the camera plane: "fov")
    keypoints: Array | None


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
    """Project and check poses ``(N, 4, 4)`` with the target kind's kernel (:meth:`FeatureSet.core_view`), in
    order: in front of the camera, inside the image (with ``margin_px``), facing, mutual occlusion, obstacles.
    ``quantize`` rounds the features to float32 first (the observation's precision)."""
    C = np.ascontiguousarray(np.asarray(cTo, dtype=float).reshape(-1, 4, 4))
    n, d = C.shape[0], features.dim
    boxes, balls = obstacle_arrays(obstacles)
    cfg = core_view.view_cfg(camera, margin_px)
    s = np.full((n, d), np.nan)
    k = features.keypoints(np.zeros(d)).shape[0]
    kp, kp_obs = np.empty((n, k, 2)), np.empty((n, k, 2))
    code, margin = np.empty(n, dtype=np.int64), np.empty(n)
    features.core_view(C, s.copy(), s, False, quantize, cfg, boxes, balls, False, np.ones(n, dtype=bool),
                       np.zeros(n, dtype=np.int64), s, kp, np.empty((n, d), dtype=np.float32), np.empty((n, d)),
                       kp_obs, code, margin, np.empty(n, dtype=bool))
    front = margin > -np.inf
    return ViewBatch(_VIEW_CODE[code], margin, s, kp, front)


def observe_view(
    features: FeatureSet,
    cTo: Array,
    camera: Camera,
    margin_px: float,
    obstacles: tuple[Obstacle, ...] = (),
    quantize: bool = False,
) -> View:
    """:func:`observe_view_batch` for one pose ``(4, 4)``."""
    v = observe_view_batch(features, cTo, camera, margin_px, obstacles, quantize)
    if not v.front[0]:
        return View("fov", -np.inf, None, None)
    return View(VIEW_REASONS[v.code[0]], float(v.margin_px[0]), v.s[0], v.keypoints[0])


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
    return bool(core_view.admissible_row(np.ascontiguousarray(cTo, dtype=float), alpha, beta, d))
