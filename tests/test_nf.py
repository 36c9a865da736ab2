"""Seed paper 000: NF mathematics, chart, twist mapping, comparison potentials, pose from the image, closed loop."""

from __future__ import annotations

import math
from collections import Counter

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import baselines
import vs_gym  # noqa: F401  (registers the ids)
from baselines import nf_math as nm
from baselines.pose import pose_from_normalized_points
from vs_gym.camera import Camera
from vs_gym.geometry import rot_log
from vs_gym.visibility import admissible_cone

# PointsFace numbers (vs_gym/scenarios/pointsface.yaml)
CAM = Camera(663.6, 663.6, 319.5, 239.5, 640, 480)
POINTS = np.array([[-0.04, -0.04, 0.0], [0.04, -0.04, 0.0], [0.04, 0.04, 0.0], [-0.04, 0.04, 0.0]])
RHO = float(np.max(np.linalg.norm(POINTS, axis=1)))
ALPHA, BETA, D = admissible_cone(CAM, RHO, 0.5)
GOAL = np.array([[1.0, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0.35], [0, 0, 0, 1]])
QSTAR = nm.chart_h_inv(GOAL, D)
NF = nm.NavigationFunction(QSTAR, ALPHA, BETA)
YSTAR = nm.project(GOAL, POINTS)[0]

unit = st.floats(-0.97, 0.97)
SETTINGS = settings(max_examples=150, deadline=None)


@st.composite
def box_q(draw: st.DrawFn, shrink: float = 1.0) -> np.ndarray:
    """A point of the Table-1 box, with q1 in (0.01, 1) m."""
    q1 = draw(st.floats(0.01, 1.0))
    u = np.array([draw(unit) for _ in range(4)]) * shrink
    q6 = draw(st.floats(-math.pi, math.pi))
    return np.array([q1, u[0] * ALPHA, u[1] * BETA, u[2] * math.pi / 2, u[3] * math.pi / 2, q6])


def fd_grad(f, x: np.ndarray, eps: float = 1e-6) -> np.ndarray:
    E = np.eye(x.size) * eps
    return np.array([(f(x + E[k]) - f(x - E[k])) / (2 * eps) for k in range(x.size)])


def vee(S: np.ndarray) -> np.ndarray:
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


# ---------------------------------------------------------------------- FOV cone, d_safe, V'
def test_fov_cone_inside_image_and_d_safe_is_conservative() -> None:
    xmin, xmax, ymin, ymax = CAM.normalized_bounds
    assert math.tan(ALPHA) <= min(-xmin, xmax) and math.tan(BETA) / math.cos(ALPHA) <= min(-ymin, ymax)
    # the corner rays of W_c project onto the corners of the rectangle |x| < tan a, |y| < tan b / cos a
    v = nm.fov_vectors(ALPHA, BETA)
    np.testing.assert_allclose(np.abs(v[:, 0] / v[:, 2]), math.tan(ALPHA), rtol=1e-12)
    np.testing.assert_allclose(np.abs(v[:, 1] / v[:, 2]), math.tan(BETA) / math.cos(ALPHA), rtol=1e-12)
    n = nm.fov_normals(ALPHA, BETA)
    vn = v @ n.T  # each edge ray lies on two faces and strictly inside the two others
    assert np.all((np.abs(vn) < 1e-12).sum(axis=1) == 2) and np.all(vn > -1e-12)
    # FIX-000-1: every rotation of the feature disk around a centre in W_a stays in the image
    rng = np.random.default_rng(0)
    worst = np.inf
    for H in nm.sample_v_prime(rng, 2000, ALPHA, BETA, D, (1e-3, 0.6), shrink=1.0):
        y, Z = nm.project(H, POINTS)
        assert np.all(Z > 0)
        worst = min(worst, float(np.min(CAM.fov_margin_px(CAM.to_pixels(y)))))
    assert worst > 0.0
    # ... while the paper's d = rho is not conservative (SPEC [V:A7])
    out = 0
    for _ in range(2000):
        q = np.array([rng.uniform(1e-3, 0.6), *rng.uniform(-1, 1, 2) * [ALPHA, BETA], *rng.uniform(-1.5, 1.5, 2), 0])
        y, Z = nm.project(nm.chart_h(q, RHO), POINTS)
        out += int(np.any(Z <= 0) or np.min(CAM.fov_margin_px(CAM.to_pixels(y))) < 0)
    assert out > 0


