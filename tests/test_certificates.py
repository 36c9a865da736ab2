"""Certificates of the occluded tier's starts and the visibility planner (docs/visibility-planner.md)."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import baselines
import vs_gym  # noqa: F401  (registers the ids)
from vs_gym.certificates import check_certificate, path_poses, validate_starts

SUITES = Path(__file__).resolve().parent.parent / "agents" / "suites"
ENVS = {"pointsface": "vs_gym/PointsFace-v2", "circlepoint": "vs_gym/CirclePoint-v2",
        "threespheres": "vs_gym/ThreeSpheres-v2"}


def _env(name: str) -> gym.Env:
    return gym.make(ENVS[name], robot="free", scenario=f"{name}-occluded")


@pytest.mark.parametrize("name", list(ENVS))
def test_every_certificate_holds_at_every_dt_with_the_envs_own_tests(name: str) -> None:
    env = _env(name)
    u = env.unwrapped
    path = SUITES / "starts" / f"{name}-free-occluded.json"
    validate_starts(path, env)  # the loader's check
    budget = u.model.max_episode_steps - u.model.success_hold_steps
    for i, s in enumerate(json.loads(path.read_text())["starts"]):
        W = np.array(s["certificate"])
        assert np.array_equal(W[0], np.array(s["initial_pose"])) and np.allclose(W[-1], u.model.goal_pose)
        poses, twists, _ = path_poses(W, u.model.speed_limits, u.model.dt)
        assert len(poses) <= budget and np.all(np.abs(twists) <= u.model.speed_limits * (1 + 1e-9))
        assert np.allclose(poses[-1], u.model.goal_pose, atol=1e-9)
        # the env itself, stepped with the certificate's twists from the start: never terminates before the end
        env.reset(seed=0, options={"initial_pose": W[0]})
        for xi in twists:
            _, _, term, _, info = env.step(u.twist_to_action(xi).astype(np.float32))
            assert not term or info["termination_reason"] == "success", (i, info["termination_reason"])
            if term:
                break


def test_a_bad_certificate_or_obstacle_is_refused_naming_the_file_and_entry(tmp_path: Path) -> None:
    env = _env("pointsface")
    data = json.loads((SUITES / "starts" / "pointsface-free-occluded.json").read_text())
    bad = tmp_path / "bad.json"
    d = json.loads(json.dumps(data))
    d["starts"][3]["certificate"] = [d["starts"][3]["initial_pose"], d["starts"][0]["initial_pose"]]
    bad.write_text(json.dumps(d))
    with pytest.raises(ValueError, match=r"bad\.json: start 3: certificate"):
        validate_starts(bad, env)
    d = json.loads(json.dumps(data))
    del d["starts"][5]["certificate"]
    bad.write_text(json.dumps(d))
    with pytest.raises(ValueError, match=r"bad\.json: start 5: no certificate"):
        validate_starts(bad, env)
    d = json.loads(json.dumps(data))
    d["obstacles"][0]["position"][0] += 0.01
    bad.write_text(json.dumps(d))
    with pytest.raises(ValueError, match=r"bad\.json: obstacles\[0\]"):
        validate_starts(bad, env)


def test_an_occluded_suite_with_a_broken_certificate_refuses_to_load(tmp_path: Path) -> None:
    from agents.bench.suites import load_suite

    data = json.loads((SUITES / "starts" / "pointsface-free-occluded.json").read_text())
    W = np.array(data["starts"][2]["certificate"])
    behind = W[-1].copy()
    behind[2, 3] = -behind[2, 3]  # the target behind the camera
    data["starts"][2]["certificate"] = [W[0].tolist(), behind.tolist(), W[-1].tolist()]
    (tmp_path / "s.json").write_text(json.dumps(data))
    (tmp_path / "x-free-occluded.yaml").write_text(
        "name: x-free-occluded\nenv_id: vs_gym/PointsFace-v2\n"
        "env_kwargs: {robot: free, scenario: pointsface-occluded}\nstarts: s.json\nseed: 1000\n")
    with pytest.raises(ValueError, match=r"s\.json: start 2: certificate fails"):
        load_suite(tmp_path / "x-free-occluded.yaml")


@pytest.mark.parametrize("name", list(ENVS))
def test_visibility_planner_plans_a_certified_path_and_records_it(name: str) -> None:
    env = _env(name)
    u = env.unwrapped
    s = json.loads((SUITES / "starts" / f"{name}-free-occluded.json").read_text())["starts"][0]
    pol = baselines.make("visibility-planner", env)
    obs, info = env.reset(seed=0, options={"initial_pose": np.array(s["initial_pose"])})
    pol.reset()
    while not pol.policy_info():
        obs, _, term, _, info = env.step(pol.predict(obs)[0])
        assert not term
    rec = pol.policy_info()
    assert rec["certified"] and 0 < rec["planning_time_s"] <= 2.0
    W = np.array(rec["waypoints"])
    assert W.shape[1:] == (4, 4) and np.allclose(W[-1], u.model.goal_pose)
    res = check_certificate(u.core, W, u.model.max_episode_steps)
    assert res.ok, res


def test_visibility_planner_refuses_the_arm() -> None:
    with pytest.raises(ValueError, match="free camera"):
        baselines.make("visibility-planner", gym.make(ENVS["pointsface"], robot="panda"))
