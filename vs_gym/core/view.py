"""The checks of a view shared by every target kind, as row functions (the termination reasons they give:
docs/cli.md, 'Observation, reset options, info').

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

from vs_gym.core.jit import kernel, row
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
def point_hidden(e0: float, e1: float, e2: float, p: np.ndarray, boxes: np.ndarray, balls: np.ndarray) -> bool:
    """An obstacle meets the open line of sight from the camera centre ``(e0, e1, e2)`` to the point ``p`` (target
    frame; exact segment tests, docs/conventions.md, 'Occlusion')."""
    for b in range(boxes.shape[0]):
        if hits_box(e0, e1, e2, p, boxes[b]):
            return True
    for b in range(balls.shape[0]):
        if hits_ball(e0, e1, e2, p, balls[b]):
            return True
    return False


@row
def occluded_from(e0: float, e1: float, e2: float, samples: np.ndarray, boxes: np.ndarray,
                  balls: np.ndarray) -> bool:
    """An obstacle lies between the camera centre ``(e0, e1, e2)`` and one of the points ``samples`` (target
    frame)."""
    for j in range(samples.shape[0]):
        if point_hidden(e0, e1, e2, samples[j], boxes, balls):
            return True
    return False


#: rows of the workspace ``wk`` of :func:`outline_hidden` (projected vertices, then their hull)
OUTLINE_WS = 104
#: the plane that clips a box's part between the eye and the outline's plane lies this fraction of the eye's
#: height below the eye (points above it project beyond ~1e6 outline radii: outside the outline)
_EYE_CLIP = 1e-6
#: arcs of an outline shorter than this (radians) may go unnoticed behind a ball (the bisection's end)
ARC_TOL = 1e-9


@row
def _hull_dist2(wk: np.ndarray, m: int) -> float:
    """Squared distance from the origin to the convex hull of the 2-D points ``wk[:m]`` (0 inside); sorts them and
    writes the hull to ``wk[40:]`` (Andrew's monotone chain)."""
    for i in range(1, m):  # insertion sort by (x, y)
        x, y = wk[i, 0], wk[i, 1]
        j = i - 1
        while j >= 0 and (wk[j, 0] > x or (wk[j, 0] == x and wk[j, 1] > y)):
            wk[j + 1, 0], wk[j + 1, 1] = wk[j, 0], wk[j, 1]
            j -= 1
        wk[j + 1, 0], wk[j + 1, 1] = x, y
    h = 40
    k = 0
    for pass_ in range(2):
        lo = k
        for ii in range(m):
            i = ii if pass_ == 0 else m - 1 - ii
            x, y = wk[i, 0], wk[i, 1]
            while k >= lo + 2:
                ax, ay = wk[h + k - 2, 0], wk[h + k - 2, 1]
                bx, by = wk[h + k - 1, 0], wk[h + k - 1, 1]
                if (bx - ax) * (y - ay) - (by - ay) * (x - ax) <= 0.0:
                    k -= 1
                else:
                    break
            wk[h + k, 0], wk[h + k, 1] = x, y
            k += 1
        k -= 1  # the last point of a chain is the first of the other
    if k < 1:
        k = 1
    inside = k >= 3
    best = math.inf
    for i in range(k):
        ax, ay = wk[h + i, 0], wk[h + i, 1]
        j = i + 1 if i + 1 < k else 0
        bx, by = wk[h + j, 0], wk[h + j, 1]
        dx, dy = bx - ax, by - ay
        if dx * (-ay) - dy * (-ax) < 0.0:  # the origin right of a counter-clockwise edge: outside
            inside = False
        dd = dx * dx + dy * dy
        t = 0.0 if dd == 0.0 else min(max(-(ax * dx + ay * dy) / dd, 0.0), 1.0)
        qx, qy = ax + t * dx, ay + t * dy
        best = min(best, qx * qx + qy * qy)
    return 0.0 if inside else best


@row
def _project_to(fr: np.ndarray, he: float, x0: float, x1: float, x2: float, hk: float, wk: np.ndarray,
                m: int) -> float:
    """Write to ``wk[m]`` the in-plane coordinates of the point ``x`` (height ``hk`` above the circle's plane)
    projected from the eye (height ``he``) onto that plane; return their squared norm."""
    g = he / (he - hk)  # the ray from the eye through x meets the plane at e + g (x - e)
    p0 = fr[0, 0] + g * (x0 - fr[0, 0]) - fr[1, 0]
    p1 = fr[0, 1] + g * (x1 - fr[0, 1]) - fr[1, 1]
    p2 = fr[0, 2] + g * (x2 - fr[0, 2]) - fr[1, 2]
    u = p0 * fr[2, 0] + p1 * fr[2, 1] + p2 * fr[2, 2]
    v = p0 * fr[3, 0] + p1 * fr[3, 1] + p2 * fr[3, 2]
    wk[m, 0], wk[m, 1] = u, v
    return u * u + v * v


@row
def _box_hides(fr: np.ndarray, r: float, box: np.ndarray, cor: np.ndarray, wk: np.ndarray) -> bool:
    """The box meets a line of sight from the eye ``fr[0]`` to the circle (centre ``fr[1]``, orthonormal in-plane
    axes ``fr[2]``, ``fr[3]``, normal ``fr[4]`` towards the eye, radius ``r``): the part of the box between the
    eye's height and the circle's plane, projected from the eye onto that plane (a convex polygon), meets the
    circle, i.e. its distance to the centre is <= r <= its farthest vertex's (docs/conventions.md, 'Occlusion')."""
    he = (fr[0, 0] - fr[1, 0]) * fr[4, 0] + (fr[0, 1] - fr[1, 1]) * fr[4, 1] + (fr[0, 2] - fr[1, 2]) * fr[4, 2]
    top = he * (1.0 - _EYE_CLIP)
    lo_h, hi_h = math.inf, -math.inf
    for k in range(8):
        for a in range(3):
            sgn = 1.0 if (k >> a) & 1 else -1.0
            cor[k, a] = box[a] + sgn * box[3 + a]
        cor[k, 3] = ((cor[k, 0] - fr[1, 0]) * fr[4, 0] + (cor[k, 1] - fr[1, 1]) * fr[4, 1]
                     + (cor[k, 2] - fr[1, 2]) * fr[4, 2])
        lo_h, hi_h = min(lo_h, cor[k, 3]), max(hi_h, cor[k, 3])
    if hi_h <= 0.0 or lo_h >= he:
        return False
    m = 0
    far2 = 0.0
    r2 = r * r
    for k in range(8):  # the box's corners between the two planes
        if 0.0 <= cor[k, 3] <= top:
            far2 = max(far2, _project_to(fr, he, cor[k, 0], cor[k, 1], cor[k, 2], cor[k, 3], wk, m))
            m += 1
    for a in range(8):  # its edges' crossings of the two planes
        for bit in (1, 2, 4):
            if a & bit:
                continue
            b = a | bit
            ha, hb = cor[a, 3], cor[b, 3]
            for lev in (0.0, top):
                if (ha - lev) * (hb - lev) < 0.0:
                    s = (lev - ha) / (hb - ha)
                    far2 = max(far2, _project_to(fr, he, cor[a, 0] + s * (cor[b, 0] - cor[a, 0]),
                                                 cor[a, 1] + s * (cor[b, 1] - cor[a, 1]),
                                                 cor[a, 2] + s * (cor[b, 2] - cor[a, 2]), lev, wk, m))
                    m += 1
    if hi_h > top:  # the box reaches the eye's height: part of it projects beyond any circle
        far2 = math.inf
    if m == 0 or not far2 > r2:
        return False
    return _hull_dist2(wk, m) < r2


@row
def _ball_gap(fr: np.ndarray, r: float, ball: np.ndarray, th: float) -> float:
    """Distance from the ball's centre to the segment from the eye to the circle's point at angle ``th``, less the
    ball's radius (negative: the line of sight enters the ball)."""
    ct, st = math.cos(th), math.sin(th)
    d0 = fr[1, 0] + r * (ct * fr[2, 0] + st * fr[3, 0]) - fr[0, 0]
    d1 = fr[1, 1] + r * (ct * fr[2, 1] + st * fr[3, 1]) - fr[0, 1]
    d2 = fr[1, 2] + r * (ct * fr[2, 2] + st * fr[3, 2]) - fr[0, 2]
    a0, a1, a2 = ball[0] - fr[0, 0], ball[1] - fr[0, 1], ball[2] - fr[0, 2]
    t = min(max((a0 * d0 + a1 * d1 + a2 * d2) / (d0 * d0 + d1 * d1 + d2 * d2), 0.0), 1.0)
    q0, q1, q2 = a0 - t * d0, a1 - t * d1, a2 - t * d2
    return math.sqrt(q0 * q0 + q1 * q1 + q2 * q2) - ball[3]


@row
def _ball_hides(fr: np.ndarray, r: float, ball: np.ndarray, stack: np.ndarray) -> bool:
    """The ball meets a line of sight from the eye to the circle (the frame of :func:`_box_hides`): the gap of
    :func:`_ball_gap` is negative somewhere. Branch and bound over the angle: the gap is ``r``-Lipschitz in it (a
    segment's points move by at most ``r dth``), so an interval whose end gaps ``g_a``, ``g_b`` satisfy
    ``(g_a + g_b) / 2 >= r (b - a) / 2`` holds no hit; others are halved down to :data:`ARC_TOL`."""
    a0, a1, a2 = ball[0] - fr[0, 0], ball[1] - fr[0, 1], ball[2] - fr[0, 2]
    c0, c1, c2 = fr[1, 0] - fr[0, 0], fr[1, 1] - fr[0, 1], fr[1, 2] - fr[0, 2]
    reach = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2) + r  # every segment lies in the ball of this radius at the eye
    if math.sqrt(a0 * a0 + a1 * a1 + a2 * a2) - ball[3] >= reach:
        return False
    n0 = 16
    step = 2.0 * math.pi / n0
    g_first = _ball_gap(fr, r, ball, 0.0)
    if g_first < 0.0:
        return True
    ga = g_first
    for i in range(n0):
        a = i * step
        b = a + step
        gb = g_first if i == n0 - 1 else _ball_gap(fr, r, ball, b)
        if gb < 0.0:
            return True
        stack[0, 0], stack[0, 1], stack[0, 2], stack[0, 3] = a, ga, b, gb
        top = 1
        while top > 0:
            top -= 1
            lo, glo, hi, ghi = stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3]
            if 0.5 * (glo + ghi) >= 0.5 * r * (hi - lo) or hi - lo < ARC_TOL or top + 2 > stack.shape[0]:
                continue
            mid = 0.5 * (lo + hi)
            gm = _ball_gap(fr, r, ball, mid)
            if gm < 0.0:
                return True
            stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3] = mid, gm, hi, ghi
            stack[top + 1, 0], stack[top + 1, 1], stack[top + 1, 2], stack[top + 1, 3] = lo, glo, mid, gm
            top += 2
        ga = gb
    return False


