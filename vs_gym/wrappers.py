"""Robustness wrappers: feature noise, detection dropout, camera calibration error, action latency, image noise and
lighting jitter.

Randomness. Every wrapper draws from its own ``numpy`` generator. ``reset(seed=s)`` reseeds it from ``(s, salt)``
(``salt`` fixed per wrapper class, so stacked wrappers use independent streams); the first ``reset`` without a seed
seeds it from the wrapped env's ``np_random`` (itself seeded by ``reset(seed=...)``). Equal seeds give equal
episodes, bit for bit.

Units. Feature noise is given in pixels of the scenario camera and converted per component with the simulator's
intrinsics (``x -> fx``, ``y -> fy``; moments get a relative noise). Feature vectors are the normalised ones of
:mod:`vs_gym.conventions`; the wrappers change ``obs["observation"]`` (its feature part), ``obs["achieved_goal"]``
and, where stated, ``obs["desired_goal"]`` and ``info["features_px"]``. The reward and the success test stay those
of the env (computed from the simulator's own measurement), unless a wrapper terminates the episode itself.
"""

from __future__ import annotations

import zlib
from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from vs_gym.camera import Camera
from vs_gym.env import OBS_BOUND, replace_model
from vs_gym.features.base import FeatureSet
from vs_gym.targets import Target

Array = NDArray[np.float64]


def feature_blocks(target: Target) -> list[NDArray[np.int64]]:
    """Index arrays of the feature blocks that are detected together (:meth:`Target.feature_blocks`): e.g. each
    point ``(x, y)``; the circle's ellipse ``(xg, yg, n20, n11, n02)`` and its marker ``(xm, ym)``; each sphere
    ``(xg, yg, a)``."""
    return target.feature_blocks()


