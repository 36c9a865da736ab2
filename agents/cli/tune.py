"""``vs-gym tune``: grid-search an analytic policy's gains on the tuning seeds (its parser:
:mod:`agents.bench.tune`)."""

from __future__ import annotations

import argparse
from typing import Any

from agents.bench.tune import add_parser
from agents.cli.common import check_robot, note

NAME = "tune"


def register(subparsers: Any) -> argparse.ArgumentParser:
    add_parser(subparsers, lambda fn, a: fn(a))
    return subparsers.choices[NAME]


def run(args: argparse.Namespace) -> int:
    if args.robot is None:
        args.robot = "free"
        note(f"robot: {args.robot} (default for tune)")
    check_robot(args.robot, "--robot")
    return int(args.func(args) or 0)
