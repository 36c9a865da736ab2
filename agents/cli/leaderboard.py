"""``vs-gym leaderboard``: the shipped suites with every applicable policy (its parser:
:mod:`agents.bench.leaderboard`)."""

from __future__ import annotations

import argparse
from typing import Any

from agents.bench.leaderboard import add_parser

NAME = "leaderboard"


def register(subparsers: Any) -> argparse.ArgumentParser:
    add_parser(subparsers, lambda fn, a: fn(a))
    return subparsers.choices[NAME]


def run(args: argparse.Namespace) -> int:
    return int(args.func(args) or 0)
