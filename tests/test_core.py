"""The task core (vs_gym.core) as mathematics: its kernels against independent computations on many random poses,
and the properties the single env and the batch rely on (same results whatever the thread count)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import scipy.spatial.transform

import vs_gym  # noqa: F401 (registers the ids)
from vs_gym.core import se3, starts, task
from vs_gym.core import view as core_view
from vs_gym.core.reasons import CODE, REASONS, TERMINATION_REASONS
from vs_gym.core.task import MIN_ROWS_PER_THREAD, TaskCore, core_threads, obstacle_arrays
from vs_gym.env import OBS_BOUND, VisualServoEnv
from vs_gym.features.pointset import PointsFeature
from vs_gym.geometry import exp_se3, pose_distance, skew

SCENARIOS = ("pointsface", "circlepoint", "threespheres", "pointsface-occluded", "circlepoint-occluded",
             "threespheres-occluded", "pointsface-hard")


def _poses_near_goal(env: VisualServoEnv, n: int, rng: np.random.Generator, scale: float = 0.08) -> np.ndarray:
    """Random poses around the goal (rotations and translations of a few cm / degrees, some far off)."""
    G = env.model.goal_pose
    xi = rng.normal(size=(n, 6)) * scale * rng.uniform(0.2, 3.0, size=(n, 1))
    return np.ascontiguousarray(np.stack([exp_se3(x) @ G for x in xi]))


def _core(env: VisualServoEnv) -> TaskCore:
    return env.core


@pytest.mark.parametrize("name", SCENARIOS)
def test_features_and_keypoints_equal_the_numpy_projection(name: str) -> None:
    env = VisualServoEnv(scenario=name, robot="free")
    rng = np.random.default_rng(1)
    cTo = _poses_near_goal(env, 1500, rng)
    v = env.core.view(cTo, np.zeros((len(cTo), env.features.dim)), np.ones(len(cTo), dtype=bool), quantize=False)
    front = v.margin_px > -np.inf
    ref = env.features.project(cTo)  # numpy (features/batch.py), written independently of the kernels
    assert front.mean() > 0.5
    np.testing.assert_allclose(v.s_true[front], ref[front], rtol=1e-11, atol=1e-13)
    np.testing.assert_allclose(v.kp_true[front], env.features.keypoints(v.s_true[front]), rtol=1e-12, atol=1e-14)
    depth_ok = np.asarray(env.features.min_depth(cTo)) > env.camera.near
    assert np.array_equal(front, depth_ok)


@pytest.mark.parametrize("name", SCENARIOS)
def test_codes_follow_their_definitions(name: str) -> None:
    """Each code against its own definition, computed here without the kernels: FOV margin from the pixel
    key points, facing, mutual occlusion (spheres: overlapping discs sampled), obstacles sampled along each line of
    sight, the camera ball's distance to each obstacle."""
    env = VisualServoEnv(scenario=name, robot="free")
    sc, cam, feats = env.scenario, env.camera, env.features
    rng = np.random.default_rng(2)
    cTo = _poses_near_goal(env, 600, rng, 0.12)
    v = env.core.view(cTo, np.zeros((len(cTo), feats.dim)), np.zeros(len(cTo), dtype=bool), quantize=False)
    t = np.linspace(1e-6, 1.0 - 1e-6, 4001)
    checked = 0
    for i, C in enumerate(cTo):
        code = int(v.code[i])
        eye = -C[:3, :3].T @ C[:3, 3]
        collide = any(ob.distance(eye) < sc.camera_radius for ob in sc.obstacles)
        if collide:
            assert REASONS[code] == "collision"
            continue
        if not v.margin_px[i] > -np.inf:
            assert REASONS[code] == "fov"
            continue
        uv = cam.to_pixels(feats.keypoints(v.s_true[i]))
        margin = float(np.min(np.minimum(
            np.minimum(uv[:, 0] - (-0.5), cam.width - 0.5 - uv[:, 0]),
            np.minimum(uv[:, 1] - (-0.5), cam.height - 0.5 - uv[:, 1]))))
        assert v.margin_px[i] == pytest.approx(margin, abs=1e-6)
        if margin < sc.fov_margin_px - 1e-6:
            assert REASONS[code] == "fov"
            continue
        if margin < sc.fov_margin_px + 1e-6 or not feats.facing(C):
            continue
        hidden = bool(feats.mutual_occlusion(C))
        for p in feats.occlusion_samples(C):
            seg = eye + t[:, None] * (p - eye)
            hidden |= any(bool(np.any(ob.distance(seg) <= 0.0)) for ob in sc.obstacles)
        if hidden or isinstance(feats, PointsFeature):
            assert (REASONS[code] == "occlusion") == hidden, (i, code)
        else:  # outlines: an obstacle may hide an arc between the samples (exact: tests/test_exact_occlusion.py)
            assert REASONS[code] in (None, "occlusion"), (i, code)
        checked += 1
    assert checked > 50


