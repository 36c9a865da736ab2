"""Render-only PyBullet scenes (TinyRenderer, DIRECT) for the eye-in-hand camera, and the external view.

The render scene holds only what the camera can see: the target (same bodies, colours and poses as
:mod:`vs_gym.imaging.sim_scene` builds for the simulation), the table top, the scenario's obstacles and, for the
Panda, low-poly stand-ins of the arm's links that are switched on only while a frustum test says they can be in view.
It lives in its
own DIRECT client and is kept in step with the simulation by moving the camera (the view matrix) and, for the Panda,
the few stand-ins that are in view.

Geometry is built so that the *image* agrees with the analytic camera model (:mod:`vs_gym.features`):

* marker discs (points, the circle's marker) are regular polygons with the area of the disc
  (:func:`polygon_radius`), lying exactly in the target face ``z = 0`` of the target frame; the target body behind
  them is recessed by :data:`FACE_RECESS` and the circle's marker is lifted by :data:`MARKER_LIFT` (parallax below
  0.1 px). The simulation scene (:mod:`vs_gym.imaging.sim_scene`) lifts its markers by about 1 mm to avoid
  z-fighting in the arm's scene; that would bias rendered centroids by up to ~1 px, so the render scene does not copy
  the lift.
* balls (target spheres and spherical obstacles) and the circle disc are not rasterised: they are ray-cast exactly
  at the pixel centres of their image boxes (:mod:`vs_gym.imaging.raycast`) and composited with TinyRenderer's depth
  buffer, so meshes still hide them and are hidden by them. TinyRenderer spends ~0.2 us per covered pixel and these
  primitives cover most of their targets' pixels (a tessellated ``GEOM_SPHERE`` also renders ~7 % too small).
  Small markers and all meshes (target body, posts, obstacle boxes, arm stand-ins) are rasterised by TinyRenderer.
* the table is not rasterised (a full-screen quad costs ~40 ms at 640x480 in TinyRenderer): its visible faces are
  filled into the background analytically (projected, clipped at the near plane) with the colours the renderer's
  lighting gives them; nothing in the scene is behind the table, so this is exact up to edge pixels. For pixel
  observations the target's box/plate is filled in the same way whenever that is exact (no obstacles, no arm
  stand-in shown): it is convex, and only its own markers are drawn over it. Feature measurement leaves both out.

All PyBullet matrices come from :meth:`vs_gym.camera.Camera.opengl_view_matrix` / ``opengl_projection_matrix``.
"""

from __future__ import annotations

import atexit
import hashlib
import math
import os
import shutil
import tempfile
import weakref
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
import pybullet as p
from numpy.typing import ArrayLike, NDArray

from vs_gym.camera import Camera
from vs_gym.geometry import inv_pose, make_pose, plane_basis
from vs_gym.imaging import raycast, sim_scene
from vs_gym.scenarios import Scenario
from vs_gym.targets import Ball, Disc, FaceBody

Array = NDArray[np.float64]

#: TinyRenderer lighting (world-fixed directional light, no specular so colours keep their hue)
LIGHT_DIRECTION = (0.4, -0.3, 1.0)
LIGHT_AMBIENT = 0.6
LIGHT_DIFFUSE = 0.4
#: the target body's face is this far (m) behind the face plane z = 0, so the markers drawn in the plane win
FACE_RECESS = 1e-4
#: the circle's marker dot is this far (m) in front of the circle disc
MARKER_LIFT = 1e-4
#: polygon sides of the (rasterised) marker discs and posts
MARKER_SIDES = 24
POST_SIDES = 8
#: colour of the arm's stand-ins
ARM_RGBA = (0.93, 0.93, 0.93, 1.0)
BACKGROUND_RGB = (255, 255, 255)
_LIGHT_UNIT = np.asarray(LIGHT_DIRECTION, dtype=float) / np.linalg.norm(LIGHT_DIRECTION)


# ---------------------------------------------------------------------------------------------- meshes (pure)
def polygon_radius(radius: float, sides: int) -> float:
    """Circumradius of the regular ``sides``-gon with the area of a disc of ``radius``."""
    a = 2.0 * math.pi / sides
    return radius * math.sqrt(a / math.sin(a))


