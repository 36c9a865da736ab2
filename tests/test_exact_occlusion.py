"""Occlusion decided from the geometry (docs/conventions.md, 'Occlusion') against an independent ray computation.

On poses whose lines of sight graze the obstacles of each occluded scenario (and of the same scenes with balls for
boxes), rays from the eye to every point of a target (points; 240 points of each circle's rim or ball's outline)
are intersected here, in numpy, with the obstacles (slab test, ball test) and with the target itself (its body's
face; the other balls). Points: the kernels agree on every pose. Outlines: a disagreement is allowed only where the
hidden arc is shorter than the ray spacing, which a 100 times finer ray fan around the outline then shows.
"""

from __future__ import annotations

import numpy as np
import pytest

from vs_gym.geometry import exp_se3
from vs_gym.obstacles import Obstacle
from vs_gym.scenarios import load_scenario
from vs_gym.visibility import VIEW_REASONS, observe_view_batch

RAYS = 240  # per outline: spacing 1.5 degrees
POSES = 2400  # candidates per scene; the poses compared are those in the image and facing (>= 1000 asserted)


def _segments_hit_boxes(eye: np.ndarray, p: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """``(N, R)``: the open segment ``eye[n] -> p[n, r]`` meets one of the open boxes ``(centre, half)`` (slab)."""
    d = p - eye[:, None, :]
    hit = np.zeros(p.shape[:2], dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for b in boxes:
            lo = (b[:3] - b[3:] - eye[:, None, :]) / d
            hi = (b[:3] + b[3:] - eye[:, None, :]) / d
            t0 = np.nanmax(np.minimum(lo, hi), axis=-1)
            t1 = np.nanmin(np.maximum(lo, hi), axis=-1)
            hit |= (np.maximum(t0, 0.0) < np.minimum(t1, 1.0))
    return hit


def _segments_hit_balls(eye: np.ndarray, p: np.ndarray, balls: np.ndarray) -> np.ndarray:
    """``(N, R)``: the segment ``eye[n] -> p[n, r]`` meets one of the open balls ``(centre, radius)``."""
    d = p - eye[:, None, :]
    hit = np.zeros(p.shape[:2], dtype=bool)
    for b in balls:
        a = b[:3] - eye[:, None, :]
        t = np.clip(np.sum(a * d, axis=-1) / np.sum(d * d, axis=-1), 0.0, 1.0)
        q = a - t[..., None] * d
        hit |= np.sum(q * q, axis=-1) < b[3] ** 2
    return hit


def _obstacle_arrays(obstacles: tuple[Obstacle, ...]) -> tuple[np.ndarray, np.ndarray]:
    boxes = np.array([[*o.position, *(0.5 * np.asarray(o.size))] for o in obstacles if o.shape == "box"])
    balls = np.array([[*o.position, o.radius] for o in obstacles if o.shape != "box"])
    return boxes.reshape(-1, 6), balls.reshape(-1, 4)


def _look_at(eye: np.ndarray, at: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``cTo`` of a camera at ``eye`` (target frame) looking at ``at``, random roll."""
    z = at - eye
    z /= np.linalg.norm(z)
    a = rng.normal(size=3)
    x = np.cross(a, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    oTc = np.eye(4)
    oTc[:3, :3] = np.stack([x, y, z], axis=1)
    oTc[:3, 3] = eye
    return np.linalg.inv(oTc)


def _outline(kind: str, feats, eye: np.ndarray, n: int) -> list[np.ndarray]:
    """The outlines seen from each eye ``(N, 3)``: a list of ``(N, n, 3)`` arrays (one per circle or ball)."""
    th = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    if kind == "circle":
        e1 = (feats.marker - feats.center) / feats.radius
        e2 = np.cross(feats.normal, e1)
        rim = feats.center + feats.radius * (np.cos(th)[:, None] * e1 + np.sin(th)[:, None] * e2)
        return [np.broadcast_to(rim, (len(eye), n, 3))]
    out = []
    for c, r in zip(feats.centers, feats.radii):
        w = eye - c
        D2 = np.sum(w * w, axis=1, keepdims=True)
        centre = c + (r * r / D2) * w
        rad = r * np.sqrt(D2 - r * r) / np.sqrt(D2)
        nrm = w / np.sqrt(D2)
        u = np.cross(nrm, [0.3, 0.5, 0.8])
        u /= np.linalg.norm(u, axis=1, keepdims=True)
        v = np.cross(nrm, u)
        out.append(centre[:, None, :] + rad[:, :, None] * (np.cos(th)[None, :, None] * u[:, None, :]
                                                         + np.sin(th)[None, :, None] * v[:, None, :]))
    return out


def _poses(kind: str, feats, obstacles, goal: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Poses whose line of sight to a target point passes within a few mm of an obstacle's surface (half), and
    poses around the goal (the obstacles lie just outside its lines of sight)."""
    if kind == "points":
        targets, at = feats.points, feats.points.mean(axis=0)
    elif kind == "circle":
        th = rng.uniform(0, 2 * np.pi, 64)
        e1 = (feats.marker - feats.center) / feats.radius
        e2 = np.cross(feats.normal, e1)
        targets, at = feats.center + feats.radius * (np.cos(th)[:, None] * e1 + np.sin(th)[:, None] * e2), \
            feats.center
    else:
        targets, at = feats.centers, feats.centers.mean(axis=0)
    xi = rng.normal(size=(POSES // 2, 6)) * 0.06 * rng.uniform(0.3, 2.0, size=(POSES // 2, 1))
    out = [exp_se3(x) @ goal for x in xi]
    while len(out) < POSES:
        ob = obstacles[rng.integers(len(obstacles))]
        if ob.shape == "box":
            half = 0.5 * np.asarray(ob.size)
            q = ob.position + rng.uniform(-1, 1, 3) * half
            k = rng.integers(3)
            q[k] = ob.position[k] + rng.choice([-1, 1]) * half[k]  # on a face, near its edges often
        else:
            u = rng.normal(size=3)
            q = ob.position + ob.radius * u / np.linalg.norm(u)
        q = q + rng.normal(size=3) * 0.002
        t = targets[rng.integers(len(targets))]
        if kind == "spheres":
            r = feats.radii[0]
            t = t + r * (q - t) / np.linalg.norm(q - t) + rng.normal(size=3) * 0.5 * r
        d = q - t
        eye = q + d / np.linalg.norm(d) * rng.uniform(0.03, 0.3)
        if not 0.1 < np.linalg.norm(eye - at) < 0.7:
            continue
        out.append(_look_at(eye, at + rng.normal(size=3) * 0.01, rng))
    return np.ascontiguousarray(np.stack(out))


def _longest_hidden_arc(hit_fine: np.ndarray) -> int:
    """Longest run of True (cyclic) in each row of ``hit_fine (N, M)``, in rays."""
    best = np.zeros(len(hit_fine), dtype=int)
    for i, row in enumerate(hit_fine):
        if row.all():
            best[i] = len(row)
            continue
        r = np.roll(row, -int(np.argmin(row)))  # start on a visible ray
        run = m = 0
        for x in r:
            run = run + 1 if x else 0
            m = max(m, run)
        best[i] = m
    return best


SCENES = [("pointsface-occluded", False), ("circlepoint-occluded", False), ("threespheres-occluded", False),
          ("circlepoint-occluded", True), ("threespheres-occluded", True)]


@pytest.mark.parametrize(("name", "as_balls"), SCENES)
def test_occlusion_equals_the_rays(name: str, as_balls: bool) -> None:
    sc = load_scenario(name)
    feats, cam = sc.target.make_features(), sc.camera
    kind = {"PointsFeature": "points", "CircleFeature": "circle", "SpheresFeature": "spheres"}[type(feats).__name__]
    obstacles = tuple(sc.obstacles)
    if as_balls:  # the same scene with a ball at each box's centre, as thick as the box
        obstacles = tuple(Obstacle(shape="sphere", position=o.position, radius=float(0.5 * min(o.size)) * 1.5)
                          for o in obstacles)
    rng = np.random.default_rng(7 + as_balls)
    cTo = _poses(kind, feats, obstacles, np.asarray(sc.goal_pose, dtype=float), rng)
    v = observe_view_batch(feats, cTo, cam, sc.fov_margin_px, obstacles)
    reason = np.array(VIEW_REASONS, dtype=object)[v.code]
    eye = np.einsum("nji,nj->ni", cTo[:, :3, :3], -cTo[:, :3, 3])
    boxes, balls = _obstacle_arrays(obstacles)

    def hidden(p: np.ndarray) -> np.ndarray:
        return _segments_hit_boxes(eye, p, boxes) | _segments_hit_balls(eye, p, balls)

    # the target itself: a planar face hides its own points exactly when the eye is behind its plane (the body lies
    # behind the face); balls hide one another's outlines
    compared = (reason != "fov")
    if kind == "points":
        behind = eye[:, 2] >= 0.0
        assert np.array_equal(reason[compared] == "self_occlusion", behind[compared])
        compared &= ~behind
        p = np.broadcast_to(feats.points, (len(eye), *feats.points.shape))
        ref = hidden(p).any(axis=1)
        got = reason == "occlusion"
        n = int(compared.sum())
        wrong = int((ref != got)[compared].sum())
        print(f"\n{name}: {n} poses compared, occluded {int(ref[compared].sum())}, disagreements {wrong}")
        assert n >= 1000 and wrong == 0
        assert min(ref[compared].sum(), (~ref)[compared].sum()) >= 100  # both outcomes, often
        return
    if kind == "circle":
        behind = ((eye - feats.center) @ feats.normal) >= 0.0
        assert np.array_equal(reason[compared] == "self_occlusion", behind[compared])
        compared &= ~behind
    ref = np.zeros(len(eye), dtype=bool)
    outlines = _outline(kind, feats, eye, RAYS)
    for j, p in enumerate(outlines):
        ref |= hidden(p).any(axis=1)
        if kind == "spheres":  # the other balls
            others = np.array([[*c, r] for k, (c, r) in enumerate(zip(feats.centers, feats.radii)) if k != j])
            ref |= _segments_hit_balls(eye, p, others).any(axis=1)
    if kind == "circle":
        ref |= hidden(np.broadcast_to(feats.marker, (len(eye), 1, 3))).any(axis=1)
    got = reason == "occlusion"
    n = int(compared.sum())
    missed = compared & ref & ~got  # a ray is hidden, the kernel saw nothing: never allowed
    extra = np.flatnonzero(compared & got & ~ref)  # the kernel found an arc between the rays
    fine = _outline(kind, feats, eye[extra], 100 * RAYS)
    arc = np.zeros(len(extra), dtype=int)
    for j, p in enumerate(fine):
        e = eye[extra]
        h = _segments_hit_boxes(e, p, boxes) | _segments_hit_balls(e, p, balls)
        if kind == "spheres":
            others = np.array([[*c, r] for k, (c, r) in enumerate(zip(feats.centers, feats.radii)) if k != j])
            h |= _segments_hit_balls(e, p, others)
        arc = np.maximum(arc, _longest_hidden_arc(h))
    label = f"{name}{' (balls)' if as_balls else ''}"
    print(f"\n{label}: {n} poses compared, occluded by the rays {int(ref[compared].sum())}, missed "
          f"{int(missed.sum())}, hidden arcs between the rays {len(extra)} (longest "
          f"{arc.max(initial=0) / 100:.2f} of the ray spacing)")
    assert n >= 1000 and int(missed.sum()) == 0
    assert np.all(arc < 100)  # every extra hidden arc is shorter than the ray spacing
    assert min(ref[compared].sum(), (~ref)[compared].sum()) >= 100  # both outcomes, often
