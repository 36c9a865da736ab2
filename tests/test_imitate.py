"""Behaviour cloning with DART noise (agents.learn.imitate): a run in vs-gym train's layout, resumable, shippable."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import yaml

import baselines
import vs_gym  # noqa: F401
from agents.learn import imitate
from agents.learn.zoo import load_agent, ship_agent
from agents.seeds import VALIDATION

ARGS = ["--teacher", "visibility-planner", "--env", "vs_gym/PointsFace-v2", "--tier", "occluded", "--env-kwargs",
        "obstacle_obs=true", "--episodes", "2", "--epochs", "2", "--validation-episodes", "1"]


def test_imitation_run_ships_resumes_and_refuses_other_settings(tmp_path, capsys):
    out = tmp_path / "bc"
    assert imitate.main([*ARGS, "--noise", "0", "--out", str(out)]) == 0
    data = np.load(out / "data" / "iter_0.npz")
    assert float(data["teacher_success"]) == 1.0 and np.all(np.abs(data["labels"]) <= 1.0)
    assert "obs_obstacles" in data.files  # the student observes the obstacles
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["tier"] == "occluded" and cfg["env_kwargs"]["obstacle_obs"] is True
    first = (out / "data" / "iter_0.npz").read_bytes()
    # a longer noise list continues: iteration 0's data is kept, iteration 1 added
    assert imitate.main([*ARGS, "--noise", "0", "0.05", "--out", str(out)]) == 0
    assert (out / "data" / "iter_0.npz").read_bytes() == first and (out / "iter_1" / "model.zip").is_file()
    rows = (out / "eval" / "curve.csv").read_text().splitlines()
    assert len(rows) == 3 and rows[1].split(",")[2] == "occluded"  # the tier column
    capsys.readouterr()
    assert imitate.main([*ARGS[:-1], "3", "--noise", "0", "--out", str(out)]) == 2
    assert "other settings (validation_episodes)" in capsys.readouterr().err
    shipped = ship_agent(out, "best", zoo_dir=tmp_path / "zoo")
    assert shipped.name == "ppo-occluded.json"
    assert json.loads(shipped.read_text())["observation_kwargs"] == {"obstacle_obs": True}
    env = gym.make("vs_gym/PointsFace-v2", robot="free", scenario="pointsface-occluded", obstacle_obs=True)
    agent = load_agent(str(shipped), "vs_gym/PointsFace-v2", env)
    obs, _ = env.reset(seed=VALIDATION.start)
    assert np.shape(agent.predict(obs)[0]) == (6,)
    env.close()


def test_bad_imitation_settings_are_one_line(tmp_path, capsys):
    for extra, match in ((["--noise", "2"], "--noise values"), (["--epochs", "0"], "--epochs must be >= 1")):
        assert imitate.main([*ARGS, *extra, "--out", str(tmp_path / "x")]) == 2
        assert match in capsys.readouterr().err
        assert not (tmp_path / "x").exists()
    assert imitate.main(["--teacher", "nope", "--env", "vs_gym/PointsFace-v2", "--out", str(tmp_path / "y")]) == 2
    assert "unknown teacher 'nope'" in capsys.readouterr().err


def test_dagger_labels_the_students_states_with_a_memoryless_teacher(tmp_path, capsys):
    """--dagger: iteration 1 acts partly with the student (its episodes differ from the teacher's own), every state
    labelled by NF afresh; a planner (it keeps a plan) is refused as a DAgger teacher."""
    base = ["--env", "vs_gym/PointsFace-v2", "--episodes", "2", "--epochs", "2", "--validation-episodes", "1",
            "--noise", "0", "0"]
    out = tmp_path / "dagger"
    assert imitate.main(["--teacher", "nf", "--dagger", "0.5", *base, "--out", str(out)]) == 0
    d0, d1 = (np.load(out / "data" / f"iter_{k}.npz") for k in (0, 1))
    assert float(d0["teacher_success"]) == 1.0 and np.all(np.abs(d1["labels"]) <= 1.0)
    plain = tmp_path / "plain"
    assert imitate.main(["--teacher", "nf", *base, "--out", str(plain)]) == 0
    assert not np.array_equal(np.load(plain / "data" / "iter_1.npz")["obs_observation"], d1["obs_observation"])
    capsys.readouterr()
    assert imitate.main(["--teacher", "pbvs", "--dagger", "0.5", *base, "--out",  # its pose filter keeps state
                         str(tmp_path / "pi")]) == 2
    assert "cannot label the student's states" in capsys.readouterr().err
    assert not (tmp_path / "pi").exists()  # refused before anything is written


def test_the_planner_labels_states_off_its_path():
    """visibility-planner's label(): on its own path the label is its action (its plan's reference at the nearest
    point); a state pushed off the path is replanned from, and following the labels from there still reaches the
    goal without an occlusion on the occluded tier's starts."""
    env = gym.make("vs_gym/PointsFace-v2", robot="free", scenario="pointsface-occluded")
    rng = np.random.default_rng(0)
    for seed in range(3):
        obs, info = env.reset(seed=seed)
        own, follower = (baselines.make("visibility-planner", env) for _ in range(2))
        for _ in range(5):  # along its own path the two agree
            a = own.predict(obs)[0]
            np.testing.assert_allclose(follower.label(obs), a, atol=1e-5)
            obs, *_ = env.step(a)
        plan = follower.policy_info()["waypoints"]
        for _ in range(15):  # pushed off the path
            obs, *_ = env.step(np.clip(follower.label(obs) + 0.5 * rng.standard_normal(6), -1, 1))
        assert follower.policy_info()["waypoints"] != plan  # replanned from where the pushes left it
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(follower.label(obs))
            done = term or trunc
        assert info["is_success"], (seed, info["termination_reason"])
    env.close()


