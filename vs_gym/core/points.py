"""Point targets as kernels: ``s = (x1, y1, ..., xN, yN)``, ``x = X / Z``, ``y = Y / Z`` (SPEC I.1); planar faces
are facing when ``T . r3 > 0`` (SPEC I.2). Used by :class:`vs_gym.features.pointset.PointsFeature`."""

from __future__ import annotations

import numpy as np

from vs_gym.core.jit import allocating, kernel, row
from vs_gym.core.starts import candidate_row, copy_pose, draw_row
from vs_gym.core.view import admissible_row, eye_of, keep_row, observe_row, occluded_from, quantize_row, view_row


@row
def project_row(C: np.ndarray, P: np.ndarray, s: np.ndarray) -> float:
    """Write the features of the points ``P (k, 3)`` (target frame) at the pose ``C`` into ``s``; return the
    smallest depth."""
    depth = np.inf
    for j in range(P.shape[0]):
        x, y, z = P[j, 0], P[j, 1], P[j, 2]
        X = C[0, 0] * x + C[0, 1] * y + C[0, 2] * z + C[0, 3]
        Y = C[1, 0] * x + C[1, 1] * y + C[1, 2] * z + C[1, 3]
        Z = C[2, 0] * x + C[2, 1] * y + C[2, 2] * z + C[2, 3]
        s[2 * j] = X / Z
        s[2 * j + 1] = Y / Z
        if not Z >= depth:
            depth = Z
    return depth


@row
def keypoints_row(s: np.ndarray, kp: np.ndarray) -> None:
    """The key points of points are the points (conventions, 'Key points')."""
    for j in range(kp.shape[0]):
        kp[j, 0] = s[2 * j]
        kp[j, 1] = s[2 * j + 1]


@row
def facing_row(C: np.ndarray, planar: bool) -> bool:
    """A planar face is seen from its front when ``T . r3 > 0`` (SPEC I.2); other point sets always are."""
    return (not planar) or C[0, 3] * C[0, 2] + C[1, 3] * C[1, 2] + C[2, 3] * C[2, 2] > 0.0


@row
def hidden_row(C: np.ndarray, P: np.ndarray, boxes: np.ndarray, balls: np.ndarray) -> bool:
    """An obstacle meets the line of sight of a point (docs/conventions.md, 'Occlusion')."""
    if boxes.shape[0] + balls.shape[0] == 0:
        return False
    e0, e1, e2 = eye_of(C)
    return occluded_from(e0, e1, e2, P, boxes, balls)


@row
def view_one(i: int, cTo: np.ndarray, s_prev: np.ndarray, delta: np.ndarray, noisy: bool, quantize: bool,
             P: np.ndarray, planar: bool, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray, collide: bool,
             initial: np.ndarray, ext_code: np.ndarray, s_true: np.ndarray, kp_true: np.ndarray, s32: np.ndarray,
             s_obs: np.ndarray, kp_obs: np.ndarray, code: np.ndarray, margin: np.ndarray,
             altered: np.ndarray) -> None:
    """Row ``i`` of :func:`view` (the arguments are :meth:`vs_gym.core.task.TaskCore.view`'s)."""
    C = cTo[i]
    front = project_row(C, P, s_true[i]) > cfg[6]
    if not front:  # the target reaches the camera plane: the last observation stands
        keep_row(s_true[i], s_prev[i])
    elif quantize:
        quantize_row(s_true[i])
    keypoints_row(s_true[i], kp_true[i])
    facing = facing_row(C, planar)
    hidden = front and facing and hidden_row(C, P, boxes, balls)
    c, m = view_row(C, kp_true[i], front, facing, False, hidden, cfg, boxes, balls, collide, initial[i],
                    ext_code[i])
    code[i], margin[i] = c, m
    altered[i] = observe_row(s_true[i], delta[i], noisy, c, cfg[9], s32[i], s_obs[i])
    keypoints_row(s_obs[i], kp_obs[i])


@kernel
def view(cTo, s_prev, delta, noisy, quantize, P, planar, cfg, boxes, balls, collide, initial, ext_code,
         s_true, kp_true, s32, s_obs, kp_obs, code, margin, altered) -> None:
    """The view of every row (:meth:`vs_gym.core.task.TaskCore.view`)."""
    for i in range(cTo.shape[0]):
        view_one(i, cTo, s_prev, delta, noisy, quantize, P, planar, cfg, boxes, balls, collide, initial, ext_code,
                 s_true, kp_true, s32, s_obs, kp_obs, code, margin, altered)


