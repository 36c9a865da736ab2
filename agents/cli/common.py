"""What the ``vs-gym`` commands share: the one-line-error parser, ``--env-kwargs`` parsing, the robot a command uses
and the notes a command prints on stderr.

Errors are one line on stderr and exit status 2; notes (the robot used by default, unpickling warnings) are one
line each on stderr, so stdout holds only a command's results.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any, NoReturn

import yaml

from agents.policyspec import PolicySpec
from vs_gym.env import ROBOTS

#: exit status of a refused command (argparse's, for every user error)
EXIT_USAGE = 2


class OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line (``vs-gym demo: error: ... (see vs-gym demo --help)``) and exit
    status 2, instead of argparse's usage block."""

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"{self.prog}: error: {one_line(message)} (see {self.prog} --help)\n")


def one_line(text: object) -> str:
    """``text`` on one line (the lines of a multi-line message joined with spaces)."""
    return " ".join(part.strip() for part in str(text).splitlines() if part.strip())


def note(message: str) -> None:
    """A one-line note on stderr (stdout holds the results)."""
    print(one_line(message), file=sys.stderr)


def warn(command: str, message: str) -> None:
    """A one-line warning of ``vs-gym command`` on stderr."""
    note(f"vs-gym {command}: warning: {message}")


def parse_env_kwargs(items: Sequence[str] | None) -> dict[str, Any]:
    """``["robot=free", "feature_noise_px=0.5"]`` -> dict, values parsed as YAML scalars (``--env-kwargs`` of every
    ``vs-gym`` subcommand). ValueError for an item without ``=``, an empty or repeated key or a value YAML cannot
    read (tags included: ``safe_load`` refuses them)."""
    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--env-kwargs expects key=value, got {item!r}")
        k, v = item.split("=", 1)
        k = k.strip()
        if not k:
            raise ValueError(f"--env-kwargs expects key=value, got {item!r} (no key)")
        if k in out:
            raise ValueError(f"--env-kwargs sets {k!r} twice")
        try:
            out[k] = yaml.safe_load(v)
        except yaml.YAMLError as e:
            raise ValueError(f"--env-kwargs {k}: cannot read {v!r} as a YAML value ({one_line(e)})") from e
    return out


def check_robot(robot: object, where: str) -> str:
    """``robot`` if it is one of :data:`vs_gym.env.ROBOTS`, else ValueError naming ``where`` it came from."""
    if not isinstance(robot, str) or robot not in ROBOTS:
        raise ValueError(f"{where}: robot {robot!r} is not one of {list(ROBOTS)}")
    return robot


def resolve_robot(command: str, explicit: str | None, env_kwargs: dict[str, Any], default: str) -> str:
    """The robot a command uses: ``--robot`` (``explicit``), else ``--env-kwargs robot=``, else ``default`` (then a
    note ``robot: <default> (default for <command>)`` is printed). ValueError when both are given and disagree, or
    for an unknown robot."""
    given = env_kwargs.get("robot")
    if given is not None:
        check_robot(given, "--env-kwargs")
    if explicit is not None:
        check_robot(explicit, "--robot")
        if given is not None and given != explicit:
            raise ValueError(f"--robot {explicit} disagrees with --env-kwargs robot={given}; give one of them")
        return explicit
    if given is not None:
        return str(given)
    note(f"robot: {default} (default for {command})")
    return default


def suite_robot_note(suite: Any) -> None:
    """``robot: panda (the env's default: suite S names none)`` for a suite whose kwargs name no robot (a suite
    that names one gives it explicitly)."""
    if "robot" not in suite.env_kwargs:
        note(f"robot: {suite.robot} (the env's default: suite {suite.name} names none)")


def check_count(value: object, flag: str, minimum: int = 1) -> int:
    """``value`` if it is an integer >= ``minimum``, else ValueError naming ``flag``."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        kind = "positive" if minimum == 1 else ("non-negative" if minimum == 0 else f">= {minimum}")
        raise ValueError(f"{flag} must be a {kind} integer, got {value!r}")
    return value


def unpickling_warning(command: str, specs: Sequence[str]) -> None:
    """One warning line per ``PATH.zip`` policy: loading it unpickles it (and its ``vecnormalize.pkl``), which
    can run any code in it. Any other item (a spec of another kind, a flag) is passed over."""
    for spec in specs:
        if PolicySpec.classify(spec) == "zip":
            warn(command, f"{spec} is loaded with pickle, which can run code in the file: load only .zip files "
                          "you trust (vs-gym zoo convert makes a pickle-free .json agent)")


__all__ = ["EXIT_USAGE", "OneLineParser", "check_count", "check_robot", "note", "one_line", "parse_env_kwargs",
           "resolve_robot", "suite_robot_note", "unpickling_warning", "warn"]