def disc_mesh(center: ArrayLike, normal: ArrayLike, radius: float, sides: int) -> tuple[Array, list[int], Array]:
    """Regular polygon of the disc's area in the plane through ``center`` orthogonal to ``normal``; its front face
    (counter-clockwise seen from there) looks towards ``+normal``. Returns ``(vertices, indices, normals)``.

    Large polygons are cut into concentric bands of compact triangles (one ring per 24 sides): TinyRenderer tests
    every pixel of a triangle's bounding box, so a fan of thin wedges costs twice as much to fill."""
    e1, e2, n = plane_basis(normal)
    R = polygon_radius(radius, sides)
    c = np.asarray(center, dtype=float)
    levels = max(1, sides // 24)
    V = [c]
    idx: list[int] = []
    prev = [0]
    for level in range(1, levels + 1):
        m = sides if level == levels else max(6, sides * level // levels)
        ang = 2.0 * math.pi * np.arange(m) / m
        r = R * level / levels
        cur = list(range(len(V), len(V) + m))
        V += list(c + r * (np.outer(np.cos(ang), e1) + np.outer(np.sin(ang), e2)))
        if len(prev) == 1:
            for i in range(m):
                idx += [0, cur[i], cur[(i + 1) % m]]
        else:
            pm, i, j = len(prev), 0, 0
            while i < pm or j < m:
                if i >= pm or (j < m and (j + 1) / m <= (i + 1) / pm):
                    idx += [prev[i % pm], cur[j], cur[(j + 1) % m]]
                    j += 1
                else:
                    idx += [prev[i % pm], cur[j % m], prev[(i + 1) % pm]]
                    i += 1
        prev = cur
    return np.array(V), idx, np.tile(n, (len(V), 1))


def prism_mesh(bottom: ArrayLike, top: ArrayLike, radius: float, sides: int) -> tuple[Array, list[int], Array]:
    """Open prism (side faces only, outward) between two points, for posts."""
    b, t = np.asarray(bottom, dtype=float), np.asarray(top, dtype=float)
    e1, e2, _ = plane_basis(t - b)
    ang = 2.0 * math.pi * (np.arange(sides) + 0.5) / sides
    ring = radius * (np.outer(np.cos(ang), e1) + np.outer(np.sin(ang), e2))
    V, N, idx = [], [], []
    for i in range(sides):
        j = (i + 1) % sides
        nrm = ring[i] + ring[j]
        nrm /= np.linalg.norm(nrm)
        k = len(V)
        V += [b + ring[i], b + ring[j], t + ring[j], t + ring[i]]
        N += [nrm] * 4
        idx += [k, k + 1, k + 2, k, k + 2, k + 3]
    return np.array(V), idx, np.array(N)


def hull_mesh(points: ArrayLike) -> tuple[Array, list[int], Array]:
    """Convex hull of ``points`` as a flat-shaded triangle mesh with outward (counter-clockwise) faces."""
    from scipy.spatial import ConvexHull

    P = np.asarray(points, dtype=float)
    hull = ConvexHull(P)
    centre = P[hull.vertices].mean(axis=0)
    V, N, idx = [], [], []
    for tri in hull.simplices:
        a, b, c = P[tri]
        nrm = np.cross(b - a, c - a)
        if nrm @ (a - centre) < 0.0:
            b, c = c, b
            nrm = -nrm
        nrm /= np.linalg.norm(nrm) + 1e-300
        k = len(V)
        V += [a, b, c]
        N += [nrm] * 3
        idx += [k, k + 1, k + 2]
    return np.array(V), idx, np.array(N)


def filled_image(shape: tuple[int, int, int], rgb: ArrayLike) -> NDArray[np.uint8]:
    """A uint8 image of ``shape`` filled with ``rgb`` (a memset when the channels are equal)."""
    c = [int(v) for v in np.asarray(rgb).ravel()[:3]]
    if c[0] == c[1] == c[2]:
        return np.full(shape, c[0], dtype=np.uint8)
    img = np.empty(shape, dtype=np.uint8)
    img[:] = c
    return img


def shaded_rgb(rgb: ArrayLike, normal_w: ArrayLike) -> NDArray[np.uint8]:
    """The colour TinyRenderer gives a face of colour ``rgb`` (0..1) with world normal ``normal_w`` (no specular)."""
    l_dir = np.asarray(LIGHT_DIRECTION, dtype=float)
    l_dir = l_dir / np.linalg.norm(l_dir)
    n = np.asarray(normal_w, dtype=float)
    k = LIGHT_AMBIENT + LIGHT_DIFFUSE * max(0.0, float(n @ l_dir) / float(np.linalg.norm(n)))
    return np.clip(np.asarray(rgb[:3], dtype=float) * 255.0 * k, 0, 255).astype(np.uint8)


def clip_polygon_near(P_c: Array, near: float) -> Array:
    """Sutherland-Hodgman clip of a camera-frame polygon ``(n, 3)`` to ``z >= near``."""
    out = []
    n = len(P_c)
    for i in range(n):
        a, b = P_c[i], P_c[(i + 1) % n]
        ina, inb = a[2] >= near, b[2] >= near
        if ina:
            out.append(a)
        if ina != inb:
            t = (near - a[2]) / (b[2] - a[2])
            out.append(a + t * (b - a))
    return np.array(out).reshape(-1, 3)


def _box_faces(
    center: ArrayLike, half: ArrayLike, rgba: Any, wTb: ArrayLike | None = None
) -> list[tuple[Array, Array, NDArray[np.uint8]]]:
    """The six faces of a box (``center``, ``half`` extents in the frame ``b``, placed at ``wTb``; default world):
    ``(world corners (4, 3), outward world normal, shaded colour)``."""
    T = np.eye(4) if wTb is None else np.asarray(wTb, dtype=float)
    center, half = np.asarray(center, dtype=float), np.asarray(half, dtype=float)
    faces = []
    for axis in range(3):
        for sign in (-1.0, 1.0):
            n = np.zeros(3)
            n[axis] = sign
            u, v = [k for k in range(3) if k != axis]
            corners = []
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                c = center.copy()
                c[axis] += sign * half[axis]
                c[u] += a * half[u]
                c[v] += b * half[v]
                corners.append(c)
            n_w = T[:3, :3] @ n
            faces.append((np.array(corners) @ T[:3, :3].T + T[:3, 3], n_w, shaded_rgb(rgba, n_w)))
    return faces


def paint_faces(img: NDArray[np.uint8], faces: list, camera: Camera, wTc: Array) -> None:
    """Fill the front faces of a convex body into ``img`` (projected, clipped at the near plane); front faces of
    a convex body do not overlap in the image, so their order does not matter."""
    cTw = inv_pose(wTc)
    eye = wTc[:3, 3]
    for corners, normal, rgb in faces:
        if (eye - corners.mean(axis=0)) @ normal <= 0.0:  # back face
            continue
        poly = clip_polygon_near(corners @ cTw[:3, :3].T + cTw[:3, 3], camera.near)
        if len(poly) >= 3:
            # fixed-point vertices (4 fractional bits); cv2 pixel centres are integers, as in the camera model
            pts = np.clip(np.round(camera.project(poly) * 16.0), -(1 << 28), 1 << 28).astype(np.int32)
            cv2.fillConvexPoly(img, pts, tuple(int(c) for c in rgb), lineType=cv2.LINE_8, shift=4)


def look_at(eye: ArrayLike, target: ArrayLike, up: ArrayLike = (0.0, 0.0, 1.0)) -> Array:
    """``wTc`` of a camera (x right, y down, z forward) at ``eye`` looking at ``target`` with ``up`` upwards."""
    e, t = np.asarray(eye, dtype=float), np.asarray(target, dtype=float)
    z = t - e
    z /= np.linalg.norm(z)
    x = np.cross(z, np.asarray(up, dtype=float))
    x /= np.linalg.norm(x)
    return make_pose(np.column_stack([x, np.cross(z, x), z]), e)


def tinyrenderer_kwargs() -> dict[str, Any]:
    """``getCameraImage`` options: TinyRenderer, no segmentation mask, no shadow, fixed light."""
    return dict(
        renderer=p.ER_TINY_RENDERER, flags=p.ER_NO_SEGMENTATION_MASK, shadow=0,
        lightDirection=list(LIGHT_DIRECTION), lightAmbientCoeff=LIGHT_AMBIENT, lightDiffuseCoeff=LIGHT_DIFFUSE,
        lightSpecularCoeff=0.0,
    )


def render_client(
    client: int, camera: Camera, wTc: ArrayLike, window: tuple[int, int, int, int] | None = None
) -> tuple[NDArray[np.uint8], NDArray[np.float32]]:
    """Render ``client`` with ``camera`` at ``wTc``: ``(rgb uint8 HxWx3, depth buffer HxW)``; with
    ``window = (u0, v0, w, h)`` only that part of the image (``w x h``)."""
    W, H = (int(camera.width), int(camera.height)) if window is None else (int(window[2]), int(window[3]))
    out = p.getCameraImage(
        W, H, camera.opengl_view_matrix(wTc), camera.opengl_projection_matrix(window), physicsClientId=client,
        **tinyrenderer_kwargs(),
    )
    rgba = np.asarray(out[2], dtype=np.uint8).reshape(H, W, 4)
    depth = np.asarray(out[3], dtype=np.float32).reshape(H, W)
    return np.ascontiguousarray(rgba[..., :3]), depth


# ---------------------------------------------------------------------------------------------- bodies
_MESH_FILES: dict[str, str] = {}
_MESH_DIR: list[tuple[int, str]] = []  # [(owner pid, folder)]


def _remove_mesh_dir(path: str, pid: int) -> None:
    if os.getpid() == pid:  # never from a forked child: the folder is its parent's
        shutil.rmtree(path, ignore_errors=True)


def mesh_file(mesh: tuple[Array, list[int], Array]) -> str:
    """Path of a Wavefront ``.obj`` file holding ``mesh`` (per-vertex normals, same vertex order), written once per
    process into a temporary folder removed at exit (content-addressed, so equal meshes share one file).

    PyBullet keeps about 380 bytes per vertex of every ``createVisualShape(vertices=...)`` for the life of the
    process, even after ``resetSimulation`` and ``disconnect``; a mesh loaded from a file is freed with its client
    (``benchmarks/memory_cycles.py``)."""
    V, idx, N = mesh
    V, N = np.ascontiguousarray(V, dtype=float), np.ascontiguousarray(N, dtype=float)
    I = np.asarray(idx, dtype=np.int64)
    key = hashlib.sha1(V.tobytes() + N.tobytes() + I.tobytes()).hexdigest()
    if not _MESH_DIR or _MESH_DIR[0][0] != os.getpid():  # a forked child gets its own folder
        folder = tempfile.mkdtemp(prefix="vs_gym_meshes_")
        atexit.register(_remove_mesh_dir, folder, os.getpid())
        _MESH_DIR[:] = [(os.getpid(), folder)]
        _MESH_FILES.clear()
    path = _MESH_FILES.get(key)
    if path is None or not os.path.exists(path):
        path = os.path.join(_MESH_DIR[0][1], f"{key}.obj")
        lines = [f"v {x!r} {y!r} {z!r}" for x, y, z in V.tolist()]
        lines += [f"vn {x!r} {y!r} {z!r}" for x, y, z in N.tolist()]
        lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in (I.reshape(-1, 3) + 1).tolist()]
        tmp = f"{path}.{os.getpid()}.tmp"
        with open(tmp, "w") as fh:
            fh.write("\n".join(lines) + "\n")
        os.replace(tmp, path)
        _MESH_FILES[key] = path
    return path


def _mesh_body(client: int, mesh: tuple[Array, list[int], Array], rgba: Any, wTb: ArrayLike | None = None) -> int:
    vis = p.createVisualShape(p.GEOM_MESH, fileName=mesh_file(mesh), rgbaColor=list(rgba), physicsClientId=client)
    pos, quat = sim_scene.pose_to_pybullet(np.eye(4) if wTb is None else wTb)
    return p.createMultiBody(baseVisualShapeIndex=vis, basePosition=pos, baseOrientation=quat, physicsClientId=client)


@dataclass(frozen=True)
class Primitive:
    """A ray-cast primitive of the render scene (world frame): a ball (``normal`` None) or a one-sided flat disc
    (``normal`` towards its visible side)."""

    name: str
    center_w: Array
    radius: float
    rgba: tuple[float, ...]
    normal_w: Array | None = None


class RenderScene:
    """A DIRECT client with the target, obstacles and (optionally) the target body; see the module docstring.

    ``draw_body=False`` leaves out the target's box/plate: it cannot hide a marker on its own front face (the
    markers are culled with the face when it turns away), so measuring features does not need it; pixel
    observations and views need it. Balls always face the last camera rendered.
    """

    def __init__(self, scenario: Scenario, draw_body: bool = True) -> None:
        self.scenario = scenario
        self.client = sim_scene.connect()
        self.wTo = np.asarray(scenario.world_target_pose, dtype=float)
        self.bodies: dict[str, int] = {}
        self.primitives: list[Primitive] = []
        self._body_faces: list | None = None
        self._body_rasterised = True
        self._build_target(draw_body)
        self._build_obstacles()
        center, half = sim_scene.table_top_box(scenario)
        z = float(scenario.table_height)
        self._table_corners = np.array(
            [[center[0] + sx * half[0], center[1] + sy * half[1], z] for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))]
        )
        self._table_faces = _box_faces(center, half, sim_scene.TABLE_RGBA)
        self.table_rgb = shaded_rgb(sim_scene.TABLE_RGBA, (0.0, 0.0, 1.0))
        self._plain_table: NDArray[np.uint8] | None = None
        self._finalizer = weakref.finalize(self, sim_scene.disconnect, self.client)

    # ------------------------------------------------------------------ construction
    def _build_target(self, draw_body: bool) -> None:
        """The target's parts (:meth:`vs_gym.targets.Target.parts`): the face body (recessed, visual only), discs
        as meshes (or ray-cast primitives), balls ray-cast, posts as prisms."""
        sc, cl, wTo = self.scenario, self.client, self.wTo
        for part in sc.target.parts(sc.colors):
            if isinstance(part, FaceBody):
                if not draw_body:
                    continue
                size = part.size
                depth = float(size[2]) - FACE_RECESS
                T = wTo @ make_pose(np.eye(3), [0.0, 0.0, FACE_RECESS + 0.5 * depth])
                rgba = list(part.rgba)
                self.bodies[part.name] = sim_scene.create_box(cl, T, [size[0], size[1], depth], rgba, collision=False)
                self._body_rgba = rgba
                self._body_faces = _box_faces(np.zeros(3), [0.5 * size[0], 0.5 * size[1], 0.5 * depth], rgba, T)
            elif isinstance(part, Disc):
                n_out = np.asarray(part.normal_out, dtype=float)
                center = part.center if part.layer == 0 else part.center + (part.layer * MARKER_LIFT) * n_out
                if part.raycast:
                    self.primitives.append(Primitive(
                        part.name, wTo[:3, :3] @ np.asarray(center, dtype=float) + wTo[:3, 3], float(part.radius),
                        tuple(part.rgba), wTo[:3, :3] @ n_out,
                    ))
                else:
                    mesh = disc_mesh(center, n_out, float(part.radius), MARKER_SIDES)
                    self.bodies[part.name] = _mesh_body(cl, mesh, list(part.rgba), wTo)
            elif isinstance(part, Ball):
                self._add_ball(part.name, wTo[:3, :3] @ part.center + wTo[:3, 3], float(part.radius), list(part.rgba))
        for i, (top, bottom) in enumerate(sim_scene.post_segments(sc)):
            self.bodies[f"post{i}"] = _mesh_body(
                cl, prism_mesh(bottom, top, sim_scene.POST_RADIUS, POST_SIDES), sim_scene.POST_RGBA
            )

    def _build_obstacles(self) -> None:
        wTo = self.wTo
        for i, ob in enumerate(self.scenario.obstacles):
            if ob.shape == "box":
                self.bodies[f"obstacle{i}"] = sim_scene.create_box(
                    self.client, wTo @ make_pose(np.eye(3), ob.position), ob.size, ob.rgba, collision=False)
            else:
                self._add_ball(f"obstacle{i}", wTo[:3, :3] @ ob.position + wTo[:3, 3], float(ob.radius), ob.rgba)

    def _add_ball(self, name: str, center_w: Array, radius: float, rgba: Any) -> None:
        self.primitives.append(Primitive(name, np.asarray(center_w, dtype=float), radius, tuple(rgba)))

    # ------------------------------------------------------------------ per frame
    def _table_covers_image(self, camera: Camera, wTc: Array) -> bool:
        """True when the rays through the four image corners all meet the table top (then so do all rays)."""
        x0, x1, y0, y1 = camera.normalized_bounds
        rays = np.array([[x0, y0, 1.0], [x1, y0, 1.0], [x1, y1, 1.0], [x0, y1, 1.0]]) @ wTc[:3, :3].T
        eye = wTc[:3, 3]
        h = float(self.scenario.table_height)
        if eye[2] <= h or np.any(rays[:, 2] >= 0.0):
            return False
        hit = eye[:2] + rays[:, :2] * ((h - eye[2]) / rays[:, 2])[:, None]
        lo, hi = self._table_corners[0, :2], self._table_corners[2, :2]
        return bool(np.all((hit >= lo) & (hit <= hi)))

    def table_background(self, camera: Camera, wTc: ArrayLike) -> NDArray[np.uint8]:
        """Background image: white, with the table box's visible faces (projected, clipped at the near plane)
        filled in the colours TinyRenderer's lighting gives them; a constant image when the top fills the view."""
        wTc = np.asarray(wTc, dtype=float)
        shape = (int(camera.height), int(camera.width), 3)
        if self._table_covers_image(camera, wTc):
            if self._plain_table is None or self._plain_table.shape != shape:
                self._plain_table = filled_image(shape, self.table_rgb)
            return self._plain_table
        img = filled_image(shape, BACKGROUND_RGB)
        paint_faces(img, self._table_faces, camera, wTc)
        return img

    def render(
        self, camera: Camera, wTc: ArrayLike, background: bool = True, analytic_body: bool = True,
        window: tuple[int, int, int, int] | None = None,
    ) -> NDArray[np.uint8]:
        """RGB image (uint8, HxWx3) seen by ``camera`` at ``wTc``; ``background=False`` leaves the table out
        (white background), which is all feature measurement needs.

        With ``analytic_body`` (and ``background``), the target's box/plate is filled in like the table instead of
        being rasterised, when that is exact: the body is convex, sits on the table and only the markers on its face
        are drawn over it, so this holds unless the scene has obstacles or the caller shows other bodies (arm
        stand-ins) that could be behind it.

        ``window = (u0, v0, w, h)``: the caller guarantees that every *rasterised* body outside it is invisible or
        painted analytically; TinyRenderer then draws only that part of the image (its cost grows with pixels), or
        nothing when ``w`` or ``h`` is 0. Ray-cast primitives are drawn wherever they are."""
        wTc = np.asarray(wTc, dtype=float)
        paint = background and analytic_body and self._body_faces is not None and not self.scenario.obstacles
        self._set_body_rasterised(not paint)
        if background:
            img = self.table_background(camera, wTc)
            if paint or img is self._plain_table or window is not None:
                img = img.copy()
            if paint:
                paint_faces(img, self._body_faces, camera, wTc)
        else:
            img = filled_image((int(camera.height), int(camera.width), 3), BACKGROUND_RGB)
        depth, origin = None, (0, 0)
        if window is None:
            rgb, depth = render_client(self.client, camera, wTc)
            img = cv2.copyTo(img, (depth >= 1.0).view(np.uint8), rgb)
        elif window[2] > 0 and window[3] > 0:
            u0, v0, w, h = window
            rgb, depth = render_client(self.client, camera, wTc, window)
            np.copyto(img[v0:v0 + h, u0:u0 + w], rgb, where=(depth < 1.0)[..., None])
            origin = (u0, v0)
        self._paint_primitives(img, camera, wTc, depth, origin)
        return img

    def _paint_primitives(
        self, img: NDArray[np.uint8], camera: Camera, wTc: Array, depth: NDArray[np.float32] | None,
        origin: tuple[int, int],
    ) -> None:
        """Ray-cast the balls and discs into ``img`` where they are nearer than the rasterised ``depth`` (the depth
        buffer of the image part at ``origin``; None: nothing rasterised) and than each other (module docstring)."""
        if not self.primitives:
            return
        cTw = inv_pose(wTc)
        R, t = cTw[:3, :3], cTw[:3, 3]
        items = []
        for prim in self.primitives:
            c = R @ prim.center_w + t
            if prim.normal_w is None:
                n, box = None, raycast.sphere_box(camera, c, prim.radius)
            else:
                n = R @ prim.normal_w
                box = raycast.disc_box(camera, c, n, prim.radius)
            if box is not None:
                items.append((prim, c, n, box))
        if not items:
            return
        U0 = min(it[3][0] for it in items), min(it[3][1] for it in items)
        U1 = max(it[3][2] for it in items), max(it[3][3] for it in items)
        zbuf = np.full((U1[1] - U0[1], U1[0] - U0[0]), np.inf)
        if depth is not None:  # the rasterised depths inside the union of the primitives' boxes
            du0, dv0 = origin
            a0, b0 = max(U0[0], du0), max(U0[1], dv0)
            a1, b1 = min(U1[0], du0 + depth.shape[1]), min(U1[1], dv0 + depth.shape[0])
            if a1 > a0 and b1 > b0:
                zbuf[b0 - U0[1]:b1 - U0[1], a0 - U0[0]:a1 - U0[0]] = raycast.eye_depth(
                    depth[b0 - dv0:b1 - dv0, a0 - du0:a1 - du0], camera.near, camera.far)
        light_c = R @ _LIGHT_UNIT
        for prim, c, n, (u0, v0, u1, v1) in items:
            x, y = raycast.pixel_rays(camera, (u0, v0, u1, v1))
            zb = zbuf[v0 - U0[1]:v1 - U0[1], u0 - U0[0]:u1 - U0[0]]
            if n is None:
                z, side = raycast.sphere_hits(x, y, c, prim.radius, camera.near)
            else:
                z = raycast.disc_hits(x, y, c, n, prim.radius, camera.near)
            m = z < zb
            if not m.any():
                continue
            zb[m] = z[m]
            out = img[v0:v1, u0:u1]
            if n is None:
                shape = z.shape
                xm, ym, zm = np.broadcast_to(x, shape)[m], np.broadcast_to(y, shape)[m], z[m]
                nx, ny, nz = raycast.sphere_normals(xm, ym, zm, c, prim.radius)
                lit = np.broadcast_to(side, shape)[m] * (nx * light_c[0] + ny * light_c[1] + nz * light_c[2])
                out[m] = raycast.shade(prim.rgba, LIGHT_AMBIENT + LIGHT_DIFFUSE * np.maximum(lit, 0.0))
            else:
                out[m] = shaded_rgb(prim.rgba, prim.normal_w)

    def _set_body_rasterised(self, on: bool) -> None:
        if "body" not in self.bodies or on == self._body_rasterised:
            return
        rgba = [*self._body_rgba[:3], 1.0 if on else 0.0]
        p.changeVisualShape(self.bodies["body"], -1, rgbaColor=rgba, physicsClientId=self.client)
        self._body_rasterised = on

    def add_mesh(self, mesh: tuple[Array, list[int], Array], rgba: Any, wTb: ArrayLike | None = None) -> int:
        """An extra visual-only body (e.g. a camera marker or an arm stand-in); returns its id."""
        return _mesh_body(self.client, mesh, rgba, wTb)

    def close(self) -> None:
        self._finalizer()


