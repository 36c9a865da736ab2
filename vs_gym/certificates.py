"""Feasibility certificates of the occluded tier's starts (docs/visibility-planner.md, 'Certificates').

A certificate is a list of poses ``cTo`` (the start first, the goal last). Consecutive waypoints ``A -> B`` are
joined by the constant camera twist ``xi = -log(B A^-1) / (n dt)`` held for ``n`` steps of the free camera's exact
step ``cTo <- exp(-xi dt) cTo`` (:mod:`vs_gym.core.se3`), ``n`` the fewest steps with ``|xi_i| <= limit_i``. The
certificate holds when the steps of all segments fit in ``max_episode_steps - success_hold_steps`` and every pose
at every ``dt`` passes the env's own exact tests (:meth:`vs_gym.core.task.TaskCore.view`: in the image, facing,
unoccluded by the target itself and by the obstacles, the camera ball collision-free).
"""

from __future__ import annotations

import functools
import json
import math
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from vs_gym.core import se3
from vs_gym.core.reasons import REASONS
from vs_gym.geometry import inv_pose, log_se3

Array = NDArray[np.float64]


class CertificateCheck(NamedTuple):
    """Outcome of :func:`check_certificate`: ``ok``, the steps the path takes, and the first failure (segment,
    step within it, reason) or None."""

    ok: bool
    steps: int
    failure: tuple[int, int, str] | None


def segment_twist(A: Array, B: Array, limits: Array, dt: float, speed_fraction: float = 1.0) -> tuple[Array, int]:
    """``(xi, n)``: the constant twist taking ``A`` to ``B`` in ``n`` steps, ``n`` the fewest with
    ``|xi_i| <= speed_fraction * limit_i`` (at least one step; zero steps for ``A == B``)."""
    d = -log_se3(np.asarray(B, dtype=float) @ inv_pose(np.asarray(A, dtype=float)))  # xi * n * dt
    need = float(np.max(np.abs(d) / (speed_fraction * np.asarray(limits, dtype=float) * dt)))
    if need < 1e-12:
        return np.zeros(6), 0
    n = max(1, math.ceil(need - 1e-9))
    return d / (n * dt), n


def path_poses(waypoints: Any, limits: Array, dt: float, speed_fraction: float = 1.0) -> tuple[Array, Array, Array]:
    """``(poses (K, 4, 4), twists (K, 6), segment (K,))``: every pose the constant-twist path reaches after each
    ``dt`` (the start excluded), the twist of the step that reached it and its segment index."""
    W = [np.asarray(w, dtype=float) for w in waypoints]
    poses, twists, seg = [], [], []
    for i in range(len(W) - 1):
        xi, n = segment_twist(W[i], W[i + 1], limits, dt, speed_fraction)
        C = W[i][None].copy()
        for _ in range(n):
            se3.move(C, xi[None], dt)
            poses.append(C[0].copy())
            twists.append(xi)
            seg.append(i)
    if not poses:
        return np.empty((0, 4, 4)), np.empty((0, 6)), np.empty(0, dtype=np.int64)
    return np.array(poses), np.array(twists), np.array(seg, dtype=np.int64)


def view_codes(core: Any, poses: Array) -> NDArray[np.int64]:
    """The core's reason codes (:mod:`vs_gym.core.reasons`, 0: fine) of poses ``(K, 4, 4)`` seen mid-episode
    (the collision test included)."""
    C = np.ascontiguousarray(poses, dtype=float).reshape(-1, 4, 4)
    n = C.shape[0]
    v = core.view(C, np.zeros((n, core.dim)), np.zeros(n, dtype=bool), quantize=False)
    return np.asarray(v.code).copy()


def check_certificate(core: Any, waypoints: Any, max_steps: int) -> CertificateCheck:
    """Re-check a certificate with the task core ``core`` (the env's ``env.unwrapped.core``): every pose at every
    ``dt`` of the constant-twist path at the core's speed limits, within ``max_steps`` steps (module docstring)."""
    poses, _, seg = path_poses(waypoints, core.limits, core.dt)
    if len(poses) == 0:
        return CertificateCheck(True, 0, None)
    codes = view_codes(core, poses)
    bad = np.flatnonzero(codes != 0)
    if bad.size:
        k = int(bad[0])
        first = int(np.flatnonzero(seg == seg[k])[0])
        return CertificateCheck(False, len(poses), (int(seg[k]), k - first + 1, str(REASONS[int(codes[k])])))
    return CertificateCheck(len(poses) <= max_steps, len(poses), None)


