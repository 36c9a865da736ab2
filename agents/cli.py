"""``vs-gym train | evaluate | compare | leaderboard | tune`` subcommands (added to the ``vs-gym`` console script by
vs_gym/cli.py)."""

from __future__ import annotations

import argparse
import functools
import sys
from pathlib import Path
from typing import Any

from agents import ALGOS


def add_subcommands(subparsers: Any) -> None:
    """Add ``train``, ``evaluate``, ``compare``, ``leaderboard`` and ``tune`` to an argparse subparsers object."""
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
    p.add_argument("-v", "--verbose", type=int, default=0)
    p.set_defaults(func=functools.partial(_guarded, "train", _train))

    p = subparsers.add_parser("evaluate", help="evaluate one policy on a seeded suite",
                              description="Run a reference policy, a saved agent or zoo:ALGO on fixed starts.")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--env", help="env id (an ad-hoc suite with --episodes/--seed/--env-kwargs)")
    g.add_argument("--suite", help="suite YAML, or the name of a shipped one (configs/suites/: pointsface-free-easy, ...)")
    p.add_argument("--policy", required=True, help="baseline NAME, PATH.zip or zoo:ALGO")
    p.add_argument("--episodes", type=int, default=None,
                   help="with --suite: run its first N starts (default: all); with --env: N seeded starts (default 20)")
    p.add_argument("--seed", type=int, default=0, help="first seed of an --env suite (>= 0)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V")
    p.add_argument("--out", default=None, help="output directory (default results/<suite>/): <policy>.json, .csv")
    p.add_argument("--overwrite", action="store_true", help="replace existing <policy>.json/.csv in --out")
    p.set_defaults(func=functools.partial(_guarded, "evaluate", _evaluate))

    p = subparsers.add_parser("compare", help="leaderboard of several policies on one suite",
                              description="Markdown table, JSON/CSV and plots for several policies on one suite.")
    p.add_argument("--suite", required=True, help="suite YAML, or the name of a shipped one (e.g. pointsface-free-easy)")
    p.add_argument("--policies", required=True, help="comma-separated: nf,ibvs,zoo:sac,runs/x/model.zip")
    p.add_argument("--episodes", type=int, default=None, help="run the suite's first N starts (default: all)")
    p.add_argument("--plot-episode", type=int, default=0, help="episode drawn in the trajectory plots (default 0)")
    p.add_argument("--out", default=None, help="output directory (default results/compare-<suite>/)")
    p.add_argument("--overwrite", action="store_true")
    p.set_defaults(func=functools.partial(_guarded, "compare", _compare))

    from agents.leaderboard import add_parser as add_leaderboard
    from agents.tune import add_parser as add_tune

    add_leaderboard(subparsers, functools.partial(_guarded, "leaderboard"))
    add_tune(subparsers, functools.partial(_guarded, "tune"))


def _train(a: argparse.Namespace) -> int:
    from agents.train import train
    from vs_gym.cli import parse_env_kwargs

    path = train(a.algo, a.env, n_timesteps=a.n_timesteps, seed=a.seed, env_kwargs=parse_env_kwargs(a.env_kwargs),
                 config=a.config, out=a.out, n_envs=a.n_envs, resume=a.resume, overwrite=a.overwrite,
                 progress_bar=not a.no_progress, verbose=a.verbose, n_threads=a.threads)
    print(f"saved {path} (config.yaml, metadata.json, checkpoints/, eval/, tb/ beside it)")
    return 0


def _evaluate(a: argparse.Namespace) -> int:
    from agents.evaluate import (
        check_no_results,
        evaluate_policy,
        load_suite,
        make_suite,
        policy_label,
        result_paths,
        with_episodes,
        write_result,
    )
    from vs_gym.cli import parse_env_kwargs

    if a.suite:
        if a.env_kwargs:
            raise ValueError("--env-kwargs cannot be combined with --suite (the suite fixes them)")
        if a.seed != 0:
            raise ValueError("--seed cannot be combined with --suite (the suite fixes its seeds)")
        suite = with_episodes(load_suite(a.suite), a.episodes)
    else:
        suite = make_suite(a.env, 20 if a.episodes is None else a.episodes, a.seed, parse_env_kwargs(a.env_kwargs))
    label = policy_label(a.policy)
    out = Path(a.out) if a.out else Path("results") / suite.name
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"--out {out} exists and is not a directory")
    check_no_results(list(result_paths(out, label)), a.overwrite)  # before the run, not after it
    result = evaluate_policy(suite, a.policy)
    jpath, cpath = write_result(result, out, label, overwrite=a.overwrite)
    s = result["summary"]
    fmt = lambda v, d, u: "-" if v is None else f"{v:.{d}f} {u}"  # noqa: E731
    print(f"{a.policy} on {suite.name}: success {s['success_pct']:.1f}% ({s['episodes']} episodes), "
          f"FOV loss {s['fov_pct']:.1f}%, median final error {fmt(s['median_final_error_px'], 2, 'px')}, "
          f"median time to success {fmt(s['median_time_to_success_s'], 2, 's')}")
    print(f"wrote {jpath} and {cpath}")
    return 0


def _compare(a: argparse.Namespace) -> int:
    from agents.compare import compare
    from agents.evaluate import load_suite, with_episodes

    suite = with_episodes(load_suite(a.suite), a.episodes)
    specs = [s.strip() for s in a.policies.split(",") if s.strip()]
    out = Path(a.out) if a.out else Path("results") / f"compare-{suite.name}"
    paths = compare(suite, specs, out, episode=a.plot_episode, overwrite=a.overwrite)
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
