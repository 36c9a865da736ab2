"""PyBullet scene: client lifecycle, the table, the target bodies, obstacles, ray tests (no physics stepping).

Every scene lives in its own ``DIRECT`` client (:func:`connect`); nothing here ever touches PyBullet's global default
client. The builders are shared by the Panda plant (:mod:`vs_gym.plants.panda`) and by render-only scenes::

    client = connect()
    table = build_table(client, scenario)
    bodies = build_target_bodies(client, scenario)   # {"body": id, "point0": id, ..., "obstacle0": id}
    hits = ray_test(client, starts, ends)            # [(body id or -1, fraction, hit point), ...]
    disconnect(client)

Frames (:mod:`vs_gym.conventions`): the target frame ``o`` is placed at ``scenario.world_target_pose`` (``wTo``); its
z axis points *into* the body (down for the shipped scenarios). Obstacles are given in the target frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pybullet as p
import pybullet_data
from numpy.typing import ArrayLike, NDArray

from vs_gym.geometry import make_pose, plane_basis
from vs_gym.scenarios import Scenario
from vs_gym.targets import Ball, Disc, FaceBody, Target
from vs_gym.targets.base import (  # noqa: F401  (re-exported: the drawing constants live with the targets)
    BODY_RGBA,
    CIRCLE_MARKER_RADIUS,
    DEFAULT_BOX_SIZE,
    DEFAULT_PLATE_SIZE,
    MARKER_LIFT,
    MARKER_THICKNESS,
    POINT_MARKER_RADIUS,
    POST_RADIUS,
    rgba,
)

Array = NDArray[np.float64]

#: table extents (m): x, y, thickness; the arm base (world origin) stands on it
TABLE_SIZE = (1.6, 1.2, 0.05)
TABLE_CENTER_XY = (0.35, 0.0)
TABLE_RGBA = (0.82, 0.71, 0.55, 1.0)
POST_RGBA = (0.35, 0.35, 0.35, 1.0)


# ---------------------------------------------------------------------------------------------- client lifecycle
def connect(gui: bool = False) -> int:
    """A new PyBullet ``DIRECT`` client (own id; never the global default) with ``pybullet_data`` on the path;
    ``gui=True``: a ``GUI`` client instead (one per process, PyBullet's rule; for ``render_mode="human"``)."""
    client = p.connect(p.GUI if gui else p.DIRECT)
    if client < 0:
        if gui:
            raise RuntimeError("could not open PyBullet's GUI (PyBullet allows one GUI client per process, and it "
                               "needs a display with OpenGL)")
        raise RuntimeError("could not start a PyBullet DIRECT client")
    p.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    p.setGravity(0.0, 0.0, 0.0, physicsClientId=client)
    return client


def disconnect(client: int | None) -> None:
    """Close ``client`` if it is still connected (idempotent)."""
    if client is None or client < 0:
        return
    try:
        if p.isConnected(physicsClientId=client):
            p.disconnect(physicsClientId=client)
    except p.error:  # already gone (interpreter shutdown)
        pass


# ---------------------------------------------------------------------------------------------- pose helpers
def matrix_to_quaternion(R: ArrayLike) -> tuple[float, float, float, float]:
    """PyBullet quaternion ``(x, y, z, w)`` of a rotation matrix (Shepperd's method)."""
    R = np.asarray(R, dtype=float)
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0.0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s, 0.25 * s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s, (R[2, 1] - R[1, 2]) / s
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s, (R[0, 2] - R[2, 0]) / s
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s, (R[1, 0] - R[0, 1]) / s
    n = float(np.sqrt(sum(c * c for c in q)))
    return tuple(float(c) / n for c in q)  # type: ignore[return-value]


def quaternion_to_matrix(quat: Sequence[float]) -> Array:
    """Rotation matrix of a PyBullet quaternion ``(x, y, z, w)``."""
    x, y, z, w = (float(c) for c in quat)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def pose_to_pybullet(T: ArrayLike) -> tuple[list[float], tuple[float, float, float, float]]:
    """``(position, quaternion xyzw)`` of a 4x4 pose."""
    T = np.asarray(T, dtype=float)
    return T[:3, 3].tolist(), matrix_to_quaternion(T[:3, :3])


def pybullet_to_pose(pos: Sequence[float], quat: Sequence[float]) -> Array:
    """4x4 pose of a PyBullet ``(position, quaternion xyzw)`` pair."""
    return make_pose(quaternion_to_matrix(quat), pos)


def set_body_pose(client: int, body: int, wTb: ArrayLike) -> None:
    """Move a body's base frame to the world pose ``wTb``."""
    pos, quat = pose_to_pybullet(wTb)
    p.resetBasePositionAndOrientation(body, pos, quat, physicsClientId=client)


def _rgba(color: Any, default: Sequence[float] = (1.0, 0.0, 0.0, 1.0)) -> list[float]:
    """An RGBA list from 3 or 4 numbers in [0, 1] (alpha defaults to 1)."""
    return rgba(color, default)


def feature_colors(scenario: Scenario) -> dict[str, list[float]]:
    """RGBA of every feature-carrying part of the target, in feature order (:meth:`Target.feature_colors`)."""
    return scenario.target.feature_colors(scenario.colors)


# ---------------------------------------------------------------------------------------------- primitive bodies
def create_box(
    client: int, wTb: ArrayLike, size: ArrayLike, rgba: Sequence[float], collision: bool = True
) -> int:
    """A static box of full extents ``size`` centred at the pose ``wTb``."""
    half = (0.5 * np.asarray(size, dtype=float)).tolist()
    vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=list(rgba), physicsClientId=client)
    col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client) if collision else -1
    pos, quat = pose_to_pybullet(wTb)
    return p.createMultiBody(0.0, col, vis, pos, quat, physicsClientId=client)


