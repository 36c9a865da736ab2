"""SAC on PointsFace (free camera): where a training step's time goes, and the old against the new settings::

    OMP_NUM_THREADS=1 python3 benchmarks/training_speed.py --budget 600

Settings compared in one run (torch on one thread, seed 0, the validation starts of ``agents/seeds.py``), both
with the shipped learning design (ShapedReward, the agent's action map, SAC + HER 'future', ``lin_0.0005``):

* ``old``: the speed settings of the entry shipped before this round: one env (DummyVecEnv), one gradient step per
  env step, net [128, 128];
* ``new``: ``agents/configs/sac.yaml`` as shipped: the native batch of 8 free cameras, 2 gradient steps per batch
  step (one per 4 env steps), net [64, 64];
* ``fast``: ``new`` with the speed settings measured to help (:data:`FAST_SPEED`): a native batch of 16, one
  gradient step of 1024 samples per batch step (the same replay samples per env step as ``new``, in a quarter of the
  optimiser steps), torch's fused Adam.

``--settings`` picks which run (default: all three).

(The pre-round entry itself, without the action map, does not learn the v1 task at all: docs/agents.md; comparing
with it would measure the action map, not the speed.)

Per setting: (1) a profile of ``--profile-steps`` steps after ``learning_starts``: seconds per 1000 env steps in
collecting (env step + policy + buffer insert), replay sampling (HER relabelling included) and gradient updates;
(2) training for ``--budget`` seconds of wall clock (evaluation excluded), with the deterministic policy's v1
success rate on ``--episodes`` validation starts every ``--eval-every`` seconds, stopping at ``--target``. The two
settings run side by side, one process (one core) each, unless ``--serial``: run it on an otherwise idle machine.
``--markdown PATH`` also writes the tables between ``<!-- training_speed:begin -->`` and ``<!-- training_speed:end
-->`` of PATH (``benchmarks/markdown_block.py``), with the command, the machine and the target's verdict.
"""

from __future__ import annotations

import argparse
import copy
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym  # noqa: E402
import markdown_block  # noqa: E402

from vs_gym.core.task import allowed_cores  # noqa: E402

ENV = "vs_gym/PointsFace-v2"
#: the speed settings of the entry shipped before this round (one env, one gradient step per env step, [128, 128])
OLD_SPEED = {"n_envs": 1, "gradient_steps": 1, "net_arch": "[128, 128]"}
#: the ``fast`` setting: what changes against the shipped entry
FAST_SPEED = {"n_envs": 16, "batch_size": 1024, "gradient_steps": 1}
FUSED = "optimizer_kwargs=dict(fused=True), "


def settings() -> dict[str, tuple[dict, str]]:
    """``old``: the shipped learning design (reward, action map, HER, learning rate) with the pre-round speed
    settings; ``new``: ``agents/configs/sac.yaml`` as shipped; ``fast``: ``new`` with :data:`FAST_SPEED` and the
    fused optimiser."""
    from agents.learn.train import load_hyperparams

    new = load_hyperparams("sac", ENV)
    old = copy.deepcopy(new)
    old.update(n_envs=OLD_SPEED["n_envs"], gradient_steps=OLD_SPEED["gradient_steps"])
    old["policy_kwargs"] = old["policy_kwargs"].replace("[64, 64]", OLD_SPEED["net_arch"])
    assert OLD_SPEED["net_arch"] in old["policy_kwargs"], "the shipped net_arch changed: update OLD_SPEED"
    fast = copy.deepcopy(new)
    fast.update(FAST_SPEED)
    fast["policy_kwargs"] = fast["policy_kwargs"].replace("dict(", "dict(" + FUSED, 1)
    return {"old": (old, "subproc"), "new": (new, "native"), "fast": (fast, "native")}


