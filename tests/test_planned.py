"""Seed 001 straight-line planning (SPEC II.6-II.14): polynomials, certificate, VVS, closed loop through the env."""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import baselines
import vs_gym  # noqa: F401  (registers the env ids)
from baselines import planning as P
from baselines.planned import PlannedIBVSPolicy
from baselines.vvs import circle_pose_candidates, circle_poses_from_image, estimate_pose, virtual_visual_servoing
from vs_gym.features import make_feature_set
from vs_gym.features.ellipse import circle_conic
from vs_gym.geometry import inv_pose, make_pose, pose_distance, rot_exp, rpy_to_matrix
from vs_gym.targets import CircleTarget, SpheresTarget, Target

# ----------------------------------------------------------------------------- SPEC II.14 numbers
RHO = np.array([np.pi / 12, np.pi / 4, -np.pi / 6])
T0_MM = make_pose(rot_exp(RHO), [-35.0, 10.0, 10.0])  # F° in F* (Section-2 convention, AMB-001-11)
CIRCLE_MM = CircleTarget(center=[0, 0, 0], normal=[0, 0, 1], radius=5.0, marker=[0, -5.0, 0])
GOAL_MM = make_pose(np.eye(3), [0, 0, 20.0])  # target frame at the circle centre, F* 20 mm above
START_MM = inv_pose(T0_MM) @ GOAL_MM
XI = (403 / 456, 301 / 448)
PAPER_BOUNDS = np.array([-XI[0], XI[0], -XI[1], XI[1]])

BALLS_MM = np.array([[25.0183, -0.0005, 344.8407], [-48.6174, -2.4141, 412.1984], [128.5265, -39.0117, 414.3849]])
_R = np.array([[0.9399, 0.3415, -0.0000], [-0.3415, 0.9399, 0.0001], [0.0001, -0.0001, 1.0000]])
_u, _, _vt = np.linalg.svd(_R)
R_EXP = _u @ _vt  # re-orthonormalised (SPEC II.14)
T_EXP_MM = np.array([-44.2772, -0.0353, -0.0020])  # p° = R p* + t (AMB-001-13)
F_EXP, U_EXP, V_EXP = 851.76868, 329.0, 246.0


def seg_deviation(pos: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    d = b - a
    return float(np.max(np.linalg.norm(np.cross(pos - a, d), axis=1)) / np.linalg.norm(d))


# ----------------------------------------------------------------------------- random paths for property tests
def _random_circle_path(seed: int) -> tuple[P.StraightLinePath, list[P.Body]]:
    rng = np.random.default_rng(seed)
    goal = make_pose(rot_exp(rng.normal(scale=0.2, size=3)), [*rng.normal(scale=0.03, size=2), 0.25])
    start = make_pose(rot_exp(rng.normal(scale=0.4, size=3)), rng.normal(scale=0.06, size=3)) @ goal
    reading = "I" if seed % 2 else "II"
    tgt = CircleTarget(center=[0, 0, 0], normal=[0, 0, 1], radius=0.05, marker=[0.05, 0, 0])
    path = P.make_path(start, goal, reading, rng.normal(scale=0.1, size=4))
    return path, P.bodies_in_reference(tgt, path.ref_T_o)


def _eval(p: np.ndarray, w: np.ndarray) -> np.ndarray:
    return np.polyval(p, w)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_rotation_polynomials_match_homogeneous_matrix(seed: int) -> None:
    path, _ = _random_circle_path(seed)
    r, s = P.rotation_polynomials(path.U)
    w = np.linspace(0, 1, 7)
    q = path.quaternion(w)
    Rh = np.stack([np.stack([_eval(r[i, j], w) for j in range(3)], -1) for i in range(3)], -2)
    assert np.allclose(Rh, P.rotation_hom(q), atol=1e-12)
    assert np.allclose(_eval(s, w), np.sum(q * q, axis=1), atol=1e-12)
    T = path.ref_T_c(w)  # |q|^2 R(q/|q|): normalised rotations are orthonormal
    assert np.allclose(np.einsum("wji,wjk->wik", T[:, :3, :3], T[:, :3, :3]), np.eye(3), atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3))
def test_quaternion_round_trip(rv: list[float]) -> None:
    R = rot_exp(rv)
    q = P.quat_from_matrix(R)
    assert q[3] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-12
    assert np.allclose(P.rotation_hom(q), R, atol=1e-10)


