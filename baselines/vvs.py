"""Virtual visual servoing: the pose ``cTo`` that reproduces measured features (SPEC II.6, seed 001 eq. (6)).

A virtual camera starts at a known pose (the model's goal pose ``cTo*`` by default, where seed 001 places it),
renders the exact features ``s`` and interaction matrix ``L`` of the target model, and moves with
``xi = -lambda L^+ (s - s_meas)`` (eq. (6)), ``cTo <- exp(-xi^) cTo`` (the free-camera update of
:mod:`vs_gym.conventions`) until ``||s - s_meas|| < eps``.

The paper uses ``lambda = 0.15`` (about 150 iterations). Here ``lambda = 1`` (a Gauss-Newton step) with
backtracking: a step is halved until the residual decreases and the target stays in front of the camera (and
facing it), and each step is capped in rotation and in translation (relative to the target's depth). The step is
solved with the translation in units of the target depth, which makes the iteration scale-free: at a symmetric
start (a centred, fronto-parallel circle, as at the goal) ``L`` loses rank and the minimum-norm step would
otherwise depend on the length unit. On exact data the pose is recovered in about 10 iterations (1-3 ms).

Residuals are weighted as in seed 001: the moment rows use ``mu = 4 n`` (SPEC AMB-001-3), so the weights are 4 on
``n20, n11, n02`` and on the sphere feature ``a`` (``(mu20 + mu02) / 2 = 4 a``, AMB-001-5).

Caveat (SPEC II.6): an ellipse plus one point on the circle are produced by two poses (the two circular sections
of the image cone, each turned about its normal so that the marker lands on the same image point), whatever the
marker's position. Starting from the goal pose, VVS finds the true one for the paper's scenario, but the other one
for about 1 in 6 of the env's random ``circlepoint`` starts. ``converged`` says that the features were matched,
not which pose was found; :func:`circle_pose_candidates` returns both (closed form, then polished by VVS).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vs_gym.features import FeatureSet
from vs_gym.geometry import exp_se3, log_se3
from vs_gym.targets import CircleTarget, Target

Array = NDArray[np.float64]

#: seed-001 weight of each feature kind (mu = 4 n, SPEC AMB-001-3)
PAPER_WEIGHTS = {"x": 1.0, "y": 1.0, "n20": 4.0, "n11": 4.0, "n02": 4.0, "a": 4.0}


def paper_weights(features: FeatureSet) -> Array:
    """Per-component weights that turn vs-gym features (``n_ij``) into seed 001's (``mu_ij = 4 n_ij``)."""
    return np.array([PAPER_WEIGHTS[k] for k in features.kinds])


@dataclass
class VVSResult:
    """Outcome of :func:`virtual_visual_servoing`."""

    cTo: Array
    converged: bool
    iterations: int
    residual: float
    #: virtual camera poses visited (``cTo`` per iteration, first = initial pose)
    trajectory: list[Array] = field(default_factory=list)


def feature_set_of(model: Any) -> FeatureSet:
    """The feature set of ``model`` (a task model with ``.target``, a :class:`Target` or a feature set)."""
    if isinstance(model, FeatureSet):
        return model
    target = model if isinstance(model, Target) else model.target
    return target.features


def _valid(features: FeatureSet, cTo: Array, min_depth: float) -> bool:
    return features.min_depth(cTo) > min_depth and features.facing(cTo)


def virtual_visual_servoing(
    features: FeatureSet,
    s_meas: ArrayLike,
    cTo_init: ArrayLike,
    gain: float = 1.0,
    eps: float = 1e-9,
    max_iter: int = 100,
    residual_tol: float = 5e-3,
    max_rotation_step: float = 0.3,
    max_translation_step: float = 0.3,
    keep_trajectory: bool = False,
) -> VVSResult:
    """Run VVS (SPEC II.6, eq. (6)) from ``cTo_init`` until the features match ``s_meas``.

    ``gain`` is ``lambda`` of eq. (6) (1 = Gauss-Newton), halved while a step does not reduce the weighted
    residual. A step is capped at ``max_rotation_step`` rad and ``max_translation_step`` times the target's depth.
    Stops when ``||s - s_meas|| < eps`` (weighted, normalised units) or when the step stalls. ``converged`` is True
    when the final weighted residual is below ``max(eps, residual_tol)``: with float32 or noisy measurements the
    residual cannot reach ``eps``, and ``residual_tol`` (default about 2 px) is the level still called a match.
    """
    s_meas = np.asarray(s_meas, dtype=float)
    W = paper_weights(features)
    T = np.array(cTo_init, dtype=float)
    min_depth = 1e-6
    traj = [T.copy()] if keep_trajectory else []
    try:
        e = W * (features.project(T) - s_meas)
    except ValueError:
        return VVSResult(T, False, 0, float("inf"), traj)
    f = float(np.linalg.norm(e))
    it = 0
    for it in range(1, max_iter + 1):
        if f < eps:
            it -= 1
            break
        # translation in units of the target depth: the (minimum-norm) step is then scale-free; it matters at a
        # symmetric start such as a centred fronto-parallel circle, where L loses rank (v_x ~ w_y, v_y ~ w_x)
        depth = max(float(np.linalg.norm(T[:3, 3])), 1e-9)
        D = np.array([depth] * 3 + [1.0] * 3)
        L = W[:, None] * features.interaction(T) * D
        xi = -gain * D * np.linalg.lstsq(L, e, rcond=None)[0]
        cap = max(np.linalg.norm(xi[3:]) / max_rotation_step, np.linalg.norm(xi[:3]) / (max_translation_step * depth))
        if cap > 1.0:
            xi = xi / cap
        step = 1.0
        accepted = False
        while step > 1e-6:
            Tn = exp_se3(-step * xi) @ T
            if _valid(features, Tn, min_depth):
                try:
                    en = W * (features.project(Tn) - s_meas)
                except ValueError:
                    en = None
                if en is not None and np.all(np.isfinite(en)):
                    fn = float(np.linalg.norm(en))
                    if fn < f:
                        accepted = True
                        break
            step *= 0.5
        if not accepted:
            break
        progress = f - fn
        T, e, f = Tn, en, fn
        if keep_trajectory:
            traj.append(T.copy())
        if progress < 1e-14 * max(1.0, f):
            break
    return VVSResult(T, bool(f < max(eps, residual_tol)), it, f, traj)