def build(hp: dict, vec: str, seed: int = 0):  # noqa: ANN201 - an SB3 model
    import torch
    from stable_baselines3 import SAC

    from agents.learn.train import build_model_kwargs, env_wrappers, make_env, make_vec
    from agents.learn.vector import make_vec_env

    torch.set_num_threads(1)
    wrappers = env_wrappers(hp.get("env_wrapper"))
    n = int(hp.get("n_envs", 1))
    venv = make_vec_env(ENV, n, seed=seed, reward_wrappers=wrappers) if vec == "native" else \
        make_vec(ENV, {"robot": "free"}, n, seed, wrappers)
    policy, kwargs = build_model_kwargs("sac", hp, make_env(ENV, {"robot": "free"}))
    return SAC(policy, venv, seed=seed, device="cpu", **kwargs), wrappers


def profile(model, steps: int) -> dict[str, float]:  # noqa: ANN001
    """Seconds per 1000 env steps in collecting, replay sampling and gradient updates (``steps`` after the
    learning starts)."""
    model.learn(int(model.learning_starts) + model.n_envs, progress_bar=False)
    spent = {"sample": 0.0, "train": 0.0}
    rb, train = model.replay_buffer, model.train
    sample = rb.sample

    def timed_sample(*a, **k):  # noqa: ANN002, ANN003, ANN202
        t = time.perf_counter()
        out = sample(*a, **k)
        spent["sample"] += time.perf_counter() - t
        return out

    def timed_train(*a, **k):  # noqa: ANN002, ANN003, ANN202
        t = time.perf_counter()
        out = train(*a, **k)
        spent["train"] += time.perf_counter() - t
        return out

    rb.sample, model.train = timed_sample, timed_train
    t0, n0 = time.perf_counter(), model.num_timesteps
    model.learn(steps, reset_num_timesteps=False, progress_bar=False)
    total = time.perf_counter() - t0
    done = model.num_timesteps - n0
    rb.sample, model.train = sample, train
    k = 1000.0 / done
    grad = spent["train"] - spent["sample"]
    return {"steps_per_s": done / total, "collect": (total - spent["train"]) * k, "sample": spent["sample"] * k,
            "gradient": grad * k, "total": total * k}


def success_rate(model, wrappers: list, episodes: int) -> float:  # noqa: ANN001
    """The deterministic policy (with its action map) on the first ``episodes`` validation starts of the single env
    (:func:`agents.learn.curves.validate`)."""
    from agents.learn.curves import validate
    from agents.learn.wrappers import with_action_maps
    from agents.seeds import VALIDATION

    env = with_action_maps(gym.make(ENV, robot="free"), wrappers)
    seeds = range(VALIDATION.start, VALIDATION.start + episodes)
    return validate(env, lambda o: model.predict(o, deterministic=True)[0], seeds)["success_rate"]


def to_target(name: str, hp: dict, vec: str, a: argparse.Namespace) -> dict:
    from agents.learn.curves import train_to_target

    model, wrappers = build(hp, vec)
    log = train_to_target(model, lambda: success_rate(model, wrappers, a.episodes), a.budget, a.eval_every,
                          a.target, f"{name}:")
    reached = next((x for x in log if x[2] >= a.target), None)
    return {"log": log, "reached": reached}


