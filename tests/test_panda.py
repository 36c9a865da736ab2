"""The PyBullet Panda eye-in-hand plant (vs_gym.plants.panda) and the PyBullet scene builders
(vs_gym.imaging.sim_scene)."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pybullet as p
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import vs_gym
from vs_gym.geometry import exp_se3, inv_pose, log_se3, make_pose, pose_distance, rpy_to_matrix
from vs_gym.imaging import sim_scene as scene
from vs_gym.plants.panda import COLLISION_MARGIN, N_ARM_JOINTS, PandaPlant
from vs_gym.scenarios import load_scenario

SCENARIOS = {env_id: name for env_id, name in vs_gym.ENV_SCENARIOS.items()}


@pytest.fixture(scope="module")
def plants():
    out = {env_id: PandaPlant(load_scenario(name)) for env_id, name in SCENARIOS.items()}
    yield out
    for pl in out.values():
        pl.close()


@pytest.fixture(scope="module")
def plant(plants):
    return plants["vs_gym/PointsFace-v2"]


def _pybullet_q(pl: PandaPlant, q: np.ndarray) -> None:
    for j in range(N_ARM_JOINTS):
        p.resetJointState(pl.robot, j, float(q[j]), physicsClientId=pl.client)
    pl._synced = False  # the plant's own sync must rewrite its state later


def _random_q(pl: PandaPlant, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(pl.lower, pl.upper)


joint_vectors = st.lists(st.floats(0.0, 1.0), min_size=N_ARM_JOINTS, max_size=N_ARM_JOINTS)


def _q_from_unit(pl: PandaPlant, u: list[float]) -> np.ndarray:
    return pl.lower + np.asarray(u) * (pl.upper - pl.lower)


# ---------------------------------------------------------------------------------------------- kinematics
@settings(max_examples=60, deadline=None)
@given(u=joint_vectors)
def test_fk_matches_pybullet_link_states(plant, u):
    q = _q_from_unit(plant, u)
    _pybullet_q(plant, q)
    F = plant.kin.fk(q)
    for j in range(N_ARM_JOINTS):
        s = p.getLinkState(plant.robot, j, computeForwardKinematics=True, physicsClientId=plant.client)
        np.testing.assert_allclose(F[j + 1], scene.pybullet_to_pose(s[4], s[5]), atol=2e-6)
    s = p.getLinkState(plant.robot, 7, computeForwardKinematics=True, physicsClientId=plant.client)  # flange
    wTf = scene.pybullet_to_pose(s[4], s[5])
    np.testing.assert_allclose(plant.kin.camera_pose(F), wTf @ plant.kin.flange_T_camera, atol=2e-6)


@settings(max_examples=60, deadline=None)
@given(u=joint_vectors)
def test_jacobian_matches_pybullet(plant, u):
    q = _q_from_unit(plant, u)
    _pybullet_q(plant, q)
    F = plant.kin.fk(q)
    wTc = plant.kin.camera_pose(F)
    local = plant.kin.flange_T_camera[:3, 3].tolist()  # camera origin on the flange link (no inertial offset)
    zeros = [0.0] * (N_ARM_JOINTS + 2)
    Jl, Ja = p.calculateJacobian(
        plant.robot, 7, local, [*q.tolist(), 0.0, 0.0], zeros, zeros, physicsClientId=plant.client
    )
    J_pb = np.vstack([np.array(Jl)[:, :N_ARM_JOINTS], np.array(Ja)[:, :N_ARM_JOINTS]])
    np.testing.assert_allclose(plant.kin.world_jacobian(F, wTc[:3, 3]), J_pb, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(u=joint_vectors)
def test_body_jacobian_is_the_derivative_of_the_camera_pose(plant, u):
    q = _q_from_unit(plant, u) * 0.98 + 0.01 * (plant.lower + plant.upper)
    kin = plant.kin
    F = kin.fk(q)
    wTc = kin.camera_pose(F)
    J = kin.body_jacobian(F, wTc)
    h = 1e-6
    for i in range(N_ARM_JOINTS):
        dq = np.zeros(N_ARM_JOINTS)
        dq[i] = h
        plus, minus = kin.camera_pose(kin.fk(q + dq)), kin.camera_pose(kin.fk(q - dq))
        fd = (log_se3(inv_pose(wTc) @ plus) - log_se3(inv_pose(wTc) @ minus)) / (2 * h)
        np.testing.assert_allclose(J[:, i], fd, atol=1e-7)


def test_camera_mount_is_rigid_and_looks_along_the_approach_axis(plant):
    fTc = plant.kin.flange_T_camera
    np.testing.assert_allclose(fTc[:3, 2], [0.0, 0.0, 1.0], atol=1e-12)  # camera z = flange z
    assert 0.05 < np.linalg.norm(fTc[:3, 3]) < 0.15  # a small offset on the hand
    rng = np.random.default_rng(0)
    for _ in range(5):
        F = plant.kin.fk(_random_q(plant, rng))
        wTf = F[7] @ plant.kin.link7_T_flange
        np.testing.assert_allclose(inv_pose(wTf) @ plant.kin.camera_pose(F), fTc, atol=1e-12)


# ---------------------------------------------------------------------------------------------- motion
@settings(max_examples=40, deadline=None)
@given(
    v=st.lists(st.floats(-0.2, 0.2), min_size=3, max_size=3),
    w=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3),
    seed=st.integers(0, 10_000),
)
def test_twist_step_moves_the_camera_as_the_exponential(plants, v, w, seed):
    pl = plants["vs_gym/PointsFace-v2"]
    xi = np.array(v + w)
    rng = np.random.default_rng(seed)
    pl.reset(_sample_start(pl, rng))
    while np.any(np.abs(pl.joint_velocities_for_twist(xi, 1e-3)) >= pl.max_velocity * (1 - 1e-9)):
        xi = 0.5 * xi  # stay below the joint speed limits (saturation scales the twist: tested separately)
    state = pl.get_state()
    errors = []
    for dt in (1e-3, 1e-4):
        pl.set_state(state)
        wTc0, cTo0 = pl.wTc.copy(), pl.cTo.copy()
        pl.apply_twist(xi, dt)
        errors.append(np.linalg.norm(log_se3(inv_pose(wTc0 @ exp_se3(xi * dt)) @ pl.wTc)))
        # the measured cTo is the free camera's update to the same order
        np.testing.assert_allclose(pl.cTo, exp_se3(-xi * dt) @ cTo0, atol=20 * dt**2 + 1e-12)
    # the deviation is second order: ten times smaller dt, (about) a hundred times smaller error
    assert errors[0] < 20 * 1e-3**2 + 1e-12
    assert errors[1] < max(errors[0] / 30.0, 1e-12)
    pl.set_state(state)


def test_joint_velocities_realise_the_twist_exactly_to_first_order(plant):
    rng = np.random.default_rng(3)
    for _ in range(20):
        plant.reset(_sample_start(plant, rng))
        xi = rng.uniform(-1, 1, 6) * [0.2, 0.2, 0.2, 1.0, 1.0, 1.0]
        qdot = plant.joint_velocities_for_twist(xi, 0.05)
        J = plant.kin.body_jacobian(plant._F, plant.wTc)
        if np.all(np.abs(qdot) < plant.max_velocity * (1 - 1e-9)):  # no saturation: J qdot == xi
            np.testing.assert_allclose(J @ qdot, xi, atol=1e-9)
        else:  # saturated: same direction, scaled down
            achieved = J @ qdot
            assert np.dot(achieved, xi) / (np.linalg.norm(achieved) * np.linalg.norm(xi)) > 1 - 1e-6


def test_joint_velocity_and_position_limits_are_respected(plant):
    rng = np.random.default_rng(5)
    plant.reset(plant.scenario.goal_pose)
    dt = 0.05
    for k in range(400):
        q_before = plant.joint_positions()
        if k % 2:
            xi = rng.uniform(-1, 1, 6) * [0.2, 0.2, 0.2, 1.0, 1.0, 1.0] * 5.0  # beyond the speed limits
            plant.apply_twist(xi, dt)
        else:
            plant.apply_joint_velocities(rng.choice([-1.0, 1.0], N_ARM_JOINTS), dt)
        q = plant.joint_positions()
        assert np.all(q >= plant.lower) and np.all(q <= plant.upper)
        assert np.all(np.abs(q - q_before) <= plant.max_velocity * dt * (1 + 1e-9))
    # a joint pushed against its limit stays there and the other joints keep moving
    q = plant.joint_positions()
    q[0] = plant.upper[0] - 1e-4
    plant.set_state({"q": q})
    for _ in range(20):
        plant.apply_joint_velocities(np.ones(N_ARM_JOINTS), dt)
    assert plant.joint_positions()[0] == plant.upper[0]


def test_apply_joint_velocities_scales_by_the_panda_limits(plant):
    plant.reset(plant.scenario.goal_pose)
    q0 = plant.joint_positions()
    a = np.array([0.5, -0.5, 0.25, 0.1, -0.1, 0.2, -0.3])
    plant.apply_joint_velocities(a, 0.01)
    np.testing.assert_allclose(plant.joint_positions(), q0 + a * plant.max_velocity * 0.01, atol=1e-15)
    np.testing.assert_allclose(plant.max_velocity, [2.175] * 4 + [2.61] * 3)
    obs = plant.joint_observation()
    assert obs.shape == (N_ARM_JOINTS,) and np.all(np.abs(obs) <= 1.0)


def test_twist_against_a_joint_limit_is_redistributed(plant):
    plant.reset(plant.scenario.goal_pose)
    xi = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 1.0])  # yaw about the optical axis: mostly joint 7
    for _ in range(200):
        plant.apply_twist(xi, 0.05)
        q = plant.joint_positions()
        assert np.all(q >= plant.lower) and np.all(q <= plant.upper)
    assert np.isclose(plant.joint_positions()[6], plant.upper[6]) or np.isclose(
        plant.joint_positions()[6], plant.lower[6]
    )


# ---------------------------------------------------------------------------------------------- reset / IK
def _sample_start(pl: PandaPlant, rng: np.random.Generator) -> np.ndarray:
    """A start drawn like the env does: the goal camera displaced within the scenario's ranges."""
    sc = pl.scenario
    t = rng.uniform(sc.init_translation[:, 0], sc.init_translation[:, 1])
    rpy = rng.uniform(sc.init_rpy[:, 0], sc.init_rpy[:, 1])
    return inv_pose(make_pose(rpy_to_matrix(rpy), t)) @ sc.goal_pose