@pytest.mark.parametrize("reading", P.READINGS)
def test_path_end_points_and_straight_line(reading: str) -> None:
    """(10): {R(0), t(0)} = {I, 0}, {R(1), t(1)} = {R, t}; the camera moves on the segment; sigma maps the ends."""
    rng = np.random.default_rng(3)
    path = P.make_path(START_MM, GOAL_MM, reading, rng.normal(scale=0.2, size=4))
    assert np.allclose(path.ref_T_c(0.0), np.eye(4), atol=1e-12)
    assert np.allclose(path.ref_T_c(1.0), path.ref_T_end, atol=1e-12)
    assert np.allclose(path.cTo_sigma(0.0), START_MM, atol=1e-10)
    assert np.allclose(path.cTo_sigma(1.0), GOAL_MM, atol=1e-10)
    pos = P.camera_positions(path, GOAL_MM, np.linspace(0, 1, 51))
    assert seg_deviation(pos, T0_MM[:3, 3], np.zeros(3)) < 1e-9
    assert np.allclose(pos[0], T0_MM[:3, 3]) and np.allclose(pos[-1], 0.0, atol=1e-10)


@settings(max_examples=25, deadline=None)
@given(st.integers(0, 10_000))
def test_conic_polynomials_match_direct_evaluation(seed: int) -> None:
    """(15)-(20) with FIX-001-1: k_i(w) = s^4 delta^2 K_i(w) exactly; g1 = s (z0 - r)."""
    path, (body,) = _random_circle_path(seed)
    w = np.linspace(0, 1, 23)
    cp = P.conic_polynomials(path, body, length_scale=1.0)
    K, c, de = P.conics_along(path, body, w)
    T = path.ref_T_c(w)
    for i in range(len(w)):  # the batch conic against the feature module's circle_conic
        Ri = T[i, :3, :3].T
        K_ref, _ = circle_conic(Ri @ (body.center - T[i, :3, 3]), Ri @ body.normal, body.radius)
        assert np.allclose(K[i], K_ref, rtol=1e-10, atol=1e-12)
    s = _eval(cp["s"], w)
    for i in range(6):
        ref = s**4 * de**2 * K[:, i]
        assert np.allclose(_eval(cp["k"][i], w), ref, rtol=1e-9, atol=1e-12 * np.max(np.abs(ref)))
    assert np.allclose(_eval(cp["g1"], w), s * (c[:, 2] - body.radius), atol=1e-12)


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000))
def test_fov_polynomials_give_the_ellipse_extremes(seed: int) -> None:
    """X_max/min = (-m_x +- sqrt(g2)) / g8 from the polynomials equals the extremes of sampled contour points, and
    the signs of Q4..Q7 (and of the degree-72 P2 form) are the signs of the border conditions."""
    path, (body,) = _random_circle_path(seed)
    bounds = np.array([-0.4, 0.35, -0.3, 0.45])
    w = np.linspace(0, 1, 9)
    cp = P.conic_polynomials(path, body, length_scale=0.25)
    k = [_eval(p, w) for p in cp["k"]]
    g8 = k[0] * k[1] - k[2] ** 2
    mx, my = k[1] * k[3] - k[2] * k[4], k[0] * k[4] - k[2] * k[3]
    GQ = P.fov_polynomials(cp["k"], cp["g1"], bounds, "Q")
    GP = P.fov_polynomials(cp["k"], cp["g1"], bounds, "P2")
    g2, g3 = _eval(GQ[2], w), _eval(GQ[3], w)
    T = path.ref_T_c(w)
    depth = np.einsum("wji,wj->wi", T[:, :3, :3], body.center - T[:, :3, 3])[:, 2]
    assume(np.all(depth > body.radius) and np.all(g2 > 0) and np.all(g3 > 0))
    for j in range(1, 8):  # the root-based minimum (25) against a dense grid
        v, _ = P.poly_min_01(GQ[j])
        dense = _eval(GQ[j], np.linspace(0, 1, 4001)).min()
        scale = np.abs(GQ[j]).max()
        assert dense - 1e-6 * scale <= v <= dense + 1e-12 * scale  # never above the grid, only by grid error below
    ext = np.stack([(-mx - np.sqrt(g2)) / g8, (-mx + np.sqrt(g2)) / g8, (-my - np.sqrt(g3)) / g8,
                    (-my + np.sqrt(g3)) / g8], axis=1)
    th = np.linspace(0, 2 * np.pi, 4000, endpoint=False)
    e1 = np.cross(body.normal, [1.0, 0, 0]) if abs(body.normal[0]) < 0.9 else np.cross(body.normal, [0, 1.0, 0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(body.normal, e1)
    pts = body.center + body.radius * (np.outer(np.cos(th), e1) + np.outer(np.sin(th), e2))
    for i in range(len(w)):
        pc = (pts - T[i, :3, 3]) @ T[i, :3, :3]
        x, y = pc[:, 0] / pc[:, 2], pc[:, 1] / pc[:, 2]
        assert np.allclose(ext[i], [x.min(), x.max(), y.min(), y.max()], atol=2e-6)
    inside = np.stack([ext[:, 0] > bounds[0], ext[:, 1] < bounds[1], ext[:, 2] > bounds[2], ext[:, 3] < bounds[3]], 1)
    for j, col in zip((4, 5, 6, 7), inside.T):
        q = _eval(GQ[j], w)
        # Q(xi) > 0 iff the border line misses the ellipse; with the centre inside that is the border condition
        centre_in = (-mx / g8 > bounds[0]) & (-mx / g8 < bounds[1]) & (-my / g8 > bounds[2]) & (-my / g8 < bounds[3])
        assert np.all((q > 0)[centre_in] == col[centre_in])
        assert np.all(np.sign(_eval(GP[j], w)) == np.sign(q * g8))


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=12))
def test_poly_min_01_matches_dense_grid(coeffs: list[float]) -> None:
    p = np.array(coeffs)
    v, w = P.poly_min_01(p)
    grid = np.polyval(p, np.linspace(0, 1, 20001))
    assert 0 <= w <= 1 and abs(v - np.polyval(p, w)) < 1e-9
    assert v <= grid.min() + 1e-9 and v >= grid.min() - 1e-6


