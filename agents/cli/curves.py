"""``vs-gym curves collect``: merge training runs' validation curves into one CSV (:func:`agents.curves.main`, also
``python -m agents.curves``)."""

from __future__ import annotations

import argparse
from typing import Any

from agents import curves
from agents.cli.passthrough import passthrough_parser, run_main

NAME = "curves"
PASSTHROUGH = True


def register(subparsers: Any) -> argparse.ArgumentParser:
    return passthrough_parser(subparsers, NAME, "merge training runs' learning curves into one CSV "
                                                  "(collect RUN ...)", "agents.curves")


def run(args: argparse.Namespace) -> int:
    return run_main(curves.main, args.argv, NAME)
