"""Position-based visual servoing (PBVS) and the pose-from-image estimators it and IBVS use.

Pose from the image (only the observation and ``env.unwrapped.model`` are read):

* points: :func:`baselines.pose.pose_from_normalized_points` (IPPE), else the private ``cv2.solvePnP`` with
  ``SOLVEPNP_IPPE`` for coplanar points (``SQPNP`` otherwise), in normalised
  coordinates (``K = I``); of the two IPPE solutions the one with the smaller reprojection error is kept, and the one
  closer to the previous estimate when both fit.
* spheres: every sphere's centre follows in closed form from its ``(xg, yg, a)`` and known radius (see
  :func:`sphere_centers_from_features`), the pose from the three centres by absolute orientation (Kabsch), then a
  few virtual-visual-servoing (VVS) iterations polish it.
* circle with a marked point: ellipse + marker is produced by two poses (the circle-pose ambiguity, SPEC II.6
  caveat). Both are found at the first image (:func:`baselines.vvs.circle_pose_candidates`, else VVS from the goal
  and tilted copies of it) and tracked by VVS warm starts; the twist the policy commands predicts the next image of
  each, and the branch with the smaller (exponentially forgotten) misprediction is used (:class:`PoseEstimator`).
  The branches merge near a frontal view (the goal), so the twin is re-added from the analytic pair
  (:func:`baselines.vvs.circle_poses_from_image`) whenever one is left: under image noise a tracker that kept
  one branch would slip onto the mirrored one there, and PBVS on the mirrored pose drives the camera away.

Control law: Chaumette & Hutchinson (2006), section V-B, the variant ``s = (c*t_c, theta u)`` with
``c*T_c = cTo* . (cTo)^-1``:

    ``v = -lambda R^T c*t_c``,  ``w = -lambda theta u``   (``R = c*R_c``, ``theta u = log(c*R_c)``).

In the goal frame the camera origin then moves as ``d/dt c*t_c = R v = -lambda c*t_c``: a straight line to the
goal, with the rotation decaying exponentially about the fixed axis ``u``.
"""

from __future__ import annotations

from typing import Any

import cv2
import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from baselines.base import Array, BasePolicy
from baselines.pose import pose_from_normalized_points
from baselines.vvs import circle_pose_candidates, circle_poses_from_image, virtual_visual_servoing
from vs_gym.geometry import exp_se3, inv_pose, make_pose, pose_distance, rot_log
from vs_gym.targets import CircleTarget, PointsTarget, SpheresTarget

# ---------------------------------------------------------------------------------------------- pure mathematics


def pbvs_twist(cTo: ArrayLike, goal_cTo: ArrayLike, gain: float) -> Array:
    """Straight-line PBVS twist (Chaumette & Hutchinson 2006, ``e = (c*t_c, theta u)``): ``(v, w)`` camera frame."""
    cTo = np.asarray(cTo, dtype=float)
    gTc = np.asarray(goal_cTo, dtype=float) @ inv_pose(cTo)
    R, t = gTc[:3, :3], gTc[:3, 3]
    return np.concatenate([-gain * (R.T @ t), -gain * rot_log(R)])


def sphere_centers_from_features(s: ArrayLike, radii: ArrayLike) -> Array:
    """Camera-frame sphere centres ``(k, 3)`` from ``s = [xg, yg, a]*k`` (exact for ``a = (n20 + n02) / 2``).

    With ``D = z0^2 - r^2`` the sphere image (SPEC II.4) has ``xg = x0 z0 / D``, ``yg = y0 z0 / D`` and
    ``8 a / r^2 = rho^2 / z0^2 + 2 / D`` (``rho^2 = xg^2 + yg^2``), a quadratic in ``u = z0^2`` whose root
    ``u > r^2`` is the depth.
    """
    blk = np.asarray(s, dtype=float).reshape(-1, 3)
    r2 = np.asarray(radii, dtype=float) ** 2
    X, Y, a = blk[:, 0], blk[:, 1], np.maximum(blk[:, 2], 1e-300)
    rho2 = X * X + Y * Y
    k = 8.0 * a / r2
    b = k * r2 + rho2 + 2.0
    u = (b + np.sqrt(np.maximum(b * b - 4.0 * k * rho2 * r2, 0.0))) / (2.0 * k)
    z0 = np.sqrt(u)
    d = (u - r2) / z0
    return np.column_stack([X * d, Y * d, z0])


