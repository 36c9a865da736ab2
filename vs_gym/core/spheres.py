"""Balls as kernels: per ball ``(xg, yg, a)``, ``a = (n20 + n02) / 2`` (seed 001 eq. (9), AMB-001-5), from the
closed forms of SPEC II.4; mutual occlusion when two image discs overlap (exact cone test); occlusion by
obstacles from each ball's outline (docs/conventions.md, 'Occlusion'). Used by
:class:`vs_gym.features.spheres.SpheresFeature`.

``B`` packs the balls (target frame): one row ``(x, y, z, r)`` each.
"""

from __future__ import annotations

import math

import numpy as np

from vs_gym.core.jit import allocating, kernel, row
from vs_gym.core.starts import candidate_row, copy_pose, draw_row
from vs_gym.core.view import (
    OUTLINE_WS,
    admissible_row,
    circle_frame,
    eye_of,
    keep_row,
    observe_row,
    outline_hidden,
    quantize_row,
    view_row,
)


@row
def centres_row(C: np.ndarray, B: np.ndarray, cc: np.ndarray) -> None:
    """Camera-frame centres ``cc (k, 3)``."""
    for j in range(B.shape[0]):
        x, y, z = B[j, 0], B[j, 1], B[j, 2]
        for r in range(3):
            cc[j, r] = C[r, 0] * x + C[r, 1] * y + C[r, 2] * z + C[r, 3]


@row
def features_row(cc: np.ndarray, B: np.ndarray, s: np.ndarray) -> float:
    """``(xg, yg, a)`` per ball (SPEC II.4 closed forms, ``mu = 4 n``): ``xg = x0 z0 / (z0^2 - r^2)``, ``yg = y0 z0
    / (z0^2 - r^2)``, ``a = r^2 (x0^2 + y0^2 + 2 (z0^2 - r^2)) / (8 (z0^2 - r^2)^2)``; returns the smallest depth
    ``min(z0 - r)``."""
    depth = np.inf
    for j in range(B.shape[0]):
        x0, y0, z0 = cc[j, 0], cc[j, 1], cc[j, 2]
        r2 = B[j, 3] * B[j, 3]
        den = z0 * z0 - r2
        s[3 * j] = x0 * z0 / den
        s[3 * j + 1] = y0 * z0 / den
        s[3 * j + 2] = r2 * (x0 * x0 + y0 * y0 + 2.0 * (z0 * z0 - r2)) / (8.0 * den * den)
        d = z0 - B[j, 3]
        if not d >= depth:
            depth = d
    return depth