def create_sphere(client: int, center: ArrayLike, radius: float, rgba: Sequence[float], collision: bool = True) -> int:
    """A static ball."""
    vis = p.createVisualShape(p.GEOM_SPHERE, radius=float(radius), rgbaColor=list(rgba), physicsClientId=client)
    col = p.createCollisionShape(p.GEOM_SPHERE, radius=float(radius), physicsClientId=client) if collision else -1
    return p.createMultiBody(0.0, col, vis, np.asarray(center, dtype=float).tolist(), physicsClientId=client)


def create_cylinder(
    client: int, wTb: ArrayLike, radius: float, length: float, rgba: Sequence[float], collision: bool = True
) -> int:
    """A static cylinder along the local z axis of ``wTb`` (centred at its origin)."""
    vis = p.createVisualShape(
        p.GEOM_CYLINDER, radius=float(radius), length=float(length), rgbaColor=list(rgba), physicsClientId=client
    )
    col = (
        p.createCollisionShape(p.GEOM_CYLINDER, radius=float(radius), height=float(length), physicsClientId=client)
        if collision
        else -1
    )
    pos, quat = pose_to_pybullet(wTb)
    return p.createMultiBody(0.0, col, vis, pos, quat, physicsClientId=client)


def _frame_with_z(wTo: Array, origin_o: ArrayLike, z_o: ArrayLike) -> Array:
    """World pose of a frame at ``origin_o`` (target frame) whose z axis is ``z_o`` (target frame)."""
    return wTo @ make_pose(np.column_stack(plane_basis(z_o)), origin_o)


# ---------------------------------------------------------------------------------------------- scene builders
def table_top_box(scenario: Scenario) -> tuple[Array, Array]:
    """Centre and half extents (world, axis aligned) of the table box; its top face is at ``table_height``."""
    sx, sy, sz = TABLE_SIZE
    center = np.array([TABLE_CENTER_XY[0], TABLE_CENTER_XY[1], scenario.table_height - 0.5 * sz])
    return center, 0.5 * np.array([sx, sy, sz])


def build_table(client: int, scenario: Scenario) -> int:
    """The table: a static box whose top face is the plane ``z = scenario.table_height``; returns its body id."""
    center, half = table_top_box(scenario)
    return create_box(client, make_pose(np.eye(3), center), 2.0 * half, TABLE_RGBA)


def target_body_size(scenario: Scenario) -> Array | None:
    """Full extents of the target's box/plate (target frame, extending along +z from the face at z = 0); None if
    the target has none."""
    fb = scenario.target.face_body()
    return None if fb is None else np.asarray(fb.size, dtype=float)


