"""The ``vs-gym`` console script: ``demo`` (reference policies, needs only the base install) and ``train``,
``evaluate``, ``compare``, ``leaderboard``, ``tune`` (the ``[train]`` extra; Stable-Baselines3 and torch are
imported inside the commands).

It lives outside :mod:`vs_gym` so that the environment package never imports :mod:`agents` or :mod:`baselines`.
"""

from __future__ import annotations

import argparse
import functools
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from agents import ALGOS


def parse_env_kwargs(items: Sequence[str] | None) -> dict[str, Any]:
    """``["robot=free", "feature_noise_px=0.5"]`` -> dict, values parsed as YAML scalars (``--env-kwargs`` of every
    ``vs-gym`` subcommand)."""
    import yaml

    out: dict[str, Any] = {}
    for item in items or []:
        if "=" not in item:
            raise ValueError(f"--env-kwargs expects key=value, got {item!r}")
        k, v = item.split("=", 1)
        out[k.strip()] = yaml.safe_load(v)
    return out


def run_demo(env_id: str, policy: str, robot: str, seed: int, episodes: int, env_kwargs: dict[str, object]) -> int:
    """Run a reference policy on the scenario of ``env_id`` and print each episode's outcome."""
    import gymnasium as gym

    import baselines
    import vs_gym  # noqa: F401  (registers the ids)

    env = gym.make(env_id, robot=robot, **env_kwargs)
    pol = baselines.make(policy, env)
    print(f"{env_id}  robot={robot}  policy={policy}")
    successes = 0
    for ep in range(episodes):
        obs, info = env.reset(seed=seed + ep)
        pol.reset()
        pol.observe_info(info)
        t0, steps, ret = time.perf_counter(), 0, 0.0
        start_err = info["feature_error_px"]
        while True:
            action, _ = pol.predict(obs)
            obs, r, term, trunc, info = env.step(action)
            pol.observe_info(info)
            steps, ret = steps + 1, ret + r
            if term or trunc:
                break
        outcome = info["termination_reason"] or ("time_limit" if trunc else "running")
        successes += bool(info["is_success"])
        print(
            f"episode {ep}: {outcome:<15} steps={steps:<4d} error {start_err:7.1f} px -> "
            f"{info['feature_error_px']:7.2f} px  return={ret:8.2f}  wall={time.perf_counter() - t0:.2f} s"
        )
    print(f"success {successes}/{episodes}")
    env.close()
    return 0


def _default_env_for(policy: str) -> str:
    """PointsFace-v1, or the first registered id whose target kind the policy supports."""
    import importlib

    import baselines
    import vs_gym

    module, cls = baselines.POLICIES[policy].split(":")
    supported = getattr(getattr(importlib.import_module(module), cls), "supported_targets", None)
    for env_id in vs_gym.ENV_IDS:
        if supported is None or isinstance(vs_gym.load_scenario(vs_gym.ENV_SCENARIOS[env_id]).target, supported):
            return env_id
    raise SystemExit(f"vs-gym: policy {policy!r} supports none of {vs_gym.ENV_IDS}")


def add_subcommands(subparsers: Any) -> None:
    """Add ``train``, ``evaluate``, ``compare``, ``leaderboard``, ``tune`` and ``sweep`` to an argparse subparsers
    object."""
    from agents.backends import add_backend_arguments

    p = subparsers.add_parser("train", help="train a Stable-Baselines3 agent",
                              description="Train PPO/SAC/TD3 with hyperparameters from configs/agents/<algo>.yaml.")
    p.add_argument("--algo", required=True, help=f"one of {', '.join(ALGOS)}")
    p.add_argument("--env", required=True, help="env id, e.g. vs_gym/PointsFace-v1")
    p.add_argument("-n", "--n-timesteps", type=int, default=None, help="total timesteps (default: from the config)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V", help="env keyword arguments")
    p.add_argument("--config", default=None, help="hyperparameter YAML (or a run's saved config.yaml)")
    p.add_argument("--out", default=None, help="output directory (default runs/<env>-<algo>-s<seed>)")
    p.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: the config's n_envs)")
    p.add_argument("--vec", choices=("auto", "native", "subproc", "dummy"), default=None,
                   help="vector env: native (one numpy batch: free camera, features), subproc (one process per env), "
                        "dummy (the envs in turn, in this process), or auto (default: native where it applies, else "
                        "subproc)")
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
    g.add_argument("--suite", help="suite YAML or a shipped suite's name (configs/suites/, e.g. pointsface-free-easy)")
    p.add_argument("--policy", required=True, help="baseline NAME, PATH.zip or zoo:ALGO")
    p.add_argument("--episodes", type=int, default=None,
                   help="with --suite: run its first N starts (default: all); with --env: N seeded starts (default 20)")
    p.add_argument("--seed", type=int, default=0, help="first seed of an --env suite (>= 0)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V")
    p.add_argument("--out", default=None, help="output directory (default results/<suite>/): <policy>.json, .csv")
    p.add_argument("--overwrite", action="store_true", help="replace existing <policy>.json/.csv in --out")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1: honest per-step times)")
    add_backend_arguments(p, "chunks of episodes")
    p.add_argument("--video", default=None, metavar="DIR", help="film one episode to DIR/<policy>_ep<K>.mp4")
    p.add_argument("--video-episode", type=int, default=0, metavar="K", help="episode filmed by --video (default 0)")
    p.set_defaults(func=functools.partial(_guarded, "evaluate", _evaluate))

    p = subparsers.add_parser("compare", help="leaderboard of several policies on one suite",
                              description="Markdown table, JSON/CSV and plots for several policies on one suite.")
    p.add_argument("--suite", required=True, help="suite YAML or a shipped suite's name (e.g. pointsface-free-easy)")
    p.add_argument("--policies", required=True, help="comma-separated: nf,ibvs,zoo:sac,runs/x/model.zip")
    p.add_argument("--episodes", type=int, default=None, help="run the suite's first N starts (default: all)")
    p.add_argument("--plot-episode", type=int, default=0, help="episode drawn in the trajectory plots (default 0)")
    p.add_argument("--out", default=None, help="output directory (default results/compare-<suite>/)")
    p.add_argument("--overwrite", action="store_true")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1: honest per-step times)")
    add_backend_arguments(p, "chunks of each policy's episodes")
    p.add_argument("--video", default=None, metavar="DIR", help="film the --plot-episode of each policy to DIR")
    p.set_defaults(func=functools.partial(_guarded, "compare", _compare))

    from agents.leaderboard import add_parser as add_leaderboard
    from agents.sweep import add_parser as add_sweep
    from agents.tune import add_parser as add_tune

    add_leaderboard(subparsers, functools.partial(_guarded, "leaderboard"))
    add_tune(subparsers, functools.partial(_guarded, "tune"))
    add_sweep(subparsers, functools.partial(_guarded, "sweep"))


