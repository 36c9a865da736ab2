"""``vs-gym train``: a Stable-Baselines3 agent with the hyperparameters of ``agents/configs/<algo>.yaml``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

import yaml

from agents import ALGOS
from agents.cli.common import note, parse_env_kwargs, unpickling_warning
from agents.learn.splits import DEFAULT_TIER, TRAIN_TIERS
from agents.learn.train import TrainingInterrupted, load_hyperparams, train
from agents.learn.zoo import env_short

NAME = "train"
#: the robot ``agents.learn.train`` uses when neither ``--env-kwargs`` nor the config names one
DEFAULT_ROBOT = "free"


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(NAME, help="train a Stable-Baselines3 agent",
                              description="Train PPO/SAC/TD3 with hyperparameters from agents/configs/<algo>.yaml.")
    p.add_argument("--algo", required=True, help=f"one of {', '.join(ALGOS)}")
    p.add_argument("--env", required=True, help="env id, e.g. vs_gym/PointsFace-v2")
    p.add_argument("-n", "--n-timesteps", type=int, default=None, help="total timesteps (default: from the config)")
    p.add_argument("--seed", type=int, default=0, help="training seed: the envs reset with SEED+i (default 0)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V",
                   help=f"env keyword arguments, values read as YAML (default robot: the config's, else "
                        f"{DEFAULT_ROBOT})")
    p.add_argument("--config", default=None, help="hyperparameter YAML (or a run's saved config.yaml)")
    p.add_argument("--out", default=None, help="output directory (default runs/<env>-<algo>-s<seed>)")
    p.add_argument("--n-envs", type=int, default=None, help="parallel envs (default: the config's n_envs)")
    p.add_argument("--vec", choices=("auto", "native", "subproc", "dummy"), default=None,
                   help="vector env: native (one numpy batch: free camera, features), subproc (one process per env), "
                        "dummy (the envs in turn, in this process), or auto (default: native where it applies, else "
                        "subproc)")
    p.add_argument("--tier", default=None, metavar="TIER",
                   help=f"training split: {', '.join(TRAIN_TIERS)} (default {DEFAULT_TIER}): the tier's env kwargs and "
                        "wrappers with starts from the training seed range (docs/agents.md, 'Training protocol'); "
                        "with --resume, the run's")
    p.add_argument("--resume", action="store_true", help="continue an interrupted run from its last checkpoint")
    p.add_argument("--init-from", default=None, metavar="AGENT",
                   help="start from a trained agent's weights (an agent .json, or an SB3 .zip, unpickled): "
                        "fine-tuning; the network must match the config's, PPO's log_std comes from the config")
    p.add_argument("--critic-warmup", type=int, default=None, metavar="N",
                   help="SAC/TD3: hold the actor still for the first N gradient updates, so that a warm-started "
                        "critic learns the run's reward first (default 0)")
    p.add_argument("--overwrite", action="store_true", help="replace an existing output directory")
    p.add_argument("--no-progress", action="store_true", help="no progress bar (e.g. for logs)")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--eval-freq", type=int, default=None, help="evaluate every N steps (default 10000, and at the end)")
    p.add_argument("--eval-episodes", type=int, default=None, help="episodes per evaluation (default 20)")
    p.add_argument("--save-freq", type=int, default=None, help="checkpoint every N env steps (default 10000)")
    p.add_argument("-v", "--verbose", type=int, default=0,
                   help="Stable-Baselines3 verbosity: 0 quiet (default), 1 training logs, 2 debug")
    return p


def _robot_note(a: argparse.Namespace, env_kwargs: dict[str, Any]) -> None:
    """``robot: free (default for train)`` when neither ``--env-kwargs`` nor the config (or, with ``--resume``,
    the run) names the robot. Silent when the config cannot be read: ``train`` itself reports that."""
    if "robot" in env_kwargs:
        return
    try:
        if a.resume:
            out = Path(a.out) if a.out else Path("runs") / f"{env_short(a.env)}-{a.algo}-s{a.seed}"
            run = yaml.safe_load((out / "config.yaml").read_text())
            robot = run["env_kwargs"]["robot"]
            note(f"robot: {robot} (from the run's config.yaml)")
            return
        robot = (load_hyperparams(a.algo, a.env, a.config).get("env_kwargs") or {}).get("robot")
    except Exception:  # only a note: train reports a bad config or run itself
        return
    note(f"robot: {robot} (from the config)" if robot else f"robot: {DEFAULT_ROBOT} (default for train)")


def run(a: argparse.Namespace) -> int:
    env_kwargs = parse_env_kwargs(a.env_kwargs)
    _robot_note(a, env_kwargs)
    if a.init_from:
        unpickling_warning(NAME, [a.init_from])
    try:
        path = train(a.algo, a.env, n_timesteps=a.n_timesteps, seed=a.seed, env_kwargs=env_kwargs,
                     config=a.config, out=a.out, n_envs=a.n_envs, resume=a.resume, overwrite=a.overwrite,
                     progress_bar=not a.no_progress, verbose=a.verbose, n_threads=a.threads, eval_freq=a.eval_freq,
                     eval_episodes=a.eval_episodes, save_freq=a.save_freq, vec=a.vec, tier=a.tier,
                     init_from=a.init_from, critic_warmup=a.critic_warmup)
    except TrainingInterrupted as e:
        print(f"vs-gym train: {e}", file=sys.stderr)
        return e.exit_status
    print(f"saved {path} (config.yaml, metadata.json, checkpoints/, eval/, tb/ beside it)")
    return 0
