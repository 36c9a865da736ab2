"""``vs-gym zoo ship|convert``: ship a training run's model into ``agents/zoo/``, or convert a trusted SB3 zip to
a pickle-free agent (:func:`agents.learn.zoo.main`, also ``python -m agents.learn.zoo``)."""

from __future__ import annotations

import argparse
from typing import Any

from agents.cli.common import unpickling_warning
from agents.cli.passthrough import passthrough_parser, run_main
from agents.learn import zoo

NAME = "zoo"
PASSTHROUGH = True


def register(subparsers: Any) -> argparse.ArgumentParser:
    return passthrough_parser(subparsers, NAME, "ship a run's model into agents/zoo/, or convert a trusted SB3 zip "
                                                  "(ship RUN_DIR | convert MODEL.zip)", "agents.learn.zoo")


def run(args: argparse.Namespace) -> int:
    if args.argv[:1] == ["convert"]:
        unpickling_warning(NAME, args.argv[1:])  # the MODEL.zip among them
    return run_main(zoo.main, args.argv, NAME)