def test_a_privileged_teacher_labels_the_robust_tier(tmp_path):
    """PBVS with oracle_pose (memoryless: the law at the true pose) labels the student's states under the robust
    tier's wrappers, DAgger included."""
    out = tmp_path / "robust"
    assert imitate.main(["--teacher", "pbvs", "--teacher-kwargs", "oracle_pose=true", "gain=3", "--env",
                         "vs_gym/PointsFace-v2", "--tier", "robust", "--dagger", "0.5", "--noise", "0", "0",
                         "--episodes", "2", "--epochs", "1", "--validation-episodes", "1", "--out", str(out)]) == 0
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["tier"] == "robust" and cfg["imitation"]["teacher_kwargs"] == {"oracle_pose": True, "gain": 3}
    assert (out / "data" / "iter_1.npz").is_file()


def test_the_teacher_plays_with_its_gains_of_the_training_tier(tmp_path):
    """On the robust tier the IBVS teacher uses its robust-tier gains (the settle gain schedule), recorded with the
    run; explicit --teacher-kwargs override them."""
    base = ["--teacher", "ibvs", "--env", "vs_gym/PointsFace-v2", "--tier", "robust", "--episodes", "1",
            "--epochs", "1", "--validation-episodes", "1", "--noise", "0"]
    assert imitate.main([*base, "--out", str(tmp_path / "r")]) == 0
    meta = json.loads((tmp_path / "r" / "metadata.json").read_text())
    assert meta["teacher_gains"] == baselines.tuned_gains("ibvs", "vs_gym/PointsFace-v2", "free", "robust")
    assert meta["teacher_gains"]["settle_scale"] < 1 and meta["teacher_gains"] != baselines.tuned_gains(
        "ibvs", "vs_gym/PointsFace-v2", "free")
    assert imitate.main([*base, "--teacher-kwargs", "gain=2", "--out", str(tmp_path / "k")]) == 0
    assert json.loads((tmp_path / "k" / "metadata.json").read_text())["teacher_gains"]["gain"] == 2