def test_segment_tests_against_sampled_segments() -> None:
    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 1.0, 20001)[1:-1]
    disagreements = 0
    for _ in range(400):
        p0, p1 = rng.uniform(-1, 1, 3), rng.uniform(-1, 1, 3)
        box = np.concatenate([rng.uniform(-0.5, 0.5, 3), rng.uniform(0.05, 0.4, 3)])
        ball = np.concatenate([rng.uniform(-0.5, 0.5, 3), rng.uniform(0.05, 0.4, 1)])
        seg = p0 + t[:, None] * (p1 - p0)
        in_box = np.all(np.abs(seg - box[:3]) < box[3:], axis=1).any()
        in_ball = (np.linalg.norm(seg - ball[:3], axis=1) < ball[3]).any()
        disagreements += core_view.hits_box(*p0, p1, box) != in_box
        disagreements += core_view.hits_ball(*p0, p1, ball) != in_ball
    assert disagreements <= 2  # only grazing segments, thinner than the sampling step


def test_pose_update_is_the_matrix_exponential() -> None:
    rng = np.random.default_rng(4)
    C = np.ascontiguousarray(np.stack([exp_se3(x) for x in rng.normal(size=(200, 6))]))
    xi = rng.normal(size=(200, 6)) * rng.choice([1e-7, 1e-3, 1.0], size=(200, 1))
    moved = C.copy()
    se3.move(moved, xi, 0.05)
    for k in range(200):
        X = np.zeros((4, 4))
        X[:3, :3], X[:3, 3] = skew(-xi[k, 3:] * 0.05), -xi[k, :3] * 0.05
        np.testing.assert_allclose(moved[k], scipy.linalg.expm(X) @ C[k], atol=1e-12)


def test_pose_error_is_the_distance_between_the_cameras() -> None:
    rng = np.random.default_rng(5)
    G = exp_se3(rng.normal(size=6))
    core_center, core_R = -(G[:3, :3].T @ G[:3, 3]), np.ascontiguousarray(G[:3, :3])
    for x in rng.normal(size=(100, 6)):
        C = np.ascontiguousarray(exp_se3(x) @ G)
        m, rad = se3.pose_error_row(C, core_center, core_R)
        inv = np.linalg.inv
        d, a = pose_distance(inv(C), inv(G))  # camera poses in the target frame
        assert m == pytest.approx(d, abs=1e-12)
        assert rad == pytest.approx(a, abs=1e-7)


@pytest.mark.parametrize("name", ["pointsface", "threespheres-occluded", "circlepoint-occluded"])
def test_results_do_not_depend_on_the_thread_count(name: str) -> None:
    env = VisualServoEnv(scenario=name, robot="free")
    rng = np.random.default_rng(6)
    n = 4 * MIN_ROWS_PER_THREAD + 37
    cTo = _poses_near_goal(env, n, rng)
    a = rng.uniform(-1, 1, (n, 6))
    runs = []
    for threads, share in ((1, None), (2, None), (3, None), (2, 0.25), (2, 0.75), (3, 0.8)):
        env.core.threads = threads
        if share is not None:  # the calling thread's share of the rows, as run_rows adapts it, forced
            for key in [key for key in task._SHARE if key[1] == threads]:
                task._SHARE[key] = share
        C = cTo.copy()
        env.core.move(C, a)
        init = np.zeros(n, dtype=bool)
        v = env.core.view(C, np.zeros((n, env.features.dim)), init)
        hold = np.arange(n) % 12
        anchor = cTo.copy()
        anchor[::3, 0, 3] += 0.01  # some holds unsettled
        o = env.core.outcome(C, v, init, hold, anchor)
        runs.append((C, *v, *o, hold, anchor))
    assert task._SHARE, "the batch ran on one thread only"
    for fields in zip(*runs):
        assert all(np.array_equal(fields[0], x, equal_nan=True) for x in fields[1:])


