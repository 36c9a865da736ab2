"""The eye-in-hand camera as a sensor: renders the camera image and, optionally, measures features from it.

:class:`CameraSensor` is what :class:`vs_gym.env.VisualServoEnv` builds for ``obs_mode != "features"`` or
``feature_source="rendered"``; ``observe(cTo, s_true, analytic_reason) -> (s | None, pixels | None, reason | None)``.

* The image comes from a render-only scene (:class:`vs_gym.imaging.render_scene.RenderScene`, its own DIRECT
  client): target, table top, obstacles and, for the Panda, stand-ins of the arm links that a frustum test finds in
  view.
* It is rendered at ``image_size = (W, H)`` with the scenario camera's intrinsics scaled (``Camera.scaled``), or at
  the native size.
* Measured features are returned in normalised coordinates, which do not depend on the resolution: pixels of the
  render camera are converted back with its own (scaled) intrinsics (:mod:`vs_gym.imaging.blob_measurement`).
* A feature block that is not detected or whose blob touches the image border is lost: ``s = None`` and the reason
  is ``"fov"`` for a cut blob (or when the analytic check already says ``"fov"``), else the analytic reason if there
  is one, else :meth:`CameraSensor.unexplained_loss_reason` (``"occlusion"`` when an obstacle or an arm link can
  be in view; ``"self_occlusion"`` for a planar face seen nearly edge-on).

``image_transform`` (None or ``rgb -> rgb``) is applied to every rendered image before it is measured or returned;
:class:`vs_gym.wrappers.ImageNoise` installs one, so that image noise also reaches rendered features.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from vs_gym.features.base import FeatureSet
from vs_gym.features.ellipse import ellipse_extremes
from vs_gym.features.spheres import SpheresFeature
from vs_gym.geometry import inv_pose
from vs_gym.imaging import blob_measurement, sim_scene
from vs_gym.imaging.render_scene import ArmStandIns, RenderScene
from vs_gym.scenarios import Scenario

Array = NDArray[np.float64]


def blob_specs(scenario: Scenario) -> tuple[blob_measurement.BlobSpec, ...]:
    """The blobs that make up the target's feature vector, in feature order (:meth:`Target.blob_specs`)."""
    return scenario.target.blob_specs(scenario.colors, scenario.name)


