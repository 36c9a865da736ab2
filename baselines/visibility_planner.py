"""Occlusion-aware reference policy ``visibility-planner`` (free camera, every target kind; docs/visibility-planner.md).

At the first step of an episode the policy

1. estimates the start pose ``cTo`` from the observed features (:class:`baselines.pbvs.PoseEstimator`);
2. plans a camera path to ``model.goal_pose``: waypoints joined by constant-twist segments
   (:mod:`vs_gym.certificates`), the direct segment first, then random one- and two-waypoint detours through
   "look-at" poses (the camera centre sampled about the start-goal segment, the orientation the interpolated one
   turned to face the target); every candidate is checked with the task core's own kernels
   (:meth:`vs_gym.core.task.TaskCore.view`) built from ``env.unwrapped.model``, against obstacles inflated by
   ``clearance_m``, a camera ball grown by ``clearance_m`` and a FOV margin grown by ``clearance_px``, first on a
   coarse time grid, then the fastest survivors (at most ``max_checked``) at every ``dt``; the fastest path that
   passes is taken (deterministic: no wall-clock cut-off) (a
   probabilistic-roadmap style search restricted to short waypoint paths, Kavraki et al. 1996);
3. tracks the path's reference poses at ``speed_fraction`` of the speed limits: the segment's twist (feed-forward)
   plus the pose error of the estimated pose, ``xi = xi_k - gain log(cTo_ref_k cTo_hat^-1) / dt``;
4. after the path's last step, converges on the goal and stops with IBVS (:class:`baselines.ibvs.IBVSPolicy`,
   the mean interaction matrix);
5. :meth:`VisibilityPlannerPolicy.label` (DAgger): at a state another policy led to, step 3 from the plan's
   nearest reference pose, replanning (step 2) from the current estimate when that lies farther than
   ``replan_m`` / ``replan_rad``.

``policy_info()`` records the plan: waypoints, certified, planning time, candidates tried.
"""

from __future__ import annotations

import math
import time
from types import SimpleNamespace
from typing import Any

import gymnasium as gym
import numpy as np

from baselines.base import Array, BasePolicy
from baselines.ibvs import IBVSPolicy
from baselines.pbvs import PoseEstimator, executed_twist
from vs_gym.certificates import check_certificate, path_poses, segment_twist, view_codes
from vs_gym.core.task import TaskCore
from vs_gym.geometry import camera_pose_error, exp_se3, inv_pose, log_se3, make_pose, rot_exp, rot_log
from vs_gym.scenarios import DEFAULT_CAMERA_RADIUS
from vs_gym.targets import CircleTarget, Target


def planning_core(model: Any, clearance_m: float = 0.0, clearance_px: float = 0.0,
                  camera_radius: float = DEFAULT_CAMERA_RADIUS) -> TaskCore:
    """A :class:`TaskCore` of ``model`` (camera, target, goal, obstacles, dt, speed limits) whose obstacles are grown
    by ``clearance_m``, camera ball by ``clearance_m`` and FOV margin by ``clearance_px``: the env's kernels, with
    room to spare."""
    features = model.target.features
    sc = SimpleNamespace(obstacles=tuple(model.obstacles), max_linear_speed=model.max_linear_speed,
                         max_angular_speed=model.max_angular_speed, dt=model.dt,
                         camera_radius=camera_radius + clearance_m, fov_margin_px=model.fov_margin_px + clearance_px,
                         success_threshold_px=model.success_threshold_px,
                         success_hold_steps=model.success_hold_steps, reward_scale_px=1.0, failure_penalty=0.0,
                         success_settle_m=model.success_settle_m, success_settle_rad=model.success_settle_rad)
    goal_kp = features.keypoints(np.asarray(model.desired_features, dtype=float))
    core = TaskCore(features, model.camera, sc, model.goal_pose, goal_kp, "sparse", collide=True, obs_bound=math.inf)
    if clearance_m > 0:
        core.boxes = core.boxes.copy()
        core.boxes[:, 3:] += clearance_m
        core.balls = core.balls.copy()
        core.balls[:, 3] += clearance_m
    return core


