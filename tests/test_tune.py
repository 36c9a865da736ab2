"""``vs-gym tune``: gain search on the tuning seeds, the gains file, and ``baselines.make``'s tuned defaults."""

from __future__ import annotations

import gymnasium as gym
import pytest
import yaml

import baselines
import vs_gym  # noqa: F401
from agents import cli
from agents.bench.tune import objective, parse_grid
from agents.seeds import TUNING

ENV = "vs_gym/PointsFace-v2"


def test_parse_grid_maps_lambda_to_each_policys_gain():
    assert parse_grid(["lambda=0.5,1,2"], "ibvs") == {"gain": [0.5, 1, 2]}
    assert parse_grid(["lambda=0.1,0.3"], "planned-ibvs") == {"lambda1": [0.1, 0.3]}
    assert parse_grid(["lambda=1", "damping=5,6"], "nf") == {"gain": [1], "damping": [5, 6]}
    for bad in (["lambda"], ["lambda="], []):
        with pytest.raises(ValueError):
            parse_grid(bad, "ibvs")


def test_objective_is_success_first_then_time():
    a = {"success_pct": 100.0, "median_time_to_success_s": 5.0}
    b = {"success_pct": 90.0, "median_time_to_success_s": 1.0}
    c = {"success_pct": 100.0, "median_time_to_success_s": 3.0}
    d = {"success_pct": 100.0, "median_time_to_success_s": None}
    assert sorted([a, b, c, d], key=objective) == [c, a, d, b]


def test_tune_writes_only_its_entry_and_make_uses_it(tmp_path, monkeypatch, capsys):
    cfg = tmp_path / "ibvs.yaml"
    cfg.write_text(yaml.safe_dump({"vs_gym/CirclePoint-v2": {"free": {"kwargs": {"gain": 3.0}}},
                                   ENV: {"panda": {"kwargs": {"gain": 0.7}}}}))
    args = ["tune", "--policy", "ibvs", "--env", ENV, "--robot", "free", "--grid", "lambda=0.05,2",
            "--episodes", "3", "--config-out", str(cfg)]
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    assert "best ibvs" in out and f"{TUNING.start}..{TUNING.start + 2}" in out
    data = yaml.safe_load(cfg.read_text())
    assert data["vs_gym/CirclePoint-v2"] == {"free": {"kwargs": {"gain": 3.0}}}  # untouched
    assert data[ENV]["panda"] == {"kwargs": {"gain": 0.7}}
    entry = data[ENV]["free"]
    assert entry["kwargs"] == {"gain": 2}  # 0.05/s cannot converge within the episode: 2 wins on success
    assert entry["tuned"]["seeds"] == [TUNING.start, TUNING.start + 2] and entry["tuned"]["episodes"] == 3
    assert not [p for p in tmp_path.iterdir() if p.name != "ibvs.yaml"]  # no temp files left

    monkeypatch.setattr(baselines, "CONFIG_DIR", tmp_path)
    env = gym.make(ENV, robot="free")
    try:
        assert baselines.make("ibvs", env).gain == 2.0
        assert baselines.make("ibvs", env, gain=0.3).gain == 0.3  # explicit kwargs override
        assert baselines.make("pbvs", env).gain == 1.0  # no pbvs.yaml: the class default
    finally:
        env.close()
    env = gym.make("vs_gym/CirclePoint-v2", robot="free")
    try:
        assert baselines.make("ibvs", env).gain == 3.0
    finally:
        env.close()


@pytest.mark.parametrize("extra, match", [
    (["--seed", "1000"], "leave the tuning range"),
    (["--episodes", "0"], "--episodes must be a positive integer"),
    (["--grid", "nope=1"], "unknown option"),
])
def test_bad_tune_arguments_write_nothing(tmp_path, capsys, extra, match):
    cfg = tmp_path / "g.yaml"
    args = ["tune", "--policy", "ibvs", "--env", ENV, "--grid", "lambda=1", "--episodes", "1",
            "--config-out", str(cfg), *extra]
    assert cli.main(args) == 2
    assert match in capsys.readouterr().err and not cfg.exists()


def test_shipped_gain_files_are_well_formed():
    for name in baselines.POLICIES:
        path = baselines.gains_path(name)
        if not path.is_file():
            continue
        data = yaml.safe_load(path.read_text())
        for env_id, per_robot in data.items():
            assert env_id in vs_gym.ENV_IDS
            for robot, entry in per_robot.items():
                assert robot in ("free", "panda") and isinstance(entry["kwargs"], dict)


def test_gain_files_ship_like_every_config():
    """Every config lives in the package that ships it, as a real folder (no symlinks anywhere in the checkout's
    tracked files), and the package data globs name them."""
    import subprocess
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    for folder in ("vs_gym/scenarios", "baselines/configs", "agents/configs", "agents/suites", "agents/splits",
                   "agents/sweeps"):
        assert (root / folder).is_dir() and not (root / folder).is_symlink(), folder
    assert not (root / "configs").exists()
    tracked = subprocess.run(["git", "ls-files", "-s"], cwd=root, capture_output=True, text=True).stdout
    assert not [line for line in tracked.splitlines() if line.startswith("120000")]  # git's mode of a symlink
    assert baselines.CONFIG_DIR.resolve() == (root / "baselines" / "configs").resolve()
    text = (root / "pyproject.toml").read_text()
    assert 'baselines = ["configs/*.yaml"]' in text
    assert '"suites/*.json", "suites/*.npz"' in text  # explicit-start files of the suites


