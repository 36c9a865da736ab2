"""The ``vs-gym`` console script: ``demo`` for every reference policy, and clear errors."""

from __future__ import annotations

import shutil
import subprocess

import pytest

import baselines
from agents.cli import main


@pytest.mark.parametrize("policy", sorted(baselines.POLICIES))
def test_demo_runs_every_policy_and_prints_the_outcome(policy: str, capsys: pytest.CaptureFixture) -> None:
    assert main(["demo", "--policy", policy, "--robot", "free", "--episodes", "2"]) == 0
    out = capsys.readouterr().out
    assert out.count("episode ") == 2 and "success " in out.splitlines()[-1]


def test_demo_nf_succeeds_on_the_default_scenario(capsys: pytest.CaptureFixture) -> None:
    main(["demo", "--policy", "nf", "--episodes", "3"])  # default robot: the Panda
    assert capsys.readouterr().out.splitlines()[-1] == "success 3/3"


def test_demo_unknown_policy_is_a_clear_error(capsys: pytest.CaptureFixture) -> None:
    assert main(["demo", "--policy", "nope"]) == 2
    err = capsys.readouterr().err
    assert "unknown policy 'nope'" in err and len(err.strip().splitlines()) == 1


def test_console_script_is_installed() -> None:
    exe = shutil.which("vs-gym")
    assert exe is not None
    out = subprocess.run([exe, "--help"], capture_output=True, text=True, check=True).stdout
    for cmd in ("demo", "train", "evaluate", "compare"):
        assert cmd in out
