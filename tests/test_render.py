"""Rendered camera images (TinyRenderer) and features measured from them agree with the analytic camera model."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import vs_gym
from vs_gym.camera import Camera
from vs_gym.features import make_feature_set
from vs_gym.features.ellipse import circle_conic, conic_moments
from vs_gym.geometry import exp_se3, inv_pose, make_pose, rpy_to_matrix
from vs_gym.imaging import blob_measurement as vision
from vs_gym.imaging import render_scene as render
from vs_gym.imaging.camera_sensor import CameraSensor
from vs_gym.scenarios import load_scenario
from vs_gym.visibility import check_visibility

DATA = Path(__file__).parent / "data"
SCENARIOS = ("pointsface", "circlepoint", "threespheres")


def _disc_offset_px() -> np.ndarray:
    """Rendered minus analytic centroid (px) of a large disc seen head-on through Camera's OpenGL matrices."""
    sc = load_scenario("pointsface")
    rs = render.RenderScene(sc, draw_body=False)
    try:
        body = rs.add_mesh(render.disc_mesh([0, 0, 0], [0, 0, -1], 0.05, 96), (1, 0, 0, 1))
        for name in ("point0", "point1", "point2", "point3"):
            render.p.removeBody(rs.bodies[name], physicsClientId=rs.client)
        cam = Camera(500.0, 500.0, 159.5, 119.5, 320, 240, 0.01, 5.0)
        cTo = make_pose(np.eye(3), [0.013, -0.007, 0.4])
        rgb = rs.render(cam, inv_pose(cTo), background=False)
        blob = vision.blob_of(vision.colour_mask(vision.to_hsv(rgb), 0))
        assert body >= 0 and blob is not None
        return np.array([blob.u, blob.v]) - cam.project(cTo[:3, 3])
    finally:
        rs.close()


@pytest.fixture(scope="module")
def pixel_convention_ok() -> None:
    if np.abs(_disc_offset_px()).max() > 0.1:
        pytest.xfail("Camera.opengl_projection_matrix is half a pixel off for TinyRenderer "
                     "(see test_projection_matrix_matches_tinyrenderer_pixel_centres)")


def test_projection_matrix_matches_tinyrenderer_pixel_centres() -> None:
    """A disc seen head-on (its image centroid is its projected centre to < 1e-3 px) renders where the camera model
    projects it. TinyRenderer samples pixel (i, j) at window coordinates (i, H - 1 - j), i.e. at pixel *corners*,
    not at (i + 0.5, j + 0.5) as OpenGL does; the projection matrix must account for it (expected offset 0)."""
    off = _disc_offset_px()
    assert np.abs(off).max() < 0.1, (
        f"rendered - analytic centroid = {off.round(3).tolist()} px: with TinyRenderer the projection matrix needs "
        "P[0,2] = 1 - 2 cx / W and P[1,2] = 2 (cy + 1) / H - 1 (currently uses cx + 0.5 and cy + 0.5)"
    )


# ---------------------------------------------------------------------------------------------- mesh helpers
@pytest.mark.parametrize("sides", [6, 24, 96])
def test_disc_mesh_has_the_disc_area_and_faces_its_normal(sides: int) -> None:
    rng = np.random.default_rng(sides)
    n = rng.normal(size=3)
    c = rng.normal(size=3)
    V, idx, N = render.disc_mesh(c, n, 0.3, sides)
    tri = V[np.array(idx).reshape(-1, 3)]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    nu = n / np.linalg.norm(n)
    assert np.all(cross @ nu > 0), "every triangle is counter-clockwise seen from +normal"
    assert math.isclose(0.5 * np.linalg.norm(cross, axis=1).sum(), math.pi * 0.3**2, rel_tol=1e-9)
    assert np.allclose((V - c) @ nu, 0.0, atol=1e-12)


def test_hull_mesh_faces_point_outwards() -> None:
    rng = np.random.default_rng(3)
    P = rng.normal(size=(60, 3))
    V, idx, N = render.hull_mesh(P)
    tri = V[np.array(idx).reshape(-1, 3)]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    centre = P.mean(axis=0)
    assert np.all(np.einsum("ij,ij->i", cross, tri[:, 0] - centre) > 0)