def test_tune_writes_the_shipped_gains_only_when_asked(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(baselines, "CONFIG_DIR", tmp_path)
    args = ["tune", "--policy", "ibvs", "--env", ENV, "--grid", "lambda=2", "--episodes", "1"]
    assert cli.main(args) == 0
    assert "nothing written" in capsys.readouterr().out and not list(tmp_path.iterdir())
    assert cli.main([*args, "--write-shipped"]) == 0
    assert baselines.gains_path("ibvs").is_file()
    assert cli.main([*args, "--write-shipped", "--config-out", str(tmp_path / "x.yaml")]) == 2


def test_parse_grid_keeps_the_commas_of_mapping_values():
    grid = parse_grid(["ibvs={gain: 4, rcond: 0.01},{gain: 8}", "settle_scale=0.01,1"], "visibility-planner")
    assert grid == {"ibvs": [{"gain": 4, "rcond": 0.01}, {"gain": 8}], "settle_scale": [0.01, 1]}
    assert parse_grid(["lambda=0.5"], "visibility-planner") == {"gain": [0.5]}
    assert parse_grid(["lambda=0.5, 1,2"], "ibvs") == {"gain": [0.5, 1, 2]}  # spaces as before
    with pytest.raises(ValueError, match="not a comma-separated list"):
        parse_grid(["ibvs={gain: 4"], "visibility-planner")


def test_a_tiers_gains_update_the_plain_ones_in_that_tier_only(tmp_path, monkeypatch):
    (tmp_path / "ibvs.yaml").write_text(yaml.safe_dump({ENV: {"free": {
        "kwargs": {"gain": 3.0, "interaction": "current"},
        "tiers": {"robust": {"kwargs": {"gain": 0.5, "settle_px": 2, "settle_scale": 0.05}}}}}}))
    monkeypatch.setattr(baselines, "CONFIG_DIR", tmp_path)
    assert baselines.tuned_gains("ibvs", ENV, "free") == {"gain": 3.0, "interaction": "current"}
    assert baselines.tuned_gains("ibvs", ENV, "free", "hard") == {"gain": 3.0, "interaction": "current"}
    assert baselines.tuned_gains("ibvs", ENV, "free", "robust") == {"gain": 0.5, "interaction": "current",
                                                                      "settle_px": 2, "settle_scale": 0.05}
    env = gym.make(ENV, robot="free")
    try:
        plain, robust = baselines.make("ibvs", env), baselines.make("ibvs", env, tier="robust")
        assert (plain.gain, plain.settle_px) == (3.0, None)
        assert (robust.gain, robust.settle_px, robust.settle_scale, robust.interaction) == (0.5, 2.0, 0.05, "current")
        assert baselines.make("ibvs", env, tier="robust", settle_px=1.0).settle_px == 1.0  # explicit kwargs win
    finally:
        env.close()


def test_tune_robust_writes_the_tier_item_and_keeps_the_plain_gains(tmp_path, capsys):
    cfg = tmp_path / "ibvs.yaml"
    base = ["tune", "--policy", "ibvs", "--env", ENV, "--episodes", "2", "--config-out", str(cfg)]
    robust = [*base, "--tier", "robust", "--grid", "lambda=8", "settle_px=2", "settle_scale=0.02"]
    assert cli.main(robust) == 2  # no plain gains to update yet: refused, nothing written
    assert "tune the easy tier first" in capsys.readouterr().err and not cfg.exists()
    assert cli.main([*base, "--grid", "lambda=4"]) == 0
    cfg.write_text("# the file's own comment\n" + cfg.read_text().split("\n", 2)[2])  # replaces the default header
    assert cli.main(robust) == 0
    assert cfg.read_text().startswith("# the file's own comment\nvs_gym/")  # kept, and nothing else added
    assert "tier=robust" in capsys.readouterr().out
    entry = yaml.safe_load(cfg.read_text())[ENV]["free"]
    assert entry["kwargs"] == {"gain": 4}
    assert entry["tiers"]["robust"]["kwargs"] == {"gain": 8, "settle_px": 2, "settle_scale": 0.02}
    assert cli.main([*base, "--grid", "lambda=2"]) == 0  # retuning the plain gains keeps the tier's
    entry = yaml.safe_load(cfg.read_text())[ENV]["free"]
    assert entry["kwargs"] == {"gain": 2} and entry["tiers"]["robust"]["kwargs"]["gain"] == 8
    assert cli.main([*base, "--tier", "hard", "--grid", "lambda=2"]) == 2  # argparse: not a tuned tier