def test_v_prime_membership_matches_definition() -> None:
    rng = np.random.default_rng(1)
    for _ in range(500):
        q = np.array([rng.uniform(0.01, 1), *rng.uniform(-1.2, 1.2, 2) * [ALPHA, BETA], *rng.uniform(-2, 2, 3)])
        H = nm.chart_h(q, D)
        T, r3 = H[:3, 3], H[:3, 2]
        w = T - [0, 0, D]
        inside = abs(w[0]) < math.tan(ALPHA) * w[2] and abs(w[1]) < math.tan(BETA) / math.cos(ALPHA) * w[2]
        assert nm.in_v_prime(H, ALPHA, BETA, D) == (inside and T @ r3 > 0)
    assert nm.in_v_prime(GOAL, ALPHA, BETA, D)


# ---------------------------------------------------------------------- model-space NF (SPEC I.4)
@SETTINGS
@given(st.lists(unit, min_size=5, max_size=5), st.floats(-math.pi, math.pi))
def test_model_nf_gradient_matches_finite_differences(x: list[float], th: float) -> None:
    z = np.array([*x, th])
    np.testing.assert_allclose(nm.grad_phi(z), fd_grad(nm.phi, z), rtol=1e-5, atol=1e-7)
    scale = max(1.0, nm.phi_tilde(z))  # FD round-off grows with the value
    np.testing.assert_allclose(nm.grad_phi_tilde(z), fd_grad(nm.phi_tilde, z, 1e-7), rtol=1e-5, atol=1e-6 * scale)


@SETTINGS
@given(st.integers(0, 4), st.sampled_from([-1.0, 1.0]), st.lists(unit, min_size=5, max_size=5),
       st.floats(-math.pi, math.pi))
def test_model_nf_tends_to_one_on_the_boundary(k: int, sign: float, x: list[float], th: float) -> None:
    z = np.array([*x, th])
    values = []
    for eps in (1e-2, 1e-4, 1e-6):
        z[k] = sign * (1 - eps)
        values.append(nm.phi(z))
    assert all(0.0 <= v < 1.0 for v in values)
    assert values[0] <= values[1] <= values[2] and values[2] > 1 - 1e-5
    z[k] = sign
    assert nm.phi(z) == 1.0


# ---------------------------------------------------------------------- composed NF (SPEC I.6)
@SETTINGS
@given(box_q())
def test_composed_nf_gradient_matches_finite_differences(q: np.ndarray) -> None:
    g = NF.grad(q)
    fd = fd_grad(NF.value, q, 1e-7)
    np.testing.assert_allclose(g, fd, rtol=1e-4, atol=1e-6 * max(1.0, np.abs(fd).max()))


@pytest.mark.parametrize("ell", [None, 0.05, 1.0])
def test_composed_nf_critical_points_min_and_saddle(ell: float | None) -> None:
    nf = nm.NavigationFunction(QSTAR, ALPHA, BETA, ell)
    hess = lambda q: np.array([(nf.grad(q + e) - nf.grad(q - e)) / 2e-5 for e in np.eye(6) * 1e-5])  # noqa: E731
    assert nf.value(QSTAR) == 0.0 and np.abs(nf.grad(QSTAR)).max() == 0.0
    Hm = hess(QSTAR)
    np.testing.assert_allclose(Hm, np.diag(nf.hessian_diag_at_goal()), rtol=1e-5, atol=1e-6)
    assert np.all(np.linalg.eigvalsh(0.5 * (Hm + Hm.T)) > 0)
    qs = QSTAR.copy()
    qs[5] += math.pi
    assert abs(nf.value(qs) - 2 / 3) < 1e-12 and np.abs(nf.grad(qs)).max() < 1e-12
    ev = np.linalg.eigvalsh(0.5 * (hess(qs) + hess(qs).T))
    assert (ev < 0).sum() == 1 and (ev > 0).sum() == 5


