"""Franka Panda with an eye-in-hand camera: kinematic plant in numpy, PyBullet for geometry and rendering.

The arm (``pybullet_data/franka_panda/panda.urdf``, fixed base at the world origin) carries a camera rigidly
mounted on the hand: camera z along the gripper approach axis (flange z), camera x/y along the hand's x/y axes,
origin :data:`CAMERA_OFFSET` in the hand frame (beside the hand, just behind the fingertips, so the fingers stay
out of the image). ``cTo = inv(wTc(q)) @ wTo``.

Speed. Everything a step needs is numpy: forward kinematics and the geometric Jacobian from the URDF joint origins
(read once from PyBullet's ``getJointInfo``, verified against ``getLinkState`` / ``calculateJacobian`` in
``tests/test_panda.py``), damped least squares, and a conservative sphere model of the arm for the collision
broad phase (spheres fitted once to PyBullet's collision hulls; link0/link1, which cannot come near, are dropped).
PyBullet (``getClosestPoints`` on the real collision hulls) is consulted only when an inflated sphere comes within
:data:`BROADPHASE_PAD` + :data:`COLLISION_MARGIN` of the table or the target, so ``in_collision`` is exactly
PyBullet's answer; and the sphere test itself is skipped while the joint motion since its last look (bounded by
``sum_i |dq_i| rho_i``) cannot have used up the clearance it found. PyBullet's body state is synchronised lazily
(:meth:`PandaPlant.sync_bodies`), e.g. for rendering. Not modelled: self-collision of the arm
(``benchmarks/panda_self_clearance.py``: no self-contact in 5457 steps of IBVS, PBVS and random actions on the three
ids; closest approach 19 mm, between PyBullet links 4 and 6).

Motion (``apply_twist``). The camera twist ``xi = (v, w)`` (camera frame) is mapped to joint velocities with the
camera body Jacobian ``J_c = Ad(cTf) J_f`` (the flange body Jacobian moved to the camera by the adjoint) and
damped least squares ``qdot = J_c^T (J_c J_c^T + lambda^2 I)^-1 xi`` (Nakamura & Hanafusa 1986; the damping grows
only near singularities). Limits:

* velocity: if any ``|qdot_i|`` exceeds the Panda limit, the whole vector is scaled down (direction kept);
* position: a joint that would leave its range within ``dt`` is clamped to stop exactly at the limit and the
  remaining twist is redistributed over the other joints (DLS again); the final ``q`` is clipped to the limits.

Integration is kinematic, ``q <- q + qdot dt`` (no dynamics stepping; deterministic bit for bit), so the camera
moves as ``wTc exp(xi dt)`` to first order in ``dt``.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
import pybullet as p
from scipy.linalg.lapack import dposv as _dposv

from vs_gym.geometry import inv_pose, make_pose, rot_log
from vs_gym.imaging import sim_scene
from vs_gym.plants.base import Array, Plant
from vs_gym.scenarios import Scenario, load_scenario
from vs_gym.targets import Ball, FaceBody

PANDA_URDF = "franka_panda/panda.urdf"
N_ARM_JOINTS = 7
FLANGE_LINK = 7  # PyBullet link index of panda_link8 (the flange)
HAND_LINK = 8  # panda_hand (rotated -pi/4 about the flange z)
#: fixed rest ("ready") configuration: the IK starts here, deterministically
HOME_Q = np.array([0.0, -math.pi / 4, 0.0, -3 * math.pi / 4, 0.0, math.pi / 2, math.pi / 4])
FINGER_OPENING = 0.0  # finger joint positions (m), kept fixed
#: camera origin in the hand frame (m); camera axes = hand axes (z = approach axis)
CAMERA_OFFSET = np.array([0.05, 0.0, 0.09])
#: camera housing (m): a box behind the pinhole, full extents in the camera frame
CAMERA_BOX = np.array([0.03, 0.09, 0.03])
CAMERA_RGBA = (0.15, 0.15, 0.15, 1.0)
#: the arm is in collision when any arm/camera surface is closer than this (m) to the table, target or obstacles
COLLISION_MARGIN = 0.005
#: extra distance (m) at which the sphere model asks PyBullet for the exact answer
BROADPHASE_PAD = 0.01
#: damped least squares: lambda^2 = DLS_LAMBDA_MAX^2 (1 - w / DLS_W0)^2 when the manipulability w < DLS_W0
DLS_LAMBDA_MAX = 0.05
DLS_W0 = 0.01  # typical w = sqrt(det(J J^T)) over the scenarios' start poses: 0.014 .. 0.09
IK_TOL_POS = 1e-3  # m (the acceptance threshold of reset)
IK_TOL_ROT = 1e-3  # rad
IK_NEWTON_TOL = 1e-9  # m / rad: Newton stops when every component of the pose error is below this


# ---------------------------------------------------------------------------------------------- kinematic model
class PandaKinematics:
    """Panda joint chain read once from a loaded PyBullet body; numpy FK and camera Jacobian.

    ``fk(q)`` returns the world frames of ``[link0, link1, ..., link7]`` (8 x 4 x 4); joint ``i`` rotates about the
    z axis of frame ``i + 1``. ``link7_T_camera`` maps camera coordinates to link-7 coordinates.
    """

    def __init__(self, client: int, robot: int) -> None:
        kw = {"physicsClientId": client}
        self.joint_origins = np.empty((N_ARM_JOINTS, 4, 4))  # parent link frame -> joint frame at q = 0
        fixed = []  # link7 -> flange -> hand -> fingers (fixed / frozen joints)
        self.lower = np.empty(N_ARM_JOINTS)
        self.upper = np.empty(N_ARM_JOINTS)
        self.max_velocity = np.empty(N_ARM_JOINTS)
        for j in range(p.getNumJoints(robot, **kw)):
            info = p.getJointInfo(robot, j, **kw)
            T = _joint_origin(client, robot, info)
            if j < N_ARM_JOINTS:
                if info[2] != p.JOINT_REVOLUTE or not np.allclose(info[13], (0.0, 0.0, 1.0)):
                    raise RuntimeError(f"unexpected Panda joint {info[1]!r}: revolute about z expected")
                self.joint_origins[j] = T
                self.lower[j], self.upper[j], self.max_velocity[j] = info[8], info[9], info[11]
            else:
                fixed.append((j, info[16], T, np.array(info[13])))
        # frames of the links after link 7, expressed in link 7 (fingers at FINGER_OPENING)
        self.link7_T: dict[int, Array] = {N_ARM_JOINTS - 1: np.eye(4)}
        for j, parent, T, axis in fixed:
            slide = make_pose(np.eye(3), axis * FINGER_OPENING) if np.any(axis) else np.eye(4)
            self.link7_T[j] = self.link7_T[parent] @ T @ slide
        self.link7_T_flange = self.link7_T[FLANGE_LINK]
        self.link7_T_hand = self.link7_T[HAND_LINK]
        self.flange_T_camera = inv_pose(self.link7_T_flange) @ self.link7_T_hand @ make_pose(np.eye(3), CAMERA_OFFSET)
        self.link7_T_camera = self.link7_T_flange @ self.flange_T_camera
        # origin_i @ Rz(q) = B0 + cos(q) B1 + sin(q) B2
        B = np.zeros((N_ARM_JOINTS, 3, 4, 4))
        B[:, 0, :, 2:] = self.joint_origins[:, :, 2:]
        B[:, 1, :, :2] = self.joint_origins[:, :, :2]
        B[:, 2, :, 0] = self.joint_origins[:, :, 1]
        B[:, 2, :, 1] = -self.joint_origins[:, :, 0]
        self._B = B.reshape(N_ARM_JOINTS, 3, 16)
        self._cs = np.ones((N_ARM_JOINTS, 1, 3))
        self._eye4 = np.eye(4)

    def fk(self, q: Array) -> Array:
        """World frames of link0..link7 (8 x 4 x 4) at joint positions ``q``: ``T_{i+1} = T_i @ origin_i @ Rz(q_i)``,
        with ``origin_i @ Rz(q_i) = B0_i + cos(q_i) B1_i + sin(q_i) B2_i`` (one batched product)."""
        cs = self._cs.copy()
        cs[:, 0, 1] = np.cos(q)
        cs[:, 0, 2] = np.sin(q)
        A = (cs @ self._B).reshape(N_ARM_JOINTS, 4, 4)
        F = np.empty((N_ARM_JOINTS + 1, 4, 4))
        F[0] = self._eye4
        F[1] = A[0]
        for i in range(1, N_ARM_JOINTS):
            np.matmul(F[i], A[i], out=F[i + 1])
        return F

    def link_frame(self, link: int) -> tuple[int, Array]:
        """``(i, frameTlink)``: PyBullet link index ``link`` (-1 = link0) sits at ``fk(q)[i] @ frameTlink``;
        links after joint 7 are rigidly attached to link 7."""
        if link == -1:
            return 0, np.eye(4)
        if link < N_ARM_JOINTS:
            return link + 1, np.eye(4)
        return N_ARM_JOINTS, self.link7_T[link]

    def camera_pose(self, F: Array) -> Array:
        """``wTc`` from the link frames of :meth:`fk`."""
        return F[N_ARM_JOINTS] @ self.link7_T_camera

    def world_jacobian_t(self, F: Array, p_world: Array) -> Array:
        """Transposed geometric Jacobian (7 x 6) of the point ``p_world`` rigidly attached to link 7: row ``i`` is
        ``(z_i x (p - p_i), z_i)`` for the revolute joint ``i`` (world axis ``z_i`` through ``p_i``), so that
        ``(v, w) = J @ qdot`` gives the point's velocity and the angular velocity in world coordinates."""
        Z = F[1:, :3, 2]
        D = p_world - F[1:, :3, 3]
        Jt = np.empty((N_ARM_JOINTS, 6))
        Jt[:, :3] = (Z[:, :, None] * D[:, None, :]).reshape(N_ARM_JOINTS, 9) @ _LEVI_CIVITA
        Jt[:, 3:] = Z
        return Jt

    def world_jacobian(self, F: Array, p_world: Array) -> Array:
        """Geometric Jacobian (6 x 7) of a point of link 7 in world coordinates (see :meth:`world_jacobian_t`)."""
        return self.world_jacobian_t(F, p_world).T.copy()

    def body_jacobian(self, F: Array, wTc: Array) -> Array:
        """Body Jacobian of the camera (6 x 7): ``xi_c = J @ qdot`` with ``xi_c = (v, w)`` in the camera frame;
        ``J = diag(R_c^T, R_c^T) J_world(p_c)``, i.e. ``Ad(cTf) J_f`` with the flange body Jacobian ``J_f``."""
        Jt = self.world_jacobian_t(F, wTc[:3, 3])
        return (Jt.reshape(2 * N_ARM_JOINTS, 3) @ wTc[:3, :3]).reshape(N_ARM_JOINTS, 6).T.copy()

    def motion_bounds(self, frame_idx: Array, centres_local: Array) -> Array:
        """``rho_i`` (m): no point at ``centres_local[k]`` (in frame ``frame_idx[k]``) is farther than ``rho_i`` from
        joint ``i``'s axis, whatever ``q`` (sums of link offsets along the chain). A joint motion ``dq`` moves every
        such point by at most ``sum_i |dq_i| rho_i``."""
        link_len = np.linalg.norm(self.joint_origins[:, :3, 3], axis=1)  # origin_i translation, in frame i
        rho = np.zeros(N_ARM_JOINTS)
        for f, c in zip(frame_idx, centres_local):
            for i in range(min(int(f), N_ARM_JOINTS)):  # joint i moves frames i+1..7
                rho[i] = max(rho[i], float(link_len[i + 1:int(f)].sum() + np.linalg.norm(c)))
        return rho


