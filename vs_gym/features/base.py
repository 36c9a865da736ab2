"""Common interface of a target's feature set."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vs_gym.camera import Camera

Array = NDArray[np.float64]


class FeatureSet(ABC):
    """Features of one target: ``s = project(cTo)``, ``s_dot = interaction(cTo) @ xi`` (see conventions)."""

    #: component names, e.g. ``("x1", "y1", ...)``
    names: tuple[str, ...]
    #: per component: "x", "y" (image coordinates), "n20", "n11", "n02", "a" (moments), for pixel conversion
    kinds: tuple[str, ...]

    @property
    def dim(self) -> int:
        return len(self.names)

    @abstractmethod
    def project(self, cTo: ArrayLike) -> Array:
        """Exact feature vector ``s`` (normalised coordinates) at the relative pose ``cTo``: ``(..., dim)`` for
        poses ``(..., 4, 4)``."""

    @abstractmethod
    def interaction(self, cTo: ArrayLike) -> Array:
        """Interaction matrix ``L`` (dim x 6) at the pose ``cTo``, with the true depths / plane: ``(..., dim, 6)``
        for poses ``(..., 4, 4)``."""

    @abstractmethod
    def keypoints(self, s: ArrayLike) -> Array:
        """Image key points ``(..., k, 2)`` (normalised) of feature vectors ``(..., dim)``."""

    def error_px(self, achieved: ArrayLike, desired: ArrayLike, camera: Camera) -> Array:
        """Largest pixel distance between corresponding key points of two feature vectors through ``camera``'s
        focal lengths (docs/conventions.md, 'Key points and the pixel error'); vectorised over leading axes, with
        the operations of the task core's :func:`vs_gym.core.outcome.error_row` (so the two agree bit for bit)."""
        return self.error_px_to(achieved, self.keypoints(np.asarray(desired, dtype=float)), camera)

    def error_px_to(self, achieved: ArrayLike, desired_keypoints: Array, camera: Camera) -> Array:
        """:meth:`error_px` with the desired features' :meth:`keypoints` given (a controller computes them once per
        goal); the same operations, so the same bits."""
        d = (self.keypoints(np.asarray(achieved, dtype=float)) - desired_keypoints) * np.array([camera.fx, camera.fy])
        d *= d
        return np.sqrt(np.max(d[..., 0] + d[..., 1], axis=-1))

    @abstractmethod
    def min_depth(self, cTo: ArrayLike) -> float | Array:
        """Smallest depth (m) of any part of the target that is imaged (``(...)`` for poses ``(..., 4, 4)``)."""

    def project_depth_batch(self, cTo: Array) -> tuple[Array, Array]:
        """``(project(cTo), min_depth(cTo))`` for poses ``(..., 4, 4)``. The built-in kinds override it as their one
        batched projection (sharing the camera-frame transform; the native batch calls it on every step), and their
        batched ``project`` / ``min_depth`` call it; a kind that keeps this default must batch those two itself."""
        return self.project(cTo), np.asarray(self.min_depth(cTo))

    def facing(self, cTo: ArrayLike) -> bool | NDArray[np.bool_]:
        """False when the target's face is turned away from the camera (self-occlusion); True if not planar.
        Poses ``(..., 4, 4)`` give ``(...)`` booleans."""
        if np.ndim(cTo) <= 2:  # the single-pose fast path
            return True
        return np.ones(np.shape(cTo)[:-2], dtype=bool)

    @abstractmethod
    def occlusion_samples(self, cTo: ArrayLike) -> Array:
        """Target-frame points ``(k, 3)`` whose line of sight must be free (ray tests against obstacles)."""

    def mutual_occlusion(self, cTo: ArrayLike) -> bool | NDArray[np.bool_]:
        """True when one part of the target hides another in the image (e.g. sphere behind sphere); poses
        ``(..., 4, 4)`` give ``(...)`` booleans."""
        if np.ndim(cTo) <= 2:  # the single-pose fast path
            return False
        return np.zeros(np.shape(cTo)[:-2], dtype=bool)

    # --------------------------------------------------------------- the task core's kernels
    def core_view(self, cTo: Array, s_prev: Array, delta: Array, noisy: bool, quantize: bool, cfg: Array,
                  boxes: Array, balls: Array, collide: bool, initial: Any, ext_code: Any, *out: Any) -> None:
        """Run this kind's view kernel (:meth:`vs_gym.core.task.TaskCore.view`; ``out``: the fields of
        :class:`vs_gym.core.task.View`). A new kind implements it with its own kernel module."""
        raise NotImplementedError(f"{type(self).__name__} has no task-core kernels")

    def core_accept(self, cTo: Array, cfg: Array, boxes: Array, balls: Array, collide: bool, cone: Array,
                    ok: Any) -> None:
        """Run this kind's start-acceptance kernel (:meth:`vs_gym.core.task.TaskCore.accept`)."""
        raise NotImplementedError(f"{type(self).__name__} has no task-core kernels")

    def core_sample(self, bitgens: Any, rows: Any, layout: Any, mode: int, prm: Array, goal: Array, max_tries: int,
                    cfg: Array, boxes: Array, balls: Array, collide: bool, cone: Array, out: Array,
                    found: Any) -> None:
        """Run this kind's start-sampling kernel (:meth:`vs_gym.core.task.TaskCore.sample`)."""
        raise NotImplementedError(f"{type(self).__name__} has no task-core kernels")

    def core_keypoints(self, s: Array, kp: Array) -> None:
        """Key points ``kp (N, k, 2)`` of features ``s (N, dim)`` with this kind's kernel."""
        kp[...] = self.keypoints(s)

    # --------------------------------------------------------------- pixel units
    def pixel_affine(self, camera: Camera) -> tuple[Array, Array]:
        """``(scale, offset)`` with ``s_px = scale * s + offset`` (conventions, 'pixel versions')."""
        fx, fy = camera.fx, camera.fy
        table = {
            "x": (fx, camera.cx),
            "y": (fy, camera.cy),
            "n20": (fx * fx, 0.0),
            "n11": (fx * fy, 0.0),
            "n02": (fy * fy, 0.0),
            "a": (fx * fy, 0.0),
        }
        scale = np.array([table[k][0] for k in self.kinds])
        offset = np.array([table[k][1] for k in self.kinds])
        return scale, offset

    def pixel_noise_std(self, camera: Camera, sigma_px: float) -> Array:
        """Per-component standard deviation of ``sigma_px`` pixels of noise on the image coordinates (``x``, ``y``;
        0 on moments), in the units of ``s``."""
        scale, _ = self.pixel_affine(camera)
        return np.where(np.isin(np.array(self.kinds), ["x", "y"]), float(sigma_px) / scale, 0.0)


def make_feature_set(target: Any) -> FeatureSet:
    """The feature set that observes ``target`` (a :class:`vs_gym.targets.Target`): ``target.features``."""
    return target.features