@row
def circle_frame(fr: np.ndarray, e0: float, e1: float, e2: float, c0: float, c1: float, c2: float, n0: float,
                 n1: float, n2: float, a0: float, a1: float, a2: float) -> float:
    """Fill ``fr (5, 3)`` for :func:`outline_hidden`: the eye, the circle's centre, two in-plane unit axes (the
    first along ``a`` less its normal part), the unit normal ``n`` turned towards the eye; returns the eye's height
    above the plane (<= 0: the eye is not on the normal's side)."""
    nn = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    n0, n1, n2 = n0 / nn, n1 / nn, n2 / nn
    he = (e0 - c0) * n0 + (e1 - c1) * n1 + (e2 - c2) * n2
    if he < 0.0:
        n0, n1, n2, he = -n0, -n1, -n2, -he
    k = a0 * n0 + a1 * n1 + a2 * n2
    a0, a1, a2 = a0 - k * n0, a1 - k * n1, a2 - k * n2
    na = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    a0, a1, a2 = a0 / na, a1 / na, a2 / na
    fr[0, 0], fr[0, 1], fr[0, 2] = e0, e1, e2
    fr[1, 0], fr[1, 1], fr[1, 2] = c0, c1, c2
    fr[2, 0], fr[2, 1], fr[2, 2] = a0, a1, a2
    fr[3, 0], fr[3, 1], fr[3, 2] = n1 * a2 - n2 * a1, n2 * a0 - n0 * a2, n0 * a1 - n1 * a0
    fr[4, 0], fr[4, 1], fr[4, 2] = n0, n1, n2
    return he


