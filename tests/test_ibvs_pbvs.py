"""IBVS and PBVS: the interaction matrices they build, pose from the image, and closed-loop outcomes."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

import baselines
import vs_gym
from baselines.ibvs import adaptive_gain, constant_depth_model, depth_model, interaction_from, pinv_solve
from baselines.pbvs import (
    PoseEstimator,
    absolute_orientation,
    pbvs_twist,
    pnp_points,
    sphere_centers_from_features,
)
from baselines.vvs import virtual_visual_servoing
from vs_gym.features import make_feature_set
from vs_gym.geometry import exp_se3, inv_pose, make_pose, pose_distance, rot_exp, rpy_to_matrix
from vs_gym.scenarios import load_scenario

SCENARIOS = {eid: load_scenario(name) for eid, name in vs_gym.ENV_SCENARIOS.items()}


@st.composite
def offsets(draw: st.DrawFn, lateral: float = 0.03, depth: float = 0.04, tilt: float = 0.12, yaw: float = 0.4):
    """A camera offset ``(t, rpy)`` from the goal camera, in the goal camera frame."""
    t = [draw(st.floats(-lateral, lateral)), draw(st.floats(-lateral, lateral)), draw(st.floats(-depth, depth))]
    rpy = [draw(st.floats(-tilt, tilt)), draw(st.floats(-tilt, tilt)), draw(st.floats(-yaw, yaw))]
    return np.array(t), np.array(rpy)


def start_pose(goal: np.ndarray, t, rpy) -> np.ndarray:
    """``cTo`` of a camera displaced by ``(t, rpy)`` from the goal camera (as the scenarios sample starts)."""
    return inv_pose(make_pose(rpy_to_matrix(rpy), t)) @ goal


#: sign patterns of the small start offsets (t, rpy); chosen so every scenario keeps > 50 px of image margin
_PATTERNS = ((1, -1, -1, -1, 1, -1), (-1, 1, -1, 1, 1, 1), (1, 1, 1, 1, 1, 1))


def small_starts(sc, frac: float = 0.35) -> list[np.ndarray]:
    """Starts at ``frac`` of the scenario's initial-pose ranges (the default scenario ranges, constructed here)."""
    out = []
    for sg in _PATTERNS:
        f = frac * np.array(sg, dtype=float)
        t = sc.init_translation.mean(axis=1) + f[:3] * np.ptp(sc.init_translation, axis=1) / 2
        rpy = sc.init_rpy.mean(axis=1) + f[3:] * np.ptp(sc.init_rpy, axis=1) / 2
        out.append(start_pose(sc.goal_pose, t, rpy))
    return out


def make_env(env_id: str) -> gym.Env:
    return gym.make(env_id, robot="free")


def run_episode(env: gym.Env, policy, cTo0: np.ndarray, max_steps: int = 200):
    obs, info = env.reset(options={"initial_pose": cTo0})
    policy.reset()
    poses = [info["target_pose_cam"]]
    for _ in range(max_steps):
        action, _ = policy.predict(obs)
        obs, _, term, trunc, info = env.step(action)
        poses.append(info["target_pose_cam"])
        if term or trunc:
            break
    return info, poses


# ---------------------------------------------------------------------------------------------- mathematics


@pytest.mark.parametrize("env_id", vs_gym.ENV_IDS)
@settings(max_examples=25, deadline=None)
@given(off=offsets(lateral=0.05, depth=0.08, tilt=0.25, yaw=1.0))
def test_interaction_from_values_and_pose_depths_equals_true_matrix(env_id, off):
    """L built from the feature values + depth model at the true pose = FeatureSet.interaction (SPEC II.5)."""
    sc = SCENARIOS[env_id]
    fs = make_feature_set(sc.target)
    cTo = start_pose(sc.goal_pose, *off)
    s = fs.project(cTo)
    d, m = depth_model(sc.target, cTo)
    np.testing.assert_allclose(interaction_from(sc.target, s, d, m), fs.interaction(cTo), atol=1e-10, rtol=1e-9)