def _cone_matrix(m: Array) -> Array:
    """3x3 conic ``p^T Q p = 0`` of the ellipse with moments ``(xg, yg, n20, n11, n02)`` (``Sigma = 4 N``, II.3)."""
    g = m[:2]
    M = np.linalg.inv(4.0 * np.array([[m[2], m[3]], [m[3], m[4]]]))
    Q = np.empty((3, 3))
    Q[:2, :2] = M
    Q[:2, 2] = Q[2, :2] = -M @ g
    Q[2, 2] = g @ M @ g - 1.0
    return Q


def circle_poses_from_image(s: ArrayLike, target: CircleTarget) -> list[Array]:
    """Both poses ``cTo`` of a circle + marker target that produce the features ``s`` [STD: circular sections].

    The image ellipse defines a cone ``p^T Q p = 0``; with eigenvalues ``l1 >= l2 > 0 > l3`` (eigenvectors
    ``e1, e2, e3``) its circular sections have normals ``sqrt(l1 - l2) e1 +- sqrt(l2 - l3) e3``. For each normal
    the plane distance follows from the radius, the marker ray fixes the rotation about the normal.
    """
    s = np.asarray(s, dtype=float)
    Q = _cone_matrix(s[:5])
    lam, E = np.linalg.eigh(Q)
    if np.sum(lam > 0) == 1:
        lam, E = -lam, -E
    order = np.argsort(lam)[::-1]
    lam, E = lam[order], E[:, order]
    l1, l2, l3 = lam
    if not (l1 >= l2 > 0 > l3):
        return []
    out = []
    for sign in (1.0, -1.0):
        n = np.sqrt(l1 - l2) * E[:, 0] + sign * np.sqrt(l2 - l3) * E[:, 2]
        n /= np.linalg.norm(n)
        u = E[:, 1]
        v = np.cross(n, u)
        qu, qv, qn = n @ Q @ u, n @ Q @ v, n @ Q @ n
        rho2 = (qu * qu + qv * qv - l2 * qn) / (l2 * l2)
        if rho2 <= 0:
            continue
        c1 = n - (qu / l2) * u - (qv / l2) * v  # centre of the section with n . p = 1
        if c1[2] < 0:
            n, c1 = -n, -c1  # same plane family, camera-side orientation
        d = target.radius / np.sqrt(rho2)
        c = d * c1
        ray = np.array([s[5], s[6], 1.0])
        if abs(n @ ray) < 1e-12:
            continue
        pm = ray * (n @ c) / (n @ ray)
        a2 = pm - c
        a2 -= (a2 @ n) * n
        b2 = target.marker - target.center
        b2 -= (b2 @ target.normal) * target.normal
        A = np.column_stack([n, a2 / np.linalg.norm(a2), np.cross(n, a2 / np.linalg.norm(a2))])
        bn = b2 / np.linalg.norm(b2)
        B = np.column_stack([target.normal, bn, np.cross(target.normal, bn)])
        R = A @ B.T
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = c - R @ target.center
        out.append(T)
    return out


def circle_pose_candidates(features: ArrayLike, model: Any, init: ArrayLike | None = None
                           ) -> list[tuple[Array, bool]]:
    """The two poses of the circle-pose ambiguity, polished by VVS: ``[(cTo, converged), ...]``.

    The first is VVS from ``init`` (default ``model.goal_pose``, as :func:`estimate_pose`); the second is the other
    analytic solution of :func:`circle_poses_from_image`, refined by VVS, when it differs from the first.
    """
    fs = feature_set_of(model)
    target = model if isinstance(model, Target) else model.target
    T0, ok0 = estimate_pose(features, model, init)
    out = [(T0, ok0)]
    for T in circle_poses_from_image(features, target):
        if np.linalg.norm(T[:3, :3] - T0[:3, :3]) < 1e-3 and np.linalg.norm(T[:3, 3] - T0[:3, 3]) < 1e-3 * max(
                np.linalg.norm(T0[:3, 3]), 1e-9):
            continue
        if not (fs.min_depth(T) > 0 and fs.facing(T)):
            continue
        res = virtual_visual_servoing(fs, features, T)
        if res.converged and np.linalg.norm(log_se3(res.cTo @ np.linalg.inv(T0))) > 1e-4:
            out.append((res.cTo, True))
            break
    return out


def estimate_pose(features: ArrayLike, model: Any, init: ArrayLike | None = None) -> tuple[Array, bool]:
    """Pose ``cTo`` (4x4) whose exact features match the measured ``features``, and a convergence flag.

    ``model`` is ``env.unwrapped.model`` (or anything with ``.target`` and ``.goal_pose``, or a
    :class:`~vs_gym.targets.Target` with ``init`` given). ``init`` defaults to ``model.goal_pose``
    (seed 001: the virtual camera starts at the desired frame ``F*``). Works for every target kind.
    """
    fs = feature_set_of(model)
    if init is None:
        if not hasattr(model, "goal_pose"):
            raise ValueError("estimate_pose needs init= when the model has no goal_pose")
        init = model.goal_pose
    res = virtual_visual_servoing(fs, features, init)
    return res.cTo, res.converged
