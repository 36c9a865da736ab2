"""One parser of policy specs (``NAME``, ``zoo:ALGO``, ``PATH.zip``, ``PATH.json``): every command accepts the same."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import baselines
from agents import cli
from agents.bench import leaderboard
from agents.cli.common import unpickling_warning
from agents.policyspec import ZOO_NAMES, PolicyFileNotFoundError, PolicySpec, PolicySpecError

ROOT = Path(__file__).resolve().parents[1]
AGENT_JSON = "agents/zoo/pointsface/free/sac.json"  # a shipped agent description, named by its path


def test_the_four_kinds():
    assert PolicySpec.parse("ibvs") == PolicySpec("ibvs", "baseline", "ibvs")
    assert PolicySpec.parse("zoo:sac") == PolicySpec("zoo:sac", "zoo", "sac")
    zoo_json = str(ROOT / AGENT_JSON)
    spec = PolicySpec.parse(zoo_json)
    assert (spec.kind, spec.name, spec.path) == ("json", zoo_json, Path(zoo_json))
    assert spec.has_description and spec.is_agent and not spec.unpickles
    z = PolicySpec.parse("runs/x/model.zip", check_file=False)
    assert (z.kind, z.label, z.unpickles, z.has_description) == ("zip", "runs_x_model", True, False)
    assert PolicySpec.parse(spec) is spec and str(spec) == zoo_json
    assert all(PolicySpec.parse(f"zoo:{n}").name == n for n in ZOO_NAMES)
    assert all(PolicySpec.parse(n).kind == "baseline" for n in baselines.POLICIES)


@pytest.mark.parametrize("text, match", [
    ("nope", r"unknown policy 'nope'; use one of \['barrier-potential', 'ibvs'"),
    ("zoo:dqn", r"unknown algorithm 'dqn' in zoo:dqn; choose one of \['ppo', 'sac', 'td3', 'pixels'\]"),
    ("model.pt", r"unknown policy 'model.pt': a model file must end in .zip .* or .json"),
    ("runs/x", r"unknown policy 'runs/x'"),
    ("", r"empty policy spec"),
])
def test_bad_specs_are_one_line_value_errors_naming_the_spec(text, match):
    with pytest.raises(PolicySpecError, match=match) as e:
        PolicySpec.parse(text)
    assert isinstance(e.value, ValueError) and "\n" not in str(e.value)


def test_a_missing_file_is_both_a_value_and_a_file_not_found_error(tmp_path):
    for suffix in (".zip", ".json"):
        with pytest.raises(PolicyFileNotFoundError, match=r"model file '.*missing\S*' does not exist") as e:
            PolicySpec.parse(str(tmp_path / f"missing{suffix}"))
        assert isinstance(e.value, ValueError) and isinstance(e.value, FileNotFoundError)
    (tmp_path / "d.json").mkdir()
    with pytest.raises(PolicySpecError, match="is not a file"):
        PolicySpec.parse(str(tmp_path / "d.json"))
    assert PolicySpec.parse(str(tmp_path / "missing.zip"), check_file=False).kind == "zip"


def test_classify_checks_the_form_only():
    assert [PolicySpec.classify(t) for t in ("ibvs", "zoo:x", "a.zip", "a.json", "nope", "--out", ".zip", "")] == \
        ["baseline", "zoo", "zip", "json", None, None, None, None]


def test_only_zip_specs_warn_of_unpickling(capsys):
    unpickling_warning("zoo", ["convert", "m.zip", "--algo", "sac", "--out", "x/sac.json", "ibvs", "zoo:sac"])
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "m.zip" in err[0] and "pickle" in err[0]


def test_leaderboard_accepts_a_json_agent_that_evaluate_accepts(tmp_path, monkeypatch):
    """The leaderboard used to refuse ``PATH.json`` ("unknown policy ...; use one of ..., zoo:ALGO or PATH.zip")
    while ``evaluate --policy PATH.json`` ran it."""
    monkeypatch.chdir(ROOT)  # the spec is a path relative to the checkout, as a user would type it
    ev = tmp_path / "ev"
    assert cli.main(["evaluate", "--suite", "pointsface-free-easy", "--policy", AGENT_JSON, "--episodes", "1",
                     "--out", str(ev)]) == 0
    by_evaluate = json.loads((ev / "agents_zoo_pointsface_free_sac.json").read_text())
    md, paths = leaderboard.leaderboard(["pointsface-free-easy"], [AGENT_JSON, "zoo:sac"], 1, tmp_path / "docs",
                                        json_path=tmp_path / "all.json", log=lambda m: None)
    body = json.loads((tmp_path / "all.json").read_text())
    results = {r["policy"]: r for r in body["suites"][0]["results"]}
    assert set(results) == {AGENT_JSON, "zoo:sac"} and not body["suites"][0].get("skipped")
    # the same agent by path and by zoo name, and as evaluate ran it: the same episodes
    for r in (results[AGENT_JSON], results["zoo:sac"]):
        assert r["summary"]["success_pct"] == by_evaluate["summary"]["success_pct"]
        assert [e["steps"] for e in r["episodes"]] == [e["steps"] for e in by_evaluate["episodes"]]
    assert f"`{AGENT_JSON}`" in md or AGENT_JSON in md


def test_every_command_refuses_the_same_bad_spec_in_one_line(tmp_path, capsys):
    runs = {
        "evaluate": ["evaluate", "--suite", "pointsface-free-easy", "--episodes", "1", "--policy"],
        "compare": ["compare", "--suite", "pointsface-free-easy", "--episodes", "1", "--policies", "ibvs"],
        "leaderboard": ["leaderboard", "--suites", "pointsface-free-easy", "--episodes", "1", "--policies"],
    }
    for bad, match in (("model.pt", "unknown policy 'model.pt'"), ("zoo:dqn", "unknown algorithm 'dqn'"),
                       (str(tmp_path / "gone.json"), "does not exist")):
        for name, args in runs.items():
            out = tmp_path / name
            assert cli.main([*args, bad, "--out", str(out)]) == 2, (name, bad)
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and match in err[0], (name, bad, err)
            assert not out.exists()
