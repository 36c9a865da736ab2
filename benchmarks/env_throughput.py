"""Environment throughput: steps/s of every vs-gym id (robot='free' and 'panda') and of panda-gym's PandaReach-v3.

Random actions, episodes reset when they end (the reset time is counted), medians over ``--repeats`` interleaved
runs (so machine load hits all rows alike). Prints a Markdown table with the ratios to PandaReach-v3
(targets: free >= 20x, panda >= 5x, on the easy scenarios) and the command line that produced it. The occluded
scenarios (obstacles: ray tests, the free camera's collision ball) are reported beside them, and a second table
gives the median time to sample a start of the geometric hard scenario (target <= 50 ms).

    python3 benchmarks/env_throughput.py [--steps 3000] [--repeats 3] [--envs ID ...] [--robots free panda]
        [--scenarios SUFFIX ...] [--hard-resets 50]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import shlex
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import vs_gym  # noqa: E402  (registers the ids)

REFERENCE_ID = "PandaReach-v3"
TARGET_RATIO = {"free": 20.0, "panda": 5.0}


@contextlib.contextmanager
def _quiet_stdout():
    """Silence C-level prints (PyBullet's ``argv[...]`` lines) so that stdout stays a clean Markdown table."""
    sys.stdout.flush()
    saved = os.dup(1)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(devnull)
        os.close(saved)


def make_reference() -> gym.Env:
    """panda-gym's PandaReach-v3 (PyBullet, DIRECT mode)."""
    import panda_gym  # noqa: F401  (registers PandaReach-v3)

    with _quiet_stdout():
        return gym.make(REFERENCE_ID)


def run_steps(env: gym.Env, n_steps: int, seed: int) -> tuple[float, float, int]:
    """Step ``env`` ``n_steps`` times with uniform random actions, resetting on termination/truncation.
    Returns ``(wall seconds, CPU seconds, episodes)``, reset time included."""
    env.action_space.seed(seed)
    rng = np.random.default_rng(seed)
    env.reset(seed=int(rng.integers(2**31)))
    actions = [env.action_space.sample() for _ in range(n_steps)]
    episodes = 0
    t0, c0 = time.perf_counter(), time.process_time()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
            episodes += 1
    return time.perf_counter() - t0, time.process_time() - c0, episodes


def measure(make: Callable[[], gym.Env], n_steps: int, seed: int) -> tuple[float, float, float]:
    """``(wall steps/s, CPU steps/s, mean episode length)`` of one run (construction not counted)."""
    env = make()
    try:
        run_steps(env, min(200, n_steps), seed + 1)  # warm-up
        wall, cpu, episodes = run_steps(env, n_steps, seed)
    finally:
        env.close()
    return n_steps / wall, n_steps / cpu, n_steps / max(episodes, 1)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=3000, help="steps per run")
    ap.add_argument("--repeats", type=int, default=3, help="runs per row (median reported)")
    ap.add_argument("--envs", nargs="*", default=list(vs_gym.ENV_IDS))
    ap.add_argument("--robots", nargs="*", default=["free", "panda"], choices=["free", "panda"])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--scenarios", nargs="*", default=["occluded"],
                    help="scenario tiers reported beside the easy rows (<env>-<tier>.yaml)")
    ap.add_argument("--hard-resets", type=int, default=50, help="resets timed per geometric hard scenario (0: none)")
    args = ap.parse_args(argv)

    rows: dict[str, Callable[[], gym.Env]] = {REFERENCE_ID: make_reference}
    for robot in args.robots:
        for env_id in args.envs:
            rows[f"{env_id} robot={robot}"] = lambda e=env_id, r=robot: gym.make(e, robot=r)
        for tier in args.scenarios:
            for env_id in args.envs:
                sc = f"{vs_gym.ENV_SCENARIOS[env_id]}-{tier}"
                rows[f"{env_id} robot={robot} scenario={sc}"] = lambda e=env_id, r=robot, c=sc: gym.make(
                    e, robot=r, scenario=c)
    results: dict[str, list[tuple[float, float, float]]] = {k: [] for k in rows}
    for rep in range(args.repeats):
        for name, make in rows.items():
            results[name].append(measure(make, args.steps, args.seed + rep))
            print(f"# repeat {rep + 1}/{args.repeats} {name}: {results[name][-1][0]:.0f} steps/s", file=sys.stderr)

    def med(name: str, k: int) -> float:
        return statistics.median(r[k] for r in results[name])

    ref_wall, ref_cpu = med(REFERENCE_ID, 0), med(REFERENCE_ID, 1)
    cmd = "python3 " + " ".join(shlex.quote(a) for a in [sys.argv[0], *(argv if argv is not None else sys.argv[1:])])
    print(f"Command: `{cmd}`  ")
    print(f"{args.steps} steps per run, median of {args.repeats} interleaved runs, random actions, resets counted.\n")
    print("| env | steps/s (wall) | x PandaReach-v3 | steps/s (CPU) | x PandaReach-v3 (CPU) | mean episode | target |")
    print("|---|---:|---:|---:|---:|---:|---|")
    for name in rows:
        wall, cpu, ep = med(name, 0), med(name, 1), med(name, 2)
        robot = name.rsplit("robot=", 1)[-1].split()[0] if "robot=" in name else None
        if robot is None:
            target = "reference"
        elif "scenario=" in name:
            target = f"reported ({wall / ref_wall:.1f}x)"
        else:
            goal = TARGET_RATIO[robot]
            target = f">= {goal:.0f}x: {'met' if wall / ref_wall >= goal else 'NOT met'}"
        ratio, ratio_cpu = wall / ref_wall, cpu / ref_cpu
        print(f"| {name} | {wall:.0f} | {ratio:.1f} | {cpu:.0f} | {ratio_cpu:.1f} | {ep:.1f} | {target} |")
    if args.hard_resets > 0:
        print(f"\nStart sampling of the geometric hard scenario ({args.hard_resets} resets, seeds 1000...; the "
              "planner-selected hard tiers ship explicit starts):\n")
        print("| scenario | robot | median ms | p90 ms | target |")
        print("|---|---|---:|---:|---|")
        for robot in args.robots:
            ms = hard_reset_ms("vs_gym/PointsFace-v2", "pointsface-hard", robot, args.hard_resets)
            med_ms = statistics.median(ms)
            target = f"<= 50 ms: {'met' if med_ms <= 50 else 'NOT met'}" if robot == "free" else "reported"
            print(f"| pointsface-hard | {robot} | {med_ms:.1f} | {float(np.percentile(ms, 90)):.1f} | {target} |")


def hard_reset_ms(env_id: str, scenario: str, robot: str, n: int) -> list[float]:
    """Wall-clock milliseconds of ``n`` seeded resets (rejection sampling of a start)."""
    env = gym.make(env_id, robot=robot, scenario=scenario)
    out = []
    for i in range(n):
        t0 = time.perf_counter()
        env.reset(seed=1000 + i)
        out.append(1e3 * (time.perf_counter() - t0))
    env.close()
    return out


if __name__ == "__main__":
    main()
