"""Straight-line path-planned IBVS for circles and spheres (seed 001, Shen & Chesi; SPEC II.6-II.12).

At the first step of an episode the policy

1. estimates the initial pose ``cTo°`` from the observed features by virtual visual servoing (SPEC II.6,
   :mod:`baselines.vvs`); for a circle it also builds the second pose of the circle-pose ambiguity and keeps both
   hypotheses until the first ``disambiguate_steps`` observations tell them apart (see below);
2. plans the straight camera path to the goal (:func:`baselines.planning.plan_path`, reading ``"II"`` by default):
   ``b = 0`` if its FOV certificate ``g* > 0`` holds, else Nelder-Mead on ``b`` and certification (SPEC II.11);
3. tracks the planned image trajectory with (26)-(27) (SPEC II.12, AMB-001-10), per step ``k``:
   ``xi = -lambda1 L^+ (s - s_p(sigma_k)) / dt + lambda3 xi_ff``.

``L^+`` is the pseudo-inverse of ``L-hat``: the interaction matrix at the **current** features with the plane
(circle) or limb planes and image shape (spheres) of the **planned** pose (SPEC II.5 last paragraph). Rows and
errors are weighted as in the paper (``mu = 4 n``, :func:`baselines.vvs.paper_weights`).

Feed-forward. ``feedforward="image"`` is (26)-(27) literally: ``xi_ff = L^+ (s_p(sigma_{k+1}) - s_p(sigma_k)) / dt``.
``feedforward="twist"`` (default) is the same continuous-time term, ``L^+ ds_p/dt = xi_p`` (``L`` has full column
rank), discretised exactly: the planned camera twist of the step, ``exp(-xi_p dt) = cTo_p(k+1) cTo_p(k)^-1``.
With the env's step sizes the literal finite difference carries an ``O(step^2)`` error that ``L^+`` amplifies by
the condition number of ``L-hat`` (about 10^4 for a circle of 0.05 m seen from 0.2 m: translation ``x`` and
rotation ``y`` nearly alias), which bends the camera path by several percent of the segment on short segments.

Damping. ``L-hat`` of a circle + marker is ill-conditioned (singular values down to about ``1e-4`` of the largest):
``L^+`` is damped, ``sigma_i / (sigma_i^2 + (damping * sigma_max)^2)`` with ``damping = 1e-3`` (0: the plain
pseudo-inverse). It leaves exact-data tracking unchanged and keeps 0.5 px feature noise from being amplified into
large motions in the nearly unobservable directions.

Time law. The paper uses ``sigma_t = 1 - exp(-lambda2 t)``, i.e. ``sigma_{k+1} = sigma_k + lambda2 (1 - sigma_k)``.
Here that increment is capped so that the planned twist stays within ``speed_fraction`` of the env's speed
limits (a time scaling of the same path; without speed limits it is the paper's law). Default gains, for the env's
``dt = 0.05 s`` and 200-step episodes (the paper: 0.15, 0.01, 0.4 per iteration, for 1500 iterations):

* ``lambda1 = 0.3`` per step (feedback);
* ``lambda2 = ln(1000) / (0.6 * max_episode_steps)`` (0.058 for 200 steps): without the cap, ``sigma`` reaches
  0.999 after 60% of the episode, leaving the rest for the final convergence;
* ``lambda3 = 1.0`` (exact feed-forward; 0.4 leaves a lag of order ``(1 - lambda3) ds_p / lambda1``).

Ambiguity (SPEC II.6 caveat). An ellipse plus one point on the circle are seen from two poses
(:func:`baselines.vvs.circle_pose_candidates`). Both are kept: the first ``disambiguate_steps`` steps are short
probes (``probe_scale`` times the planned step), each hypothesis is moved with the twists actually applied and
compared with the next observations, and the plan is then remade from the current pose of the hypothesis that
predicts them clearly better (by default the one VVS finds from the goal pose). Without this, about 1 in 6 of the
env's random ``circlepoint`` starts is planned from the wrong pose.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from baselines.base import Array, BasePolicy
from baselines.ibvs import depth_model
from baselines.planning import Plan, camera_positions, fov_bounds, plan_path, planned_features
from baselines.vvs import circle_pose_candidates, estimate_pose, feature_set_of, paper_weights
from vs_gym.features.ellipse import ellipse_interaction
from vs_gym.features.points import point_interaction
from vs_gym.geometry import exp_se3, inv_pose, log_se3
from vs_gym.targets import CircleTarget, SpheresTarget


class PlannedIBVSPolicy(BasePolicy):
    """Seed 001's planned IBVS: VVS pose estimate, straight-line plan with FOV certificate, tracking (26)-(27)."""

    name = "planned-ibvs"
    supported_targets: tuple[type, ...] = (CircleTarget, SpheresTarget)  # needs ellipse features

    def __init__(
        self,
        env: gym.Env,
        oracle_pose: bool = False,
        lambda1: float = 0.3,
        lambda2: float | None = None,
        lambda3: float = 1.0,
        reading: str = "II",
        optimise: bool | str = "auto",
        plan_margin_px: float = 3.0,
        speed_fraction: float = 0.8,
        disambiguate_steps: int = 1,
        probe_scale: float = 0.05,
        feedforward: str = "twist",
        damping: float = 1e-3,
        **kwargs: Any,
    ) -> None:
        super().__init__(env, oracle_pose=oracle_pose, **kwargs)
        if not self.supports(self.model.target):
            raise ValueError(f"planned-ibvs handles circle and spheres targets, not {self.model.target.kind!r}")
        self.lambda1, self.lambda3 = float(lambda1), float(lambda3)
        self.lambda2_option = lambda2
        self.reading, self.optimise = reading, optimise
        self.plan_margin_px, self.speed_fraction = float(plan_margin_px), float(speed_fraction)
        self.disambiguate_steps = int(disambiguate_steps)
        self.probe_scale = float(probe_scale)
        if feedforward not in ("twist", "image"):
            raise ValueError(f"feedforward must be 'twist' or 'image', got {feedforward!r}")
        self.feedforward = feedforward
        self.damping = float(damping)
        self.features = feature_set_of(self.model)
        self._w = paper_weights(self.features)
        self.reset()

    # ------------------------------------------------------------------ episode state
    def reset(self) -> None:
        super().reset()
        self.plan: Plan | None = None
        self._k = 0
        self._sp: Array | None = None
        self._hyp: list[Array] = []
        self._hyp_err = np.zeros(0)
        self._hyp_start: list[Array] = []
        self.sigma_table: Array | None = None
        self.estimated_initial_pose: Array | None = None
        self.vvs_converged = False
        self.replanned = False
        self.lambda2 = float("nan")

    @property
    def g_star(self) -> float:
        return float("nan") if self.plan is None else self.plan.g_star

    @property
    def b(self) -> Array:
        return np.full(4, np.nan) if self.plan is None else self.plan.b

    def policy_info(self) -> dict[str, Any]:
        """The episode's plan: FOV certificates ``g*`` at ``b = 0`` and of the chosen ``b``, ``certified``, ``b``."""
        if self.plan is None:
            return {"g_star_b0": None, "g_star": None, "certified": False, "b": None}
        return {"g_star_b0": float(self.plan.g_star_b0), "g_star": float(self.plan.g_star),
                "certified": bool(self.plan.certified), "b": [float(v) for v in self.plan.b]}

    @property
    def planned_camera_path(self) -> Array:
        """Planned camera positions ``(101, 3)`` in the goal-camera frame ``F*``, from the start to the goal."""
        if self.plan is None:
            return np.zeros((0, 3))
        return camera_positions(self.plan.path, self.model.goal_pose, np.linspace(0.0, 1.0, 101))

    def planned_features(self, sigma: Any) -> Array:
        """Planned image trajectory ``s_p(sigma)`` (env feature units), ``sigma`` in ``[0, 1]``."""
        if self.plan is None:
            raise RuntimeError("no plan yet: call predict() on the first observation of an episode")
        return planned_features(self.plan.path, self.features, sigma)

    # ------------------------------------------------------------------ planning (once per episode)
    def _estimate(self, s: Array) -> list[Array]:
        if self.oracle_pose:
            self.vvs_converged = True
            return [self.true_pose()]
        if isinstance(self.model.target, CircleTarget):
            cands = circle_pose_candidates(s, self.model)
            self.vvs_converged = bool(cands) and cands[0][1]
            return [T for T, ok in cands if ok] or [cands[0][0]]
        T, ok = estimate_pose(s, self.model)
        self.vvs_converged = ok
        return [T]

    def _make_plan(self, cTo_start: Array, optimise: bool | str | None = None) -> None:
        m = self.model
        bounds = fov_bounds(m.camera, m.fov_margin_px + self.plan_margin_px)
        optimise = self.optimise if optimise is None else optimise
        self.plan = plan_path(cTo_start, m.goal_pose, m.target, bounds, self.reading, optimise)
        self._k = 0
        self._tabulate()

    def _tabulate(self) -> None:
        """Per-step tables: ``sigma_k``, ``s_p(sigma_k)`` and the planned plane / shape for ``L-hat``."""
        m, path = self.model, self.plan.path
        n = int(m.max_episode_steps) + 1
        lam2 = self.lambda2_option
        if lam2 is None:
            lam2 = math.log(1000.0) / (0.6 * max(int(m.max_episode_steps), 1))
        self.lambda2 = float(lam2)
        lim = self.speed_fraction * m.speed_limits * m.dt
        sig = np.zeros(n + 1)
        T0 = path.cTo_sigma(0.0)
        for k in range(n - 1):
            s0 = sig[k]
            s1 = min(s0 + self.lambda2 * (1.0 - s0), 1.0)
            if s1 > s0:  # cap: the planned twist over the step within speed_fraction of the limits
                T1 = path.cTo_sigma(s1)
                scale = min(1.0, float(np.min(lim / np.maximum(np.abs(log_se3(T1 @ inv_pose(T0))), 1e-15))))
                if scale < 1.0:
                    s1 = s0 + (s1 - s0) * scale
                    T1 = path.cTo_sigma(s1)
                T0 = T1
            sig[k + 1] = s1
        sig[n] = 1.0  # beyond the episode's steps: the goal itself
        self.sigma_table = sig
        poses = path.cTo_sigma(sig)
        # planned camera twist of each step (camera frame): exp(-xi dt) = cTo(k+1) inv(cTo(k))
        self._xi_p = np.array([-log_se3(poses[k + 1] @ inv_pose(poses[k])) for k in range(n)] + [np.zeros(6)])
        self._xi_p /= m.dt
        self._sp = np.array([self.features.project(T) for T in poses])
        tgt = m.target
        if isinstance(tgt, CircleTarget):
            c = poses[:, :3, :3] @ tgt.center + poses[:, :3, 3]
            nn = poses[:, :3, :3] @ tgt.normal
            self._plane = nn / np.sum(nn * c, axis=1)[:, None]
            self._marker_z = (poses[:, :3, :3] @ tgt.marker + poses[:, :3, 3])[:, 2]
        else:
            planes, shapes = [], []
            for T in poses:  # limb planes and moments (n20, n11, n02) of every ball
                pl, mo = depth_model(tgt, T)
                planes.append(pl)
                shapes.append(np.column_stack([0.5 * (mo[:, 0] - mo[:, 2]), mo[:, 1]]))
            self._plane, self._shape = np.array(planes), np.array(shapes)

    # ------------------------------------------------------------------ L-hat (SPEC II.5 last paragraph)
    def _interaction(self, s: Array, k: int) -> Array:
        if isinstance(self.model.target, CircleTarget):
            Le = ellipse_interaction(s[:5], self._plane[k])
            Lp = point_interaction(s[5:7][None], self._marker_z[k:k + 1])
            return np.vstack([Le, Lp])
        rows = []
        for i, (abc, (d, n11)) in enumerate(zip(self._plane[k], self._shape[k])):
            xg, yg, a = s[3 * i:3 * i + 3]
            L = ellipse_interaction((xg, yg, a + d, n11, a - d), abc)
            rows += [L[0], L[1], 0.5 * (L[2] + L[4])]
        return np.array(rows)

    # ------------------------------------------------------------------ ambiguity handling
    def _check_hypotheses(self, s: Array) -> None:
        for i, T in enumerate(self._hyp):
            try:
                self._hyp_err[i] += float(np.sum((self._w * (self.features.project(T) - s)) ** 2))
            except ValueError:
                self._hyp_err[i] = np.inf
        if self._k >= self.disambiguate_steps:
            best = int(np.argmin(self._hyp_err))
            if not (self._hyp_err[best] < 0.25 * self._hyp_err[0]):
                best = 0
            self.replanned = best != 0
            self.estimated_initial_pose = self._hyp_start[best]
            self._make_plan(self._hyp[best])  # the probing steps left the plan's timing: plan from here
            self._hyp = []

    # ------------------------------------------------------------------ control
    def twist(self, obs: dict[str, Array]) -> Array:
        s = np.asarray(obs["achieved_goal"], dtype=float)
        if self.plan is None:
            cands = self._estimate(s)
            self.estimated_initial_pose = cands[0]
            self._hyp = [T.copy() for T in cands] if len(cands) > 1 else []
            self._hyp_start = [T.copy() for T in cands]
            self._hyp_err = np.zeros(len(self._hyp))
            # with two hypotheses only the direction of the (short) probe step is used: no optimisation of b yet
            self._make_plan(cands[0], optimise=False if self._hyp else None)
        elif self._hyp:
            self._check_hypotheses(s)
        k = min(self._k, len(self._sp) - 1)
        k1 = min(k + 1, len(self._sp) - 1)
        W = self._w
        L = W[:, None] * self._interaction(s, k)
        e = W * (s - self._sp[k])
        U, sv, Vt = np.linalg.svd(L, full_matrices=False)
        mu2 = (self.damping * sv[0]) ** 2
        Lp = (Vt.T * (sv / (sv * sv + mu2))) @ U.T  # damped pseudo-inverse; the plain L^+ for damping = 0
        if self.feedforward == "image":  # (26)-(27) literally: L^+ (s_p(k+1) - s_p(k)) / dt
            xi = Lp @ (-self.lambda1 * e + self.lambda3 * W * (self._sp[k1] - self._sp[k])) / self.model.dt
        else:  # the same term in continuous time, discretised exactly: the planned twist
            xi = -self.lambda1 * (Lp @ e) / self.model.dt + self.lambda3 * self._xi_p[k]
        if self._hyp and self._k < self.disambiguate_steps:
            xi = self.probe_scale * xi  # short probing steps while two poses are possible
        xi = self.unwrapped.action_to_twist(self.unwrapped.twist_to_action(xi)) if np.all(np.isfinite(xi)) else xi
        for i, T in enumerate(self._hyp):
            self._hyp[i] = exp_se3(-xi * self.model.dt) @ T
        self._k += 1
        return xi
