"""``vs-gym compare``: several policies on one suite (Markdown table, JSON/CSV and plots)."""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents import set_torch_threads
from agents.bench.backends import add_backend_arguments, backend_of
from agents.bench.compare import check_labels, compare
from agents.bench.suites import load_suite, with_episodes
from agents.cli.common import suite_robot_note, unpickling_warning

NAME = "compare"


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(NAME, help="leaderboard of several policies on one suite",
                              description="Markdown table, JSON/CSV and plots for several policies on one suite.")
    p.add_argument("--suite", required=True, help="suite YAML or a shipped suite's name (e.g. pointsface-free-easy)")
    p.add_argument("--policies", required=True, nargs="+", metavar="POLICY",
                   help="space or comma separated (as leaderboard --policies): nf ibvs zoo:sac runs/x/model.zip, or "
                        "nf,ibvs,zoo:sac")
    p.add_argument("--episodes", type=int, default=None, help="run the suite's first N starts (default: all)")
    p.add_argument("--plot-episode", type=int, default=0, help="episode drawn in the trajectory plots (default 0)")
    p.add_argument("--out", default=None, help="output directory (default results/compare-<suite>/)")
    p.add_argument("--overwrite", action="store_true", help="write into an existing, non-empty --out")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1: honest per-step times)")
    add_backend_arguments(p, "chunks of each policy's episodes")
    p.add_argument("--video", default=None, metavar="DIR", help="film the --plot-episode of each policy to DIR")
    return p


def split_policies(items: Sequence[str]) -> list[str]:
    """``["nf,ibvs", "zoo:sac"]`` -> ``["nf", "ibvs", "zoo:sac"]`` (space and comma separated lists alike)."""
    return [s.strip() for item in items for s in item.split(",") if s.strip()]


def run(a: argparse.Namespace) -> int:
    set_torch_threads(a.threads)
    backend = backend_of(a)
    suite = with_episodes(load_suite(a.suite), a.episodes)
    specs = split_policies(a.policies)
    check_labels(specs)  # before anything is loaded or run
    suite_robot_note(suite)
    out = Path(a.out) if a.out else Path("results") / f"compare-{suite.name}"
    unpickling_warning(NAME, specs)
    paths = compare(suite, specs, out, episode=a.plot_episode, overwrite=a.overwrite, backend=backend,
                    video=a.video)
    print(paths["markdown"].read_text())
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0
