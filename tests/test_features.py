"""Visual features as mathematics: interaction matrices vs finite differences, conics, moments, extremes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings

from tests.conftest import poses
from vs_gym.features import CircleFeature, SpheresFeature
from vs_gym.features.ellipse import circle_conic, conic_moments, ellipse_extremes, sphere_conic
from vs_gym.geometry import exp_se3
from vs_gym.scenarios import load_scenario
from vs_gym.targets import CircleTarget, PointsTarget, SpheresTarget

#: one feature set per Target class (the FD tests below are parametrized over the classes)
TARGETS = {
    PointsTarget: PointsTarget([[-0.04, -0.04, 0.0], [0.04, -0.04, 0.0], [0.04, 0.04, 0.0], [-0.04, 0.04, 0.0]]),
    CircleTarget: CircleTarget([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 0.05, [0.0, -0.05, 0.0]),
    SpheresTarget: SpheresTarget(load_scenario("threespheres").target.centers, [0.02, 0.02, 0.02]),
}
FEATURES = {cls.kind: t.features for cls, t in TARGETS.items()}


def _fd_interaction(f, cTo: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """Central differences of the exact projection under a camera twist (cTo <- exp(-xi h) cTo)."""
    cols = []
    for k in range(6):
        e = np.zeros(6)
        e[k] = h
        cols.append((f.project(exp_se3(-e) @ cTo) - f.project(exp_se3(e) @ cTo)) / (2 * h))
    return np.column_stack(cols)


def _usable(f, cTo: np.ndarray) -> bool:
    return f.min_depth(cTo) > 0.05 and f.facing(cTo)


@pytest.mark.parametrize("kind", list(FEATURES))
@settings(max_examples=200, deadline=None)
@given(cTo=poses())
def test_interaction_matches_finite_differences(kind: str, cTo: np.ndarray) -> None:
    f = FEATURES[kind]
    assume(_usable(f, cTo))
    L = f.interaction(cTo)
    Lfd = _fd_interaction(f, cTo)
    assert L.shape == (f.dim, 6)
    rel = np.abs(L - Lfd).max() / max(np.abs(L).max(), 1e-12)
    assert rel < 1e-6, rel


def _circle_contour(f: CircleFeature, cTo: np.ndarray, n: int) -> np.ndarray:
    e1 = (f.marker - f.center) / f.radius
    e2 = np.cross(f.normal, e1)
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    pts = f.center + f.radius * (np.outer(np.cos(a), e1) + np.outer(np.sin(a), e2))
    pc = pts @ cTo[:3, :3].T + cTo[:3, 3]
    return pc[:, :2] / pc[:, 2:3]


def _sphere_contour(c: np.ndarray, r: float, n: int) -> np.ndarray:
    """Image of the limb circle (the tangent points of the rays), computed independently of the conic."""
    d = np.linalg.norm(c)
    u = c / d
    centre = c * (1 - r * r / d / d)
    rho = r * np.sqrt(1 - r * r / d / d)
    e1 = np.cross(u, [1.0, 0.0, 0.0] if abs(u[0]) < 0.9 else [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(u, e1)
    a = np.linspace(0, 2 * np.pi, n, endpoint=False)
    pts = centre + rho * (np.outer(np.cos(a), e1) + np.outer(np.sin(a), e2))
    return pts[:, :2] / pts[:, 2:3]


def _polygon_moments(xy: np.ndarray) -> np.ndarray:
    """Centroid and area-normalised centred second moments of a polygon (Green's theorem)."""
    x, y = xy[:, 0], xy[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cr = x * yn - xn * y
    A = cr.sum() / 2
    cx = ((x + xn) * cr).sum() / (6 * A)
    cy = ((y + yn) * cr).sum() / (6 * A)
    m20 = ((x * x + x * xn + xn * xn) * cr).sum() / (12 * A)
    m02 = ((y * y + y * yn + yn * yn) * cr).sum() / (12 * A)
    m11 = ((x * yn + 2 * x * y + 2 * xn * yn + xn * y) * cr).sum() / (24 * A)
    return np.array([cx, cy, m20 - cx * cx, m11 - cx * cy, m02 - cy * cy])


@settings(max_examples=60, deadline=None)
@given(cTo=poses(depth=(0.15, 0.6)))
def test_circle_points_lie_on_conic_and_moments_match_polygon(cTo: np.ndarray) -> None:
    f = FEATURES["circle"]
    assume(_usable(f, cTo))
    c, n = cTo[:3, :3] @ f.center + cTo[:3, 3], cTo[:3, :3] @ f.normal
    K, plane = circle_conic(c, n, f.radius)
    xy = _circle_contour(f, cTo, 20000)
    X, Y = xy[:, 0], xy[:, 1]
    val = K[0] * X**2 + K[1] * Y**2 + 2 * K[2] * X * Y + 2 * K[3] * X + 2 * K[4] * Y + K[5]
    assert np.abs(val).max() < 1e-10 * np.abs(K).max()
    # 1/Z = aX + bY + c on the circle (seed 001 eq. (4))
    e1 = (f.marker - f.center) / f.radius
    p = cTo[:3, :3] @ (f.center + f.radius * e1) + cTo[:3, 3]
    assert np.isclose(1 / p[2], plane @ [p[0] / p[2], p[1] / p[2], 1.0])
    m = conic_moments(K)
    poly = _polygon_moments(xy)
    assert np.allclose(m[:2], poly[:2], atol=1e-8)
    assert np.allclose(m[2:], poly[2:], rtol=1e-6, atol=1e-10)
    ext = ellipse_extremes(m)
    assert np.allclose(ext, [X.min(), X.max(), Y.min(), Y.max()], atol=1e-6)


@settings(max_examples=60, deadline=None)
@given(cTo=poses(depth=(0.3, 0.8)))
def test_sphere_moments_match_limb_polygon(cTo: np.ndarray) -> None:
    f = FEATURES["spheres"]
    assume(f.min_depth(cTo) > 0.05)
    for c_o, r in zip(f.centers, f.radii):
        c = cTo[:3, :3] @ c_o + cTo[:3, 3]
        m = conic_moments(sphere_conic(c, r)[0])
        xy = _sphere_contour(c, r, 20000)
        poly = _polygon_moments(xy)
        assert np.allclose(m[:2], poly[:2], atol=1e-8)
        assert np.allclose(m[2:], poly[2:], rtol=1e-6, atol=1e-10)
        assert np.allclose(ellipse_extremes(m), [xy[:, 0].min(), xy[:, 0].max(), xy[:, 1].min(), xy[:, 1].max()],
                           atol=1e-6)


@settings(max_examples=60, deadline=None)
@given(cTo=poses(depth=(0.15, 0.6)))
def test_ellipse_keypoints_lie_on_the_ellipse_at_its_extremes(cTo: np.ndarray) -> None:
    f = FEATURES["circle"]
    assume(_usable(f, cTo))
    s = f.project(cTo)
    kp = f.keypoints(s)
    xy = _circle_contour(f, cTo, 20000)
    # the x-extreme key point is the contour point of largest x, and so on
    for k, idx in ((1, np.argmax(xy[:, 0])), (2, np.argmin(xy[:, 0])), (3, np.argmax(xy[:, 1])),
                   (4, np.argmin(xy[:, 1]))):
        assert np.allclose(kp[k], xy[idx], atol=2e-4)
    assert np.allclose(kp[5], xy[0], atol=1e-12)  # the marker is the first contour point


@pytest.mark.parametrize("kind", sorted(FEATURES))
def test_one_vector_keypoints_and_error_are_the_batched_ones_bit_for_bit(kind: str) -> None:
    """A kind's fast path for one feature vector (what a controller's settle schedule calls every step) gives the
    bits of its batched path, and ``error_px_to`` with the goal's key points those of ``error_px``."""
    from vs_gym.camera import Camera

    f, rng = FEATURES[kind], np.random.default_rng(7)
    cam = Camera(600.0, 610.0, 320.0, 240.0, 640, 480)
    goal = f.project(np.array([[1.0, 0, 0, 0.01], [0, 1.0, 0, -0.02], [0, 0, 1.0, 0.4], [0, 0, 0, 1.0]]))
    for _ in range(200):
        s = goal + rng.normal(0.0, 0.02, goal.shape) * (rng.random() < 0.9)
        if kind != "points":
            s[rng.integers(len(s))] *= rng.choice([0.0, 1.0, -1.0])  # degenerate moments / zero coordinates too
        one, batched = f.keypoints(s), f.keypoints(s[None])[0]
        np.testing.assert_array_equal(one, batched)
        assert f.error_px_to(s, f.keypoints(goal), cam) == f.error_px(s[None], goal[None], cam)[0]


def test_point_projection_and_depth() -> None:
    f = FEATURES["points"]
    cTo = np.eye(4)
    cTo[:3, 3] = [0.01, -0.02, 0.5]
    s = f.project(cTo)
    assert np.allclose(s.reshape(-1, 2), (f.points[:, :2] + [0.01, -0.02]) / 0.5)
    assert f.min_depth(cTo) == pytest.approx(0.5)


def test_facing_is_t_dot_r3() -> None:
    f = FEATURES["points"]
    cTo = np.eye(4)
    cTo[2, 3] = 0.4
    assert f.facing(cTo)
    flipped = cTo.copy()
    flipped[:3, :3] = np.diag([1.0, -1.0, -1.0])
    assert not f.facing(flipped)


def test_sphere_occlusion_cone_test() -> None:
    f = SpheresFeature([[0.0, 0.0, 0.0], [0.0, 0.0, 0.1]], [0.02, 0.02])
    cTo = np.eye(4)
    cTo[2, 3] = 0.4
    assert f.mutual_occlusion(cTo)  # one ball exactly behind the other
    cTo[0, 3] = 0.0
    side = np.eye(4)
    side[:3, 3] = [0.0, 0.0, 0.4]
    side[:3, :3] = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # look from the side
    assert not f.mutual_occlusion(side)


@settings(max_examples=50, deadline=None)
@given(cTo=poses(depth=(0.3, 0.8)))
def test_sphere_closed_form_matches_conic_moments(cTo: np.ndarray) -> None:
    f = FEATURES["spheres"]
    assume(f.min_depth(cTo) > 0.05)
    m = f.moments(cTo)
    ref = np.column_stack([m[:, 0], m[:, 1], 0.5 * (m[:, 2] + m[:, 4])]).reshape(-1)
    assert np.allclose(f.project(cTo), ref, rtol=1e-10, atol=1e-14)


def test_sphere_keypoints_scalar_and_batch_paths_agree() -> None:
    f = FEATURES["spheres"]
    rng = np.random.default_rng(0)
    S = rng.uniform(0.0, 0.2, size=(7, f.dim))
    batch = f.keypoints(S)
    assert batch.shape == (7, 15, 2)
    for i in range(7):
        assert np.array_equal(f.keypoints(S[i]), batch[i])