@pytest.mark.parametrize("env_id", list(SCENARIOS))
def test_ik_reset_reaches_the_requested_pose(plants, env_id):
    pl = plants[env_id]
    rng = np.random.default_rng(11)
    reached = 0
    for _ in range(60):
        cTo = _sample_start(pl, rng)
        try:
            pl.reset(cTo)
        except ValueError as e:  # only collisions may make a sampled start infeasible
            assert "initial pose not reachable by the arm" in str(e)
            continue
        reached += 1
        d_t, d_r = pose_distance(pl.cTo, cTo)
        assert d_t < 1e-3 and d_r < 1e-3
        assert d_t < 1e-8 and d_r < 1e-8  # Newton converges far below the acceptance threshold
        q = pl.joint_positions()
        assert np.all(q >= pl.lower) and np.all(q <= pl.upper)
        assert not pl.exact_collision()
    assert reached >= 55


@pytest.mark.parametrize("env_id", list(SCENARIOS))
def test_env_reset_with_panda_starts_at_the_plant_pose(env_id):
    env = gym.make(env_id, robot="panda")
    try:
        for seed in range(5):
            _, info = env.reset(seed=seed)
            pl = env.unwrapped.plant
            np.testing.assert_allclose(info["target_pose_cam"], pl.cTo)
            np.testing.assert_allclose(pl.wTc @ pl.cTo, pl.wTo, atol=1e-12)
            assert not pl.in_collision()
    finally:
        env.close()