def _train(a: argparse.Namespace) -> int:
    from agents.train import TrainingInterrupted, train

    try:
        path = train(a.algo, a.env, n_timesteps=a.n_timesteps, seed=a.seed, env_kwargs=parse_env_kwargs(a.env_kwargs),
                     config=a.config, out=a.out, n_envs=a.n_envs, resume=a.resume, overwrite=a.overwrite,
                     progress_bar=not a.no_progress, verbose=a.verbose, n_threads=a.threads, eval_freq=a.eval_freq,
                     eval_episodes=a.eval_episodes, save_freq=a.save_freq, vec=a.vec)
    except TrainingInterrupted as e:
        print(f"vs-gym train: {e}", file=sys.stderr)
        return e.exit_status
    print(f"saved {path} (config.yaml, metadata.json, checkpoints/, eval/, tb/ beside it)")
    return 0


def _evaluate(a: argparse.Namespace) -> int:
    from agents import set_torch_threads
    from agents.backends import Cell, backend_of, evaluate_cells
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

    set_torch_threads(a.threads)
    backend = backend_of(a)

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
    if a.video is not None:
        if backend is not None and backend.name != "local":
            raise ValueError("--video films in this process: use it with --backend local")
        result = evaluate_policy(suite, a.policy, video=a.video, video_episode=a.video_episode)
    else:
        result = evaluate_cells([Cell(suite, a.policy)], backend)[0][0]
    jpath, cpath = write_result(result, out, label, overwrite=a.overwrite)
    s = result["summary"]
    fmt = lambda v, d, u: "-" if v is None else f"{v:.{d}f} {u}"  # noqa: E731
    print(f"{a.policy} on {suite.name}: success {s['success_pct']:.1f}% ({s['episodes']} episodes), "
          f"FOV loss {s['fov_pct']:.1f}%, median final error {fmt(s['median_final_error_px'], 2, 'px')}, "
          f"median time to success {fmt(s['median_time_to_success_s'], 2, 's')}")
    print(f"wrote {jpath} and {cpath}" + (f" and {result['video']}" if "video" in result else ""))
    return 0


def _compare(a: argparse.Namespace) -> int:
    from agents import set_torch_threads
    from agents.backends import backend_of
    from agents.compare import compare
    from agents.evaluate import load_suite, with_episodes

    set_torch_threads(a.threads)
    backend = backend_of(a)

    suite = with_episodes(load_suite(a.suite), a.episodes)
    specs = [s.strip() for s in a.policies.split(",") if s.strip()]
    out = Path(a.out) if a.out else Path("results") / f"compare-{suite.name}"
    paths = compare(suite, specs, out, episode=a.plot_episode, overwrite=a.overwrite, backend=backend,
                    video=a.video)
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
    except ImportError as e:  # Stable-Baselines3 / torch missing
        print(f"vs-gym {name}: error: {e} (install the [train] extra: pip install -e '.[train]')", file=sys.stderr)
        return 2


def main(argv: Sequence[str] | None = None) -> int:
    """The ``vs-gym`` console script (``python -m agents.cli ...``)."""
    import vs_gym

    parser = argparse.ArgumentParser(prog="vs-gym", description="Constrained visual-servoing benchmark.")
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="run a reference policy on the default scenario and print the outcome")
    demo.add_argument("--env", default=None, choices=vs_gym.ENV_IDS,
                      help="default: PointsFace, or the first id whose target the policy supports")
    demo.add_argument("--policy", default="ibvs", help="a name from baselines.POLICIES")
    demo.add_argument("--robot", default="panda", choices=("panda", "free"))
    demo.add_argument("--seed", type=int, default=0)
    demo.add_argument("--episodes", type=int, default=1)
    demo.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE")
    add_subcommands(sub)
    args = parser.parse_args(argv)
    if args.command == "demo":
        import baselines

        if args.policy not in baselines.POLICIES:
            parser.error(f"unknown policy {args.policy!r}; known: {sorted(baselines.POLICIES)}")
        env_id = args.env or _default_env_for(args.policy)
        try:
            env_kwargs = parse_env_kwargs(args.env_kwargs)
        except ValueError as e:
            parser.error(str(e))
        return run_demo(env_id, args.policy, args.robot, args.seed, args.episodes, env_kwargs)
    rc = args.func(args)
    return int(rc or 0)


if __name__ == "__main__":
    sys.exit(main())
