"""A circle with one marked point as kernels: ``s = (xg, yg, n20, n11, n02, xm, ym)`` (seed 001 eq. (7)); the
ellipse moments of the circle's image from its conic (seed 001 eqs. (3)-(5), SPEC II.3-II.4); facing when
``c . n > 0``. Used by :class:`vs_gym.features.circle.CircleFeature`.

``G`` packs the circle's geometry (target frame): centre (3), normal (3), marker (3), radius (1).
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
    point_hidden,
    quantize_row,
    view_row,
)


@row
def camera_frame_row(C: np.ndarray, G: np.ndarray, cnm: np.ndarray) -> None:
    """``cnm (3, 3)``: the centre, normal and marker in the camera frame."""
    for r in range(3):
        cnm[0, r] = C[r, 0] * G[0] + C[r, 1] * G[1] + C[r, 2] * G[2] + C[r, 3]
        cnm[1, r] = C[r, 0] * G[3] + C[r, 1] * G[4] + C[r, 2] * G[5]
        cnm[2, r] = C[r, 0] * G[6] + C[r, 1] * G[7] + C[r, 2] * G[8] + C[r, 3]


@row
def features_row(cnm: np.ndarray, r: float, s: np.ndarray) -> float:
    """The features of the camera-frame circle ``cnm`` (radius ``r``) into ``s``; returns its smallest depth
    ``c_z - r sqrt(1 - n_z^2)``. Conic ``K`` of the cone through the circle (seed 001 eqs. (3)-(4)), moments from
    ``K`` (SPEC II.3)."""
    x0, y0, z0 = cnm[0, 0], cnm[0, 1], cnm[0, 2]
    al, be, ga = cnm[1, 0], cnm[1, 1], cnm[1, 2]
    delta = al * x0 + be * y0 + ga * z0
    a, b, cc = al / delta, be / delta, ga / delta
    lam = x0 * x0 + y0 * y0 + z0 * z0 - r * r
    K0 = a * a * lam + 1.0 - 2.0 * a * x0
    K1 = b * b * lam + 1.0 - 2.0 * b * y0
    K2 = a * b * lam - b * x0 - a * y0
    K3 = a * cc * lam - cc * x0 - a * z0
    K4 = b * cc * lam - cc * y0 - b * z0
    K5 = cc * cc * lam + 1.0 - 2.0 * cc * z0
    det = K0 * K1 - K2 * K2
    xg = (K2 * K4 - K1 * K3) / det
    yg = (K2 * K3 - K0 * K4) / det
    kappa = K0 * xg * xg + 2.0 * K2 * xg * yg + K1 * yg * yg - K5
    sc = kappa / (4.0 * det)
    s[0], s[1], s[2], s[3], s[4] = xg, yg, sc * K1, -sc * K2, sc * K0
    mz = cnm[2, 2]
    s[5], s[6] = cnm[2, 0] / mz, cnm[2, 1] / mz
    return z0 - r * math.sqrt(max(0.0, 1.0 - ga * ga))


@row
def keypoints_row(s: np.ndarray, kp: np.ndarray) -> None:
    """Centroid and the four bounding-box tangency points of the ellipse (``mu = 4 n``: the point of largest x is
    ``(xg + 2 sqrt(n20), yg + 2 n11 / sqrt(n20))``), then the marker (conventions, 'Key points')."""
    xg, yg, n11 = s[0], s[1], s[3]
    s20 = math.sqrt(max(s[2], 1e-300))
    s02 = math.sqrt(max(s[4], 1e-300))
    ax, ay = 2.0 * s20, 2.0 * n11 / s20
    bx, by = 2.0 * n11 / s02, 2.0 * s02
    kp[0, 0], kp[0, 1] = xg, yg
    kp[1, 0], kp[1, 1] = xg + ax, yg + ay
    kp[2, 0], kp[2, 1] = xg + -ax, yg + -ay
    kp[3, 0], kp[3, 1] = xg + bx, yg + by
    kp[4, 0], kp[4, 1] = xg + -bx, yg + -by
    kp[5, 0], kp[5, 1] = s[5], s[6]


@row
def facing_row(cnm: np.ndarray) -> bool:
    """The circle's face is seen from its front: ``c . n > 0`` (camera frame)."""
    return cnm[0, 0] * cnm[1, 0] + cnm[0, 1] * cnm[1, 1] + cnm[0, 2] * cnm[1, 2] > 0.0