# ----------------------------------------------------------------------------- the paper's circle scenario (mm)
def test_circle_scenario_certificate_reproduces_spec_numbers() -> None:
    """SPEC II.11: reading II, b = 0: g* = -2248 (Q form, g5 < 0), margin -0.147; reading I: g* = 13.5, +0.168."""
    wc = np.linspace(0, 1, 401)
    path = P.make_path(START_MM, GOAL_MM, "II")
    bodies = P.bodies_in_reference(CIRCLE_MM, path.ref_T_o)
    gs, table = P.g_star(P.path_polynomials(path, bodies, PAPER_BOUNDS, "Q", length_scale=1.0))
    assert gs == pytest.approx(-2247.67, abs=0.5) and table[0, 4] < 0  # g5: the right border
    assert P.g_star(P.path_polynomials(path, bodies, PAPER_BOUNDS, "P2", length_scale=1.0))[0] < 0
    assert P.min_margin(path, bodies, PAPER_BOUNDS, wc) == pytest.approx(-0.1472, abs=1e-3)
    opt = path.with_b([0.074, 0.390, -0.267, -0.255])  # SPEC's margin-maximising optimum: g* = +12.7
    assert P.g_star(P.path_polynomials(opt, bodies, PAPER_BOUNDS, "Q", 1.0))[0] == pytest.approx(12.69, abs=0.05)
    p1 = P.make_path(START_MM, GOAL_MM, "I")
    b1 = P.bodies_in_reference(CIRCLE_MM, p1.ref_T_o)
    assert P.g_star(P.path_polynomials(p1, b1, PAPER_BOUNDS, "Q", 1.0))[0] == pytest.approx(13.53, abs=0.05)
    assert P.min_margin(p1, b1, PAPER_BOUNDS, wc) == pytest.approx(0.1684, abs=1e-3)


def _contour_margin(plan: P.Plan, target: Target, bounds: np.ndarray, n_w: int = 201) -> float:
    """Independent FOV check: 360 sampled circle points at n_w path points, signed distance to the borders."""
    body = plan.bodies[0]
    th = np.linspace(0, 2 * np.pi, 360, endpoint=False)
    e1 = np.array([1.0, 0, 0]) - body.normal[0] * body.normal
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(body.normal, e1)
    pts = body.center + body.radius * (np.outer(np.cos(th), e1) + np.outer(np.sin(th), e2))
    worst = np.inf
    for T in plan.path.ref_T_c(np.linspace(0, 1, n_w)):
        pc = (pts - T[:3, 3]) @ T[:3, :3]
        x, y = pc[:, 0] / pc[:, 2], pc[:, 1] / pc[:, 2]
        worst = min(worst, np.min([x - bounds[0], bounds[1] - x, y - bounds[2], bounds[3] - y]), pc[:, 2].min())
    return float(worst)


