"""Views of an episode for people: the external view and the eye-in-hand image side by side, with the current and the
goal features and their image trajectories drawn (:func:`composite`); a window for ``render_mode="human"``
(:class:`HumanViewer`) and an mp4 writer (:class:`VideoRecorder`).

* The external view is :func:`vs_gym.imaging.render_scene.external_view` (what ``env.render()`` returns in
  ``rgb_array`` mode). The eye-in-hand image comes from a pixel :class:`~vs_gym.imaging.camera_sensor.CameraSensor`
  of its own at the scenario camera's native size (never the env's sensor, whose state and image noise belong to the
  agent); it is built on first use and closed by :func:`close_views` (``env.close()``).
* Drawing (OpenCV): goal key points as green crosses, current ones as red discs, each key point's trajectory as a
  blue polyline; the caption bar above both views.
* The window is matplotlib's (TkAgg when the default backend cannot show windows): the OpenCV wheel we depend on,
  ``opencv-python-headless``, has no highgui backend (``cv2.getBuildInformation()``: ``GUI: NONE``), and PyBullet
  allows one GUI client per process, which the Panda's simulation scene takes in human mode.
"""

from __future__ import annotations

import os
import weakref
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from vs_gym.imaging.render_scene import EXTERNAL_SIZE, external_view

Image = NDArray[np.uint8]

GOAL_RGB = (0, 160, 0)
CURRENT_RGB = (220, 30, 30)
TRAIL_RGB = (40, 90, 230)
CAPTION_HEIGHT = 30
_EYE_SENSORS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _unwrapped(env: Any) -> Any:
    return getattr(env, "unwrapped", env)


def eye_in_hand_view(env: Any) -> Image:
    """The eye-in-hand image (uint8 HxWx3, native size) at the env's current pose, without image noise."""
    env = _unwrapped(env)
    sensor = _EYE_SENSORS.get(env)
    if sensor is None:
        from vs_gym.imaging.camera_sensor import CameraSensor

        sensor = _EYE_SENSORS[env] = CameraSensor(env.scenario, env.features, env.plant, obs_mode="pixels")
    cTo = env.pose if env.pose is not None else env.plant.cTo
    return sensor.render(cTo)


def current_keypoints_px(env: Any) -> NDArray[np.float64]:
    """Key points ``(k, 2)`` (native pixels) of the features the agent last observed."""
    env = _unwrapped(env)
    return env.camera.to_pixels(env.features.keypoints(np.asarray(env.observed_features, dtype=float)))


def goal_keypoints_px(env: Any) -> NDArray[np.float64]:
    """Key points ``(k, 2)`` (native pixels) of the goal features."""
    env = _unwrapped(env)
    return env.camera.to_pixels(env.goal_keypoints)


def _pt(xy: NDArray[np.float64], scale: float) -> tuple[int, int] | None:
    if not np.all(np.isfinite(xy)) or np.abs(xy).max() > 1e5:
        return None
    return int(round(xy[0] * scale)), int(round(xy[1] * scale))


def draw_features(
    img: Image, current: NDArray[np.float64] | None, goal: NDArray[np.float64] | None,
    trail: list[NDArray[np.float64]] | None = None, scale: float = 1.0,
) -> Image:
    """Draw (in place) key-point trajectories, goal key points and current key points (``(k, 2)`` pixels of the
    native image, times ``scale``); non-finite points are skipped."""
    if trail and len(trail) > 1:
        T = np.asarray(trail, dtype=float)
        for j in range(T.shape[1]):
            pts = [q for q in (_pt(T[t, j], scale) for t in range(len(T))) if q is not None]
            if len(pts) > 1:
                cv2.polylines(img, [np.array(pts, dtype=np.int32)], False, TRAIL_RGB, 1, cv2.LINE_AA)
    if goal is not None:
        for xy in goal:
            q = _pt(xy, scale)
            if q is not None:
                cv2.drawMarker(img, q, GOAL_RGB, cv2.MARKER_CROSS, 14, 2, cv2.LINE_AA)
    if current is not None:
        for xy in current:
            q = _pt(xy, scale)
            if q is not None:
                cv2.circle(img, q, 5, CURRENT_RGB, -1, cv2.LINE_AA)
    return img


