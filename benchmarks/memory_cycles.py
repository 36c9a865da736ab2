"""Memory held after repeated ``gym.make`` / ``reset`` / ``step`` / ``close`` cycles (issue #12, §3): resident set
size (``VmRSS``) growth per cycle for each robot and observation setting. Each setting runs in its own subprocess,
so that one setting's allocations do not hide another's. Prints a Markdown table (``--json``: one JSON line each).

    python3 benchmarks/memory_cycles.py [--cycles 40] [--warmup 5] [--robots free panda]
                                        [--modes features pixels rendered] [--env-id vs_gym/PointsFace-v2]

Modes: ``features`` (analytic features, no render scene), ``pixels`` (``obs_mode="pixels"``), ``rendered``
(``feature_source="rendered"``). Growth is measured from the end of the warm-up cycles (imports, caches, the
allocator's first arenas) to the end of the last cycle. Before the fix in ``render_scene.mesh_file`` a Panda render
scene kept ~3.2 MB per cycle (PyBullet keeps the vertices of ``createVisualShape(vertices=...)`` for the life of the
process); after it, the growth over 40 cycles is within the allocator's noise (a few MB).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
MODES: dict[str, dict[str, Any]] = {
    "features": {},
    "pixels": {"obs_mode": "pixels"},
    "rendered": {"feature_source": "rendered"},
}


def rss_mb() -> float:
    """Resident set size of this process (MB), from ``/proc/self/status`` (``resource`` where there is no /proc)."""
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def cycles(env_id: str, robot: str, mode: str, n: int, warmup: int) -> dict[str, Any]:
    """Run ``warmup + n`` make/reset/step/close cycles in this process; RSS after the warm-up and after each cycle."""
    import gc

    import gymnasium as gym
    import numpy as np

    sys.path.insert(0, str(ROOT))
    import vs_gym  # noqa: F401

    action = None
    trace: list[float] = []
    start = 0.0
    for i in range(warmup + n):
        env = gym.make(env_id, robot=robot, **MODES[mode])
        env.reset(seed=i)
        action = np.zeros(env.action_space.shape, dtype=np.float32) if action is None else action
        for _ in range(2):
            env.step(action)
        env.close()
        del env
        gc.collect()
        if i == warmup - 1:
            start = rss_mb()
        elif i >= warmup:
            trace.append(rss_mb())
    growth = trace[-1] - start if trace else 0.0
    return {"env_id": env_id, "robot": robot, "mode": mode, "cycles": n, "warmup": warmup, "rss_start_mb": start,
            "rss_end_mb": trace[-1] if trace else start, "growth_mb": growth,
            "growth_per_cycle_mb": growth / max(1, n), "trace_mb": trace}


def run_in_subprocess(env_id: str, robot: str, mode: str, n: int, warmup: int) -> dict[str, Any]:
    """:func:`cycles` in a fresh interpreter (its JSON result)."""
    code = (f"import json, sys; sys.path.insert(0, {str(ROOT)!r}); from benchmarks.memory_cycles import cycles; "
            f"print(json.dumps(cycles({env_id!r}, {robot!r}, {mode!r}, {n}, {warmup})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=40)
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--robots", nargs="+", default=["free", "panda"], choices=["free", "panda"])
    ap.add_argument("--modes", nargs="+", default=list(MODES), choices=list(MODES))
    ap.add_argument("--env-id", default="vs_gym/PointsFace-v2")
    ap.add_argument("--json", action="store_true", help="one JSON line per setting instead of the table")
    args = ap.parse_args(argv)
    if not args.json:
        print(f"RSS growth over {args.cycles} cycles after {args.warmup} warm-up cycles ({args.env_id})\n")
        print("| robot | mode | RSS after warm-up (MB) | growth (MB) | per cycle (MB) |")
        print("|---|---|---:|---:|---:|")
    for robot in args.robots:
        for mode in args.modes:
            r = run_in_subprocess(args.env_id, robot, mode, args.cycles, args.warmup)
            if args.json:
                print(json.dumps(r), flush=True)
            else:
                print(f"| {robot} | {mode} | {r['rss_start_mb']:.0f} | {r['growth_mb']:+.1f} | "
                      f"{r['growth_per_cycle_mb']:+.2f} |", flush=True)


if __name__ == "__main__":
    main()
