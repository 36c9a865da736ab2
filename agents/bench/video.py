"""``--video DIR`` of ``vs-gym evaluate`` / ``compare``: an mp4 of one episode per policy.

Each frame is :func:`vs_gym.imaging.views.composite`: the external view (what ``env.render()`` returns in
``rgb_array`` mode) and the eye-in-hand image side by side, with the current and goal key points and their image
trajectories drawn on the eye-in-hand image and a caption (policy, step, error in pixels). One frame after the
reset and one per step, at ``1 / dt`` frames per second; written with ``cv2.VideoWriter`` (``mp4v``) to a temporary
file and renamed into place when the episode ends.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from vs_gym.imaging import views
from vs_gym.imaging.views import VideoRecorder


def video_path(folder: str | Path, label: str, episode: int) -> Path:
    """``folder/<label>_ep<episode>.mp4``."""
    return Path(folder) / f"{label}_ep{episode}.mp4"


class EpisodeVideo:
    """The ``on_step(env, info)`` hook of :func:`agents.bench.episodes.run_episode` that films the episode."""

    def __init__(self, path: str | Path, label: str, fps: float) -> None:
        self.label = label
        self.recorder = VideoRecorder(path, fps)
        self.trail: list[np.ndarray] = []

    def __call__(self, env: Any, info: dict[str, Any]) -> None:
        self.trail.append(views.current_keypoints_px(env))
        caption = f"{self.label}  step {int(info['steps'])}  error {float(info['feature_error_px']):.1f} px"
        self.recorder.add(views.composite(env, self.trail, caption))

    def close(self) -> Path:
        """Finish the file (atomic rename) and return its path."""
        return self.recorder.close()

    def abort(self) -> None:
        self.recorder.abort()
