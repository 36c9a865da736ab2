"""SE(3) helpers and the camera model, checked as mathematics."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from vs_gym.camera import Camera
from vs_gym.geometry import adjoint, exp_se3, inv_pose, log_se3, rot_exp, rot_log, skew

twists = arrays(np.float64, 6, elements=st.floats(-2.0, 2.0))


def _expm(M: np.ndarray) -> np.ndarray:
    from scipy.linalg import expm

    return expm(M)


def _hat(xi: np.ndarray) -> np.ndarray:
    H = np.zeros((4, 4))
    H[:3, :3] = skew(xi[3:])
    H[:3, 3] = xi[:3]
    return H


@settings(max_examples=200, deadline=None)
@given(twists)
def test_exp_matches_matrix_exponential(xi: np.ndarray) -> None:
    assert np.allclose(exp_se3(xi), _expm(_hat(xi)), atol=1e-10)


@settings(max_examples=200, deadline=None)
@given(twists)
def test_log_inverts_exp(xi: np.ndarray) -> None:
    if np.linalg.norm(xi[3:]) >= np.pi - 1e-3:
        xi = xi.copy()
        xi[3:] *= 0.5
    assert np.allclose(log_se3(exp_se3(xi)), xi, atol=1e-8)


@settings(max_examples=100, deadline=None)
@given(twists, twists)
def test_adjoint_conjugation(a: np.ndarray, xi: np.ndarray) -> None:
    T = exp_se3(a)
    assert np.allclose(exp_se3(adjoint(T) @ xi), T @ exp_se3(xi) @ inv_pose(T), atol=1e-9)


def test_rot_log_near_pi() -> None:
    for axis in np.eye(3):
        w = (np.pi - 1e-9) * axis
        assert np.allclose(rot_exp(rot_log(rot_exp(w))), rot_exp(w), atol=1e-7)


def test_exp_small_angle_taylor_branch() -> None:
    xi = np.array([0.1, -0.2, 0.3, 1e-7, -2e-7, 3e-7])
    assert np.allclose(exp_se3(xi), _expm(_hat(xi)), atol=1e-13)


@settings(max_examples=100, deadline=None)
@given(arrays(np.float64, (10, 3), elements=st.floats(-0.3, 0.3)), twists)
def test_projection_matches_cv2(pts: np.ndarray, xi: np.ndarray) -> None:
    cam = Camera(600.0, 580.0, 320.0, 240.0, 640, 480)
    cTo = exp_se3(xi * 0.2)
    cTo[2, 3] += 1.0
    pc = pts @ cTo[:3, :3].T + cTo[:3, 3]
    rvec, _ = cv2.Rodrigues(cTo[:3, :3])
    uv_cv, _ = cv2.projectPoints(pts, rvec, cTo[:3, 3], cam.K, None)
    assert np.allclose(cam.project(pc), uv_cv.reshape(-1, 2), atol=1e-8)


def test_pixel_normalised_round_trip() -> None:
    cam = Camera(600.0, 580.0, 320.0, 240.0, 640, 480)
    uv = np.random.default_rng(0).uniform(0, 640, size=(50, 2))
    assert np.allclose(cam.to_pixels(cam.to_normalized(uv)), uv)


def test_fov_margin() -> None:
    cam = Camera(600.0, 600.0, 319.5, 239.5, 640, 480)
    assert cam.in_image([[0.0, 0.0]]).all() and cam.in_image([[639.0, 479.0]]).all()
    assert not cam.in_image([[-0.6, 10.0]]).any() and not cam.in_image([[10.0, 479.6]]).any()
    assert cam.fov_margin_px([[10.0, 100.0]])[0] == pytest.approx(10.5)
    # the per-step form on normalised points equals the per-point pixel margin, inside and outside the image
    rng = np.random.default_rng(2)
    for _ in range(200):
        uv = rng.uniform([-50, -50], [700, 530], size=(rng.integers(1, 9), 2))
        assert cam.min_margin_px(cam.to_normalized(uv)) == pytest.approx(cam.fov_margin_px(uv).min(), abs=1e-9)


@pytest.mark.parametrize(
    "kwargs, word",
    [
        (dict(fx=-1.0), "fx"),
        (dict(fy=0.0), "fy"),
        (dict(cx=900.0), "principal point"),
        (dict(width=0), "image size"),
        (dict(near=1.0, far=0.5), "near"),
        (dict(fx=float("nan")), "fx"),
    ],
)
def test_impossible_camera_raises(kwargs: dict, word: str) -> None:
    base = dict(fx=600.0, fy=600.0, cx=320.0, cy=240.0, width=640, height=480)
    base.update(kwargs)
    with pytest.raises(ValueError, match=word):
        Camera(**base)


def test_scaled_camera_keeps_normalised_geometry() -> None:
    cam = Camera(600.0, 600.0, 319.5, 239.5, 640, 480)
    small = cam.scaled(128, 96)
    p = np.array([[0.05, -0.03, 0.5]])
    uv, uv_s = cam.project(p)[0], small.project(p)[0]
    # same point in relative image position (pixel centres at integers)
    assert np.allclose((uv + 0.5) / [640, 480], (uv_s + 0.5) / [128, 96])


@settings(max_examples=100, deadline=None)
@given(arrays(np.float64, 3, elements=st.floats(-3.0, 3.0)))
def test_rpy_matches_scipy_intrinsic_zyx(rpy: np.ndarray) -> None:
    from scipy.spatial.transform import Rotation

    from vs_gym.geometry import rpy_to_matrix

    assert np.allclose(rpy_to_matrix(rpy), Rotation.from_euler("ZYX", rpy[::-1]).as_matrix(), atol=1e-12)