def test_composed_nf_has_no_other_critical_point() -> None:
    """Gradient descent (on phi_tilde o b, as SPEC I.4 advises) from random box points ends at q* or the saddle."""
    rng = np.random.default_rng(2)
    for _ in range(20):
        z = np.array([*rng.uniform(-0.95, 0.95, 5), rng.uniform(-math.pi, math.pi)])
        for _ in range(1500):
            g = nm.grad_phi_tilde(z)
            z = z - 0.02 * g / (1 + np.abs(g).max())
        assert np.abs(z[:5]).max() < 1e-3 and (abs(math.sin(z[5])) < 1e-2)


@pytest.mark.parametrize("k", range(5))
def test_composed_nf_tends_to_one_on_every_face(k: int) -> None:
    rng = np.random.default_rng(k)
    for _ in range(50):
        q = np.array([rng.uniform(0.05, 0.5), *rng.uniform(-0.9, 0.9, 2) * [ALPHA, BETA],
                      *rng.uniform(-1.4, 1.4, 2), rng.uniform(-3, 3)])
        sign = rng.choice([-1.0, 1.0])
        bound = [math.inf, ALPHA, BETA, math.pi / 2, math.pi / 2][k]
        if k == 0:
            q[0] = 1e-9 if sign < 0 else 1e9
        else:
            q[k] = sign * bound * (1 - 1e-9)
        assert NF.value(q) > 1 - 1e-6
        q[k] = sign * bound * 1.01 if k else -1.0
        assert NF.value(q) == 1.0 and not NF.in_domain(q)


# ---------------------------------------------------------------------- chart (SPEC I.5) and twist (SPEC I.8)
@pytest.mark.parametrize("variant", nm.VARIANTS)
@SETTINGS
@given(q=box_q())
def test_chart_inverse_round_trip(variant: str, q: np.ndarray) -> None:
    H = nm.chart_h(q, D, variant)
    R = H[:3, :3]
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert np.linalg.det(R) > 0
    q_back = nm.chart_h_inv(H, D, variant)
    dq = q_back - q
    dq[5] = nm.wrap_angle(dq[5])
    assert np.abs(dq).max() < 1e-9
    np.testing.assert_allclose(nm.chart_h(q_back, D, variant), H, atol=1e-12)


def test_pinhole_variant_box_is_facing_and_paper_box_is_not_always() -> None:
    rng = np.random.default_rng(3)
    facing = {v: 0 for v in nm.VARIANTS}
    n = 3000
    for _ in range(n):
        q = np.array([rng.uniform(1e-3, 0.6), *rng.uniform(-1, 1, 2) * [ALPHA, BETA], *rng.uniform(-1.57, 1.57, 2),
                      rng.uniform(-3, 3)])
        for v in nm.VARIANTS:
            H = nm.chart_h(q, D, v)
            facing[v] += int(H[:3, 3] @ H[:3, 2] > 0)
    assert facing["pinhole"] == n and facing["paper"] < n  # FIX-000-2


@pytest.mark.parametrize("variant", nm.VARIANTS)
@SETTINGS
@given(q=box_q())
def test_chart_twist_jacobian_matches_finite_differences(variant: str, q: np.ndarray) -> None:
    J = nm.chart_jacobian(q, D, variant)
    H = nm.chart_h(q, D, variant)
    for k in range(6):
        e = np.zeros(6)
        e[k] = 1e-6
        dH = (nm.chart_h(q + e, D, variant) - nm.chart_h(q - e, D, variant)) / 2e-6
        w = vee(dH[:3, :3] @ H[:3, :3].T)
        v = dH[:3, 3] - np.cross(w, H[:3, 3])
        np.testing.assert_allclose(np.r_[v, w], J[:, k], atol=1e-7)


