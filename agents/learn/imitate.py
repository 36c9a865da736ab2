"""Behaviour cloning of a reference controller onto a learned agent, with DART noise (docs/agents.md, "Imitation").

A reference policy of :mod:`baselines` (the teacher, e.g. ``visibility-planner`` on the occluded tier) drives the
episodes of a tier's training split (:mod:`agents.learn.splits`: its pool or its seeded starts, never a suite's);
at every step the teacher's action is the label, and the action executed is the teacher's plus Gaussian noise of
standard deviation ``noise`` in the student's action space (DART: Laskey, Lee, Fox, Dragan and Goldberg, CoRL
2017), so the data covers the states the student's own small errors lead to and the teacher's corrections from
them. Iteration ``k`` uses ``noise[k]`` and adds its episodes to the data of all earlier iterations; the student
(an SB3 PPO policy from ``agents/configs/<algo>.yaml``'s entry for the env, action map included) is fitted to all
of it (mean-squared error of its deterministic action) and scored alone on the tier's validation split.

With ``--dagger BETA`` and a teacher that can label any state (:attr:`baselines.base.BasePolicy.can_label`: the
memoryless NF and IBVS, and ``visibility-planner``, which follows its plan from the nearest path point and replans
off it), iteration ``k`` acts with the student at each step with probability ``1 - BETA**k`` and labels every state
it visits with the teacher (DAgger: Ross, Gordon and Bagnell, AISTATS 2011), so the data follows the student's own
mistakes; planned IBVS (a time-indexed image path) can only drive its own episodes.

The label is the teacher's action in the student's action space: through the agent's action map
(:class:`agents.learn.wrappers.ErrorScaledAction`, :meth:`~agents.learn.wrappers.ErrorScaledAction.inverse`), so the
shipped agent with its map executes the teacher's command.

    python -m agents.learn.imitate --teacher visibility-planner --env vs_gym/PointsFace-v2 --tier occluded \\
        --env-kwargs obstacle_obs=true --out runs/pf-occ-bc

The output folder has ``vs-gym train``'s layout (``config.yaml``, ``model.zip``, ``best_model.zip``,
``metadata.json``, ``eval/curve.csv``), so ``vs-gym zoo ship`` and ``benchmarks/ship_agents.py`` ship it as any
run. Every iteration's data and student are written atomically (``data/iter_K.npz``, ``iter_K/model.zip``);
the same command again skips finished iterations (a longer ``--noise`` list continues), and a different setting
is refused naming it.
"""

from __future__ import annotations

import argparse
import io
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

import baselines
import vs_gym  # noqa: F401
from agents import algo_class, set_torch_threads
from agents.atomic import atomic_write
from agents.configfile import env_wrappers
from agents.learn.curves import COLUMNS, validate, write_csv
from agents.learn.fitting import fit_minibatches
from agents.learn.splits import DEFAULT_TIER, train_split
from agents.learn.train import build_model_kwargs, load_hyperparams, make_env
from agents.learn.wrappers import action_maps
from agents.seeds import TRAINING, VALIDATION, check_seed_range

#: settings that define a run (a rerun must repeat them; the ``noise`` list may grow)
SETTINGS = ("algo", "env_id", "tier", "teacher", "teacher_kwargs", "env_kwargs", "config", "episodes", "epochs",
            "batch_size", "lr", "validation_episodes", "seed", "dagger")


# ---------------------------------------------------------------------------------------------- pieces
def _env_kwargs(cfg: dict[str, Any], split: Any) -> dict[str, Any]:
    return {"robot": "free", **split.env_kwargs, **cfg["env_kwargs"]}