def absolute_orientation(p_o: ArrayLike, p_c: ArrayLike) -> Array:
    """Least-squares rigid ``cTo`` with ``p_c ~ R p_o + t`` (Kabsch / Horn, det-corrected SVD)."""
    p_o, p_c = np.asarray(p_o, dtype=float), np.asarray(p_c, dtype=float)
    mo, mc = p_o.mean(axis=0), p_c.mean(axis=0)
    H = (p_o - mo).T @ (p_c - mc)
    U, _, Vt = np.linalg.svd(H)
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(Vt.T @ U.T)) or 1.0])
    R = Vt.T @ D @ U.T
    return make_pose(R, mc - R @ mo)


def pnp_points(points_o: ArrayLike, xy: ArrayLike, prior: ArrayLike | None = None) -> Array | None:
    """``cTo`` of a point target from normalised image points (PnP; IPPE for coplanar points)."""
    P = np.ascontiguousarray(np.asarray(points_o, dtype=np.float64))
    q = np.ascontiguousarray(np.asarray(xy, dtype=np.float64).reshape(-1, 1, 2))
    K = np.eye(3)
    coplanar = bool(np.allclose(P[:, 2], 0.0)) and len(P) >= 4
    cands: list[Array] = []
    errs: Any = []
    # IPPE returns NaN on rare exact inputs (seen with OpenCV 5.1): fall back to SQPnP then
    for flag in (cv2.SOLVEPNP_IPPE, cv2.SOLVEPNP_SQPNP) if coplanar else (cv2.SOLVEPNP_SQPNP,):
        try:
            n, rvecs, tvecs, errs = cv2.solvePnPGeneric(P, q, K, None, flags=flag)
        except cv2.error:
            continue
        cands = [make_pose(cv2.Rodrigues(r)[0], t.ravel()) for r, t in zip(rvecs, tvecs)][: int(n)]
        if cands and all(np.all(np.isfinite(c)) for c in cands):
            break
        cands = []
    if not cands:
        return None
    errs = np.asarray(errs, dtype=float).ravel()
    if errs.shape != (len(cands),) or not np.all(np.isfinite(errs)):
        errs = np.zeros(len(cands))
    best = int(np.argmin(errs))
    if prior is not None and len(cands) > 1:
        # both fit the image equally well (noise level): keep the branch we are tracking
        fits = [i for i in range(len(cands)) if errs[i] <= 2.0 * errs[best] + 1e-9]
        if len(fits) > 1:
            prior = np.asarray(prior, dtype=float)
            best = min(fits, key=lambda i: float(np.linalg.norm(cands[i][:3, :] - prior[:3, :])))
    return cands[best]


# ---------------------------------------------------------------------------------------------- estimator

