"""PPO on PointsFace (free camera, easy starts) with three SB3 vector envs: the native batch (256 envs,
:func:`agents.learn.vector.make_vec_env`), ``SubprocVecEnv`` (2 envs, one per core) and ``DummyVecEnv`` (256 envs)::

    OMP_NUM_THREADS=1 python3 benchmarks/vec_training.py --budget 120

The shipped PPO entry (``agents/configs/ppo.yaml``: PPOErrorPolicy, ShapedReward) with the same samples per update
for every setup (``n_steps = 4096 / n_envs``, ``batch_size`` 512, ``n_epochs`` 5), torch on one thread, seed 0.
Per setup: raw env steps/s (random actions, no learning), then training for ``--budget`` seconds of wall-clock
(evaluation time excluded) with the deterministic policy's success rate on ``--episodes`` validation starts
(single env, validation seeds, with the agent's action map) every ``--eval-every`` seconds; a run stops early at
``--target`` success. One run each.

``--part settings`` instead trains the shipped PPO agent (``agents/configs/ppo-precise.yaml``: its network, reward
and action map) on the native batch under several rollout and update settings (envs x steps per update, minibatch,
epochs, torch threads), to find what buys env steps/s without losing sample efficiency::

    OMP_NUM_THREADS=1 python3 benchmarks/vec_training.py --part settings --budget 300 --target 0.9

``--markdown PATH`` also writes the table between ``<!-- vec_training_kinds:begin -->`` / ``:end -->`` (or
``vec_training_settings``) of PATH (``benchmarks/markdown_block.py``), with the command and the machine.
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym  # noqa: E402
import markdown_block  # noqa: E402
import numpy as np  # noqa: E402

from vs_gym.core.task import allowed_cores  # noqa: E402

ENV = "vs_gym/PointsFace-v2"
SETUPS = (("native", 256), ("subproc", 2), ("dummy", 256))
#: rollout / update settings of ``--part settings``: (label, n_envs, n_steps, batch_size, n_epochs, torch threads)
SETTINGS = (("shipped: 64 envs x 64 steps, minibatch 512, 5 epochs", 64, 64, 512, 5, 1),
            ("256 x 16, minibatch 512, 5 epochs", 256, 16, 512, 5, 1),
            ("1024 x 8, minibatch 2048, 3 epochs", 1024, 8, 2048, 3, 1),
            ("2048 x 8, minibatch 4096, 2 epochs", 2048, 8, 4096, 2, 1),
            ("4096 x 4, minibatch 8192, 2 epochs", 4096, 4, 8192, 2, 1),
            ("4096 x 4, minibatch 8192, 2 epochs, 2 threads", 4096, 4, 8192, 2, 2))
PRECISE = Path(__file__).resolve().parents[1] / "agents" / "configs" / "ppo-precise.yaml"
#: the env-steps/s target of PPO on the native batch (collection and updates included), docs/benchmarks.md
PPO_TARGET = 50_000


def make_venv(kind: str, n: int, wrappers: list, seed: int = 0):  # noqa: ANN201 - an SB3 VecEnv
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    from agents.learn.train import make_env
    from agents.learn.vector import make_vec_env

    if kind == "native":
        return make_vec_env(ENV, n, seed=seed, reward_wrappers=wrappers)
    fns = [functools.partial(make_env, ENV, {"robot": "free"}, wrappers, seed + i) for i in range(n)]
    return SubprocVecEnv(fns) if kind == "subproc" else DummyVecEnv(fns)


def raw_rate(venv, seconds: float = 3.0) -> float:  # noqa: ANN001
    """Env steps/s of ``venv`` with random actions (no policy, no learning)."""
    venv.reset()
    rng = np.random.default_rng(0)
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        venv.step(rng.uniform(-1, 1, (venv.num_envs, 6)).astype(np.float32))
        steps += venv.num_envs
    return steps / (time.perf_counter() - t0)


def success_rate(model, episodes: int, wrappers: list) -> float:  # noqa: ANN001
    """The deterministic policy (with its action map) on the first ``episodes`` validation starts of the single env
    (:func:`agents.learn.curves.validate`)."""
    from agents.learn.curves import validate
    from agents.learn.wrappers import with_action_maps
    from agents.seeds import VALIDATION

    env = with_action_maps(gym.make(ENV, robot="free"), wrappers)
    seeds = range(VALIDATION.start, VALIDATION.start + episodes)
    return validate(env, lambda o: model.predict(o, deterministic=True)[0], seeds)["success_rate"]


def run(kind: str, n: int, a: argparse.Namespace) -> dict:
    import torch
    from stable_baselines3 import PPO

    from agents.learn.curves import train_to_target
    from agents.learn.train import build_model_kwargs, env_wrappers, load_hyperparams

    torch.set_num_threads(1)
    hp = load_hyperparams("ppo", ENV)
    hp.update(n_steps=max(8, 4096 // n), batch_size=512, n_epochs=5)
    wrappers = env_wrappers(hp.get("env_wrapper"))
    venv = make_venv(kind, n, wrappers)
    raw = raw_rate(venv)
    policy, kwargs = build_model_kwargs("ppo", hp, gym.make(ENV, robot="free"))
    model = PPO(policy, venv, seed=0, device="cpu", **kwargs)
    log = train_to_target(model, lambda: success_rate(model, a.episodes, wrappers), a.budget, a.eval_every,
                          a.target, f"{kind:8s}")
    venv.close()
    t, steps, rate = log[-1]
    reached = next((x for x in log if x[2] >= a.target), None)
    return {"kind": kind, "n": n, "raw": raw, "train_rate": steps / t, "steps": steps, "t": t, "success": rate,
            "reached": reached}


def run_setting(label: str, n: int, n_steps: int, batch: int, epochs: int, threads: int,
                a: argparse.Namespace) -> dict:
    """The shipped PPO agent (``ppo-precise.yaml``) on the native batch with one rollout / update setting."""
    import torch
    from stable_baselines3 import PPO

    from agents.learn.curves import train_to_target
    from agents.learn.train import build_model_kwargs, env_wrappers, load_hyperparams

    torch.set_num_threads(threads)
    hp = load_hyperparams("ppo", ENV, PRECISE)
    hp.update(n_envs=n, n_steps=n_steps, batch_size=batch, n_epochs=epochs)
    wrappers = env_wrappers(hp.get("env_wrapper"))
    venv = make_venv("native", n, wrappers)
    policy, kwargs = build_model_kwargs("ppo", hp, gym.make(ENV, robot="free"))
    model = PPO(policy, venv, seed=0, device="cpu", **kwargs)
    log = train_to_target(model, lambda: success_rate(model, a.episodes, wrappers), a.budget, a.eval_every,
                          a.target, label[:24])
    venv.close()
    t, steps, rate = log[-1]
    reached = next((x for x in log if x[2] >= a.target), None)
    return {"label": label, "train_rate": steps / t, "steps": steps, "t": t, "success": rate, "reached": reached}


def settings_table(rows: list[dict], a: argparse.Namespace) -> list[str]:
    """The ``--part settings`` table and what it says of the env-steps/s target and the time to ``--target``."""
    lines = [f"| PPO setting (native batch, PointsFace free, ppo-precise.yaml) | env steps/s (collection + updates) | "
             f"env steps trained (to the target or {a.budget:.0f} s) | success ({a.episodes} episodes) | "
             f"time to {a.target:.0%} |",
             "|---|---:|---:|---:|---|"]
    for r in rows:
        reach = f"{r['reached'][0]:.0f} s ({r['reached'][1]:,} steps)" if r["reached"] else "not reached"
        lines.append(f"| {r['label']} | {r['train_rate']:,.0f} | {r['steps']:,} | {r['success']:.0%} | {reach} |")
    fast = [r for r in rows if r["train_rate"] >= PPO_TARGET]
    reached = [r for r in rows if r["reached"]]
    first = min((r["reached"][0] for r in reached), default=None)
    # the clock is resolved to --eval-every: settings that reached it at the same evaluation tie
    firsts = ", ".join(repr(r["label"]) for r in reached
                       if round(r["reached"][0] / a.eval_every) == round(first / a.eval_every))
    lines.append("")
    lines.append(f"Target >= {PPO_TARGET:,} env steps/s (collection and updates): "
                 + (f"met by {', '.join(repr(r['label']) for r in fast)}" if fast else "not met by any setting")
                 + f". First to {a.target:.0%} (at the same evaluation, every {a.eval_every:g} s): "
                 + (f"{first:.0f} s, {firsts}" if reached else "none") + ".")
    for r in fast:
        lines.append(f"{r['label']!r}: {r['train_rate'] / rows[0]['train_rate']:.2f}x the shipped setting's env "
                     f"steps/s; time to {a.target:.0%}: "
                     + (f"{r['reached'][0]:.0f} s" if r["reached"] else f"not reached in {a.budget:.0f} s")
                     + (f" (shipped: {rows[0]['reached'][0]:.0f} s)" if rows[0]["reached"] else "") + ".")
    return lines


def kinds_table(rows: list[dict], a: argparse.Namespace) -> list[str]:
    """The ``--part kinds`` table."""
    lines = [f"| vector env | env steps/s (random actions) | PPO env steps/s | env steps trained (to the target or "
             f"{a.budget:.0f} s) | success ({a.episodes} episodes) | time to {a.target:.0%} |",
             "|---|---:|---:|---:|---:|---|"]
    for r in rows:
        reach = f"{r['reached'][0]:.0f} s ({r['reached'][1]:,} steps)" if r["reached"] else "not reached"
        lines.append(f"| {r['kind']} x {r['n']} | {r['raw']:,.0f} | {r['train_rate']:,.0f} | {r['steps']:,} | "
                     f"{r['success']:.0%} | {reach} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--part", choices=("kinds", "settings"), default="kinds",
                   help="kinds: native / subproc / dummy vector envs; settings: rollout and update settings")
    p.add_argument("--budget", type=float, default=120.0, help="training wall-clock per setup (s)")
    p.add_argument("--eval-every", type=float, default=30.0, help="seconds of training between evaluations")
    p.add_argument("--episodes", type=int, default=10, help="validation starts per evaluation")
    p.add_argument("--target", type=float, default=0.8, help="stop at this validation success rate")
    markdown_block.add_option(p, "vec_training_<part>")
    a = p.parse_args(argv)
    block = f"vec_training_{a.part}"
    if a.markdown is not None:
        markdown_block.check(a.markdown, block)  # fail before measuring, not after
    if a.part == "settings":
        lines = settings_table([run_setting(*cfg, a) for cfg in SETTINGS], a)
    else:
        lines = kinds_table([run(kind, n, a) for kind, n in SETUPS], a)
    print("\n" + "\n".join(lines))
    if a.markdown is not None:
        import torch

        markdown_block.publish(a.markdown, block, __file__, argv, "\n".join(lines), env=("OMP_NUM_THREADS",),
                               note=f"{allowed_cores()} core(s) allowed, torch {torch.__version__}; one run, seed 0")
    return 0


if __name__ == "__main__":
    sys.exit(main())
