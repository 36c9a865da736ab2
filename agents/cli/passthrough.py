"""Commands whose parser lives in the module that does the work (``vs-gym zoo|distill|imitate|curves ARGS`` run
``python -m agents.learn.zoo|distill|imitate|curves ARGS``): the arguments after the command name are handed over
unparsed."""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Callable, Iterator, Sequence
from typing import Any, NoReturn

from agents.cli.common import EXIT_USAGE, one_line


def passthrough_parser(subparsers: Any, name: str, help: str, module: str) -> argparse.ArgumentParser:
    """A subparser that takes every argument after ``name`` as they are (its own ``--help`` included): ``vs-gym
    NAME ...`` is ``python -m MODULE ...``."""
    p = subparsers.add_parser(name, help=help, add_help=False,
                              description=f"{help}; the same as python -m {module} (vs-gym {name} --help: its "
                                          "options)")
    p.add_argument("argv", nargs=argparse.REMAINDER, help=f"the arguments of python -m {module}")
    return p


@contextlib.contextmanager
def one_line_errors(command: str) -> Iterator[None]:
    """While inside, a plain ``argparse.ArgumentParser``'s usage error is one line, ``vs-gym COMMAND: error: ...``,
    and exit status 2 (the delegated modules build their own parsers)."""
    original = argparse.ArgumentParser.error

    def error(self: argparse.ArgumentParser, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, f"vs-gym {command}: error: {one_line(message)} (see vs-gym {command} --help)\n")

    argparse.ArgumentParser.error = error  # type: ignore[method-assign]
    try:
        yield
    finally:
        argparse.ArgumentParser.error = original  # type: ignore[method-assign]


def run_main(main: Callable[..., int], argv: Sequence[str], command: str) -> int:
    """``main(argv, prog="vs-gym COMMAND")``'s exit status (its usage and help name the command); a
    ``SystemExit`` of its parser (``--help``, a usage error) as its code."""
    try:
        with one_line_errors(command):
            return int(main(list(argv), prog=f"vs-gym {command}") or 0)
    except SystemExit as e:
        if e.code is None or isinstance(e.code, int):
            return int(e.code or 0)
        print(f"vs-gym {command}: error: {one_line(e.code)}", file=sys.stderr)
        return 1