def test_circle_scenario_planning_certifies_optimised_b() -> None:
    t0 = time.perf_counter()
    plan = P.plan_path(START_MM, GOAL_MM, CIRCLE_MM, PAPER_BOUNDS, reading="II")
    assert time.perf_counter() - t0 < 2.0
    assert plan.optimised and plan.g_star_b0 < 0 < plan.g_star and plan.certified
    assert plan.margin > 0.15 and plan.margin_b0 < -0.14
    assert _contour_margin(plan, CIRCLE_MM, PAPER_BOUNDS) > 0.1
    plan0 = P.plan_path(START_MM, GOAL_MM, CIRCLE_MM, PAPER_BOUNDS, reading="II", optimise=False)
    assert not plan0.certified and _contour_margin(plan0, CIRCLE_MM, PAPER_BOUNDS) < 0
    planI = P.plan_path(START_MM, GOAL_MM, CIRCLE_MM, PAPER_BOUNDS, reading="I")
    assert not planI.optimised and planI.certified and np.all(planI.b == 0)


def test_certificate_is_scale_free() -> None:
    """The env's scenario is the paper's scaled to metres: same margins, same signs of g*."""
    S = np.diag([0.01, 0.01, 0.01, 1.0])
    start, goal = S @ START_MM @ np.linalg.inv(S), S @ GOAL_MM @ np.linalg.inv(S)
    tgt = CircleTarget(center=[0, 0, 0], normal=[0, 0, 1], radius=0.05, marker=[0, -0.05, 0])
    for b in (np.zeros(4), np.array([0.074, 0.390, -0.267, -0.255])):
        pm, pM = P.make_path(START_MM, GOAL_MM, "II", b), P.make_path(start, goal, "II", b)
        bm, bM = P.bodies_in_reference(CIRCLE_MM, pm.ref_T_o), P.bodies_in_reference(tgt, pM.ref_T_o)
        w = np.linspace(0, 1, 101)
        assert np.allclose(P.margins_along(pm, bm, PAPER_BOUNDS, w), P.margins_along(pM, bM, PAPER_BOUNDS, w))
        gm = P.g_star(P.path_polynomials(pm, bm, PAPER_BOUNDS))[0]
        gM = P.g_star(P.path_polynomials(pM, bM, PAPER_BOUNDS, length_scale=0.01))[0]
        assert np.sign(gm) == np.sign(gM) == np.sign(P.g_star(P.path_polynomials(pm, bm, PAPER_BOUNDS, "Q", 1.0))[0])


# ----------------------------------------------------------------------------- three balls (SPEC II.14, II.10 [MINE])
@pytest.mark.parametrize("reading", P.READINGS)
def test_three_balls_certificate(reading: str) -> None:
    tgt = SpheresTarget(centers=BALLS_MM, radii=[20.0] * 3)
    bounds = np.array([-U_EXP / F_EXP, U_EXP / F_EXP, -V_EXP / F_EXP, V_EXP / F_EXP])
    path = P.make_path(make_pose(R_EXP, T_EXP_MM), np.eye(4), reading)
    bodies = P.bodies_in_reference(tgt, path.ref_T_o)
    gs, table = P.g_star(P.path_polynomials(path, bodies, bounds, "Q", 1.0))
    assert np.allclose(table.min(axis=1), [322.381, 389.227, 391.404], atol=0.01)
    assert P.min_margin(path, bodies, bounds, np.linspace(0, 1, 401)) == pytest.approx(0.0248, abs=2e-4)
    # sphere polynomials vs direct evaluation: k_i = s^2 K_i
    w = np.linspace(0, 1, 11)
    for bd in bodies:
        cp = P.conic_polynomials(path, bd, 1.0)
        K, _, _ = P.conics_along(path, bd, w)
        s = _eval(cp["s"], w)
        for i in range(6):
            assert np.allclose(_eval(cp["k"][i], w), s**2 * K[:, i], rtol=1e-10, atol=1e-9 * np.abs(K).max())