@pytest.mark.parametrize("variant", nm.VARIANTS)
def test_eye_in_hand_twist_realises_qdot(variant: str) -> None:
    """Moving the camera by xi_c = -J(q) qdot for dt carries the target to h(q + qdot dt) (SPEC I.8 case 2)."""
    rng = np.random.default_rng(4)
    for _ in range(50):
        q = np.array([rng.uniform(0.05, 0.5), *rng.uniform(-0.9, 0.9, 2) * [ALPHA, BETA],
                      *rng.uniform(-1.4, 1.4, 2), rng.uniform(-3, 3)])
        qdot = rng.normal(size=6) * 0.3
        xi = nm.camera_twist(nm.chart_jacobian(q, D, variant), qdot)
        for dt in (1e-3, 1e-4):
            Hn = nm.apply_camera_twist(nm.chart_h(q, D, variant), xi, dt)
            dq = nm.chart_h_inv(Hn, D, variant) - (q + qdot * dt)
            dq[5] = nm.wrap_angle(dq[5])
            assert np.abs(dq).max() < 50 * dt**2


# ---------------------------------------------------------------------- potentials (9), (10) (SPEC I.9)
@pytest.mark.parametrize("kind", ["image", "barrier"])
@pytest.mark.parametrize("variant", nm.VARIANTS)
@SETTINGS
@given(q=box_q(shrink=0.9))
def test_potential_gradients_match_finite_differences(kind: str, variant: str, q: np.ndarray) -> None:
    q[0] = max(q[0], 0.03)
    g = nm.potential_grad_q(kind, q, POINTS, YSTAR, D, variant)
    fd = fd_grad(lambda x: nm.potential_q(kind, x, POINTS, YSTAR, D, variant), q, 1e-7)
    np.testing.assert_allclose(g, fd, rtol=1e-4, atol=1e-6 * max(1.0, np.abs(fd).max()))


def test_barrier_potential_properties() -> None:
    assert nm.barrier_potential(YSTAR, YSTAR) == 0.0
    collinear = np.array([[0.0, 0.0], [0.1, 0.0], [0.2, 0.0], [0.3, 0.0]])
    assert nm.barrier_potential(collinear, YSTAR) == math.inf
    # (10) falls like 1/s^2 under image magnification: it is lowered by pulling the target at the camera
    vals = [nm.barrier_potential(s * YSTAR, YSTAR) for s in (10, 100, 1000)]
    assert vals[0] > vals[1] > vals[2] and vals[2] < 1e-3 * vals[0]


# ---------------------------------------------------------------------- pose from the image
@pytest.mark.parametrize("shrink", [0.5, 1.0])
def test_pose_from_image_recovers_exact_poses(shrink: float) -> None:
    rng = np.random.default_rng(6)
    for H in nm.sample_v_prime(rng, 300, ALPHA, BETA, D, (0.005, 1.0), shrink=shrink):
        y, _ = nm.project(H, POINTS)
        Hh, err = pose_from_normalized_points(y, POINTS)
        assert Hh is not None and err < 1e-6  # edge-on faces (shrink=1) are the least accurate
        assert np.abs(Hh[:3, 3] - H[:3, 3]).max() < 1e-6
        assert np.linalg.norm(rot_log(Hh[:3, :3].T @ H[:3, :3])) < 1e-6
        Hp, _ = pose_from_normalized_points(CAM.to_normalized(CAM.to_pixels(y)), POINTS, refine=True)
        assert Hp is not None and np.abs(Hp - H).max() < 1e-6