def test_clip_polygon_near_keeps_only_points_in_front() -> None:
    P = np.array([[0, 0, -1.0], [1, 0, 1.0], [0, 1, 2.0]])
    Q = render.clip_polygon_near(P, 0.1)
    assert np.all(Q[:, 2] >= 0.1 - 1e-12) and len(Q) == 4


# ---------------------------------------------------------------------------------------------- agreement
def _visible_poses(sc, fs, cam: Camera, n: int, seed: int, margin_px: float) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        t = rng.uniform(1.5 * sc.init_translation[:, 0], 1.5 * sc.init_translation[:, 1])
        rpy = rng.uniform(sc.init_rpy[:, 0], sc.init_rpy[:, 1])
        cTo = inv_pose(make_pose(rpy_to_matrix(rpy), t)) @ sc.goal_pose
        reason, _, _ = check_visibility(fs, cTo, cam, margin_px, sc.obstacles)
        if reason is None:
            out.append(cTo)
    return out


@pytest.mark.parametrize("name", SCENARIOS)
def test_rendered_features_agree_with_the_analytic_model(name: str, pixel_convention_ok: None) -> None:
    """>= 50 random visible poses at 640x480: centroids within 0.5 px, moments within 2 % (of the ellipse size)."""
    sc = load_scenario(name)
    fs = make_feature_set(sc.target)
    sensor = CameraSensor(sc, fs, None, obs_mode="features", feature_source="rendered", image_size=(640, 480))
    cam = sensor.camera
    try:
        for cTo in _visible_poses(sc, fs, cam, 50, seed=11, margin_px=45.0):
            s = fs.project(cTo)
            s_meas, pixels, reason = sensor.observe(cTo, s, None)
            assert pixels is None and reason is None and s_meas is not None
            d = s_meas - s
            if sc.target.kind == "points":
                err = np.hypot(d[0::2] * cam.fx, d[1::2] * cam.fy)
                assert err.max() < 0.5, err
            elif sc.target.kind == "circle":
                assert math.hypot(d[0] * cam.fx, d[1] * cam.fy) < 0.5
                assert math.hypot(d[5] * cam.fx, d[6] * cam.fy) < 0.5
                size = math.sqrt(s[2] * s[4])
                assert np.abs(d[2:5]).max() < 0.02 * size, (d[2:5] / size)
            else:
                for k in range(len(sc.target.radii)):
                    assert math.hypot(d[3 * k] * cam.fx, d[3 * k + 1] * cam.fy) < 0.5
                    assert abs(d[3 * k + 2]) < 0.02 * s[3 * k + 2]
    finally:
        sensor.close()


@pytest.mark.parametrize("name", ["pointsface", "circlepoint"])
def test_marker_discs_have_negligible_perspective_bias(name: str) -> None:
    """The image of a marker disc is an ellipse whose centroid is not the projected centre; for the drawn radii
    the exact difference (circle conic) stays below 0.2 px on the agreement poses."""
    from vs_gym.imaging import sim_scene as scene

    sc = load_scenario(name)
    fs = make_feature_set(sc.target)
    cam = sc.camera.scaled(640, 480)
    if sc.target.kind == "points":
        centres, r = sc.target.points, scene.POINT_MARKER_RADIUS
    else:
        centres, r = [sc.target.marker], scene.CIRCLE_MARKER_RADIUS
    worst = 0.0
    for cTo in _visible_poses(sc, fs, cam, 50, seed=11, margin_px=45.0):
        for c in centres:
            pc = cTo[:3, :3] @ c + cTo[:3, 3]
            K, _ = circle_conic(pc, cTo[:3, :3] @ [0, 0, 1.0], r)
            xg, yg = conic_moments(K)[:2]
            worst = max(worst, math.hypot((xg - pc[0] / pc[2]) * cam.fx, (yg - pc[1] / pc[2]) * cam.fy))
    assert worst < 0.2