@settings(max_examples=30, deadline=None)
@given(x=st.floats(-0.3, 0.3), y=st.floats(-0.3, 0.3), z=st.floats(0.15, 1.0), r=st.floats(0.005, 0.05))
def test_constant_depth_sphere_model_is_exact_on_axis_and_points_depth_constant(x, y, z, r):
    """On the optical axis the sphere limb plane is (0, 0, z/(z^2 - r^2)); a constant depth model is fronto-parallel."""
    sc = SCENARIOS["vs_gym/ThreeSpheres-v2"]
    planes, _ = constant_depth_model(sc.target, z)
    assert planes.shape == (3, 3) and np.allclose(planes, [0.0, 0.0, 1.0 / z])
    zs, _ = constant_depth_model(SCENARIOS["vs_gym/PointsFace-v2"].target, z)
    assert np.allclose(zs, z) and zs.shape == (4,)
    # a sphere on the axis: the moments-free approximation n20 = n02 = a, n11 = 0 is exact there
    from vs_gym.features import SpheresFeature

    sf = SpheresFeature([[0.0, 0.0, 0.0]], [r])
    cTo = make_pose(np.eye(3), [0.0, 0.0, z])
    s = sf.project(cTo)
    d, _ = depth_model(sf_target(r), cTo)
    np.testing.assert_allclose(interaction_from(sf_target(r), s, d, None), sf.interaction(cTo), atol=1e-9)


def sf_target(r: float):
    from vs_gym.targets import SpheresTarget

    return SpheresTarget(centers=[[0.0, 0.0, 0.0]], radii=[r])


@settings(max_examples=50, deadline=None)
@given(
    c=st.tuples(st.floats(-0.2, 0.2), st.floats(-0.2, 0.2), st.floats(0.15, 1.2)),
    r=st.floats(0.005, 0.06),
)
def test_sphere_centre_from_features_round_trip(c, r):
    """(xg, yg, a) of a sphere and its radius give back its centre exactly (closed form, pbvs docstring)."""
    c = np.array(c)
    from vs_gym.features import SpheresFeature

    s = SpheresFeature([c], [r]).project(make_pose(np.eye(3), [0.0, 0.0, 0.0]))
    np.testing.assert_allclose(sphere_centers_from_features(s, [r])[0], c, rtol=1e-8, atol=1e-10)


@settings(max_examples=30, deadline=None)
@given(
    w=st.tuples(*[st.floats(-3.0, 3.0)] * 3),
    t=st.tuples(*[st.floats(-1.0, 1.0)] * 3),
    seed=st.integers(0, 1000),
)
def test_absolute_orientation_round_trip(w, t, seed):
    P = np.random.default_rng(seed).normal(size=(4, 3))
    T = make_pose(rot_exp(w), t)
    Q = P @ T[:3, :3].T + T[:3, 3]
    np.testing.assert_allclose(absolute_orientation(P, Q), T, atol=1e-9)


@pytest.mark.parametrize("env_id", vs_gym.ENV_IDS)
@settings(max_examples=15, deadline=None)
@given(off=offsets(lateral=0.05, depth=0.08, tilt=0.2, yaw=0.8))
def test_pose_from_image_reproduces_pose(env_id, off):
    """PnP (points) and spheres recover cTo; for the circle the estimate reproduces the image and is one of the two
    poses of the ambiguity (the true one within the set of candidates)."""
    sc = SCENARIOS[env_id]
    fs = make_feature_set(sc.target)
    cTo = start_pose(sc.goal_pose, *off)
    s = fs.project(cTo).astype(np.float32).astype(float)
    model = type("M", (), {"target": sc.target, "goal_pose": sc.goal_pose})()
    est = PoseEstimator(model)
    T = est.estimate(s)
    np.testing.assert_allclose(fs.project(T), s, atol=1e-5)
    if sc.target.kind != "circle":
        dt, dr = pose_distance(T, cTo)
        assert dt < 1e-4 and dr < 1e-3
    else:
        assert min(sum(pose_distance(H, cTo)) for H in est._hyps) < 1e-3