def test_ik_is_deterministic(plant):
    rng = np.random.default_rng(2)
    starts = [_sample_start(plant, rng) for _ in range(5)]
    first = []
    for cTo in starts:
        plant.reset(cTo)
        first.append(plant.joint_positions())
    plant.apply_twist(np.ones(6) * 0.1, 0.05)  # a different current state must not matter
    for cTo, q in zip(starts, first):
        plant.reset(cTo)
        assert np.array_equal(plant.joint_positions(), q)


def test_unreachable_initial_pose_raises(plant):
    far = make_pose(np.eye(3), [0.0, 0.0, 2.5])  # target 2.5 m in front of the camera: camera far outside the reach
    state = plant.get_state()
    with pytest.raises(ValueError, match="initial pose not reachable by the arm") as exc:
        plant.reset(far)
    assert "camera at" in str(exc.value)
    assert np.array_equal(plant.joint_positions(), state["q"])  # the failed reset left the arm where it was
    env = gym.make("vs_gym/PointsFace-v2", robot="panda")
    try:
        with pytest.raises(ValueError, match="initial pose not reachable by the arm"):
            env.reset(seed=0, options={"initial_pose": far})
    finally:
        env.close()


def test_initial_pose_in_collision_raises(plant):
    # the camera looking at the face from 2 cm: the fingers/hand are inside the box
    cTo = make_pose(np.eye(3), [0.0, 0.0, 0.02])
    with pytest.raises(ValueError, match="initial pose not reachable by the arm.*collision"):
        plant.reset(cTo)


