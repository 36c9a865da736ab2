"""Importable SB3 pieces named by dotted path in ``agents/configs/<algo>.yaml`` (RL Baselines3 Zoo format).

The Zoo evaluates ``policy_kwargs`` strings in its own namespace, so a custom feature extractor is reached through
a policy class named by its dotted path (``policy: agents.learn.policies.SACErrorPolicy``), whose default extractor is
:class:`ErrorFeatures`. Importing this module imports torch and Stable-Baselines3.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import torch
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor, NatureCNN
from stable_baselines3.ppo.policies import MultiInputPolicy as _PPOMultiInput
from stable_baselines3.sac.policies import MultiInputPolicy as _SACMultiInput
from stable_baselines3.td3.policies import MultiInputPolicy as _TD3MultiInput

import vs_gym


def error_scale(env: Any) -> list[float]:
    """Per-component factor turning a feature error into (roughly) pixels: ``fx``/``fy`` for coordinates,
    ``f / sqrt(n*)`` for moments (a disc of radius ``r = 2 f sqrt(n)`` px changes ``n`` by ``sqrt(n) dr / f``)."""
    u = env.unwrapped
    scale, _ = u.features.pixel_affine(u.camera)
    kinds = list(u.features.kinds)
    goal = np.abs(np.asarray(u.model.desired_features, dtype=float))
    moments = [i for i, k in enumerate(kinds) if k in ("n20", "n02", "a")]
    typical = float(np.median(goal[moments])) if moments else 1.0
    out = []
    for i, k in enumerate(kinds):
        if k in ("x", "y"):
            out.append(float(scale[i]))
        else:
            f = float(np.sqrt(scale[i]))
            out.append(f / float(np.sqrt(max(goal[i], typical, 1e-9))))
    return out


def env_error_scale(env_id: str, env_kwargs: dict[str, Any] | None = None) -> list[float]:
    """:func:`error_scale` of a fresh ``gym.make(env_id, **env_kwargs)`` (robot ``free`` by default)."""


    env = gym.make(vs_gym.successor_id(env_id), **{"robot": "free", **(env_kwargs or {})})
    try:
        return error_scale(env)
    finally:
        env.close()


def env_for_dimension(dim: int) -> str:
    """The registered vs-gym env id whose goal has ``dim`` features (the fallback when neither ``scale`` nor
    ``env_id`` is given, e.g. the RL Zoo's Optuna samplers replace ``policy_kwargs`` wholesale)."""


    found = []
    for env_id in vs_gym.ENV_IDS:
        env = gym.make(env_id, robot="free")
        if env.observation_space["achieved_goal"].shape[0] == dim:
            found.append(env_id)
        env.close()
    if len(found) != 1:
        raise ValueError(f"ErrorFeatures: {dim} goal features match env ids {found}; give "
                         "features_extractor_kwargs=dict(env_id=...) or scale=[...]")
    return found[0]


class ErrorFeatures(BaseFeaturesExtractor):
    """Goal-error features computed inside the network (so HER relabelling stays consistent)::

        [sign(e) log(1 + |e| / zoom_px), 3 s, 3 s*, extra observation, obstacles, CNN(pixels)],  e = (s - s*) * scale

    (``e`` in px). The log zoom makes a 2 px error an O(1) input change; raw normalised features are ~0.01 per
    pixel. With pixel observations (``obs_mode="pixels"`` / ``"features+pixels"``), SB3's NatureCNN on the image
    (``cnn_dim`` outputs) is appended, so a goal-conditioned agent also sees the camera image.

    ``scale`` (per feature, :func:`error_scale`) may be given, or computed from ``env_id`` and
    ``env_kwargs`` (the form a Zoo config uses: ``features_extractor_kwargs=dict(env_id='vs_gym/PointsFace-v2')``),
    or, with neither, from the one vs-gym env whose goal has as many features (:func:`env_for_dimension`).

    With ``obstacle_obs=True`` (the privileged ``obstacles`` key, ``(8, 14)`` rows in metres,
    docs/conventions.md), the rows are appended flattened; any other key is ignored.
    """

    def __init__(self, observation_space: Any, scale: list[float] | None = None, zoom_px: float = 2.0,
                 cnn_dim: int = 256, env_id: str | None = None, env_kwargs: dict[str, Any] | None = None) -> None:
        dim = observation_space["achieved_goal"].shape[0]
        if scale is None:
            scale = env_error_scale(env_id or env_for_dimension(dim), env_kwargs)
        if len(scale) != dim:
            raise ValueError(f"ErrorFeatures: {len(scale)} scale factors for {dim} features")
        has_obs = "observation" in observation_space.spaces
        self._extra = observation_space["observation"].shape[0] - dim if has_obs else 0
        has_pixels = "pixels" in observation_space.spaces
        self._obstacles = int(np.prod(observation_space["obstacles"].shape)) \
            if "obstacles" in observation_space.spaces else 0
        super().__init__(observation_space, features_dim=3 * dim + self._extra + self._obstacles
                         + (cnn_dim if has_pixels else 0))
        self.register_buffer("scale", torch.as_tensor(scale, dtype=torch.float32))
        self.zoom_px = float(zoom_px)
        if has_pixels and min(observation_space["pixels"].shape[-2:]) < 36:
            raise ValueError(f"the CNN on 'pixels' needs images of at least 36x36 (NatureCNN), got shape "
                             f"{observation_space['pixels'].shape}: raise image_size")
        self.cnn = NatureCNN(observation_space["pixels"], features_dim=cnn_dim) if has_pixels else None

    def forward(self, obs: dict[str, Any]) -> Any:
        s, g = obs["achieved_goal"], obs["desired_goal"]
        e = (s - g) * self.scale
        parts = [torch.sign(e) * torch.log1p(e.abs() / self.zoom_px), 3.0 * s, 3.0 * g]
        if self._extra:
            parts.append(obs["observation"][:, -self._extra:])
        if self._obstacles:
            parts.append(obs["obstacles"].flatten(1))
        if self.cnn is not None:
            parts.append(self.cnn(obs["pixels"]))
        return torch.cat(parts, dim=1)


class PixelGoalFeatures(BaseFeaturesExtractor):
    """What a pixel agent sees: ``[CNN(pixels), 3 s*]`` -- the camera image (SB3's NatureCNN, ``cnn_dim`` outputs)
    and the goal's features, never the current features (``achieved_goal`` stays in the observation only for the
    reward and HER). For ``obs_mode="pixels"``."""

    def __init__(self, observation_space: Any, cnn_dim: int = 256) -> None:
        if "pixels" not in observation_space.spaces:
            raise ValueError("PixelGoalFeatures needs obs_mode='pixels' (an observation with 'pixels')")
        dim = observation_space["desired_goal"].shape[0]
        super().__init__(observation_space, features_dim=cnn_dim + dim)
        self.cnn = NatureCNN(observation_space["pixels"], features_dim=cnn_dim)

    def forward(self, obs: dict[str, Any]) -> Any:
        return torch.cat([self.cnn(obs["pixels"]), 3.0 * obs["desired_goal"]], dim=1)


class KeypointGoalFeatures(BaseFeaturesExtractor):
    """The pixel agent's eyes: ``[k_1 .. k_K, 3 s*]`` -- K image key points found by a spatial soft-argmax
    (Finn et al., "Deep spatial autoencoders", ICRA 2016; docs/agents.md, "A pixel agent") and the goal's
    features, never the current features.

    Full-resolution convolutions (a ``kernel`` x ``kernel`` layer, then 1x1 layers: colour (and edge) filters, no
    down-sampling, so a marker of a few pixels keeps its position) give K heat maps ``h_k``; each key point is the
    expectation of the pixel-centre grid under ``softmax(h_k)``::

        k = sum_ij softmax(h_k)_ij (x_j, y_i),   x_j = (2 j + 1) / W - 1,  y_i = (2 i + 1) / H - 1

    in ``[-1, 1]`` (x right, y down, as the image axes), followed by the heat map's log-sum-exp (how sure it is)."""

    def __init__(self, observation_space: Any, keypoints: int = 8, channels: int = 16, kernel: int = 3) -> None:
        if "pixels" not in observation_space.spaces:
            raise ValueError("KeypointGoalFeatures needs obs_mode='pixels' (an observation with 'pixels')")
        if int(keypoints) < 1 or int(channels) < 1 or int(kernel) not in (1, 3, 5):
            raise ValueError(f"KeypointGoalFeatures: keypoints and channels must be >= 1 and kernel 1, 3 or 5, got "
                             f"{keypoints}, {channels}, {kernel}")
        c, h, w = observation_space["pixels"].shape
        dim = observation_space["desired_goal"].shape[0]
        self.keypoints = int(keypoints)
        super().__init__(observation_space, features_dim=3 * self.keypoints + dim)
        ch = int(channels)
        k = int(kernel)
        self.heat = torch.nn.Sequential(torch.nn.Conv2d(c, ch, k, padding=k // 2), torch.nn.ReLU(),
                                        torch.nn.Conv2d(ch, ch, 1), torch.nn.ReLU(),
                                        torch.nn.Conv2d(ch, self.keypoints, 1))
        xs = (2.0 * torch.arange(w, dtype=torch.float32) + 1.0) / w - 1.0
        ys = (2.0 * torch.arange(h, dtype=torch.float32) + 1.0) / h - 1.0
        self.register_buffer("grid_x", xs.repeat(h))            # pixel (i, j) at flat index i * w + j
        self.register_buffer("grid_y", ys.repeat_interleave(w))

    def soft_argmax(self, heat: Any) -> tuple[Any, Any]:
        """``(B, K, H, W)`` heat maps -> key points ``(B, K, 2)`` and log-sum-exp ``(B, K)``."""
        flat = heat.flatten(2)
        p = torch.softmax(flat, dim=2)
        kp = torch.stack([(p * self.grid_x).sum(2), (p * self.grid_y).sum(2)], dim=2)
        return kp, torch.logsumexp(flat, dim=2)

    def forward(self, obs: dict[str, Any]) -> Any:
        kp, lse = self.soft_argmax(self.heat(obs["pixels"].contiguous(memory_format=torch.channels_last)))
        conf = torch.tanh(lse / 10.0)
        return torch.cat([kp.flatten(1), conf, 3.0 * obs["desired_goal"]], dim=1)


class PixelKeypointPolicy(_PPOMultiInput):
    """An actor-critic ``MultiInputPolicy`` with :class:`KeypointGoalFeatures` (image + goal): the pixel agent
    distilled by :mod:`agents.learn.distill` (its deterministic action is the mean, 7-D with
    :class:`agents.learn.wrappers.LearnedGainAction`)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("features_extractor_class", KeypointGoalFeatures)
        super().__init__(*args, **kwargs)


class PPOPixelPolicy(_PPOMultiInput):
    """PPO's ``MultiInputPolicy`` with :class:`PixelGoalFeatures` (image + goal, no current features)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("features_extractor_class", PixelGoalFeatures)
        super().__init__(*args, **kwargs)


def _with_error_features(kwargs: dict[str, Any]) -> dict[str, Any]:
    kwargs.setdefault("features_extractor_class", ErrorFeatures)
    return kwargs


class SACErrorPolicy(_SACMultiInput):
    """SAC's ``MultiInputPolicy`` with :class:`ErrorFeatures` as the default feature extractor."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **_with_error_features(kwargs))


class TD3ErrorPolicy(_TD3MultiInput):
    """TD3's ``MultiInputPolicy`` with :class:`ErrorFeatures` as the default feature extractor."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **_with_error_features(kwargs))


class PPOErrorPolicy(_PPOMultiInput):
    """PPO's ``MultiInputPolicy`` with :class:`ErrorFeatures` as the default feature extractor."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **_with_error_features(kwargs))


ERROR_POLICIES = {"sac": SACErrorPolicy, "td3": TD3ErrorPolicy, "ppo": PPOErrorPolicy}