def measure(name: str, a: argparse.Namespace) -> tuple[dict[str, float], dict | None]:
    """(profile, run to target or None) of one setting, in this process."""
    hp, vec = settings()[name]
    model, _ = build(hp, vec)
    prof = profile(model, a.profile_steps)
    model.get_env().close()
    print(f"{name}: {prof}", flush=True)
    return prof, (to_target(name, hp, vec, a) if a.budget > 0 else None)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--profile-steps", type=int, default=4000)
    p.add_argument("--budget", type=float, default=600.0, help="training wall clock per setting (s); 0: profile only")
    p.add_argument("--eval-every", type=float, default=60.0)
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--target", type=float, default=0.9, help="validation success rate to reach")
    p.add_argument("--serial", action="store_true", help="one setting after the other (default: one process per "
                   "setting, side by side, one core each; needs >= 2 idle cores)")
    p.add_argument("--settings", nargs="+", choices=("old", "new", "fast"), default=["old", "new", "fast"],
                   help="the settings to run (each in its own process, side by side unless --serial)")
    markdown_block.add_option(p, "training_speed")
    a = p.parse_args(argv)
    if a.markdown is not None:
        markdown_block.check(a.markdown, "training_speed")  # fail before measuring, not after
    names = list(dict.fromkeys(a.settings))
    if a.serial:
        results = [measure(n, a) for n in names]
    else:
        import multiprocessing as mp

        with mp.get_context("spawn").Pool(len(names)) as pool:
            results = pool.starmap(measure, [(n, a) for n in names])
    prof = {n: r[0] for n, r in zip(names, results)}
    runs = {n: r[1] for n, r in zip(names, results) if r[1] is not None}
    lines = tables(prof, runs, a)
    print("\n" + "\n".join(lines))
    if a.markdown is not None:
        how = "one after the other" if a.serial else "side by side, one process each"
        markdown_block.publish(a.markdown, "training_speed", __file__, argv, "\n".join(lines),
                               note=f"{allowed_cores()} core(s) allowed, torch on one thread per setting, {how}; "
                                    "one run, seed 0", env=("OMP_NUM_THREADS",))
    return 0


def tables(prof: dict[str, dict], runs: dict[str, dict], a: argparse.Namespace) -> list[str]:
    """The profile table, the runs to ``--target`` and the verdict on the target: a setting with >= 2x the shipped
    entry's env steps/s that reaches ``--target`` no later than it."""
    lines = ["| setting | env steps/s | s per 1000 steps: collect | replay sampling | gradient | total |",
             "|---|---:|---:|---:|---:|---:|"]
    for name, r in prof.items():
        lines.append(f"| {name} | {r['steps_per_s']:.0f} | {r['collect']:.2f} | {r['sample']:.2f} | "
                     f"{r['gradient']:.2f} | {r['total']:.2f} |")
    lines.append("")
    for x, y in (("new", "old"), ("fast", "new")):
        if x in prof and y in prof:
            lines.append(f"Env steps/s {x} / {y}: {prof[x]['steps_per_s'] / prof[y]['steps_per_s']:.2f}x.")
    if runs:
        head = (f"| setting | time to {a.target:.0%} validation success ({a.episodes} starts) | env steps to it | "
                f"last evaluation | validation every {a.eval_every:.0f} s |")
        lines += ["", head, "|---|---:|---:|---|---|"]
        for name, r in runs.items():
            t, s, rate = r["log"][-1]
            reach = f"{r['reached'][0]:.0f} s | {r['reached'][1]:,}" if r["reached"] else \
                f"not reached in {a.budget:.0f} s | -"
            curve = ", ".join(f"{x[2]:.0%}" for x in r["log"])
            lines.append(f"| {name} | {reach} | {rate:.0%} at {s:,} steps, {t:.0f} s | {curve} |")
    if "new" in prof and "fast" in prof and "new" in runs and "fast" in runs:
        ratio = prof["fast"]["steps_per_s"] / prof["new"]["steps_per_s"]
        new, fast = runs["new"]["reached"], runs["fast"]["reached"]
        in_time = fast is not None and (new is None or fast[0] <= new[0])
        verdict = "met" if ratio >= 2 and in_time else "not met"
        lines += ["", f"Target (a setting with >= 2x the shipped entry's env steps/s and a time to {a.target:.0%} no "
                  f"worse): {verdict} by `fast` ({ratio:.2f}x env steps/s; time to {a.target:.0%} "
                  f"{f'{fast[0]:.0f} s' if fast else 'not reached'} against "
                  f"{f'{new[0]:.0f} s' if new else 'not reached'})."]
    return lines


if __name__ == "__main__":
    sys.exit(main())
