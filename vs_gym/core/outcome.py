"""What a view means for the task: error to the goal, the success hold, reward, termination and the pose error,
for every row (docs/conventions.md, 'Success test', 'Reward').

``ocfg`` layout (:data:`OCFG_FIELDS`): focal lengths, the success threshold (px), the hold length (steps), dense
(1) or sparse (0) reward, the dense reward's scale (px), the failure penalty, and the settle bounds of success v2
(camera-centre distance in m, rotation angle in rad, from the hold's first pose).
"""

from __future__ import annotations

import math

import numpy as np

from vs_gym.core.jit import kernel, row
from vs_gym.core.reasons import NONE, SUCCESS
from vs_gym.core.se3 import pose_error_row

#: the entries of ``ocfg``, in order
OCFG_FIELDS = ("fx", "fy", "success_threshold_px", "success_hold_steps", "dense", "reward_scale_px",
               "failure_penalty", "success_settle_m", "success_settle_rad")


@row
def error_row(kp: np.ndarray, goal_kp: np.ndarray, fx: float, fy: float) -> float:
    """Largest pixel distance between corresponding key points (conventions, 'Key points')."""
    worst = 0.0
    for j in range(kp.shape[0]):
        dx = (kp[j, 0] - goal_kp[j, 0]) * fx
        dy = (kp[j, 1] - goal_kp[j, 1]) * fy
        d = dx * dx + dy * dy
        if d > worst or d != d:
            worst = d
            if d != d:
                break
    return math.sqrt(worst)


@row
def settled_row(C: np.ndarray, A: np.ndarray, settle_m: float, settle_rad: float) -> bool:
    """Whether pose ``C`` is within ``settle_m`` (camera centres ``-R^T t``, target frame) and ``settle_rad``
    (angle of ``R_C R_A^T``) of the anchor pose ``A`` (docs/conventions.md, 'Success test')."""
    d2 = 0.0
    for c in range(3):
        pc = -(C[0, c] * C[0, 3] + C[1, c] * C[1, 3] + C[2, c] * C[2, 3])
        pa = -(A[0, c] * A[0, 3] + A[1, c] * A[1, 3] + A[2, c] * A[2, 3])
        d2 += (pc - pa) * (pc - pa)
    if d2 > settle_m * settle_m:
        return False
    tr = 0.0
    for r in range(3):
        for c in range(3):
            tr += C[r, c] * A[r, c]
    # angle <= settle_rad  <=>  cos(angle) = (tr - 1) / 2 >= cos(settle_rad)
    return 0.5 * (tr - 1.0) >= math.cos(settle_rad)


@row
def reward_of(err_px: float, failed: bool, ocfg: np.ndarray) -> float:
    """Dense ``-min(err / scale, 1)`` or sparse ``-1`` until inside the threshold, minus the failure penalty
    (:meth:`vs_gym.env.VisualServoEnv.compute_reward`)."""
    if ocfg[4] > 0.0:
        r = -min(err_px / ocfg[5], 1.0)
    else:
        r = -1.0 if err_px >= ocfg[2] else -0.0
    return r - ocfg[6] if failed else r


@row
def outcome_row(i: int, cTo: np.ndarray, s_true: np.ndarray, s_obs: np.ndarray, kp_true: np.ndarray,
                kp_obs: np.ndarray, altered: np.ndarray, code: np.ndarray, initial: np.ndarray, hold: np.ndarray,
                anchor: np.ndarray, goal_kp: np.ndarray, ocfg: np.ndarray, g_center: np.ndarray, g_R: np.ndarray,
                feat_scale: np.ndarray, feat_offset: np.ndarray, err_true: np.ndarray, px_true: np.ndarray,
                px_obs: np.ndarray, reward: np.ndarray, terminated: np.ndarray, success: np.ndarray,
                pose_m: np.ndarray, pose_rad: np.ndarray) -> None:
    """Row ``i``: ``err_true`` on the true features' key points; the hold grows while the view is clean,
    ``err_true < threshold`` (not at a reset) and the pose stays settled near the hold's first pose ``anchor[i]``
    (a pose outside the settle bounds starts a new hold from itself), success when it reaches
    ``success_hold_steps`` (code SUCCESS; success v2, docs/conventions.md 'Success test');
    ``terminated`` for any code but at a reset; the reward on the observed features (0 at a reset); the features in
    pixels (``s_px = scale s + offset``); the pose error. ``code`` and ``hold`` are updated in place."""
    fx, fy, thr, hold_steps = ocfg[0], ocfg[1], ocfg[2], ocfg[3]
    e = error_row(kp_true[i], goal_kp, fx, fy)
    err_true[i] = e
    for j in range(s_true.shape[1]):
        px_true[i, j] = s_true[i, j] * feat_scale[j] + feat_offset[j]
        px_obs[i, j] = s_obs[i, j] * feat_scale[j] + feat_offset[j] if altered[i] else px_true[i, j]
    c = code[i]
    if c == NONE and e < thr and not initial[i]:
        if hold[i] > 0 and settled_row(cTo[i], anchor[i], ocfg[7], ocfg[8]):
            hold[i] += 1
        else:  # a new hold, anchored at this pose
            hold[i] = 1
            for r in range(4):
                for q in range(4):
                    anchor[i, r, q] = cTo[i, r, q]
    else:
        hold[i] = 0
    ok = hold[i] >= hold_steps
    if ok:
        c = SUCCESS
    success[i] = ok
    code[i] = c
    term = c != NONE and not initial[i]
    terminated[i] = term
    if initial[i]:
        reward[i] = 0.0
    else:
        e_obs = error_row(kp_obs[i], goal_kp, fx, fy) if altered[i] else e
        reward[i] = reward_of(e_obs, term and c != SUCCESS, ocfg)
    pose_m[i], pose_rad[i] = pose_error_row(cTo[i], g_center, g_R)


@kernel
def outcome(cTo, s_true, s_obs, kp_true, kp_obs, altered, code, initial, hold, anchor, goal_kp, ocfg, g_center,
            g_R, feat_scale, feat_offset, err_true, px_true, px_obs, reward, terminated, success, pose_m,
            pose_rad) -> None:
    """:func:`outcome_row` for every row."""
    for i in range(cTo.shape[0]):
        outcome_row(i, cTo, s_true, s_obs, kp_true, kp_obs, altered, code, initial, hold, anchor, goal_kp, ocfg,
                    g_center, g_R, feat_scale, feat_offset, err_true, px_true, px_obs, reward, terminated, success,
                    pose_m, pose_rad)