@settings(max_examples=30, deadline=None)
@given(off=offsets(lateral=0.08, depth=0.1, tilt=0.3, yaw=3.0))
@example(off=(np.zeros(3), np.array([0.0, 0.060546875, 2.0])))  # cv2 IPPE returns NaN here (OpenCV 5.1)
def test_pnp_fallback_estimator_and_vvs_recover_point_poses(off):
    """The PnP fallback (cv2), the estimator and VVS recover a point-target pose."""
    sc = SCENARIOS["vs_gym/PointsFace-v2"]
    fs = make_feature_set(sc.target)
    cTo = start_pose(sc.goal_pose, *off)
    s = fs.project(cTo)
    T = pnp_points(sc.target.points, s.reshape(-1, 2))
    assert T is not None and pose_distance(T, cTo)[0] < 1e-8
    model = type("M", (), {"target": sc.target, "goal_pose": sc.goal_pose})()
    assert pose_distance(PoseEstimator(model).estimate(s), cTo)[0] < 1e-8
    res = virtual_visual_servoing(fs, s, exp_se3([0.01, -0.01, 0.02, 0.05, -0.05, 0.1]) @ cTo)
    assert res.converged and res.residual < 1e-9 and pose_distance(res.cTo, cTo)[0] < 1e-7


@settings(max_examples=20, deadline=None)
@given(off=offsets(lateral=0.1, depth=0.1, tilt=0.5, yaw=2.5), gain=st.floats(0.5, 3.0))
def test_pbvs_law_gives_a_straight_camera_path(off, gain):
    """Free camera under pbvs_twist: the camera origin stays on the chord to the goal and converges (C&H 2006).

    The continuous law is exactly straight; one step of a constant twist is a screw, so the discrete path (dt =
    0.01 s) leaves the chord by O(dt) relative to its length.
    """
    goal = SCENARIOS["vs_gym/PointsFace-v2"].goal_pose
    cTo = start_pose(goal, *off)
    p0 = (goal @ inv_pose(cTo))[:3, 3]  # camera position in the goal camera frame
    n0 = float(np.linalg.norm(p0))
    dt = 0.01
    for _ in range(int(7.0 / (gain * dt))):
        cTo = exp_se3(-pbvs_twist(cTo, goal, gain) * dt) @ cTo
        p = (goal @ inv_pose(cTo))[:3, 3]
        assert np.linalg.norm(np.cross(p, p0)) <= 0.02 * n0 * n0 + 1e-12  # on the chord (sin of the angle < 2 %)
        assert p @ p0 >= -1e-12  # never passes the goal
    p = (goal @ inv_pose(cTo))[:3, 3]
    assert np.linalg.norm(p) < 2e-3 * n0 + 1e-9 and pose_distance(cTo, goal)[1] < 2e-3 * np.linalg.norm(off[1]) + 1e-9