class PoseEstimator:
    """Tracks ``cTo`` from the feature vector alone (``model.target`` and ``model.goal_pose`` are the prior).

    For the circle, whose pose is two-fold ambiguous in a single image, both branches are tracked as hypotheses;
    once the camera has moved (:meth:`note_motion`, the twist the policy commanded), the branch whose predicted
    images ``s(exp(-xi dt) cTo)`` matched the new images best (score forgotten by ``_FORGET`` per step) wins: the
    wrong branch mispredicts the motion.
    """

    #: pose distance (m, rad) under which two hypotheses are the same
    _same = (1e-4, 1e-3)

    def __init__(self, model: Any) -> None:
        self.model = model
        self.target = model.target
        self.features = model.target.features
        self.goal = np.asarray(model.goal_pose, dtype=float)
        self.last: Array | None = None
        self.last_converged = True
        self._hyps: list[Array] = []
        self._scores: list[float] = []
        self._motion: Array | None = None

    def reset(self) -> None:
        self.last, self._hyps, self._scores, self._motion = None, [], [], None

    def note_motion(self, twist: ArrayLike, dt: float) -> None:
        """The camera is about to move with ``twist`` for ``dt``: predict the hypotheses with it at the next call."""
        if not isinstance(self.target, CircleTarget):  # only the circle's branches are told apart by the motion
            return
        M = exp_se3(-np.asarray(twist, dtype=float) * dt)
        self._motion = M if self._motion is None else M @ self._motion

    def estimate(self, s: ArrayLike) -> Array:
        """Pose estimate for the feature vector ``s`` (normalised); warm-started from the previous call."""
        s = np.asarray(s, dtype=float)
        prior = self.last if self.last is not None else self.goal
        if isinstance(self.target, PointsTarget):
            T = None
            if len(self.target.points) >= 4:
                T = pose_from_normalized_points(s.reshape(-1, 2), self.target.points)[0]
            if T is None or not np.all(np.isfinite(T)):
                T = pnp_points(self.target.points, s.reshape(-1, 2), prior)
            ok = T is not None
            if not ok:
                T, ok = self._refine(s, prior, max_iter=100)
        elif isinstance(self.target, SpheresTarget):
            T0 = absolute_orientation(self.target.centers, sphere_centers_from_features(s, self.target.radii))
            T, ok = self._refine(s, T0)
        else:
            T, ok = self._track_circle(s)
        self._motion = None
        self.last, self.last_converged = T, bool(ok)
        return T

    def _refine(self, s: Array, init: Array, max_iter: int = 12) -> tuple[Array, bool]:
        """VVS (:func:`baselines.vvs.virtual_visual_servoing`) from ``init``: warm starts need a few Gauss-Newton
        steps; more only crawl on float32 data."""
        res = virtual_visual_servoing(self.features, s, init, max_iter=max_iter)
        return np.asarray(res.cTo, dtype=float), bool(res.converged)

    # ------------------------------------------------------------------ circle: two hypotheses
    def _distinct(self, T: Array, poses: list[Array]) -> bool:
        return all(
            not (d[0] < self._same[0] and d[1] < self._same[1]) for d in (pose_distance(T, P) for P in poses)
        )

    def _branches(self, s: Array) -> list[Array]:
        """All poses that explain ``s``: the shared analytic pair, else VVS from the goal and tilted copies of it."""
        found: list[Array] = []
        for T, ok in circle_pose_candidates(s, self.model):
            if ok and self._distinct(np.asarray(T, dtype=float), found):
                found.append(np.asarray(T, dtype=float))
        if found:
            return found
        inits = [self.goal] + [exp_se3(np.r_[0.0, 0.0, 0.0, w]) @ self.goal for w in _TILTS]
        for T0 in inits:
            T, ok = self._refine(s, T0, max_iter=60)
            if ok and self._distinct(T, found):
                found.append(T)
            if len(found) == 2:
                break
        return found

    def _track_circle(self, s: Array) -> tuple[Array, bool]:
        if not self._hyps:
            self._hyps = self._branches(s)
            self._scores = [0.0] * len(self._hyps)
            if not self._hyps:
                return self._refine(s, self.last if self.last is not None else self.goal, 100)
            return self._hyps[0], True
        hyps, scores = [], []
        cands = []  # (prediction, its image error, accumulated score)
        for T, sc in zip(self._hyps, self._scores):
            pred = T if self._motion is None else self._motion @ T
            try:
                err = float(np.sum((self.features.project(pred) - s) ** 2))
            except ValueError:
                continue
            cands.append((pred, err, sc + err))
        if not cands or min(c[1] for c in cands) > _JUMP_RMS**2 * len(s):  # a new episode without reset()
            self._hyps = []
            return self._track_circle(s)
        for pred, _, sc in cands:
            Tn, ok = self._refine(s, pred)
            if ok and self._distinct(Tn, hyps):
                hyps.append(Tn)
                scores.append(_FORGET * sc)
        if not hyps:  # lost every branch: search again
            self._hyps = []
            return self._track_circle(s)
        if len(hyps) < 2:  # the twin branch came back (they merge near a frontal view)
            for T in circle_poses_from_image(s, self.target):
                T = np.asarray(T, dtype=float)
                if self.features.facing(T) and self._distinct(T, hyps):
                    Tn, ok = self._refine(s, T)
                    if ok and self._distinct(Tn, hyps):
                        hyps.append(Tn)
                        scores.append(min(scores))  # no evidence against it yet
                        break
        best = int(np.argmin(scores))
        self._hyps, self._scores = hyps, scores
        return hyps[best], True