@row
def hidden_row(C: np.ndarray, G: np.ndarray, boxes: np.ndarray, balls: np.ndarray, fr: np.ndarray, cor: np.ndarray,
               wk: np.ndarray) -> bool:
    """An obstacle meets the line of sight of the marker or of a point of the rim (the whole rim is visible when
    the face is: docs/conventions.md, 'Occlusion'); ``fr``, ``cor``, ``wk``: :func:`vs_gym.core.view.outline_hidden`'s
    workspaces."""
    if boxes.shape[0] + balls.shape[0] == 0:
        return False
    e0, e1, e2 = eye_of(C)
    if point_hidden(e0, e1, e2, G[6:9], boxes, balls):
        return True
    if not circle_frame(fr, e0, e1, e2, G[0], G[1], G[2], G[3], G[4], G[5], G[6] - G[0], G[7] - G[1],
                        G[8] - G[2]) > 0.0:
        return False
    return outline_hidden(fr, G[9], boxes, balls, -1, cor, wk)


@row
def view_one(i: int, cTo: np.ndarray, s_prev: np.ndarray, delta: np.ndarray, noisy: bool, quantize: bool,
             G: np.ndarray, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray, collide: bool,
             initial: np.ndarray, ext_code: np.ndarray, s_true: np.ndarray, kp_true: np.ndarray, s32: np.ndarray,
             s_obs: np.ndarray, kp_obs: np.ndarray, code: np.ndarray, margin: np.ndarray, altered: np.ndarray,
             cnm: np.ndarray, fr: np.ndarray, cor: np.ndarray, wk: np.ndarray) -> None:
    """Row ``i`` of :func:`view`; ``cnm (3, 3)``, ``fr``, ``cor``, ``wk`` workspaces (:func:`hidden_row`)."""
    C = cTo[i]
    camera_frame_row(C, G, cnm)
    front = features_row(cnm, G[9], s_true[i]) > cfg[6]
    if not front:
        keep_row(s_true[i], s_prev[i])
    elif quantize:
        quantize_row(s_true[i])
    keypoints_row(s_true[i], kp_true[i])
    facing = facing_row(cnm)
    hidden = front and facing and hidden_row(C, G, boxes, balls, fr, cor, wk)
    c, m = view_row(C, kp_true[i], front, facing, False, hidden, cfg, boxes, balls, collide, initial[i],
                    ext_code[i])
    code[i], margin[i] = c, m
    altered[i] = observe_row(s_true[i], delta[i], noisy, c, cfg[9], s32[i], s_obs[i])
    keypoints_row(s_obs[i], kp_obs[i])


@allocating
def view(cTo, s_prev, delta, noisy, quantize, G, cfg, boxes, balls, collide, initial, ext_code,
         s_true, kp_true, s32, s_obs, kp_obs, code, margin, altered) -> None:
    """The view of every row (:meth:`vs_gym.core.task.TaskCore.view`)."""
    view_rows(cTo, s_prev, delta, noisy, quantize, G, cfg, boxes, balls, collide, initial, ext_code, s_true,
              kp_true, s32, s_obs, kp_obs, code, margin, altered, np.empty((3, 3)), np.empty((5, 3)),
              np.empty((8, 4)), np.empty((OUTLINE_WS, 2)))


@kernel
def view_rows(cTo, s_prev, delta, noisy, quantize, G, cfg, boxes, balls, collide, initial, ext_code,
              s_true, kp_true, s32, s_obs, kp_obs, code, margin, altered, cnm, fr, cor, wk) -> None:
    """:func:`view` with its workspaces (:func:`view_one`)."""
    for i in range(cTo.shape[0]):
        view_one(i, cTo, s_prev, delta, noisy, quantize, G, cfg, boxes, balls, collide, initial,
                 ext_code, s_true, kp_true, s32, s_obs, kp_obs, code, margin, altered, cnm, fr, cor, wk)


@allocating
def accept(cTo: np.ndarray, G: np.ndarray, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray, collide: bool,
           cone: np.ndarray, ok: np.ndarray) -> None:
    """Start candidates that are visible with ``cfg``'s margin, collision-free and, when ``cone[3] > 0``, inside
    seed 000's admissible set."""
    accept_rows(cTo, G, cfg, boxes, balls, collide, cone, ok, np.empty(7), np.empty((6, 2)), np.empty((3, 3)),
                np.empty((5, 3)), np.empty((8, 4)), np.empty((OUTLINE_WS, 2)))


