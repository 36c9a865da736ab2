"""Ray-cast primitives (vs_gym.imaging.raycast) against independent geometry, and their compositing with
TinyRenderer."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from vs_gym.camera import Camera
from vs_gym.geometry import inv_pose, make_pose
from vs_gym.imaging import blob_measurement as vision
from vs_gym.imaging import raycast
from vs_gym.imaging import render_scene as render
from vs_gym.scenarios import load_scenario

CAM = Camera(400.0, 380.0, 159.5, 121.0, 320, 240, 0.01, 5.0)
coord = st.floats(-0.3, 0.3)


def _hit_pixels(z: np.ndarray, box: raycast.Box) -> tuple[np.ndarray, np.ndarray]:
    v, u = np.nonzero(np.isfinite(z))
    return u + box[0], v + box[1]


@settings(max_examples=150, deadline=None)
@given(coord, coord, st.floats(0.15, 2.0), st.floats(0.005, 0.12))
def test_sphere_hits_are_on_the_ball_and_misses_are_off_it(cx: float, cy: float, cz: float, r: float) -> None:
    c = np.array([cx, cy, cz])
    box = raycast.whole_image(CAM)
    x, y = raycast.pixel_rays(CAM, box)
    z, side = raycast.sphere_hits(x, y, c, r, CAM.near)
    X, Y = np.broadcast_arrays(x, y)
    d = np.stack([X, Y, np.ones_like(X)], axis=-1)
    hit = np.isfinite(z)
    # hit points lie on the sphere, in front of the near plane
    P = d[hit] * z[hit][:, None]
    assert np.allclose(np.linalg.norm(P - c, axis=1), r, rtol=0, atol=1e-9)
    assert np.all(z[hit] >= CAM.near)
    # independent: a ray meets the ball iff the line's distance to the centre is <= r (the ball is in front here)
    assume(cz - r > CAM.near)
    dist = np.linalg.norm(np.cross(d, c), axis=-1) / np.linalg.norm(d, axis=-1)
    sure = np.abs(dist - r) > 1e-9
    assert np.array_equal(hit[sure], (dist <= r)[sure])
    assert np.all(side[hit] == 1.0), "a ball in front of the camera shows its outside"
    # the first root is the nearer point: the segment from the pinhole to it stays outside the ball
    if hit.any():
        mid = 0.999 * P
        assert np.all(np.linalg.norm(mid - c, axis=1) >= r - 1e-9)


@settings(max_examples=150, deadline=None)
@given(coord, coord, st.floats(0.1, 2.0), st.floats(0.005, 0.12))
def test_sphere_box_is_the_tight_box_of_the_ball_image(cx: float, cy: float, cz: float, r: float) -> None:
    c = np.array([cx, cy, cz])
    assume(cz - r > CAM.near)
    full = raycast.whole_image(CAM)
    x, y = raycast.pixel_rays(CAM, full)
    z, _ = raycast.sphere_hits(x, y, c, r, CAM.near)
    u, v = _hit_pixels(z, full)
    box = raycast.sphere_box(CAM, c, r)
    if len(u) == 0:
        return
    assert box is not None
    u0, v0, u1, v1 = box
    assert u0 <= u.min() and u.max() < u1 and v0 <= v.min() and v.max() < v1, "every hit pixel is in the box"
    # tight: the box is the image extent of the ball's silhouette (sampled independently) plus at most 3 px
    d = np.linalg.norm(c)
    w = c / d
    a = np.cross(w, [1.0, 0.0, 0.0] if abs(w[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    b = np.cross(w, a)
    rho = r * math.sqrt(d * d - r * r) / d  # tangent circle: radius, and its centre on the eye-centre line
    ang = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
    ring = (d - r * r / d) * w + rho * (np.outer(np.cos(ang), a) + np.outer(np.sin(ang), b))
    uv = CAM.project(ring)
    lo, hi = uv.min(axis=0), uv.max(axis=0)
    W, H = CAM.width - 1, CAM.height - 1
    for got, ref, lim in ((u0, lo[0], W), (v0, lo[1], H), (u1 - 1, hi[0], W), (v1 - 1, hi[1], H)):
        if 0 < ref < lim:
            assert abs(got - ref) <= 3.0, (got, ref)


@settings(max_examples=150, deadline=None)
@given(coord, coord, st.floats(0.1, 1.5), st.floats(0.01, 0.15), st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))
def test_disc_hits_are_on_the_disc_and_only_from_the_front(
    cx: float, cy: float, cz: float, r: float, nx: float, ny: float, nz: float
) -> None:
    n = np.array([nx, ny, nz])
    assume(np.linalg.norm(n) > 0.1)
    n /= np.linalg.norm(n)
    c = np.array([cx, cy, cz])
    full = raycast.whole_image(CAM)
    x, y = raycast.pixel_rays(CAM, full)
    z = raycast.disc_hits(x, y, c, n, r, CAM.near)
    back = raycast.disc_hits(x, y, c, -n, r, CAM.near)
    front_side = float(n @ c) < 0.0
    assert np.all(np.isinf(back)) if front_side else np.all(np.isinf(z)), "one side only"
    if not front_side:
        z = back
        n = -n
    X, Y = np.broadcast_arrays(x, y)
    d = np.stack([X, Y, np.ones_like(X)], axis=-1)
    hit = np.isfinite(z)
    P = d[hit] * z[hit][:, None]
    assert np.allclose((P - c) @ n, 0.0, atol=1e-9), "on the plane"
    assert np.all(np.linalg.norm(P - c, axis=1) <= r + 1e-12), "inside the rim"
    # independent: the plane point of every ray (where it is in front) is inside the rim iff the ray hits
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = (c @ n) / (d @ n)
        Q = d * t[..., None]
        rad = np.linalg.norm(Q - c, axis=-1)
    ok = (t >= CAM.near) & (np.abs(rad - r) > 1e-9)
    assert np.array_equal(hit[ok], (rad <= r)[ok])
    box = raycast.disc_box(CAM, c, n, r)
    u, v = _hit_pixels(z, full)
    if len(u):
        assert box is not None
        assert box[0] <= u.min() and u.max() < box[2] and box[1] <= v.min() and v.max() < box[3]


def test_eye_depth_inverts_the_opengl_depth_buffer() -> None:
    near, far = 0.01, 5.0
    z = np.array([0.02, 0.3, 1.0, 4.5])
    d = (far * (z - near)) / (z * (far - near))  # OpenGL window depth of eye depth z
    got = raycast.eye_depth(np.append(d, 1.0).astype(np.float32), near, far)
    assert np.allclose(got[:-1], z, rtol=1e-4)
    assert np.isinf(got[-1])


def test_eye_depth_reads_tinyrenderers_depth_buffer() -> None:
    """A plane rendered by TinyRenderer at a known distance reads back at that distance."""
    sc = load_scenario("threespheres")
    rs = render.RenderScene(sc, draw_body=False)
    try:
        rs.primitives.clear()
        for b in list(rs.bodies.values()):
            render.p.removeBody(b, physicsClientId=rs.client)
        render.sim_scene.create_box(rs.client, np.eye(4), [2, 2, 0.001], (1, 0, 0, 1), collision=False)
        for dist in (0.2, 0.7, 1.6):
            wTc = render.look_at([0.0, 0.0, dist + 0.0005], [0.0, 0.0, 0.0], up=(0.0, 1.0, 0.0))
            _, depth = render.render_client(rs.client, CAM, wTc)
            assert np.allclose(raycast.eye_depth(depth, CAM.near, CAM.far), dist, rtol=1e-4)
    finally:
        rs.close()


# ---------------------------------------------------------------------------------------------- compositing
def _ball_scene() -> render.RenderScene:
    """The ThreeSpheres render scene with only its first ball left (posts removed)."""
    rs = render.RenderScene(load_scenario("threespheres"), draw_body=False)
    del rs.primitives[1:]
    for b in list(rs.bodies.values()):
        render.p.removeBody(b, physicsClientId=rs.client)
    return rs


def _view_of(rs: render.RenderScene, dist: float = 0.4) -> np.ndarray:
    c = rs.primitives[0].center_w
    return render.look_at(c + np.array([0.0, -dist, 0.1]), c)


def test_a_mesh_in_front_hides_a_ball_and_a_mesh_behind_is_hidden() -> None:
    rs = _ball_scene()
    try:
        ball = rs.primitives[0]
        wTc = _view_of(rs)
        cTw = inv_pose(wTc)
        uc, vc = CAM.project(cTw[:3, :3] @ ball.center_w + cTw[:3, 3])
        hue = vision.hue_of(ball.rgba)
        alone = vision.colour_mask(vision.to_hsv(rs.render(CAM, wTc, background=False)), hue).astype(bool)
        assert alone[int(round(vc)), int(round(uc))] and alone.sum() > 200
        # a grey plate half-way between camera and ball, covering the image's left half: the ball's left half goes
        eye = wTc[:3, 3]
        mid = 0.5 * (eye + ball.center_w)
        x_w, z_w = wTc[:3, 0], wTc[:3, 2]
        plate = make_pose(wTc[:3, :3], mid - 0.25 * x_w)
        body = render.sim_scene.create_box(rs.client, plate, [0.5, 0.5, 0.002], (0.5, 0.5, 0.5, 1), False)
        img = rs.render(CAM, wTc, background=False)
        half = vision.colour_mask(vision.to_hsv(img), hue).astype(bool)
        u_plate = CAM.project((cTw @ np.append(mid, 1.0))[:3])[0]
        cols = np.nonzero(half.any(axis=0))[0]
        assert cols.min() >= u_plate - 1 and half.sum() < 0.6 * alone.sum()
        # the same plate well behind the ball: the ball is whole again, the plate shows around it
        render.sim_scene.set_body_pose(rs.client, body, make_pose(wTc[:3, :3], ball.center_w + 0.3 * z_w))
        img = rs.render(CAM, wTc, background=False)
        assert np.array_equal(vision.colour_mask(vision.to_hsv(img), hue).astype(bool), alone)
        assert (img[~alone] < 200).all(axis=1).mean() > 0.5, "the plate shows around the ball"
    finally:
        rs.close()


def test_the_nearer_of_two_balls_wins_where_they_overlap() -> None:
    rs = _ball_scene()
    try:
        a = rs.primitives[0]
        wTc = _view_of(rs)
        z_w = wTc[:3, 2]
        # a smaller, differently coloured ball between the camera and ball a, slightly off the line of sight
        b = render.Primitive("front", a.center_w - 0.15 * z_w + 0.01 * wTc[:3, 0], 0.5 * a.radius, (0.0, 0.0, 1.0, 1.0))
        rs.primitives.append(b)
        img = rs.render(CAM, wTc, background=False)
        hsv = vision.to_hsv(img)
        ma, mb = vision.colour_mask(hsv, vision.hue_of(a.rgba)), vision.colour_mask(hsv, vision.hue_of(b.rgba))
        cTw = inv_pose(wTc)
        ub, vb = CAM.project(cTw[:3, :3] @ b.center_w + cTw[:3, 3])
        assert mb[int(round(vb)), int(round(ub))] and not ma[int(round(vb)), int(round(ub))]
        rs.primitives.reverse()  # the order of the list does not matter
        assert np.array_equal(rs.render(CAM, wTc, background=False), img)
    finally:
        rs.close()


def test_ray_cast_shading_matches_tinyrenderers_smooth_sphere() -> None:
    """The ball's per-pixel lighting is TinyRenderer's: a finely tessellated sphere with vertex normals, rasterised,
    has the same colours inside its outline (within 3 grey levels on >= 95 % of the pixels)."""
    rs = _ball_scene()
    try:
        ball = rs.primitives[0]
        wTc = _view_of(rs, dist=0.25)
        ray = rs.render(CAM, wTc, background=False)
        rs.primitives.clear()
        # UV sphere with smooth normals, slightly larger so that its silhouette covers the ray-cast one
        n_lat, n_lon = 64, 128
        th = np.linspace(0, np.pi, n_lat + 1)
        ph = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)
        N = np.array([[math.sin(t) * math.cos(q), math.sin(t) * math.sin(q), math.cos(t)] for t in th for q in ph])
        idx = []
        for i in range(n_lat):
            for j in range(n_lon):
                a, b = i * n_lon + j, i * n_lon + (j + 1) % n_lon
                c, d = a + n_lon, b + n_lon
                idx += [a, c, d, a, d, b]
        V = ball.center_w + 1.01 * ball.radius * N
        render._mesh_body(rs.client, (V, idx, N), ball.rgba)
        mesh = rs.render(CAM, wTc, background=False)
        inside = np.all(ray < 255, axis=2) & np.all(mesh < 255, axis=2)
        assert inside.sum() > 1000
        diff = np.abs(ray.astype(int) - mesh.astype(int)).max(axis=2)[inside]
        assert (diff <= 3).mean() >= 0.95, np.percentile(diff, [50, 95, 99])
    finally:
        rs.close()


@pytest.mark.parametrize("name", ["circlepoint", "threespheres"])
def test_ray_cast_primitives_have_the_analytic_moments_at_high_resolution(name: str) -> None:
    """At 1600x1200 the segmented region of every ray-cast primitive has the analytic ellipse's moments to 0.3 %."""
    from vs_gym.features import make_feature_set
    from vs_gym.imaging.camera_sensor import CameraSensor

    sc = load_scenario(name)
    fs = make_feature_set(sc.target)
    sensor = CameraSensor(sc, fs, None, obs_mode="features", feature_source="rendered", image_size=(1600, 1200))
    try:
        s_true = fs.project(sc.goal_pose)
        s, _, reason = sensor.observe(sc.goal_pose, s_true, None)
        assert reason is None
        if sc.target.kind == "circle":
            size = math.sqrt(s_true[2] * s_true[4])
            assert np.abs(s[2:5] - s_true[2:5]).max() < 0.003 * size
        else:
            assert np.allclose(s[2::3], s_true[2::3], rtol=3e-3)
        centroids = [0, 1] if sc.target.kind == "circle" else [0, 1, 3, 4, 6, 7]
        assert np.abs(s[centroids] - s_true[centroids]).max() * sensor.camera.fx < 0.1
    finally:
        sensor.close()


def test_an_empty_window_renders_only_the_ray_cast_primitives() -> None:
    """``window=(0, 0, 0, 0)`` (no rasterised mesh matters) skips TinyRenderer: with the posts removed, the balls
    alone are drawn, exactly as in a full-frame render."""
    sc = load_scenario("threespheres")
    rs = render.RenderScene(sc, draw_body=False)
    try:
        for b in list(rs.bodies.values()):
            render.p.removeBody(b, physicsClientId=rs.client)
        wTc = sc.world_target_pose @ inv_pose(sc.goal_pose)
        full = rs.render(sc.camera, wTc, background=False)
        empty = rs.render(sc.camera, wTc, background=False, window=(0, 0, 0, 0))
        assert np.array_equal(full, empty)
        assert (full < 255).any(axis=2).sum() > 3000, "the three balls are drawn"
    finally:
        rs.close()