# ---------------------------------------------------------------------------------------------- arm stand-ins
class ArmStandIns:
    """Low-poly convex hulls of the Panda's links (its collision hulls) in a render scene, shown only when in view.

    A link is shown while its convex hull meets the camera's viewing pyramid ``near <= z <= max_depth``: a cheap
    pre-test on the hull's bounding sphere, then the separating-plane test on the hull's vertices (a convex set
    misses the pyramid if all its vertices lie outside one of the pyramid's planes; the test is conservative, never
    hiding a link that is in view). Stand-ins out of view are made transparent (alpha 0),
    which TinyRenderer skips. ``update`` returns how many links are shown.
    """

    def __init__(self, render_scene: RenderScene, plant: Any) -> None:
        from scipy.spatial import ConvexHull

        from vs_gym.plants import panda

        self.scene, self.plant = render_scene, plant
        self.kin = plant.kin
        hulls = panda._link_hull_vertices()
        self.links: list[tuple[int, Array, int, Array]] = []  # (fk frame index, frameTlink, body, hull vertices)
        for j, V in sorted(hulls.items()):
            fi, T = self.kin.link_frame(j)
            body = render_scene.add_mesh(hull_mesh(V), (*ARM_RGBA[:3], 0.0))
            Vh = V[ConvexHull(V).vertices]
            self.links.append((fi, T, body, Vh @ T[:3, :3].T + T[:3, 3]))
        self._shown = np.zeros(len(self.links), dtype=bool)
        # one bounding sphere per stand-in (fk frame): centre of its hull vertices, radius to the farthest one
        self._centres = np.array([Vf.mean(axis=0) for _, _, _, Vf in self.links])
        self._radii = np.array([np.linalg.norm(Vf - c, axis=1).max() for (_, _, _, Vf), c in
                                zip(self.links, self._centres)])
        self._frames = np.array([fi for fi, _, _, _ in self.links])

    @staticmethod
    def _pyramid(camera: Camera, max_depth: float) -> tuple[Array, Array]:
        """Inward unit normals ``(k, 3)`` and offsets of the viewing pyramid's planes (camera frame): ``n . p >= d``."""
        x0, x1, y0, y1 = camera.normalized_bounds
        N = np.array([[1.0, 0.0, -x0], [-1.0, 0.0, x1], [0.0, 1.0, -y0], [0.0, -1.0, y1], [0.0, 0.0, 1.0]])
        d = np.array([0.0, 0.0, 0.0, 0.0, camera.near])
        if np.isfinite(max_depth):
            N = np.vstack([N, [0.0, 0.0, -1.0]])
            d = np.append(d, -max_depth)
        norm = np.linalg.norm(N, axis=1)
        return N / norm[:, None], d / norm

    def visible_links(self, F: Array, wTc: Array, camera: Camera, max_depth: float) -> Array:
        """Boolean per stand-in: its hull may meet the viewing pyramid up to ``max_depth`` (conservative)."""
        N, d = self._pyramid(camera, max_depth)
        Fk = F[self._frames]
        W = np.einsum("kij,kj->ki", Fk[:, :3, :3], self._centres) + Fk[:, :3, 3]
        Pc = (W - wTc[:3, 3]) @ wTc[:3, :3]
        near = np.all(Pc @ N.T - d > -self._radii[:, None], axis=1)
        show = np.zeros(len(self.links), dtype=bool)
        cTw = inv_pose(wTc)
        for k, (fi, _, _, Vf) in enumerate(self.links):
            if not near[k]:
                continue
            M = cTw @ F[fi]
            Vc = Vf @ M[:3, :3].T + M[:3, 3]
            show[k] = not np.any(np.all(Vc @ N.T - d < 0.0, axis=0))
        return show

    def update(self, wTc: Array, camera: Camera, max_depth: float) -> int:
        """Pose and show the stand-ins in view, hide the others; returns the number shown."""
        F = self.kin.fk(self.plant.joint_positions())
        show = self.visible_links(F, wTc, camera, max_depth)
        cl = self.scene.client
        for k, (fi, T, body, _) in enumerate(self.links):
            if show[k]:
                sim_scene.set_body_pose(cl, body, F[fi] @ T)
            if show[k] != self._shown[k]:
                p.changeVisualShape(body, -1, rgbaColor=[*ARM_RGBA[:3], 1.0 if show[k] else 0.0], physicsClientId=cl)
        self._shown = show
        return int(show.sum())


