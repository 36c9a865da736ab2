"""The ``vs-gym`` console script (also ``python -m agents.cli``): one registry of commands, one module each.

``demo`` needs only the base install; ``train``, ``evaluate``, ``compare``, ``leaderboard``, ``tune``, ``sweep``,
``zoo``, ``distill``, ``imitate`` and ``curves`` are the ``[train]`` extra's (Stable-Baselines3 and torch are
imported when a command needs them). Each command module has ``NAME``, ``register(subparsers)`` and ``run(args) ->
int``; a ``PASSTHROUGH`` one (``zoo``, ``distill``, ``imitate``, ``curves``) hands its arguments to the ``main`` of
the module that does the work, as ``python -m agents.learn.zoo`` does. User errors are one line on stderr and exit
status 2, with no traceback.

It lives outside :mod:`vs_gym` so that the environment package never imports :mod:`agents` or :mod:`baselines`.
The command modules never import this package (no import cycle); what they share is :mod:`agents.cli.common`.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from types import ModuleType

import gymnasium as gym

from agents.bench.backends import TasksFailed

from . import compare, curves, demo, distill, evaluate, imitate, leaderboard, sweep, train, tune, zoo
from .common import EXIT_USAGE, OneLineParser, one_line

#: the commands, in ``vs-gym --help`` order: name -> module (``register``, ``run``)
COMMANDS: dict[str, ModuleType] = {m.NAME: m for m in (demo, train, evaluate, compare, leaderboard, tune, sweep, zoo,
                                                       distill, imitate, curves)}
#: the exceptions that are a user's error: one line, exit status 2
USER_ERRORS = (ValueError, OSError, gym.error.Error)


def build_parser() -> argparse.ArgumentParser:
    """The ``vs-gym`` parser with every command of :data:`COMMANDS`."""
    parser = OneLineParser(prog="vs-gym", description="Constrained visual-servoing benchmark.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in COMMANDS.values():
        module.register(sub)
    return parser


def run_command(name: str, args: argparse.Namespace) -> int:
    """``COMMANDS[name].run(args)``; a user error (:data:`USER_ERRORS`, a missing ``[train]`` extra) becomes a
    one-line message ``vs-gym NAME: error: ...`` and exit status 2."""
    try:
        return int(COMMANDS[name].run(args) or 0)
    except ImportError as e:  # Stable-Baselines3 / torch missing
        print(f"vs-gym {name}: error: {one_line(e)} (install the [train] extra: pip install -e '.[train]')",
              file=sys.stderr)
        return EXIT_USAGE
    except USER_ERRORS as e:
        print(f"vs-gym {name}: error: {one_line(e)}", file=sys.stderr)
        return EXIT_USAGE
    except TasksFailed as e:  # what finished was written by the command; name what did not
        err = e.user_error()
        if err is not None:
            print(f"vs-gym {name}: error: {one_line(err)}", file=sys.stderr)
            return EXIT_USAGE
        for task, reason in e.failed.items():
            print(f"vs-gym {name}: {task}: failed: {reason}", file=sys.stderr)
        return 1


def main(argv: Sequence[str] | None = None) -> int:
    """The ``vs-gym`` console script: the exit status of the command (``--help``: 0, a usage error: 2)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    if argv and argv[0] in COMMANDS and getattr(COMMANDS[argv[0]], "PASSTHROUGH", False):
        # argparse cannot hand "--help" or a leading option over unparsed: pass everything after the name as is
        return run_command(argv[0], argparse.Namespace(command=argv[0], argv=argv[1:]))
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        return e.code if isinstance(e.code, int) else (0 if e.code is None else EXIT_USAGE)
    return run_command(args.command, args)


__all__ = ["COMMANDS", "USER_ERRORS", "build_parser", "main", "run_command"]
