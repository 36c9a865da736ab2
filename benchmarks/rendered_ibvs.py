"""IBVS on features measured from the rendered image, against the same starts with exact features; and why
CirclePoint is the hard case (its goal interaction matrix, and a truncated pseudo-inverse as the alternative).

    python3 benchmarks/rendered_ibvs.py [--episodes 20] [--seed 1000]

Starts: ``agents.bench.suites.make_suite(env_id, episodes, seed, {"robot": ROBOT})`` (the starts do not depend on
``feature_source``, tested in tests/test_agents.py). Prints Markdown tables.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

import markdown_block  # noqa: E402

import baselines  # noqa: E402
import vs_gym  # noqa: E402
from agents.bench.episodes import run_episode  # noqa: E402
from agents.bench.metrics import OUTCOMES, summarize  # noqa: E402
from agents.bench.suites import make_suite, make_suite_env, suite_starts  # noqa: E402
from baselines.ibvs import depth_model, interaction_from  # noqa: E402


def run(env_id: str, robot: str, source: str, episodes: int, seed: int, **ibvs_kw: Any) -> dict[str, Any]:
    suite = make_suite(env_id, episodes, seed, {"robot": robot, "feature_source": source})
    starts = suite_starts(suite)
    env = make_suite_env(suite)
    policy = baselines.make("ibvs", env, **ibvs_kw)
    eps = [run_episode(env, policy, cTo0, seed + i)[0] for i, cTo0 in enumerate(starts)]
    env.close()
    return summarize(eps)


def _row(env_id: str, robot: str, source: str, extra: str, s: dict[str, Any]) -> str:
    fails = ", ".join(f"{k} {s[f'{k}_pct']:.0f} %" for k in OUTCOMES if k != "success" and s[f"{k}_pct"])
    return (f"| {env_id.split('/')[1]} | {robot} | {source}{extra} | {s['success_pct']:.0f} | "
            f"{s['precise_success_pct']:.0f} | {fails or '-'} | {s['median_final_error_px']:.2f} |")


def main(argv: list[str] | None = None) -> str:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=1000)
    markdown_block.add_option(ap, "rendered_ibvs")
    args = ap.parse_args(argv)
    if args.markdown is not None:
        markdown_block.check(args.markdown, "rendered_ibvs")  # fail before measuring, not after
    n, seed = args.episodes, args.seed
    lines = [f"IBVS as `baselines.make('ibvs', env)` builds it (interaction mean, goal depth, the tuned gain and "
             f"settle schedule of baselines/configs/ibvs.yaml), {n} starts from seed {seed}, success v2", "",
             "| env | robot | features | success % | precise % | failures | median final error px |",
             "|---|---|---|---:|---:|---|---:|"]
    for env_id in vs_gym.ENV_IDS:
        for robot in ("free", "panda"):
            for source in ("analytic", "rendered"):
                lines.append(_row(env_id, robot, source, "", run(env_id, robot, source, n, seed)))
    cp = "vs_gym/CirclePoint-v2"
    for rcond in (1e-3, 1e-2):
        s = run(cp, "free", "rendered", n, seed, rcond=rcond)
        lines.append(_row(cp, "free", "rendered", f", rcond={rcond:g}", s))
    env = make_suite_env(make_suite(cp, 1, seed))
    m = env.unwrapped.model
    L = interaction_from(m.target, m.desired_features, *depth_model(m.target, m.goal_pose))
    sv = np.linalg.svd(L, compute_uv=False)
    env.close()
    lines += ["", f"CirclePoint goal interaction matrix L(s*, Z*): singular values {np.array2string(sv, precision=3)}"]
    table = "\n".join(lines)
    print(table)
    if args.markdown is not None:
        markdown_block.publish(args.markdown, "rendered_ibvs", __file__, argv, table)
    return table


if __name__ == "__main__":
    main()