def look_at(center: Array, R_ref: Array, point: Array) -> Array:
    """``cTo`` of a camera at ``center`` (target frame) whose orientation is ``R_ref`` (``oRc``) turned by the
    smallest rotation that points its optical axis at ``point``."""
    z = np.asarray(point, dtype=float) - center
    z /= np.linalg.norm(z)
    z0 = R_ref[:, 2]
    axis = np.cross(z0, z)
    s, c = np.linalg.norm(axis), float(z0 @ z)
    R = R_ref if s < 1e-12 else rot_exp(axis / s * math.atan2(s, c)) @ R_ref
    return inv_pose(make_pose(R, center))


class Plan(SimpleNamespace):
    """waypoints (cTo list), certified, time_s, candidates, steps (at the planning speed)."""


def plan_path(model: Any, cTo_start: Array, rng: np.random.Generator, clearance_m: float = 0.005,
              clearance_px: float = 4.0, speed_fraction: float = 0.8, n_candidates: int = 200,
              coarse: int = 10, max_checked: int = 25, camera_radius: float = DEFAULT_CAMERA_RADIUS,
              cores: tuple[TaskCore, TaskCore] | None = None) -> Plan:
    """Plan a visible, collision-free constant-twist waypoint path from ``cTo_start`` to ``model.goal_pose``
    (module docstring, step 2); ``certified``: the chosen path passes, at every ``dt`` at the full speed limits and
    at ``speed_fraction`` of them, both the inflated check and the exact one within the episode's step budget."""
    t0 = time.perf_counter()
    safe, exact = cores if cores is not None else (planning_core(model, clearance_m, clearance_px, camera_radius),
                                                   planning_core(model, camera_radius=camera_radius))
    limits, dt = np.asarray(model.speed_limits, dtype=float), float(model.dt)
    budget = int(model.max_episode_steps - model.success_hold_steps)
    A, G = np.asarray(cTo_start, dtype=float), np.asarray(model.goal_pose, dtype=float)
    oA, oG = inv_pose(A), inv_pose(G)
    look = oG[:3, :3] @ np.array([0.0, 0.0, G[2, 3]]) + oG[:3, 3]  # the goal's optical axis at the target's depth
    span = float(np.linalg.norm(oA[:3, 3] - oG[:3, 3]))
    wrot = rot_log(oA[:3, :3].T @ oG[:3, :3])

    def waypoint(w: float, offset: Array) -> Array:
        c = (1 - w) * oA[:3, 3] + w * oG[:3, 3] + offset
        return look_at(c, oA[:3, :3] @ rot_exp(w * wrot), look)

    cands: list[list[Array]] = [[A, G]]
    sig = 0.6 * span + 0.05
    for i in range(n_candidates):
        k = 1 if i < n_candidates // 2 else 2
        ws = np.sort(rng.uniform(0.1, 0.9, size=k))
        off = rng.normal(0.0, sig, size=3)
        cands.append([A, *[waypoint(float(w), off * (1.0 - abs(2 * w - 1)) ** 0.5) for w in ws], G])

    def steps_of(W: list[Array]) -> int:
        return sum(segment_twist(W[i], W[i + 1], limits, dt, speed_fraction)[1] for i in range(len(W) - 1))

    # coarse screen: every candidate at `coarse` instants per segment, one batch through the inflated core
    samples, owner = [], []
    for j, W in enumerate(cands):
        for i in range(len(W) - 1):
            d = log_se3(W[i + 1] @ inv_pose(W[i]))
            for t in np.linspace(0.0, 1.0, coarse + 1)[1:]:
                samples.append(exp_se3(t * d) @ W[i])
                owner.append(j)
    codes = view_codes(safe, np.array(samples))
    bad = np.zeros(len(cands), dtype=bool)
    np.logical_or.at(bad, np.array(owner), codes != 0)
    order = sorted((steps_of(W), j) for j, W in enumerate(cands) if not bad[j])
    chosen, certified, tried = None, False, 0
    for st, j in order:
        if st > budget:
            break
        tried += 1
        W = cands[j]
        ok = True
        for frac in (1.0, speed_fraction):
            poses = path_poses(W, limits, dt, frac)[0]
            if np.any(view_codes(safe, poses) != 0):
                ok = False
                break
        if ok and check_certificate(exact, W, budget).ok:
            chosen, certified = W, True
            break
        if tried >= max_checked:
            break
    if chosen is None:
        chosen = cands[0]
    return Plan(waypoints=[np.array(w) for w in chosen], certified=certified, time_s=time.perf_counter() - t0,
                candidates=len(cands), screened=int((~bad).sum()), checked=tried, steps=steps_of(chosen))