def test_rendered_features_are_resolution_independent(pixel_convention_ok: None) -> None:
    """Normalised coordinates measured at 128x128 and at the native size agree to a few native pixels."""
    sc = load_scenario("pointsface")
    fs = make_feature_set(sc.target)
    lo = CameraSensor(sc, fs, None, obs_mode="features", feature_source="rendered", image_size=(128, 128))
    hi = CameraSensor(sc, fs, None, obs_mode="features", feature_source="rendered")
    try:
        for cTo in _visible_poses(sc, fs, sc.camera, 5, seed=2, margin_px=60.0):
            s = fs.project(cTo)
            a, b = lo.observe(cTo, s)[0], hi.observe(cTo, s)[0]
            assert np.abs((a - s) * sc.camera.fx).max() < 1.5
            assert np.abs((b - s) * sc.camera.fx).max() < 0.5
    finally:
        lo.close()
        hi.close()


# ---------------------------------------------------------------------------------------------- pixels
@pytest.mark.parametrize("far", [False, True])
def test_background_fill_matches_a_rasterised_table(far: bool) -> None:
    """The analytically filled table top equals TinyRenderer's own rendering of the table box (>= 99 % of pixels
    within 2 grey levels; the rest are on edges), both when the table fills the image and when its edges show."""
    from vs_gym.imaging import sim_scene as scene

    sc = load_scenario("pointsface")
    rs = render.RenderScene(sc)
    try:
        if far:
            wTc = render.look_at([2.2, 1.6, 1.4], sc.world_target_pose[:3, 3])
        else:
            wTc = sc.world_target_pose @ inv_pose(make_pose(rpy_to_matrix([0.3, -0.2, 0.5]), [0.03, 0.02, 0.4]))
        filled = rs.render(sc.camera, wTc, background=True)  # table and target body filled in analytically
        assert not rs._body_rasterised
        white = np.all(filled == 255, axis=2).mean()
        assert (0.05 < white < 0.95) if far else white == 0.0
        center, half = scene.table_top_box(sc)
        scene.create_box(rs.client, make_pose(np.eye(3), center), 2 * half, scene.TABLE_RGBA, collision=False)
        raster = rs.render(sc.camera, wTc, background=False)
        assert rs._body_rasterised
        close = np.all(np.abs(filled.astype(int) - raster.astype(int)) <= 2, axis=2)
        assert close.mean() > 0.99
    finally:
        rs.close()


@pytest.mark.parametrize("robot", ["free", "panda"])
def test_pixel_observations_are_deterministic_and_match_the_space(robot: str) -> None:
    def run(seed: int) -> list[np.ndarray]:
        env = gym.make("vs_gym/PointsFace-v2", robot=robot, obs_mode="pixels", image_size=(64, 48))
        obs, _ = env.reset(seed=seed)
        assert env.observation_space.contains(obs) and "observation" not in obs
        frames = [obs["pixels"]]
        env.action_space.seed(seed)
        for _ in range(5):
            obs, *_ = env.step(env.action_space.sample())
            frames.append(obs["pixels"])
        env.close()
        return frames

    a, b, c = run(3), run(3), run(4)
    assert a[0].shape == (48, 64, 3) and a[0].dtype == np.uint8
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))
    assert len({x.tobytes() for x in a}) > 1, "the image changes as the camera moves"


def test_pixel_env_passes_gymnasium_and_sb3_checkers() -> None:
    from gymnasium.utils.env_checker import check_env as gym_check
    from stable_baselines3.common.env_checker import check_env as sb3_check

    env = gym.make("vs_gym/CirclePoint-v2", robot="free", obs_mode="features+pixels", feature_source="rendered",
                   image_size=(64, 64), render_mode="rgb_array")
    gym_check(env.unwrapped)
    sb3_check(env.unwrapped)
    env.close()
    env = gym.make("vs_gym/ThreeSpheres-v2", robot="panda", obs_mode="pixels", image_size=(36, 36))
    gym_check(env.unwrapped, skip_render_check=True)
    sb3_check(env.unwrapped)
    env.close()


