"""Image-based visual servoing (IBVS): ``v = -lambda L^+ (s - s*)`` (Chaumette & Hutchinson 2006; SPEC I, ref. law).

The interaction matrix is built from the feature *values* and a depth model, never from the true pose:

* ``interaction="current"``: ``L = L(s, Z)``; ``"desired"``: ``L = L(s*, Z*)`` (constant, its pseudo-inverse is
  precomputed); ``"mean"``: ``L = (L(s, Z) + L(s*, Z*)) / 2`` (Malis 2004).
* ``depth="desired"`` (default, the classical choice): the goal depths / goal plane of ``model.goal_pose``;
  ``depth=<float>``: one constant depth (plane ``1/Z = 1/d``); ``depth="estimated"``: depths / plane from a pose
  estimated from the image (:class:`baselines.pbvs.PoseEstimator`: PnP for points, VVS for circle and spheres).
* Points: :func:`point_interaction` (SPEC II.5). Circle: :func:`ellipse_interaction` of ``(xg, yg, n20, n11, n02)``
  with the plane, and the marked point's row at the plane's depth ``1/Z = A xm + B ym + C``. Spheres: rows
  ``[L_xg; L_yg; (L_n20 + L_n02)/2]`` with the limb plane; the image gives only ``a``, so with a constant or goal
  depth ``n20 = n02 = a, n11 = 0`` (exact on the optical axis), with an estimated pose its moments.

``rcond`` (default None: the plain pseudo-inverse): a relative singular-value cutoff, for interaction matrices that
are nearly singular at the goal (CirclePoint's has rank 4 there).

Gain: a constant ``gain`` or ``adaptive_gain=(l0, l_inf, slope0)``, ViSP's
``lambda(e) = (l0 - l_inf) exp(-slope0 |e|_inf / (l0 - l_inf)) + l_inf``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from baselines.base import Array, BasePolicy
from baselines.pbvs import PoseEstimator, executed_twist
from vs_gym.features.points import point_interaction
from vs_gym.targets import Target

INTERACTIONS = ("current", "desired", "mean")
DEPTHS = ("desired", "estimated")

# ---------------------------------------------------------------------------------------------- pure functions


def adaptive_gain(err_norm: float, l0: float, linf: float, slope0: float) -> float:
    """ViSP's adaptive gain ``(l0 - linf) exp(-slope0 e / (l0 - linf)) + linf`` (``lambda(0) = l0``)."""
    d = l0 - linf
    if d == 0.0:
        return l0
    return d * np.exp(-slope0 * err_norm / d) + linf


def pinv_solve(L: Array, e: Array, rcond: float | None = None) -> Array:
    """``L^+ e``: normal equations through a Cholesky factor when ``L`` is well conditioned (the diagonal ratio
    of the factor, about ``1/cond(L)``, above 1e-4: error ~ cond^2 eps < 1e-8), else minimum-norm least squares.
    ``rcond``: singular values below ``rcond * sigma_max`` are treated as zero (truncated pseudo-inverse)."""
    if rcond is not None:
        return np.linalg.lstsq(L, e, rcond=rcond)[0]
    G = L.T @ L
    try:
        c = np.diagonal(np.linalg.cholesky(G))
        if c.min() > 1e-4 * c.max():
            return np.linalg.solve(G, L.T @ e)
    except np.linalg.LinAlgError:
        pass
    return np.linalg.lstsq(L, e, rcond=None)[0]


def points_L(s: ArrayLike, Z: ArrayLike) -> Array:
    """``(2N, 6)`` interaction of ``[x1, y1, ...]`` with depths ``Z`` (scalar or ``(N,)``) (SPEC II.5)."""
    return point_interaction(np.asarray(s, dtype=float).reshape(-1, 2), Z)


def depth_model(target: Target, cTo: ArrayLike) -> tuple[Array, Array | None]:
    """Depth information at the pose ``cTo`` (:meth:`vs_gym.targets.Target.depth_model`): per-point depths, the
    circle plane, or the spheres' limb planes ``(k, 3)`` with their moments ``(k, 3)`` (the second item, else
    ``None``)."""
    return target.depth_model(cTo)


def constant_depth_model(target: Target, depth: float) -> tuple[Array, Array | None]:
    """Depth information for one constant depth: ``Z = d`` for points, the fronto-parallel plane ``(0, 0, 1/d)``."""
    return target.constant_depth_model(depth)


def interaction_from(target: Target, s: ArrayLike, depth: Array, moments: Array | None = None) -> Array:
    """Interaction matrix of the feature values ``s`` with the depth information of :func:`depth_model`
    (:meth:`vs_gym.targets.Target.interaction_from`)."""
    return target.interaction_from(s, depth, moments)


# ---------------------------------------------------------------------------------------------- policy