def collect(env: gym.Env, action_map: gym.Wrapper, teacher: str, seeds: Sequence[int], noise: float,
            rng: np.random.Generator, student: Any = None, beta: float = 1.0,
            teacher_kwargs: dict[str, Any] | None = None, tier: str | None = None
            ) -> tuple[dict[str, np.ndarray], np.ndarray, float]:
    """Episodes on ``env`` (reset with each seed), each step's action the teacher's (probability ``beta``) or the
    ``student``'s (a DAgger iteration: the teacher must :attr:`~baselines.base.BasePolicy.can_label`; it
    labels every state with :meth:`~baselines.base.BasePolicy.label`), perturbed by ``noise`` (student action
    space): the observations, the labels (:meth:`ErrorScaledAction.inverse` of the teacher's action) and the
    success rate of the executed actions."""
    obs_l: list[dict[str, np.ndarray]] = []
    labels: list[np.ndarray] = []
    succ = []
    for s in seeds:
        obs, info = env.reset(seed=int(s))
        policy = baselines.make(teacher, env, tier=tier, **(teacher_kwargs or {}))
        policy.observe_info(info)
        done = False
        while not done:
            # DAgger: the teacher labels a state the student may have led to (BasePolicy.label)
            a = policy.label(obs) if student is not None else policy.predict(obs)[0]
            label = action_map.inverse(a, obs)
            obs_l.append(obs)
            labels.append(label)
            act = label
            if student is not None and rng.random() >= beta:
                act = np.asarray(student.predict(obs, deterministic=True)[0], dtype=np.float32)
            student_a = np.clip(act + noise * rng.standard_normal(label.shape), -1.0, 1.0)
            executed = np.clip(action_map.transform(student_a, obs), -1.0, 1.0)
            obs, _, term, trunc, info = env.step(executed)
            policy.observe_info(info)
            done = term or trunc
        succ.append(bool(info.get("is_success", False)))
    batch = {k: np.stack([o[k] for o in obs_l]) for k in obs_l[0]}
    return batch, np.asarray(labels, dtype=np.float32), float(np.mean(succ))


def fit(model: Any, data: dict[str, np.ndarray], labels: np.ndarray, epochs: int, batch_size: int, lr: float,
        seed: int) -> list[float]:
    """Fit the policy's deterministic action (its distribution's mean) to ``labels`` by mean-squared error (Adam):
    the mean loss of each epoch."""
    import torch

    policy = model.policy
    g = torch.Generator().manual_seed(seed)
    y = torch.as_tensor(labels)
    obs = {k: torch.as_tensor(np.asarray(v, dtype=np.float32)) for k, v in data.items()}

    def loss_of(idx: Any) -> Any:
        mean = policy.get_distribution({k: v[idx] for k, v in obs.items()}).distribution.mean
        return torch.nn.functional.mse_loss(mean, y[idx])

    return fit_minibatches(policy, policy.parameters(), len(labels), epochs, batch_size, lr, loss_of,
                           lambda n: torch.randperm(n, generator=g))


def _seeds(cfg: dict[str, Any], k: int) -> list[int]:
    """Iteration ``k``'s reset seeds: the next ``episodes`` of the training range after ``seed``, wrapping round
    inside it (a long DAgger run revisits starts; the student's states there differ)."""
    n, span = int(cfg["episodes"]), TRAINING.stop - TRAINING.start
    return [TRAINING.start + (int(cfg["seed"]) + k * n + i) % span for i in range(n)]