# ---------------------------------------------------------------------------------------------- external view
EXTERNAL_SIZE = (640, 480)
EXTERNAL_FOV_X = math.radians(60.0)
_EXTERNAL_SCENES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def external_camera(width: int = EXTERNAL_SIZE[0], height: int = EXTERNAL_SIZE[1]) -> Camera:
    """Pinhole camera of the external view."""
    f = 0.5 * width / math.tan(0.5 * EXTERNAL_FOV_X)
    return Camera(f, f, 0.5 * (width - 1), 0.5 * (height - 1), width, height, 0.02, 10.0)


def external_pose(env: Any) -> Array:
    """Fixed viewpoint ``wTc``: for the Panda, the arm and the target from the front right; for the free camera,
    the target from the side, at a distance that keeps the goal camera in view."""
    wTo = np.asarray(env.scenario.world_target_pose, dtype=float)
    target = wTo[:3, 3]
    if env.robot == "panda":
        return look_at(target + np.array([0.75, -0.9, 0.55]), [0.3, 0.0, 0.25])
    eye_goal = (wTo @ inv_pose(env.model.goal_pose))[:3, 3]
    reach = max(0.3, float(np.linalg.norm(eye_goal - target)))
    mid = 0.5 * (target + eye_goal)
    return look_at(mid + reach * np.array([1.2, -1.5, 0.6]), mid)


