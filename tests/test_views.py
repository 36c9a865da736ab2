"""Views for people: ``render_mode="human"`` under a virtual X server, the side-by-side composite, the mp4 writer."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import cv2
import gymnasium as gym
import numpy as np
import pytest

import vs_gym
from vs_gym.imaging import views

ROOT = Path(__file__).resolve().parents[1]

HUMAN_SCRIPT = r"""
import json, shutil, subprocess, sys
import numpy as np, gymnasium as gym, pybullet as p
sys.path.insert(0, sys.argv[1])
import vs_gym
from vs_gym.imaging import views

def windows():
    if shutil.which("xwininfo") is None:
        return None
    tree = subprocess.run(["xwininfo", "-root", "-tree"], capture_output=True, text=True).stdout
    return [ln.strip() for ln in tree.splitlines() if '"vs-gym' in ln or "Bullet Physics" in ln]

robot = sys.argv[2]
env = gym.make("vs_gym/PointsFace-v2", robot=robot, render_mode="human")
env.reset(seed=0)
returned = env.render()
for _ in range(3):
    env.step(np.full(6, 0.2, np.float32))
u = env.unwrapped
viewer = views._VIEWERS[u]
out = {
    "render_returned": repr(returned),
    "windows": windows(),
    "tk_mapped": bool(viewer.fig.canvas.manager.window.winfo_ismapped()),
    "trail": len(viewer.trail),
    "gui": robot == "panda" and p.getConnectionInfo(physicsClientId=u.plant.client)["connectionMethod"] == p.GUI,
}
env.close()
out["windows_after_close"] = windows()
print("RESULT " + json.dumps(out))
"""


@pytest.fixture(scope="module")
def xdisplay() -> Iterator[str]:
    """A fresh Xvfb on a free display (``-displayfd``); skipped only when Xvfb cannot start."""
    exe = shutil.which("Xvfb")
    if exe is None:
        pytest.skip("Xvfb is not installed (apt-get install xvfb; .ci/run installs it): render_mode=human untested")
    r, w = os.pipe()
    proc = subprocess.Popen([exe, "-displayfd", str(w), "-screen", "0", "1280x1024x24", "-nolisten", "tcp", "-noreset"],
                            pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(w)
    import select
    import time

    data, deadline = b"", time.monotonic() + 15.0
    while not data.endswith(b"\n") and time.monotonic() < deadline:  # Xvfb writes "N\n" when it is ready
        ready, _, _ = select.select([r], [], [], max(0.0, deadline - time.monotonic()))
        chunk = os.read(r, 64) if ready else b""
        if not chunk:
            break
        data += chunk
    os.close(r)
    num = data.decode().strip()
    if not num.isdigit():
        proc.kill()
        proc.wait()
        pytest.skip("Xvfb could not start (no display number within 15 s)")
    try:
        yield f":{num}"
    finally:
        proc.terminate()
        proc.wait(timeout=10)


@pytest.mark.parametrize("robot", ["free", "panda"])
def test_human_render_mode_opens_windows_under_xvfb(xdisplay: str, robot: str) -> None:
    env = dict(os.environ, DISPLAY=xdisplay, MPLBACKEND="TkAgg")
    out = subprocess.run([sys.executable, "-c", HUMAN_SCRIPT, str(ROOT), robot], capture_output=True, text=True,
                         env=env, timeout=300)
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("RESULT ")]
    assert out.returncode == 0 and lines, out.stdout[-1500:] + out.stderr[-3000:]
    res = json.loads(lines[-1][len("RESULT "):])
    assert res["render_returned"] == "None"
    assert res["tk_mapped"], "the viewer's window is mapped on the X display"
    assert res["trail"] == 4, "reset and three steps each drew a frame"
    if res["windows"] is not None:  # xwininfo lists the real X windows
        assert any(f'"vs-gym pointsface ({robot})"' in w for w in res["windows"]), res["windows"]
        assert any("Bullet Physics" in w for w in res["windows"]) == (robot == "panda"), res["windows"]
        assert res["windows_after_close"] == [], "close() closes the windows"
    assert res["gui"] == (robot == "panda"), "the Panda's simulation runs in PyBullet's GUI client"


def test_human_mode_without_a_display_warns_and_shows_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    """Headless (Gymnasium's check_env makes every declared render mode): a warning, no window, render() -> None."""
    assert "human" in vs_gym.VisualServoEnv.metadata["render_modes"]
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if not sys.platform.startswith("linux"):
        pytest.skip("the display test is for Linux")
    for robot in ("free", "panda"):
        with pytest.warns(UserWarning, match="without a display"):
            env = gym.make("vs_gym/PointsFace-v2", robot=robot, render_mode="human")
        env.reset(seed=0)
        env.step(np.zeros(6, np.float32))
        assert env.render() is None and env.unwrapped not in views._VIEWERS
        env.close()


@pytest.mark.parametrize("robot", ["free", "panda"])
def test_composite_shows_both_views_and_the_features(robot: str) -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot=robot, render_mode="rgb_array")
    env.reset(seed=1)
    ext = env.render()
    trail = [views.current_keypoints_px(env)]
    env.step(np.full(6, 0.3, np.float32))
    trail.append(views.current_keypoints_px(env))
    frame = views.composite(env, trail, views.default_caption(env, "test"))
    h = ext.shape[0]
    assert frame.dtype == np.uint8 and frame.shape[0] == h + views.CAPTION_HEIGHT
    cam = env.unwrapped.camera
    assert frame.shape[1] == ext.shape[1] + round(cam.width * h / cam.height)
    eye = frame[views.CAPTION_HEIGHT:, ext.shape[1]:]
    goal = views.goal_keypoints_px(env) * h / cam.height
    u, v = np.round(goal[0]).astype(int)
    assert tuple(eye[v, u]) == views.GOAL_RGB, "goal markers are drawn on the eye-in-hand image"
    env.close()
    assert env.unwrapped not in views._EYE_SENSORS, "close() closes the eye-in-hand scene"