class IBVSPolicy(BasePolicy):
    """Classical IBVS ``xi = -lambda L^+ (s - s*)`` on ``obs["achieved_goal"]`` and ``obs["desired_goal"]``.

    Options: ``interaction`` (``"current" | "desired" | "mean"``, default ``"mean"``, which converges on all
    three scenarios; ``"desired"`` is the cheapest but its ``L*`` has rank 4 at the CirclePoint goal), ``depth``
    (``"desired" | "estimated" | float``, default ``"desired"``), ``gain`` (default 1.0) or ``adaptive_gain``
    ``(l0, l_inf, slope0)``. With ``oracle_pose=True`` and ``depth="estimated"`` the true pose gives the depths.
    """

    name = "ibvs"
    supported_targets: tuple[type, ...] = (Target,)  # any target: it owns L(s, Z)

    def __init__(
        self,
        env: gym.Env,
        oracle_pose: bool = False,
        interaction: str = "mean",
        depth: str | float = "desired",
        gain: float = 1.0,
        adaptive_gain: tuple[float, float, float] | None = None,
        rcond: float | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(env, oracle_pose=oracle_pose, **kwargs)
        target = self.model.target
        if not self.supports(target):
            raise ValueError(f"policy {self.name!r} does not support target kind {target.kind!r}")
        if interaction not in INTERACTIONS:
            raise ValueError(f"interaction={interaction!r}; choose one of {list(INTERACTIONS)}")
        if isinstance(depth, str):
            if depth not in DEPTHS:
                raise ValueError(f"depth={depth!r}; choose one of {list(DEPTHS)} or a positive number (metres)")
        elif isinstance(depth, bool) or not isinstance(depth, (int, float)) or not (np.isfinite(depth) and depth > 0):
            raise ValueError(f"depth={depth!r} must be 'desired', 'estimated' or a positive number (metres)")
        if isinstance(gain, bool) or not isinstance(gain, (int, float)) or not (np.isfinite(gain) and gain > 0):
            raise ValueError(f"gain must be a positive number, got {gain!r}")
        if rcond is not None and (isinstance(rcond, bool) or not isinstance(rcond, (int, float))
                                  or not (np.isfinite(rcond) and 0.0 < rcond < 1.0)):
            raise ValueError(f"rcond must be a number in (0, 1) or None, got {rcond!r}")
        self.rcond = None if rcond is None else float(rcond)
        if adaptive_gain is not None:
            try:
                l0, linf, slope = (float(v) for v in adaptive_gain)
            except (TypeError, ValueError) as e:
                raise ValueError(f"adaptive_gain must be (l0, l_inf, slope0), got {adaptive_gain!r}") from e
            if not (l0 >= linf > 0 and slope > 0):
                raise ValueError(f"adaptive_gain needs l0 >= l_inf > 0 and slope0 > 0, got {adaptive_gain!r}")
            self._adaptive: tuple[float, float, float] | None = (l0, linf, slope)
        else:
            self._adaptive = None
        self.interaction = interaction
        self.depth = depth if isinstance(depth, str) else float(depth)
        self.gain = float(gain)
        self._cache_key: tuple[Any, bytes] | None = None
        self._estimator: PoseEstimator | None = None

    @property
    def memoryless(self) -> bool:
        """Without ``depth="estimated"`` (a pose estimator that may track the circle's pose branch) the twist is a
        function of the current features alone."""
        return self.depth != "estimated"

    # ------------------------------------------------------------------ goal-dependent precomputation
    def reset(self) -> None:
        super().reset()
        self._cache_key = None
        self._estimator = None

    def _prepare(self, s_star: Array) -> None:
        """Everything that depends only on the goal: ``L*``, ``-pinv(L*)``, the goal/constant depth model."""
        model = self.model
        self._cache_key = (model, s_star.tobytes())
        self._s_star = s_star.copy()
        goal_depth, goal_moms = depth_model(model.target, model.goal_pose)
        if isinstance(self.depth, float):
            self._depth_c, self._moms_c = constant_depth_model(model.target, self.depth)
            d_star, m_star = self._depth_c, None
        else:
            self._depth_c, self._moms_c = goal_depth, None  # current features with the goal depths
            d_star, m_star = goal_depth, goal_moms
        self._L_star = interaction_from(self.model.target, s_star, d_star, m_star)
        self._neg_pinv_star = -np.linalg.pinv(self._L_star, **({} if self.rcond is None else {"rcond": self.rcond}))
        self._estimator = PoseEstimator(model) if self.depth == "estimated" else None

    def _current_L(self, s: Array) -> Array:
        if self.depth == "estimated":
            cTo = self.true_pose() if self.oracle_pose else self._estimator.estimate(s)
            d, m = depth_model(self.model.target, cTo)
            return interaction_from(self.model.target, s, d, m)
        return interaction_from(self.model.target, s, self._depth_c, self._moms_c)

    def _ensure_goal(self, s_star: Array) -> None:
        key = self._cache_key
        if key is None or key[0] is not self.model or not np.array_equal(s_star, self._s_star):
            self._prepare(np.asarray(s_star, dtype=float))

    def _L(self, s: Array) -> Array:
        if self.interaction == "desired":
            return self._L_star
        Lc = self._current_L(s)
        return Lc if self.interaction == "current" else 0.5 * (Lc + self._L_star)

    def interaction_matrix(self, obs: dict[str, Array]) -> Array:
        """The ``L`` the law inverts for this observation."""
        self._ensure_goal(obs["desired_goal"])
        return self._L(np.asarray(obs["achieved_goal"], dtype=float))

    # ------------------------------------------------------------------ law
    def twist(self, obs: dict[str, Array]) -> Array:
        s = obs["achieved_goal"]
        self._ensure_goal(obs["desired_goal"])
        e = s - self._s_star
        lam = self.gain if self._adaptive is None else adaptive_gain(float(np.max(np.abs(e))), *self._adaptive)
        if self.interaction == "desired":
            return lam * (self._neg_pinv_star @ e)
        xi = -lam * pinv_solve(self._L(s), e, self.rcond)
        if self._estimator is not None and np.all(np.isfinite(xi)):
            self._estimator.note_motion(executed_twist(self.unwrapped, xi), self.model.dt)
        return xi