_LEVI_CIVITA = np.zeros((3, 3, 3))
for _i, _j, _k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
    _LEVI_CIVITA[_i, _j, _k], _LEVI_CIVITA[_j, _i, _k] = 1.0, -1.0
_LEVI_CIVITA = _LEVI_CIVITA.reshape(9, 3)  # (a outer b).ravel() @ _LEVI_CIVITA = a x b


def _joint_origin(client: int, robot: int, info: tuple) -> Array:
    """Parent *link* frame -> joint frame at q = 0. PyBullet gives the joint frame relative to the parent's inertial
    frame, and its ``parentFrameOrn`` is the conjugate of the URDF origin rotation (checked against getLinkState)."""
    inertial = p.getDynamicsInfo(robot, info[16], physicsClientId=client)
    qx, qy, qz, qw = info[15]
    to_pose = sim_scene.pybullet_to_pose
    return to_pose(inertial[3], inertial[4]) @ to_pose(info[14], (-qx, -qy, -qz, qw))


def dls_solve(Jt: Array, xi: Array) -> Array:
    """Damped least squares ``J^T (J J^T + lambda^2 I)^-1 xi`` for the transposed Jacobian ``Jt`` (n x 6).

    ``lambda^2 = DLS_LAMBDA_MAX^2 (1 - w / DLS_W0)^2`` when the manipulability ``w = sqrt(det(J J^T))`` is below
    ``DLS_W0``, else 0 (Nakamura & Hanafusa 1986); ``w`` comes free with the Cholesky factor of ``J J^T``.
    """
    A = Jt.T @ Jt
    chol, y, info = _dposv(A, xi)
    w = float(chol.diagonal().prod()) if info == 0 else 0.0
    if w < DLS_W0:
        A.flat[::7] += DLS_LAMBDA_MAX**2 * (1.0 - w / DLS_W0) ** 2 + 1e-12
        chol, y, info = _dposv(A, xi)
        if info != 0:
            raise np.linalg.LinAlgError("damped least squares failed")
    return Jt @ y


