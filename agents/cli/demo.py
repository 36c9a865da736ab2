"""``vs-gym demo``: a reference policy on one env, each episode's outcome printed (the base install suffices)."""

from __future__ import annotations

import argparse
import importlib
import time
from typing import Any

import gymnasium as gym

import baselines
import vs_gym
from agents.cli.common import check_count, note, parse_env_kwargs, resolve_robot
from vs_gym.env import ROBOTS

NAME = "demo"
#: the robot of ``gym.make`` (the Panda arm), and so of ``demo``
DEFAULT_ROBOT = "panda"


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        NAME, help="run a reference policy on the default scenario and print the outcome",
        description="Run an analytic reference policy (baselines.POLICIES) on one env and print each episode's "
                    "outcome, steps, feature error and return; needs only the base install. "
                    "Example: vs-gym demo --policy nf --episodes 3.")
    p.add_argument("--env", default=None, choices=vs_gym.ENV_IDS,
                   help="default: PointsFace, or the first id whose target the policy supports")
    p.add_argument("--policy", default="ibvs", help="a name from baselines.POLICIES (default ibvs)")
    p.add_argument("--robot", default=None, choices=ROBOTS,
                   help=f"camera mount: panda (the Panda arm's hand camera) or free (a free-flying camera); default "
                        f"--env-kwargs robot=..., else {DEFAULT_ROBOT} (as gym.make)")
    p.add_argument("--seed", type=int, default=0,
                   help="reset seed of episode 0; episode k resets with SEED+k (>= 0, default 0)")
    p.add_argument("--episodes", type=int, default=1, help="episodes to run (>= 1, default 1)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="env keyword arguments, values read as YAML (e.g. feature_noise_px=0.5 robot=free)")
    return p


def default_env_for(policy: str) -> str:
    """PointsFace-v2, or the first registered id whose target kind the policy supports."""
    module, cls = baselines.POLICIES[policy].split(":")
    supported = getattr(getattr(importlib.import_module(module), cls), "supported_targets", None)
    for env_id in vs_gym.ENV_IDS:
        if supported is None or isinstance(vs_gym.load_scenario(vs_gym.ENV_SCENARIOS[env_id]).target, supported):
            return env_id
    raise ValueError(f"policy {policy!r} supports none of {list(vs_gym.ENV_IDS)}")


def run_demo(env_id: str, policy: str, robot: str, seed: int, episodes: int, env_kwargs: dict[str, object]) -> int:
    """Run a reference policy on the scenario of ``env_id`` and print each episode's outcome."""
    env = gym.make(env_id, robot=robot, **{k: v for k, v in env_kwargs.items() if k != "robot"})
    try:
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
    finally:
        env.close()
    return 0


def run(args: argparse.Namespace) -> int:
    if args.policy not in baselines.POLICIES:
        raise ValueError(f"unknown policy {args.policy!r}; known: {sorted(baselines.POLICIES)}")
    check_count(args.episodes, "--episodes")
    check_count(args.seed, "--seed", minimum=0)
    env_kwargs = parse_env_kwargs(args.env_kwargs)
    robot = resolve_robot(NAME, args.robot, env_kwargs, DEFAULT_ROBOT)
    env_id = args.env
    if env_id is None:
        env_id = default_env_for(args.policy)
        if env_id != vs_gym.ENV_IDS[0]:
            note(f"env: {env_id} (the first id whose target {args.policy} supports)")
    return run_demo(env_id, args.policy, robot, args.seed, args.episodes, env_kwargs)
