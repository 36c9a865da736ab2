"""Learning curves and their aggregate table from ``benchmarks/results/learning_curves.csv``::

    python3 benchmarks/plot_learning_curves.py [--csv PATH] [--out benchmarks/figures/learning_curves.png]

Draws validation success against environment steps (per env and robot, one line per algorithm: the mean over
seeds with a 95 % bootstrap band) and prints the aggregate table: per (env, robot, algo) the final success of each
seed, the mean, and the interquartile mean (IQM) with a stratified-bootstrap 95 % confidence interval (rliable).
``vs-gym leaderboard`` puts the same figure and table on docs/leaderboard.md and into the README.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agents.learn import curves  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--csv", default=str(curves.DEFAULT_CSV))
    p.add_argument("--out", default="results/figures/learning_curves.png",
                   help="the PNG (default under results/; the tracked one: benchmarks/figures/learning_curves.png)")
    p.add_argument("--reps", type=int, default=2000, help="bootstrap resamples")
    a = p.parse_args(argv)
    rows = curves.read_csv(a.csv)
    print(f"wrote {curves.plot(rows, a.out)}\n")
    print("\n".join(curves.aggregate_markdown(curves.aggregate(rows, reps=a.reps))))
    return 0


if __name__ == "__main__":
    sys.exit(main())