# ---------------------------------------------------------------------------------------------- the run
def run(cfg: dict[str, Any], noise: Sequence[float], out: Path, threads: int = 1,
        log: Any = print) -> Path:
    """Run (or continue) an imitation run in ``out`` (module docstring); returns ``out / "model.zip"``."""
    import torch

    set_torch_threads(threads)
    torch.manual_seed(int(cfg["seed"]))
    split = train_split(cfg["env_id"], cfg["tier"], "free")
    kw = _env_kwargs(cfg, split)
    hp = load_hyperparams(cfg["algo"], cfg["env_id"], cfg["config"])
    wrappers = env_wrappers(hp.get("env_wrapper"))
    maps = action_maps(wrappers)
    if len(maps) != 1 or not hasattr(maps[0][0], "inverse"):
        raise ValueError(f"{cfg['config']}: imitation needs one invertible action map in env_wrapper, got "
                         f"{[c.__name__ for c, _ in maps]}")
    env = make_env(cfg["env_id"], kw, [], task_wrappers=split.task_wrappers())
    action_map = maps[0][0](env, **maps[0][1])
    val_env = make_env(cfg["env_id"], kw, maps, task_wrappers=split.task_wrappers(validation=True))
    # the teacher's gains of the training tier (the robust tier's where it has its own), under teacher_kwargs
    teacher = baselines.make(cfg["teacher"], env, tier=split.tier, **(cfg.get("teacher_kwargs") or {}))
    if cfg.get("dagger") and not teacher.can_label:
        raise ValueError(f"teacher {cfg['teacher']!r} keeps state (a plan or a filter): it cannot label the "
                         "student's states (DAgger); use --dagger with a teacher that can, e.g. nf, ibvs or "
                         "visibility-planner")
    policy, kwargs = build_model_kwargs(cfg["algo"], hp, env)
    kwargs = {"policy_kwargs": kwargs.get("policy_kwargs") or {}}  # the network; the RL settings do not apply
    from stable_baselines3.common.vec_env import DummyVecEnv

    model = algo_class(cfg["algo"])(policy, DummyVecEnv([lambda: env]), seed=int(cfg["seed"]), device="cpu",
                                    **kwargs)
    out.mkdir(parents=True, exist_ok=True)
    run_cfg = {"algo": cfg["algo"], "env_id": cfg["env_id"], "tier": split.tier,
               "split": {**split.record(), "env_kwargs": dict(split.env_kwargs)}, "env_kwargs": kw,
               "seed": int(cfg["seed"]), "imitation": {**{k: cfg[k] for k in SETTINGS}, "noise": list(noise)},
               "hyperparams": hp}
    atomic_write(out / "config.yaml", yaml.safe_dump(run_cfg, sort_keys=False))
    rng = np.random.default_rng(int(cfg["seed"]))
    data: dict[str, list[np.ndarray]] = {}
    rows: list[dict[str, Any]] = []
    best = -1.0
    clock, steps = 0.0, 0
    val_seeds = range(VALIDATION.start + int(cfg["seed"]), VALIDATION.start + int(cfg["seed"])
                      + int(cfg["validation_episodes"]))
    for k, sigma in enumerate(noise):
        path = out / "data" / f"iter_{k}.npz"
        t0 = time.perf_counter()
        if path.is_file():
            d = np.load(path)
            batch = {key[4:]: d[key] for key in d.files if key.startswith("obs_")}
            labels, teacher_success = d["labels"], float(d["teacher_success"])
        else:
            dagger = float(cfg.get("dagger") or 0.0)
            batch, labels, teacher_success = collect(
                env, action_map, cfg["teacher"], _seeds(cfg, k), sigma, rng,
                student=model if dagger and k > 0 else None, beta=dagger ** k if dagger else 1.0,
                teacher_kwargs=cfg.get("teacher_kwargs"), tier=split.tier)
            buf = io.BytesIO()
            np.savez_compressed(buf, labels=labels, teacher_success=teacher_success,
                                **{f"obs_{key}": v for key, v in batch.items()})
            atomic_write(path, buf.getvalue())
        for key, v in batch.items():
            data.setdefault(key, []).append(v)
        data.setdefault("__labels__", []).append(labels)
        steps += len(labels)
        t1 = time.perf_counter()
        losses = fit(model, {key: np.concatenate(v) for key, v in data.items() if key != "__labels__"},
                     np.concatenate(data["__labels__"]), int(cfg["epochs"]), int(cfg["batch_size"]),
                     float(cfg["lr"]), int(cfg["seed"]) * 1000 + k)
        t2 = time.perf_counter()
        val = validate(val_env, lambda o: model.predict(o, deterministic=True)[0], val_seeds)
        clock += time.perf_counter() - t0
        # the curve's algo names the method (as distill's "dagger-pixels"): bc-ppo (DART), dagger-ppo
        method = f"{'dagger' if cfg.get('dagger') else 'bc'}-{cfg['algo']}"
        row = {"env_id": cfg["env_id"], "robot": "free", "tier": split.tier, "algo": method,
               "seed": int(cfg["seed"]), "timesteps": steps, "episodes": len(val_seeds),
               "wall_clock_s": round(clock, 1), "run": out.name, **val}
        rows.append({c: row[c] for c in COLUMNS})
        (out / f"iter_{k}").mkdir(exist_ok=True)
        model.save(out / f"iter_{k}" / "model.zip")
        if val["success_rate"] > best:
            best = val["success_rate"]
            model.save(out / "best_model.zip")
        model.save(out / "model.zip")
        write_csv(rows, out / "eval" / "curve.csv")
        meta = {"algo": cfg["algo"], "env_id": cfg["env_id"], "tier": split.tier, "timesteps": steps,
                "wall_clock_s": round(clock, 1), "seed": int(cfg["seed"]), "teacher": cfg["teacher"],
                # the gains the teacher ran with: its shipped ones for this tier under teacher_kwargs
                "teacher_gains": {**baselines.tuned_gains(cfg["teacher"], cfg["env_id"], "free", split.tier),
                                  **(cfg.get("teacher_kwargs") or {})},
                "iterations": k + 1, "teacher_success_under_noise": teacher_success, "fit_loss_last": losses[-1],
                "collect_s": round(t1 - t0, 1), "fit_s": round(t2 - t1, 1), "eval_success_rate_last":
                val["success_rate"], "eval_success_rate_best": best}
        atomic_write(out / "metadata.json", json.dumps(meta, indent=2))
        log(f"iteration {k}: noise {sigma}, {steps} samples (teacher {teacher_success:.0%} under noise), "
            f"loss {losses[-1]:.4f}, validation success {val['success_rate']:.0%}")
    env.close()
    val_env.close()
    return out / "model.zip"