def obstacle_records(obstacles: Any) -> list[dict[str, Any]]:
    """The obstacles as the JSON records a starts file stores (shape, position, size or radius)."""
    out = []
    for ob in obstacles:
        r: dict[str, Any] = {"shape": ob.shape, "position": [float(x) for x in ob.position]}
        if ob.shape == "box":
            r["size"] = [float(x) for x in ob.size]
        else:
            r["radius"] = float(ob.radius)
        out.append(r)
    return out


def _same_obstacle(rec: Any, ob: Any) -> bool:
    if not isinstance(rec, dict) or rec.get("shape") != ob.shape:
        return False
    try:
        if not np.allclose(np.asarray(rec["position"], dtype=float), ob.position, atol=1e-9, rtol=0):
            return False
        if ob.shape == "box":
            return bool(np.allclose(np.asarray(rec["size"], dtype=float), ob.size, atol=1e-9, rtol=0))
        return abs(float(rec["radius"]) - float(ob.radius)) <= 1e-9
    except (KeyError, TypeError, ValueError):
        return False


def validate_starts(path: str | Path, env: Any) -> None:
    """Check an occluded suite's starts file against ``env`` (its env id, robot ``free`` and scenario): the
    obstacles it records are the scenario's, and every start has a certificate (the start first, the goal last)
    that :func:`check_certificate` accepts. ValueError naming the file and the entry otherwise."""
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except (OSError, ValueError) as e:
        raise ValueError(f"starts file {p}: cannot read ({e})") from e
    if not isinstance(data, dict) or not isinstance(data.get("starts"), list):
        raise ValueError(f"starts file {p}: an occluded suite needs {{\"obstacles\": [...], \"starts\": [...]}}")
    u = env.unwrapped
    obs = tuple(u.scenario.obstacles)
    recs = data.get("obstacles")
    if not isinstance(recs, list) or len(recs) != len(obs):
        raise ValueError(f"starts file {p}: obstacles: {0 if not isinstance(recs, list) else len(recs)} recorded, "
                         f"the scenario {u.scenario.name!r} has {len(obs)}")
    for i, (rec, ob) in enumerate(zip(recs, obs)):
        if not _same_obstacle(rec, ob):
            raise ValueError(f"starts file {p}: obstacles[{i}] {rec!r} does not match the scenario "
                             f"{u.scenario.name!r}'s obstacle {obstacle_records([ob])[0]!r}")
    budget = int(u.model.max_episode_steps - u.model.success_hold_steps)
    for i, e in enumerate(data["starts"]):
        where = f"starts file {p}: start {i}"
        cert = e.get("certificate") if isinstance(e, dict) else None
        if not isinstance(cert, list) or len(cert) < 2:
            raise ValueError(f"{where}: no certificate (a list of at least two cTo waypoints)")
        try:
            W = np.asarray(cert, dtype=float)
        except (TypeError, ValueError) as err:
            raise ValueError(f"{where}: certificate is not a list of 4x4 poses ({err})") from err
        if W.ndim != 3 or W.shape[1:] != (4, 4) or not np.all(np.isfinite(W)):
            raise ValueError(f"{where}: certificate is not a list of 4x4 poses")
        if not np.allclose(W[0], np.asarray(e["initial_pose"], dtype=float), atol=1e-9, rtol=0):
            raise ValueError(f"{where}: certificate does not begin at the start's initial_pose")
        goal = np.asarray(e["goal_pose"], dtype=float) if e.get("goal_pose") is not None else u.model.goal_pose
        if not np.allclose(W[-1], goal, atol=1e-9, rtol=0):
            raise ValueError(f"{where}: certificate does not end at the goal pose")
        res = check_certificate(u.core, W, budget)
        if res.failure is not None:
            sg, st, why = res.failure
            raise ValueError(f"{where}: certificate fails at segment {sg} step {st} ({why})")
        if not res.ok:
            raise ValueError(f"{where}: certificate takes {res.steps} steps, more than the {budget} "
                             f"(max_episode_steps - success_hold_steps) an episode leaves")


@functools.lru_cache(maxsize=16)
def _validated(path: str, mtime_ns: int, env_id: str, kwargs: str) -> None:
    import gymnasium as gym

    import vs_gym  # noqa: F401  (registers the ids)

    env = gym.make(env_id, **json.loads(kwargs))
    try:
        validate_starts(path, env)
    finally:
        env.close()


def validate_suite_starts(path: str | Path, env_id: str, env_kwargs: dict[str, Any]) -> None:
    """:func:`validate_starts` for a suite's starts file with a fresh env of ``env_id`` and ``env_kwargs``
    (cached per file version)."""
    p = Path(path)
    _validated(str(p), p.stat().st_mtime_ns, env_id, json.dumps(env_kwargs, sort_keys=True))