#: forgetting factor of the circle branches' misprediction scores (per step)
_FORGET = 0.95
#: RMS image misprediction (normalised) above which the circle tracker restarts its search (~10 px)
_JUMP_RMS = 0.02
#: rotation vectors (rad) of the goal copies the circle-branch search starts from
_TILTS = [np.array(v) for v in ([0.35, 0, 0], [-0.35, 0, 0], [0, 0.35, 0], [0, -0.35, 0])]


# ---------------------------------------------------------------------------------------------- policy


class PBVSPolicy(BasePolicy):
    """PBVS with ``e = (c*t_c, theta u)`` (straight camera path), pose estimated from the image.

    Options: ``gain`` (1/s, default 1.0). With ``oracle_pose=True`` the true pose from ``info`` replaces the estimate.
    """

    name = "pbvs"
    supported_targets: tuple[type, ...] = (PointsTarget, CircleTarget, SpheresTarget)  # PoseEstimator's branches

    def __init__(self, env: gym.Env, oracle_pose: bool = False, gain: float = 1.0, **kwargs: Any) -> None:
        super().__init__(env, oracle_pose=oracle_pose, **kwargs)
        if isinstance(gain, bool) or not isinstance(gain, (int, float)) or not (np.isfinite(gain) and gain > 0):
            raise ValueError(f"gain must be a positive number, got {gain!r}")
        if not self.supports(self.model.target):
            raise ValueError(f"policy {self.name!r} does not support target kind {self.model.target.kind!r}")
        self.gain = float(gain)
        self._estimator = PoseEstimator(self.model)

    @property
    def memoryless(self) -> bool:
        """With ``oracle_pose=True`` the twist is the law at the true pose; the estimator otherwise keeps the
        circle's and the spheres' pose branch across steps."""
        return self.oracle_pose

    def reset(self) -> None:
        super().reset()
        self._estimator = PoseEstimator(self.model)

    def pose(self, obs: dict[str, Array]) -> Array:
        """The ``cTo`` the law acts on: estimated from ``achieved_goal`` (or the oracle's)."""
        if self.oracle_pose:
            return self.true_pose()
        if self._estimator.model is not self.model:  # a new goal was set at reset
            self._estimator = PoseEstimator(self.model)
        return self._estimator.estimate(obs["achieved_goal"])

    def twist(self, obs: dict[str, Array]) -> Array:
        xi = pbvs_twist(self.pose(obs), self.model.goal_pose, self.gain)
        if np.all(np.isfinite(xi)):
            self._estimator.note_motion(executed_twist(self.unwrapped, xi), self.model.dt)
        return xi


def executed_twist(unwrapped: Any, xi: Array) -> Array:
    """The twist the env executes for the policy's ``xi`` (saturated by the speed limits, direction kept)."""
    return np.asarray(unwrapped.twist_to_action(xi), dtype=float) * unwrapped.model.speed_limits
