"""A benchmark's results on a docs page: the block between ``<!-- NAME:begin -->`` and ``<!-- NAME:end -->``,
replaced in place (or appended when the page has no markers), written atomically, so that a page's measured figures
are what the script printed and nothing else on the page changes."""

from __future__ import annotations

import argparse
import os
import shlex
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.atomic import atomic_write  # noqa: E402


def add_option(parser: argparse.ArgumentParser, name: str) -> None:
    """The scripts' ``--markdown PATH`` option (write the results into the block ``name`` of PATH)."""
    begin, end = markers(name)
    parser.add_argument("--markdown", type=Path, default=None, metavar="PATH",
                        help=f"also write the results between {begin} and {end} of PATH (atomically)")


def command(script: str, argv: list[str] | None = None) -> str:
    """The command line that runs ``script`` (a benchmark's ``__file__``) with ``argv`` (default: this process's
    arguments), as a page quotes it: ``python3 benchmarks/<script> ...``."""
    raw = sys.argv[1:] if argv is None else argv
    return "python3 " + shlex.join([f"benchmarks/{Path(script).name}", *raw])


def publish(path: Path, name: str, script: str, argv: list[str] | None, body: str, note: str = "",
            env: tuple[str, ...] = ()) -> None:
    """Write ``body`` into the block ``name`` of ``path`` under the line every block starts with: ``Command:
    `VAR=value ... python3 benchmarks/<script> ...``` (:func:`command`; ``env``: variables quoted with the values
    this process ran with) and `` (note)`` when given."""
    prefix = "".join(f"{v}={shlex.quote(os.environ.get(v, ''))} " for v in env)
    write(path, name, f"Command: `{prefix}{command(script, argv)}`" + (f" ({note})" if note else "") + f"\n\n{body}")


def markers(name: str) -> tuple[str, str]:
    """The begin and end markers of the block ``name``."""
    return f"<!-- {name}:begin -->", f"<!-- {name}:end -->"


def splice(existing: str | None, block: str, name: str) -> str:
    """``existing`` with its block ``name`` replaced by ``block`` (which carries the markers), or ``block`` appended
    after a blank line when ``existing`` has no markers; ValueError when the markers are not exactly one pair."""
    begin, end = markers(name)
    if existing is None or existing == "":
        return block + "\n"
    nb, ne = existing.count(begin), existing.count(end)
    if nb == ne == 0:
        return existing + ("\n" if existing.endswith("\n") else "\n\n") + block + "\n"
    i, j = existing.find(begin), existing.find(end)
    if nb != 1 or ne != 1 or j < i:
        raise ValueError(f"expected one {begin} ... {end} pair in order, found {nb} begin and {ne} end markers")
    return existing[:i] + block + existing[j + len(end):]


def read(path: Path) -> str | None:
    """The page's text, or None if it does not exist."""
    return path.read_text(encoding="utf-8") if path.exists() else None


def check(path: Path, name: str) -> None:
    """ValueError (or OSError) now if ``path`` could not take the block ``name``: before measuring, not after."""
    begin, end = markers(name)
    splice(read(path), f"{begin}\n{end}", name)


def write(path: Path, name: str, body: str) -> None:
    """Replace the block ``name`` of ``path`` by ``body`` between its markers (atomically)."""
    begin, end = markers(name)
    atomic_write(path, splice(read(path), f"{begin}\n{body.strip()}\n{end}", name))