@pytest.mark.parametrize("env_id", vs_gym.ENV_IDS)
@settings(max_examples=20, deadline=None)
@given(off=offsets(lateral=0.05, depth=0.08, tilt=0.25, yaw=1.0), seed=st.integers(0, 100))
@example(off=(np.array([0.0, 5.24784035e-14, 0.0]), np.zeros(3)), seed=0)  # the undetermined band, found by CI
def test_pinv_solve_equals_pseudo_inverse(env_id, off, seed):
    """The fast L^+ e (Cholesky normal equations) = pinv(L) e, also at the rank-4 CirclePoint goal (SVD fallback).

    Where a singular value lies below ``1e-9 sigma_max`` at a pose other than the goal (within ~1e-9 m of the
    rank-4 CirclePoint goal) the pseudo-inverse is not determined by the data: two backward-stable SVDs disagree
    there by ``eps / (sigma / sigma_max)`` relative, and at rounding level they even disagree on the singular value
    itself, so one truncates it (numpy's pinv cuts at 1e-15, lstsq at ``max(M, N) eps``) and the other inverts it
    (CI found such a pose 5e-14 m from the goal, whose smallest singular value the two SVDs put on either side of
    the cut). Those poses are skipped; the exact goal (exact zeros, truncated by both) and every pose farther out
    are compared.
    """
    sc = SCENARIOS[env_id]
    fs = make_feature_set(sc.target)
    e = np.random.default_rng(seed).normal(size=fs.dim) * 0.01
    for cTo in (start_pose(sc.goal_pose, *off), sc.goal_pose):
        L = fs.interaction(cTo)
        sv = np.linalg.svd(L, compute_uv=False)
        if cTo is not sc.goal_pose and np.any(sv < 1e-9 * sv[0]):
            continue  # numerically undetermined pseudo-inverse (see the docstring)
        want = np.linalg.pinv(L) @ e
        assert np.linalg.norm(pinv_solve(L, e) - want) <= 1e-6 * np.linalg.norm(want) + 1e-10  # normwise


def test_truncated_pseudo_inverse_option():
    """``rcond`` cuts small singular values exactly as numpy's pinv does; bad values are refused by name."""
    sc = SCENARIOS["vs_gym/CirclePoint-v2"]
    L = make_feature_set(sc.target).interaction(sc.goal_pose)  # rank 4 at the goal
    e = np.random.default_rng(1).normal(size=L.shape[0]) * 0.01
    for rcond in (1e-3, 1e-2, 0.05):
        np.testing.assert_allclose(pinv_solve(L, e, rcond), np.linalg.pinv(L, rcond=rcond) @ e, atol=1e-12)
    sv = np.linalg.svd(L, compute_uv=False)
    cut = sv[3] / sv[0] * 1.01  # drops the fourth direction too: the solution changes
    assert np.linalg.norm(pinv_solve(L, e, cut) - pinv_solve(L, e)) > 1e-6
    env = make_env("vs_gym/CirclePoint-v2")
    for bad in (0.0, 1.5, float("nan"), True, "1e-3"):
        with pytest.raises(ValueError, match="rcond"):
            baselines.make("ibvs", env, rcond=bad)


def test_adaptive_gain_profile():
    l0, linf, slope = 4.0, 0.5, 30.0
    assert adaptive_gain(0.0, l0, linf, slope) == pytest.approx(l0)
    assert adaptive_gain(1e6, l0, linf, slope) == pytest.approx(linf)
    h = 1e-7
    assert (adaptive_gain(h, l0, linf, slope) - l0) / h == pytest.approx(-slope, rel=1e-4)
    es = np.linspace(0, 1, 50)
    assert np.all(np.diff([adaptive_gain(e, l0, linf, slope) for e in es]) < 0)


def test_circle_goal_interaction_is_rank_deficient():
    """Why interaction='desired' stalls on CirclePoint: at the fronto-parallel centred goal L* has rank 4."""
    sc = SCENARIOS["vs_gym/CirclePoint-v2"]
    fs = make_feature_set(sc.target)
    sv = np.linalg.svd(fs.interaction(sc.goal_pose), compute_uv=False)
    assert np.sum(sv > 1e-9 * sv[0]) == 4


# ---------------------------------------------------------------------------------------------- policies


