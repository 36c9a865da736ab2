"""Training splits per tier (``vs-gym train --tier``, agents/learn/splits.py): the pools never hold a suite start,
the draws are deterministic per seed, each tier trains and is recorded, a resume keeps its tier, ``obstacle_obs``
reaches the env and the shipped agent's ``observation_kwargs``."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
import yaml

import vs_gym  # noqa: F401
from agents.bench.suites import load_suite, suite_starts
from agents.learn.splits import TRAIN_TIERS, StartPool, load_pool, train_split
from agents.seeds import TRAINING, VALIDATION

POOLED = [("circlepoint", "hard"), ("threespheres", "hard"), ("pointsface", "occluded"), ("circlepoint", "occluded"),
          ("threespheres", "occluded")]
ENV_IDS = {"pointsface": "vs_gym/PointsFace-v2", "circlepoint": "vs_gym/CirclePoint-v2",
           "threespheres": "vs_gym/ThreeSpheres-v2"}
TINY = {"normalize": False, "gamma": 0.98, "learning_starts": 50, "batch_size": 32, "buffer_size": 2000,
        "policy": "agents.learn.policies.SACErrorPolicy", "policy_kwargs": "dict(net_arch=[16])"}
RUN = ["-n", "100", "--eval-freq", "100", "--eval-episodes", "1", "--save-freq", "100", "--no-progress",
       "--n-envs", "1"]


def _suite_poses(env: str) -> list[np.ndarray]:
    out = []
    for robot in ("free", "panda"):
        for tier in ("easy", "hard", "occluded", "wide", "robust"):
            try:
                out += suite_starts(load_suite(f"{env}-{robot}-{tier}"))
            except FileNotFoundError:
                pass
    return out


@pytest.mark.parametrize("env,tier", POOLED)
def test_pools_hold_no_suite_start_and_come_from_their_seed_range(env, tier):
    split = train_split(ENV_IDS[env], tier)
    assert not split.seeded and split.suite == f"{env}-free-{tier}"
    suite = _suite_poses(env)
    train, val = load_pool(split.train_starts), load_pool(split.validation_starts)
    for pool in (train, val):
        assert len(pool) >= 20
        for p in pool:
            assert min(np.abs(p - s).max() for s in suite) > 1e-6
    assert min(np.abs(p - q).max() for p in train for q in val) > 1e-6
    for path, rng in ((split.train_starts, TRAINING), (split.validation_starts, VALIDATION)):
        data = json.loads(open(path).read())
        assert data["split"] == ("train" if rng is TRAINING else "validation")
        if tier == "hard":
            assert all(s["seed"] in rng for s in data["starts"])
        else:
            assert f"--seed {rng.start}" in data["selected_by"]


def test_seeded_tiers_mirror_their_suite():
    split, suite = train_split("vs_gym/PointsFace-v2", "robust"), load_suite("pointsface-free-robust")
    assert split.seeded and split.env_kwargs == suite.env_kwargs and split.env_wrapper == suite.env_wrapper
    assert train_split("vs_gym/PointsFace-v2").env_kwargs == {} and load_suite("pointsface-free-easy").env_kwargs == {
        "robot": "free"}  # easy: the scenario's seeded starts, the robot as given
    assert train_split("vs_gym/PointsFace-v2", "hard").env_kwargs["scenario"] == "pointsface-hard"
    assert train_split("vs_gym/PointsFace-v2", "occluded", "panda").seeded
    with pytest.raises(ValueError, match="unknown tier 'wide'"):
        train_split("vs_gym/PointsFace-v2", "wide")
    with pytest.raises(ValueError, match="no suite pointsface-panda-robust"):
        train_split("vs_gym/PointsFace-v2", "robust", "panda")
    assert set(TRAIN_TIERS) == {"easy", "hard", "occluded", "robust"}


def test_start_pool_draws_are_deterministic_per_seed():
    split = train_split("vs_gym/CirclePoint-v2", "hard")

    def draws(seed):
        env = StartPool(gym.make("vs_gym/CirclePoint-v2", **split.env_kwargs), split.train_starts)
        out = [env.reset(seed=seed)[1]["start_index"]] + [env.reset()[1]["start_index"] for _ in range(5)]
        pose = env.unwrapped._cTo.copy() if hasattr(env.unwrapped, "_cTo") else None
        env.close()
        return out, pose

    a, pa = draws(3)
    b, pb = draws(3)
    assert a == b and len(set(a)) > 1 and (pa is None or np.allclose(pa, pb))
    assert draws(4)[0] != a
    env = StartPool(gym.make("vs_gym/CirclePoint-v2", **split.env_kwargs), split.train_starts)
    _, info = env.reset(seed=0)
    assert np.allclose(info["target_pose_cam"], env.starts[info["start_index"]])
    env.close()


@pytest.fixture
def tiny_cfg(tmp_path):
    path = tmp_path / "sac-tiny.yaml"
    path.write_text(yaml.safe_dump({"default": TINY}))
    return str(path)


@pytest.mark.parametrize("env,tier", [("circlepoint", "hard"), ("pointsface", "occluded"), ("pointsface", "robust")])
def test_train_tier_runs_and_records_the_tier(tmp_path, tiny_cfg, env, tier, capsys):
    from agents.cli import main

    out = tmp_path / "run"
    rc = main(["train", "--algo", "sac", "--env", ENV_IDS[env], "--tier", tier, "--config", tiny_cfg, "--out",
               str(out), *RUN])
    assert rc == 0, capsys.readouterr().err
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["tier"] == tier and cfg["split"]["suite"] == f"{env}-free-{tier}"
    assert json.loads((out / "metadata.json").read_text())["tier"] == tier
    if tier != "robust":
        assert cfg["env_kwargs"]["scenario"] == load_suite(f"{env}-free-{tier}").env_kwargs["scenario"]
        assert cfg["split"]["train_starts"].endswith(f"{env}-free-{tier}-train.json")
    if tier == "robust":  # a resume refuses another tier, accepts its own
        capsys.readouterr()
        rc = main(["train", "--algo", "sac", "--env", ENV_IDS[env], "--tier", "easy", "--out", str(out), "--resume",
                   "-n", "200", "--no-progress"])
        err = capsys.readouterr().err.strip()
        errors = [line for line in err.splitlines() if "error" in line]  # after the robot note
        assert rc == 2 and len(errors) == 1 and "--tier easy differs from the run's tier robust" in errors[0]


def test_bad_tier_and_contradicting_env_kwargs_are_one_line(tmp_path, tiny_cfg, capsys):
    from agents.cli import main

    out = tmp_path / "run"
    for extra, match in ((["--tier", "wide"], "unknown tier 'wide'"),
                         (["--tier", "hard", "--env-kwargs", "scenario=pointsface"], "contradict the training split")):
        rc = main(["train", "--algo", "sac", "--env", "vs_gym/PointsFace-v2", "--config", tiny_cfg, "--out", str(out),
                   *extra, *RUN])
        errors = [line for line in capsys.readouterr().err.splitlines() if "error" in line]
        assert rc == 2 and len(errors) == 1 and match in errors[0], errors
        assert not out.exists()


def test_obstacle_obs_trains_and_ships_in_observation_kwargs(tmp_path, tiny_cfg, capsys):
    from agents.cli import main
    from agents.learn.zoo import load_agent, observation_kwargs, ship_agent

    out = tmp_path / "run"
    rc = main(["train", "--algo", "sac", "--env", "vs_gym/PointsFace-v2", "--tier", "occluded", "--config", tiny_cfg,
               "--out", str(out), "--env-kwargs", "obstacle_obs=true", "-n", "300", "--eval-freq", "300",
               "--eval-episodes", "1", "--save-freq", "300", "--no-progress", "--n-envs", "1"])
    assert rc == 0, capsys.readouterr().err
    assert yaml.safe_load((out / "config.yaml").read_text())["env_kwargs"]["obstacle_obs"] is True
    shipped = ship_agent(out, zoo_dir=tmp_path / "zoo")
    assert json.loads(shipped.read_text())["observation_kwargs"] == {"obstacle_obs": True}
    assert observation_kwargs(str(shipped), "vs_gym/PointsFace-v2") == {"obstacle_obs": True}
    # the run's own .zip observes what its run did (its config.yaml): evaluate builds the suite env with the key
    assert observation_kwargs(str(out / "best_model.zip"), "vs_gym/PointsFace-v2") == {"obstacle_obs": True}
    assert main(["evaluate", "--suite", "pointsface-free-occluded", "--policy", str(out / "best_model.zip"),
                 "--episodes", "1", "--out", str(tmp_path / "ev")]) == 0
    env = gym.make("vs_gym/PointsFace-v2", robot="free", scenario="pointsface-occluded", obstacle_obs=True)
    policy = load_agent(str(shipped), env)
    obs, _ = env.reset(seed=VALIDATION.start)
    action, _ = policy.predict(obs)
    assert np.shape(action) == env.action_space.shape
    env.close()


@pytest.mark.parametrize("env,tier", [("circlepoint", "hard"), ("pointsface", "occluded")])
def test_native_start_pool_draws_what_start_pool_draws(env, tier):
    """The native batch's ``start_pool`` gives each sub-env the starts StartPool gives a single env on its seed,
    bit for bit, through seeded and unseeded resets; a bad pool entry is refused by index."""
    split = train_split(ENV_IDS[env], tier)
    n, seed = 4, 123
    batch = gym.make_vec(ENV_IDS[env], num_envs=n, vectorization_mode="vector_entry_point",
                         **split.batch_kwargs(), **split.env_kwargs)
    singles = [StartPool(gym.make(ENV_IDS[env], **split.env_kwargs), split.train_starts) for _ in range(n)]
    obs, _ = batch.reset(seed=seed)
    want = [e.reset(seed=seed + i)[0] for i, e in enumerate(singles)]
    for _ in range(3):
        for i in range(n):
            np.testing.assert_array_equal(obs["observation"][i], want[i]["observation"])
        rows = np.arange(n)
        obs, _ = batch.unwrapped.reset_envs(rows)
        want = [e.reset()[0] for e in singles]
    batch.close()
    for e in singles:
        e.close()
    bad = load_pool(split.train_starts)[:3] + [np.diag([1.0, 1.0, 1.0, 1.0])]  # the target in the camera centre
    with pytest.raises(ValueError, match="start_pool entry 3"):
        gym.make_vec(ENV_IDS[env], num_envs=1, vectorization_mode="vector_entry_point", start_pool=bad,
                     **split.env_kwargs)
