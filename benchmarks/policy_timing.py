"""Compute time per control step of every reference policy, as a Markdown table.

For each policy in ``baselines.POLICIES`` (plus IBVS variants) and every env id it supports (free camera), one
real episode is run with the policy and its observations are recorded; the recording is then replayed ``--repeats``
times through a freshly reset policy, timing each ``predict()``. Reported: the median and 90th percentile of the
per-step time (the first predict of an episode excluded) and, separately, the first predict (for "planned-ibvs"
that is the planning). Targets: IBVS < 50 us (``interaction="desired"`` or constant depth), NF < 200 us,
planning < 2 s.

    python3 benchmarks/policy_timing.py [--repeats 3] [--seed 0] [--policies ibvs pbvs ...] [--markdown PATH]

``--markdown PATH`` also writes the table between ``<!-- policy_timing:begin -->`` and
``<!-- policy_timing:end -->`` of PATH (``benchmarks/markdown_block.py``).
"""

from __future__ import annotations

import argparse
import gc
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import baselines  # noqa: E402
import vs_gym  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import markdown_block  # noqa: E402


@dataclass
class Variant:
    """One row family: a registered policy with options, and its targets (seconds; None = no target)."""

    name: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    step_target_s: float | None = None
    first_target_s: float | None = None
    #: target kinds the step target applies to (None = all)
    target_kinds: tuple[str, ...] | None = None

    @property
    def label(self) -> str:
        opts = ", ".join(f"{k}={v}" for k, v in self.kwargs.items())
        return f"{self.name}" + (f" ({opts})" if opts else "")


#: "goal-z" stands for the goal depth of the env (a constant depth)
VARIANTS = [
    Variant("ibvs", {"interaction": "desired"}, step_target_s=50e-6),
    Variant("ibvs", {"interaction": "current", "depth": "goal-z"}, step_target_s=50e-6, target_kinds=("points",)),
    Variant("ibvs", {}),
    Variant("ibvs", {"interaction": "current", "depth": "estimated"}),
    Variant("pbvs", {}),
    Variant("nf", {}, step_target_s=200e-6),
    Variant("image-potential", {}),
    Variant("barrier-potential", {}),
    Variant("planned-ibvs", {}, first_target_s=2.0),
]


def resolve(kwargs: dict[str, Any], env: gym.Env) -> dict[str, Any]:
    out = dict(kwargs)
    if out.get("depth") == "goal-z":
        out["depth"] = float(env.unwrapped.model.goal_pose[2, 3])
    return out


def make_policy(v: Variant, env: gym.Env) -> Any | None:
    """The policy, or None when it does not support this env (ValueError at construction)."""
    cls = baselines.policy_class(v.name)
    kinds = getattr(cls, "supported_targets", None)
    if kinds is not None and not isinstance(env.unwrapped.model.target, kinds):
        return None
    try:
        return baselines.make(v.name, env, **resolve(v.kwargs, env))
    except ValueError:
        return None


def record_episode(env: gym.Env, policy: Any, seed: int) -> tuple[list[dict], str]:
    obs, _ = env.reset(seed=seed)
    policy.reset()
    rec, reason = [obs], "timeout"
    while True:
        a, _ = policy.predict(obs)
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            reason = info["termination_reason"] or "timeout"
            break
        rec.append(obs)
    return rec, reason


def replay_times(policy: Any, rec: list[dict], repeats: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-step predict times (first predict excluded) and the first predict times, seconds."""
    steps, firsts = [], []
    clock = time.perf_counter
    for _ in range(repeats):
        policy.reset()
        gc.disable()
        try:
            for k, obs in enumerate(rec):
                t0 = clock()
                policy.predict(obs)
                dt = clock() - t0
                (firsts if k == 0 else steps).append(dt)
        finally:
            gc.enable()
    return np.array(steps), np.array(firsts)


def fmt_us(x: float) -> str:
    return f"{x * 1e6:.0f}"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--policies", nargs="*", default=None, help="registered names to time (default: all)")
    markdown_block.add_option(ap, "policy_timing")
    args = ap.parse_args(argv)
    if args.markdown is not None:
        markdown_block.check(args.markdown, "policy_timing")  # fail before measuring, not after

    unknown = set(args.policies or []) - set(baselines.POLICIES)
    if unknown:
        ap.error(f"unknown policies {sorted(unknown)}; known: {sorted(baselines.POLICIES)}")
    names = list(args.policies or baselines.POLICIES)
    variants = [v for v in VARIANTS if v.name in names]
    variants += [Variant(n) for n in names if n not in {v.name for v in VARIANTS}]

    rows = []
    for v in variants:
        for env_id in vs_gym.ENV_IDS:
            env = gym.make(env_id, robot="free")
            pol = make_policy(v, env)
            if pol is None:
                continue
            rec, reason = record_episode(env, pol, args.seed)
            steps, firsts = replay_times(pol, rec, args.repeats)
            med = float(np.median(steps)) if len(steps) else float("nan")
            p90 = float(np.percentile(steps, 90)) if len(steps) else float("nan")
            first = float(np.median(firsts))
            targets, ok = [], True
            kind = env.unwrapped.model.target.kind
            if v.step_target_s is not None and (v.target_kinds is None or kind in v.target_kinds):
                targets.append(f"step < {fmt_us(v.step_target_s)} us")
                ok &= med < v.step_target_s
            if v.first_target_s is not None:
                targets.append(f"planning < {v.first_target_s:g} s")
                ok &= first < v.first_target_s
            met = ("yes" if ok else "**no**") if targets else "-"
            rows.append((v.label, env_id.split("/")[1], len(rec), reason, fmt_us(med), fmt_us(p90),
                         f"{first * 1e3:.2f}", "; ".join(targets) or "-", met))
            env.close()

    head = ("policy", "env", "steps", "episode", "median us", "p90 us", "first predict ms", "target", "met")
    lines = [f"Policy compute time per control step (free camera, seed {args.seed}, {args.repeats} replays of the "
             "recorded episode; the first predict of an episode excluded from the median)", "",
             "| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    print("\n".join(lines))
    if args.markdown is not None:
        markdown_block.publish(args.markdown, "policy_timing", __file__, argv, "\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
