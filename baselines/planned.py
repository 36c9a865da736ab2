"""Straight-line path-planned IBVS for circles and spheres (seed 001, Shen & Chesi; SPEC II.6-II.12).

At the first step of an episode the policy

1. estimates the initial pose ``cTo°`` from the observed features by virtual visual servoing (SPEC II.6,
   :mod:`baselines.vvs`); for a circle it also builds the second pose of the circle-pose ambiguity and keeps both
   hypotheses until the first ``disambiguate_steps`` observations tell them apart (see below);
2. plans the straight camera path to the goal (:func:`baselines.planning.plan_path`, reading ``"II"`` by default):
   ``b = 0`` if its FOV certificate ``g* > 0`` holds, else Nelder-Mead on ``b`` and certification (SPEC II.11);
3. tracks the planned image trajectory with (26)-(27) (SPEC II.12, AMB-001-10), per step ``k``:
   ``xi = L^+ (-lambda1 (s - s_p(sigma_k)) + lambda3 (s_p(sigma_{k+1}) - s_p(sigma_k))) / dt``.

``L^+`` is the pseudo-inverse of ``L-hat``: the interaction matrix at the **current** features with the plane
(circle) or limb planes and image shape (spheres) of the **planned** pose (SPEC II.5 last paragraph). Rows and
errors are weighted as in the paper (``mu = 4 n``, :func:`baselines.vvs.paper_weights`).

Time law. The paper uses ``sigma_t = 1 - exp(-lambda2 t)``, i.e. ``sigma_{k+1} = sigma_k + lambda2 (1 - sigma_k)``.
Here that increment is capped so that the feed-forward twist stays within ``speed_fraction`` of the env's speed
limits (a time scaling of the same path; without speed limits it is the paper's law). Default gains, for the env's
``dt = 0.05 s`` and 200-step episodes (the paper: 0.15, 0.01, 0.4 per iteration, for 1500 iterations):

* ``lambda1 = 0.3`` per step (feedback);
* ``lambda2 = ln(1000) / (0.6 * max_episode_steps)`` (0.058 for 200 steps): without the cap, ``sigma`` reaches
  0.999 after 60% of the episode, leaving the rest for the final convergence;
* ``lambda3 = 1.0`` (exact feed-forward; 0.4 leaves a lag of order ``(1 - lambda3) ds_p / lambda1``).

Ambiguity (SPEC II.6 caveat). An ellipse plus one point on the circle are seen from two poses. Both are kept; each
is moved with the twists actually applied and compared with the next observations; after ``disambiguate_steps``
steps, if the other pose predicts the observations clearly better, the plan is remade from its current pose.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np

from baselines.base import Array, BasePolicy
from baselines.planning import Plan, camera_positions, fov_bounds, plan_path, planned_features
from baselines.vvs import circle_pose_candidates, estimate_pose, feature_set_of, paper_weights
from vs_gym.features.ellipse import conic_moments, ellipse_interaction, sphere_conic
from vs_gym.features.points import point_interaction, transform_points
from vs_gym.geometry import exp_se3, inv_pose, log_se3


class PlannedIBVSPolicy(BasePolicy):
    """Seed 001's planned IBVS: VVS pose estimate, straight-line plan with FOV certificate, tracking (26)-(27)."""

    name = "planned-ibvs"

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
        disambiguate_steps: int = 4,
        **kwargs: Any,
    ) -> None:
        super().__init__(env, oracle_pose=oracle_pose, **kwargs)
        if self.model.target.kind not in ("circle", "spheres"):
            raise ValueError(f"planned-ibvs handles circle and spheres targets, not {self.model.target.kind!r}")
        self.lambda1, self.lambda3 = float(lambda1), float(lambda3)
        self.lambda2_option = lambda2
        self.reading, self.optimise = reading, optimise
        self.plan_margin_px, self.speed_fraction = float(plan_margin_px), float(speed_fraction)
        self.disambiguate_steps = int(disambiguate_steps)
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
        if self.model.target.kind == "circle":
            cands = circle_pose_candidates(s, self.model)
            self.vvs_converged = bool(cands) and cands[0][1]
            return [T for T, ok in cands if ok] or [cands[0][0]]
        T, ok = estimate_pose(s, self.model)
        self.vvs_converged = ok
        return [T]

    def _make_plan(self, cTo_start: Array) -> None:
        m = self.model
        bounds = fov_bounds(m.camera, m.fov_margin_px + self.plan_margin_px)
        self.plan = plan_path(cTo_start, m.goal_pose, m.target, bounds, self.reading, self.optimise)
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
        h = 1e-4
        for k in range(n - 1):
            s0 = sig[k]
            s1 = min(s0 + h, 1.0)
            inc = self.lambda2 * (1.0 - s0)
            if s1 > s0:
                d = -log_se3(path.cTo_sigma(s1) @ inv_pose(path.cTo_sigma(s0))) / (s1 - s0)
                inc = min(inc, float(np.min(lim / np.maximum(np.abs(d), 1e-12))))
            sig[k + 1] = min(s0 + inc, 1.0)
        sig[n] = 1.0  # beyond the episode's steps: the goal itself
        self.sigma_table = sig
        poses = path.cTo_sigma(sig)
        self._sp = np.array([self.features.project(T) for T in poses])
        tgt = m.target
        if tgt.kind == "circle":
            c = poses[:, :3, :3] @ tgt.center + poses[:, :3, 3]
            nn = poses[:, :3, :3] @ tgt.normal
            self._plane = nn / np.sum(nn * c, axis=1)[:, None]
            self._marker_z = (poses[:, :3, :3] @ tgt.marker + poses[:, :3, 3])[:, 2]
        else:
            planes, shapes = [], []
            for T in poses:
                pl, sh = [], []
                for cc, r in zip(transform_points(T, tgt.centers), tgt.radii):
                    K, abc = sphere_conic(cc, r)
                    mo = conic_moments(K)
                    pl.append(abc)
                    sh.append([0.5 * (mo[2] - mo[4]), mo[3]])
                planes.append(pl)
                shapes.append(sh)
            self._plane, self._shape = np.array(planes), np.array(shapes)

    # ------------------------------------------------------------------ L-hat (SPEC II.5 last paragraph)
    def _interaction(self, s: Array, k: int) -> Array:
        if self.model.target.kind == "circle":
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
            if best != 0 and self._hyp_err[best] < 0.25 * self._hyp_err[0]:
                self._make_plan(self._hyp[best])
                self.replanned = True
            self._hyp = []

    # ------------------------------------------------------------------ control
    def twist(self, obs: dict[str, Array]) -> Array:
        s = np.asarray(obs["achieved_goal"], dtype=float)
        if self.plan is None:
            cands = self._estimate(s)
            self.estimated_initial_pose = cands[0]
            self._hyp = [T.copy() for T in cands] if len(cands) > 1 else []
            self._hyp_err = np.zeros(len(self._hyp))
            self._make_plan(cands[0])
        elif self._hyp:
            self._check_hypotheses(s)
        k = min(self._k, len(self._sp) - 1)
        k1 = min(k + 1, len(self._sp) - 1)
        W = self._w
        L = W[:, None] * self._interaction(s, k)
        e = W * (s - self._sp[k])
        ff = W * (self._sp[k1] - self._sp[k])
        xi = np.linalg.pinv(L) @ (-self.lambda1 * e + self.lambda3 * ff) / self.model.dt
        xi = self.unwrapped.action_to_twist(self.unwrapped.twist_to_action(xi)) if np.all(np.isfinite(xi)) else xi
        for i, T in enumerate(self._hyp):
            self._hyp[i] = exp_se3(-xi * self.model.dt) @ T
        self._k += 1
        return xi