@pytest.mark.parametrize("robot", ["free", "panda"])
def test_external_view(robot: str) -> None:
    env = gym.make("vs_gym/ThreeSpheres-v2", robot=robot, render_mode="rgb_array")
    env.reset(seed=0)
    a = env.render()
    for _ in range(5):
        env.step(np.array([1.0, 0, 0, 0, 0, 0], dtype=np.float32))
    b = env.render()
    env.close()
    assert a.dtype == np.uint8 and a.shape == (480, 640, 3)
    assert a.std() > 10, "not a blank image"
    assert (a != b).any(axis=2).mean() > 1e-4, "the view shows the camera (or arm) moving"


# ---------------------------------------------------------------------------------------------- lost features
def _point0_at_border(sc, u: float) -> np.ndarray:
    """Goal orientation, shifted sideways so that point 0 projects at column ``u``."""
    cam, p0 = sc.camera, sc.target.points[0]
    z = sc.goal_pose[2, 3]
    tx = (u - cam.cx) * z / cam.fx - p0[0]
    return make_pose(np.eye(3), [tx, 0.0, z])


@pytest.mark.parametrize("source", ["analytic", "rendered"])
def test_point_half_outside_the_image_terminates_with_fov(source: str) -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot="free", feature_source=source)
    sc = env.unwrapped.scenario
    end = _point0_at_border(sc, -1.0)  # centre one pixel outside: half the marker is cut off
    action = np.array([1.0, 0, 0, 0, 0, 0], dtype=np.float32)
    start = exp_se3(env.unwrapped.action_to_twist(action) * sc.dt) @ end
    obs, info = env.reset(options={"initial_pose": start})
    assert info["termination_reason"] is None
    obs, r, terminated, truncated, info = env.step(action)
    assert terminated and info["termination_reason"] == "fov"
    env.close()


def test_sensor_reports_a_cut_blob_as_fov() -> None:
    """Rendered only: the point's centre is inside (analytic margin 3 px) but its marker touches the border."""
    sc = load_scenario("pointsface")
    fs = make_feature_set(sc.target)
    sensor = CameraSensor(sc, fs, None, obs_mode="features", feature_source="rendered")
    try:
        cTo = _point0_at_border(sc, 2.5)
        reason, margin, s = check_visibility(fs, cTo, sc.camera, 0.0)
        assert reason is None and margin > 2.0
        assert sensor.observe(cTo, s, None)[::2] == (None, "fov")
    finally:
        sensor.close()


@pytest.mark.parametrize("source", ["analytic", "rendered"])
def test_occluder_hiding_a_point_terminates_with_occlusion(source: str) -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot="free", scenario=str(DATA / "occluded_points.yaml"),
                   feature_source=source)
    u = env.unwrapped
    obs, info = env.reset(options={"initial_pose": u.model.goal_pose})
    action = np.array([1.0, 0, 0, 0, 0, 0], dtype=np.float32)  # camera moves along +x
    reason = None
    for _ in range(10):
        obs, r, terminated, truncated, info = env.step(action)
        if terminated:
            reason = info["termination_reason"]
            break
    env.close()
    assert reason == "occlusion"


def test_sensor_alone_sees_the_occluded_point_as_lost() -> None:
    sc = load_scenario(DATA / "occluded_points.yaml")
    fs = make_feature_set(sc.target)
    sensor = CameraSensor(sc, fs, None, obs_mode="features", feature_source="rendered")
    try:
        hidden = make_pose(np.eye(3), [-0.06, 0.0, 0.35])  # camera 6 cm along +x of the goal
        s = fs.project(hidden)
        assert check_visibility(fs, hidden, sc.camera, 0.0, sc.obstacles)[0] == "occlusion"
        assert sensor.observe(hidden, s, None)[::2] == (None, "occlusion")
        goal = sc.goal_pose
        s_goal, _, reason = sensor.observe(goal, fs.project(goal), None)
        assert reason is None and s_goal is not None
    finally:
        sensor.close()