@allocating
def accept(cTo: np.ndarray, P: np.ndarray, planar: bool, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray,
           collide: bool, cone: np.ndarray, ok: np.ndarray) -> None:
    """Start candidates that are visible with ``cfg``'s margin, collision-free (``collide``) and, when
    ``cone[3] > 0``, inside seed 000's admissible set ``(alpha, beta, d) = cone[:3]``."""
    accept_rows(cTo, P, planar, cfg, boxes, balls, collide, cone, ok, np.empty(2 * P.shape[0]),
                np.empty((P.shape[0], 2)))


@kernel
def accept_rows(cTo: np.ndarray, P: np.ndarray, planar: bool, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray,
                collide: bool, cone: np.ndarray, ok: np.ndarray, s: np.ndarray, kp: np.ndarray) -> None:
    """:func:`accept` with its workspaces ``s``, ``kp``."""
    for i in range(cTo.shape[0]):
        ok[i] = accept_row(cTo[i], P, planar, cfg, boxes, balls, collide, cone, s, kp)


@kernel
def accept_row(C: np.ndarray, P: np.ndarray, planar: bool, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray,
               collide: bool, cone: np.ndarray, s: np.ndarray, kp: np.ndarray) -> bool:
    """One candidate of :func:`accept`. The admissible-set test, far cheaper than the view, comes first (it
    rejects most candidates of the admissible tiers). A kernel called by :func:`accept_rows` and
    :func:`sample_rows`, so that it is compiled once."""
    if cone[3] != 0.0 and not admissible_row(C, cone[0], cone[1], cone[2]):
        return False
    front = project_row(C, P, s) > cfg[6]
    keypoints_row(s, kp)
    facing = facing_row(C, planar)
    hidden = front and facing and hidden_row(C, P, boxes, balls)
    c, _ = view_row(C, kp, front, facing, False, hidden, cfg, boxes, balls, collide, False, 0)
    return c == 0


@allocating
def sample(bitgens: np.ndarray, rows: np.ndarray, layout: np.ndarray, mode: int, prm: np.ndarray, goal: np.ndarray,
           max_tries: int, P: np.ndarray, planar: bool, cfg: np.ndarray, boxes: np.ndarray, balls: np.ndarray,
           collide: bool, cone: np.ndarray, out: np.ndarray, found: np.ndarray) -> None:
    """Each row's next start, sampled from its own generator (the sampling rule of :mod:`vs_gym.core.starts`)
    and accepted by :func:`accept_row`."""
    sample_rows(bitgens, rows, layout, mode, prm, goal, max_tries, P, planar, cfg, boxes, balls, collide, cone,
                out, found, np.empty(layout.size), np.empty(6), np.empty((4, 4)), np.empty(6), np.empty((3, 3)),
                np.empty(2 * P.shape[0]), np.empty((P.shape[0], 2)))


@kernel
def sample_rows(bitgens: np.ndarray, rows: np.ndarray, layout: np.ndarray, mode: int, prm: np.ndarray,
                goal: np.ndarray, max_tries: int, P: np.ndarray, planar: bool, cfg: np.ndarray, boxes: np.ndarray,
                balls: np.ndarray, collide: bool, cone: np.ndarray, out: np.ndarray, found: np.ndarray,
                u: np.ndarray, c: np.ndarray, C: np.ndarray, p: np.ndarray, R: np.ndarray, s: np.ndarray,
                kp: np.ndarray) -> None:
    """:func:`sample` with its workspaces."""
    for r in range(rows.shape[0]):
        found[r], tries = False, 0
        while not found[r] and tries < max_tries:
            draw_row(bitgens[rows[r]], u)
            for k in range(layout.shape[0]):
                if candidate_row(u, k, layout, mode, prm, goal, c, C, p, R):
                    tries += 1
                    if accept_row(C, P, planar, cfg, boxes, balls, collide, cone, s, kp):
                        found[r] = True
                        copy_pose(C, out[r])
                        break


@kernel
def project(cTo: np.ndarray, P: np.ndarray, s: np.ndarray, depth: np.ndarray) -> None:
    """Features ``s (N, 2k)`` and smallest depths ``(N,)`` of poses ``(N, 4, 4)``."""
    for i in range(cTo.shape[0]):
        depth[i] = project_row(cTo[i], P, s[i])


@kernel
def keypoints(s: np.ndarray, kp: np.ndarray) -> None:
    """Key points ``(N, k, 2)`` of features ``(N, 2k)``."""
    for i in range(s.shape[0]):
        keypoints_row(s[i], kp[i])
