"""Each termination reason is produced by a constructed motion, exactly when it happens and not before.

The expected step is computed independently of the environment: the free-camera motion is integrated here with
``scipy.linalg.expm`` and the conditions are evaluated from first principles.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
from scipy.linalg import expm

from vs_gym.geometry import exp_se3, skew


def _hat(xi: np.ndarray) -> np.ndarray:
    H = np.zeros((4, 4))
    H[:3, :3] = skew(xi[3:])
    H[:3, 3] = xi[:3]
    return H


def _run(env, action: np.ndarray, n: int) -> tuple[int, str | None, list[np.ndarray]]:
    poses = []
    for k in range(1, n + 1):
        _, _, term, trunc, info = env.step(action)
        poses.append(info["target_pose_cam"])
        if term or trunc:
            return k, info["termination_reason"], poses
    return n, None, poses


def _expected_step(cTo0: np.ndarray, xi: np.ndarray, dt: float, predicate, n: int) -> int:
    step = expm(-_hat(xi) * dt)
    cTo = cTo0.copy()
    for k in range(1, n + 1):
        cTo = step @ cTo
        if predicate(cTo):
            return k
    raise AssertionError("the constructed motion never triggers the condition")


def test_sideways_translation_gives_fov_at_first_step_outside() -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot="free")
    u = env.unwrapped
    goal = u.model.goal_pose
    env.reset(seed=0, options={"initial_pose": goal})
    cam, pts = u.model.camera, u.model.target.points
    a = np.array([1.0, 0, 0, 0, 0, 0], dtype=np.float32)
    xi = u.action_to_twist(a)

    def outside(cTo: np.ndarray) -> bool:
        pc = pts @ cTo[:3, :3].T + cTo[:3, 3]
        uv = pc[:, :2] / pc[:, 2:3] * [cam.fx, cam.fy] + [cam.cx, cam.cy]
        return bool(np.any((uv[:, 0] < -0.5) | (uv[:, 0] > cam.width - 0.5)))

    k_expected = _expected_step(goal, xi, u.model.dt, outside, 200)
    k, reason, _ = _run(env, a, 200)
    assert reason == "fov" and k == k_expected


def test_orbit_until_edge_on_gives_self_occlusion() -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot="free")
    u = env.unwrapped
    goal = exp_se3(np.array([0, 0, 0, 0, 0, 0.1])) @ u.model.goal_pose  # 7 px away from the goal image
    env.reset(seed=0, options={"initial_pose": goal})
    d = goal[2, 3]
    w = 0.8 * u.model.max_angular_speed
    # orbit about the target centre: v = -w x p keeps the centre fixed in the image
    xi = np.array([-w * d, 0.0, 0.0, 0.0, w, 0.0])
    a = u.twist_to_action(xi).astype(np.float32)
    xi = u.action_to_twist(a)

    def edge_on(cTo: np.ndarray) -> bool:
        return bool(cTo[:3, 3] @ cTo[:3, 2] <= 0.0)

    k_expected = _expected_step(goal, xi, u.model.dt, edge_on, 200)
    k, reason, poses = _run(env, a, 200)
    assert reason == "self_occlusion" and k == k_expected
    assert abs(np.degrees(np.arccos(np.clip(poses[-1][2, 2], -1, 1))) - 90.0) < np.degrees(w * u.model.dt) + 1e-9


def test_orbit_about_a_ball_until_another_hides_it_gives_occlusion() -> None:
    env = gym.make("vs_gym/ThreeSpheres-v2", robot="free")
    u = env.unwrapped
    start = exp_se3(np.array([0, 0, 0, 0, 0, 0.05])) @ u.model.goal_pose
    env.reset(seed=0, options={"initial_pose": start})
    centers, radii = u.model.target.centers, u.model.target.radii
    # orbit about ball 2 (kept fixed in the image): the nearer ball 1 sweeps in front of it
    p2 = start[:3, :3] @ centers[1] + start[:3, 3]
    w = np.array([0.0, 0.5, 0.0])
    a = u.twist_to_action(np.concatenate([-np.cross(w, p2), w])).astype(np.float32)
    xi = u.action_to_twist(a)

    def overlap(cTo: np.ndarray) -> bool:
        cc = centers @ cTo[:3, :3].T + cTo[:3, 3]
        dist = np.linalg.norm(cc, axis=1)
        for i in range(3):
            for j in range(i + 1, 3):
                ang = np.arccos(cc[i] @ cc[j] / dist[i] / dist[j])
                if ang < np.arcsin(radii[i] / dist[i]) + np.arcsin(radii[j] / dist[j]):
                    return True
        return False

    k_expected = _expected_step(start, xi, u.model.dt, overlap, 200)
    k, reason, _ = _run(env, a, 200)
    assert reason == "occlusion" and k == k_expected
