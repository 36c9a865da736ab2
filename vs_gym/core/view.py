"""The checks of a view shared by every target kind, as row functions (docs/conventions.md, 'Terminations').

A kind's kernel (:mod:`vs_gym.core.points`, ...) projects its target and calls :func:`view_row` with its key points,
whether it is in front of the camera, facing, free of self-occlusion, and its occlusion samples; then
:func:`observe_row` rounds the features to the observation's float32 (with feature noise where asked).

``cfg`` layout (:data:`CFG_FIELDS`): the normalised image bounds, the focal lengths, the near plane, the FOV margin,
the camera ball's radius and the observation bound.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from vs_gym.core.jit import row
from vs_gym.core.reasons import COLLISION, FOV, NONE, OCCLUSION, SELF_OCCLUSION

#: the entries of a view's ``cfg`` array, in order
CFG_FIELDS = ("xmin", "xmax", "ymin", "ymax", "fx", "fy", "near", "margin_px", "radius", "obs_bound")


def view_cfg(camera: Any, margin_px: float, radius: float = 0.0, obs_bound: float = math.inf) -> np.ndarray:
    """The ``cfg`` array (:data:`CFG_FIELDS`) of a camera, a FOV margin, the camera ball's radius and the
    observation bound."""
    xmin, xmax, ymin, ymax = camera.normalized_bounds
    return np.array([xmin, xmax, ymin, ymax, camera.fx, camera.fy, camera.near, float(margin_px), float(radius),
                     float(obs_bound)])


@row
def min_margin_row(kp: np.ndarray, cfg: np.ndarray) -> float:
    """Smallest distance (pixels) of the key points ``kp (k, 2)`` (normalised) to the image border, from their
    bounding box: ``min(min(x0 - xmin, xmax - x1) fx, min(y0 - ymin, ymax - y1) fy)`` (negative outside; nan if a
    key point is nan)."""
    x0 = x1 = kp[0, 0]
    y0 = y1 = kp[0, 1]
    total = x0 + y0
    for j in range(1, kp.shape[0]):
        x, y = kp[j, 0], kp[j, 1]
        total += x + y
        if x < x0:
            x0 = x
        elif x > x1:
            x1 = x
        if y < y0:
            y0 = y
        elif y > y1:
            y1 = y
    if total != total:
        return math.nan
    return min(min(x0 - cfg[0], cfg[1] - x1) * cfg[4], min(y0 - cfg[2], cfg[3] - y1) * cfg[5])


@row
def hits_box(e0: float, e1: float, e2: float, p1: np.ndarray, box: np.ndarray) -> bool:
    """The open segment ``(e0, e1, e2) -> p1`` meets the axis-aligned box ``box = (centre, half extents)`` (slab
    test)."""
    t0, t1 = 1e-9, 1.0 - 1e-9
    for k in range(3):
        pk = e0 if k == 0 else (e1 if k == 1 else e2)
        d = p1[k] - pk
        lo = box[k] - box[3 + k] - pk
        hi = box[k] + box[3 + k] - pk
        if abs(d) < 1e-15:
            if lo > 0.0 or hi < 0.0:
                return False
            continue
        a, b = lo / d, hi / d
        if a > b:
            a, b = b, a
        t0, t1 = max(t0, a), min(t1, b)
        if t0 > t1:
            return False
    return True


@row
def hits_ball(e0: float, e1: float, e2: float, p1: np.ndarray, ball: np.ndarray) -> bool:
    """The open segment ``(e0, e1, e2) -> p1`` meets the open ball ``ball = (centre, radius)``."""
    d0, d1, d2 = p1[0] - e0, p1[1] - e1, p1[2] - e2
    dd = d0 * d0 + d1 * d1 + d2 * d2
    t = ((ball[0] - e0) * d0 + (ball[1] - e1) * d1 + (ball[2] - e2) * d2) / dd
    t = min(max(t, 0.0), 1.0)
    q0, q1, q2 = e0 + t * d0 - ball[0], e1 + t * d1 - ball[1], e2 + t * d2 - ball[2]
    return q0 * q0 + q1 * q1 + q2 * q2 < ball[3] * ball[3]


@row
def eye_of(C: np.ndarray) -> tuple[float, float, float]:
    """The camera centre in the target frame, ``-R^T t``."""
    return (-(C[0, 0] * C[0, 3] + C[1, 0] * C[1, 3] + C[2, 0] * C[2, 3]),
            -(C[0, 1] * C[0, 3] + C[1, 1] * C[1, 3] + C[2, 1] * C[2, 3]),
            -(C[0, 2] * C[0, 3] + C[1, 2] * C[1, 3] + C[2, 2] * C[2, 3]))


@row
def occluded_from(e0: float, e1: float, e2: float, samples: np.ndarray, boxes: np.ndarray,
                  balls: np.ndarray) -> bool:
    """An obstacle lies between the camera centre ``(e0, e1, e2)`` and a target sample point (target frame)."""
    for b in range(boxes.shape[0]):
        for j in range(samples.shape[0]):
            if hits_box(e0, e1, e2, samples[j], boxes[b]):
                return True
    for b in range(balls.shape[0]):
        for j in range(samples.shape[0]):
            if hits_ball(e0, e1, e2, samples[j], balls[b]):
                return True
    return False


@row
def collides_from(e0: float, e1: float, e2: float, radius: float, boxes: np.ndarray, balls: np.ndarray) -> bool:
    """The camera ball (centre ``(e0, e1, e2)``, ``radius``) touches an obstacle: exact distance to boxes and
    balls."""
    for b in range(boxes.shape[0]):
        q0 = max(abs(e0 - boxes[b, 0]) - boxes[b, 3], 0.0)
        q1 = max(abs(e1 - boxes[b, 1]) - boxes[b, 4], 0.0)
        q2 = max(abs(e2 - boxes[b, 2]) - boxes[b, 5], 0.0)
        if math.sqrt(q0 * q0 + q1 * q1 + q2 * q2) < radius:
            return True
    for b in range(balls.shape[0]):
        d0, d1, d2 = e0 - balls[b, 0], e1 - balls[b, 1], e2 - balls[b, 2]
        if max(0.0, math.sqrt(d0 * d0 + d1 * d1 + d2 * d2) - balls[b, 3]) < radius:
            return True
    return False


@row
def view_row(C: np.ndarray, kp: np.ndarray, front: bool, facing: bool, mutual: bool, samples: np.ndarray,
             cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray, collide: bool, initial: bool,
             ext_code: int) -> tuple[int, float]:
    """``(code, margin_px)`` of one view; the first failed check wins: a plant's own code ``ext_code`` (e.g. the
    arm's collision), the camera ball's collision (``collide``; never at a reset), in front of the camera and
    inside the image with ``margin_px``, facing, self-occlusion, occlusion by obstacles."""
    margin = min_margin_row(kp, cfg) if front else -math.inf
    code = NONE
    if not front or margin < cfg[7]:
        code = FOV
    elif not facing:
        code = SELF_OCCLUSION
    elif mutual:
        code = OCCLUSION
    elif boxes.shape[0] + balls.shape[0] > 0:
        e0, e1, e2 = eye_of(C)
        if occluded_from(e0, e1, e2, samples, boxes, balls):
            code = OCCLUSION
    if not initial:
        if ext_code != NONE:
            code = ext_code
        elif collide and boxes.shape[0] + balls.shape[0] > 0:
            e0, e1, e2 = eye_of(C)
            if collides_from(e0, e1, e2, cfg[8], boxes, balls):
                code = COLLISION
    return code, margin


@row
def observe_row(s_true: np.ndarray, delta: np.ndarray, noisy: bool, code: int, bound: float,
                s32: np.ndarray, s_obs: np.ndarray) -> bool:
    """The observed features: ``s_true`` (+ ``delta``, the feature noise, if ``noisy``) rounded to float32, clipped
    into ``[-bound, bound]`` (nan -> 0) at a terminal view or with noise when outside; ``s_obs`` is that as float64.
    Returns whether it differs from ``s_true`` (then the reward uses its own key points)."""
    n = s_true.shape[0]
    peak = 0.0
    for j in range(n):
        v = s_true[j] + delta[j] if noisy else s_true[j]
        s32[j] = np.float32(v)
        a = abs(np.float64(s32[j]))
        peak = a if (a > peak or a != a) and peak == peak else peak
    if (code != NONE or noisy) and not peak < bound:
        for j in range(n):
            v = s32[j]
            if v != v:
                s32[j] = 0.0
            elif v > bound:
                s32[j] = bound
            elif v < -bound:
                s32[j] = -bound
    altered = False
    for j in range(n):
        s_obs[j] = np.float64(s32[j])
        if not s_obs[j] == s_true[j]:
            altered = True
    return altered


@row
def quantize_row(s: np.ndarray) -> None:
    """Round ``s`` in place to float32 precision (the observation's: what a consumer of it computes from)."""
    for j in range(s.shape[0]):
        s[j] = np.float64(np.float32(s[j]))


@row
def admissible_row(C: np.ndarray, alpha: float, beta: float, d: float) -> bool:
    """``cTo`` lies in seed 000's chart domain and faces the camera (SPEC I.5, Table 1 with ``gamma = beta``):
    ``u = (T - d e3) / |T - d e3|``, ``|atan2(u_x, u_z)| < alpha``, ``|asin(u_y)| < beta``, ``u . r3 > 0``,
    ``T . r3 > 0`` (:func:`vs_gym.visibility.in_admissible_set`)."""
    w0, w1, w2 = C[0, 3], C[1, 3], C[2, 3] - d
    n = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    if not n > 0.0:
        return False
    u0, u1, u2 = w0 / n, w1 / n, w2 / n
    return (abs(math.atan2(u0, u2)) < alpha and abs(math.asin(min(max(u1, -1.0), 1.0))) < beta
            and u0 * C[0, 2] + u1 * C[1, 2] + u2 * C[2, 2] > 0.0
            and C[0, 3] * C[0, 2] + C[1, 3] * C[1, 2] + C[2, 3] * C[2, 2] > 0.0)