def camera_marker_mesh(size: float = 0.03) -> tuple[Array, list[int], Array]:
    """A small pyramid (apex at the pinhole, base ``size`` ahead along +z) plus a housing box behind it."""
    h = 0.5 * size
    base = np.array([[-h, -0.75 * h, size], [h, -0.75 * h, size], [h, 0.75 * h, size], [-h, 0.75 * h, size]])
    box = np.array([[sx * h, sy * h, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-size, 0.0)])
    V1, i1, N1 = hull_mesh(np.vstack([np.zeros(3), base]))
    V2, i2, N2 = hull_mesh(box)
    return np.vstack([V1, V2]), i1 + [k + len(V1) for k in i2], np.vstack([N1, N2])


class _FreeView:
    def __init__(self, env: Any) -> None:
        self.scene = RenderScene(env.scenario, draw_body=True)
        self.marker = self.scene.add_mesh(camera_marker_mesh(), (0.15, 0.15, 0.15, 1.0))


def external_view(env: Any, width: int = EXTERNAL_SIZE[0], height: int = EXTERNAL_SIZE[1]) -> NDArray[np.uint8]:
    """An external view of the scene (uint8 HxWx3) from a fixed viewpoint: for the Panda the simulation scene
    itself (arm included); for the free camera the target plus a small camera marker at the camera's pose."""
    env = getattr(env, "unwrapped", env)
    cam = external_camera(width, height)
    wTv = external_pose(env)
    if env.robot == "panda":
        env.plant.sync_bodies()
        rgb, depth = render_client(env.plant.client, cam, wTv)
        return rgb
    view = _EXTERNAL_SCENES.get(env)
    if view is None:
        view = _EXTERNAL_SCENES[env] = _FreeView(env)
    wTo = np.asarray(env.scenario.world_target_pose, dtype=float)
    cTo = env.plant.cTo
    sim_scene.set_body_pose(view.scene.client, view.marker, wTo @ inv_pose(cTo))
    return view.scene.render(cam, wTv, background=True, analytic_body=False)
