"""Each benchmark tier is tested by its defining property (issue: 'a benchmark tier is tested by its defining
property, not by a count of files'): the hard PointsFace tier separates the NF from IBVS and rotates beyond 90
degrees, the planner-selected tiers need the plan, the occluded tier occludes; plus the scenario machinery they
stand on (``base:`` inheritance, samplers, obstacle validation, the free camera's collision ball)."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import baselines
import vs_gym
from vs_gym.geometry import make_pose
from vs_gym.scenarios import SCENARIO_DIR, ScenarioError, load_scenario

SUITES = Path(__file__).resolve().parent.parent / "agents" / "suites"
ENVS = {"pointsface": "vs_gym/PointsFace-v2", "circlepoint": "vs_gym/CirclePoint-v2",
        "threespheres": "vs_gym/ThreeSpheres-v2"}


def _suite(name: str) -> dict:
    from agents.bench.suites import suite_matrix

    return suite_matrix()[name]


def _starts(name: str) -> list[dict]:
    return json.loads((SUITES / _suite(name)["starts"]).read_text())["starts"]


def _outcomes(env: gym.Env, policy_name: str, resets: list[dict]) -> list[str]:
    policy = baselines.make(policy_name, env)
    out = []
    for kw in resets:
        obs, info = env.reset(**kw)
        policy.reset()
        while True:
            policy.observe_info(info)
            action, _ = policy.predict(obs)
            obs, _, term, trunc, info = env.step(action)
            if term or trunc:
                break
        out.append(info["termination_reason"] or "timeout")
    return out


def test_every_tier_suite_exists_for_every_env_and_robot() -> None:
    from agents.bench.suites import available_suites

    names = set(available_suites())
    for e in ENVS:
        for robot in ("free", "panda"):
            for tier in ("easy", "hard", "occluded"):
                assert f"{e}-{robot}-{tier}" in names
        for tier in ("easy", "hard"):
            assert f"{e}-free-{tier}-rendered" in names


def test_hard_pointsface_rotates_beyond_90_degrees_and_starts_in_v_prime() -> None:
    env = gym.make(ENVS["pointsface"], robot="free", scenario="pointsface-hard")
    angles = [np.degrees(env.reset(seed=1000 + i)[1]["pose_error_rad"]) for i in range(40)]
    assert np.mean(np.array(angles) > 90.0) >= 0.25
    assert max(angles) > 150.0


def test_hard_pointsface_separates_the_nf_from_ibvs_and_potential_9_fails_by_leaving_the_visible_set() -> None:
    env = gym.make(ENVS["pointsface"], robot="free", scenario="pointsface-hard")
    resets = [{"seed": 1000 + i} for i in range(16)]
    nf = _outcomes(env, "nf", resets)
    ibvs = _outcomes(env, "ibvs", resets)
    assert nf.count("success") >= 15
    assert ibvs.count("success") <= nf.count("success") - 3  # >= 10 points below the NF on this subset
    assert {"fov", "self_occlusion"} & set(ibvs)  # IBVS fails by leaving the visible set, not by time


@pytest.mark.parametrize("env_short", ["circlepoint", "threespheres"])
def test_planner_selected_hard_tier_needs_the_plan(env_short: str) -> None:
    starts = _starts(f"{env_short}-free-hard")
    assert len(starts) == 50 and starts[0]["source"] == "paper"
    assert np.mean([s["b0_leaves_image"] for s in starts]) >= 0.4
    assert np.mean([s["certified"] for s in starts]) >= 0.9
    env = gym.make(ENVS[env_short], robot="free")
    resets = [{"seed": s["seed"], "options": {"initial_pose": np.array(s["initial_pose"])}} for s in starts[:8]]
    planned = _outcomes(env, "planned-ibvs", resets)
    assert planned.count("success") >= 7 and "fov" not in planned


def test_recorded_plan_figures_match_a_fresh_plan() -> None:
    from benchmarks.select_hard_starts import plan_figures

    env = gym.make(ENVS["circlepoint"], robot="free")
    for s in _starts("circlepoint-free-hard")[:3]:
        fig = plan_figures(env, np.array(s["initial_pose"]))
        assert fig["b0_leaves_image"] == s["b0_leaves_image"] and fig["certified"] == s["certified"]
        assert fig["g_star_b0"] == pytest.approx(s["g_star_b0"], rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("env_short", list(ENVS))
def test_occluded_tier_v2_separates_the_visibility_planner_from_plain_ibvs(env_short: str) -> None:
    """On the first 10 starts of <env>-free-occluded (docs/visibility-planner.md, 'Tier'): the planner succeeds on
    >= 9 without an occlusion ending; IBVS ends in occlusion on >= 3 and succeeds >= 3 fewer times."""
    starts = _starts(f"{env_short}-free-occluded")
    assert len(starts) == 50 and all("certificate" in s for s in starts)
    env = gym.make(ENVS[env_short], robot="free", scenario=f"{env_short}-occluded")
    resets = [{"seed": 1000 + i, "options": {"initial_pose": np.array(s["initial_pose"])}}
              for i, s in enumerate(starts[:10])]
    planner = _outcomes(env, "visibility-planner", resets)
    ibvs = _outcomes(env, "ibvs", resets)
    assert planner.count("success") >= 9 and "occlusion" not in planner
    assert ibvs.count("occlusion") >= 3 and ibvs.count("success") <= planner.count("success") - 3


def test_scenario_inheritance_replaces_top_level_keys_and_keeps_the_rest() -> None:
    base, hard = load_scenario("pointsface"), load_scenario("pointsface-hard")
    assert hard.base == "pointsface" and hard.name == "pointsface-hard"
    assert np.array_equal(hard.goal_pose, base.goal_pose) and hard.camera == base.camera
    assert np.array_equal(hard.target.points, base.target.points)
    assert hard.success_hold_steps == base.success_hold_steps and hard.dt == base.dt
    assert hard.init_translation is None and base.init_translation is not None


def _child(tmp_path: Path, text: str, name: str = "child.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_inheritance_cycles_and_bad_bases_are_refused(tmp_path: Path) -> None:
    _child(tmp_path, "name: a\nbase: b.yaml\n", "a.yaml")
    _child(tmp_path, "name: b\nbase: a.yaml\n", "b.yaml")
    with pytest.raises(ScenarioError, match="cycle"):
        load_scenario(tmp_path / "a.yaml")
    with pytest.raises(ScenarioError, match="unknown scenario"):
        load_scenario(_child(tmp_path, "name: c\nbase: nope\n"))
    with pytest.raises(ScenarioError, match="base"):
        load_scenario(_child(tmp_path, "name: c\nbase: 3\n"))


@pytest.mark.parametrize("obstacle, key, match", [
    ("{shape: box, position: [0.0, 0.0, -0.01], size: [0.02, 0.02, 0.02]}", "obstacles[0]", "overlaps the target"),
    ("{shape: box, position: [0.0, 0.0, -0.2], size: [0.06, 0.06, 0.02]}", "obstacles[0]", "goal view"),
    ("{shape: box, position: [0.3, 0.0, -0.2], size: [0.02, -0.02, 0.02]}", "obstacles[0].size", "> 0"),
    ("{shape: box, position: [0.3, 0.0, -0.2], size: [0.02, .nan, 0.02]}", "obstacles[0].size", "finite"),
    ("{shape: sphere, position: [0.3, 0.0, -0.2], radius: -1}", "obstacles[0].radius", "> 0"),
    ("{shape: cone, position: [0.3, 0.0, -0.2]}", "obstacles[0].shape", "box"),
    ("{shape: box, position: [0.3, 0.0, -0.2], size: [1, 1, 1], colour: red}", "obstacles[0].colour", "unknown"),
])
def test_bad_obstacles_are_refused_naming_the_key(tmp_path: Path, obstacle: str, key: str, match: str) -> None:
    p = _child(tmp_path, f"name: c\nbase: {SCENARIO_DIR / 'pointsface.yaml'}\nobstacles:\n  - {obstacle}\n")
    with pytest.raises(ScenarioError, match=match) as e:
        load_scenario(p)
    assert repr(key) in str(e.value)


@pytest.mark.parametrize("initial, key", [
    ("{sampler: nope}", "initial.sampler"),
    ("{sampler: visible_set}", "initial.depth"),
    ("{sampler: visible_set, depth: [0.4, 0.2]}", "initial.depth"),
    ("{sampler: visible_set, depth: [0.2, 0.4], max_rotation_deg: 200}", "initial.max_rotation_deg"),
    ("{sampler: visible_set, depth: [0.2, 0.4], translation: [[0, 1], [0, 1], [0, 1]]}", "initial.translation"),
    ("{rpy: [[0, 0], [0, 0], [0, 0]]}", "initial.translation"),
])
def test_bad_samplers_are_refused_naming_the_key(tmp_path: Path, initial: str, key: str) -> None:
    p = _child(tmp_path, f"name: c\nbase: {SCENARIO_DIR / 'pointsface.yaml'}\ninitial: {initial}\n")
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    assert repr(key) in str(e.value)


def _look_at_target(c_o: np.ndarray) -> np.ndarray:
    """``cTo`` of a camera at ``c_o`` (target frame) whose optical axis points at the target origin."""
    z = -c_o / np.linalg.norm(c_o)
    x = np.array([1.0, 0.0, 0.0]) - z[0] * z  # the target's x axis, made orthogonal to the optical axis
    x /= np.linalg.norm(x)
    oRc = np.column_stack([x, np.cross(z, x), z])
    return make_pose(oRc.T, -oRc.T @ c_o)


def test_free_camera_collides_with_the_cube_instead_of_flying_through_it() -> None:
    env = gym.make(ENVS["pointsface"], robot="free", scenario="pointsface-occluded")
    u = env.unwrapped
    cube = u.scenario.obstacles[0]  # 2 cm cube between camera and target (target frame)
    c0 = cube.position + np.array([0.0, 0.05, 0.0])  # beside the cube, at its depth, looking at the target
    start = _look_at_target(c0)
    env.reset(seed=0, options={"initial_pose": start})
    speed = 0.1  # m/s along -y (target frame), 5 mm per step
    v_cam = start[:3, :3] @ np.array([0.0, -speed, 0.0])
    a = u.twist_to_action(np.concatenate([v_cam, np.zeros(3)])).astype(np.float32)
    reason, k = None, 0
    while reason is None and k < 40:
        _, _, _, _, info = env.step(a)
        k += 1
        reason = info["termination_reason"]
    assert reason == "collision"
    y = c0[1] - speed * u.model.dt * k  # the camera centre when it stopped
    near_face = cube.position[1] + 0.5 * cube.size[1]
    assert y - u.scenario.camera_radius < near_face <= y + speed * u.model.dt - u.scenario.camera_radius
    with pytest.raises(ValueError, match="collides"):  # a start inside the camera ball's reach is refused
        env.reset(seed=0, options={"initial_pose": _look_at_target(cube.position + np.array([0.0, 0.5 * cube.size[1]
                                                                                              + 0.01, 0.0]))})


def test_samplers_are_deterministic_per_seed() -> None:
    env = gym.make(ENVS["pointsface"], robot="free", scenario="pointsface-hard")
    a = [env.reset(seed=7)[1]["target_pose_cam"] for _ in range(2)]
    assert np.array_equal(a[0], a[1])


def test_all_shipped_scenarios_load() -> None:
    for name in vs_gym.scenarios.available_scenarios():
        load_scenario(name)


def test_panda_occluded_suites_are_marked_uncertified_in_the_tables():
    """The free occluded suites carry checked certificates; the Panda's seeded ones do not, and the leaderboard's
    column heads and the suites' descriptions say so."""
    from agents.bench.leaderboard import _tier_label
    from agents.bench.suites import load_suite

    for env in ("pointsface", "circlepoint", "threespheres"):
        free, panda = load_suite(f"{env}-free-occluded"), load_suite(f"{env}-panda-occluded")
        assert free.certified is True and _tier_label(free) == "occluded"
        assert panda.certified is False and _tier_label(panda) == "occluded (uncertified)"
        assert "uncertified" in panda.description
        assert load_suite(f"{env}-free-easy").certified is None


@pytest.mark.parametrize("env_short", ["pointsface", "threespheres"])
def test_robust_tier_is_won_by_noise_aware_gains_and_lost_by_the_plain_ones(env_short: str) -> None:
    """The robust tier's point: its gaps (noise, latency, calibration, dropout) defeat IBVS at its plain gain without
    the settle schedule (the noise turned into motion fails the settle test), and its robust-tier gains (the settle
    gain schedule, tuned on the tuning seeds) win it; on the suite's first 10 starts."""
    from agents.bench.episodes import evaluate_policy
    from agents.bench.suites import load_suite, with_episodes

    suite = with_episodes(load_suite(f"{env_short}-free-robust"), 10)
    robust = evaluate_policy(suite, "ibvs")  # the suite's tier: the robust gains
    assert robust["tuned_gains"].get("settle_scale", 1) < 1
    plain = evaluate_policy(suite, "ibvs", policy_kwargs={**baselines.tuned_gains("ibvs", suite.env_id, "free"),
                                                          "settle_px": None, "settle_scale": 1.0})
    assert robust["summary"]["success_pct"] >= 80.0
    assert plain["summary"]["success_pct"] <= 20.0
