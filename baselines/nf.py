"""Navigation-function visual servoing of seed paper 000 (Cowan, Lopes, Koditschek), SPEC I.4-I.8.

Sampled loop (SPEC I.8): measure ``y`` -> ``H = c^{-1}(y)`` (:mod:`baselines.pose`) -> ``q = h^{-1}(H)`` ->
``qdot = -K_p grad Phi(q)`` -> ``xi_c = -J(q) qdot`` -> send ``xi_c``. The goal is ``q* = h^{-1}(model.goal_pose)``;
pose, goal and FOV cone use the same model estimates (paper section 3, "parametric uncertainty").

Design choices (documented, SPEC [MINE] where marked):

* FOV cone: ``alpha``, ``beta`` from the model camera so that ``W_c`` (``|x| < tan a``, ``|y| < tan b / cos a``) lies
  inside the image shrunk by ``margin_px`` (default: the env's ``fov_margin_px`` + 0.5 px). Box bound ``gamma = beta``
  (AMB-000-2). Apex offset ``d = rho / min(sin a, sin b')`` with ``rho`` the radius of the feature disk
  (FIX-000-1).
* Length unit of ``b1``: ``ell = q1*`` (the goal's distance from the apex; SPEC I.6 allows any ``ell > 0``), so the
  goal maps to ``a1* = 0`` and the radial coordinate is symmetric in ``log(q1 / q1*)``.
* Gain: ``K_p = gain * diag(Hess Phi(q*))^{-1}`` [MINE, any ``K_p > 0`` keeps a descent flow, SPEC I.7], so that every
  coordinate converges at the rate ``gain`` (default 6/s) near the goal; the entry of ``q6`` is multiplied by
  ``angle_gain`` (default 2): the saddle at ``q6* + pi`` repels at only ``1/9`` of the rate at which the minimum
  attracts (SPEC I.4), which made starts near the saddle the slowest.
* Sampled-loop guards, each a uniform scaling of the twist (direction kept, so still a descent flow): (a) fit the speed
  limits (``model.speed_limits``; ``twist_to_action`` then never clips); (b) one step moves no model coordinate by
  more than ``step_fraction`` of its distance to the box boundary (the continuous flow never leaves the box, a sampled
  one could); (c) ``line_search``: Armijo backtracking on the potential at the pose predicted by the free-camera model
  ``exp(-xi^ dt) cTo``, which makes ``Phi`` decrease at every step and removes the period-2 chatter of a fixed step at
  the speed limit. (d) ``boost`` (default 2): a twist below the speed limits is scaled up by at most ``boost`` while
  ``Phi >= boost_above`` (0.3), a positive time rescaling that speeds up the escape from the saddle region (order 1).
* ``order=2`` (SPEC I.7, Appendix A): ``qddot = -k K grad Phi - B qdot`` with ``K = diag(Hess Phi(q*))^{-1}``; the
  policy integrates its own ``qdot`` with ``dt = model.dt`` (semi-implicit Euler), resets it in :meth:`reset`, and
  stores back the velocity actually commanded after the uniform scaling.
* Outside the chart domain (the Table-1 box, where ``Phi = 1``) or when no pose can be computed, the twist is zero.
* ``chart="paper"`` is the chart of SPEC I.5; ``chart="pinhole"`` is the exact variant of SPEC I.5 [MINE] whose box is
  exactly ``W' ∩ F`` (the paper's box is facing only w.r.t. the shifted apex, FIX-000-2).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from baselines import nf_math as nm
from baselines.base import Array, BasePolicy
from baselines.pose import pose_from_normalized_points
from vs_gym.targets import PointsTarget
from vs_gym.visibility import admissible_cone


class ChartGradientPolicy(BasePolicy):
    """Common machinery of gradient flows in the chart coordinates ``q`` of SPEC I.5 (NF and potentials (9), (10)).

    Subclasses implement :meth:`_setup_potential` (constants once per model) and :meth:`_grad` (``dU/dq``).
    """

    name = "chart-gradient"
    supported_targets: tuple[type, ...] = (PointsTarget,)  # the chart needs planar points
    #: default gains per order: order 1 -> rate (1/s); order 2 -> (stiffness 1/s^2, damping 1/s)
    DEFAULT_GAIN = {1: 6.0, 2: 36.0}
    DEFAULT_DAMPING = 12.0
    #: True if the potential is only defined on the chart box (NF): zero twist outside, and the step guard
    box_domain = False

    def __init__(
        self,
        env: gym.Env,
        order: int = 1,
        gain: float | None = None,
        damping: float | None = None,
        chart: str = "paper",
        margin_px: float | None = None,
        step_fraction: float = 0.5,
        refine_pose: bool = False,
        line_search: bool = True,
        oracle_pose: bool = False,
        **kwargs: Any,
    ) -> None:
        super().__init__(env, oracle_pose=oracle_pose, **kwargs)
        if order not in (1, 2):
            raise ValueError(f"order must be 1 or 2, got {order!r}")
        if chart not in nm.VARIANTS:
            raise ValueError(f"chart must be one of {nm.VARIANTS}, got {chart!r}")
        self.order = int(order)
        self.gain = float(self.DEFAULT_GAIN[self.order] if gain is None else gain)
        self.damping = float(self.DEFAULT_DAMPING if damping is None else damping)
        if not (self.gain > 0 and math.isfinite(self.gain)):
            raise ValueError(f"gain must be a finite number > 0, got {gain!r}")
        if not (self.damping > 0 and math.isfinite(self.damping)):
            raise ValueError(f"damping must be a finite number > 0, got {damping!r}")
        if not (0.0 < step_fraction <= 1.0):
            raise ValueError(f"step_fraction must be in (0, 1], got {step_fraction!r}")
        self.chart = chart
        self.margin_px = margin_px
        self.step_fraction = float(step_fraction)
        self.refine_pose = bool(refine_pose)
        self.line_search = bool(line_search)
        self._qdot = np.zeros(6)
        self._model_ref: Any = None
        self._setup(self.unwrapped.model)
        #: diagnostics of the last step: q, potential value, whether q was in the domain
        self.last: dict[str, Any] = {}

    # ------------------------------------------------------------------ constants, once per model
    def _setup(self, model: Any) -> None:
        target = model.target
        if not self.supports(target):
            raise ValueError(f"policy {self.name!r} needs a planar point target (PointsFace), "
                             f"got {getattr(target, 'kind', target)!r}")
        pts = np.asarray(target.points, dtype=float)
        if pts.shape[0] < 4 or not np.allclose(pts[:, 2], 0.0):
            raise ValueError(f"policy {self.name!r} needs >= 4 coplanar points on z = 0, got {pts.tolist()}")
        cam = model.camera
        margin_px = float(getattr(model, "fov_margin_px", 0.0)) + 0.5 if self.margin_px is None else self.margin_px
        self.rho = float(np.max(np.linalg.norm(pts, axis=1)))
        self.alpha, self.beta, self.d = admissible_cone(cam, self.rho, margin_px)  # the env's V' (same function)
        self.gamma = self.beta  # AMB-000-2
        self.points = pts
        self.goal_pose = np.asarray(model.goal_pose, dtype=float)
        self.qstar = nm.chart_h_inv(self.goal_pose, self.d, self.chart)
        self.ystar = nm.project(self.goal_pose, pts)[0]
        self.dt = float(model.dt)
        self.limits = np.asarray(model.speed_limits, dtype=float)
        self._setup_potential()
        self._model_ref = model

    def _setup_potential(self) -> None:
        raise NotImplementedError

    def _grad(self, q: Array, H: Array, y: Array) -> Array:
        raise NotImplementedError

    def value(self, cTo: Array) -> float:
        """The potential at the pose ``cTo`` (features predicted with the model)."""
        raise NotImplementedError

    # ------------------------------------------------------------------ interface
    def reset(self) -> None:
        super().reset()
        self._qdot = np.zeros(6)
        self.last = {}

    @property
    def memoryless(self) -> bool:
        """First order (``order=1``): the twist is the chart gradient at the current pose estimate only."""
        return self.order == 1

    def goal_in_v_prime(self) -> bool:
        """Whether the goal pose lies in ``V'`` (it must for the NF's guarantees)."""
        return nm.in_v_prime(self.goal_pose, self.alpha, self.beta, self.d)

    def pose(self, obs: dict[str, Array]) -> Array | None:
        """``cTo`` estimated from the observed features (or the true one with ``oracle_pose=True``)."""
        if self.oracle_pose:
            return self.true_pose()
        H, _ = pose_from_normalized_points(obs["achieved_goal"], self.points, self.refine_pose)
        return H

    def twist(self, obs: dict[str, Array]) -> Array:
        if self.unwrapped.model is not self._model_ref:  # a reset with a new goal_pose replaced the model
            self._setup(self.unwrapped.model)
        H = self.pose(obs)
        if H is None:
            return self._stop()
        q = nm.chart_h_inv(H, self.d, self.chart)
        if not np.all(np.isfinite(q)) or (self.box_domain and not nm.in_chart_box(q, self.alpha, self.gamma)):
            self.last = {"q": q, "in_domain": False}
            return self._stop()
        y = np.asarray(obs["achieved_goal"], dtype=float).reshape(-1, 2)
        g = self._grad(q, H, y)
        if not np.all(np.isfinite(g)):
            self.last = {"q": q, "in_domain": True}
            return self._stop()
        if self.order == 1:
            qdot = -self.gain * (self._Kp @ g)
        else:
            u = -self.gain * (self._Kp @ g) - self.damping * self._qdot
            qdot = self._qdot + self.dt * u
        J = nm.chart_jacobian(q, self.d, self.chart)
        xi = -J @ qdot  # SPEC I.8 case 2
        s = self._scale(xi, q, qdot)
        if self.line_search and self.order == 1:
            s = self._armijo(H, xi, s, float(g @ qdot))
        xi = xi * s
        self._qdot = qdot * s
        self.last = {"q": q, "in_domain": True, "qdot": self._qdot, "scale": s}
        return xi

    def _stop(self) -> Array:
        self._qdot = np.zeros(6)
        return np.zeros(6)

    def _scale(self, xi: Array, q: Array, qdot: Array) -> float:
        """Uniform factor ``<= 1`` fitting ``xi`` into the speed limits (and, on the box, the step guard)."""
        peak = float(np.max(np.abs(xi) / self.limits))
        s = 1.0 if peak <= 1.0 else 1.0 / peak
        if peak < 1.0 and self.order == 1:
            s = min(1.0 / max(peak, 1e-300), self._boost(q))
        if self.box_domain:  # one step moves no coordinate a = b1(q) by more than step_fraction of its room to +-1
            ell, h = self._ell, math.pi / 2.0
            q1 = float(q[0])
            a = ((q1 - ell) / (q1 + ell), q[1] / self.alpha, q[2] / self.gamma, q[3] / h, q[4] / h)
            da = (2.0 * ell / (q1 + ell) ** 2 * qdot[0], qdot[1] / self.alpha, qdot[2] / self.gamma,
                  qdot[3] / h, qdot[4] / h)
            for ak, dak in zip(a, da):
                step = abs(float(dak)) * self.dt * s
                if step > 0.0:
                    limit = self.step_fraction * (1.0 - float(ak) * (1.0 if dak > 0 else -1.0))
                    if step > limit:
                        s *= limit / step
        return s

    def _armijo(self, H: Array, xi: Array, s: float, slope: float, c: float = 0.1, halvings: int = 8) -> float:
        """Backtrack the uniform factor until the predicted next pose ``exp(-s xi^ dt) H`` (free-camera model,
        SPEC I.8) decreases the potential by at least ``c`` times the first-order prediction (Armijo rule).

        A positive scalar factor keeps the sampled loop a descent method, without the overshoot (period-2 chatter)
        that a fixed step at the speed limit shows in narrow valleys."""
        if not slope < 0.0:
            return s
        u0 = self.value(H)
        for _ in range(halvings):
            if self.value(nm.apply_camera_twist(H, xi * s, self.dt)) <= u0 + c * s * self.dt * slope:
                return s
            s *= 0.5
        return s

    def _boost(self, q: Array) -> float:
        """Largest up-scaling of a twist below the speed limits (a positive time rescaling of the flow)."""
        return 1.0

    _Kp: Array
    _ell: float = 1.0


class NavigationFunctionPolicy(ChartGradientPolicy):
    """Seed paper 000's NF controller (eqs. (7)-(8), SPEC I.6-I.8): the descent flow of ``Phi = varphi o b2 o b1``.

    kwargs: ``order`` (1: eq. (8); 2: Appendix A), ``gain`` (order 1: rate 1/s, default 6; order 2: stiffness ``k``,
    default 36), ``damping`` (order 2: ``B``, default 12), ``angle_gain`` (extra factor on ``q6``, default 2),
    ``chart`` ("paper" | "pinhole"), ``ell`` (length unit of ``b1``; default ``q1*``), ``margin_px``,
    ``step_fraction``, ``line_search``, ``boost`` (default 2), ``boost_above`` (0.3), ``refine_pose``, ``oracle_pose``.
    """

    name = "nf"
    box_domain = True

    def __init__(self, env: gym.Env, ell: float | None = None, angle_gain: float = 2.0, boost: float = 2.0,
                 boost_above: float = 0.3, **kwargs: Any) -> None:
        self._ell_arg = ell
        self.boost, self.boost_above, self.angle_gain = float(boost), float(boost_above), float(angle_gain)
        super().__init__(env, **kwargs)

    def _boost(self, q: Array) -> float:
        return self.boost if self.nf.value(q) >= self.boost_above else 1.0

    def _setup_potential(self) -> None:
        self.nf = nm.NavigationFunction(self.qstar, self.alpha, self.gamma, self._ell_arg)
        self._ell = self.nf.ell
        self._Kp = np.diag(1.0 / self.nf.hessian_diag_at_goal())
        self._Kp[5, 5] *= self.angle_gain

    def _grad(self, q: Array, H: Array, y: Array) -> Array:
        return self.nf.grad(q)

    def value(self, cTo: Array) -> float:
        """``phi(cTo) = Phi(h^{-1}(cTo))`` (1 outside the domain)."""
        return self.nf.value(nm.chart_h_inv(cTo, self.d, self.chart))