# ---------------------------------------------------------------------------------------------- collision model
@functools.lru_cache(maxsize=1)
def _link_hull_vertices() -> dict[int, Array]:
    """Convex-hull vertices PyBullet collides with, per PyBullet link index (-1 = base), in the URDF link frame."""
    client = sim_scene.connect()
    try:
        robot = scene_load_panda(client)
        out: dict[int, Array] = {}
        for j in range(-1, p.getNumJoints(robot, physicsClientId=client)):
            if not p.getCollisionShapeData(robot, j, physicsClientId=client):
                continue
            V = np.array(p.getMeshData(robot, j, physicsClientId=client)[1], dtype=float)
            d = p.getDynamicsInfo(robot, j, physicsClientId=client)
            T = sim_scene.pybullet_to_pose(d[3], d[4])  # mesh vertices are given in the inertial frame
            out[j] = V @ T[:3, :3].T + T[:3, 3]
        return out
    finally:
        sim_scene.disconnect(client)


def _hull_surface_samples(V: Array, spacing: float = 0.004) -> Array:
    """Points on the surface of the convex hull of ``V`` (vertices and a barycentric grid on each facet)."""
    from scipy.spatial import ConvexHull

    hull = ConvexHull(V)
    pts = [V[hull.vertices]]
    for simplex in hull.simplices:
        a, b, c = V[simplex]
        n = max(1, int(math.ceil(max(np.linalg.norm(b - a), np.linalg.norm(c - a), np.linalg.norm(c - b)) / spacing)))
        i, k = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
        m = (i + k) <= n
        u, w = i[m] / n, k[m] / n
        pts.append(a + np.outer(u, b - a) + np.outer(w, c - a))
    return np.vstack(pts)


def fit_spheres(V: Array, n: int, pad: float = 0.003) -> tuple[Array, Array]:
    """``n`` spheres along the principal axis of a convex hull that together cover its surface samples, each
    radius padded by ``pad`` (m) for the sampling gaps. Returns ``(centres (n, 3), radii (n,))``."""
    S = _hull_surface_samples(V)
    m = S.mean(axis=0)
    axis = np.linalg.svd(S - m, full_matrices=False)[2][0]
    t = (S - m) @ axis
    edges = np.linspace(t.min(), t.max(), n + 1)
    centres, radii = [], []
    for k in range(n):
        sel = S[(t >= edges[k] - 1e-9) & (t <= edges[k + 1] + 1e-9)]
        if len(sel) == 0:
            continue
        c = 0.5 * (sel.min(axis=0) + sel.max(axis=0))
        centres.append(c)
        radii.append(float(np.linalg.norm(sel - c, axis=1).max()) + pad)
    return np.array(centres), np.array(radii)


