"""``vs-gym sweep`` with the local backend: grid -> deterministic trial names, a failed trial does not stop the
others, a rerun skips finished trials and resumes interrupted ones, bad configs are refused before anything runs."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import yaml

pytest.importorskip("stable_baselines3")

from agents import cli  # noqa: E402
from agents.bench.sweep import load_sweep, trial_state  # noqa: E402

TINY = Path(__file__).resolve().parents[1] / "agents" / "sweeps" / "tiny.yaml"


def config(tmp_path: Path, **changes) -> Path:
    data = yaml.safe_load(TINY.read_text())
    data.update(changes)
    data = {k: v for k, v in data.items() if v is not None}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_grid_gives_deterministic_trial_names():
    names = [t.name for t in load_sweep("tiny").trials]
    assert names == [f"pointsface-free-sac-learning_rate{lr}-n120-s{s}" for lr in ("0.001", "0.0003") for s in (0, 1)]
    assert names == [t.name for t in load_sweep(TINY).trials]
    t = load_sweep("tiny").trials[0]
    assert t.hyperparams["learning_rate"] == 0.001 and t.hyperparams["batch_size"] == 32 and t.robot == "free"


def test_failed_trial_is_reported_and_rerun_resumes_the_interrupted(tmp_path, capsys):
    cfg = config(tmp_path, seed=0, grid={"gamma": [0.98, "not-a-number"]})
    out = tmp_path / "sw"
    assert cli.main(["sweep", "--config", str(cfg), "--out", str(out)]) == 1  # a failed trial: exit status 1
    rows = json.loads((out / "summary.json").read_text())["rows"]
    assert [r["status"] for r in rows] == ["trained", "failed"]
    assert rows[1]["error"] and (out / rows[1]["trial"] / "error.txt").is_file()
    printed = capsys.readouterr().out
    assert f"| {rows[0]['trial']} | trained |" in printed and f"| {rows[1]['trial']} | failed: " in printed
    # make the good trial look interrupted: its checkpoint stays, the final model is gone
    good = out / rows[0]["trial"]
    meta = json.loads((good / "metadata.json").read_text())
    (good / "metadata.json").write_text(json.dumps({**meta, "interrupted": True}))
    (good / "model.zip").unlink()
    assert trial_state(good) == "interrupted"
    cfg2 = config(tmp_path, seed=0, grid={"gamma": [0.98]})
    assert cli.main(["sweep", "--config", str(cfg2), "--out", str(out)]) == 0
    rows2 = json.loads((out / "summary.json").read_text())["rows"]
    assert [r["status"] for r in rows2] == ["resumed"] and (good / "model.zip").is_file()
    assert json.loads((good / "metadata.json").read_text())["sessions"] == 2
    assert cli.main(["sweep", "--config", str(cfg2), "--out", str(out)]) == 0
    assert json.loads((out / "summary.json").read_text())["rows"][0]["status"] == "skipped (done)"


@pytest.mark.parametrize("changes, match", [
    ({"learning_rate": 0.1}, r"unknown key\(s\) \['learning_rate'\]"),
    ({"algo": "dqn"}, "algo 'dqn' is not one of"),
    ({"env": "vs_gym/Nope-v1"}, "env 'vs_gym/Nope-v1' is not one of"),
    ({"seed": [0, 0]}, "seed lists a value twice"),
    ({"seed": -1}, "seed must be a non-negative integer"),
    ({"n_timesteps": 0}, "n_timesteps must be a positive integer"),
    ({"grid": {"gamma": 0.9}}, "grid.gamma must be a non-empty list"),
    ({"hyperparams": {"n_timesteps": 5}}, "hyperparams.n_timesteps: use the n_timesteps key"),
    ({"name": "../x"}, "must be a plain file name"),
])
def test_bad_sweep_configs_are_refused_before_anything_runs(tmp_path, capsys, changes, match):
    out = tmp_path / "sw"
    assert cli.main(["sweep", "--config", str(config(tmp_path, **changes)), "--out", str(out)]) == 2
    assert re.search(match, capsys.readouterr().err)
    assert not out.exists()


def test_missing_sweep_config_names_the_shipped_ones(tmp_path, capsys):
    assert cli.main(["sweep", "--config", "nope", "--out", str(tmp_path / "o")]) == 2
    assert "tiny" in capsys.readouterr().err


def test_the_budget_flag_sets_every_trials_steps_and_names_them(tmp_path, capsys):
    """``vs-gym sweep -n N``: the budget of a sweep whose config sets none; the trial names carry it (another budget
    trains into other folders); refused, before anything is written, where the config sets one or N is not
    positive."""
    free = config(tmp_path, n_timesteps=None)
    assert [t.n_timesteps for t in load_sweep(free).trials] == [None] * 4
    trials = load_sweep(free, n_timesteps=60).trials
    assert [t.n_timesteps for t in trials] == [60] * 4 and all("-n60-" in t.name for t in trials)
    out = tmp_path / "sw"
    assert cli.main(["sweep", "--config", "tiny", "-n", "60", "--out", str(out)]) == 2
    assert "sets n_timesteps (120)" in capsys.readouterr().err and not out.exists()
    assert cli.main(["sweep", "--config", str(free), "--n-timesteps", "0", "--out", str(out)]) == 2
    assert "--n-timesteps must be a positive integer" in capsys.readouterr().err and not out.exists()
