"""``vs-gym train`` refuses bad env kwargs and bad numbers in one line, before writing anything or starting a worker."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

pytest.importorskip("stable_baselines3")

import stable_baselines3.common.vec_env as sb3_vec  # noqa: E402

import agents.learn.train as tr  # noqa: E402
from agents.cli import main  # noqa: E402

ENV = "vs_gym/PointsFace-v2"
TINY = {"normalize": "dict(norm_obs=True, norm_reward=False)", "gamma": 0.98, "learning_starts": 50,
        "batch_size": 32, "buffer_size": 2000, "policy_kwargs": "dict(net_arch=[16])"}
RUN = {"eval_freq": 100, "eval_episodes": 1, "save_freq": 100, "progress_bar": False}


def tiny(tmp_path: Path, **extra) -> Path:
    path = tmp_path / "sac-tiny.yaml"
    path.write_text(yaml.safe_dump({ENV: {**TINY, **extra}}))
    return path


def error_lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.strip() and not line.startswith("robot: ")]


@pytest.fixture
def no_workers(monkeypatch):
    """Fail if a SubprocVecEnv is started (the validation must happen in this process, before any worker)."""
    started = []
    monkeypatch.setattr(sb3_vec, "SubprocVecEnv", lambda *a, **k: started.append(a) or pytest.fail("worker started"))
    return started


# ---------------------------------------------------------------------------------------------- env kwargs
def test_bad_env_kwarg_is_one_line_before_any_worker_and_leaves_nothing(tmp_path, capsys, no_workers):
    cfg, out = tiny(tmp_path), tmp_path / "runs" / "bad"
    args = ["train", "--algo", "sac", "--env", ENV, "--config", str(cfg), "--out", str(out), "-n", "100",
            "--vec", "subproc", "--n-envs", "8", "--no-progress", "--eval-episodes", "1"]
    assert main([*args, "--env-kwargs", "robot=Free"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "ConnectionResetError" not in err
    (line,) = error_lines(err)
    assert "robot='Free'" in line and "'free'" in line
    assert not no_workers
    assert not (tmp_path / "runs").exists()  # --out did not exist before: it does not exist after
    # an existing empty --out stays as it was
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match="robot='Free'"):
        tr.train("sac", ENV, n_timesteps=100, config=cfg, out=empty, env_kwargs={"robot": "Free"}, vec="subproc",
                 n_envs=8, **RUN)
    assert empty.is_dir() and not any(empty.iterdir())
    # an unknown key is named the same way
    with pytest.raises(ValueError, match="robott"):
        tr.train("sac", ENV, n_timesteps=100, config=cfg, out=out, env_kwargs={"robott": "free"}, vec="subproc",
                 n_envs=8, **RUN)
    assert not out.exists()
    # the corrected run is not refused (nothing was left behind), and trains
    model = tr.train("sac", ENV, n_timesteps=100, config=cfg, out=out, env_kwargs={"robot": "free"}, vec="dummy",
                     n_envs=2, **RUN)
    assert model.is_file() and tr.latest_checkpoint(out)[1] == 100


def test_refused_overwrite_keeps_the_old_run_and_a_failure_before_the_first_step_leaves_nothing(tmp_path,
                                                                                                 monkeypatch):
    cfg, out = tiny(tmp_path), tmp_path / "run"
    out.mkdir()
    (out / "old.txt").write_text("an earlier run")
    with pytest.raises(ValueError, match="robot='Free'"):
        tr.train("sac", ENV, n_timesteps=100, config=cfg, out=out, env_kwargs={"robot": "Free"}, overwrite=True,
                 **RUN)
    assert [p.name for p in out.iterdir()] == ["old.txt"]  # validated before --overwrite cleared anything

    def broken(*args, **kwargs):
        raise RuntimeError("no envs today")

    fresh = tmp_path / "a" / "b"
    monkeypatch.setattr(tr, "make_vec", broken)
    with pytest.raises(RuntimeError, match="no envs today"):
        tr.train("sac", ENV, n_timesteps=100, config=cfg, out=fresh, vec="dummy", **RUN)
    assert not (tmp_path / "a").exists()


def test_bad_config_values_are_one_line_and_nothing_is_written(tmp_path):
    out = tmp_path / "run"
    with pytest.raises(ValueError, match=r"\['not_a_sac_argument'\] are neither RL Zoo keys nor SAC arguments"):
        tr.train("sac", ENV, n_timesteps=100, config=tiny(tmp_path, not_a_sac_argument=1), out=out, **RUN)
    with pytest.raises(ValueError, match="policy_kwargs: cannot evaluate"):
        tr.train("sac", ENV, n_timesteps=100, config=tiny(tmp_path, policy_kwargs="dict(net_arch=[16]"), out=out,
                 **RUN)
    with pytest.raises(ValueError, match=r"n_timesteps of .*sac-tiny.yaml must be an integer >= 1, got 0"):
        tr.train("sac", ENV, config=tiny(tmp_path, n_timesteps=0), out=out, **RUN)
    with pytest.raises(ValueError, match=r"n_envs of .*sac-tiny.yaml must be an integer >= 1, got -2"):
        tr.train("sac", ENV, n_timesteps=100, config=tiny(tmp_path, n_envs=-2), out=out, **RUN)
    # the algorithm's keys are typed by its constructor's annotations: plain types are checked, a bool is no number
    for key, value, want in [("batch_size", "many", "an integer"), ("gamma", "0.9", "a number"),
                             ("batch_size", 32.5, "an integer"), ("optimize_memory_usage", 1, "true or false"),
                             ("gamma", True, "a number"), ("ent_coef", [0.1], "a string or a number")]:
        with pytest.raises(ValueError, match=rf"sac-tiny.yaml: {key} must be {want} \(SAC's argument\), got "):
            tr.train("sac", ENV, n_timesteps=100, config=tiny(tmp_path, **{key: value}), out=out, **RUN)
    assert not out.exists()


# ---------------------------------------------------------------------------------------------- numbers
BAD_NUMBERS = [("-n", "0", "-n/--n-timesteps"), ("-n", "-5", "-n/--n-timesteps"), ("--save-freq", "-1", None),
               ("--save-freq", "0", None), ("--eval-episodes", "0", None), ("--n-envs", "0", None),
               ("--eval-freq", "0", None), ("--eval-freq", "-100", None), ("--threads", "0", None),
               ("--seed", "-1", None)]


@pytest.mark.parametrize("flag, value, name", BAD_NUMBERS)
def test_bad_numbers_are_one_line_errors_naming_flag_and_value_and_nothing_is_written(tmp_path, capsys, flag,
                                                                                      value, name, no_workers):
    out = tmp_path / "run"
    args = ["train", "--algo", "sac", "--env", ENV, "--config", str(tiny(tmp_path)), "--out", str(out),
            "--no-progress", *(["-n", "100"] if flag != "-n" else []), flag, value]
    assert main(args) == 2
    (line,) = error_lines(capsys.readouterr().err)
    minimum = 0 if flag == "--seed" else 1
    assert f"{name or flag} must be an integer >= {minimum}, got {value}" in line
    assert not out.exists()


def test_bad_numbers_of_the_python_api_are_refused_too(tmp_path):
    out, cfg = tmp_path / "run", tiny(tmp_path)
    for kw, name in [({"n_timesteps": 0}, "-n/--n-timesteps"), ({"eval_episodes": 0}, "--eval-episodes"),
                     ({"save_freq": -1}, "--save-freq"), ({"n_envs": 0}, "--n-envs"), ({"eval_freq": 0}, "--eval-freq"),
                     ({"n_timesteps": 1.5}, "-n/--n-timesteps"), ({"n_envs": True}, "--n-envs")]:
        args, (value,) = {**RUN, "n_timesteps": 100, **kw}, kw.values()
        with pytest.raises(ValueError, match=re.escape(f"{name} must be an integer >= 1, got {value!r}")):
            tr.train("sac", ENV, config=cfg, out=out, **args)
        assert not out.exists()


def test_her_with_the_rewards_pose_terms_is_refused_in_one_line_and_writes_nothing(tmp_path, capsys):
    """ShapedReward's pose terms read the episode's own goal from ``info``; HER relabels goals, so its rewards for
    the relabelled ones would be wrong: refused before anything is written. Without HER, or without the terms, the
    same config is accepted."""
    shaped = {"agents.learn.train.ShapedReward": {"log_weight": 1.0, "log_px": 0.1, "precise_bonus": 50.0}}
    her = {"replay_buffer_class": "HerReplayBuffer",
           "replay_buffer_kwargs": "dict(n_sampled_goal=4, goal_selection_strategy='future')"}
    cfg, out = tiny(tmp_path, env_wrapper=[shaped], **her), tmp_path / "runs" / "her"
    assert main(["train", "--algo", "sac", "--env", ENV, "--config", str(cfg), "--out", str(out), "-n", "100",
                 "--no-progress", "--eval-episodes", "1"]) == 2
    (line,) = error_lines(capsys.readouterr().err)
    assert "['precise_bonus']" in line and "HerReplayBuffer" in line
    assert not (tmp_path / "runs").exists()
    tr.check_hyperparams({"env_wrapper": [shaped]})  # no HER: the terms are the agent's own business
    from stable_baselines3 import HerReplayBuffer

    with pytest.raises(ValueError, match="precise_bonus"):  # the class itself, as the Python API may pass it
        tr.check_hyperparams({"env_wrapper": [shaped], "replay_buffer_class": HerReplayBuffer})
    no_terms = {"agents.learn.train.ShapedReward": {"log_weight": 1.0, "log_px": 0.1, "bonus": 10.0}}
    tr.check_hyperparams({"env_wrapper": [no_terms], **her})
