"""What hurt a new user of ``vs-gym demo|evaluate|compare`` (issue 19, "Tried as a new user would"), each reproduced:
one-line errors with exit status 2 that leave nothing behind, one way to name the robot, the robot printed when
it is a default, the suites' seeds, the leaderboard's ``--policies`` syntax and a warning before unpickling."""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from agents.cli import main
from agents.seeds import SUITE, TRAINING

ENV = "vs_gym/PointsFace-v2"


def _err_lines(capsys: pytest.CaptureFixture) -> list[str]:
    return capsys.readouterr().err.strip().splitlines()


def _one_line_error(capsys: pytest.CaptureFixture, match: str) -> str:
    """The one error line (notes such as ``robot: ...`` may come before it); no traceback."""
    lines = _err_lines(capsys)
    errors = [ln for ln in lines if ": error: " in ln]
    assert len(errors) == 1 and lines[-1] == errors[0], lines
    assert match in errors[0] and not any("Traceback" in ln for ln in lines), lines
    return errors[0]


# ------------------------------------------------------------------------------------------------ evaluate --env
def test_evaluate_misspelt_env_id_is_a_one_line_error(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["evaluate", "--env", "vs_gym/PointFace-v1", "--policy", "ibvs"]) == 2
    line = _one_line_error(capsys, "unknown env id 'vs_gym/PointFace-v1'")
    assert "did you mean 'vs_gym/PointsFace-v2'" in line
    assert list(tmp_path.iterdir()) == []


def test_evaluate_env_seeds_from_the_suite_range_by_default(tmp_path, capsys) -> None:
    out = tmp_path / "e"
    assert main(["evaluate", "--env", ENV, "--policy", "ibvs", "--episodes", "2", "--out", str(out)]) == 0
    body = json.loads((out / "ibvs.json").read_text())
    assert body["suite"]["seed"] == SUITE.start and body["suite"]["name"] == f"pointsface-free-s{SUITE.start}"
    assert [e["seed"] for e in body["episodes"]] == [SUITE.start, SUITE.start + 1]
    assert all(s not in TRAINING for s in (e["seed"] for e in body["episodes"]))
    err = _err_lines(capsys)
    assert "robot: free (default for evaluate --env)" in err and not any("warning" in ln for ln in err)


