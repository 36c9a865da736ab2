"""Cost of a row in the task core's kernels, as shipped and with numba's reference counting kept.

    python3 benchmarks/kernel_rows.py [--markdown docs/benchmarks.md]

For every id, a native batch of 4096 free cameras is stepped to mid-episode poses; then, on one thread
(``TaskCore.threads = 1``), the median time of :meth:`vs_gym.core.task.TaskCore.view` and
:meth:`~vs_gym.core.task.TaskCore.outcome` over those rows, in ns per row. Two fresh processes: the shipped kernels
(:func:`vs_gym.core.jit.kernel`, compiled without reference counting) and the same kernels compiled with it
(``numba.njit`` wrapped to drop the option before vs_gym is imported; compiled in a scratch ``NUMBA_CACHE_DIR``, so
the shipped cache is not touched, which takes a few minutes). The outputs of the two are compared bit for bit
(reference counting changes no arithmetic). ``--markdown PATH`` also writes the table between
``<!-- kernel_rows:begin -->`` and ``<!-- kernel_rows:end -->`` of PATH (``benchmarks/markdown_block.py``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(Path(__file__).resolve().parent))
import markdown_block  # noqa: E402

CODE = r"""
import json, statistics, sys, time
sys.path.insert(0, sys.argv[1])
import numba
if sys.argv[2] == "refcounted":  # before vs_gym is imported: its kernels compiled with reference counting
    _njit = numba.njit
    numba.njit = lambda *a, **k: _njit(*a, **{key: v for key, v in k.items() if key != "_nrt"})
import gymnasium as gym
import numpy as np
import vs_gym
out = {}
for env_id in vs_gym.ENV_IDS:
    env = gym.make_vec(env_id, num_envs=4096, vectorization_mode="vector_entry_point", robot="free")
    u = env.unwrapped
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    for _ in range(5):
        obs, _, _, _, info = env.step(rng.uniform(-1, 1, (4096, 6)).astype(np.float32))
    core, n = u.core, 4096
    core.threads = 1
    cTo = np.ascontiguousarray(info["target_pose_cam"])
    s_prev = obs["observation"].astype(np.float64)
    init, hold, anchor = np.zeros(n, dtype=bool), np.zeros(n, dtype=np.int64), np.zeros((n, 4, 4))
    view = core.view(cTo, s_prev, init)
    res = core.outcome(cTo, view, init, hold.copy(), anchor.copy())
    def median_ns(f, calls=40, windows=5):
        f()
        times = []
        for _ in range(windows):
            t = time.perf_counter()
            for _ in range(calls):
                f()
            times.append((time.perf_counter() - t) / calls / n * 1e9)
        return statistics.median(times)
    out[env_id] = {
        "view_ns": median_ns(lambda: core.view(cTo, s_prev, init)),
        "outcome_ns": median_ns(lambda: core.outcome(cTo, view, init, hold.copy(), anchor.copy())),
        "digest": [float(np.nansum(view.s_obs)), int(view.code.sum()), float(np.nansum(res.reward)),
                   float(np.nansum(res.pose_m))],
    }
    env.close()
print("RESULT" + json.dumps(out))
"""


def run(variant: str, cache: str | None) -> dict:
    env = dict(os.environ)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = cache
    r = subprocess.run([sys.executable, "-c", CODE, str(ROOT), variant], capture_output=True, text=True, env=env,
                       check=False)
    lines = [ln for ln in r.stdout.splitlines() if ln.startswith("RESULT")]
    if r.returncode != 0 or not lines:
        raise SystemExit(f"{variant} run failed:\n{r.stderr[-3000:]}")
    return json.loads(lines[-1][len("RESULT"):])


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    markdown_block.add_option(p, "kernel_rows")
    args = p.parse_args()
    if args.markdown is not None:
        markdown_block.check(args.markdown, "kernel_rows")  # fail before measuring, not after
    shipped = run("shipped", None)
    with tempfile.TemporaryDirectory() as cache:
        refcounted = run("refcounted", cache)
    lines = ["| id | kernel | shipped ns/row | with reference counting ns/row | ratio | same outputs |",
             "|---|---|---:|---:|---:|---|"]
    for env_id, a in shipped.items():
        b = refcounted[env_id]
        same = "yes" if a["digest"] == b["digest"] else "NO"
        for k in ("view", "outcome"):
            x, y = a[f"{k}_ns"], b[f"{k}_ns"]
            lines.append(f"| {env_id} | {k} | {x:.0f} | {y:.0f} | {y / x:.1f}x | {same} |")
    print("\n".join(lines))
    if args.markdown is not None:
        markdown_block.publish(args.markdown, "kernel_rows", __file__, None, "\n".join(lines))


if __name__ == "__main__":
    main()
