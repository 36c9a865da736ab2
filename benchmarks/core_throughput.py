"""Core throughput: steps/s of every vs-gym id against panda-gym's PandaReach-v3, measured in the same run.

What one run measures (every figure and every ratio is printed at the end):

* the reference, ``gym.make("PandaReach-v3")``: uniform random actions, ``reset()`` whenever an episode ends
  (timed before and after the vs-gym rows, so that a drift of the machine's load shows and is shared);
* per id of ``vs_gym.ENV_IDS``, as users step it (``gym.make`` with its default wrappers, uniform random actions
  drawn in bulk from a seeded generator before timing, ``reset()`` inside the timed loop on termination or
  truncation): the single free env (``robot="free"``, target >= 30x PandaReach) and the Panda env (the default
  robot, target >= 5x);
* per id, the native batch ``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point",
  robot="free")`` with uniform random actions of shape (N, 6) and its own autoreset, for each N of ``--sizes``:
  env steps/s (N x calls per second); targets at N = 4096: >= 5000x for PointsFace, >= 2500x for every id;
* per id, in fresh subprocesses: the peak RSS of a batch of 4096 stepped 200 times (``ru_maxrss``; target
  < 200 MB, 1 MB = 10^6 bytes), and the first-call cost: ``import vs_gym`` + ``gym.make(id, robot="free")`` +
  ``reset()`` + the first ``step()`` (numba compilation or cache loading included, as the cache is found).

Each rate is the median of ``--repeats`` timed windows of ``--seconds`` each, after a ``--warmup`` window, on
the wall clock (``--clock cpu`` for the process's CPU time; CPU time sums all threads). The script sets no thread
variables: it prints OMP/OPENBLAS/MKL/NUMBA_NUM_THREADS as found and ``os.cpu_count()``.

    python3 benchmarks/core_throughput.py [--sizes 1 64 1024 4096 16384] [--repeats 3] [--seconds 2.0]
        [--warmup 0.5] [--ids ID ...] [--clock wall|cpu] [--rss-n 4096] [--rss-steps 200] [--seed 0]
        [--markdown PATH] [--quick]

``--quick`` is a smoke run (sizes 1 and 64, 0.2 s windows, 1 repeat, 20 RSS steps; flags given explicitly win).
``--markdown PATH`` writes the results (tables and the exact command) between the markers
``<!-- core_throughput:begin -->`` and ``<!-- core_throughput:end -->`` of PATH (replaced in place if PATH has
them, else appended; PATH is created if missing), atomically. Nothing is written without it. Exit status 0, or 1
when a measurement failed (its row says ``error``), or 2 when PATH's markers are malformed.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import json
import os
import statistics
import subprocess
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

import markdown_block  # noqa: E402
from env_throughput import REFERENCE_ID, _quiet_stdout, make_reference  # noqa: E402

import vs_gym  # noqa: E402  (registers the ids)
from vs_gym.core.task import allowed_cores  # noqa: E402

SIZES = (1, 64, 1024, 4096, 16384)
QUICK = {"sizes": [1, 64], "seconds": 0.2, "repeats": 1, "warmup": 0.05, "rss_steps": 20}
DEFAULTS = {"sizes": list(SIZES), "seconds": 2.0, "repeats": 3, "warmup": 0.5, "rss_steps": 200}
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS")
#: ratio targets to PandaReach-v3
SINGLE_FREE_TARGET, PANDA_TARGET = 30.0, 5.0
BATCH_TARGET_N, BATCH_TARGET, BATCH_TARGET_BY_NAME = 4096, 2500.0, {"PointsFace": 5000.0}
RSS_TARGET_MB = 200.0
MARKER = "CORE_THROUGHPUT_RESULT "
SINGLE_CHUNK = 16  # single-env steps between two clock reads

# Fresh-process probes; their arguments come through sys.argv, the result is the line after MARKER.
FIRST_CALL_CODE = """
import time
t0 = time.perf_counter()
import json, sys
sys.path.insert(0, sys.argv[1])
import gymnasium as gym
import vs_gym
t1 = time.perf_counter()
env = gym.make(sys.argv[2], robot="free")
t2 = time.perf_counter()
env.reset(seed=int(sys.argv[3]))
t3 = time.perf_counter()
env.step(env.action_space.sample())
t4 = time.perf_counter()
env.step(env.action_space.sample())
t5 = time.perf_counter()
print(sys.argv[4] + json.dumps({"import": t1 - t0, "make": t2 - t1, "reset": t3 - t2, "step": t4 - t3,
                                "second_step": t5 - t4}))