@row
def keypoints_row(s: np.ndarray, kp: np.ndarray) -> None:
    """Centre and the four extreme points of each image disc (``n20 = n02 = a``, ``n11 = 0``: radius
    ``2 sqrt(a)``; conventions, 'Key points')."""
    for j in range(s.shape[0] // 3):
        x, y, a = s[3 * j], s[3 * j + 1], s[3 * j + 2]
        h = 2.0 * math.sqrt(a) if a > 0.0 else 0.0
        k = 5 * j
        kp[k, 0], kp[k, 1] = x, y
        kp[k + 1, 0], kp[k + 1, 1] = x + h, y
        kp[k + 2, 0], kp[k + 2, 1] = x - h, y
        kp[k + 3, 0], kp[k + 3, 1] = x, y + h
        kp[k + 4, 0], kp[k + 4, 1] = x, y - h


@row
def mutual_row(cc: np.ndarray, B: np.ndarray) -> bool:
    """Two image discs overlap: the angle between the centres' rays is below the sum of the angular radii
    ``asin(r / d)``, ``cos(angle) > sqrt(1 - s_i^2) sqrt(1 - s_j^2) - s_i s_j`` with ``s = r / d`` (a camera inside
    both balls counts too)."""
    k = B.shape[0]
    for i in range(k):
        di = math.sqrt(cc[i, 0] * cc[i, 0] + cc[i, 1] * cc[i, 1] + cc[i, 2] * cc[i, 2])
        si = min(B[i, 3] / di, 1.0)
        ci = math.sqrt(1.0 - si * si)
        for j in range(i + 1, k):
            dj = math.sqrt(cc[j, 0] * cc[j, 0] + cc[j, 1] * cc[j, 1] + cc[j, 2] * cc[j, 2])
            sj = min(B[j, 3] / dj, 1.0)
            cj = math.sqrt(1.0 - sj * sj)
            cos_ang = (cc[i, 0] * cc[j, 0] + cc[i, 1] * cc[j, 1] + cc[i, 2] * cc[j, 2]) / (di * dj)
            if ci * cj - si * sj < cos_ang or (ci == 0.0 and cj == 0.0):
                return True
    return False


@row
def hidden_row(C: np.ndarray, B: np.ndarray, boxes: np.ndarray, balls: np.ndarray, fr: np.ndarray, cor: np.ndarray,
               wk: np.ndarray) -> bool:
    """An obstacle meets a line of sight to a point of a ball's outline: the circle where the cone from the eye
    touches the ball, centre ``b + (r^2 / D^2) (e - b)``, radius ``r sqrt(D^2 - r^2) / D`` (``D = |e - b|``;
    docs/conventions.md, 'Occlusion'); ``fr``, ``cor``, ``wk``: :func:`vs_gym.core.view.outline_hidden`'s
    workspaces."""
    if boxes.shape[0] + balls.shape[0] == 0:
        return False
    e0, e1, e2 = eye_of(C)
    for j in range(B.shape[0]):
        w0, w1, w2 = e0 - B[j, 0], e1 - B[j, 1], e2 - B[j, 2]
        D2 = w0 * w0 + w1 * w1 + w2 * w2
        r = B[j, 3]
        if not D2 > r * r:
            continue
        k = r * r / D2
        # an in-plane axis: the coordinate axis least aligned with e - b, less its normal part
        a0, a1, a2 = 0.0, 0.0, 0.0
        if abs(w0) <= abs(w1) and abs(w0) <= abs(w2):
            a0 = 1.0
        elif abs(w1) <= abs(w2):
            a1 = 1.0
        else:
            a2 = 1.0
        circle_frame(fr, e0, e1, e2, B[j, 0] + k * w0, B[j, 1] + k * w1, B[j, 2] + k * w2, w0, w1, w2, a0, a1, a2)
        if outline_hidden(fr, r * math.sqrt(D2 - r * r) / math.sqrt(D2), boxes, balls, -1, cor, wk):
            return True
    return False


@row
def view_one(i: int, cTo: np.ndarray, s_prev: np.ndarray, delta: np.ndarray, noisy: bool, quantize: bool,
             B: np.ndarray, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray, collide: bool,
             initial: np.ndarray, ext_code: np.ndarray, s_true: np.ndarray, kp_true: np.ndarray, s32: np.ndarray,
             s_obs: np.ndarray, kp_obs: np.ndarray, code: np.ndarray, margin: np.ndarray,
             altered: np.ndarray, cc: np.ndarray, fr: np.ndarray, cor: np.ndarray, wk: np.ndarray) -> None:
    """Row ``i`` of :func:`view`; ``cc (k, 3)``, ``fr``, ``cor``, ``wk`` workspaces (:func:`hidden_row`)."""
    C = cTo[i]
    centres_row(C, B, cc)
    front = features_row(cc, B, s_true[i]) > cfg[6]
    if not front:
        keep_row(s_true[i], s_prev[i])
    elif quantize:
        quantize_row(s_true[i])
    keypoints_row(s_true[i], kp_true[i])
    mutual = mutual_row(cc, B)
    hidden = front and not mutual and hidden_row(C, B, boxes, balls, fr, cor, wk)
    c, m = view_row(C, kp_true[i], front, True, mutual, hidden, cfg, boxes, balls, collide, initial[i],
                    ext_code[i])
    code[i], margin[i] = c, m
    altered[i] = observe_row(s_true[i], delta[i], noisy, c, cfg[9], s32[i], s_obs[i])
    keypoints_row(s_obs[i], kp_obs[i])


@allocating
def view(cTo, s_prev, delta, noisy, quantize, B, cfg, boxes, balls, collide, initial, ext_code,
         s_true, kp_true, s32, s_obs, kp_obs, code, margin, altered) -> None:
    """The view of every row (:meth:`vs_gym.core.task.TaskCore.view`)."""
    view_rows(cTo, s_prev, delta, noisy, quantize, B, cfg, boxes, balls, collide, initial, ext_code, s_true,
              kp_true, s32, s_obs, kp_obs, code, margin, altered, np.empty((B.shape[0], 3)), np.empty((5, 3)),
              np.empty((8, 4)), np.empty((OUTLINE_WS, 2)))


@kernel
def view_rows(cTo, s_prev, delta, noisy, quantize, B, cfg, boxes, balls, collide, initial, ext_code,
              s_true, kp_true, s32, s_obs, kp_obs, code, margin, altered, cc, fr, cor, wk) -> None:
    """:func:`view` with its workspaces (:func:`view_one`)."""
    for i in range(cTo.shape[0]):
        view_one(i, cTo, s_prev, delta, noisy, quantize, B, cfg, boxes, balls, collide, initial, ext_code,
                 s_true, kp_true, s32, s_obs, kp_obs, code, margin, altered, cc, fr, cor, wk)


@allocating
def accept(cTo: np.ndarray, B: np.ndarray, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray, collide: bool,
           cone: np.ndarray, ok: np.ndarray) -> None:
    """Start candidates that are visible with ``cfg``'s margin, collision-free and, when ``cone[3] > 0``, inside
    seed 000's admissible set."""
    k = B.shape[0]
    accept_rows(cTo, B, cfg, boxes, balls, collide, cone, ok, np.empty(3 * k), np.empty((5 * k, 2)),
                np.empty((k, 3)), np.empty((5, 3)), np.empty((8, 4)), np.empty((OUTLINE_WS, 2)))


@kernel
def accept_rows(cTo: np.ndarray, B: np.ndarray, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray,
                collide: bool, cone: np.ndarray, ok: np.ndarray, s: np.ndarray, kp: np.ndarray, cc: np.ndarray,
                fr: np.ndarray, cor: np.ndarray, wk: np.ndarray) -> None:
    """:func:`accept` with its workspaces."""
    for i in range(cTo.shape[0]):
        ok[i] = accept_row(cTo[i], B, cfg, boxes, balls, collide, cone, s, kp, cc, fr, cor, wk)


@kernel
def accept_row(C: np.ndarray, B: np.ndarray, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray, collide: bool,
               cone: np.ndarray, s: np.ndarray, kp: np.ndarray, cc: np.ndarray, fr: np.ndarray, cor: np.ndarray,
               wk: np.ndarray) -> bool:
    """One candidate of :func:`accept` (the admissible-set test, the cheaper, first); a kernel called by
    :func:`accept_rows` and :func:`sample_rows`, so that it is compiled once."""
    if cone[3] != 0.0 and not admissible_row(C, cone[0], cone[1], cone[2]):
        return False
    centres_row(C, B, cc)
    front = features_row(cc, B, s) > cfg[6]
    keypoints_row(s, kp)
    mutual = mutual_row(cc, B)
    hidden = front and not mutual and hidden_row(C, B, boxes, balls, fr, cor, wk)
    c, _ = view_row(C, kp, front, True, mutual, hidden, cfg, boxes, balls, collide, False, 0)
    return c == 0


@allocating
def sample(bitgens: np.ndarray, rows: np.ndarray, layout: np.ndarray, mode: int, prm: np.ndarray, goal: np.ndarray,
           max_tries: int, B: np.ndarray, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray, collide: bool,
           cone: np.ndarray, out: np.ndarray, found: np.ndarray) -> None:
    """Each row's next start, sampled from its own generator (the sampling rule of :mod:`vs_gym.core.starts`)
    and accepted by :func:`accept_row`."""
    sample_rows(bitgens, rows, layout, mode, prm, goal, max_tries, B, cfg, boxes, balls, collide, cone, out, found,
                np.empty(layout.size), np.empty(6), np.empty((4, 4)), np.empty(6), np.empty((3, 3)),
                np.empty(3 * B.shape[0]), np.empty((5 * B.shape[0], 2)), np.empty((B.shape[0], 3)), np.empty((5, 3)),
                np.empty((8, 4)), np.empty((OUTLINE_WS, 2)))


@kernel
def sample_rows(bitgens: np.ndarray, rows: np.ndarray, layout: np.ndarray, mode: int, prm: np.ndarray,
                goal: np.ndarray, max_tries: int, B: np.ndarray, cfg: np.ndarray, boxes: np.ndarray,
                balls: np.ndarray, collide: bool, cone: np.ndarray, out: np.ndarray, found: np.ndarray,
                u: np.ndarray, c: np.ndarray, C: np.ndarray, p: np.ndarray, R: np.ndarray, s: np.ndarray,
                kp: np.ndarray, cc: np.ndarray, fr: np.ndarray, cor: np.ndarray, wk: np.ndarray) -> None:
    """:func:`sample` with its workspaces."""
    for r in range(rows.shape[0]):
        found[r], tries = False, 0
        while not found[r] and tries < max_tries:
            draw_row(bitgens[rows[r]], u)
            for k in range(layout.shape[0]):
                if candidate_row(u, k, layout, mode, prm, goal, c, C, p, R):
                    tries += 1
                    if accept_row(C, B, cfg, boxes, balls, collide, cone, s, kp, cc, fr, cor, wk):
                        found[r] = True
                        copy_pose(C, out[r])
                        break


@allocating
def project(cTo: np.ndarray, B: np.ndarray, s: np.ndarray, depth: np.ndarray, mutual: np.ndarray) -> None:
    """Features ``(N, 3k)``, smallest depths and mutual occlusion of poses ``(N, 4, 4)``."""
    project_rows(cTo, B, s, depth, mutual, np.empty((B.shape[0], 3)))


@kernel
def project_rows(cTo: np.ndarray, B: np.ndarray, s: np.ndarray, depth: np.ndarray, mutual: np.ndarray,
                 cc: np.ndarray) -> None:
    """:func:`project` with its workspace ``cc (k, 3)``."""
    for i in range(cTo.shape[0]):
        centres_row(cTo[i], B, cc)
        depth[i] = features_row(cc, B, s[i])
        mutual[i] = mutual_row(cc, B)


@kernel
def keypoints(s: np.ndarray, kp: np.ndarray) -> None:
    """Key points ``(N, 5k, 2)`` of features ``(N, 3k)``."""
    for i in range(s.shape[0]):
        keypoints_row(s[i], kp[i])
