"""``vs-gym train | evaluate | compare`` subcommands (added to the ``vs-gym`` console script by vs_gym/cli.py)."""

from __future__ import annotations

import argparse
import functools
import sys
from pathlib import Path
from typing import Any

from agents import ALGOS


def add_subcommands(subparsers: Any) -> None:
    """Add ``train``, ``evaluate`` and ``compare`` to an argparse subparsers object."""
    p = subparsers.add_parser("train", help="train a Stable-Baselines3 agent",
                              description="Train PPO/SAC/TD3 with hyperparameters from configs/agents/<algo>.yaml.")
    p.add_argument("--algo", required=True, help=f"one of {', '.join(ALGOS)}")
    p.add_argument("--env", required=True, help="env id, e.g. vs_gym/PointsFace-v1")
    p.add_argument("-n", "--n-timesteps", type=int, default=None, help="total timesteps (default: from the config)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V", help="env keyword arguments")
    p.add_argument("--config", default=None, help="hyperparameter YAML (or a run's saved config.yaml)")
    p.add_argument("--out", default=None, help="output directory (default runs/<env>-<algo>-s<seed>)")
    p.add_argument("--n-envs", type=int, default=None, help="parallel envs (>1: subprocess vector env)")
    p.add_argument("--resume", action="store_true", help="continue an interrupted run from its last checkpoint")
    p.add_argument("--overwrite", action="store_true", help="replace an existing output directory")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (e.g. for logs)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--eval-freq", type=int, default=None, help="evaluate every N steps (default 10000, and at the end)")
    p.add_argument("--eval-episodes", type=int, default=None, help="episodes per evaluation (default 20)")
    p.add_argument("--save-freq", type=int, default=None, help="checkpoint every N env steps (default 10000)")
    p.add_argument("-v", "--verbose", type=int, default=0)
    p.set_defaults(func=functools.partial(_guarded, "train", _train))

    p = subparsers.add_parser("evaluate", help="evaluate one policy on a seeded suite",
                              description="Run a reference policy, a saved agent or zoo:ALGO on fixed starts.")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--env", help="env id (an ad-hoc suite with --episodes/--seed/--env-kwargs)")
    g.add_argument("--suite", help="suite YAML, or the name of a shipped one (configs/suites/: pointsface-free, ...)")
    p.add_argument("--policy", required=True, help="baseline NAME, PATH.zip or zoo:ALGO")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V")
    p.add_argument("--out", default=None, help="output directory (default results/<suite>/)")
    p.add_argument("--overwrite", action="store_true")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1: honest per-step times)")
    p.set_defaults(func=functools.partial(_guarded, "evaluate", _evaluate))

    p = subparsers.add_parser("compare", help="leaderboard of several policies on one suite",
                              description="Markdown table, JSON/CSV and plots for several policies on one suite.")
    p.add_argument("--suite", required=True, help="suite YAML, or the name of a shipped one (e.g. pointsface-free)")
    p.add_argument("--policies", required=True, help="comma-separated: nf,ibvs,zoo:sac,runs/x/model.zip")
    p.add_argument("--episode", type=int, default=0, help="episode drawn in the trajectory plots")
    p.add_argument("--out", default=None, help="output directory (default results/compare-<suite>/)")
    p.add_argument("--overwrite", action="store_true")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1: honest per-step times)")
    p.set_defaults(func=functools.partial(_guarded, "compare", _compare))


def _train(a: argparse.Namespace) -> int:
    from agents.train import TrainingInterrupted, train
    from vs_gym.cli import parse_env_kwargs

    try:
        path = train(a.algo, a.env, n_timesteps=a.n_timesteps, seed=a.seed, env_kwargs=parse_env_kwargs(a.env_kwargs),
                     config=a.config, out=a.out, n_envs=a.n_envs, resume=a.resume, overwrite=a.overwrite,
                     progress_bar=not a.no_progress, verbose=a.verbose, n_threads=a.threads, eval_freq=a.eval_freq,
                     eval_episodes=a.eval_episodes, save_freq=a.save_freq)
    except TrainingInterrupted as e:
        print(f"vs-gym train: {e}", file=sys.stderr)
        return e.exit_status
    print(f"saved {path} (config.yaml, metadata.json, checkpoints/, eval/, tb/ beside it)")
    return 0


def _evaluate(a: argparse.Namespace) -> int:
    from agents import set_torch_threads
    from agents.evaluate import evaluate_policy, load_suite, make_suite, policy_label, prepare_out, write_result
    from vs_gym.cli import parse_env_kwargs

    set_torch_threads(a.threads)

    if a.suite:
        if a.env_kwargs:
            raise ValueError("--env-kwargs cannot be combined with --suite (the suite fixes them)")
        suite = load_suite(a.suite)
    else:
        suite = make_suite(a.env, a.episodes, a.seed, parse_env_kwargs(a.env_kwargs))
    label = policy_label(a.policy)
    out = Path(a.out) if a.out else Path("results") / suite.name / label
    prepare_out(out, a.overwrite)
    result = evaluate_policy(suite, a.policy)
    jpath, cpath = write_result(result, out, label)
    s = result["summary"]
    print(f"{a.policy} on {suite.name}: success {s['success_pct']:.1f}% ({s['episodes']} episodes), "
          f"FOV loss {s['fov_pct']:.1f}%, median final error {s['median_final_error_px']:.2f} px")
    print(f"wrote {jpath} and {cpath}")
    return 0


def _compare(a: argparse.Namespace) -> int:
    from agents import set_torch_threads
    from agents.compare import compare
    from agents.evaluate import load_suite

    set_torch_threads(a.threads)

    suite = load_suite(a.suite)
    specs = [s.strip() for s in a.policies.split(",") if s.strip()]
    out = Path(a.out) if a.out else Path("results") / f"compare-{suite.name}"
    paths = compare(suite, specs, out, episode=a.episode, overwrite=a.overwrite)
    print(paths["markdown"].read_text())
    print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0


def _guarded(name: str, fn: Any, args: argparse.Namespace) -> int:
    """Run a subcommand; user errors become a one-line message and exit status 2 (no traceback)."""
    try:
        return int(fn(args) or 0)
    except (ValueError, FileNotFoundError, FileExistsError) as e:
        print(f"vs-gym {name}: error: {e}", file=sys.stderr)
        return 2


def main(argv: list[str] | None = None) -> int:
    """Stand-alone entry point (``python -m agents.cli ...``) for testing without vs_gym/cli.py."""
    parser = argparse.ArgumentParser(prog="vs-gym")
    sub = parser.add_subparsers(dest="command", required=True)
    add_subcommands(sub)
    args = parser.parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
