"""``vs-gym sweep``: a grid of training runs from a sweep config (its parser: :mod:`agents.bench.sweep`)."""

from __future__ import annotations

import argparse
from typing import Any

from agents.bench.sweep import add_parser

NAME = "sweep"


def register(subparsers: Any) -> argparse.ArgumentParser:
    add_parser(subparsers, lambda fn, a: fn(a))
    return subparsers.choices[NAME]


def run(args: argparse.Namespace) -> int:
    return int(args.func(args) or 0)