class VisibilityPlannerPolicy(BasePolicy):
    """Plan once (pose estimate -> visible waypoint path), track it, converge with IBVS (module docstring)."""

    name = "visibility-planner"
    supported_targets: tuple[type, ...] = (Target,)

    def __init__(self, env: gym.Env, oracle_pose: bool = False, gain: float = 0.5, speed_fraction: float = 0.8,
                 clearance_m: float = 0.005, clearance_px: float = 4.0, n_candidates: int = 200,
                 camera_radius: float = DEFAULT_CAMERA_RADIUS, seed: int = 0, ibvs: dict[str, Any] | None = None,
                 probe_steps: int | None = None, probe_speed: float = 0.1, replan_m: float = 0.02,
                 replan_rad: float = 0.05, **kwargs: Any) -> None:
        super().__init__(env, oracle_pose=oracle_pose, **kwargs)
        if getattr(self.unwrapped, "robot", "free") != "free":
            raise ValueError("policy 'visibility-planner' drives the free camera (robot='free')")
        if not (0.0 < speed_fraction <= 1.0):
            raise ValueError(f"speed_fraction must be in (0, 1], got {speed_fraction!r}")
        self.gain, self.speed_fraction = float(gain), float(speed_fraction)
        self.clearance_m, self.clearance_px = float(clearance_m), float(clearance_px)
        self.n_candidates, self.camera_radius, self.seed = int(n_candidates), float(camera_radius), int(seed)
        if ibvs is None:  # the shipped IBVS gains of this env (baselines/configs/ibvs.yaml)
            from baselines import tuned_gains

            ibvs = tuned_gains("ibvs", getattr(getattr(env, "spec", None), "id", None), "free") or {"gain": 16.0}
        self._ibvs = IBVSPolicy(env, **{"interaction": "mean", **dict(ibvs)})
        self._cores: tuple[Any, tuple[TaskCore, TaskCore]] | None = None
        #: circle: steps of slow probing motion before planning, so the pose estimator tells the two poses of the
        #: circle-pose ambiguity apart (docs/visibility-planner.md, 'Pose estimate')
        self.probe_steps = (4 if isinstance(self.model.target, CircleTarget) else 0) if probe_steps is None \
            else int(probe_steps)
        self.probe_speed = float(probe_speed)
        #: label(): how far (m, rad) a state may lie from the plan's nearest reference pose before it replans
        self.replan_m, self.replan_rad = float(replan_m), float(replan_rad)
        if not (self.replan_m > 0 and self.replan_rad > 0):
            raise ValueError(f"replan_m and replan_rad must be positive, got {replan_m!r}, {replan_rad!r}")
        self.reset()

    def reset(self) -> None:
        super().reset()
        self._ibvs.reset()
        self._plan: Plan | None = None
        self._ref: Array | None = None
        self._ff: Array | None = None
        self._k = 0
        self._estimator = PoseEstimator(self.model)

    def _planning_cores(self) -> tuple[TaskCore, TaskCore]:
        if self._cores is None or self._cores[0] is not self.model:
            m = self.model
            self._cores = (m, (planning_core(m, self.clearance_m, self.clearance_px, self.camera_radius),
                               planning_core(m, camera_radius=self.camera_radius)))
            for core in self._cores[1]:  # compile the kernels before the planning clock starts
                view_codes(core, np.asarray(m.goal_pose, dtype=float)[None])
        return self._cores[1]

    def _pose(self, s: Array) -> Array:
        return self.true_pose() if self.oracle_pose else self._estimator.estimate(s)

    def plan(self, cTo_start: Array) -> Plan:
        """Plan from ``cTo_start`` (module docstring, step 2) with this policy's options."""
        rng = np.random.default_rng(self.seed)
        return plan_path(self.model, cTo_start, rng, self.clearance_m, self.clearance_px, self.speed_fraction,
                         self.n_candidates, camera_radius=self.camera_radius, cores=self._planning_cores())

    def twist(self, obs: dict[str, Array]) -> Array:
        s = np.asarray(obs["achieved_goal"], dtype=float)
        T = self._pose(s)
        if self._plan is None and self._k < self.probe_steps:
            self._k += 1
            xi = self._ibvs.twist(obs)
            peak = float(np.max(np.abs(xi) / self.model.speed_limits))
            xi = xi * (self.probe_speed / peak) if peak > 0 else xi
            self._estimator.note_motion(executed_twist(self.unwrapped, xi), self.model.dt)
            return xi
        if self._plan is None:
            self._k = 0
            self._set_plan(T)
        k = self._k
        self._k += 1
        xi = self._follow(k, T, obs)
        if np.all(np.isfinite(xi)):
            self._estimator.note_motion(executed_twist(self.unwrapped, xi), self.model.dt)
        return xi

    def _set_plan(self, T: Array) -> None:
        self._plan = self.plan(T)
        poses, self._ff, _ = path_poses(self._plan.waypoints, self.model.speed_limits, self.model.dt,
                                        self.speed_fraction)
        self._ref = np.concatenate([self._plan.waypoints[0][None], poses])

    def _follow(self, k: int, T: Array, obs: dict[str, Array]) -> Array:
        """Step 3 at reference index ``k`` (the segment twist plus the pose correction), step 4 past the path."""
        if k < len(self._ff):
            return self._ff[k] - self.gain * log_se3(self._ref[k] @ inv_pose(T)) / self.model.dt
        return self._ibvs.twist(obs)

    def nearest(self, T: Array) -> tuple[int, float, float]:
        """The plan's reference pose nearest the camera pose ``T`` (``cTo``; camera-centre distance in metres plus
        ``0.1 m/rad`` times the rotation angle, :func:`vs_gym.geometry.camera_pose_error`): its index, distance (m)
        and rotation angle (rad)."""
        T = np.asarray(T, dtype=float)
        dm, dr = camera_pose_error(self._ref, inv_pose(T)[:3, 3], T[:3, :3])
        k = int(np.argmin(dm + 0.1 * dr))
        return k, float(dm[k]), float(dr[k])

    @property
    def can_label(self) -> bool:
        return True

    def label(self, observation: dict[str, Array]) -> Array:
        """The planner's action at a state it may not have reached (DAgger, :mod:`agents.learn.imitate`): follow
        the current plan from its reference pose nearest the pose estimate (:meth:`nearest`), or, with no plan
        yet or farther than ``replan_m`` / ``replan_rad`` from it, plan afresh from the estimate. The estimate is
        that of the current features (use ``oracle_pose=True`` for the circle, whose pose has two branches)."""
        obs = {k: np.asarray(v, dtype=float) for k, v in observation.items()}
        T = self._pose(obs["achieved_goal"])
        if self._plan is not None:
            k, dm, dr = self.nearest(T)
            if dm <= self.replan_m and dr <= self.replan_rad:
                return self.action_of(self._follow(k, T, obs))
        self._set_plan(T)
        return self.action_of(self._follow(0, T, obs))

    def policy_info(self) -> dict[str, Any]:
        p = self._plan
        if p is None:
            return {}
        return {"waypoints": [w.tolist() for w in p.waypoints], "certified": bool(p.certified),
                "planning_time_s": float(p.time_s), "plan_steps": int(p.steps), "candidates": int(p.candidates),
                "screened": int(p.screened)}
