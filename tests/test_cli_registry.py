"""The ``vs-gym`` command registry: one module per command under ``agents/cli/``, no import cycle through the
package, every option documented, one-line usage errors, and the ``python -m`` entry points still working."""

from __future__ import annotations

import argparse
import ast
import subprocess
import sys
from pathlib import Path

import pytest

from agents import cli
from agents.cli import COMMANDS, build_parser, main

ROOT = Path(__file__).resolve().parents[1]
CLI_DIR = ROOT / "agents" / "cli"
EXPECTED = ("demo", "train", "evaluate", "compare", "leaderboard", "tune", "sweep", "zoo", "distill", "imitate",
            "curves")
PASSTHROUGH = {"zoo": "agents.learn.zoo", "distill": "agents.learn.distill", "imitate": "agents.learn.imitate",
               "curves": "agents.learn.curves"}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path, known: set[str]) -> set[str]:
    """Project modules ``path`` imports anywhere; ``from pkg import name`` imports ``pkg`` (its ``__init__``) and,
    where ``pkg.name`` is a module, that module too (the rule of tests/test_architecture.py)."""
    me = _module_name(path)
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names if a.name in known)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = me.split(".") if path.name == "__init__.py" else me.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod in known:
                out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names if f"{mod}.{a.name}" in known)
    out.discard(me)
    return out


def _graph() -> dict[str, set[str]]:
    mods = {_module_name(p): p for pkg in ("agents", "baselines", "vs_gym") for p in sorted((ROOT / pkg).rglob("*.py"))}
    return {m: _imports(p, set(mods)) for m, p in mods.items()}


def _reaches(graph: dict[str, set[str]], start: str, goal: str) -> bool:
    seen, todo = set(), list(graph.get(start, ()))
    while todo:
        m = todo.pop()
        if m == goal:
            return True
        if m not in seen:
            seen.add(m)
            todo.extend(graph.get(m, ()))
    return False


def test_cli_is_a_package_with_one_module_per_command() -> None:
    assert (CLI_DIR / "__init__.py").is_file() and (CLI_DIR / "__main__.py").is_file()
    assert not (ROOT / "agents" / "cli.py").exists()
    assert tuple(COMMANDS) == EXPECTED
    for name, module in COMMANDS.items():
        assert module.__name__ == f"agents.cli.{name}" and module.NAME == name
        assert callable(module.register) and callable(module.run)
    assert 'vs-gym = "agents.cli:main"' in (ROOT / "pyproject.toml").read_text()


def test_no_module_the_cli_package_imports_imports_it_back() -> None:
    graph = _graph()
    for mod in graph["agents.cli"]:
        assert not _reaches(graph, mod, "agents.cli"), f"{mod} imports agents.cli back (an import cycle)"
    assert not any("agents.cli" in deps for m, deps in graph.items() if not m.startswith("agents.cli")), \
        "only the cli package itself may import it"


def test_every_option_of_every_command_has_help() -> None:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    assert set(sub.choices) == set(EXPECTED)
    for name, p in sub.choices.items():
        assert p.description, f"vs-gym {name} has no description"
        missing = [a.option_strings[0] for a in p._actions if a.option_strings and not a.help]
        assert not missing, f"vs-gym {name}: options without help: {missing}"


@pytest.mark.parametrize("argv, match", [
    (["nope"], "invalid choice"),
    (["evaluate", "--policy", "ibvs"], "one of the arguments --env --suite is required"),
    (["demo", "--episodes", "x"], "invalid int value"),
    (["compare", "--suite", "pointsface-free-easy"], "--policies"),
    (["zoo", "ship"], "run_dir"),
    (["distill", "run", "--robot", "free", "--out", "x", "--iterations", "0"], "--iterations must be >= 1"),
])
def test_usage_errors_are_one_line_with_exit_status_2(argv, match, capsys) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("vs-gym") and match in err[0]


@pytest.mark.parametrize("name", EXPECTED)
def test_help_of_every_command(name, capsys) -> None:
    assert main([name, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: vs-gym {name} ")  # a passthrough command's module parser too


def test_python_m_entry_points_still_work() -> None:
    for module in ("agents.cli", *PASSTHROUGH.values()):
        r = subprocess.run([sys.executable, "-m", module, "--help"], capture_output=True, text=True, cwd=ROOT)
        want = "usage: vs-gym" if module == "agents.cli" else f"usage: python -m {module}"
        assert r.returncode == 0 and r.stdout.startswith(want), (module, r.stderr)
    r = subprocess.run([sys.executable, "-m", "agents.cli", "demo", "--robot", "free", "--policy", "nf"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0 and r.stdout.splitlines()[-1] == "success 1/1", r.stderr


def test_passthrough_commands_call_the_modules_main(monkeypatch) -> None:
    seen = {}
    for name, module in PASSTHROUGH.items():
        target = sys.modules[module]
        monkeypatch.setattr(target, "main", lambda argv, prog=None, _n=name: seen.setdefault(_n, list(argv)) and 0)
    assert main(["zoo", "ship", "runs/x", "--robot", "free"]) == 0
    assert main(["distill", "--help"]) == 0  # handed over unparsed, its own --help included
    assert main(["curves", "collect", "runs/a", "runs/b", "--out", "c.csv"]) == 0
    assert seen == {"zoo": ["ship", "runs/x", "--robot", "free"], "distill": ["--help"],
                    "curves": ["collect", "runs/a", "runs/b", "--out", "c.csv"]}


def test_curves_collect_through_vs_gym_reports_a_bad_run_in_one_line(tmp_path, capsys) -> None:
    out = tmp_path / "curves.csv"
    assert main(["curves", "collect", str(tmp_path / "missing"), "--out", str(out)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1 and not out.exists()


def test_the_old_module_functions_are_still_reachable() -> None:
    from agents.cli.common import parse_env_kwargs
    from agents.cli.demo import run_demo

    assert parse_env_kwargs(["robot=free", "feature_noise_px=0.5"]) == {"robot": "free", "feature_noise_px": 0.5}
    assert callable(run_demo) and cli.main is main


def test_the_registry_imports_no_training_stack() -> None:
    """``vs-gym demo`` needs only the base install: importing every command module pulls in neither torch,
    Stable-Baselines3, the RL Zoo nor Ray (the commands import them when they run)."""
    heavy = ("torch", "stable_baselines3", "rl_zoo3", "ray")
    code = f"import sys, agents.cli; print([m for m in {heavy!r} if m in sys.modules])"
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0 and r.stdout.strip() == "[]", (r.stdout, r.stderr)
