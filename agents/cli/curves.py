"""``vs-gym curves collect``: merge training runs' validation curves into one CSV
(:func:`agents.learn.curves.main`, also ``python -m agents.learn.curves``)."""

from __future__ import annotations

import argparse
from typing import Any

from agents.cli.passthrough import passthrough_parser, run_main
from agents.learn import curves

NAME = "curves"
PASSTHROUGH = True


def register(subparsers: Any) -> argparse.ArgumentParser:
    return passthrough_parser(subparsers, NAME, "merge training runs' learning curves into one CSV "
                                                  "(collect RUN ...)", "agents.learn.curves")


def run(args: argparse.Namespace) -> int:
    return run_main(curves.main, args.argv, NAME)
