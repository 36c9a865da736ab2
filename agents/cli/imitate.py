"""``vs-gym imitate``: behaviour cloning of a reference controller onto a learned agent, with DART noise
(:func:`agents.learn.imitate.main`, also ``python -m agents.learn.imitate``)."""

from __future__ import annotations

import argparse
from typing import Any

from agents.cli.passthrough import passthrough_parser, run_main
from agents.learn import imitate

NAME = "imitate"
PASSTHROUGH = True


def register(subparsers: Any) -> argparse.ArgumentParser:
    return passthrough_parser(subparsers, NAME, "clone a reference controller onto a learned agent (--teacher "
                                                "visibility-planner --env ID --tier T --out DIR)",
                              "agents.learn.imitate")


def run(args: argparse.Namespace) -> int:
    return run_main(imitate.main, list(args.argv), NAME)
