"""``vs-gym distill run|ship``: distil a pixel agent from a feature teacher by DAgger
(:func:`agents.learn.distill.main`, also ``python -m agents.learn.distill``)."""

from __future__ import annotations

import argparse
from typing import Any

from agents.cli.common import note
from agents.cli.passthrough import passthrough_parser, run_main
from agents.learn import distill

NAME = "distill"
PASSTHROUGH = True
#: the robot of ``distill run`` without ``--robot`` (that of :func:`agents.learn.distill.main`)
DEFAULT_ROBOT = "free"


def register(subparsers: Any) -> argparse.ArgumentParser:
    return passthrough_parser(subparsers, NAME, "distil a pixel agent from a feature teacher (run | ship OUT)",
                                "agents.learn.distill")


def run(args: argparse.Namespace) -> int:
    argv = list(args.argv)
    if argv[:1] == ["run"] and not any(x == "--robot" or x.startswith("--robot=") for x in argv) \
            and not any(x in ("-h", "--help") for x in argv):
        note(f"robot: {DEFAULT_ROBOT} (default for distill run)")
    return run_main(distill.main, argv, NAME)