def caption_bar(width: int, text: str) -> Image:
    """A white bar ``CAPTION_HEIGHT`` high with ``text`` in black."""
    bar = np.full((CAPTION_HEIGHT, width, 3), 255, dtype=np.uint8)
    cv2.putText(bar, text, (8, CAPTION_HEIGHT - 9), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
    return bar


def composite(env: Any, trail: list[NDArray[np.float64]] | None = None, caption: str | None = None) -> Image:
    """External view (left) and eye-in-hand image with the features drawn (right, scaled to the same height), under
    an optional caption bar; uint8 RGB."""
    env = _unwrapped(env)
    ext = external_view(env)
    eye = eye_in_hand_view(env)
    h = ext.shape[0]
    scale = h / eye.shape[0]
    eye = cv2.resize(eye, (int(round(eye.shape[1] * scale)), h), interpolation=cv2.INTER_AREA)
    draw_features(eye, current_keypoints_px(env), goal_keypoints_px(env), trail, scale)
    frame = np.hstack([ext, eye])
    if caption is not None:
        frame = np.vstack([caption_bar(frame.shape[1], caption), frame])
    return np.ascontiguousarray(frame)


def default_caption(env: Any, label: str = "") -> str:
    """``"<label>  step k  error e px"`` of the env's current state."""
    env = _unwrapped(env)
    err = float(env.feature_error_px)
    return f"{label + '  ' if label else ''}step {env.steps}  error {err:.1f} px"


def close_views(env: Any) -> None:
    """Close the eye-in-hand scene, the external view's scene and the window of ``env`` (if any)."""
    env = _unwrapped(env)
    sensor = _EYE_SENSORS.pop(env, None)
    if sensor is not None:
        sensor.close()
    from vs_gym.imaging import render_scene

    view = render_scene._EXTERNAL_SCENES.pop(env, None)
    if view is not None:
        view.scene.close()
    viewer = _VIEWERS.pop(env, None)
    if viewer is not None:
        viewer.close()


# ---------------------------------------------------------------------------------------------- human mode
_VIEWERS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
#: debug-line ids of each Panda env's camera frustum in the PyBullet GUI (replaced at every render)
_FRUSTUM_IDS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
_NON_INTERACTIVE = ("agg", "pdf", "ps", "svg", "pgf", "cairo", "template")


def display_available() -> bool:
    """Whether a window can be opened: a ``DISPLAY`` (or Wayland) on Linux; assumed elsewhere."""
    if os.name == "posix" and os.uname().sysname == "Linux":
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


NO_DISPLAY_WARNING = ("render_mode='human' without a display (DISPLAY is not set): nothing is shown and the Panda "
                      "runs in a DIRECT client; run under a desktop or `xvfb-run`, or use render_mode='rgb_array'")


class HumanViewer:
    """A matplotlib window showing :func:`composite` frames; :meth:`show` updates it without blocking."""

    def __init__(self, title: str = "vs-gym") -> None:
        import matplotlib.pyplot as plt

        if plt.get_backend().lower() in _NON_INTERACTIVE:
            try:
                plt.switch_backend("TkAgg")
            except Exception as e:  # no tkinter or no display
                raise RuntimeError(f"render_mode='human' could not open a window (matplotlib TkAgg: {e}); "
                                   "install python3-tk or use render_mode='rgb_array'") from e
        self._plt = plt
        self.title = title
        self.fig = plt.figure(title, figsize=(12.8, 5.4))
        self.ax = self.fig.add_axes((0.0, 0.0, 1.0, 1.0))
        self.ax.set_axis_off()
        self._im: Any = None
        self._shown = False
        self.trail: list[NDArray[np.float64]] = []

    def show(self, frame: Image) -> None:
        """Draw ``frame`` and let the window's event loop run briefly."""
        if self._im is None or self._im.get_array().shape != frame.shape:
            self.ax.clear()
            self.ax.set_axis_off()
            self._im = self.ax.imshow(frame)
        else:
            self._im.set_data(frame)
        self.fig.canvas.draw_idle()
        if not self._shown:  # map the window even when pyplot has shown (and closed) a figure before
            manager = self.fig.canvas.manager
            manager.show()
            window = getattr(manager, "window", None)
            if hasattr(window, "deiconify") and hasattr(window, "update"):  # Tk: map it now
                window.deiconify()
                window.update()
            self._shown = True
        self._plt.pause(0.001)

    def close(self) -> None:
        self._plt.close(self.fig)


def render_human(env: Any) -> None:
    """``render()`` in human mode: update the window (and, for the Panda, the PyBullet GUI's arm and camera)."""
    env = _unwrapped(env)
    viewer = _VIEWERS.get(env)
    if viewer is None:
        viewer = _VIEWERS[env] = HumanViewer(f"vs-gym {env.scenario.name} ({env.robot})")
    if env.steps == 0:
        viewer.trail = []
    viewer.trail.append(current_keypoints_px(env))
    if env.robot == "panda":
        env.plant.sync_bodies()
        draw_frustum(env)
    viewer.show(composite(env, viewer.trail, default_caption(env)))


def draw_frustum(env: Any, depth: float = 0.12) -> None:
    """Debug lines of the eye-in-hand camera's viewing pyramid in the Panda's PyBullet GUI (replaced each call)."""
    import pybullet as p

    env = _unwrapped(env)
    cl = env.plant.client
    if p.getConnectionInfo(physicsClientId=cl).get("connectionMethod") != p.GUI:
        return
    wTc = env.plant.wTc
    x0, x1, y0, y1 = env.camera.normalized_bounds
    corners = [wTc[:3, :3] @ np.array([x, y, 1.0]) * depth + wTc[:3, 3] for x, y in
               ((x0, y0), (x1, y0), (x1, y1), (x0, y1))]
    eye = wTc[:3, 3]
    segs = [(eye, c) for c in corners] + [(corners[i], corners[(i + 1) % 4]) for i in range(4)]
    ids: list[int] = _FRUSTUM_IDS.get(env, [])
    new = []
    for k, (a, b) in enumerate(segs):
        kw: dict[str, Any] = {"replaceItemUniqueId": ids[k]} if k < len(ids) else {}
        new.append(p.addUserDebugLine(a.tolist(), b.tolist(), [1.0, 0.5, 0.0], 1.5, physicsClientId=cl, **kw))
    _FRUSTUM_IDS[env] = new


# ---------------------------------------------------------------------------------------------- video
class VideoRecorder:
    """Frames (uint8 RGB, all of one size) to an mp4 (``mp4v``), written to a temporary file next to ``path`` and
    renamed onto it by :meth:`close`; :meth:`abort` removes it."""

    def __init__(self, path: str | Path, fps: float) -> None:
        self.path = Path(path)
        self.fps = float(fps)
        self.tmp = self.path.with_name(f".{self.path.stem}.{os.getpid()}.tmp.mp4")
        self._writer: Any = None
        self.size: tuple[int, int] | None = None
        self.frames = 0

    def add(self, frame: Image) -> None:
        """Append one RGB frame."""
        h, w = frame.shape[:2]
        if self._writer is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self.size = (w, h)
            self._writer = cv2.VideoWriter(str(self.tmp), cv2.VideoWriter_fourcc(*"mp4v"), self.fps, (w, h))
            if not self._writer.isOpened():
                raise RuntimeError(f"cv2.VideoWriter could not open {self.tmp} (mp4v)")
        elif (w, h) != self.size:
            raise ValueError(f"frame size {(w, h)} differs from the video's {self.size}")
        self._writer.write(cv2.cvtColor(frame, cv2.COLOR_RGB2BGR))
        self.frames += 1

    def close(self) -> Path:
        """Finish the file and move it to ``path``."""
        if self._writer is None:
            raise RuntimeError(f"no frames were written to {self.path}")
        self._writer.release()
        self._writer = None
        os.replace(self.tmp, self.path)
        return self.path

    def abort(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None
        self.tmp.unlink(missing_ok=True)


__all__ = ["EXTERNAL_SIZE", "HumanViewer", "VideoRecorder", "close_views", "composite", "draw_features",
           "eye_in_hand_view", "render_human"]