"""
RSS_CODE = """
import json, resource, sys
sys.path.insert(0, sys.argv[1])
import gymnasium as gym
import numpy as np
import vs_gym
scale = 1 if sys.platform == "darwin" else 1024  # ru_maxrss: bytes on macOS, KiB on Linux
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale
n, steps, seed = int(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5])
venv = gym.make_vec(sys.argv[2], num_envs=n, vectorization_mode="vector_entry_point", robot="free")
venv.reset(seed=seed)
rng, space = np.random.default_rng(seed), venv.action_space
for _ in range(steps):
    venv.step(rng.uniform(space.low, space.high).astype(space.dtype))
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale
print(sys.argv[6] + json.dumps({"import_bytes": base, "peak_bytes": peak}))
"""


@dataclass
class Row:
    """One throughput row: ``rates`` are the env steps/s of the timed windows."""

    env_id: str
    setting: str
    n: int
    target: float | None = None
    rates: list[float] = field(default_factory=list)
    error: str | None = None

    @property
    def median(self) -> float:
        return statistics.median(self.rates)


@dataclass
class Probe:
    """One id's fresh-process results: peak RSS of the batch and the first-call cost (seconds per part)."""

    env_id: str
    rss: dict[str, float] | None = None
    rss_error: str | None = None
    first: dict[str, float] | None = None
    process_s: float | None = None
    first_error: str | None = None


