"""The ``vs-gym`` command: ``demo`` here; ``train``, ``evaluate`` and ``compare`` from :mod:`agents.cli`."""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence
from typing import Any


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
    """PointsFace-v0, or the first registered id whose target kind the policy supports."""
    import importlib

    import baselines
    import vs_gym

    module, cls = baselines.POLICIES[policy].split(":")
    supported = getattr(getattr(importlib.import_module(module), cls), "supported_targets", None)
    for env_id in vs_gym.ENV_IDS:
        if supported is None or isinstance(vs_gym.load_scenario(vs_gym.ENV_SCENARIOS[env_id]).target, supported):
            return env_id
    raise SystemExit(f"vs-gym: policy {policy!r} supports none of {vs_gym.ENV_IDS}")


def main(argv: Sequence[str] | None = None) -> int:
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
    try:
        from agents.cli import add_subcommands
    except ImportError as e:  # agents need the [train] extra
        add_subcommands = None
        missing = str(e)
    if add_subcommands is not None:
        add_subcommands(sub)
    else:
        for name in ("train", "evaluate", "compare"):
            p = sub.add_parser(name, help=f"(needs: pip install 'vs-gym[train]': {missing})")
            p.set_defaults(func=lambda a: parser.error("install the [train] extra: pip install -e '.[train]'"))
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
