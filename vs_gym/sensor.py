"""The eye-in-hand camera as a sensor: renders the camera image and, optionally, measures features from it.

:class:`CameraSensor` is what :class:`vs_gym.env.VisualServoEnv` builds for ``obs_mode != "features"`` or
``feature_source="rendered"``; ``observe(cTo, s_true, analytic_reason) -> (s | None, pixels | None, reason | None)``.

* The image comes from a render-only scene (:class:`vs_gym.render.RenderScene`, its own DIRECT client): target,
  table top, obstacles and, for the Panda, stand-ins of the arm links that a frustum test finds in view.
* It is rendered at ``image_size = (W, H)`` with the scenario camera's intrinsics scaled (``Camera.scaled``), or at
  the native size.
* Measured features are returned in normalised coordinates, which do not depend on the resolution: pixels of the
  render camera are converted back with its own (scaled) intrinsics (:mod:`vs_gym.vision`).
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

from vs_gym import scene, vision
from vs_gym.camera import Camera
from vs_gym.features.base import FeatureSet
from vs_gym.features.ellipse import ellipse_extremes
from vs_gym.features.spheres import SpheresFeature
from vs_gym.geometry import inv_pose
from vs_gym.render import ArmStandIns, RenderScene
from vs_gym.scenarios import Scenario

Array = NDArray[np.float64]


def blob_specs(scenario: Scenario) -> tuple[vision.BlobSpec, ...]:
    """The blobs that make up the target's feature vector, in feature order (colours: :func:`scene.feature_colors`)."""
    kind = {"point": "point", "circle": "ellipse", "marker": "point", "sphere": "ellipse"}
    specs = [
        vision.BlobSpec(name, vision.hue_of(rgba), kind[name.rstrip("0123456789")], 1 if name == "circle" else None)
        for name, rgba in scene.feature_colors(scenario).items()
    ]
    hues = [s.hue for s in specs]
    for i in range(len(hues)):
        for j in range(i + 1, len(hues)):
            d = abs(hues[i] - hues[j])
            if min(d, 180 - d) <= 2 * vision.HUE_TOL:
                raise ValueError(
                    f"scenario {scenario.name!r}: colours of {specs[i].name} and {specs[j].name} are too close in hue "
                    f"to tell apart (need > {2 * vision.HUE_TOL} OpenCV hue units)"
                )
    return tuple(specs)


def assemble_features(kind: str, blobs: list[vision.Blob], camera: Camera) -> Array:
    """Feature vector (conventions, 'Feature vectors') from the measured blobs of :func:`blob_specs`."""
    if kind == "points":
        return np.concatenate([vision.normalized_point(b, camera) for b in blobs])
    if kind == "circle":
        return np.concatenate([vision.normalized_moments(blobs[0], camera), vision.normalized_point(blobs[1], camera)])
    out = []
    for b in blobs:
        m = vision.normalized_moments(b, camera)
        out += [m[0], m[1], 0.5 * (m[2] + m[4])]
    return np.array(out)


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
        self.use_window = True  # render only the part of the image that holds the target (see window())

    def _outline_samples(self) -> Array:
        """Target-frame points whose images bound every rasterised body of the render scene (point markers, the
        circle's marker; for balls, the ends of their posts), each a little outside its body. Balls and the circle
        disc are ray-cast (:mod:`vs_gym.raycast`), not rasterised."""
        sc, tgt = self.scenario, self.scenario.target
        ang = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
        ring = np.column_stack([np.cos(ang), np.sin(ang), np.zeros_like(ang)])
        if tgt.kind == "points":
            r = 1.15 * float(sc.body.get("marker_radius", scene.POINT_MARKER_RADIUS))
            return (tgt.points[:, None, :] + r * ring[None]).reshape(-1, 3)
        if tgt.kind == "circle":
            e1 = (tgt.marker - tgt.center) / tgt.radius
            e2 = np.cross(tgt.normal, e1)
            basis = np.column_stack([e1, e2, tgt.normal])
            rm = 1.15 * float(sc.body.get("marker_radius", scene.CIRCLE_MARKER_RADIUS))
            return tgt.marker + rm * ring @ basis.T
        oTw = inv_pose(self.wTo)
        ends = [q for seg in scene.post_segments(sc) for q in seg]
        return np.array([oTw[:3, :3] @ q + oTw[:3, 3] for q in ends]).reshape(-1, 3)

    def window(self, cTo: Array) -> tuple[int, int, int, int] | None:
        """The part ``(u0, v0, w, h)`` of the image that holds every rasterised body that matters (``w = h = 0``:
        none does), or None when the whole image must be rendered (obstacles, arm links in view, a body at the
        camera plane, or a window over half the image). Without pixel observations, posts matter only where
        they can hide a ball."""
        if self.scenario.obstacles or self.links_in_view:
            return None
        cam, cTo = self.camera, np.asarray(cTo, dtype=float)
        pc = self._outline @ cTo[:3, :3].T + cTo[:3, 3]
        if np.any(pc[:, 2] <= cam.near):
            return None
        spheres = self.scenario.target.kind == "spheres"
        uv = cam.project(pc)
        pad = 3.0 + (scene.POST_RADIUS * max(cam.fx, cam.fy) / float(pc[:, 2].min()) if spheres else 0.0)
        lo, hi = uv.min(axis=0) - pad, uv.max(axis=0) + pad
        if spheres and not self.wants_pixels and isinstance(self.features, SpheresFeature):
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
        blobs = vision.measure_blobs(rgb, self.specs)
        if any(b is not None and b.on_border for b in blobs):
            return None, "fov"
        if any(b is None for b in blobs):
            return None, analytic_reason or self.unexplained_loss_reason()
        return assemble_features(self.scenario.target.kind, blobs, self.camera), None

    def unexplained_loss_reason(self) -> str:
        """Why a feature is lost when the analytic checks see nothing wrong: ``"occlusion"`` if something that is
        not the target can be in view (obstacles, arm links), else, for a planar target, ``"self_occlusion"`` (its
        face is seen so nearly edge-on that a marker covers no pixel centre), else ``"occlusion"``."""
        if self.scenario.obstacles or self.links_in_view:
            return "occlusion"
        return "self_occlusion" if self.scenario.target.kind in ("points", "circle") else "occlusion"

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