#: a separating plane must clear the cone's hull by this fraction of the frame's size for :func:`_apart` to skip
#: the exact test (far above the exact tests' rounding, so that no decision of theirs changes)
_APART_TOL = 1e-9


@row
def _apart(fr: np.ndarray, r: float, he: float, eu: float, ev: float, q0: float, q1: float, q2: float, h0: float,
           h1: float, h2: float, rho: float, tol: float) -> bool:
    """A plane separates the obstacle (centre ``q``, the box of half extents ``h`` grown by the ball of radius
    ``rho``: a box with ``rho = 0``, a ball with ``h = 0``) from ``H``, the convex hull of the eye and the disc of the
    circle (frame of :func:`_box_hides`; ``he`` the eye's height, ``(eu, ev)`` its in-plane coordinates), with room
    ``tol`` to spare. Every line of sight from the eye to the circle lies in ``H``: an obstacle apart from ``H``
    hides nothing, and the exact tests need not run (a conservative rejection; the room keeps it clear of their
    rounding). The obstacle's support along a unit ``a`` is ``a . q + sum_k |a_k| h_k + rho``. Planes tried:

    * the circle's plane and the plane parallel to it through the eye (``H`` spans heights ``[0, he]``);
    * the coordinate planes (``H``'s extent along axis ``k``: the eye's coordinate and the disc's, ``c_k +- r
      sqrt(1 - n_k^2)``);
    * the plane through the eye and the circle's tangent at an angle ``th`` (any angle is sound; the one towards
      the obstacle's spine as seen from the eye separates most): it holds the eye and the tangent line, and the disc
      lies on one side of that line in its plane, so ``H`` lies on one side of the plane. In the frame ``(u, v,
      n)`` at the centre, its outward normal is ``(he cos th, he sin th, r - eu cos th - ev sin th)`` and ``H``'s
      support along it is ``he r``."""
    d0, d1, d2 = q0 - fr[1, 0], q1 - fr[1, 1], q2 - fr[1, 2]
    # the height axis
    n0, n1, n2 = fr[4, 0], fr[4, 1], fr[4, 2]
    ext = abs(n0) * h0 + abs(n1) * h1 + abs(n2) * h2 + rho
    qh = d0 * n0 + d1 * n1 + d2 * n2
    if qh + ext <= -tol or qh - ext >= he + tol:
        return True
    # the coordinate axes
    for k in range(3):
        nk = fr[4, k]
        sk = r * math.sqrt(max(0.0, 1.0 - nk * nk))
        lo, hi = min(fr[0, k], fr[1, k] - sk), max(fr[0, k], fr[1, k] + sk)
        qk = q0 if k == 0 else (q1 if k == 1 else q2)
        hk = h0 if k == 0 else (h1 if k == 1 else h2)
        if qk + hk + rho <= lo - tol or qk - hk - rho >= hi + tol:
            return True
    # the tangent plane towards the obstacle as seen from the eye: the point nearest the centre of its spine (the
    # segment along the box's longest axis; its centre for a ball) projected from the eye onto the circle's plane
    qu = d0 * fr[2, 0] + d1 * fr[2, 1] + d2 * fr[2, 2]
    qv = d0 * fr[3, 0] + d1 * fr[3, 1] + d2 * fr[3, 2]
    k = 0 if h0 >= h1 and h0 >= h2 else (1 if h1 >= h2 else 2)
    hk = h0 if k == 0 else (h1 if k == 1 else h2)
    su, sv, sh = hk * fr[2, k], hk * fr[3, k], hk * fr[4, k]
    if qh + abs(sh) < he:
        g = he / (he - qh - sh)
        pu, pv = eu + g * (qu + su - eu), ev + g * (qv + sv - ev)
        g = he / (he - qh + sh)
        tu, tv = eu + g * (qu - su - eu) - pu, ev + g * (qv - sv - ev) - pv
        tt = tu * tu + tv * tv
        s = 0.0 if not tt > 0.0 else min(max(-(pu * tu + pv * tv) / tt, 0.0), 1.0)
        pu, pv = pu + s * tu, pv + s * tv
    else:
        pu, pv = qu - eu, qv - ev
    pn = math.sqrt(pu * pu + pv * pv)
    if not pn > 0.0:
        return False
    ct, st = pu / pn, pv / pn
    au, av, an = he * ct, he * st, r - eu * ct - ev * st
    na = math.sqrt(au * au + av * av + an * an)
    a0 = au * fr[2, 0] + av * fr[3, 0] + an * n0
    a1 = au * fr[2, 1] + av * fr[3, 1] + an * n1
    a2 = au * fr[2, 2] + av * fr[3, 2] + an * n2
    low = a0 * d0 + a1 * d1 + a2 * d2 - (abs(a0) * h0 + abs(a1) * h1 + abs(a2) * h2) - rho * na
    return low >= he * r + tol * na