def test_core_threads_setting(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("VS_GYM_CORE_THREADS", "3")
    assert core_threads() == 3
    monkeypatch.setenv("VS_GYM_CORE_THREADS", "0")
    with pytest.raises(ValueError, match="VS_GYM_CORE_THREADS"):
        core_threads()


def test_goal_offset_starts_equal_the_scalar_map() -> None:
    """The compiled map from uniforms to candidates gives the scalar loop's poses, bit for bit."""
    env = VisualServoEnv(scenario="pointsface", robot="free")
    sm, G = env.scenario.sampler, env.model.goal_pose
    for seed in range(20):
        u = np.random.default_rng(seed).random((sm.batch, 6))
        out = np.empty((sm.batch, 4, 4))
        starts.goal_offset_poses(u, sm.core_params(env.camera), G, out)
        assert np.array_equal(out, sm.candidates(np.random.default_rng(seed), G, env.camera))


def test_compiled_draws_are_numpys_draws() -> None:
    """``draw_uniforms`` (a bit generator's ``next_double`` by address, through a ``GeneratorTable``) gives each
    generator's ``Generator.random(out=row)`` values, bit for bit, and leaves every generator in numpy's state after
    them, whatever the rows' order and repeats; a row outside the table or without a generator is refused."""
    table = starts.GeneratorTable(8)
    for s in range(7):
        table[s] = np.random.default_rng(s)
    twins = [np.random.default_rng(s) for s in range(7)]
    rows = np.array([3, 0, 6, 3, 1], dtype=np.int64)
    out = np.empty((len(rows), 5))
    table.draw(rows, out)
    expected = np.empty_like(out)
    for k, r in enumerate(rows):
        twins[r].random(out=expected[k])
    assert np.array_equal(out, expected)
    assert [table[i].bit_generator.state for i in range(7)] == [g.bit_generator.state for g in twins]
    assert [table[i].random() for i in range(7)] == [g.random() for g in twins]
    for bad in ([7], [8], [-1]):  # 7: no generator yet; 8, -1: outside the table
        with pytest.raises(ValueError, match="must hold generators"):
            table.draw(np.array(bad), np.empty((1, 5)))
    with pytest.raises(ValueError, match="float64"):
        table.draw(rows, np.empty((len(rows), 5), dtype=np.float32))
    with pytest.raises(TypeError, match="numpy Generator"):
        table[7] = np.random.PCG64(0)  # type: ignore[assignment]


@pytest.mark.parametrize("reward_type", ["dense", "sparse"])
def test_reward_and_hold_follow_compute_reward(reward_type: str) -> None:
    env = VisualServoEnv(scenario="circlepoint", robot="free", reward_type=reward_type)
    obs, _ = env.reset(seed=0)
    hold = 0
    for _ in range(60):
        obs, r, term, _, info = env.step(np.clip(np.random.default_rng(7).normal(size=6) * 0.02, -1, 1))
        expect = float(env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info))
        assert r == expect
        inside = info["termination_reason"] in (None, "success") and info["feature_error_px"] < 2.0
        hold = hold + 1 if inside else 0
        assert info["hold_steps"] == hold
        if term:
            break


def test_reasons_are_spelled_once() -> None:
    import vs_gym.env
    import vs_gym.vector_env

    assert vs_gym.env.TERMINATION_REASONS is TERMINATION_REASONS
    assert vs_gym.vector_env.REASONS is REASONS
    assert [CODE[r] for r in REASONS] == list(range(len(REASONS)))


def test_observation_clipped_at_a_terminal_view() -> None:
    s32, s_obs = np.empty(3, dtype=np.float32), np.empty(3)
    s = np.array([0.1, 50.0, np.nan])
    assert core_view.observe_row(s, s, False, CODE["fov"], OBS_BOUND, s32, s_obs)
    assert s32.tolist() == [np.float32(0.1), OBS_BOUND, 0.0]
    inside = np.array([np.float64(np.float32(0.1))])  # float32-exact, inside the bound: nothing is altered
    assert not core_view.observe_row(inside, inside, False, 0, OBS_BOUND, s32[:1], s_obs[:1]) and s_obs[0] == inside[0]


def test_obstacle_arrays_layout() -> None:
    env = VisualServoEnv(scenario="pointsface-occluded", robot="free")
    boxes, balls = obstacle_arrays(env.scenario.obstacles)
    assert boxes.shape[1] == 6 and balls.shape[1] == 4 and len(boxes) + len(balls) == len(env.scenario.obstacles)


def _shoemake(u1: np.ndarray, u2: np.ndarray, u3: np.ndarray) -> np.ndarray:
    """Shoemake's uniform rotations from three uniforms, via the quaternion (independent of the kernel)."""
    a, b = np.sqrt(1.0 - u1), np.sqrt(u1)
    q = np.stack([a * np.sin(2 * np.pi * u2), a * np.cos(2 * np.pi * u2), b * np.sin(2 * np.pi * u3),
                  b * np.cos(2 * np.pi * u3)], -1)  # (w, x, y, z)
    return scipy.spatial.transform.Rotation.from_quat(q[..., [1, 2, 3, 0]]).as_matrix()