def test_pose_from_image_keeps_the_true_solution_when_not_facing() -> None:
    """Exact data of a self-occluded (non-facing) pose: the true pose wins over the facing IPPE twin."""
    rng = np.random.default_rng(9)
    n = 0
    while n < 50:
        q = np.array([rng.uniform(0.02, 0.4), *rng.uniform(-0.9, 0.9, 2) * [ALPHA, BETA], *rng.uniform(-1.5, 1.5, 2),
                      rng.uniform(-3, 3)])
        H = nm.chart_h(q, D)
        if H[:3, 3] @ H[:3, 2] >= 0 or np.min(nm.project(H, POINTS)[1]) <= 0:
            continue
        n += 1
        Hh, _ = pose_from_normalized_points(nm.project(H, POINTS)[0], POINTS)
        assert Hh is not None and np.abs(Hh - H).max() < 1e-6


def test_pose_from_image_rejects_bad_input() -> None:
    assert pose_from_normalized_points(np.full((4, 2), np.nan), POINTS)[0] is None
    assert pose_from_normalized_points(np.zeros((3, 2)), POINTS)[0] is None


# ---------------------------------------------------------------------- policies and the closed loop
def make_env() -> gym.Env:
    return gym.make("vs_gym/PointsFace-v2", robot="free")


def run_episode(env: gym.Env, policy: baselines.BasePolicy, cTo: np.ndarray) -> tuple[str | None, int]:
    obs, info = env.reset(options={"initial_pose": cTo})
    policy.reset()
    for k in range(10_000):
        action, _ = policy.predict(obs)
        assert action.shape == (6,) and np.all(np.abs(action) <= 1.0 + 1e-6)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return (info["termination_reason"] or "truncated"), k + 1
    raise AssertionError("the env never ended the episode")


def test_policies_use_the_model_and_share_the_chart() -> None:
    env = make_env()
    nf = baselines.make("nf", env)
    assert nf.goal_in_v_prime() and abs(nf.d - D) < 1e-12 and abs(nf.alpha - ALPHA) < 1e-12
    assert nf.nf.ell == pytest.approx(0.35 - D)  # ell = q1*
    for name in ("image-potential", "barrier-potential"):
        p = baselines.make(name, env)
        np.testing.assert_allclose(p.qstar, nf.qstar)
    with pytest.raises(ValueError):
        baselines.make("nf", env, order=3)
    with pytest.raises(ValueError):
        baselines.make("nf", env, chart="nope")
    with pytest.raises(ValueError):
        baselines.make("nf", env, bogus=1)


def test_nf_outputs_zero_twist_outside_its_domain() -> None:
    env = make_env()
    nf = baselines.make("nf", env)
    # lateral offset: in the image, but the centre is outside the admissible cone (q2 beyond alpha)
    H = GOAL.copy()
    H[:3, 3] = [0.06, 0.0, 0.22]
    assert not nm.in_chart_box(nm.chart_h_inv(H, D), ALPHA, BETA)
    obs, _ = env.reset(options={"initial_pose": H})
    np.testing.assert_array_equal(nf.twist(obs), np.zeros(6))
    # inside the domain the twist is a descent direction of Phi
    H = nm.chart_h(np.array([0.1, 0.1, -0.1, 0.3, -0.2, 1.0]), D)
    obs, _ = env.reset(options={"initial_pose": H})
    xi = nf.twist(obs)
    assert np.linalg.norm(xi) > 0
    assert nf.value(nm.apply_camera_twist(H, xi, 1e-3)) < nf.value(H)


def test_nf_reaches_the_goal_from_random_poses_in_v_prime_where_image_potential_fails() -> None:
    """>= 100 random starts in V' (inside the chart box): NF succeeds every time; (9) fails on some."""
    env = make_env()
    nf = baselines.make("nf", env)
    ip = baselines.make("image-potential", env)
    rng = np.random.default_rng(2026)
    starts = nm.sample_v_prime(rng, 100, nf.alpha, nf.beta, nf.d, (0.25 * nf.qstar[0], 3.0 * nf.qstar[0]))
    nf_out: Counter[str] = Counter()
    ip_out: Counter[str] = Counter()
    for H in starts:
        assert nm.in_v_prime(H, nf.alpha, nf.beta, nf.d)
        nf_out[run_episode(env, nf, H)[0]] += 1
        ip_out[run_episode(env, ip, H)[0]] += 1
    print(f"\nNF: {dict(nf_out)}; image potential (9): {dict(ip_out)}")
    assert nf_out == Counter(success=100)
    assert ip_out["success"] < 100