def test_video_recorder_writes_atomically(tmp_path: Path) -> None:
    path = tmp_path / "v.mp4"
    rec = views.VideoRecorder(path, fps=10)
    for k in range(5):
        rec.add(np.full((48, 64, 3), 40 * k, dtype=np.uint8))
        assert not path.exists(), "nothing at the final path before close()"
    assert rec.close() == path and not rec.tmp.exists()
    cap = cv2.VideoCapture(str(path))
    assert cap.isOpened() and int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == 5
    cap.release()


def _read_video(path: Path) -> tuple[list[np.ndarray], int, int, int]:
    cap = cv2.VideoCapture(str(path))
    assert cap.isOpened(), f"cv2.VideoCapture cannot open {path}"
    n, w, h = (int(cap.get(k)) for k in (cv2.CAP_PROP_FRAME_COUNT, cv2.CAP_PROP_FRAME_WIDTH,
                                         cv2.CAP_PROP_FRAME_HEIGHT))
    frames = []
    while True:
        ok, f = cap.read()
        if not ok:
            break
        frames.append(f)
    cap.release()
    return frames, n, w, h


def test_evaluate_video_films_the_chosen_episode(tmp_path: Path) -> None:
    from agents.cli import main

    rc = main(["evaluate", "--env", "vs_gym/PointsFace-v2", "--policy", "ibvs", "--episodes", "2", "--env-kwargs",
               "robot=free", "--out", str(tmp_path / "res"), "--video", str(tmp_path / "v"), "--video-episode", "1"])
    assert rc == 0
    result = json.loads((tmp_path / "res" / "ibvs.json").read_text())
    path = tmp_path / "v" / "ibvs_ep1.mp4"
    assert sorted(p.name for p in (tmp_path / "v").iterdir()) == ["ibvs_ep1.mp4"], "no temporary file is left"
    frames, n, w, h = _read_video(path)
    steps = result["episodes"][1]["steps"]
    env = gym.make("vs_gym/PointsFace-v2", robot="free")
    cam = env.unwrapped.camera
    env.close()
    ext_w, ext_h = views.EXTERNAL_SIZE
    assert n == len(frames) == steps + 1, "one frame after the reset and one per step"
    assert (w, h) == (ext_w + round(cam.width * ext_h / cam.height), ext_h + views.CAPTION_HEIGHT)
    diff = np.abs(frames[0].astype(int) - frames[-1].astype(int)).max(axis=2)
    assert (diff > 40).mean() > 0.002, "the last frame differs from the first (camera marker, image, caption)"


def test_compare_video_films_the_plot_episode_per_policy(tmp_path: Path) -> None:
    from agents.cli import main

    rc = main(["compare", "--suite", "pointsface-free-easy", "--policies", "ibvs,pbvs", "--episodes", "1",
               "--out", str(tmp_path / "cmp"), "--video", str(tmp_path / "v")])
    assert rc == 0
    for name in ("ibvs", "pbvs"):
        frames, n, w, h = _read_video(tmp_path / "v" / f"{name}_ep0.mp4")
        assert n == len(frames) > 1