def _uniform(space: gym.spaces.Space, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` uniform draws of the Box ``space`` (``action_space.sample()`` in bulk), shape (count, *shape)."""
    if not isinstance(space, gym.spaces.Box) or not (np.isfinite(space.low).all() and np.isfinite(space.high).all()):
        raise TypeError(f"need a bounded Box action space, got {space}")
    return rng.uniform(space.low, space.high, (count, *space.shape)).astype(space.dtype)


class SingleStepper:
    """Steps one env ``SINGLE_CHUNK`` times per call, cycling through pre-drawn actions; ``reset()`` on the end of
    an episode (inside the timed region)."""

    def __init__(self, env: gym.Env, seed: int) -> None:
        self.env = env
        self.actions = _uniform(env.action_space, 256 * SINGLE_CHUNK, np.random.default_rng(seed))
        self.j = 0
        env.reset(seed=seed)

    def __call__(self) -> int:
        env, j = self.env, self.j
        for a in self.actions[j:j + SINGLE_CHUNK]:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        self.j = (j + SINGLE_CHUNK) % len(self.actions)
        return SINGLE_CHUNK


class BatchStepper:
    """One ``step`` of the native batch per call (its own NEXT_STEP autoreset), cycling through pre-drawn actions
    of shape (N, 6); returns N env steps."""

    def __init__(self, venv: gym.vector.VectorEnv, seed: int) -> None:
        self.venv = venv
        n = venv.num_envs
        k = max(2, min(64, 2_000_000 // (6 * n)))
        self.actions = _uniform(venv.single_action_space, k * n, np.random.default_rng(seed)).reshape(
            k, n, *venv.single_action_space.shape)
        self.j = 0
        venv.reset(seed=seed)

    def __call__(self) -> int:
        self.venv.step(self.actions[self.j])
        self.j = (self.j + 1) % len(self.actions)
        return self.venv.num_envs


def timed_rate(step: Callable[[], int], seconds: float, clock: Callable[[], float]) -> float:
    """Env steps/s of calling ``step`` (which returns the env steps it did) for at least ``seconds``."""
    steps, t0 = 0, clock()
    while True:
        steps += step()
        elapsed = clock() - t0
        if elapsed >= seconds:
            return steps / elapsed


def measure_row(row: Row, make: Callable[[], Any], stepper: Callable[[Any, int], Callable[[], int]],
                args: argparse.Namespace, clock: Callable[[], float]) -> None:
    """Fill ``row.rates`` (``args.repeats`` windows after a warm-up window), or ``row.error``; construction and the
    first reset are not timed."""
    env = None
    try:
        with _quiet_stdout():
            env = make()
        step = stepper(env, args.seed)
        timed_rate(step, args.warmup, clock)
        for _ in range(args.repeats):
            row.rates.append(timed_rate(step, args.seconds, clock))
    except Exception as e:  # a broken id is reported in its row; the others are still measured
        traceback.print_exc()
        row.error = f"{type(e).__name__}: {e}"
    finally:
        if env is not None:
            env.close()
    rates = ", ".join(f"{r:,.0f}" for r in row.rates) if row.error is None else row.error
    print(f"# {row.env_id} {row.setting} N={row.n}: {rates}", file=sys.stderr, flush=True)


def _run_probe(code: str, argv: Sequence[str], timeout: float) -> tuple[dict[str, float], float]:
    """Run ``code`` in a fresh interpreter (the environment inherited unchanged); its result line and wall time."""
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code, str(ROOT), *argv, MARKER], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)
    wall = time.perf_counter() - t0
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith(MARKER)]
    if proc.returncode != 0 or not lines:
        tail = (proc.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"probe exited {proc.returncode}: {tail}")
    return json.loads(lines[-1][len(MARKER):]), wall


def measure_probes(env_id: str, args: argparse.Namespace) -> Probe:
    """First-call cost and peak RSS of ``env_id``, each in its own fresh process."""
    p = Probe(env_id)
    try:
        p.first, p.process_s = _run_probe(FIRST_CALL_CODE, [env_id, str(args.seed)], timeout=600)
    except Exception as e:
        p.first_error = f"{type(e).__name__}: {e}"
    try:
        p.rss, _ = _run_probe(RSS_CODE, [env_id, str(args.rss_n), str(args.rss_steps), str(args.seed)], timeout=600)
    except Exception as e:
        p.rss_error = f"{type(e).__name__}: {e}"
    print(f"# {env_id} probes: first call {p.first or p.first_error}, RSS {p.rss or p.rss_error}", file=sys.stderr,
          flush=True)
    return p


def batch_target(env_id: str, n: int) -> float | None:
    """The ratio target of the native batch of ``n`` envs of ``env_id`` (None where there is none)."""
    if n != BATCH_TARGET_N:
        return None
    name = env_id.rsplit("/", 1)[-1]
    return max([BATCH_TARGET] + [t for k, t in BATCH_TARGET_BY_NAME.items() if name.startswith(k)])


def _ratio(x: float) -> str:
    return f"{x:.0f}x" if x >= 100 else f"{x:.1f}x"


def throughput_cells(rows: list[Row], ref: Row) -> list[list[str]]:
    """Cells of the throughput table: id, setting, N, steps/s, spread, ratio, target, met."""
    out = []
    for r in [ref, *rows]:
        if r.error is not None or ref.error is not None:
            err = r.error or "reference failed"
            med = f"{r.median:,.0f}" if r.error is None else "error"
            out.append([r.env_id, r.setting, str(r.n), med, "-", "-",
                        f">= {r.target:.0f}x" if r.target else "-", f"error ({err})"])
            continue
        ratio = r.median / ref.median
        spread = f"{100 * (max(r.rates) - min(r.rates)) / r.median:.0f}%" if len(r.rates) > 1 else "-"
        if r is ref:
            target, met = "reference", "-"
        elif r.target is None:
            target, met = "-", "-"
        else:
            target, met = f">= {r.target:.0f}x", "yes" if ratio >= r.target else "no"
        out.append([r.env_id, r.setting, str(r.n), f"{r.median:,.0f}", spread, _ratio(ratio) if r is not ref else "1x",
                    target, met])
    return out


def probe_cells(probes: list[Probe], args: argparse.Namespace) -> list[list[str]]:
    """Cells of the fresh-process table: id, peak RSS, target, met, first-call total and its parts."""
    out = []
    for p in probes:
        if p.rss is not None:
            peak = p.rss["peak_bytes"] / 1e6
            rss = [f"{peak:.0f} (import {p.rss['import_bytes'] / 1e6:.0f})", f"< {RSS_TARGET_MB:.0f} MB",
                   ("yes" if peak < RSS_TARGET_MB else "no") if args.rss_n == BATCH_TARGET_N else "- (N differs)"]
        else:
            rss = ["error", f"< {RSS_TARGET_MB:.0f} MB", f"error ({p.rss_error})"]
        if p.first is not None:
            f = p.first
            total = f["import"] + f["make"] + f["reset"] + f["step"]
            first = [f"{total:.2f}", f"{1e3 * f['import']:.0f} / {1e3 * f['make']:.0f} / {1e3 * f['reset']:.0f} / "
                     f"{1e3 * f['step']:.0f} (2nd step {1e3 * f['second_step']:.2f})", f"{p.process_s:.2f}"]
        else:
            first = ["error", f"error ({p.first_error})", "-"]
        out.append([p.env_id, *rss, *first])
    return out


THROUGHPUT_HEAD = ["id", "setting", "N", "steps/s (median)", "spread", f"x {REFERENCE_ID}", "target", "met"]


def probe_head(args: argparse.Namespace) -> list[str]:
    return ["id", f"peak RSS MB, N={args.rss_n}, {args.rss_steps} steps", "target", "met", "first call s",
            "import / make / reset / step ms", "process s"]


_NUMERIC_PUNCT = str.maketrans("", "", ",.x%")


def _numeric_columns(head: list[str], cells: list[list[str]]) -> list[bool]:
    """Which columns hold only numbers (or '-'): those are right-aligned."""
    if not cells:
        return [False] * len(head)
    return [all(c.translate(_NUMERIC_PUNCT).isdigit() for c in col if c not in ("-", "error")) for col in zip(*cells)]


def text_table(head: list[str], cells: list[list[str]]) -> str:
    """Aligned plain-text table (numbers right-aligned)."""
    widths = [max(len(str(c)) for c in col) for col in zip(head, *cells)]
    numeric = _numeric_columns(head, cells)

    def line(row: list[str]) -> str:
        return "  ".join(c.rjust(w) if num else c.ljust(w) for c, w, num in zip(row, widths, numeric)).rstrip()

    return "\n".join([line(head), line(["-" * w for w in widths]), *(line(r) for r in cells)])


def markdown_table(head: list[str], cells: list[list[str]]) -> str:
    def esc(c: str) -> str:
        return c.replace("|", "\\|")

    rule = "|" + "".join("---:|" if num else "---|" for num in _numeric_columns(head, cells))
    return "\n".join(["| " + " | ".join(map(esc, head)) + " |", rule,
                      *("| " + " | ".join(map(esc, r)) + " |" for r in cells)])


def environment_lines(args: argparse.Namespace) -> list[str]:
    def version(dist: str) -> str:
        try:
            return importlib.metadata.version(dist)
        except importlib.metadata.PackageNotFoundError:
            return "not installed"

    cores = allowed_cores()
    threads = " ".join(f"{v}={os.environ.get(v, 'unset')}" for v in THREAD_VARS)
    return [f"python {sys.version.split()[0]}, numpy {np.__version__}, gymnasium {gym.__version__}, "
            f"panda-gym {version('panda-gym')}, numba {version('numba')}, vs-gym {vs_gym.__version__}",
            f"os.cpu_count() = {os.cpu_count()}, cores allowed = {cores}; {threads} (as found; none set here)",
            f"{args.clock} clock; median of {args.repeats} window(s) of {args.seconds:g} s after a {args.warmup:g} s "
            f"warm-up; uniform random actions (seed {args.seed}), resets timed"]


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", nargs="+", type=int, default=None,
                   help=f"batch sizes N of the native batch (default {' '.join(map(str, SIZES))})")
    p.add_argument("--repeats", type=int, default=None, help="timed windows per row, median reported (default 3)")
    p.add_argument("--seconds", type=float, default=None, help="length of one timed window (default 2.0)")
    p.add_argument("--warmup", type=float, default=None, help="warm-up window before the timed ones (default 0.5)")
    p.add_argument("--ids", nargs="+", default=list(vs_gym.ENV_IDS), help="ids to measure (default vs_gym.ENV_IDS)")
    p.add_argument("--clock", choices=["wall", "cpu"], default="wall",
                   help="wall: time.perf_counter (default); cpu: the process's CPU time, all threads summed")
    p.add_argument("--rss-n", type=int, default=BATCH_TARGET_N, help="batch size of the peak-RSS probe")
    p.add_argument("--rss-steps", type=int, default=None, help="steps of the peak-RSS probe (default 200)")
    p.add_argument("--seed", type=int, default=0)
    markdown_block.add_option(p, "core_throughput")
    p.add_argument("--quick", action="store_true", help="smoke run: sizes 1 64, 0.2 s windows, 1 repeat")
    args = p.parse_args(argv)
    for k, v in (QUICK if args.quick else DEFAULTS).items():
        if getattr(args, k) is None:
            setattr(args, k, v)
    if min(args.sizes) < 1 or args.repeats < 1 or args.seconds <= 0 or args.warmup < 0 or args.rss_n < 1 \
            or args.rss_steps < 0:
        p.error("sizes, repeats and --rss-n must be >= 1, --seconds > 0, --warmup and --rss-steps >= 0")
    return args


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    command = markdown_block.command(__file__, argv)
    print(f"# command: {command}")
    for ln in environment_lines(args):
        print(f"# {ln}")
    sys.stdout.flush()
    if args.markdown is not None:  # fail before measuring, not after
        try:
            markdown_block.check(args.markdown, "core_throughput")
        except ValueError as e:
            print(f"error: {args.markdown}: {e}", file=sys.stderr)
            return 2
    clock = time.perf_counter if args.clock == "wall" else time.process_time

    probes = [measure_probes(env_id, args) for env_id in args.ids]  # first: the first call finds the cache as is

    ref = Row(REFERENCE_ID, "reference", 1)
    ref_env = None
    try:
        ref_env = make_reference()
        ref_step = SingleStepper(ref_env, args.seed)
        timed_rate(ref_step, args.warmup, clock)
        ref.rates += [timed_rate(ref_step, args.seconds, clock) for _ in range(args.repeats)]
        print(f"# {REFERENCE_ID} (before): {', '.join(f'{r:,.0f}' for r in ref.rates)}", file=sys.stderr, flush=True)
    except Exception as e:
        traceback.print_exc()
        ref.error = f"{type(e).__name__}: {e}"

    rows: list[Row] = []
    for env_id in args.ids:
        for setting, make, target in (("single free", partial(gym.make, env_id, robot="free"), SINGLE_FREE_TARGET),
                                      ("single panda", partial(gym.make, env_id), PANDA_TARGET)):  # panda: default
            rows.append(Row(env_id, setting, 1, target))
            measure_row(rows[-1], make, SingleStepper, args, clock)
        for n in args.sizes:
            rows.append(Row(env_id, "batch free", n, batch_target(env_id, n)))
            make_batch = partial(gym.make_vec, env_id, num_envs=n, vectorization_mode="vector_entry_point",
                                 robot="free")
            measure_row(rows[-1], make_batch, BatchStepper, args, clock)

    if ref_env is not None and ref.error is None:
        try:
            after = [timed_rate(ref_step, args.seconds, clock) for _ in range(args.repeats)]
            print(f"# {REFERENCE_ID} (after): {', '.join(f'{r:,.0f}' for r in after)}", file=sys.stderr, flush=True)
            ref.rates += after
        except Exception as e:
            traceback.print_exc()
            ref.error = f"{type(e).__name__}: {e}"
    if ref_env is not None:
        ref_env.close()

    t_cells, p_cells = throughput_cells(rows, ref), probe_cells(probes, args)
    ref_note = (f"reference: median of {len(ref.rates)} windows, {args.repeats} before and {args.repeats} after "
                "the vs-gym rows; spread = (max - min) / median of a row's windows")
    print()
    print(text_table(THROUGHPUT_HEAD, t_cells))
    print(f"\n# {ref_note}\n")
    print(text_table(probe_head(args), p_cells))
    print("\n# fresh processes: peak RSS = ru_maxrss (1 MB = 10^6 bytes; 'import' = after the imports); first call "
          "= import gymnasium + vs_gym, gym.make(id, robot='free'), reset(), first step(); process = the whole "
          "subprocess, interpreter start included")

    if args.markdown is not None:
        body = "\n".join(["### Core throughput", "", f"Command: `{command}`", "",
                           *(f"- {ln}" for ln in environment_lines(args)), f"- {ref_note}", "",
                           markdown_table(THROUGHPUT_HEAD, t_cells), "", markdown_table(probe_head(args), p_cells),
                           "", "Fresh processes: peak RSS is `ru_maxrss` (1 MB = 10^6 bytes; in brackets after the "
                           "imports); the first call is `import vs_gym` + `gym.make(id, robot=\"free\")` + `reset()`"
                           " + the first `step()`; process is the whole subprocess, interpreter start included."])
        try:
            markdown_block.write(args.markdown, "core_throughput", body)
        except ValueError as e:
            print(f"error: {args.markdown}: {e}", file=sys.stderr)
            return 2
        print(f"# wrote {args.markdown}")
    failed = ref.error is not None or any(r.error for r in rows) or any(
        p.rss_error or p.first_error for p in probes)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