@pytest.mark.parametrize("name", ["pointsface", "circlepoint"])
def test_a_face_seen_nearly_edge_on_is_lost_as_self_occlusion(name: str) -> None:
    """Turned until its normal is 89.8 deg from the line of sight (analytically still facing and in the image), the
    face's markers cover no pixel centre: the rendered features are lost, and with nothing else in view the reason
    is "self_occlusion", not "occlusion"."""
    sc = load_scenario(name)
    fs = make_feature_set(sc.target)
    sensor = CameraSensor(sc, fs, None, obs_mode="features", feature_source="rendered")
    try:
        goal = sc.goal_pose
        c = goal[:3, 3]  # the target's origin, on its face, and the face normal (target z), camera frame
        n = goal[:3, :3] @ np.array([0.0, 0.0, 1.0])
        axis = np.cross(c, [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        target_cos = math.cos(math.radians(89.8))
        lo, hi = 0.0, math.pi / 2  # rotate the target about `axis` through its origin until n . c / |c| = cos
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            R = exp_se3(np.concatenate([np.zeros(3), mid * axis]))[:3, :3]
            cos = abs(float((R @ n) @ c)) / float(np.linalg.norm(c))
            lo, hi = (mid, hi) if cos > target_cos else (lo, mid)
        R = exp_se3(np.concatenate([np.zeros(3), lo * axis]))[:3, :3]
        cTo = make_pose(R @ goal[:3, :3], c + R @ (goal[:3, 3] - c))
        assert fs.facing(cTo)
        assert check_visibility(fs, cTo, sensor.camera, 0.0, sc.obstacles)[0] is None
        s, _, reason = sensor.observe(cTo, fs.project(cTo), None)
        assert s is None and reason == "self_occlusion"
    finally:
        sensor.close()


# ---------------------------------------------------------------------------------------------- Panda
def test_panda_rendered_features_and_link_stand_ins(pixel_convention_ok: None) -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot="panda", feature_source="rendered", obs_mode="features+pixels")
    obs, info = env.reset(seed=5)
    for _ in range(5):
        obs, r, terminated, truncated, info = env.step(np.array([0.3, -0.2, 0.1, 0.0, 0.1, 0.2], dtype=np.float32))
        assert not terminated
        assert np.abs(info["features_px"] - info["features_px_true"]).max() < 0.5
    assert env.unwrapped._sensor.links_in_view == 0, "the eye-in-hand camera does not see the arm at these poses"
    env.close()


def test_panda_link_stand_ins_are_shown_only_in_view() -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot="panda", obs_mode="pixels")
    env.reset(seed=5)
    sensor = env.unwrapped._sensor
    arm = sensor.arm
    # a camera 0.6 m in front of the elbow, looking at it, sees links; turned away, none
    F = arm.kin.fk(env.unwrapped.plant.joint_positions())
    elbow = F[4][:3, 3]
    eye = elbow + np.array([0.6, 0.0, 0.0])
    assert arm.visible_links(F, render.look_at(eye, elbow), sensor.camera, np.inf).sum() >= 2
    assert arm.visible_links(F, render.look_at(eye, eye + [1.0, 0, 0]), sensor.camera, np.inf).sum() == 0
    wTv = render.look_at(eye, elbow)
    n = arm.update(wTv, sensor.camera, np.inf)
    _, depth = render.render_client(sensor.render_scene.client, sensor.camera, wTv)
    assert n >= 2 and (depth < 1.0).mean() > 0.02, "the shown stand-ins are drawn"
    arm.update(render.look_at(eye, eye + [1.0, 0, 0]), sensor.camera, np.inf)
    _, depth = render.render_client(sensor.render_scene.client, sensor.camera, wTv)
    assert (depth < 1.0).mean() < 0.005, "hidden stand-ins are not drawn"
    # from random viewpoints around the arm: the shown subset draws exactly what all stand-ins draw (the test is
    # conservative), and the stand-ins cover the arm's own meshes (simulation scene, segmentation mask)
    plant, cl = env.unwrapped.plant, sensor.render_scene.client
    plant.sync_bodies()
    rng = np.random.default_rng(0)
    for _ in range(4):
        look = F[rng.integers(1, 8)][:3, 3]
        d = rng.normal(size=3)
        d[2] = abs(d[2])
        wTv = render.look_at(look + 0.6 * d / np.linalg.norm(d), look)
        arm.update(wTv, sensor.camera, np.inf)
        _, depth_subset = render.render_client(cl, sensor.camera, wTv)
        for fi, T, body, _ in arm.links:
            render.sim_scene.set_body_pose(cl, body, F[fi] @ T)
            render.p.changeVisualShape(body, -1, rgbaColor=[1, 1, 1, 1], physicsClientId=cl)
        _, depth_all = render.render_client(cl, sensor.camera, wTv)
        arm._shown[:] = True
        assert np.array_equal(depth_subset < 1.0, depth_all < 1.0)
        cam = sensor.camera
        seg = render.p.getCameraImage(
            cam.width, cam.height, cam.opengl_view_matrix(wTv), cam.opengl_projection_matrix(),
            renderer=render.p.ER_TINY_RENDERER, physicsClientId=plant.client,
        )[4]
        arm_px = (np.reshape(seg, depth_all.shape) & ((1 << 24) - 1)) == plant.robot
        iou = (arm_px & (depth_all < 1.0)).sum() / max(1, (arm_px | (depth_all < 1.0)).sum())
        assert iou > 0.75
    env.close()