# ---------------------------------------------------------------------------------------------- collision
def _look_at(cam: np.ndarray, target: np.ndarray) -> np.ndarray:
    z = target - cam
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    return make_pose(np.column_stack([x, np.cross(z, x), z]), cam)


#: camera starts (azimuth around the target in degrees, height m, horizontal distance m), looking at the target
LOW_STARTS = {
    "vs_gym/PointsFace-v2": (180.0, 0.16, 0.22),
    "vs_gym/CirclePoint-v2": (180.0, 0.16, 0.21),
    "vs_gym/ThreeSpheres-v2": (210.0, 0.17, 0.53),
}


@pytest.mark.parametrize("env_id", list(SCENARIOS))
def test_moving_down_into_the_table_terminates_with_collision(env_id):
    env = gym.make(env_id, robot="panda")
    try:
        wTo = env.unwrapped.scenario.world_target_pose
        az, h, d = LOW_STARTS[env_id]
        az = np.deg2rad(az)
        cam = wTo[:3, 3] + np.array([d * np.cos(az), d * np.sin(az), 0.0])
        cam[2] = h
        wTc = _look_at(cam, wTo[:3, 3].copy())
        env.reset(seed=0, options={"initial_pose": inv_pose(wTc) @ wTo})
        plant = env.unwrapped.plant
        assert plant.min_distance() > COLLISION_MARGIN
        action = np.r_[wTc[:3, :3].T @ np.array([0.0, 0.0, -1.0]), 0.0, 0.0, 0.0]  # straight down (world)
        steps = 0
        while steps < 100:
            _, reward, terminated, truncated, info = env.step(action)
            steps += 1
            if terminated or truncated:
                break
        assert info["termination_reason"] == "collision"
        assert steps >= 4  # it really travelled down first
        assert plant.min_distance() < COLLISION_MARGIN
        assert reward <= -env.unwrapped.scenario.failure_penalty
    finally:
        env.close()


@pytest.mark.parametrize("env_id", list(SCENARIOS))
def test_sphere_broad_phase_never_misses_a_pybullet_collision(plants, env_id):
    pl = plants[env_id]
    rng = np.random.default_rng(7)
    exact_hits = 0
    for k in range(150):
        if k % 2:
            q = _random_q(pl, rng)
        else:  # around the seed, pushed towards the target and the table
            q = pl.q_seed + rng.normal(scale=0.35, size=N_ARM_JOINTS)
            q = np.clip(q, pl.lower, pl.upper)
        pl.set_state({"q": q})
        exact = pl.exact_collision()
        exact_hits += exact
        if exact:
            assert pl.spheres.near(pl._F)
        if not pl.spheres.near(pl._F):
            assert pl.min_distance() > COLLISION_MARGIN
        assert pl.in_collision() == exact
    assert exact_hits > 5


@settings(max_examples=60, deadline=None)
@given(u=joint_vectors, du=st.lists(st.floats(-0.3, 0.3), min_size=N_ARM_JOINTS, max_size=N_ARM_JOINTS))
def test_sphere_motion_bound_holds(plant, u, du):
    """The collision budget relies on: a joint step dq moves no sphere centre farther than |dq| @ rho."""
    q0 = _q_from_unit(plant, u)
    q1 = q0 + np.asarray(du)
    sm = plant.spheres
    moved = np.linalg.norm(sm.world_centres(plant.kin.fk(q1)) - sm.world_centres(plant.kin.fk(q0)), axis=1)
    assert moved.max() <= np.abs(q1 - q0) @ sm.rho + 1e-12