def test_desired_law_is_constant_pinv_and_matches_definition():
    env = make_env("vs_gym/PointsFace-v2")
    obs, _ = env.reset(seed=3)
    pol = baselines.make("ibvs", env, interaction="desired", gain=0.7)
    fs = make_feature_set(env.unwrapped.model.target)
    Lstar = fs.interaction(env.unwrapped.model.goal_pose)
    e = obs["achieved_goal"].astype(float) - obs["desired_goal"].astype(float)
    np.testing.assert_allclose(pol.twist(obs), -0.7 * np.linalg.pinv(Lstar) @ e, atol=1e-10)
    np.testing.assert_allclose(pol.interaction_matrix(obs), Lstar, atol=1e-12)


def test_estimated_depth_current_law_first_order_decrease():
    """With depth='estimated' and interaction='current', L is the true L and s_dot = L xi = -lambda P e, where P is
    the projector onto range(L): the error decreases to first order."""
    env = make_env("vs_gym/ThreeSpheres-v2")
    obs, info = env.reset(seed=1)
    pol = baselines.make("ibvs", env, interaction="current", depth="estimated", gain=1.0)
    xi = pol.twist({k: v.astype(float) for k, v in obs.items()})
    L = make_feature_set(env.unwrapped.model.target).interaction(info["target_pose_cam"])
    e = obs["achieved_goal"].astype(float) - obs["desired_goal"].astype(float)
    np.testing.assert_allclose(L @ xi, -L @ np.linalg.pinv(L) @ e, atol=1e-5)
    assert e @ (L @ xi) < 0


@pytest.mark.parametrize(
    "env_id,kw",
    [
        (eid, kw)
        for eid in vs_gym.ENV_IDS
        for kw in ({}, {"interaction": "current"}, {"interaction": "desired"}, {"depth": "estimated"})
        if not (eid == "vs_gym/CirclePoint-v2" and kw.get("interaction") == "desired")
    ],
)
def test_ibvs_converges_from_small_offsets(env_id, kw):
    env = make_env(env_id)
    pol = baselines.make("ibvs", env, **kw)
    for k, cTo in enumerate(small_starts(SCENARIOS[env_id])):
        info, _ = run_episode(env, pol, cTo)
        assert info["termination_reason"] == "success", (kw, k, info["termination_reason"])


@pytest.mark.parametrize("env_id", vs_gym.ENV_IDS)
def test_pbvs_converges_from_small_offsets_on_a_straight_path(env_id):
    env = make_env(env_id)
    goal = env.unwrapped.model.goal_pose
    pol = baselines.make("pbvs", env, gain=1.0)  # the law's straight path, at a step small against 1 / gain
    for cTo in small_starts(SCENARIOS[env_id]):
        info, poses = run_episode(env, pol, cTo)
        assert info["termination_reason"] == "success"
        p = np.array([(goal @ inv_pose(T))[:3, 3] for T in poses])  # camera positions in the goal frame
        d = np.linalg.norm(np.cross(p, p[0]), axis=1) / np.linalg.norm(p[0])
        assert d.max() < 1e-4  # straight line (up to float32 observations)


def test_pbvs_circle_resolves_the_pose_ambiguity():
    """A start where VVS from the goal lands on the wrong circle pose: the motion test picks the right branch."""
    env = make_env("vs_gym/CirclePoint-v2")
    model = env.unwrapped.model
    fs = make_feature_set(model.target)
    found = None
    rng = np.random.default_rng(0)
    for _ in range(60):  # search a start with the ambiguity (about one in eight starts)
        t, rpy = rng.uniform(-0.05, 0.05, 3), rng.uniform([-0.25, -0.25, -0.8], [0.25, 0.25, 0.8])
        cTo = start_pose(model.goal_pose, t, rpy)
        res = virtual_visual_servoing(fs, fs.project(cTo), model.goal_pose)
        if res.converged and pose_distance(res.cTo, cTo)[1] > 0.1:
            found = cTo
            break
    assert found is not None
    info, _ = run_episode(env, baselines.make("pbvs", env), found)
    assert info["termination_reason"] == "success"