@pytest.mark.parametrize(
    "kw", [{}, {"order": 2}, {"chart": "pinhole"}, {"oracle_pose": True}, {"refine_pose": True}, {"line_search": False}]
)
def test_nf_variants_converge_in_the_numpy_plant(kw: dict) -> None:
    """Order 2 (Appendix A), the exact chart, oracle and refined poses, no line search: the pure-numpy plant, no
    step limit. The target stays visible and facing, Phi stays below 1 (for order 2: the energy bound of SPEC I.7),
    and with the line search the sampled first-order loop decreases Phi at every step."""
    env = make_env()
    nf = baselines.make("nf", env, **kw)
    monotone = nf.order == 1 and nf.line_search
    rng = np.random.default_rng(7)
    for H in nm.sample_v_prime(rng, 8, nf.alpha, nf.beta, nf.d, (0.3 * nf.qstar[0], 3.0 * nf.qstar[0])):
        nf.reset()
        last = 1.0
        for _ in range(1500):
            y, Z = nm.project(H, POINTS)
            value = nf.value(H)
            assert np.all(Z > 0) and value < 1.0 and H[:3, 3] @ H[:3, 2] > 0
            assert np.min(CAM.fov_margin_px(CAM.to_pixels(y))) > 0
            assert not monotone or value <= last + 1e-12
            last = value
            nf.observe_info({"target_pose_cam": H})
            xi = env.unwrapped.action_to_twist(nf.predict({"achieved_goal": y.reshape(-1)})[0].astype(float))
            H = nm.apply_camera_twist(H, xi, nf.dt)
            if np.max(np.linalg.norm((y - YSTAR) * CAM.fx, axis=1)) < 0.5:
                break
        else:
            raise AssertionError(f"{kw}: no convergence from {nm.chart_h_inv(H, D).round(3)}")


def test_second_order_energy_is_non_increasing() -> None:
    """Continuous-time check of Appendix A in the chart: E = 1/2 qd^T K^-1 qd + k Phi never grows (small dt)."""
    k, B = 16.0, 8.0
    K = np.diag(1.0 / NF.hessian_diag_at_goal())
    rng = np.random.default_rng(8)
    for _ in range(5):
        q = np.array([rng.uniform(0.03, 0.5), *rng.uniform(-0.9, 0.9, 2) * [ALPHA, BETA],
                      *rng.uniform(-1.4, 1.4, 2), rng.uniform(-3, 3)])
        qd = np.zeros(6)
        Minv = np.linalg.inv(K)
        E = [k * NF.value(q)]
        dt = 1e-3
        for _ in range(4000):
            qd = qd + dt * (-k * K @ NF.grad(q) - B * qd)
            q = q + dt * qd
            E.append(0.5 * qd @ Minv @ qd + k * NF.value(q))
        assert np.max(np.diff(E)) < 1e-6 and max(E) < k and E[-1] < 1e-2 * E[0]


def test_reproduce_000_benchmark_outcomes() -> None:
    """Figs. 4/5 (SPEC I.9): from starts very close to the camera in V', NF succeeds without FOV exit or
    self-occlusion, (9) and (10) fail in the env; the benchmark's exit code says so."""
    import importlib.util
    import sys
    from pathlib import Path

    path = Path(__file__).resolve().parent.parent / "benchmarks" / "reproduce_000.py"
    spec = importlib.util.spec_from_file_location("reproduce_000", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["reproduce_000"] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    assert mod.main(["--no-figures", "--horizon", "10", "--timing-steps", "300"]) == 0