def test_evaluate_seed_help_names_the_suite_range(capsys) -> None:
    assert main(["evaluate", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert f"default {SUITE.start}" in text and f"[{SUITE.start}, {SUITE.stop})" in text


def test_evaluate_explicit_training_seeds_are_run_with_a_warning(tmp_path, capsys) -> None:
    out = tmp_path / "e"
    assert main(["evaluate", "--env", ENV, "--policy", "ibvs", "--episodes", "1", "--seed", "3", "--out",
                 str(out)]) == 0
    assert json.loads((out / "ibvs.json").read_text())["episodes"][0]["seed"] == 3
    warnings = [ln for ln in _err_lines(capsys) if "warning" in ln]
    assert len(warnings) == 1 and "training seed range" in warnings[0]


def test_evaluate_env_kwargs_robot_is_not_noted_and_a_bad_robot_is_an_error(tmp_path, capsys) -> None:
    out = tmp_path / "e"
    args = ["evaluate", "--env", ENV, "--policy", "ibvs", "--episodes", "1", "--out", str(out)]
    assert main([*args, "--env-kwargs", "robot=Free"]) == 2
    _one_line_error(capsys, "robot 'Free' is not one of")
    assert not out.exists()
    assert main([*args, "--env-kwargs", "robot=free"]) == 0
    assert not any(ln.startswith("robot:") for ln in _err_lines(capsys))


@pytest.mark.parametrize("kw, match", [
    ("robot=!!python/object/apply:os.system ['true']", "cannot read"),
    ("=3", "no key"),
    ("nokey", "key=value"),
])
def test_bad_env_kwargs_are_one_line_errors(tmp_path, capsys, kw, match) -> None:
    out = tmp_path / "e"
    assert main(["evaluate", "--env", ENV, "--policy", "ibvs", "--out", str(out), "--env-kwargs", kw]) == 2
    _one_line_error(capsys, match)
    assert not out.exists()


def test_suite_errors_from_the_file_system_are_one_line(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["evaluate", "--suite", "x" * 300, "--policy", "ibvs"]) == 2
    _one_line_error(capsys, "vs-gym evaluate: error:")
    (tmp_path / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    (tmp_path / "deep.yaml").write_text(f"env_id: {ENV}\nenv_kwargs: {{robot: free}}\nseed: 1000\nstarts: deep.json\n")
    assert main(["evaluate", "--suite", str(tmp_path / "deep.yaml"), "--policy", "ibvs"]) == 2
    _one_line_error(capsys, "nested too deeply")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["deep.json", "deep.yaml"]


# ------------------------------------------------------------------------------------------------ demo
def test_demo_env_kwargs_robot_overrides_the_default(capsys) -> None:
    assert main(["demo", "--policy", "nf", "--env-kwargs", "robot=free"]) == 0
    cap = capsys.readouterr()
    assert cap.out.splitlines()[0] == f"{ENV}  robot=free  policy=nf" and "robot:" not in cap.err


def test_demo_robot_flag_agreeing_with_env_kwargs_is_fine(capsys) -> None:
    assert main(["demo", "--policy", "nf", "--robot", "free", "--env-kwargs", "robot=free"]) == 0
    assert "robot=free" in capsys.readouterr().out


def test_demo_robot_flag_disagreeing_with_env_kwargs_is_a_one_line_error(capsys) -> None:
    assert main(["demo", "--robot", "panda", "--env-kwargs", "robot=free"]) == 2
    _one_line_error(capsys, "--robot panda disagrees with --env-kwargs robot=free")


def test_demo_prints_its_default_robot(capsys) -> None:
    assert main(["demo", "--policy", "nf"]) == 0
    cap = capsys.readouterr()
    assert "robot: panda (default for demo)" in cap.err.splitlines() and "robot=panda" in cap.out


@pytest.mark.parametrize("extra, match", [
    (["--episodes", "-1"], "--episodes must be a positive integer"),
    (["--episodes", "0"], "--episodes must be a positive integer"),
    (["--seed", "-1"], "--seed must be a non-negative integer"),
    (["--env-kwargs", "robot=Free"], "robot 'Free' is not one of"),
])
def test_demo_bad_numbers_are_one_line_errors(capsys, extra, match) -> None:
    assert main(["demo", *extra]) == 2
    _one_line_error(capsys, match)
    assert capsys.readouterr().out == ""


def test_demo_has_a_description_and_documented_options(capsys) -> None:
    assert main(["demo", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "Run an analytic reference policy" in text
    for flag, words in (("--robot", "camera mount"), ("--seed", "SEED+k"), ("--episodes", "episodes to run")):
        assert f"{flag} " in text and words in text


# ------------------------------------------------------------------------------------------------ other commands
def test_train_and_tune_print_their_default_robot(tmp_path, capsys, monkeypatch) -> None:
    import agents.cli.train as cli_train

    calls = []
    monkeypatch.setattr(cli_train, "train", lambda *a, **k: calls.append(k["env_kwargs"]) or tmp_path / "model.zip")
    assert main(["train", "--algo", "sac", "--env", ENV, "--out", str(tmp_path / "r")]) == 0
    assert "robot: free (default for train)" in _err_lines(capsys)
    assert main(["train", "--algo", "sac", "--env", ENV, "--env-kwargs", "robot=panda"]) == 0
    assert not any(ln.startswith("robot:") for ln in _err_lines(capsys)) and calls[-1] == {"robot": "panda"}
    assert main(["tune", "--policy", "ibvs", "--env", ENV, "--grid", "nope", "--dry-run"]) == 2
    lines = _err_lines(capsys)
    assert lines[0] == "robot: free (default for tune)" and lines[-1].startswith("vs-gym tune: error:")


# ------------------------------------------------------------------------------------------------ compare
def _board(out: Path) -> dict:
    from agents.bench.compare import TIMING_KEYS

    return {k: {kk: vv for kk, vv in v.items() if kk not in TIMING_KEYS}
            for k, v in json.loads((out / "leaderboard.json").read_text())["policies"].items()}


def test_compare_takes_space_and_comma_separated_policies(tmp_path, capsys) -> None:
    base = ["compare", "--suite", "pointsface-free-easy", "--episodes", "1"]
    assert main([*base, "--policies", "ibvs", "pbvs", "--out", str(tmp_path / "space")]) == 0
    assert main([*base, "--policies", "ibvs,pbvs", "--out", str(tmp_path / "comma")]) == 0
    assert list(_board(tmp_path / "space")) == ["ibvs", "pbvs"]
    assert _board(tmp_path / "space") == _board(tmp_path / "comma")


@pytest.mark.parametrize("policies, match", [
    (["a/sac.json", "a_sac.json"], "would both write a_sac.json"),
    (["a/sac.json,a_sac.zip"], "would both write a_sac.json"),
    (["ibvs", "leaderboard.zip"], "the leaderboard's own file"),
    (["ibvs", "ibvs"], "lists a policy twice"),
])
def test_compare_refuses_colliding_labels_before_anything_runs(tmp_path, capsys, policies, match) -> None:
    out = tmp_path / "cmp"
    assert main(["compare", "--suite", "pointsface-free-easy", "--policies", *policies, "--out", str(out)]) == 2
    _one_line_error(capsys, match)
    assert not out.exists()


def test_refused_compare_leaves_no_folder(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.chdir(tmp_path)
    assert main(["compare", "--suite", "pointsface-free-easy", "--policies", "ibvs", "nope", "--episodes", "1"]) == 2
    _one_line_error(capsys, "unknown policy 'nope'")
    assert list(tmp_path.iterdir()) == []


# ------------------------------------------------------------------------------------------------ .zip policies
@pytest.mark.parametrize("command", ["evaluate", "compare"])
def test_zip_policies_warn_that_they_are_unpickled(tmp_path, capsys, command) -> None:
    model = tmp_path / "model.zip"
    model.write_bytes(b"not a zip")
    out = tmp_path / "out"
    if command == "evaluate":
        args = ["evaluate", "--env", ENV, "--policy", str(model), "--episodes", "1", "--out", str(out)]
    else:
        args = ["compare", "--suite", "pointsface-free-easy", "--policies", "ibvs", str(model), "--episodes", "1",
                "--out", str(out)]
    assert main(args) == 2
    lines = _err_lines(capsys)
    warnings = [ln for ln in lines if "warning" in ln]
    assert len(warnings) == 1 and str(model) in warnings[0] and "pickle" in warnings[0] and "trust" in warnings[0]
    assert lines.index(warnings[0]) < len(lines) - 1 and "model.zip" in lines[-1]  # before the load fails
    assert not out.exists()


def test_json_and_baseline_policies_give_no_unpickling_warning(tmp_path, capsys) -> None:
    assert main(["evaluate", "--env", ENV, "--policy", "ibvs", "--episodes", "1", "--out", str(tmp_path)]) == 0
    assert not any("pickle" in ln for ln in _err_lines(capsys))
    assert os.listdir(tmp_path) and not any(n.endswith(".lock") for n in os.listdir(tmp_path))