@pytest.mark.parametrize("noise_px", [0.0, 0.5])
def test_pbvs_circle_tracks_the_right_branch_with_noise_and_without_reset(noise_px):
    """Image noise near the frontal goal (where the two circle poses merge) and consecutive episodes without
    policy.reset(): PBVS still converges (the mirrored branch would drive the camera away: self-occlusion). With
    0.5 px of noise the pose estimate wanders along the goal's weak directions, so the camera wanders near the goal
    set without settling (success v2 asks it to): there the episode must end near the set, not in a failure."""
    env = gym.make("vs_gym/CirclePoint-v2", robot="free", feature_noise_px=noise_px)
    pol = baselines.make("pbvs", env, gain=1.0)
    for seed in (3, 5, 12):  # starts that failed before the twin branch was re-tracked near the goal
        obs, info = env.reset(seed=seed)
        for _ in range(200):
            obs, _, term, trunc, info = env.step(pol.predict(obs)[0])
            if term or trunc:
                break
        if noise_px == 0.0:
            assert info["termination_reason"] == "success", (seed, info["termination_reason"])
        else:
            assert info["termination_reason"] in ("success", None), (seed, info["termination_reason"])
            assert info["feature_error_px"] < 5.0, (seed, info["feature_error_px"])  # near the set


def _rotated_about_axis(goal: np.ndarray, angle: float) -> np.ndarray:
    """The goal camera turned by ``angle`` about its optical axis."""
    return inv_pose(make_pose(rot_exp([0.0, 0.0, angle]), [0.0, 0.0, 0.0])) @ goal


def test_180_degree_rotation_current_retreats_mean_converges():
    """Chaumette 1998 / Chaumette & Hutchinson 2006: for a rotation of pi about the optical axis, IBVS with L(s)
    moves the camera straight back (depth x6 within the episode, no success); the mean of L(s) and L(s*) (Malis)
    turns it in place. At exactly pi the mean matrix has a zero w_z column (the two contributions cancel, a
    singular case), so the mean law is run from 179 degrees."""
    env = make_env("vs_gym/PointsFace-v2")
    goal = env.unwrapped.model.goal_pose
    z0 = goal[2, 3]
    info, poses = run_episode(env, baselines.make("ibvs", env, interaction="current"), _rotated_about_axis(goal, np.pi))
    assert info["termination_reason"] != "success"
    z = np.array([T[2, 3] for T in poses])
    assert z.max() > 4.0 * z0
    w = np.array([exp_rot_about_z(T) for T in poses])
    assert np.all(np.abs(w - np.pi) < 0.05)  # it does not turn

    pol = baselines.make("ibvs", env, interaction="mean")
    obs, _ = env.reset(options={"initial_pose": _rotated_about_axis(goal, np.pi)})
    assert np.allclose(pol.interaction_matrix({k: v.astype(float) for k, v in obs.items()})[:, 5], 0.0, atol=1e-6)

    info, poses = run_episode(env, pol, _rotated_about_axis(goal, np.deg2rad(179.0)))
    assert info["termination_reason"] == "success"
    z = np.array([T[2, 3] for T in poses])
    assert np.abs(z - z0).max() < 0.02 * z0  # pure rotation: the depth stays put


def exp_rot_about_z(cTo: np.ndarray) -> float:
    """Rotation angle of cTo about the optical axis (absolute, in [0, pi])."""
    return float(abs(np.arctan2(cTo[1, 0], cTo[0, 0])))


def test_invalid_options_raise():
    env = make_env("vs_gym/PointsFace-v2")
    for kw in ({"interaction": "inverse"}, {"depth": "true"}, {"depth": -1.0}, {"gain": 0.0},
               {"adaptive_gain": (1.0, 2.0, 3.0)}, {"adaptive_gain": "fast"}):
        with pytest.raises(ValueError):
            baselines.make("ibvs", env, **kw)
    with pytest.raises(ValueError):
        baselines.make("pbvs", env, gain=-1.0)