def test_in_collision_equals_pybullet_along_trajectories(plants):
    pl = plants["vs_gym/CirclePoint-v2"]  # the closest target
    rng = np.random.default_rng(9)
    for _ in range(4):
        pl.reset(_sample_start(pl, rng))
        direction = rng.normal(size=6) * [0.2, 0.2, 0.2, 0.3, 0.3, 0.3]
        direction[2] = 0.2  # towards the target
        for _ in range(40):
            pl.apply_twist(direction, 0.05)
            assert pl.in_collision() == pl.exact_collision()


# ---------------------------------------------------------------------------------------------- state, pickling, seeds
def test_get_set_state_round_trip(plant):
    rng = np.random.default_rng(4)
    plant.reset(_sample_start(plant, rng))
    state = plant.get_state()
    cTo = plant.cTo.copy()
    for _ in range(5):
        plant.apply_twist(rng.uniform(-0.1, 0.1, 6), 0.05)
    assert not np.allclose(plant.cTo, cTo)
    plant.set_state(pickle.loads(pickle.dumps(state)))
    assert np.array_equal(plant.cTo, cTo)
    with pytest.raises(ValueError):
        plant.set_state({"q": [0.0] * 3})


def _rollout(env: gym.Env, seed: int, n: int = 60) -> list:
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    out = [obs["observation"].copy()]
    for _ in range(n):
        obs, r, term, trunc, info = env.step(env.action_space.sample() * 0.3)
        out.append((obs["observation"].copy(), r, term, info["target_pose_cam"].copy()))
        if term or trunc:
            obs, _ = env.reset()
            out.append(obs["observation"].copy())
    return out


def _same(a: list, b: list) -> bool:
    if len(a) != len(b):
        return False
    for x, y in zip(a, b):
        xs, ys = (x if isinstance(x, tuple) else (x,)), (y if isinstance(y, tuple) else (y,))
        for u, v in zip(xs, ys):
            if not np.array_equal(np.asarray(u), np.asarray(v)):
                return False
    return True


@pytest.mark.parametrize("env_id", list(SCENARIOS))
def test_equal_seeds_give_bit_identical_rollouts(env_id):
    e1, e2 = gym.make(env_id, robot="panda"), gym.make(env_id, robot="panda")
    try:
        r1, r2 = _rollout(e1, 123), _rollout(e2, 123)
        assert _same(r1, r2)
        assert _same(_rollout(e1, 5), _rollout(e1, 5))  # also on the same (already used) env
        assert not _same(_rollout(e1, 5), _rollout(e1, 6))
    finally:
        e1.close()
        e2.close()


def test_pickled_env_continues_identically():
    env = gym.make("vs_gym/PointsFace-v2", robot="panda").unwrapped
    try:
        env.reset(seed=3)
        rng = np.random.default_rng(0)
        for _ in range(5):
            env.step(rng.uniform(-0.3, 0.3, 6))
        clone = pickle.loads(pickle.dumps(env))
        try:
            assert np.array_equal(clone.plant.cTo, env.plant.cTo)
            assert clone.plant.client != env.plant.client
            for _ in range(10):
                a = rng.uniform(-0.3, 0.3, 6)
                o1, r1, t1, _, i1 = env.step(a)
                o2, r2, t2, _, i2 = clone.step(a)
                assert np.array_equal(o1["observation"], o2["observation"]) and r1 == r2 and t1 == t2
                if t1:
                    break
        finally:
            clone.close()
    finally:
        env.close()


def test_joint_control_through_the_env():
    env = gym.make("vs_gym/PointsFace-v2", robot="panda", control="joints")
    try:
        obs, _ = env.reset(seed=0)
        assert env.action_space.shape == (N_ARM_JOINTS,)
        q0 = env.unwrapped.plant.joint_positions()
        a = np.zeros(N_ARM_JOINTS, dtype=np.float32)
        a[6] = 1.0
        obs, *_ = env.step(a)
        dq = env.unwrapped.plant.joint_positions() - q0
        np.testing.assert_allclose(dq, [0] * 6 + [2.61 * env.unwrapped.model.dt], atol=1e-6)
        assert obs["observation"].shape == (env.unwrapped.features.dim + N_ARM_JOINTS,)
    finally:
        env.close()