def test_visible_set_starts_follow_their_definition() -> None:
    env = VisualServoEnv(scenario="pointsface-hard", robot="free")
    sm, cam, G = env.scenario.sampler, env.camera, env.model.goal_pose
    c = np.random.default_rng(8).random((500, 6))
    poses, ok = sm.poses_from(c, G, cam)
    Q = _shoemake(c[:, 3], c[:, 4], c[:, 5])
    np.testing.assert_allclose(poses[:, :3, :3], np.swapaxes(Q, -1, -2) @ G[:3, :3], atol=1e-12)
    uv = cam.project(poses[:, :3, 3])
    np.testing.assert_allclose(uv[:, 0], sm.border_px + c[:, 0] * (cam.width - 2 * sm.border_px) - 0.5, atol=1e-9)
    np.testing.assert_allclose(poses[:, 2, 3], sm.depth[0] + c[:, 2] * (sm.depth[1] - sm.depth[0]), atol=1e-12)
    angle = np.linalg.norm(scipy.spatial.transform.Rotation.from_matrix(Q).as_rotvec(), axis=-1)
    decided = np.abs(angle - sm.max_rotation) > 1e-9
    assert np.array_equal(ok[decided], (angle <= sm.max_rotation)[decided])


def test_a_changed_core_source_empties_the_kernel_cache(tmp_path) -> None:
    """numba keys a cached kernel on its own file only: an edit of a module it inlines must drop the cache."""
    from vs_gym.core.jit import drop_stale_cache

    (tmp_path / "a.py").write_text("x = 1\n")
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    drop_stale_cache(tmp_path)  # first use: stamp written
    (cache / "a.k-1.py311.nbi").write_text("index")
    (cache / "a.k-1.py311.1.nbc").write_text("code")
    drop_stale_cache(tmp_path)  # sources unchanged: the cache stays
    assert len(list(cache.glob("*.nb?"))) == 2
    (tmp_path / "b.py").write_text("y = 2\n")  # another core module changed
    drop_stale_cache(tmp_path)
    assert not list(cache.glob("*.nb?")) and (cache / "vs_gym_core.stamp").is_file()


def _rule_starts(env: VisualServoEnv, gens: list[np.random.Generator], margin: float,
                 max_tries: int) -> tuple[np.ndarray, np.ndarray]:
    """The sampling rule in plain Python (vs_gym.core.starts): per generator, one sampler call's candidates at a
    time, the first valid one that TaskCore.accept accepts; failure after max_tries valid candidates."""
    sm, G = env.scenario.sampler, env.model.goal_pose
    out, found = np.tile(np.eye(4), (len(gens), 1, 1)), np.zeros(len(gens), dtype=bool)
    for r, g in enumerate(gens):
        tries = 0
        while not found[r] and tries < max_tries:
            cand, valid = sm.poses_from(sm.draw_batch([g])[0], G, env.camera)
            ok = env.core.accept(cand, margin, env.start_cone) & valid
            if ok.any():
                out[r], found[r] = cand[ok.argmax()], True
            tries += int(valid.sum())
    return out, found


@pytest.mark.parametrize("scenario", ["pointsface", "pointsface-hard", "circlepoint", "circlepoint-hard",
                                      "threespheres", "threespheres-hard", "pointsface-occluded"])
@pytest.mark.parametrize("margin, max_tries", [(None, 256), (60.0, 8)])
def test_compiled_start_sampling_follows_the_rule(scenario: str, margin: float | None, max_tries: int,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """TaskCore.sample (one compiled call, rows on threads) gives each row the start of the plain-Python rule,
    fails the same rows, and leaves every generator in the rule's state, for both candidate maps, every target kind,
    obstacles, a strict margin that makes rows fail, and any split of the rows between threads."""
    env = VisualServoEnv(scenario=scenario, robot="free")
    sm = env.scenario.sampler
    margin = sm.min_margin_px if margin is None else margin
    n = 2 * MIN_ROWS_PER_THREAD + 7
    seeds = list(range(100, 100 + n))
    want, want_found = _rule_starts(env, [np.random.default_rng(s) for s in seeds], margin, max_tries)
    for threads, share in ((1, None), (2, 0.25), (2, 0.8)):
        table = starts.GeneratorTable(n + 1)
        for i, s in enumerate(seeds):
            table[i] = np.random.default_rng(s)
        rows = np.arange(n)[::-1].copy()  # any order of distinct rows
        core = env.core
        monkeypatch.setattr(core, "threads", threads)
        if share is not None:
            monkeypatch.setitem(task._SHARE, (type(env.scenario.target.features).core_sample, threads), share)
        got, found = core.sample(*table.addresses(rows), core.sampling(sm, env.model.goal_pose, margin, env.start_cone),
                                 max_tries)
        assert np.array_equal(found, want_found[rows]) and np.array_equal(got, want[rows])
        twins = [np.random.default_rng(s) for s in seeds]
        _rule_starts(env, twins, margin, max_tries)
        assert all(table[i].bit_generator.state == twins[i].bit_generator.state for i in range(n))
    if margin > sm.min_margin_px:
        assert 0 < want_found.sum() < n  # the strict margin makes some rows fail