#: number of spheres per PyBullet link index (-1 = base link0); links 7 and 11 have no collision shape
SPHERES_PER_LINK = {-1: 3, 0: 6, 1: 6, 2: 6, 3: 6, 4: 7, 5: 5, 6: 4, 8: 6, 9: 2, 10: 2}


@functools.lru_cache(maxsize=1)
def _arm_spheres_local() -> tuple[tuple[int, Array, Array], ...]:
    """Per PyBullet link index: covering spheres in that link's frame (computed once per process)."""
    verts = _link_hull_vertices()
    return tuple((j, *fit_spheres(verts[j], n)) for j, n in SPHERES_PER_LINK.items() if j in verts)


def scene_load_panda(client: int) -> int:
    """Load the Panda (fixed base at the world origin) into ``client``."""
    return p.loadURDF(
        PANDA_URDF, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], useFixedBase=True, physicsClientId=client,
        flags=p.URDF_ENABLE_CACHED_GRAPHICS_SHAPES,
    )


class SphereModel:
    """Conservative spheres on the arm (in the FK frames) and the primitives around it, for the collision broad phase.

    Every sphere covers part of a link's collision hull (plus :data:`BROADPHASE_PAD` and :data:`COLLISION_MARGIN`);
    the world is the table plane, the target's boxes, balls and posts, and the obstacles. The arm base (link0) is
    never tested against the table.
    """

    def __init__(self, kin: PandaKinematics, scenario: Scenario, pad: float) -> None:
        frame_idx, centres, radii, base = [], [], [], []
        for j, C, r in _arm_spheres_local():
            fi, T = kin.link_frame(j)
            for c, rad in zip(C, r):
                frame_idx.append(fi)
                centres.append(T[:3, :3] @ c + T[:3, 3])
                radii.append(rad)
                base.append(j == -1)
        # camera housing (box behind the pinhole, long side along camera y): three cubes' circumscribed spheres
        side = CAMERA_BOX[0]
        for y in (-side, 0.0, side):
            c = kin.link7_T_camera @ np.array([0.0, y, -0.5 * CAMERA_BOX[2], 1.0])
            frame_idx.append(N_ARM_JOINTS)
            centres.append(c[:3])
            radii.append(0.5 * math.sqrt(3.0) * side + 0.001)
            base.append(False)
        self.frame_idx = np.array(frame_idx)
        self.centres_local = np.array(centres)
        self.centres_h = np.hstack([self.centres_local, np.ones((len(centres), 1))])[:, :, None]
        self.hull_radii = np.array(radii)
        self.radii = self.hull_radii + pad + COLLISION_MARGIN
        self.not_base = ~np.array(base)
        self.table_height = float(scenario.table_height)
        self.table_radii = np.where(self.not_base, self.radii, -np.inf)  # base spheres never count against the table
        wTo = np.asarray(scenario.world_target_pose, dtype=float)
        boxes = []  # (wTb, half extents)
        balls = []  # (centre, radius)
        for part in scenario.target.parts(scenario.colors):  # the target's collision bodies (discs are visual)
            if isinstance(part, FaceBody):
                size = np.asarray(part.size, dtype=float)
                boxes.append((wTo @ make_pose(np.eye(3), [0.0, 0.0, 0.5 * size[2]]), 0.5 * size))
            elif isinstance(part, Ball):
                balls.append((wTo[:3, :3] @ part.center + wTo[:3, 3], float(part.radius)))
        for ob in scenario.obstacles:
            if ob.shape == "box":
                boxes.append((wTo @ make_pose(np.eye(3), ob.position), 0.5 * np.asarray(ob.size)))
            else:
                balls.append((wTo[:3, :3] @ ob.position + wTo[:3, 3], float(ob.radius)))
        self.box_R = np.array([b[0][:3, :3] for b in boxes]).reshape(-1, 3, 3)
        self.box_t = np.array([b[0][:3, 3] for b in boxes]).reshape(-1, 3)
        self.box_half = np.array([b[1] for b in boxes]).reshape(-1, 3)
        self.ball_c = np.array([b[0] for b in balls]).reshape(-1, 3)
        self.ball_r = np.array([b[1] for b in balls]).reshape(-1)
        segs = sim_scene.post_segments(scenario)
        self.seg_a = np.array([sg[0] for sg in segs]).reshape(-1, 3)
        self.seg_d = np.array([sg[1] - sg[0] for sg in segs]).reshape(-1, 3)
        self.seg_r = sim_scene.POST_RADIUS
        # one ball bounding every target/obstacle primitive (quick rejection)
        pts = [t + R @ (hh * (2.0 * np.array(c) - 1.0)) for t, R, hh in zip(self.box_t, self.box_R, self.box_half)
               for c in np.ndindex(2, 2, 2)]
        prims = [(x, 0.0) for x in pts] + [(c, float(r)) for c, r in zip(self.ball_c, self.ball_r)]
        prims += [(x, self.seg_r) for a, d in zip(self.seg_a, self.seg_d) for x in (a, a + d)]
        if prims:
            self.bound_c = np.mean([x for x, _ in prims], axis=0)
            self.bound_r = max(float(np.linalg.norm(x - self.bound_c)) + rr for x, rr in prims)
        else:
            self.bound_c, self.bound_r = np.zeros(3), -np.inf
        self._single_box = len(self.box_t) == 1 and not len(self.ball_c) and not len(self.seg_a)
        self._drop_static_spheres(kin)
        #: a joint step dq moves every sphere centre by at most dq @ rho (m)
        self.rho = kin.motion_bounds(self.frame_idx, self.centres_local)

    def _drop_static_spheres(self, kin: PandaKinematics) -> None:
        """Leave out of the collision tests the spheres of link0 (fixed) and link1 (turning about the vertical base
        axis, so at a constant height and distance from that axis) if no configuration can bring them near the table
        or the target. The public arrays keep every sphere (render stand-ins use them)."""
        keep = np.ones(len(self.radii), dtype=bool)
        T = kin.joint_origins[0]
        if np.allclose(T[:3, 2], [0.0, 0.0, 1.0]) and np.allclose(T[:2, 3], 0.0):
            static = self.frame_idx <= 1
            c = np.where(static[:, None], self.centres_local @ T[:3, :3].T + T[:3, 3], 0.0)
            c[self.frame_idx == 0] = self.centres_local[self.frame_idx == 0]
            clear = True
            for k in np.flatnonzero(static):
                z, rho_h = c[k, 2], float(np.linalg.norm(c[k, :2]))
                if self.frame_idx[k] == 1 and z - self.radii[k] <= self.table_height:
                    clear = False
                if np.isfinite(self.bound_r):
                    b = self.bound_c
                    if self.frame_idx[k] == 0:
                        gap = float(np.linalg.norm(b - c[k]))
                    else:
                        gap = math.hypot(float(np.linalg.norm(b[:2])) - rho_h, float(b[2] - z))
                    if gap - self.radii[k] - self.bound_r <= 0.0:
                        clear = False
            if clear:
                keep = ~static
        self._frame_idx, self._centres_h = self.frame_idx[keep], self.centres_h[keep]
        self._radii, self._table_radii = self.radii[keep], self.table_radii[keep]

    def world_centres(self, F: Array) -> Array:
        """Sphere centres in the world (N x 3) for the link frames ``F`` of :meth:`PandaKinematics.fk`."""
        return np.matmul(F[self.frame_idx, :3, :], self.centres_h)[:, :, 0]

    def _tested_centres(self, F: Array) -> Array:
        return np.matmul(F[self._frame_idx, :3, :], self._centres_h)[:, :, 0]

    def clearance(self, F: Array) -> float:
        """A lower bound (m) on the gap between every inflated sphere and the table and target; ``<= 0`` means
        "look closer" (:meth:`near`). The target is its box when it is a single box (points, circle), else the
        ball bounding all its primitives."""
        W = self._tested_centres(F)
        table = float((W[:, 2] - self._table_radii).min()) - self.table_height
        if self._single_box:
            e = np.maximum(np.abs((W - self.box_t[0]) @ self.box_R[0]) - self.box_half[0], 0.0)
            target = float((np.sqrt(np.einsum("ij,ij->i", e, e)) - self._radii).min())
        else:
            d = W - self.bound_c
            target = float((np.sqrt(np.einsum("ij,ij->i", d, d)) - self._radii).min()) - self.bound_r
        return min(table, target)

    def near(self, F: Array) -> bool:
        """True if any inflated sphere reaches the table plane or a target/obstacle primitive."""
        W = self._tested_centres(F)
        r = self._radii
        if float((W[:, 2] - self._table_radii).min()) < self.table_height:
            return True
        for R, t, h in zip(self.box_R, self.box_t, self.box_half):
            e = np.maximum(np.abs((W - t) @ R) - h, 0.0)
            if np.any(np.einsum("ij,ij->i", e, e) < r * r):
                return True
        if len(self.ball_c):
            dist = np.linalg.norm(W[:, None, :] - self.ball_c[None], axis=2)
            if np.any(dist < r[:, None] + self.ball_r[None]):
                return True
        for a, dseg in zip(self.seg_a, self.seg_d):
            u = np.clip((W - a) @ dseg / (dseg @ dseg), 0.0, 1.0)
            if np.any(np.linalg.norm(W - a - u[:, None] * dseg, axis=1) < r + self.seg_r):
                return True
        return False