def test_close_releases_the_client():
    pl = PandaPlant("pointsface")
    client = pl.client
    assert p.isConnected(physicsClientId=client)
    pl.close()
    assert not p.isConnected(physicsClientId=client)
    pl.close()  # idempotent
    with pytest.raises(RuntimeError):
        _ = pl.client


# ---------------------------------------------------------------------------------------------- scene builders
@pytest.mark.parametrize("env_id", list(SCENARIOS))
def test_scene_builders_place_the_target_at_wTo(env_id):
    sc = load_scenario(SCENARIOS[env_id])
    client = scene.connect()
    try:
        other = scene.connect()
        table = scene.build_table(client, sc)
        bodies = scene.build_target_bodies(client, sc)
        # every body went into this client, none into another one
        assert p.getNumBodies(physicsClientId=client) == 1 + len(bodies)
        assert p.getNumBodies(physicsClientId=other) == 0
        scene.disconnect(other)
        wTo = sc.world_target_pose
        eye = (wTo @ inv_pose(sc.goal_pose))[:3, 3]  # the goal camera
        # the table top is at table_height: a vertical ray far from the target hits it there
        hit = scene.ray_test(client, [[-0.2, 0.4, 1.0]], [[-0.2, 0.4, -1.0]])[0]
        assert hit[0] == table and abs(hit[2][2] - sc.table_height) < 1e-6
        tgt = sc.target
        if tgt.kind == "points":
            assert {f"point{i}" for i in range(len(tgt.points))} <= set(bodies)
            pts_w = (wTo[:3, :3] @ tgt.points.T).T + wTo[:3, 3]
        elif tgt.kind == "circle":
            assert {"circle", "marker", "body"} <= set(bodies)
            pts_w = [wTo[:3, :3] @ tgt.marker + wTo[:3, 3], wTo[:3, :3] @ tgt.center + wTo[:3, 3]]
        else:
            assert {f"sphere{i}" for i in range(len(tgt.centers))} <= set(bodies)
            pts_w = []
            for c, r in zip(tgt.centers, tgt.radii):  # the point of each ball nearest to the goal camera
                cw = wTo[:3, :3] @ c + wTo[:3, 3]
                pts_w.append(cw + r * (eye - cw) / np.linalg.norm(eye - cw))
        collidable = set(scene.collision_body_ids(bodies, tgt))
        for pw in pts_w:  # rays from the goal camera stop at the modelled surface (markers are visual only)
            end = eye + 1.5 * (np.asarray(pw) - eye)
            body, frac, pos = scene.ray_test(client, [eye], [end])[0]
            assert body in collidable
            np.testing.assert_allclose(pos, pw, atol=1e-4)
    finally:
        scene.disconnect(client)
    scene.disconnect(client)  # idempotent


def test_quaternion_helpers_round_trip():
    rng = np.random.default_rng(0)
    for _ in range(50):
        R = rpy_to_matrix(rng.uniform(-np.pi, np.pi, 3))
        q = scene.matrix_to_quaternion(R)
        np.testing.assert_allclose(scene.quaternion_to_matrix(q), R, atol=1e-12)
        np.testing.assert_allclose(np.array(p.getMatrixFromQuaternion(q)).reshape(3, 3), R, atol=1e-12)


def test_sync_bodies_puts_pybullet_where_numpy_says(plant):
    rng = np.random.default_rng(8)
    plant.reset(_sample_start(plant, rng))
    plant.apply_twist(np.array([0.05, 0.0, 0.02, 0.1, 0.0, 0.3]), 0.05)
    plant.sync_bodies()
    s = p.getLinkState(plant.robot, 7, computeForwardKinematics=True, physicsClientId=plant.client)
    wTf = scene.pybullet_to_pose(s[4], s[5])
    np.testing.assert_allclose(wTf @ plant.kin.flange_T_camera, plant.wTc, atol=2e-6)
    pos, orn = p.getBasePositionAndOrientation(plant.camera_body, physicsClientId=plant.client)
    np.testing.assert_allclose(scene.pybullet_to_pose(pos, orn)[:3, :3], plant.wTc[:3, :3], atol=1e-6)