class _SeededWrapper(gym.Wrapper):
    """Owns ``self.rng``, reseeded as described in the module docstring."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.rng: np.random.Generator | None = None
        self._salt = zlib.crc32(type(self).__name__.encode())

    def _seed_rng(self, seed: int | None) -> None:
        if seed is not None:
            self.rng = np.random.default_rng([int(seed), self._salt])
        elif self.rng is None:
            self.rng = np.random.default_rng([int(self.unwrapped.np_random.integers(2**63)), self._salt])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        obs, info = self.env.reset(seed=seed, options=options)
        self._seed_rng(seed)
        self.on_reset()
        return self.observe(obs, info, reset=True)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        obs, info = self.observe(obs, info, reset=False)
        return obs, reward, terminated, truncated, info

    def on_reset(self) -> None:
        """Per-episode draws (after the generator is seeded)."""

    def observe(self, obs: dict, info: dict, reset: bool) -> tuple[dict, dict]:
        return obs, info

    # helpers
    @property
    def _dim(self) -> int:
        return len(self.unwrapped.model.feature_names)

    def _set_features(self, obs: dict, info: dict, s: Array) -> None:
        """Write the feature vector ``s`` into the observation (feature part) and ``info["features_px"]``."""
        s32 = np.clip(s, -OBS_BOUND, OBS_BOUND).astype(np.float32)
        obs["achieved_goal"] = s32
        if "observation" in obs:
            ob = obs["observation"].copy()
            ob[: self._dim] = s32
            obs["observation"] = ob
        u = self.unwrapped
        info["features_px"] = s * u._feat_scale + u._feat_offset


class FeatureNoise(_SeededWrapper):
    """Additive white Gaussian noise on the observed features: ``sigma_px`` pixels on image coordinates and a
    relative ``sigma_moment`` on moments (``n20, n11, n02, a`` scaled by ``1 + N(0, sigma_moment^2)``)."""

    def __init__(self, env: gym.Env, sigma_px: float = 1.0, sigma_moment: float = 0.0) -> None:
        super().__init__(env)
        if not (np.isfinite(sigma_px) and sigma_px >= 0 and np.isfinite(sigma_moment) and sigma_moment >= 0):
            raise ValueError(f"noise levels must be finite and >= 0, got sigma_px={sigma_px}, "
                             f"sigma_moment={sigma_moment}")
        self.sigma_px, self.sigma_moment = float(sigma_px), float(sigma_moment)
        u = self.unwrapped
        self._abs_std = u.features.pixel_noise_std(u.camera, sigma_px)
        self._rel_std = np.where(np.isin(np.array(u.features.kinds), ["x", "y"]), 0.0, sigma_moment)

    def observe(self, obs: dict, info: dict, reset: bool) -> tuple[dict, dict]:
        s = np.asarray(obs["achieved_goal"], dtype=float)
        z = self.rng.standard_normal((2, s.size))
        s_noisy = s + z[0] * self._abs_std + s * z[1] * self._rel_std
        self._set_features(obs, info, s_noisy)
        return obs, info


class DetectionDropout(_SeededWrapper):
    """Each step, each feature block (a point, the circle's ellipse or marker, a sphere) is independently lost with
    probability ``p``. ``mode="hold"``: the lost block keeps its last delivered value (zero-order hold, as a tracker
    would); ``mode="terminate"``: the episode ends with ``termination_reason="occlusion"`` (a lost detection, as the
    rendered sensor reports it) and the env's failure penalty. ``info["dropped"]`` lists the lost blocks' indices.
    Dropout never happens at ``reset``."""

    MODES = ("hold", "terminate")

    def __init__(self, env: gym.Env, p: float = 0.1, mode: str = "hold") -> None:
        super().__init__(env)
        if not (0.0 <= p <= 1.0):
            raise ValueError(f"dropout probability p={p!r} must lie in [0, 1]")
        if mode not in self.MODES:
            raise ValueError(f"mode={mode!r} is not allowed; choose one of {list(self.MODES)}")
        self.p, self.mode = float(p), mode
        u = self.unwrapped
        self.blocks = feature_blocks(u.model.target)
        self._last: Array | None = None

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        obs, info = super().reset(seed=seed, options=options)
        self._last = np.asarray(obs["achieved_goal"], dtype=float).copy()
        info["dropped"] = []
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        lost = np.flatnonzero(self.rng.random(len(self.blocks)) < self.p).tolist()
        info["dropped"] = lost
        s = np.asarray(obs["achieved_goal"], dtype=float).copy()
        if lost and not terminated:
            if self.mode == "hold":
                for b in lost:
                    s[self.blocks[b]] = self._last[self.blocks[b]]
                self._set_features(obs, info, s)
            else:
                terminated = True
                info["is_success"] = False
                info["termination_reason"] = "occlusion"
                reward = float(self.unwrapped.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
        self._last = s
        return obs, reward, terminated, truncated, info


def perturbed_camera(camera: Camera, rel_error: Array) -> Camera:
    """``camera`` with ``fx, fy, cx, cy`` multiplied by ``1 + rel_error`` (4 values), principal point kept inside."""
    e = np.asarray(rel_error, dtype=float)
    cx = float(np.clip(camera.cx * (1.0 + e[2]), 0.0, camera.width))
    cy = float(np.clip(camera.cy * (1.0 + e[3]), 0.0, camera.height))
    return Camera(camera.fx * (1.0 + e[0]), camera.fy * (1.0 + e[1]), cx, cy, camera.width, camera.height,
                  camera.near, camera.far)


def renormalize_affine(features: FeatureSet, true_cam: Camera, model_cam: Camera) -> tuple[Array, Array]:
    """``(a, b)`` with ``s' = a s + b``: features in ``true_cam``'s pixels normalised with ``model_cam``'s intrinsics
    (both through :meth:`~vs_gym.features.base.FeatureSet.pixel_affine`: ``s' = (S_t s + o_t - o_m) / S_m``)."""
    st, ot = features.pixel_affine(true_cam)
    sm, om = features.pixel_affine(model_cam)
    return st / sm, (ot - om) / sm


def renormalize(s: Array, features: FeatureSet, true_cam: Camera, model_cam: Camera) -> Array:
    """Features measured in pixels by ``true_cam`` and normalised with ``model_cam``'s intrinsics."""
    a, b = renormalize_affine(features, true_cam, model_cam)
    return np.asarray(s, dtype=float) * a + b


class CalibrationError(_SeededWrapper):
    """The controller's camera model differs from the simulator's: ``fx, fy, cx, cy`` are each off by a relative
    error drawn uniformly from ``[-rel_error, rel_error]`` (``resample="episode"``: at every reset; ``"once"``: at the
    first reset), or by the fixed relative errors ``errors=(efx, efy, ecx, ecy)``.

    * ``env.unwrapped.model`` becomes a copy whose ``camera`` is the perturbed one (what policies read); the simulator
      keeps projecting with the true camera (``env.unwrapped.camera``). ``model.desired_features`` is left as it is,
      because the env's success test compares against it.
    * The features the controller receives are the pixels of the true camera normalised with the perturbed
      intrinsics (:func:`renormalize`): ``obs["observation"]`` (feature part), ``obs["achieved_goal"]`` and
      ``obs["desired_goal"]`` (the goal image, measured by the same camera). ``info["features_px"]`` stays in true
      pixels. ``self.model_camera`` and ``self.errors`` give the current perturbation.
    """

    def __init__(self, env: gym.Env, rel_error: float = 0.05, errors: Any = None, resample: str = "episode") -> None:
        super().__init__(env)
        if resample not in ("episode", "once"):
            raise ValueError(f"resample={resample!r} must be 'episode' or 'once'")
        if not (np.isfinite(rel_error) and 0.0 <= rel_error < 0.5):
            raise ValueError(f"rel_error={rel_error!r} must lie in [0, 0.5)")
        self.rel_error, self.resample = float(rel_error), resample
        self.fixed = None if errors is None else np.asarray(errors, dtype=float).reshape(4)
        self.errors: Array | None = None
        self.model_camera: Camera | None = None

    def on_reset(self) -> None:
        u = self.unwrapped
        if self.fixed is not None:
            self.errors = self.fixed.copy()
        elif self.errors is None or self.resample == "episode":
            self.errors = self.rng.uniform(-self.rel_error, self.rel_error, size=4)
        self.model_camera = perturbed_camera(u.camera, self.errors)
        u.model = replace_model(u.model, camera=self.model_camera)
        self._affine = renormalize_affine(u.features, u.camera, self.model_camera)

    def observe(self, obs: dict, info: dict, reset: bool) -> tuple[dict, dict]:
        u = self.unwrapped
        if u.model.camera is not self.model_camera:  # the env rebuilt its model (e.g. a new goal_pose)
            u.model = replace_model(u.model, camera=self.model_camera)
        a, b = self._affine
        px = info.get("features_px")
        self._set_features(obs, info, np.asarray(obs["achieved_goal"], dtype=float) * a + b)
        if px is not None:
            info["features_px"] = px
        g = np.asarray(obs["desired_goal"], dtype=float) * a + b
        obs["desired_goal"] = np.clip(g, -OBS_BOUND, OBS_BOUND).astype(np.float32)
        return obs, info


class ActionLatency(gym.Wrapper):
    """The plant executes each action ``steps`` control periods late: the action given at step ``t`` is executed at
    step ``t + steps``; the first ``steps`` steps of an episode execute the zero action (the camera at rest).
    ``info["executed_action"]`` is the action the env executed. No randomness; a reset empties the queue."""

    def __init__(self, env: gym.Env, steps: int = 1) -> None:
        super().__init__(env)
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
            raise ValueError(f"latency steps={steps!r} must be an integer >= 1")
        self.steps = int(steps)
        self._queue: deque[NDArray[np.float32]] = deque()

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        self._queue.clear()  # before the env resets: a failed reset leaves no stale action behind
        obs, info = self.env.reset(seed=seed, options=options)
        zero = np.zeros(self.action_space.shape, dtype=self.action_space.dtype)
        self._queue.extend(zero.copy() for _ in range(self.steps))
        return obs, info

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        a = np.asarray(action, dtype=self.action_space.dtype)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action of shape {a.shape} given; expected {self.action_space.shape}")
        if not self._queue:
            raise RuntimeError("ActionLatency.step before reset")
        executed = self._queue.popleft()
        self._queue.append(a.copy())
        obs, reward, terminated, truncated, info = self.env.step(executed)
        info["executed_action"] = executed
        return obs, reward, terminated, truncated, info


class ImageNoise(_SeededWrapper):
    """Photometric perturbations of the camera image: per episode a lighting change (global gain
    ``1 + U(-brightness, brightness)``, per-channel colour gains ``1 + U(-color, color)`` and a linear illumination
    gradient across the image of relative amplitude ``U(-gradient, gradient)`` in a random direction); per step
    additive Gaussian pixel noise of standard deviation ``noise_std`` (grey levels). Values are clipped to 0..255.

    With ``feature_source="rendered"`` the perturbed image is also the one features are measured from (the wrapper
    installs itself as the sensor's ``image_transform``); otherwise only ``obs["pixels"]`` changes.
    """

    def __init__(
        self, env: gym.Env, noise_std: float = 4.0, brightness: float = 0.2, color: float = 0.05,
        gradient: float = 0.1,
    ) -> None:
        super().__init__(env)
        for name, v in (("noise_std", noise_std), ("brightness", brightness), ("color", color),
                        ("gradient", gradient)):
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{name}={v!r} must be finite and >= 0")
        sensor = getattr(self.unwrapped, "_sensor", None)
        if sensor is None or getattr(sensor, "pixel_shape", None) is None and not getattr(sensor, "measures", False):
            raise ValueError("ImageNoise needs a camera image: make the env with obs_mode='pixels' or "
                             "'features+pixels', or feature_source='rendered'")
        self.noise_std, self.brightness, self.color, self.gradient = noise_std, brightness, color, gradient
        self._sensor = sensor
        self._gain: NDArray[np.float32] | None = None
        sensor.image_transform = self.transform

    def on_reset(self) -> None:
        H, W = int(self._sensor.camera.height), int(self._sensor.camera.width)
        r = self.rng
        g = (1.0 + r.uniform(-self.brightness, self.brightness)) * (1.0 + r.uniform(-self.color, self.color, 3))
        ang = r.uniform(0.0, 2.0 * np.pi)
        amp = r.uniform(-self.gradient, self.gradient)
        u = (np.arange(W) - 0.5 * (W - 1)) / max(W, H)
        v = (np.arange(H) - 0.5 * (H - 1)) / max(W, H)
        ramp = 1.0 + amp * 2.0 * (np.cos(ang) * u[None, :] + np.sin(ang) * v[:, None])
        self._gain = (ramp[:, :, None] * g[None, None, :]).astype(np.float32)

    def transform(self, rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """The perturbed image (identity before the first reset)."""
        if self._gain is None or self.rng is None:
            return rgb
        img = rgb.astype(np.float32) * self._gain
        if self.noise_std > 0:
            img += self.rng.standard_normal(img.shape, dtype=np.float32) * np.float32(self.noise_std)
        return np.clip(img + 0.5, 0, 255).astype(np.uint8)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> tuple[Any, dict]:
        # seed and draw the lighting first: the env renders the episode's first image inside its reset
        self._seed_rng(seed)
        self.on_reset()
        return self.env.reset(seed=seed, options=options)

    def close(self) -> None:
        if getattr(self._sensor, "image_transform", None) == self.transform:
            self._sensor.image_transform = None
        super().close()


__all__ = ["FeatureNoise", "DetectionDropout", "CalibrationError", "ImageNoise", "feature_blocks", "renormalize",
           "renormalize_affine", "perturbed_camera"]
