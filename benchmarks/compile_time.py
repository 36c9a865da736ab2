"""Compilation cost of the task core: a cold numba cache against a warm one, in fresh processes.

Each run is a fresh interpreter with ``NUMBA_CACHE_DIR`` pointing at a new temporary folder (cold: every kernel is
compiled) and then at the same folder again (warm: every kernel is loaded). The workload steps what the test suite
steps: for every id the single free env and a native batch of 100, and the occluded PointsFace scenario (obstacle
kernels), plus a batch of 2048 (the row threads). Prints seconds per id, cumulative, and the command;
``--markdown PATH`` also writes the table between ``<!-- compile_time:begin -->`` and ``<!-- compile_time:end -->``
of PATH (``benchmarks/markdown_block.py``).

    python3 benchmarks/compile_time.py [--markdown docs/benchmarks.md]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import markdown_block  # noqa: E402

WORKLOAD = r"""
import json, sys, time
t0 = time.perf_counter()
import gymnasium as gym, numpy as np
import vs_gym
marks = {"import": time.perf_counter() - t0}
cases = [(i, {"robot": "free"}) for i in vs_gym.ENV_IDS] + [("vs_gym/PointsFace-v2",
         {"robot": "free", "scenario": "pointsface-occluded"})]
for env_id, kw in cases:
    e = gym.make(env_id, **kw); e.reset(seed=0); e.step(np.zeros(6))
    for n in (100, 2048):
        v = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
        v.reset(seed=0); v.step(np.zeros((n, 6)))
    marks[env_id + (" " + kw["scenario"] if "scenario" in kw else "")] = time.perf_counter() - t0
print(json.dumps(marks))
"""


def run(cache: str) -> tuple[dict[str, float], float]:
    t = time.perf_counter()
    out = subprocess.run([sys.executable, "-c", WORKLOAD], capture_output=True, text=True, check=True,
                         env={**os.environ, "NUMBA_CACHE_DIR": cache})
    return json.loads(out.stdout.strip().splitlines()[-1]), time.perf_counter() - t


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    markdown_block.add_option(p, "compile_time")
    args = p.parse_args(argv)
    if args.markdown is not None:
        markdown_block.check(args.markdown, "compile_time")  # fail before measuring, not after
    command = markdown_block.command(__file__, argv)
    with tempfile.TemporaryDirectory() as cache:
        cold, cold_total = run(cache)
        warm, warm_total = run(cache)
    lines = ["| stage (cumulative s) | cold cache | warm cache |", "|---|---:|---:|"]
    lines += [f"| {k} | {cold[k]:.1f} | {warm[k]:.1f} |" for k in cold]
    lines.append(f"| whole process | {cold_total:.1f} | {warm_total:.1f} |")
    print(f"# command: {command}\n")
    print("\n".join(lines))
    if args.markdown is not None:
        markdown_block.publish(args.markdown, "compile_time", __file__, argv, "\n".join(lines),
                               note="cumulative seconds in one fresh process; cold: a new `NUMBA_CACHE_DIR`, warm: "
                                    "the same one again")
        print(f"# wrote {args.markdown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