# ----------------------------------------------------------------------------- VVS (SPEC II.6)
def test_vvs_recovers_the_paper_pose_fast() -> None:
    fs = make_feature_set(CIRCLE_MM)
    t0 = time.perf_counter()
    res = virtual_visual_servoing(fs, fs.project(START_MM), GOAL_MM)
    assert time.perf_counter() - t0 < 0.05
    assert res.converged and res.iterations < 30
    dt, dr = pose_distance(res.cTo, START_MM)
    assert dt < 1e-9 * 20 and dr < 1e-9


@settings(max_examples=20, deadline=None)
@given(st.integers(0, 10_000))
def test_circle_pose_candidates_contain_the_true_pose(seed: int) -> None:
    """Both analytic solutions reproduce the features; one of them is the true pose (SPEC II.6 caveat)."""
    rng = np.random.default_rng(seed)
    env_tgt = CircleTarget(center=[0, 0, 0], normal=[0, 0, 1], radius=0.05, marker=[0, -0.05, 0])
    fs = make_feature_set(env_tgt)
    goal = make_pose(np.eye(3), [0, 0, 0.2])
    T = inv_pose(make_pose(rot_exp(rng.uniform(-0.5, 0.5, 3)), rng.uniform(-0.06, 0.06, 3))) @ goal
    s = fs.project(T)
    cands = circle_poses_from_image(s, env_tgt)
    assert len(cands) == 2
    assert min(pose_distance(C, T)[0] for C in cands) < 1e-9
    for C in cands:
        assert np.allclose(fs.project(C), s, atol=1e-9)
    model = type("M", (), {"target": env_tgt, "goal_pose": goal})()
    polished = circle_pose_candidates(s.astype(np.float32), model)
    assert any(pose_distance(C, T)[0] < 1e-6 for C, ok in polished if ok)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000))
def test_estimate_pose_spheres(seed: int) -> None:
    env = gym.make("vs_gym/ThreeSpheres-v2", robot="free")
    obs, info = env.reset(seed=seed)
    T, ok = estimate_pose(obs["achieved_goal"], env.unwrapped.model)
    assert T.shape == (4, 4) and ok
    dt, dr = pose_distance(T, info["target_pose_cam"])
    assert dt < 1e-5 and dr < 1e-4


# ----------------------------------------------------------------------------- closed loop through the env
#: the paper's gains (SPEC II.12): the closed-loop properties below are seed 001's claims at these gains; the
#: benchmark's tuned defaults (baselines/configs/planned-ibvs.yaml) trade some path fidelity for speed
PAPER_GAINS = {"lambda1": 0.3, "lambda2": None}


def run_episode(env_id: str, initial_pose: np.ndarray | None = None, seed: int | None = None, **kw):
    env = gym.make(env_id, robot="free")
    model = env.unwrapped.model
    pol = baselines.make("planned-ibvs", env, **{**PAPER_GAINS, **kw})
    obs, info = env.reset(seed=seed, options=None if initial_pose is None else {"initial_pose": initial_pose})
    pol.reset()
    true_start = info["target_pose_cam"]
    poses = [true_start]
    margins, times = [info["min_fov_margin_px"]], []
    t0 = time.perf_counter()
    action, _ = pol.predict(obs)
    t_plan = time.perf_counter() - t0
    for _ in range(model.max_episode_steps):
        obs, _, term, trunc, info = env.step(action)
        poses.append(info["target_pose_cam"])
        margins.append(info["min_fov_margin_px"])
        if term or trunc:
            break
        t0 = time.perf_counter()
        action, _ = pol.predict(obs)
        times.append(time.perf_counter() - t0)
    pos = np.array([(model.goal_pose @ inv_pose(T))[:3, 3] for T in poses])  # camera positions in F*
    return dict(pol=pol, info=info, pos=pos, poses=poses, margins=np.array(margins), t_plan=t_plan,
                t_step=np.median(times), dev=seg_deviation(pos, pos[0], np.zeros(3)) / np.linalg.norm(pos[0]),
                start=true_start)


def paper_circle_initial_pose(model) -> np.ndarray:
    return inv_pose(make_pose(rot_exp(RHO), [-0.35, 0.1, 0.1])) @ model.goal_pose