def test_vs_gym_registers_the_sensor_kwargs() -> None:
    for env_id in vs_gym.ENV_IDS:
        env = gym.make(env_id, robot="free", obs_mode="pixels", image_size=(40, 36))
        assert env.observation_space["pixels"].shape == (36, 40, 3)
        env.close()


@pytest.mark.parametrize("obs_mode", ["features", "features+pixels"])
@pytest.mark.parametrize("robot", ["free", "panda"])
@pytest.mark.parametrize("env_id", vs_gym.ENV_IDS)
def test_windowed_render_equals_full_frame(env_id: str, robot: str, obs_mode: str) -> None:
    """Rendering only the window of the rasterised meshes (the default; ray-cast balls and discs are drawn
    everywhere) gives the full-frame image and the same features, with and without pixel observations."""
    env = gym.make(env_id, robot=robot, obs_mode=obs_mode, feature_source="rendered")
    sensor = env.unwrapped._sensor
    windowed = 0
    for seed in range(6):
        _, info = env.reset(seed=seed)
        cTo = info["target_pose_cam"]
        windowed += sensor.window(cTo) is not None
        sensor.use_window = True
        win = sensor.render(cTo)
        s_win, _ = sensor.measure(win)
        sensor.use_window = False
        full = sensor.render(cTo)
        s_full, _ = sensor.measure(full)
        same = np.all(win == full, axis=-1).mean()
        assert same > 0.999, same
        px = env.unwrapped.camera.fx
        assert np.abs(s_win - s_full)[:2].max() * px < 0.05
    assert windowed >= 1  # (a close target covers more than half the image: then the full frame is rendered)
    env.close()


# ---------------------------------------------------------------------------------------------- memory
def test_make_close_cycles_do_not_leak_render_scene_memory() -> None:
    """40 make/reset/step/close cycles of a Panda pixel env (render scene with arm stand-ins) grow RSS by < 30 MB
    after 3 warm-up cycles (PyBullet kept ~3.3 MB per cycle of vertex-list meshes before ``mesh_file``)."""
    bench = Path(__file__).resolve().parents[1] / "benchmarks" / "memory_cycles.py"
    out = subprocess.run([sys.executable, str(bench), "--robots", "panda", "--modes", "pixels", "--cycles", "40",
                          "--warmup", "3", "--json"], capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert r["growth_mb"] < 30.0, f"RSS grew by {r['growth_mb']:.1f} MB over 40 cycles: {r['trace_mb']}"


def test_mesh_files_are_shared_and_load_the_same_mesh() -> None:
    mesh = render.disc_mesh([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.01, 24)
    path = render.mesh_file(mesh)
    assert render.mesh_file(mesh) == path and Path(path).exists()
    V = np.array([[float(v) for v in ln.split()[1:]] for ln in Path(path).read_text().splitlines()
                  if ln.startswith("v ")])
    assert np.array_equal(V, mesh[0])