def post_segments(scenario: Scenario) -> list[tuple[Array, Array]]:
    """World end points ``(top, bottom)`` of the posts that hold parts of the target (the balls) above the table."""
    return scenario.target.post_segments(scenario.world_target_pose, scenario.table_height)


def build_target_bodies(client: int, scenario: Scenario) -> dict[str, int]:
    """Bodies of the target and the obstacles, placed at ``scenario.world_target_pose``; returns ``name -> body id``.

    The target's parts (:meth:`vs_gym.targets.Target.parts`): its face body ``"body"`` (a box behind the face
    ``z = 0``), visual-only discs (``"point<i>"``, ``"circle"``, ``"marker"``: the colours of
    :meth:`~vs_gym.targets.Target.feature_colors`), balls ``"sphere<i>"`` on thin posts ``"post<i>"`` down to the
    table; then obstacles ``"obstacle<i>"`` (target frame). Discs have no collision shape; all other bodies do.
    """
    tgt, wTo = scenario.target, np.asarray(scenario.world_target_pose, dtype=float)
    bodies: dict[str, int] = {}
    for part in tgt.parts(scenario.colors):
        if isinstance(part, FaceBody):
            size = np.asarray(part.size, dtype=float)
            bodies[part.name] = create_box(client, wTo @ make_pose(np.eye(3), [0.0, 0.0, 0.5 * size[2]]), size,
                                           list(part.rgba))
        elif isinstance(part, Disc):
            z_in = -np.asarray(part.normal_out, dtype=float) + 0.0
            T = _frame_with_z(wTo, part.center + ((part.layer + 1) * MARKER_LIFT) * part.normal_out, z_in)
            bodies[part.name] = create_cylinder(client, T, part.radius, MARKER_THICKNESS, list(part.rgba),
                                                collision=False)
        elif isinstance(part, Ball):
            bodies[part.name] = create_sphere(client, wTo[:3, :3] @ part.center + wTo[:3, 3], float(part.radius),
                                              list(part.rgba))
    for i, (top, bottom) in enumerate(post_segments(scenario)):
        length = float(top[2] - bottom[2])
        T = make_pose(np.eye(3), 0.5 * (top + bottom))
        bodies[f"post{i}"] = create_cylinder(client, T, POST_RADIUS, length, POST_RGBA)
    for i, ob in enumerate(scenario.obstacles):
        rgba_ = list(ob.rgba)
        if ob.shape == "box":
            bodies[f"obstacle{i}"] = create_box(client, wTo @ make_pose(np.eye(3), ob.position), ob.size, rgba_)
        else:
            center = wTo[:3, :3] @ ob.position + wTo[:3, 3]
            bodies[f"obstacle{i}"] = create_sphere(client, center, float(ob.radius), rgba_)
    return bodies


def collision_body_ids(bodies: dict[str, int], target: Target) -> list[int]:
    """The ids of the bodies returned by :func:`build_target_bodies` that have a collision shape (all but the
    target's discs)."""
    visual_only = {q.name for q in target.parts({}) if isinstance(q, Disc)}
    return [b for name, b in bodies.items() if name not in visual_only]


# ---------------------------------------------------------------------------------------------- queries
def ray_test(client: int, starts: ArrayLike, ends: ArrayLike) -> list[tuple[int, float, Array]]:
    """First hit of each ray ``starts[i] -> ends[i]`` (world): ``(body id or -1, hit fraction, hit position)``."""
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
    ends = np.atleast_2d(np.asarray(ends, dtype=float))
    if starts.shape != ends.shape or starts.shape[1] != 3:
        raise ValueError(f"ray starts/ends must both be N x 3, got {starts.shape} and {ends.shape}")
    out: list[tuple[int, float, Array]] = []
    batch = p.MAX_RAY_INTERSECTION_BATCH_SIZE if hasattr(p, "MAX_RAY_INTERSECTION_BATCH_SIZE") else 1024
    for k in range(0, len(starts), batch):
        hits = p.rayTestBatch(starts[k:k + batch].tolist(), ends[k:k + batch].tolist(), physicsClientId=client)
        out.extend((int(h[0]), float(h[2]), np.array(h[3], dtype=float)) for h in hits)
    return out
