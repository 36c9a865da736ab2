"""Evaluation suites with explicit starts, replayable episode records, and the evaluate/compare CLI's errors."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml

import baselines
import vs_gym
from agents import cli
from agents.bench.episodes import evaluate_policy, make_policy, policy_label, run_episode
from agents.bench.metrics import EPISODE_FIELDS, EPISODE_TIMING_FIELDS
from agents.bench.suites import (
    Suite,
    available_suites,
    load_suite,
    make_suite_env,
    suite_starts,
    with_episodes,
)
from agents.seeds import RANGES, SUITE, TUNING, VALIDATION, check_seed_range
from vs_gym.scenarios import ScenarioError

ENV = "vs_gym/PointsFace-v2"


def seeded(episodes=3, seed=1000, env_id=ENV):
    return Suite(name="tiny", env_id=env_id, env_kwargs={"robot": "free"}, seed=seed, episodes=episodes)


def no_time(eps):
    return [{k: v for k, v in e.items() if k not in EPISODE_TIMING_FIELDS} for e in eps]


def write_suite(tmp_path, **body):
    p = tmp_path / "s.yaml"
    p.write_text(yaml.safe_dump({"env_id": ENV, "env_kwargs": {"robot": "free"}, "seed": 1000, **body}))
    return p


# ------------------------------------------------------------------------------------------------ explicit starts
@pytest.mark.parametrize("fmt", ["json", "json-dicts", "npz"])
def test_explicit_start_suite_equals_the_seeded_suite_it_was_made_from(tmp_path, fmt):
    base = seeded(3)
    poses = suite_starts(base)
    if fmt == "json":
        (tmp_path / "starts.json").write_text(json.dumps([p.tolist() for p in poses]))
    elif fmt == "json-dicts":
        (tmp_path / "starts.json").write_text(json.dumps({"starts": [{"initial_pose": p.tolist()} for p in poses]}))
    else:
        np.savez(tmp_path / "starts.npz", initial_pose=np.stack(poses))
    name = "starts.npz" if fmt == "npz" else "starts.json"
    suite = load_suite(write_suite(tmp_path, name="explicit", starts=name))
    assert suite.episodes == 3 and suite.starts.endswith(name)
    assert all(np.array_equal(a, b) for a, b in zip(suite_starts(suite), poses))
    a, b = evaluate_policy(suite, "ibvs")["episodes"], evaluate_policy(base, "ibvs")["episodes"]
    assert no_time(a) == no_time(b)
    assert with_episodes(suite, 2).episodes == 2 and len(suite_starts(with_episodes(suite, 2))) == 2


def test_explicit_goal_poses_reach_the_env(tmp_path):
    env = gym.make(ENV, robot="free")
    goal = env.unwrapped.model.goal_pose.copy()
    env.close()
    goal[2, 3] += 0.02  # 2 cm further from the target than the scenario's goal
    poses = suite_starts(seeded(2))
    np.savez(tmp_path / "g.npz", initial_pose=np.stack(poses), goal_pose=goal)
    suite = load_suite(write_suite(tmp_path, starts="g.npz", episodes=2))
    res = evaluate_policy(suite, "ibvs")
    for e in res["episodes"]:
        assert np.allclose(e["goal_pose"], goal)
        if e["success"]:
            assert e["final_pose_error_m"] < 0.01


@pytest.mark.parametrize("body, exc, match", [
    ({"starts": "missing.json"}, FileNotFoundError, "missing.json"),
    ({"starts": "bad.json"}, ValueError, r"bad.json: start 1 initial_pose: expected a finite 4x4"),
    ({"starts": "skew.json"}, ValueError, r"skew.json: start 0 initial_pose: not a rigid transform"),
    ({"starts": "bad.json", "episodes": 5}, ValueError, "start 1"),
    ({"starts": "ok.json", "episodes": 5}, ValueError, "exceeds the 1 starts"),
    ({"start": "ok.json"}, ValueError, r"unknown key\(s\) \['start'\]"),
    ({"name": "../../escape"}, ValueError, "plain file name"),
    ({"tier": "impossible"}, ValueError, "tier"),
    ({"env_kwargs": {"robot": "free", "scenario": "nope"}}, ScenarioError, "env_kwargs.scenario"),
])
def test_malformed_explicit_suites_name_the_key_or_file(tmp_path, body, exc, match):
    eye = np.eye(4)
    eye[2, 3] = 0.3
    (tmp_path / "ok.json").write_text(json.dumps([eye.tolist()]))
    (tmp_path / "bad.json").write_text(json.dumps([eye.tolist(), [[1, 2], [3, 4]]]))
    skew = eye.copy()
    skew[0, 1] = 0.5
    (tmp_path / "skew.json").write_text(json.dumps([skew.tolist()]))
    with pytest.raises(exc, match=match):
        load_suite(write_suite(tmp_path, **body))


def test_scenario_kwarg_and_tier_names():
    s = Suite(name="pointsface-free-hard", env_id=ENV)
    assert s.tier_name == "hard" and Suite(name="pointsface-free-easy", env_id=ENV).tier_name == "easy"
    assert load_suite("pointsface-free-easy-rendered").tier_name == "rendered"


def test_unknown_suite_lists_the_shipped_ones():
    with pytest.raises(FileNotFoundError, match="pointsface-free-easy"):
        load_suite("no-such-suite")
    assert "pointsface-free-easy" in available_suites()


def test_policy_labels_never_leave_the_output_folder():
    for spec in ("../../x.zip", "runs/../../model.zip", "..", "/abs/p.zip"):
        lab = policy_label(spec)
        assert "/" not in lab and ".." not in lab and not lab.startswith(".")


# ------------------------------------------------------------------------------------------------ records
def test_records_carry_pose_errors_time_to_success_and_replay(tmp_path):
    suite = seeded(3)
    res = evaluate_policy(suite, "ibvs")
    env = make_suite_env(suite)
    dt = env.unwrapped.model.dt
    try:
        for e in res["episodes"]:
            assert set(EPISODE_FIELDS) - {"goal_pose", "policy_info"} <= set(e)
            assert np.array(e["initial_pose"]).shape == (4, 4)
            if e["success"]:
                assert e["time_to_success_s"] == pytest.approx(e["steps"] * dt)
                assert e["final_pose_error_m"] < 0.01 and e["final_pose_error_rad"] < 0.05
            else:
                assert e["time_to_success_s"] is None
        # replay every episode from its record (through JSON, as a user would)
        recs = json.loads(json.dumps(res["episodes"]))
        policy = make_policy("ibvs", env, ENV)
        for rec in recs:
            m, _ = run_episode(env, policy, np.array(rec["initial_pose"]), rec["seed"])
            assert (m["outcome"], m["steps"], m["final_error_px"]) == (rec["outcome"], rec["steps"],
                                                                       rec["final_error_px"])
    finally:
        env.close()
    s = res["summary"]
    assert {"median_time_to_success_s", "median_final_pose_error_mm", "median_final_pose_error_deg"} <= set(s)


def test_planned_ibvs_records_its_plan():
    res = evaluate_policy(seeded(1, seed=2000, env_id="vs_gym/CirclePoint-v2"), "planned-ibvs")
    info = res["episodes"][0]["policy_info"]
    assert set(info) == {"g_star_b0", "g_star", "certified", "b"} and len(info["b"]) == 4
    assert isinstance(info["certified"], bool)
    assert "policy_info" not in evaluate_policy(seeded(1), "ibvs")["episodes"][0]


# ------------------------------------------------------------------------------------------------ CLI
@pytest.mark.parametrize("extra, match", [
    (["--episodes", "0"], "--episodes must be a positive integer"),
    (["--episodes", "-1"], "--episodes must be a positive integer"),
    (["--seed", "-1"], "--seed must be a non-negative integer"),
    (["--policy", "nope"], "unknown policy 'nope'"),
])
def test_bad_evaluate_arguments_are_clean_errors_that_write_nothing(tmp_path, capsys, extra, match):
    out = tmp_path / "out"
    args = ["evaluate", "--env", ENV, "--policy", "ibvs", "--episodes", "1", "--out", str(out), *extra]
    assert cli.main(args) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err
    assert not out.exists()


def test_evaluate_default_output_and_no_silent_overwrite(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    args = ["evaluate", "--suite", "pointsface-free-easy", "--policy", "ibvs", "--episodes", "2"]
    assert cli.main(args) == 0
    jpath = tmp_path / "results" / "pointsface-free-easy" / "ibvs.json"
    body = json.loads(jpath.read_text())
    assert len(body["episodes"]) == 2 and body["suite"]["episodes"] == 2
    assert sorted(p.name for p in jpath.parent.iterdir()) == ["ibvs.csv", "ibvs.json"]  # no temp files left
    before = jpath.read_text()
    assert cli.main([*args[:-1], "1"]) == 2 and "--overwrite" in capsys.readouterr().err
    assert jpath.read_text() == before
    assert cli.main([*args[:-1], "1", "--overwrite"]) == 0
    assert len(json.loads(jpath.read_text())["episodes"]) == 1
    # a second policy beside the first is not a conflict
    assert cli.main(["evaluate", "--suite", "pointsface-free-easy", "--policy", "pbvs", "--episodes", "1"]) == 0
    assert cli.main(["evaluate", "--suite", "pointsface-free-easy", "--policy", "ibvs", "--episodes", "51"]) == 2
    assert "1..50" in capsys.readouterr().err


def test_compare_runs_the_first_episodes_and_plots_the_chosen_one(tmp_path, capsys):
    out = tmp_path / "cmp"
    bad = ["compare", "--suite", "pointsface-free-easy", "--policies", "ibvs,pbvs", "--episodes", "2",
           "--out", str(out)]
    assert cli.main([*bad, "--plot-episode", "2"]) == 2 and "--plot-episode" in capsys.readouterr().err
    assert not out.exists()
    assert cli.main([*bad, "--plot-episode", "1"]) == 0
    assert (out / "image_trajectories_ep1.png").is_file() and (out / "camera_paths_ep1.png").is_file()
    assert len(json.loads((out / "ibvs.json").read_text())["episodes"]) == 2
    assert "collision %" in (out / "leaderboard.md").read_text()


def test_camera_path_axes_have_equal_scales():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from agents.bench.compare import set_equal_3d

    fig = plt.figure()
    ax = fig.add_subplot(projection="3d")
    set_equal_3d(ax, np.array([[0, 0, 0], [0.1, 0.01, 0.5]]))
    spans = [np.diff(lim)[0] for lim in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
    plt.close(fig)
    assert spans == pytest.approx([spans[0]] * 3)


# ------------------------------------------------------------------------------------------------ seeds
def test_seed_ranges_are_disjoint_and_every_shipped_suite_uses_suite_seeds():
    rs = sorted(RANGES.values(), key=lambda r: r.start)
    assert all(a.stop <= b.start for a, b in zip(rs, rs[1:]))
    names = available_suites()
    assert names
    for name in names:
        s = load_suite(name)
        check_seed_range(s.seed, s.episodes, "suite")
        assert s.seed in SUITE and not TUNING.overlaps(s.seed, s.episodes)
        assert not VALIDATION.overlaps(s.seed, s.episodes)
    with pytest.raises(ValueError, match="leave the tuning range"):
        check_seed_range(TUNING.start - 5, 10, "tuning")
    with pytest.raises(ValueError, match="leave the suite range"):
        check_seed_range(0, 10, "suite")


def test_vs_gym_ids_are_the_v1_ids():
    assert ENV in vs_gym.ENV_IDS


@pytest.mark.parametrize("scenario", ["pointsface", "pf.yaml"])
def test_suite_scenario_by_name_or_file_beside_the_suite(tmp_path, scenario):
    from vs_gym.scenarios import resolve_scenario_path

    (tmp_path / "pf.yaml").write_text(resolve_scenario_path("pointsface").read_text())
    suite = load_suite(write_suite(tmp_path, episodes=1, env_kwargs={"robot": "free", "scenario": scenario}))
    a = evaluate_policy(suite, "ibvs")["episodes"]
    assert no_time(a) == no_time(evaluate_policy(seeded(1), "ibvs")["episodes"])


def test_precise_success_and_the_two_timing_figures() -> None:
    from agents.bench.metrics import PRECISE_POSE_DEG, PRECISE_POSE_M, summarize

    def ep(success: bool, m: float, deg: float, first: float, later: list[float]) -> dict:
        return {"outcome": "success" if success else "timeout", "success": success, "steps": 1 + len(later),
                "time_to_success_s": 1.0 if success else None, "final_error_px": 1.0, "final_pose_error_m": m,
                "final_pose_error_rad": np.radians(deg), "path_ratio": 1.0, "step_time_ms": first,
                "min_fov_margin_px": 10.0, "first_step_time_ms": first, "step_times_ms": later}

    eps = [ep(True, 0.5 * PRECISE_POSE_M, 0.5 * PRECISE_POSE_DEG, 100.0, [1.0, 2.0]),
           ep(True, 2 * PRECISE_POSE_M, 0.1, 50.0, [3.0]),  # succeeds, but too far from the goal pose
           ep(True, 0.001, 2 * PRECISE_POSE_DEG, 10.0, [4.0]),
           ep(False, 0.0, 0.0, 20.0, [5.0, 6.0])]  # at the goal pose, but not a success
    s = summarize(eps)
    assert s["success_pct"] == 75.0 and s["precise_success_pct"] == 25.0
    assert s["planning_time_ms"] == 35.0 and s["median_step_time_ms"] == 3.5  # pooled over the later steps


def test_planning_time_is_the_policys_own_where_it_reports_one() -> None:
    """The visibility planner plans on CirclePoint after its probing steps: the planning column is its recorded
    planning time, not the first step's; planned IBVS (no such record) plans at its first step."""
    suite = with_episodes(load_suite("circlepoint-free-occluded"), 1)
    ep = evaluate_policy(suite, "visibility-planner")["episodes"][0]
    assert ep["planning_time_ms"] == pytest.approx(1e3 * ep["policy_info"]["planning_time_s"])
    env = make_suite_env(suite)  # the first step only probes: no plan exists after it
    try:
        policy = baselines.make("visibility-planner", env)
        obs, _ = env.reset(seed=suite.seed, options={"initial_pose": suite_starts(suite)[0]})
        policy.predict(obs)
        assert policy.policy_info() == {}
    finally:
        env.close()
    ep = evaluate_policy(with_episodes(load_suite("circlepoint-free-easy"), 1), "planned-ibvs")["episodes"][0]
    assert ep["planning_time_ms"] == ep["first_step_time_ms"]


def test_first_20_figures_count_the_suites_first_starts_whatever_the_record_order() -> None:
    from agents.bench.metrics import FIRST_STARTS, summarize

    def ep(i: int, success: bool) -> dict:
        return {"episode": i, "outcome": "success" if success else "timeout", "success": success, "steps": 10,
                "time_to_success_s": 1.0 if success else None, "final_error_px": 1.0,
                "final_pose_error_m": 0.001, "final_pose_error_rad": 0.001, "path_ratio": 1.0, "step_time_ms": 1.0,
                "min_fov_margin_px": 10.0, "first_step_time_ms": 1.0, "step_times_ms": [1.0]}

    # 50 starts: the first 20 hold 15 successes, the last 30 hold 30; records arrive in reverse order (as a parallel
    # backend may return them)
    eps = [ep(i, i >= 5) for i in range(50)][::-1]
    s = summarize(eps)
    assert FIRST_STARTS == 20 and s["success_pct"] == 90.0
    assert s["success_first20_pct"] == 75.0 and s["precise_success_first20_pct"] == 75.0
    short = summarize(eps[-10:])  # a run shorter than 20 starts: its figure is its whole run's
    assert short["success_first20_pct"] == short["success_pct"] == 50.0