@kernel
def accept_rows(cTo: np.ndarray, G: np.ndarray, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray,
                collide: bool, cone: np.ndarray, ok: np.ndarray, s: np.ndarray, kp: np.ndarray, cnm: np.ndarray,
                fr: np.ndarray, cor: np.ndarray, wk: np.ndarray) -> None:
    """:func:`accept` with its workspaces."""
    for i in range(cTo.shape[0]):
        ok[i] = accept_row(cTo[i], G, cfg, boxes, balls, collide, cone, s, kp, cnm, fr, cor, wk)


@kernel
def accept_row(C: np.ndarray, G: np.ndarray, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray, collide: bool,
               cone: np.ndarray, s: np.ndarray, kp: np.ndarray, cnm: np.ndarray, fr: np.ndarray, cor: np.ndarray,
               wk: np.ndarray) -> bool:
    """One candidate of :func:`accept` (the admissible-set test, the cheaper, first); a kernel called by
    :func:`accept_rows` and :func:`sample_rows`, so that it is compiled once."""
    if cone[3] != 0.0 and not admissible_row(C, cone[0], cone[1], cone[2]):
        return False
    camera_frame_row(C, G, cnm)
    front = features_row(cnm, G[9], s) > cfg[6]
    keypoints_row(s, kp)
    facing = facing_row(cnm)
    hidden = front and facing and hidden_row(C, G, boxes, balls, fr, cor, wk)
    c, _ = view_row(C, kp, front, facing, False, hidden, cfg, boxes, balls, collide, False, 0)
    return c == 0


@allocating
def sample(bitgens: np.ndarray, rows: np.ndarray, layout: np.ndarray, mode: int, prm: np.ndarray, goal: np.ndarray,
           max_tries: int, G: np.ndarray, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray, collide: bool,
           cone: np.ndarray, out: np.ndarray, found: np.ndarray) -> None:
    """Each row's next start, sampled from its own generator (the sampling rule of :mod:`vs_gym.core.starts`)
    and accepted by :func:`accept_row`."""
    sample_rows(bitgens, rows, layout, mode, prm, goal, max_tries, G, cfg, boxes, balls, collide, cone, out, found,
                np.empty(layout.size), np.empty(6), np.empty((4, 4)), np.empty(6), np.empty((3, 3)),
                np.empty(7), np.empty((6, 2)), np.empty((3, 3)), np.empty((5, 3)), np.empty((8, 4)),
                np.empty((OUTLINE_WS, 2)))


@kernel
def sample_rows(bitgens: np.ndarray, rows: np.ndarray, layout: np.ndarray, mode: int, prm: np.ndarray,
                goal: np.ndarray, max_tries: int, G: np.ndarray, cfg: np.ndarray, boxes: np.ndarray,
                balls: np.ndarray, collide: bool, cone: np.ndarray, out: np.ndarray, found: np.ndarray,
                u: np.ndarray, c: np.ndarray, C: np.ndarray, p: np.ndarray, R: np.ndarray, s: np.ndarray,
                kp: np.ndarray, cnm: np.ndarray, fr: np.ndarray, cor: np.ndarray, wk: np.ndarray) -> None:
    """:func:`sample` with its workspaces."""
    for r in range(rows.shape[0]):
        found[r], tries = False, 0
        while not found[r] and tries < max_tries:
            draw_row(bitgens[rows[r]], u)
            for k in range(layout.shape[0]):
                if candidate_row(u, k, layout, mode, prm, goal, c, C, p, R):
                    tries += 1
                    if accept_row(C, G, cfg, boxes, balls, collide, cone, s, kp, cnm, fr, cor, wk):
                        found[r] = True
                        copy_pose(C, out[r])
                        break


@allocating
def project(cTo: np.ndarray, G: np.ndarray, s: np.ndarray, depth: np.ndarray, facing: np.ndarray) -> None:
    """Features ``(N, 7)``, smallest depths and facing flags of poses ``(N, 4, 4)``."""
    project_rows(cTo, G, s, depth, facing, np.empty((3, 3)))


@kernel
def project_rows(cTo: np.ndarray, G: np.ndarray, s: np.ndarray, depth: np.ndarray, facing: np.ndarray,
                 cnm: np.ndarray) -> None:
    """:func:`project` with its workspace ``cnm (3, 3)``."""
    for i in range(cTo.shape[0]):
        camera_frame_row(cTo[i], G, cnm)
        depth[i] = features_row(cnm, G[9], s[i])
        facing[i] = facing_row(cnm)


@kernel
def keypoints(s: np.ndarray, kp: np.ndarray) -> None:
    """Key points ``(N, 6, 2)`` of features ``(N, 7)``."""
    for i in range(s.shape[0]):
        keypoints_row(s[i], kp[i])
