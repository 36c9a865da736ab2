"""``vs-gym tune``: grid-search an analytic policy's gains on the tuning seeds (its parser: :mod:`agents.tune`)."""

from __future__ import annotations

import argparse
from typing import Any

from agents.cli.common import check_robot, note
from agents.tune import add_parser

NAME = "tune"


def register(subparsers: Any) -> argparse.ArgumentParser:
    add_parser(subparsers, lambda fn, a: fn(a))
    p = subparsers.choices[NAME]
    for action in p._actions:
        if action.dest == "robot":  # its default becomes None (not given), so run() can say which robot it uses
            default = action.default
            if not action.help:
                action.help = f"camera mount: {' or '.join(action.choices or ())} (default {default})"
            p.set_defaults(robot=None, default_robot=default)
    return p


def run(args: argparse.Namespace) -> int:
    if getattr(args, "robot", "") is None:
        args.robot = args.default_robot
        note(f"robot: {args.robot} (default for tune)")
        check_robot(args.robot, "--robot")
    return int(args.func(args) or 0)