# ---------------------------------------------------------------------------------------------- CLI
def _parse_kv(items: Sequence[str], flag: str = "--env-kwargs") -> dict[str, Any]:
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ValueError(f"{flag}: {item!r} is not K=V")
        out[key] = yaml.safe_load(value)
    return out


def main(argv: Sequence[str] | None = None, prog: str | None = None) -> int:
    p = argparse.ArgumentParser(prog=prog or "python -m agents.learn.imitate", description=__doc__.split("\n\n")[0])
    p.add_argument("--teacher", required=True, help=f"a reference policy, one of {sorted(baselines.POLICIES)}")
    p.add_argument("--env", required=True, help="env id, e.g. vs_gym/PointsFace-v2")
    p.add_argument("--teacher-kwargs", nargs="*", default=[], metavar="K=V",
                   help="options of the teacher, values read as YAML (e.g. oracle_pose=true gain=2: a privileged "
                        "teacher that sees the true pose, as on the robust tier)")
    p.add_argument("--tier", default=DEFAULT_TIER, help="training split: easy, hard, occluded, robust")
    p.add_argument("--algo", default="ppo", help="the student's algorithm (its network and action map)")
    p.add_argument("--config", default="agents/configs/ppo-precise.yaml", help="hyperparameter YAML")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V", help="env kwargs, e.g. obstacle_obs=true")
    p.add_argument("--noise", nargs="+", type=float, default=[0.0, 0.1, 0.2, 0.3],
                   help="DART noise of each iteration (student action space)")
    p.add_argument("--episodes", type=int, default=200, help="teacher episodes per iteration")
    p.add_argument("--dagger", type=float, default=0.0, metavar="BETA",
                   help="DAgger (Ross, Gordon and Bagnell, AISTATS 2011): iteration k acts with the student at "
                        "each step with probability 1 - BETA**k and labels every state with a teacher that can (nf, "
                        "ibvs, visibility-planner) (default 0: teacher-driven episodes only, DART)")
    p.add_argument("--epochs", type=int, default=30)
    p.add_argument("--batch-size", type=int, default=256)
    p.add_argument("--lr", type=float, default=0.001)
    p.add_argument("--validation-episodes", type=int, default=25)
    p.add_argument("--seed", type=int, default=0, help="first training seed (agents/seeds.py's training range)")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--out", required=True)
    a = p.parse_args(argv)
    try:
        if a.teacher not in baselines.POLICIES:
            raise ValueError(f"unknown teacher {a.teacher!r}; one of {sorted(baselines.POLICIES)}")
        for name in ("episodes", "epochs", "batch_size", "validation_episodes"):
            if getattr(a, name) < 1:
                raise ValueError(f"--{name.replace('_', '-')} must be >= 1, got {getattr(a, name)}")
        if not 0.0 <= a.dagger < 1.0:
            raise ValueError(f"--dagger must lie in [0, 1), got {a.dagger}")
        if not all(0.0 <= s <= 1.0 for s in a.noise):
            raise ValueError(f"--noise values must lie in [0, 1], got {a.noise}")
        check_seed_range(a.seed, 1, "training")
        if a.episodes > TRAINING.stop - TRAINING.start:
            raise ValueError(f"--episodes {a.episodes} exceeds the training seed range's "
                             f"{TRAINING.stop - TRAINING.start} seeds")
        cfg = {"algo": a.algo, "env_id": a.env, "tier": a.tier, "teacher": a.teacher,
               "teacher_kwargs": _parse_kv(a.teacher_kwargs, "--teacher-kwargs"),
               "env_kwargs": _parse_kv(a.env_kwargs), "config": a.config, "episodes": a.episodes,
               "epochs": a.epochs, "batch_size": a.batch_size, "lr": a.lr,
               "validation_episodes": a.validation_episodes, "seed": a.seed, "dagger": a.dagger}
        out = Path(a.out)
        if (out / "config.yaml").is_file():
            saved = yaml.safe_load((out / "config.yaml").read_text()) or {}
            old = saved.get("imitation") or {}
            # the config by its content (a moved file is the same config)
            unset = {"dagger": 0.0, "teacher_kwargs": {}}  # runs from before the setting existed
            diff = [k for k in SETTINGS if k != "config" and old.get(k, unset.get(k)) != cfg[k]]
            if saved.get("hyperparams") != load_hyperparams(a.algo, a.env, a.config):
                diff.append("config")
            prev = list(old.get("noise") or [])
            if diff or prev != list(a.noise[:len(prev)]):
                raise ValueError(f"{out} holds an imitation run with other settings "
                                 f"({', '.join(diff) or 'noise'}); use another --out")
        run(cfg, a.noise, out, a.threads)
    except (ValueError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"saved {out / 'model.zip'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