def _pose_error_world(wTc: Array, wTc_des: Array) -> Array:
    """Pose error in world coordinates ``(t* - t, R log(R^T R*))``: the twist (of a point at the camera origin)
    that a first-order step along the world Jacobian must realise."""
    R = wTc[:3, :3]
    return np.concatenate([wTc_des[:3, 3] - wTc[:3, 3], R @ _rot_log_fast(R.T @ wTc_des[:3, :3])])


def _rot_log_fast(R: Array) -> Array:
    """:func:`vs_gym.geometry.rot_log` with scalar arithmetic (the near-pi case is delegated)."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = R.tolist()
    c = max(-1.0, min(1.0, 0.5 * (r00 + r11 + r22 - 1.0)))
    th = math.acos(c)
    vx, vy, vz = r21 - r12, r02 - r20, r10 - r01
    if th < 1e-8:
        k = 0.5
    elif math.pi - th < 1e-6:
        return rot_log(R)
    else:
        k = th / (2.0 * math.sin(th))
    return np.array([k * vx, k * vy, k * vz])


def _pinv_step(Jt: Array, e: Array) -> Array:
    """Minimum-norm Newton step ``J^+ e`` (tiny damping; more if ``J`` is singular)."""
    A = Jt.T @ Jt
    A.flat[::7] += 1e-12
    chol, y, info = _dposv(A, e)
    if info != 0:
        A.flat[::7] += 1e-6
        chol, y, info = _dposv(A, e)
    return Jt @ y


# ---------------------------------------------------------------------------------------------- the plant
class PandaPlant(Plant):
    """Eye-in-hand Panda (kinematic): see the module docstring for the camera mount, limits and collision model.

    Besides the :class:`~vs_gym.plants.base.Plant` interface: :attr:`wTc` (camera pose in the world), :attr:`client`
    and the body ids :attr:`robot`, :attr:`table`, :attr:`target_bodies`, :attr:`camera_body` for rendering (call
    :meth:`sync_bodies` first), :meth:`exact_collision` and :meth:`min_distance` (PyBullet queries).
    """

    n_joints = N_ARM_JOINTS

    def __init__(self, scenario: Scenario | str = "pointsface", gui: bool = False) -> None:
        self.scenario = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
        sc = self.scenario
        self.wTo = np.array(sc.world_target_pose, dtype=float)
        self._client: int | None = sim_scene.connect(gui=gui)
        kw = {"physicsClientId": self._client}
        if gui:  # no side panels, and no drawing while the scene is built
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, **kw)
            p.configureDebugVisualizer(p.COV_ENABLE_RENDERING, 0, **kw)
        self.robot = scene_load_panda(self._client)
        self.table = sim_scene.build_table(self._client, sc)
        self.target_bodies = sim_scene.build_target_bodies(self._client, sc)
        self.camera_body = sim_scene.create_box(self._client, np.eye(4), CAMERA_BOX, CAMERA_RGBA, collision=True)
        self._obstacle_ids = [self.table, *sim_scene.collision_body_ids(self.target_bodies, sc.target)]
        self.kin = PandaKinematics(self._client, self.robot)
        self.lower, self.upper, self.max_velocity = self.kin.lower, self.kin.upper, self.kin.max_velocity
        self._inv_vmax = 1.0 / self.max_velocity
        self._q_mid, self._q_half = 0.5 * (self.upper + self.lower), 0.5 * (self.upper - self.lower)
        for j in range(N_ARM_JOINTS, p.getNumJoints(self.robot, **kw)):
            if p.getJointInfo(self.robot, j, **kw)[2] == p.JOINT_PRISMATIC:
                p.resetJointState(self.robot, j, FINGER_OPENING, **kw)
        # the camera housing is bolted to the hand: no collision between the two
        for link in range(-1, p.getNumJoints(self.robot, **kw)):
            p.setCollisionFilterPair(self.robot, self.camera_body, link, -1, 0, **kw)
        self.spheres = SphereModel(self.kin, sc, BROADPHASE_PAD)
        self._camera_box_offset = make_pose(np.eye(3), [0.0, 0.0, -0.5 * CAMERA_BOX[2]])
        self._cTo_template = np.eye(4)
        self._t_buf = np.zeros((3, 4))
        self._q = HOME_Q.copy()
        self._budget = -1.0  # clearance left before the broad phase must look again (m)
        self._set_q(HOME_Q.copy())
        # deterministic IK seed: the scenario's goal camera pose solved once from the fixed rest configuration
        q, F, wTc, ok = self._solve_ik(self.wTo @ inv_pose(sc.goal_pose), HOME_Q)
        self.q_seed = q if ok else HOME_Q.copy()
        self._set_q(self.q_seed.copy())
        # first Newton step of every reset, precomputed at the seed: q1 = q_seed + J_seed^+ e(wTc_seed, wTc*)
        self._seed_wTc = self._wTc.copy()
        Jt = self.kin.world_jacobian_t(self._F, self._seed_wTc[:3, 3])
        self._seed_pinv = Jt @ np.linalg.inv(Jt.T @ Jt + 1e-12 * np.eye(6))
        if gui:
            target = self.wTo[:3, 3]
            p.resetDebugVisualizerCamera(1.5, 50.0, -30.0, [0.5 * target[0], 0.5 * target[1], 0.3], **kw)
            p.configureDebugVisualizer(p.COV_ENABLE_RENDERING, 1, **kw)

    # ------------------------------------------------------------------ state
    def _set_q(self, q: Array, F: Array | None = None) -> None:
        """Adopt joint positions ``q`` (``F = fk(q)`` if known): FK, camera pose, ``cTo``; the collision budget
        shrinks by the bound on how far any sphere can have moved."""
        if self._budget > 0.0:
            self._budget -= float(np.abs(q - self._q) @ self.spheres.rho)
        self._q = q
        self._F = F = self.kin.fk(q) if F is None else F
        self._wTc = wTc = self.kin.camera_pose(F)
        T = self._t_buf.copy()
        T[:, 3] = wTc[:3, 3]
        D = self.wTo[:3] - T  # [R_o | t_o - t]
        cTo = self._cTo_template.copy()
        cTo[:3] = wTc[:3, :3].T @ D  # inv(wTc) @ wTo = [R^T R_o | R^T (t_o - t)]
        self._cTo = cTo
        self._synced = False
        self._collision: bool | None = None

    @property
    def cTo(self) -> Array:
        return self._cTo

    @property
    def wTc(self) -> Array:
        """Camera pose in the world (4 x 4)."""
        return self._wTc

    @property
    def client(self) -> int:
        """The PyBullet client id of this plant's scene (call :meth:`sync_bodies` before reading body poses)."""
        if self._client is None:
            raise RuntimeError("the plant is closed")
        return self._client

    def joint_positions(self) -> Array:
        return self._q.copy()

    def joint_observation(self) -> Array:
        return (self._q - self._q_mid) / self._q_half

    def get_state(self) -> dict[str, Any]:
        return {"q": self._q.copy()}

    def set_state(self, state: dict[str, Any]) -> None:
        q = np.array(state["q"], dtype=float)
        if q.shape != (N_ARM_JOINTS,) or not np.all(np.isfinite(q)):
            raise ValueError(f"Panda state 'q' must be {N_ARM_JOINTS} finite joint positions, got {state['q']!r}")
        self._budget = -1.0
        self._set_q(q)

    # ------------------------------------------------------------------ reset (inverse kinematics)
    def _solve_ik(self, wTc_des: Array, q0: Array | None = None, iters: int = 50) -> tuple[Array, Array, Array, bool]:
        """Newton iterations on the camera pose error (world frame: ``t* - t``, ``R log(R^T R*)``) with minimum-norm
        steps (capped at 0.3 rad) and joints clamped to their limits. ``q0=None`` starts with the precomputed step
        from the seed configuration. Returns ``(q, fk(q), wTc(q), converged to IK_NEWTON_TOL)``."""
        kin = self.kin
        if q0 is None:
            q = self.q_seed + self._seed_pinv @ _pose_error_world(self._seed_wTc, wTc_des)
        else:
            q = np.asarray(q0, dtype=float)
        q = np.minimum(np.maximum(q, self.lower), self.upper)
        for _ in range(iters):
            F = kin.fk(q)
            wTc = kin.camera_pose(F)
            e = _pose_error_world(wTc, wTc_des)
            if float(np.maximum.reduce(np.abs(e))) < IK_NEWTON_TOL:
                return q, F, wTc, True
            dq = _pinv_step(kin.world_jacobian_t(F, wTc[:3, 3]), e)
            peak = float(np.maximum.reduce(np.abs(dq)))
            if peak > 0.3:
                dq *= 0.3 / peak
            q = np.minimum(np.maximum(q + dq, self.lower), self.upper)
        F = kin.fk(q)
        wTc = kin.camera_pose(F)
        return q, F, wTc, float(np.abs(_pose_error_world(wTc, wTc_des)).max()) < IK_NEWTON_TOL

    @staticmethod
    def _pose_error(wTc: Array, wTc_des: Array) -> tuple[float, float]:
        pos = float(np.linalg.norm(wTc[:3, 3] - wTc_des[:3, 3]))
        rot = float(np.linalg.norm(rot_log(wTc[:3, :3].T @ wTc_des[:3, :3])))
        return pos, rot

    def _pybullet_ik(self, wTc_des: Array) -> Array:
        """PyBullet's null-space IK for the flange, started from the rest configuration (deterministic)."""
        kw = {"physicsClientId": self.client}
        for j in range(N_ARM_JOINTS):
            p.resetJointState(self.robot, j, HOME_Q[j], **kw)
        self._synced = False
        pos, quat = sim_scene.pose_to_pybullet(wTc_des @ inv_pose(self.kin.flange_T_camera))
        lo, hi = [*self.lower, 0.0, 0.0], [*self.upper, 0.04, 0.04]
        sol = p.calculateInverseKinematics(
            self.robot, FLANGE_LINK, pos, quat, lowerLimits=lo, upperLimits=hi,
            jointRanges=[h - l for h, l in zip(hi, lo)], restPoses=[*HOME_Q, FINGER_OPENING, FINGER_OPENING],
            maxNumIterations=200, residualThreshold=1e-8, **kw,
        )
        return np.array(sol[:N_ARM_JOINTS], dtype=float)

    def reset(self, cTo: Array) -> None:
        """Solve IK for ``wTc = wTo @ inv(cTo)``: numpy Newton from the scenario's seed configuration (the goal pose
        solved once from :data:`HOME_Q`), falling back to PyBullet's IK from :data:`HOME_Q` refined by Newton; both
        are deterministic. ``ValueError`` if the residual exceeds 1 mm / 1e-3 rad, a joint limit is violated or the
        arm is in collision."""
        wTc_des = self.wTo @ inv_pose(np.asarray(cTo, dtype=float))
        q, F, wTc, ok = self._solve_ik(wTc_des)
        if not ok:
            alt = self._solve_ik(wTc_des, self._pybullet_ik(wTc_des))
            if self._residual(alt[2], wTc_des) < self._residual(wTc, wTc_des):
                q, F, wTc, ok = alt
        where = f"camera at {np.round(wTc_des[:3, 3], 4).tolist()} m in the world"
        if not ok:
            pos_err, rot_err = self._pose_error(wTc, wTc_des)
            if pos_err > IK_TOL_POS or rot_err > IK_TOL_ROT:
                raise ValueError(
                    f"initial pose not reachable by the arm: {where}; IK residual {pos_err * 1e3:.2f} mm, "
                    f"{rot_err:.2e} rad (limits {IK_TOL_POS * 1e3:.0f} mm, {IK_TOL_ROT:.0e} rad)"
                )
        if np.any(q < self.lower) or np.any(q > self.upper):
            raise ValueError(f"initial pose not reachable by the arm: {where}; a joint limit is violated")
        prev = self._q
        self._budget = -1.0
        self._set_q(q, F)
        if self.in_collision():
            self._budget = -1.0
            self._set_q(prev)
            raise ValueError(f"initial pose not reachable by the arm: {where}; the arm is in collision there")

    def _residual(self, wTc: Array, wTc_des: Array) -> float:
        pos, rot = self._pose_error(wTc, wTc_des)
        return pos + rot

    # ------------------------------------------------------------------ motion
    def joint_velocities_for_twist(self, xi: Array, dt: float) -> Array:
        """Joint velocities realising the camera twist ``xi`` (camera frame) within the velocity and position limits
        (module docstring). DLS in world coordinates, ``J_w^T (J_w J_w^T + lambda^2)^-1 diag(R_c, R_c) xi``, equals the
        camera-frame DLS since ``diag(R_c, R_c)`` is orthogonal."""
        wTc = self._wTc
        Jt = self.kin.world_jacobian_t(self._F, wTc[:3, 3])
        xi_w = (np.asarray(xi, dtype=float).reshape(2, 3) @ wTc[:3, :3].T).ravel()
        qdot = dls_solve(Jt, xi_w)
        ratio = float(np.maximum.reduce(np.abs(qdot) * self._inv_vmax))
        if ratio > 1.0:
            qdot /= ratio
        if float(np.maximum.reduce(np.abs(self._q + qdot * dt - self._q_mid) - self._q_half)) > 0.0:
            bad = np.abs(self._q + qdot * dt - self._q_mid) > self._q_half
            qdot = self._redistribute(Jt, xi_w, qdot, bad, dt)
        return qdot

    def _redistribute(self, Jt: Array, xi_w: Array, qdot: Array, bad: Array, dt: float) -> Array:
        """Stop the joints in ``bad`` exactly at their limits and realise the rest of the twist with the others."""
        fixed = bad.copy()
        for _ in range(N_ARM_JOINTS):
            q_new = self._q + qdot * dt
            qdot[fixed] = (np.clip(q_new[fixed], self.lower[fixed], self.upper[fixed]) - self._q[fixed]) / dt
            free = ~fixed
            if not free.any():
                break
            qdot[free] = dls_solve(Jt[free], xi_w - qdot[fixed] @ Jt[fixed])
            ratio = float((np.abs(qdot) * self._inv_vmax).max())
            if ratio > 1.0:
                qdot /= ratio
            q_new = self._q + qdot * dt
            bad = ((q_new < self.lower) | (q_new > self.upper)) & free
            if not bad.any():
                break
            fixed |= bad
        return qdot

    def apply_twist(self, xi: Array, dt: float) -> None:
        """Move with the camera twist ``xi`` for ``dt`` seconds: ``q <- q + qdot dt`` with the limited DLS joint
        velocities of :meth:`joint_velocities_for_twist`."""
        qdot = self.joint_velocities_for_twist(xi, dt)
        self._set_q(np.minimum(np.maximum(self._q + qdot * dt, self.lower), self.upper))

    def apply_joint_velocities(self, qdot: Array, dt: float) -> None:
        """``qdot`` in ``[-1, 1]^7`` is scaled by the Panda's joint velocity limits (2.175 / 2.61 rad/s); positions
        are clipped to the joint limits."""
        a = np.asarray(qdot, dtype=float)
        if a.shape != (N_ARM_JOINTS,):
            raise ValueError(f"Panda joint velocities must have shape ({N_ARM_JOINTS},), got {a.shape}")
        a = np.minimum(np.maximum(a, -1.0), 1.0)
        self._set_q(np.minimum(np.maximum(self._q + a * self.max_velocity * dt, self.lower), self.upper))

    # ------------------------------------------------------------------ collision and PyBullet sync
    def sync_bodies(self) -> None:
        """Write the current joint positions and the camera housing pose into the PyBullet scene (lazily)."""
        if self._synced:
            return
        kw = {"physicsClientId": self.client}
        for j in range(N_ARM_JOINTS):
            p.resetJointState(self.robot, j, float(self._q[j]), **kw)
        sim_scene.set_body_pose(self.client, self.camera_body, self._wTc @ self._camera_box_offset)
        self._synced = True

    def in_collision(self) -> bool:
        """Arm or camera within :data:`COLLISION_MARGIN` of the table (arm base excepted), the target or an
        obstacle. Exactly :meth:`exact_collision`, asked only when the sphere model says a link is near; the sphere
        model itself is skipped while the motion since its last look cannot have used up its clearance."""
        if self._collision is None:
            if self._budget > 0.0:
                self._collision = False
            else:
                self._budget = self.spheres.clearance(self._F)
                self._collision = self._budget <= 0.0 and self.spheres.near(self._F) and self.exact_collision()
        return self._collision

    def exact_collision(self) -> bool:
        """PyBullet's answer (no broad phase): closest points of the arm and camera hulls within the margin."""
        self.sync_bodies()
        kw = {"physicsClientId": self.client}
        for body in self._obstacle_ids:
            for pt in p.getClosestPoints(self.robot, body, COLLISION_MARGIN, **kw):
                if pt[8] < COLLISION_MARGIN and not (body == self.table and pt[3] == -1):
                    return True
            for pt in p.getClosestPoints(self.camera_body, body, COLLISION_MARGIN, **kw):
                if pt[8] < COLLISION_MARGIN:
                    return True
        return False

    def min_distance(self, max_distance: float = 1.0) -> float:
        """Smallest distance (m) of the arm/camera hulls to the table (arm base excepted), target and obstacles."""
        self.sync_bodies()
        kw = {"physicsClientId": self.client}
        best = float("inf")
        for body in self._obstacle_ids:
            for pt in p.getClosestPoints(self.robot, body, max_distance, **kw):
                if not (body == self.table and pt[3] == -1):
                    best = min(best, pt[8])
            for pt in p.getClosestPoints(self.camera_body, body, max_distance, **kw):
                best = min(best, pt[8])
        return best

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        client, self._client = getattr(self, "_client", None), None
        sim_scene.disconnect(client)

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown: the pybullet module may already be gone
            pass

    def __getstate__(self) -> dict[str, Any]:
        return {"scenario": self.scenario, "q": self._q.copy()}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__init__(state["scenario"])  # type: ignore[misc]
        self.set_state({"q": state["q"]})


__all__ = ["PandaPlant", "PandaKinematics", "SphereModel", "HOME_Q", "CAMERA_OFFSET", "COLLISION_MARGIN"]