class CameraSensor:
    """Renders the eye-in-hand image and measures features (module docstring)."""

    def __init__(
        self,
        scenario: Scenario,
        features: FeatureSet,
        plant: Any,
        obs_mode: str = "pixels",
        feature_source: str = "analytic",
        image_size: tuple[int, int] | None = None,
    ) -> None:
        self.scenario, self.features, self.plant = scenario, features, plant
        self.obs_mode, self.feature_source = obs_mode, feature_source
        self.camera = scenario.camera if image_size is None else scenario.camera.scaled(*image_size)
        self.wants_pixels = obs_mode != "features"
        self.pixel_shape = (int(self.camera.height), int(self.camera.width), 3) if self.wants_pixels else None
        self.measures = feature_source == "rendered"
        self.specs = blob_specs(scenario) if self.measures else ()
        self.wTo = np.asarray(scenario.world_target_pose, dtype=float)
        # a features-only sensor never shows its image: the target body and the table are left out (module doc)
        self.render_scene = RenderScene(scenario, draw_body=self.wants_pixels)
        self.arm = ArmStandIns(self.render_scene, plant) if hasattr(plant, "kin") else None
        self.image_transform: Callable[[NDArray[np.uint8]], NDArray[np.uint8]] | None = None
        self.links_in_view = 0
        self._far = self._target_far_distance()
        self._outline = self._outline_samples()
        self._posts = sim_scene.post_segments(scenario)
        self.use_window = True  # render only the part of the image that holds the target (see window())

    def _outline_samples(self) -> Array:
        """Target-frame points whose images bound every rasterised body of the render scene
        (:meth:`vs_gym.targets.Target.outline_samples`); ray-cast bodies are not rasterised."""
        sc = self.scenario
        return np.asarray(sc.target.outline_samples(sc.world_target_pose, sc.table_height), dtype=float)

    def window(self, cTo: Array) -> tuple[int, int, int, int] | None:
        """The part ``(u0, v0, w, h)`` of the image that holds every rasterised body that matters (``w = h = 0``:
        none does), or None when the whole image must be rendered (obstacles, arm links in view, a body at the
        camera plane, or a window over half the image). Without pixel observations, posts matter only where
        they can hide a ball."""
        if self.scenario.obstacles or self.links_in_view:
            return None
        cam, cTo = self.camera, np.asarray(cTo, dtype=float)
        if len(self._outline) == 0:
            return None
        pc = self._outline @ cTo[:3, :3].T + cTo[:3, 3]
        if np.any(pc[:, 2] <= cam.near):
            return None
        spheres = bool(self._posts)
        uv = cam.project(pc)
        pad = 3.0 + (sim_scene.POST_RADIUS * max(cam.fx, cam.fy) / float(pc[:, 2].min()) if spheres else 0.0)
        lo, hi = uv.min(axis=0) - pad, uv.max(axis=0) + pad
        if isinstance(self.features, SpheresFeature) and not self.wants_pixels:
            if self.features.min_depth(cTo) <= cam.near:
                return None
            ext = ellipse_extremes(self.features.moments(cTo))  # exact image extremes of every ball
            box = cam.to_pixels(np.column_stack([ext[:, [0, 1]].ravel(), ext[:, [2, 3]].ravel()]))
            lo, hi = np.maximum(lo, box.min(axis=0) - 3.0), np.minimum(hi, box.max(axis=0) + 3.0)
        u0, v0 = max(0, int(np.floor(lo[0]))), max(0, int(np.floor(lo[1])))
        u1, v1 = min(cam.width, int(np.ceil(hi[0])) + 1), min(cam.height, int(np.ceil(hi[1])) + 1)
        if u1 <= u0 or v1 <= v0:
            return 0, 0, 0, 0
        if (u1 - u0) * (v1 - v0) > 0.5 * cam.width * cam.height:
            return None
        return u0, v0, u1 - u0, v1 - v0

    def _target_far_distance(self) -> float:
        """Bound on the distance from the target origin to any target point (m), for the arm's depth test."""
        return float(self.scenario.target.extent) + 0.01

    def camera_pose(self, cTo: Array) -> Array:
        """``wTc`` of the camera in the render scene (the target sits at ``world_target_pose``)."""
        return self.wTo @ inv_pose(np.asarray(cTo, dtype=float))

    def render(self, cTo: Array) -> NDArray[np.uint8]:
        """The camera image at ``cTo`` (uint8 HxWx3), after ``image_transform``."""
        wTc = self.camera_pose(cTo)
        if self.arm is not None:
            depth = float(np.asarray(cTo)[2, 3]) + self._far
            self.links_in_view = self.arm.update(wTc, self.camera, np.inf if self.wants_pixels else depth)
        window = self.window(cTo) if self.use_window else None
        rgb = self.render_scene.render(self.camera, wTc, background=self.wants_pixels,
                                       analytic_body=self.links_in_view == 0, window=window)
        if self.image_transform is not None:
            rgb = np.ascontiguousarray(self.image_transform(rgb), dtype=np.uint8)
        return rgb

    def measure(self, rgb: NDArray[np.uint8], analytic_reason: str | None = None) -> tuple[Array | None, str | None]:
        """``(s, None)`` from the image, or ``(None, reason)`` if a feature block is lost (module docstring)."""
        blobs = blob_measurement.measure_blobs(rgb, self.specs)
        if any(b is not None and b.on_border for b in blobs):
            return None, "fov"
        if any(b is None for b in blobs):
            return None, analytic_reason or self.unexplained_loss_reason()
        return self.scenario.target.assemble(blobs, self.camera), None

    def unexplained_loss_reason(self) -> str:
        """Why a feature is lost when the analytic checks see nothing wrong: ``"occlusion"`` if something that is
        not the target can be in view (obstacles, arm links), else, for a planar target, ``"self_occlusion"`` (its
        face is seen so nearly edge-on that a marker covers no pixel centre), else ``"occlusion"``."""
        if self.scenario.obstacles or self.links_in_view:
            return "occlusion"
        return "self_occlusion" if self.scenario.target.planar_face else "occlusion"

    def observe(
        self, cTo: Array, s_true: Array | None = None, analytic_reason: str | None = None
    ) -> tuple[Array | None, NDArray[np.uint8] | None, str | None]:
        """Render at ``cTo``; return ``(s_measured | None, pixels | None, reason | None)``."""
        rgb = self.render(cTo)
        s, reason = (None, None)
        if self.measures:
            s, reason = self.measure(rgb, analytic_reason)
        return s, (rgb if self.wants_pixels else None), reason

    def close(self) -> None:
        self.render_scene.close()