def test_planned_ibvs_paper_circle_through_env() -> None:
    env = gym.make("vs_gym/CirclePoint-v2", robot="free")
    r = run_episode("vs_gym/CirclePoint-v2", paper_circle_initial_pose(env.unwrapped.model))
    pol, info = r["pol"], r["info"]
    assert isinstance(pol, PlannedIBVSPolicy) and pol.vvs_converged
    assert pose_distance(pol.estimated_initial_pose, r["start"])[0] < 1e-5
    assert pol.plan.g_star_b0 < 0 < pol.g_star and pol.plan.certified and np.any(pol.b != 0)  # reading II
    assert info["termination_reason"] == "success"
    assert np.all(r["margins"] > 0)  # FOV never violated
    assert r["dev"] < 0.01  # within 1% of the segment length from the straight line
    assert r["t_plan"] < 2.0 and r["t_step"] < 1e-3
    # the plan is (re)made after the probe step that resolves the circle-pose ambiguity
    k = pol.disambiguate_steps
    path = pol.planned_camera_path
    assert np.allclose(path[0], r["pos"][k], atol=1e-5) and np.allclose(path[-1], 0.0, atol=1e-9)
    assert np.linalg.norm(r["pos"][k] - r["pos"][0]) < 1e-3
    assert np.allclose(pol.planned_features(0.0), env.unwrapped.features.project(r["poses"][k]), atol=1e-5)
    assert np.allclose(pol.planned_features(1.0), env.unwrapped.model.desired_features, atol=1e-9)


def test_literal_b0_plan_leaves_the_image_in_env_scenario() -> None:
    """Fig. 3(d): tracking the b = 0 plan (reading II) loses the FOV."""
    env = gym.make("vs_gym/CirclePoint-v2", robot="free")
    r = run_episode("vs_gym/CirclePoint-v2", paper_circle_initial_pose(env.unwrapped.model), optimise=False)
    assert r["info"]["termination_reason"] == "fov"


def test_planned_ibvs_three_balls_through_env() -> None:
    env = gym.make("vs_gym/ThreeSpheres-v2", robot="free")
    start = make_pose(R_EXP, T_EXP_MM / 1000.0) @ env.unwrapped.model.goal_pose  # p° = R p* + t
    r = run_episode("vs_gym/ThreeSpheres-v2", start)
    assert r["pol"].plan.certified and r["pol"].g_star > 0
    assert r["info"]["termination_reason"] == "success"
    assert np.all(r["margins"] > 0) and r["dev"] < 0.01 and r["t_step"] < 1e-3


@pytest.mark.parametrize("env_id", ["vs_gym/CirclePoint-v2", "vs_gym/ThreeSpheres-v2"])
def test_planned_ibvs_random_starts(env_id: str) -> None:
    for seed in range(4):
        r = run_episode(env_id, seed=seed)
        assert r["info"]["termination_reason"] == "success", seed
        assert r["dev"] < 0.01, (seed, r["dev"])


def test_twin_pose_is_resolved() -> None:
    """A start where VVS from the goal finds the wrong pose of the ambiguity: the probe step corrects it."""
    env = gym.make("vs_gym/CirclePoint-v2", robot="free")
    model, fs = env.unwrapped.model, env.unwrapped.features
    rng = np.random.default_rng(0)
    for _ in range(200):
        rpy = rng.uniform([-0.25, -0.25, -0.8], [0.25, 0.25, 0.8])
        start = inv_pose(make_pose(rpy_to_matrix(rpy), rng.uniform([-0.06, -0.06, -0.05], [0.06, 0.06, 0.12])))
        start = start @ model.goal_pose
        cam = env.unwrapped.camera
        if cam.fov_margin_px(cam.to_pixels(fs.keypoints(fs.project(start)))).min() < 20:
            continue
        T, ok = estimate_pose(fs.project(start).astype(np.float32), model)
        if ok and pose_distance(T, start)[0] > 1e-4:
            break
    else:
        pytest.fail("no ambiguous start found")
    r = run_episode("vs_gym/CirclePoint-v2", start)
    pol = r["pol"]
    assert pol.replanned
    assert pose_distance(pol.estimated_initial_pose, r["start"])[0] < 1e-5
    assert r["info"]["termination_reason"] == "success" and r["dev"] < 0.01


def test_rejects_points_target() -> None:
    with pytest.raises(ValueError):
        baselines.make("planned-ibvs", gym.make("vs_gym/PointsFace-v2", robot="free"))