@kernel
def outline_hidden(fr: np.ndarray, r: float, boxes: np.ndarray, balls: np.ndarray, skip: int, cor: np.ndarray,
                   wk: np.ndarray) -> bool:
    """Some line of sight from the eye ``fr[0]`` to the circle ``(fr[1:], r)`` (frame of :func:`_box_hides`) meets
    one of the boxes or balls (ball ``skip`` left out: the outline's own; -1 for none). ``cor (8, 4)``, ``wk
    (OUTLINE_WS, 2)`` workspaces (``wk`` also the bisection's stack). An obstacle that a plane keeps apart from the
    lines of sight (:func:`_apart`) is skipped before the exact test."""
    w0, w1, w2 = fr[0, 0] - fr[1, 0], fr[0, 1] - fr[1, 1], fr[0, 2] - fr[1, 2]
    he = w0 * fr[4, 0] + w1 * fr[4, 1] + w2 * fr[4, 2]
    eu = w0 * fr[2, 0] + w1 * fr[2, 1] + w2 * fr[2, 2]
    ev = w0 * fr[3, 0] + w1 * fr[3, 1] + w2 * fr[3, 2]
    tol = _APART_TOL * (math.sqrt(w0 * w0 + w1 * w1 + w2 * w2) + r)
    for b in range(boxes.shape[0]):
        bx = boxes[b]
        if _apart(fr, r, he, eu, ev, bx[0], bx[1], bx[2], bx[3], bx[4], bx[5], 0.0, tol):
            continue
        if _box_hides(fr, r, bx, cor, wk):
            return True
    for b in range(balls.shape[0]):
        if b == skip:
            continue
        bl = balls[b]
        if _apart(fr, r, he, eu, ev, bl[0], bl[1], bl[2], 0.0, 0.0, 0.0, bl[3], tol):
            continue
        if _ball_hides(fr, r, bl, wk.reshape(-1, 4)):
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
def view_row(C: np.ndarray, kp: np.ndarray, front: bool, facing: bool, mutual: bool, hidden: bool,
             cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray, collide: bool, initial: bool,
             ext_code: int) -> tuple[int, float]:
    """``(code, margin_px)`` of one view; the first failed check wins: a plant's own code ``ext_code`` (e.g. the
    arm's collision), the camera ball's collision (``collide``; never at a reset), in front of the camera and
    inside the image with ``margin_px``, facing, self-occlusion (``mutual``), occlusion by obstacles (``hidden``: the
    kind's exact test, docs/conventions.md, 'Occlusion')."""
    margin = min_margin_row(kp, cfg) if front else -math.inf
    code = NONE
    if not front or margin < cfg[7]:
        code = FOV
    elif not facing:
        code = SELF_OCCLUSION
    elif mutual:
        code = OCCLUSION
    elif hidden:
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
def keep_row(s: np.ndarray, s_last: np.ndarray) -> None:
    """Copy ``s_last`` into ``s`` element by element (a slice copy would allocate): where the target reaches the
    camera plane, a kind's view keeps the last observation."""
    for j in range(s.shape[0]):
        s[j] = s_last[j]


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
