"""``VisualServoEnv``: the constrained visual-servoing task, composed from camera, features, plant and checks.

One step, in one direction (``docs/architecture.md``): action -> twist -> plant -> ``cTo`` -> features ->
visibility -> reward / termination -> observation. Conventions: :mod:`vs_gym.conventions`.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from vs_gym.camera import MAX_IMAGE_SIDE, MIN_IMAGE_SIDE
from vs_gym.core.reasons import CODE, COLLISION, FAILURES, NONE, REASONS, TERMINATION_REASONS  # noqa: F401 (re-exported)
from vs_gym.core.task import TaskCore, View
from vs_gym.geometry import as_rigid_pose
from vs_gym.model import TaskModel
from vs_gym.obstacles import MAX_OBSTACLES, OBSTACLE_FIELDS, obstacle_observation, obstacle_table
from vs_gym.plants.base import Plant
from vs_gym.scenarios import Scenario, load_scenario
from vs_gym.visibility import admissible_cone, check_visibility

Array = NDArray[np.float64]

ROBOTS = ("free", "panda")
CONTROLS = ("twist", "joints")
REWARD_TYPES = ("dense", "sparse")
OBS_MODES = ("features", "pixels", "features+pixels")
FEATURE_SOURCES = ("analytic", "rendered")
ENV_KWARGS = (
    "scenario", "robot", "control", "reward_type", "feature_noise_px", "obs_mode", "feature_source",
    "image_size", "render_mode", "obstacle_obs",
)
#: bound of the feature boxes of the observation space (normalised units)
OBS_BOUND = 10.0


def _choice(name: str, value: Any, allowed: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in allowed:
        raise ValueError(f"{name}={value!r} is not allowed; choose one of {list(allowed)}")
    return value


#: the ``initial`` flags of the core's one row (never written)
_INITIAL, _STEPPED = np.ones(1, dtype=bool), np.zeros(1, dtype=bool)

#: candidate starts a reset draws before it fails
MAX_START_TRIES = 5000


class VisualServoEnv(gym.Env):
    """Bring the image of a target to a goal image without losing sight of it.

    Observation: ``Dict(observation, achieved_goal, desired_goal[, pixels][, obstacles])``; ``achieved_goal`` is the
    current feature vector ``s`` and ``desired_goal`` the goal ``s*`` (normalised coordinates;
    ``model.feature_names``); ``obstacle_obs=True`` adds ``obstacles``, the scenario's obstacles in the camera frame
    (``(MAX_OBSTACLES, 14)``, padded, with a validity flag; docs/conventions.md, 'Obstacle observation').
    Action: ``[-1, 1]^6``, the camera twist ``(v, w)`` divided by the speed limits (``control="twist"``), or joint
    velocities divided by their limits (``control="joints"``, Panda only).
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": 20}

    def __init__(
        self,
        scenario: str | Path | Scenario = "pointsface",
        robot: str = "panda",
        control: str = "twist",
        reward_type: str = "dense",
        feature_noise_px: float = 0.0,
        obs_mode: str = "features",
        feature_source: str = "analytic",
        image_size: tuple[int, int] | None = None,
        render_mode: str | None = None,
        obstacle_obs: bool = False,
        **unknown: Any,
    ) -> None:
        if unknown:
            raise ValueError(f"unknown keyword argument(s) {sorted(unknown)}; allowed: {list(ENV_KWARGS)}")
        self._init_kwargs = dict(
            scenario=scenario, robot=robot, control=control, reward_type=reward_type,
            feature_noise_px=feature_noise_px, obs_mode=obs_mode, feature_source=feature_source,
            image_size=image_size, render_mode=render_mode, obstacle_obs=obstacle_obs,
        )
        self.robot = _choice("robot", robot, ROBOTS)
        self.control = _choice("control", control, CONTROLS)
        if self.control == "joints" and self.robot != "panda":
            raise ValueError("control='joints' needs robot='panda' (the free camera has no joints)")
        self.reward_type = _choice("reward_type", reward_type, REWARD_TYPES)
        self.obs_mode = _choice("obs_mode", obs_mode, OBS_MODES)
        self.feature_source = _choice("feature_source", feature_source, FEATURE_SOURCES)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode={render_mode!r} is not allowed; choose one of [None, 'rgb_array', 'human']")
        self.render_mode = render_mode
        self._show = False  # human mode with a display: windows are opened
        if render_mode == "human":
            import warnings

            from vs_gym.imaging.views import NO_DISPLAY_WARNING, display_available

            self._show = display_available()
            if not self._show:  # e.g. Gymnasium's check_env makes every declared render mode, headless too
                warnings.warn(NO_DISPLAY_WARNING, stacklevel=2)
        if isinstance(feature_noise_px, bool) or not isinstance(feature_noise_px, (int, float)) or not (
            math.isfinite(feature_noise_px) and feature_noise_px >= 0
        ):
            raise ValueError(f"feature_noise_px={feature_noise_px!r} must be a finite number >= 0")
        self.feature_noise_px = float(feature_noise_px)
        if image_size is not None:
            ok = (
                isinstance(image_size, (tuple, list))
                and len(image_size) == 2
                and all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in image_size)
                and min(image_size) >= MIN_IMAGE_SIDE
            )
            if not ok:
                raise ValueError(f"image_size={image_size!r} must be a pair of integers (width, height), each at least "
                                 f"{MIN_IMAGE_SIDE} pixels")
            if max(image_size) > MAX_IMAGE_SIDE:
                raise ValueError(f"image_size={image_size!r}: each side must be at most {MAX_IMAGE_SIDE} pixels")
        self.image_size = None if image_size is None else (int(image_size[0]), int(image_size[1]))
        if not isinstance(obstacle_obs, (bool, np.bool_)):
            raise ValueError(f"obstacle_obs={obstacle_obs!r} must be True or False")
        self.obstacle_obs = bool(obstacle_obs)

        if not isinstance(scenario, (str, Path, Scenario)):
            raise ValueError(f"scenario={scenario!r} must be a scenario name, a .yaml path or a Scenario")
        self.scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        sc = self.scenario
        self.features = sc.target.make_features()
        self.camera = sc.camera
        self._set_goal(sc.goal_pose)

        self.plant: Plant = self._make_plant()
        self._sensor = self._make_sensor()

        dim = self.features.dim
        n_obs = dim + (self.plant.n_joints if self.control == "joints" else 0)
        box = lambda n: spaces.Box(-OBS_BOUND, OBS_BOUND, shape=(n,), dtype=np.float32)  # noqa: E731
        obs_spaces: dict[str, spaces.Space] = {}
        if self.obs_mode != "pixels":
            obs_spaces["observation"] = box(n_obs)
        obs_spaces["achieved_goal"] = box(dim)
        obs_spaces["desired_goal"] = box(dim)
        if self._sensor is not None and self._sensor.pixel_shape is not None:
            obs_spaces["pixels"] = spaces.Box(0, 255, shape=self._sensor.pixel_shape, dtype=np.uint8)
        self._obstacle_table = obstacle_table(sc.obstacles) if self.obstacle_obs else None
        if self.obstacle_obs:
            obs_spaces["obstacles"] = spaces.Box(-np.inf, np.inf, shape=(MAX_OBSTACLES, len(OBSTACLE_FIELDS)),
                                                 dtype=np.float32)
        self.observation_space = spaces.Dict(obs_spaces)
        n_act = 6 if self.control == "twist" else self.plant.n_joints
        self.action_space = spaces.Box(-1.0, 1.0, shape=(n_act,), dtype=np.float32)

        self._limits = self.model.speed_limits
        self._limits_list = [float(x) for x in self._limits]
        self._feat_scale, self._feat_offset = self.features.pixel_affine(self.camera)
        self._noise_std = self.features.pixel_noise_std(self.camera, self.feature_noise_px)
        self._custom_goal = False
        self._noisy = bool(self._noise_std.any())
        self._cone = admissible_cone(self.camera, self.scenario.target.extent) if self.scenario.sampler.admissible \
            else None
        self._cTo: Array | None = None
        self._s_obs: Array = self._goal32.astype(np.float64)
        self._err_px = float("nan")
        self._steps = 0
        self._hold = np.zeros(1, dtype=np.int64)
        self._anchor = np.zeros((1, 4, 4))  # the current hold's first pose (success v2's settle test)
        self._failed_reset: str | None = None  # why the last reset raised (step refuses until a reset succeeds)

    # ------------------------------------------------------------------ construction helpers
    def _make_model(self, goal_pose: Array) -> TaskModel:
        sc = self.scenario
        reason, margin, s_goal = check_visibility(self.features, goal_pose, sc.camera, sc.fov_margin_px, sc.obstacles)
        if reason is not None:
            raise ValueError(f"goal_pose is not visible ({reason}, min margin {margin:.1f} px)")
        s_goal.setflags(write=False)
        gp = np.array(goal_pose, dtype=float)
        gp.setflags(write=False)
        return TaskModel(
            camera=sc.camera, target=sc.target, goal_pose=gp, desired_features=s_goal,
            feature_names=self.features.names, dt=sc.dt, max_linear_speed=sc.max_linear_speed,
            max_angular_speed=sc.max_angular_speed, success_threshold_px=sc.success_threshold_px,
            success_hold_steps=sc.success_hold_steps, fov_margin_px=sc.fov_margin_px,
            max_episode_steps=sc.max_episode_steps, success_settle_m=sc.success_settle_m,
            success_settle_rad=sc.success_settle_rad, obstacles=tuple(sc.obstacles),
        )

    def _set_goal(self, goal_pose: Array, model: TaskModel | None = None) -> None:
        """Build ``model`` for ``goal_pose`` and keep the simulator's own copy of the goal (float32-exact, like the
        observation): wrappers may replace ``model`` to mislead a controller, never what counts as success."""
        self.model = self._make_model(goal_pose) if model is None else model
        self._goal32 = self.model.desired_features.astype(np.float32)
        self._goal_kp = self.features.keypoints(self._goal32.astype(np.float64))
        self.core = TaskCore(self.features, self.camera, self.scenario, self.model.goal_pose, self._goal_kp,
                             self.reward_type, collide=self.robot == "free", obs_bound=OBS_BOUND)

    def _make_plant(self) -> Plant:
        if self.robot == "free":
            from vs_gym.plants.free import FreeCameraPlant

            return FreeCameraPlant(self.scenario.obstacles, self.scenario.camera_radius)
        from vs_gym.plants.panda import PandaPlant

        return PandaPlant(self.scenario, gui=self._show)

    def _make_sensor(self) -> Any:
        if self.obs_mode == "features" and self.feature_source == "analytic":
            return None
        from vs_gym.imaging.camera_sensor import CameraSensor

        return CameraSensor(
            scenario=self.scenario, features=self.features, plant=self.plant, obs_mode=self.obs_mode,
            feature_source=self.feature_source, image_size=self.image_size,
        )

    # ------------------------------------------------------------------ actions
    def action_to_twist(self, action: Any) -> Array:
        """Camera twist ``(v, w)`` (m/s, rad/s) of a normalised action in ``[-1, 1]^6``."""
        return self._validate_action(action, n=6) * self._limits

    def twist_to_action(self, twist: Any) -> Array:
        """Normalised action of a camera twist, saturated by the speed limits with its direction kept."""
        try:
            xi = np.asarray(twist, dtype=float)
        except (TypeError, ValueError):
            xi = None
        values = xi.tolist() if xi is not None and xi.shape == (6,) else None
        if values is None or not all(map(math.isfinite, values)):
            raise ValueError(f"twist must be 6 finite numbers (v, w), got {twist!r}")
        # Python floats: the same IEEE divisions as the array expression, without numpy's per-call cost
        a = [v / lim for v, lim in zip(values, self._limits_list)]
        peak = max(abs(x) for x in a)
        return np.array([x / peak for x in a] if peak > 1.0 else a)

    def _validate_action(self, action: Any, n: int | None = None) -> Array:
        n = self.action_space.shape[0] if n is None else n
        try:
            a = np.asarray(action, dtype=float)
        except (TypeError, ValueError) as e:
            raise ValueError(f"action must be {n} numbers, got {action!r}") from e
        if a.shape != (n,):
            raise ValueError(f"action must have shape ({n},), got shape {a.shape}: {action!r}")
        values = a.tolist()
        if not (max(values) <= 1.0 and min(values) >= -1.0) or sum(values) * 0.0 != 0.0:  # nan/inf: the slow path
            if not np.all(np.isfinite(a)):
                raise ValueError(f"action contains NaN or inf: {values}")
            if max(values) > 1.0 + 1e-6 or min(values) < -1.0 - 1e-6:
                raise ValueError(f"action components must lie in [-1, 1], got {values}")
            a = np.clip(a, -1.0, 1.0)
        return a

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[dict, dict]:
        """Start an episode. Atomic: a reset that raises (bad option, unreachable pose) leaves the env needing a
        reset, and :meth:`step` refuses to go on with the old episode until one succeeds; a bad ``seed`` changes no
        generator."""
        self._cTo = None
        try:
            check_seed(seed)
            super().reset(seed=seed)
            obs, info = self._reset(options)
        except Exception as e:
            self._failed_reset = f"{type(e).__name__}: {e}"
            raise
        self._failed_reset = None
        return obs, info

    def _reset(self, options: dict[str, Any] | None) -> tuple[dict, dict]:
        if options is not None and not isinstance(options, dict):
            raise ValueError(f"reset options must be a dict, got {type(options).__name__}")
        options = dict(options or {})
        extra = set(options) - {"initial_pose", "goal_pose"}
        if extra:
            raise ValueError(f"unknown reset option(s) {sorted(extra)}; allowed: ['goal_pose', 'initial_pose']")
        if "goal_pose" in options:
            goal = as_rigid_pose(options["goal_pose"], "goal_pose")
            model = self._make_model(goal)  # raises if the goal view is not visible
            if self.robot == "panda":
                try:
                    self.plant.reset(goal)  # one IK solve: an unreachable goal fails here, not in 5000 samples
                except ValueError as e:
                    raise ValueError(f"goal_pose is not reachable by the arm: {e}") from e
            self._set_goal(goal, model)
        elif self._custom_goal:
            self._set_goal(self.scenario.goal_pose)
        self._custom_goal = "goal_pose" in options
        sc = self.scenario
        if "initial_pose" in options:
            cTo = as_rigid_pose(options["initial_pose"], "initial_pose")
            reason, margin, _ = check_visibility(self.features, cTo, sc.camera, sc.fov_margin_px, sc.obstacles)
            if reason is not None:
                raise ValueError(f"initial_pose is not visible: {reason} (min feature margin {margin:.1f} px)")
            distance = float(np.linalg.norm(cTo[:3, 3]))
            if self._sensor is not None and distance >= sc.camera.far:
                raise ValueError(f"initial_pose puts the target {distance:.2f} m away, beyond the rendered camera's "
                                 f"far plane ({sc.camera.far} m)")
            self.plant.reset(cTo)  # raises ValueError if the arm cannot reach it
            if self.plant.in_collision():
                raise ValueError("initial_pose collides with an obstacle (the free camera's body is a ball of "
                                 f"camera_radius = {sc.camera_radius} m)")
        else:
            self._sample_initial_pose()
        self._steps = 0
        self._hold = np.zeros(1, dtype=np.int64)
        self._cTo = self.plant.cTo
        obs, _, _, info = self._evaluate(initial=True)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _sample_initial_pose(self, max_tries: int = MAX_START_TRIES) -> None:
        """Rejection-sample a start from the scenario's sampler (:mod:`vs_gym.samplers`): the first candidate
        that the task core accepts (every feature inside the image with ``min_margin_px``, inside V' if
        asked, the free camera's ball collision-free; :meth:`vs_gym.core.task.TaskCore.accept`) and that the plant
        reaches without collision."""
        sc, rng, sampler = self.scenario, self.np_random, self.scenario.sampler
        last_err = "no candidate was visible"
        tries = 0
        while tries < max_tries:
            # one call's uniforms, mapped as the native batch maps them (the same starts, bit for bit)
            cand, valid = sampler.poses_from(sampler.draw_batch([rng])[0], self.model.goal_pose, sc.camera)
            ok = self.core.accept(cand, sampler.min_margin_px, self._cone) & valid
            tries += int(valid.sum())
            for k in np.flatnonzero(ok):
                try:
                    self.plant.reset(cand[k])
                except ValueError as e:
                    last_err = str(e)
                    continue
                if self.plant.in_collision():
                    last_err = "the camera or the arm collides at the sampled start"
                    continue
                return
        raise RuntimeError(f"could not sample a valid initial pose in {max_tries} tries ({last_err})")

    def step(self, action: Any) -> tuple[dict, float, bool, bool, dict]:
        if self._cTo is None:
            if self._failed_reset:
                raise RuntimeError(f"the last reset() failed ({self._failed_reset}); call reset() again before step()")
            raise RuntimeError("call reset() before step()")
        a = self._validate_action(action)
        if self.control == "twist":
            self.plant.apply_twist(a * self._limits, self.model.dt)
        else:
            self.plant.apply_joint_velocities(a, self.model.dt)
        self._steps += 1
        self._cTo = self.plant.cTo
        obs, reward, terminated, info = self._evaluate()
        if self.render_mode == "human":
            self.render()
        return obs, reward, terminated, False, info

    def _evaluate(self, initial: bool = False) -> tuple[dict, float, bool, dict]:
        """Features, visibility, success hold, reward and info of the current pose, from the task core (``N = 1``);
        the plant adds its own collision test (the arm), the sensor its measured features (rendered)."""
        cTo = np.ascontiguousarray(self._cTo, dtype=float)
        C = cTo.reshape(1, 4, 4)
        init = _INITIAL if initial else _STEPPED
        ext = None
        if self.robot != "free" and not initial and self.plant.in_collision():
            ext = np.array([COLLISION], dtype=np.int64)
        delta = None
        if self._noisy:  # drawn from the env's generator, as every step
            delta = (self.np_random.normal(size=self.features.dim) * self._noise_std).reshape(1, -1)
        view = self.core.view(C, self._s_obs.reshape(1, -1), init, ext, delta, scratch=True)
        pixels = None
        if self._sensor is not None:
            view, pixels = self._sense(cTo, view)
        hold = self._hold
        out = self.core.outcome(C, view, init, hold, self._anchor, scratch=True)
        s32 = view.s32[0]
        obs = self._observation(s32, pixels)
        self._s_obs = view.s_obs[0]
        err_true = float(out.err_px[0])
        self._err_px = err_true
        code = int(out.code[0])
        terminated = bool(out.terminated[0])
        info = {
            "is_success": bool(out.success[0]),
            "termination_reason": REASONS[code] if terminated else None,
            "features_px": out.px_obs[0],
            "features_px_true": out.px_true[0],
            "feature_error_px": err_true,
            "target_pose_cam": cTo.copy(),
            "min_fov_margin_px": float(view.margin_px[0]),
            "hold_steps": int(hold[0]),
            "pose_error_m": float(out.pose_m[0]),
            "pose_error_rad": float(out.pose_rad[0]),
            "steps": self._steps,
        }
        return obs, float(out.reward[0]), terminated, info

    def _sense(self, cTo: Array, view: View) -> tuple[View, NDArray[np.uint8] | None]:
        """The rendered sensor's part of a view: its image, and with ``feature_source="rendered"`` the measured
        features in place of the exact ones (a lost measurement is a termination, the sensor saying why)."""
        code = int(view.code[0])
        reason = REASONS[code]
        s_true = view.s_true[0]
        s_meas, pixels, sensor_reason = self._sensor.observe(cTo, s_true, reason)
        if self.feature_source != "rendered":
            return view, pixels
        if s_meas is None:
            if code == NONE:
                code = CODE[sensor_reason or "occlusion"]
            s_raw = view.s_obs
        else:
            s_raw = np.asarray(s_meas)
        s32, s_obs, kp, altered = self.core.observe_measured(view.s_true, s_raw, clip=code != NONE or self._noisy)
        if s_meas is not None:
            altered = np.ones(1, dtype=bool)  # measured: the reward reads its own key points
        return view._replace(s32=s32, s_obs=s_obs, kp_obs=kp, altered=altered,
                             code=np.array([code], dtype=np.int64)), pixels

    def _observation(self, s32: NDArray[np.float32], pixels: NDArray[np.uint8] | None) -> dict[str, Any]:
        """The observation Dict of the observed features ``s32`` (rounded and clipped by the core)."""
        obs: dict[str, Any] = {}
        if self.obs_mode != "pixels":
            if self.control == "joints":
                obs["observation"] = np.concatenate([s32, self.plant.joint_observation().astype(np.float32)])
            else:
                obs["observation"] = s32.copy()
        obs["achieved_goal"] = s32
        obs["desired_goal"] = self._goal32.copy()
        if pixels is not None:
            obs["pixels"] = pixels
        if self._obstacle_table is not None:
            obs["obstacles"] = obstacle_observation(self._obstacle_table, self._cTo)[0]
        return obs

    # ------------------------------------------------------------------ state a viewer or a batch may read
    @property
    def pose(self) -> Array | None:
        """The current ``cTo`` (None before the first reset)."""
        return self._cTo

    @property
    def observed_features(self) -> Array:
        """The features of the last observation (float64; the goal's before the first reset)."""
        return self._s_obs

    @property
    def goal_keypoints(self) -> Array:
        """Key points ``(k, 2)`` of the goal features (normalised), as the error to the goal uses them."""
        return self._goal_kp

    @property
    def goal_observation(self) -> NDArray[np.float32]:
        """The goal features ``s*`` as the observation holds them (float32)."""
        return self._goal32

    @property
    def steps(self) -> int:
        """Steps taken in the current episode."""
        return self._steps

    @property
    def feature_error_px(self) -> float:
        """``info["feature_error_px"]`` of the last reset or step (nan before the first)."""
        return self._err_px

    @property
    def noise_std(self) -> Array:
        """Per-component standard deviation of the feature noise (units of ``s``; zeros without noise)."""
        return self._noise_std

    @property
    def start_cone(self) -> tuple[float, float, float] | None:
        """Seed 000's admissible set ``(alpha, beta, d)`` where the sampler asks for starts inside it, else None."""
        return self._cone

    # ------------------------------------------------------------------ reward (vectorised, HER-compatible)
    def error_px(self, achieved: Any, desired: Any) -> Array:
        """Largest pixel distance between corresponding key points (conventions, 'Key points'); vectorised over
        leading axes (the error :meth:`compute_reward` and reward wrappers use)."""
        return self.features.error_px(achieved, desired, self.camera)

    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        """Dense: ``-min(err_px / reward_scale_px, 1)``; sparse: ``-1`` until success. Minus ``failure_penalty``
        on a failure termination (``info["termination_reason"]`` other than success). Vectorised over batches."""
        err = self.error_px(achieved_goal, desired_goal)
        sc = self.scenario
        if self.reward_type == "dense":
            r = -np.minimum(err / sc.reward_scale_px, 1.0)
        else:
            r = -(err >= sc.success_threshold_px).astype(float)
        return r - sc.failure_penalty * failure_mask(info, np.shape(err))


    # ------------------------------------------------------------------ rendering, pickling, closing
    def render(self) -> NDArray[np.uint8] | None:
        """``rgb_array``: the external view (uint8 HxWx3). ``human``: show the external view and the eye-in-hand
        image (features drawn) in a window, and for the Panda the simulation in PyBullet's GUI; returns None."""
        if self.render_mode == "human":
            if self._show and self._cTo is not None:
                from vs_gym.imaging.views import render_human

                render_human(self)
            return None
        if self.render_mode != "rgb_array":
            return None
        from vs_gym.imaging.render_scene import external_view

        return external_view(self)

    def close(self) -> None:
        if "vs_gym.imaging.render_scene" in sys.modules:  # something may have been viewed: close its scenes
            from vs_gym.imaging.views import close_views

            close_views(self)
        if getattr(self, "_sensor", None) is not None:
            self._sensor.close()
        if getattr(self, "plant", None) is not None:
            self.plant.close()

    def __getstate__(self) -> dict[str, Any]:
        state = {k: v for k, v in self.__dict__.items() if k not in ("plant", "_sensor")}
        state["_plant_state"] = self.plant.get_state()
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        plant_state = state.pop("_plant_state")
        self.__dict__.update(state)
        if getattr(self, "_show", False):  # a window only where this process has a display
            from vs_gym.imaging.views import display_available

            self._show = display_available()
        self.plant = self._make_plant()
        self.plant.set_state(plant_state)
        self._sensor = self._make_sensor()


def check_seed(seed: Any) -> None:
    """``ValueError`` naming ``seed`` unless it is None or an integer >= 0 (what Gymnasium's seeding accepts)."""
    if seed is None:
        return
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed={seed!r} must be None or an integer >= 0")


def failure_mask(info: Any, shape: tuple[int, ...]) -> Array:
    """1.0 where ``info`` reports a failure termination (dict, or a sequence/array of dicts)."""
    def one(d: Any) -> float:
        reason = d.get("termination_reason") if isinstance(d, dict) else None
        return float(reason in FAILURES)

    if isinstance(info, dict) or info is None:
        return np.full(shape, one(info) if info else 0.0)
    return np.array([one(d) for d in np.asarray(info, dtype=object).ravel()]).reshape(shape)


def replace_model(model: TaskModel, **changes: Any) -> TaskModel:
    """``dataclasses.replace`` for the frozen model (used by wrappers, e.g. calibration error)."""
    return dataclasses.replace(model, **changes)
