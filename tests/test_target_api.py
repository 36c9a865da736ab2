"""The public target API: a new kind defined here, registered, run through the env, the renderer and IBVS, and the
batched feature math of every kind (issue #12 section 1)."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
import yaml

import baselines
import vs_gym
from vs_gym.camera import Camera
from vs_gym.features import PointsFeature
from vs_gym.features.points import point_interaction, transform_points
from vs_gym.geometry import exp_se3, make_pose, rpy_to_matrix
from vs_gym.imaging import blob_measurement as vision
from vs_gym.scenarios import TARGET_KINDS, ScenarioError, load_scenario, register_target_kind
from vs_gym.targets import CircleTarget, Disc, FaceBody, PointsTarget, SpheresTarget, Target


# ---------------------------------------------------------------------------------------------- a new kind
class TriangleTarget(Target):
    """Three points on a face, coloured magenta / cyan / yellow (``colors.triangle``), on a thin plate."""

    planar_face = True

    def __init__(self, vertices: Any, dot_radius: float = 0.007, body: Mapping[str, Any] | None = None) -> None:
        super().__init__(body)
        v = np.array(vertices, dtype=float)
        if v.shape != (3, 3) or not np.allclose(v[:, 2], 0.0):
            raise ValueError(f"target vertices must be 3 points on z = 0, got {vertices!r}")
        self.vertices, self.dot_radius = v, float(dot_radius)
        self.extent = float(np.linalg.norm(v, axis=1).max())

    def make_features(self) -> PointsFeature:
        return PointsFeature(self.vertices)

    def depth_model(self, cTo):
        return transform_points(cTo, self.vertices)[:, 2], None

    def constant_depth_model(self, depth):
        return np.full(3, float(depth)), None

    def interaction_from(self, s, depth, moments=None):
        return point_interaction(np.asarray(s, dtype=float).reshape(-1, 2), depth)

    def feature_colors(self, colors: Mapping[str, Any]) -> dict[str, list[float]]:
        cols = colors.get("triangle", [[1.0, 0.0, 1.0, 1.0], [0.0, 1.0, 1.0, 1.0], [1.0, 1.0, 0.0, 1.0]])
        return {f"vertex{i}": list(c) for i, c in enumerate(cols)}

    def blob_kind(self, name: str):
        return "point", None

    def assemble(self, blobs: list[vision.Blob], camera: Camera) -> np.ndarray:
        return np.concatenate([vision.normalized_point(b, camera) for b in blobs])

    def feature_blocks(self):
        return [np.arange(0, 2), np.arange(2, 4), np.arange(4, 6)]

    def parts(self, colors):
        out = [FaceBody("body", np.array([0.14, 0.14, 0.01]), self.body_rgba)]
        for i, (name, c) in enumerate(self.feature_colors(colors).items()):
            out.append(Disc(name, self.vertices[i], np.array([0.0, 0.0, -1.0]), self.dot_radius, tuple(c)))
        return out

    def outline_samples(self, wTo, table_height):
        a = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
        ring = 1.15 * self.dot_radius * np.column_stack([np.cos(a), np.sin(a), np.zeros_like(a)])
        return (self.vertices[:, None, :] + ring[None]).reshape(-1, 3)


@pytest.fixture
def triangle_scenario(tmp_path):
    register_target_kind("triangle", TriangleTarget)
    data = yaml.safe_load(open(load_scenario("pointsface").path).read())
    data["name"] = "triangle"
    data["target"] = {"kind": "triangle", "vertices": [[-0.04, -0.03, 0.0], [0.045, -0.03, 0.0], [0.0, 0.045, 0.0]]}
    data["initial"] = {"translation": [[-0.02, 0.02], [-0.02, 0.02], [-0.02, 0.04]],
                       "rpy": [[-0.08, 0.08], [-0.08, 0.08], [-0.3, 0.3]], "min_margin_px": 10.0}
    data.pop("colors")
    path = tmp_path / "triangle.yaml"
    path.write_text(yaml.safe_dump(data))
    yield path
    TARGET_KINDS.pop("triangle", None)


def test_new_kind_loads_renders_and_ibvs_succeeds(triangle_scenario):
    sc = load_scenario(triangle_scenario)
    assert isinstance(sc.target, TriangleTarget) and sc.target.kind == "triangle"
    env = gym.make(vs_gym.ENV_IDS[0], scenario=str(triangle_scenario), robot="free", obs_mode="pixels",
                   feature_source="rendered")
    obs, info = env.reset(seed=3)
    img = obs["pixels"]
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8
    # every vertex dot is in the image, in its own colour
    for spec in sc.target.blob_specs(sc.colors):
        assert vision.measure_blobs(img, (spec,))[0] is not None
    np.testing.assert_allclose(obs["achieved_goal"], sc.target.project(info["target_pose_cam"]), atol=2e-3)
    policy = baselines.make("ibvs", env)
    for _ in range(200):
        obs, _, term, trunc, info = env.step(policy.predict(obs)[0])
        if term or trunc:
            break
    assert info["is_success"], info
    env.close()


def test_register_rejects_non_targets_and_unknown_kind_is_named(tmp_path):
    with pytest.raises(TypeError):
        register_target_kind("bad", dict)  # type: ignore[arg-type]
    data = yaml.safe_load(open(load_scenario("pointsface").path).read())
    data["target"] = {"kind": "nope", "points": [[0, 0, 0]]}
    p = tmp_path / "x.yaml"
    p.write_text(yaml.safe_dump(data))
    with pytest.raises(ScenarioError, match="nope"):
        load_scenario(p)


@pytest.mark.parametrize("make, match", [
    (lambda: PointsTarget([[0, 0, 0], [0.1, 0, 0], [0, 0, 0]]), "points 0 and 2 coincide"),
    (lambda: PointsTarget([[0, 0, 0], [0.1, 0, 0], [0, float("nan"), 0]]), "points must be finite"),
    (lambda: PointsTarget([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]], body={"marker_radius": -1}), "marker_radius"),
    (lambda: CircleTarget([0, 0, 0], [0, 0, 1], float("nan"), [0.05, 0, 0]), "radius"),
    (lambda: CircleTarget([0, 0, 0], [0, 0, 1], -0.05, [0.05, 0, 0]), "radius"),
    (lambda: SpheresTarget([[0, 0, 0], [0, 0, 0]], [0.02, 0.02]), "centers 0 and 1 coincide"),
    (lambda: SpheresTarget([[0, 0, 0]], [-0.02]), "radii"),
])
def test_fields_are_validated_with_the_field_named(make, match):
    with pytest.raises(ValueError, match=match):
        make()


# ---------------------------------------------------------------------------------------------- batched math
def _targets() -> dict[str, Target]:
    out = {n: load_scenario(n).target for n in ("pointsface", "circlepoint", "threespheres")}
    out["triangle"] = TriangleTarget([[-0.04, -0.03, 0.0], [0.045, -0.03, 0.0], [0.0, 0.045, 0.0]])
    return out


def _poses(goal: np.ndarray, shape: tuple[int, ...], seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    T = np.empty(shape + (4, 4))
    for idx in np.ndindex(*shape):
        T[idx] = goal @ make_pose(rpy_to_matrix(rng.uniform(-0.2, 0.2, 3)), rng.uniform(-0.03, 0.03, 3))
    return T


@pytest.mark.parametrize("name", list(_targets()))
def test_batched_math_equals_per_pose(name):
    tgt = _targets()[name]
    goal = load_scenario("circlepoint" if name == "circlepoint" else "threespheres" if name == "threespheres"
                         else "pointsface").goal_pose
    T = _poses(goal, (5, 3))
    f = tgt.features
    s = tgt.project(T)
    assert s.shape == (5, 3, f.dim)
    L = tgt.interaction(T)
    assert L.shape == (5, 3, f.dim, 6)
    K = tgt.keypoints(s)
    for idx in np.ndindex(5, 3):
        np.testing.assert_allclose(s[idx], tgt.project(T[idx]), rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(L[idx], tgt.interaction(T[idx]), rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(K[idx], tgt.keypoints(tgt.project(T[idx])), rtol=1e-13, atol=1e-15)
        assert tgt.min_depth(T)[idx] == pytest.approx(f.min_depth(T[idx]), rel=1e-14)
        assert bool(tgt.facing(T)[idx]) == bool(f.facing(T[idx]))
        assert bool(tgt.mutual_occlusion(T)[idx]) == bool(f.mutual_occlusion(T[idx]))
    assert K.shape[:2] == (5, 3) and K.shape[-1] == 2


@pytest.mark.parametrize("name", list(_targets()))
def test_batched_interaction_matches_finite_differences(name):
    tgt = _targets()[name]
    goal = load_scenario("circlepoint" if name == "circlepoint" else "threespheres" if name == "threespheres"
                         else "pointsface").goal_pose
    T = _poses(goal, (4, 2), seed=1)
    h = 1e-6
    cols = []
    for k in range(6):
        e = np.zeros(6)
        e[k] = h
        cols.append((tgt.project(exp_se3(-e) @ T) - tgt.project(exp_se3(e) @ T)) / (2 * h))
    Lfd = np.stack(cols, axis=-1)
    L = tgt.interaction(T)
    assert np.abs(L - Lfd).max() / np.abs(L).max() < 1e-6


# ---------------------------------------------------------------------------------------------- layering
def test_vs_gym_imports_neither_agents_nor_baselines_nor_torch():
    code = "import sys, vs_gym; print(sorted(m for m in ('agents', 'baselines', 'torch') if m in sys.modules))"
    root = Path(__file__).resolve().parents[1]
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=root)
    assert out.stdout.strip() == "[]", out.stdout + out.stderr


def test_batched_visibility_flags_take_both_values():
    balls = SpheresTarget([[0.0, 0.0, 0.0], [0.0, 0.0, 0.1]], [0.02, 0.02])
    T = np.stack([make_pose(np.eye(3), [0.0, 0.0, 0.5]), make_pose(np.eye(3), [0.3, 0.0, 0.5])])[None]  # (1, 2, 4, 4)
    np.testing.assert_array_equal(balls.mutual_occlusion(T), [[True, False]])
    assert [balls.mutual_occlusion(t) for t in T[0]] == [True, False]
    face = PointsTarget([[0, 0, 0], [0.1, 0, 0], [0, 0.1, 0]])
    flip = make_pose(rpy_to_matrix([np.pi, 0.0, 0.0]), [0.0, 0.0, 0.5])
    T = np.stack([make_pose(np.eye(3), [0.0, 0.0, 0.5]), flip])
    np.testing.assert_array_equal(face.facing(T), [face.facing(t) for t in T])
    assert face.facing(T).tolist() == [True, False]
