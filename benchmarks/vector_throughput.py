"""Steps/s of the native batch (``vectorization_mode="vector_entry_point"``) against one single env, every id.

Run on one core, BLAS single-threaded::

    OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 taskset -c 0 python3 benchmarks/vector_throughput.py

Random actions (drawn before timing), resets counted (NEXT_STEP autoreset in the batch, ``reset()`` after each
episode for the single env), ``robot="free"``; each number is the median of ``--repeats`` timed runs of at least
``--seconds`` each. Rates use the process's CPU time (one thread: compute time, robust to other load on a
shared machine). Prints a Markdown table; ``--markdown PATH`` also writes it between
``<!-- vector_throughput:begin -->`` and ``<!-- vector_throughput:end -->`` of PATH (``benchmarks/markdown_block.py``);
``--profile`` adds where a step's time goes at N = 4096 and what one start-sampling call costs against its size
(printed only).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

for _v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402

import vs_gym  # noqa: E402
from vs_gym.core.task import allowed_cores, core_threads  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import markdown_block  # noqa: E402

SIZES = (1, 16, 256, 4096, 16384)


def single_rate(env_id: str, seconds: float, seed: int = 0) -> float:
    """Steps/s of ``gym.make(env_id, robot="free")`` with random actions, resets counted."""
    env = gym.make(env_id, robot="free")
    env.reset(seed=seed)
    acts = np.random.default_rng(seed).uniform(-1, 1, (4096, 6)).astype(np.float32)
    steps, t0 = 0, time.process_time()
    while True:
        for a in acts[:512]:
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        steps += 512
        if time.process_time() - t0 >= seconds:
            return steps / (time.process_time() - t0)


def batch_rate(env_id: str, n: int, seconds: float, seed: int = 0) -> float:
    """Steps/s (env steps: calls x n) of the native batch of ``n`` envs with random actions, resets counted."""
    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", robot="free")
    venv.reset(seed=seed)
    k = max(2, min(64, 2_000_000 // (6 * n)))
    acts = np.random.default_rng(seed).uniform(-1, 1, (k, n, 6)).astype(np.float32)
    for a in acts[:2]:  # warm-up
        venv.step(a)
    calls, t0 = 0, time.process_time()
    while True:
        for a in acts:
            venv.step(a)
        calls += k
        if time.process_time() - t0 >= seconds:
            return calls * n / (time.process_time() - t0)


def where_the_time_goes(env_id: str, n: int = 4096, steps: int = 64) -> None:
    """``--profile``: what one step of ``n`` envs spends on the pose update, the start queue and the batched
    evaluation (cProfile, cumulative CPU time over ``steps`` random-action steps), resets per step, and the cost
    of one start-sampling call against its size (the fixed cost the start queue amortises)."""
    import cProfile
    import pstats

    venv = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", robot="free")
    venv.reset(seed=0)
    acts = np.random.default_rng(0).uniform(-1, 1, (steps, n, 6)).astype(np.float32)
    for a in acts[:4]:
        venv.step(a)
    prof, resets = cProfile.Profile(), 0
    prof.enable()
    for a in acts:
        resets += int(venv.unwrapped._autoreset.sum())
        venv.step(a)
    prof.disable()
    stats = pstats.Stats(prof).stats  # (file, line, name) -> (calls, primitive calls, tottime, cumtime, callers)
    cum = {}
    for (_, _, name), (_, _, _, ct, _) in stats.items():
        cum[name] = max(cum.get(name, 0.0), ct)
    total = cum["step"]
    parts = {"pose update (TaskCore.move)": cum["move"], "starts (StartQueue.take)": cum["take"],
             "features, visibility, reward, info (_evaluate)": cum["_evaluate"]}
    print(f"\n{env_id}, N = {n}: {resets / steps:.0f} resets per step; {1e3 * total / steps:.2f} ms per step "
          "under cProfile:")
    for name, t in parts.items():
        print(f"  {name}: {100 * t / total:.0f} %")
    env = venv.unwrapped
    for m in (16, 256, 4096):
        rows = np.arange(m)
        t0 = time.process_time()
        for _ in range(10):
            env._sample_starts(rows)
        t = (time.process_time() - t0) / 10
        print(f"  one start-sampling call for {m:5d} sub-envs: {1e3 * t:6.2f} ms ({1e6 * t / m:.1f} us per start)")


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ids", nargs="*", default=list(vs_gym.ENV_IDS))
    p.add_argument("--sizes", nargs="*", type=int, default=list(SIZES))
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--seconds", type=float, default=1.0)
    p.add_argument("--profile", action="store_true",
                   help="after the table: where a step's time goes at N = 4096, and the start-sampling cost")
    markdown_block.add_option(p, "vector_throughput")
    a = p.parse_args(argv)
    if a.markdown is not None:
        markdown_block.check(a.markdown, "vector_throughput")  # fail before measuring, not after
    cores = allowed_cores()
    lines = [f"{cores} core(s) allowed, OMP/OPENBLAS/MKL threads = {os.environ['OMP_NUM_THREADS']}, numpy "
             f"{np.__version__}, core threads {core_threads()}; "
             f"steps/s of process time, median of {a.repeats} runs of >= {a.seconds:g} s:", "",
             "| id | single env | " + " | ".join(f"N = {n}" for n in a.sizes) + " |",
             "|---|---|" + "---:|" * len(a.sizes)]
    print("\n".join(lines), flush=True)
    for env_id in a.ids:
        single = statistics.median(single_rate(env_id, a.seconds) for _ in range(a.repeats))
        cells = []
        for n in a.sizes:
            rate = statistics.median(batch_rate(env_id, n, a.seconds) for _ in range(a.repeats))
            cells.append(f"{rate:,.0f} ({rate / single:.0f}x)")
        lines.append(f"| {env_id} | {single:,.0f} | " + " | ".join(cells) + " |")
        print(lines[-1], flush=True)
    if a.markdown is not None:
        markdown_block.publish(a.markdown, "vector_throughput", __file__, argv, "\n".join(lines))
    if a.profile:
        for env_id in a.ids:
            where_the_time_goes(env_id)
    return 0


if __name__ == "__main__":
    sys.exit(main())
