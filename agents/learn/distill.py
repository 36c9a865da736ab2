"""A pixel agent distilled from a teacher that sees the features, with DAgger (docs/agents.md, "A pixel agent").

The student (:class:`agents.learn.policies.PixelKeypointPolicy`) sees the eye-in-hand image and the goal's features,
never the current features. The teacher sees the features: a shipped feature agent (``--teacher zoo:sac``,
:class:`AgentTeacher`, acting through :class:`agents.learn.wrappers.ErrorScaledAction`) or a reference controller
(``--teacher ibvs``, :class:`AnalyticTeacher`). Its command ``v`` at a state becomes the student's 7-D label
``[direction, gain code]`` of :class:`agents.learn.wrappers.LearnedGainAction`, so that the student's own action map
gives back ``v``. DAgger (Ross, Gordon and Bagnell, AISTATS 2011): iteration ``k`` runs episodes in which each
step is the teacher's with probability ``beta_k = beta ** k`` (iteration 0: the teacher's own states) and the
student's otherwise, labels every visited state with the teacher, adds them to the data of all earlier
iterations, fits the student to all of it (mean-squared error of its deterministic action, plus a training-only
read-out of its key points to the current features, ``--aux-weight``), and scores it on fixed validation starts
with the v1 success test (``eval/curve.csv``, the columns of :mod:`agents.learn.curves`).

    python -m agents.learn.distill run --teacher ibvs --image-size 84 84 --out runs/pixels-pf

Every iteration's data (``data/iter_K.npz``) and student (``iter_K/student.json`` + safetensors) are written
atomically; running the same command again skips finished iterations (a larger ``--iterations`` continues),
and a different setting is refused naming it. ``python -m agents.learn.distill ship OUT`` puts the student with the best
validation success into ``agents/zoo/<env>/<robot>/pixels.json`` (``zoo:pixels``).
"""

from __future__ import annotations

# Lazy (inside the functions that need them; python3 -X importtime on top of `import agents.cli`): torch (~1.7 s) and
# agents.learn.policies (torch + SB3, ~2.2 s). Every vs-gym command imports this module at start-up.
import argparse
import io
import json
import math
import time
from collections.abc import Sequence
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from gymnasium import spaces

import vs_gym  # noqa: F401
from agents import set_torch_threads
from agents.atomic import atomic_write
from agents.bench.episodes import make_policy
from agents.learn.curves import COLUMNS, validate, write_csv
from agents.learn.fitting import fit_minibatches
from agents.learn.safemodel import export, load_policy
from agents.learn.wrappers import ErrorScaledAction, LearnedGainAction
from agents.learn.zoo import ZOO_DIR, env_short, load_agent, observation_kwargs
from agents.policyspec import PolicySpec
from agents.seeds import VALIDATION, check_seed_range

#: settings that define a distillation run (a rerun must repeat them; ``iterations`` may grow)
SETTINGS = ("env_id", "robot", "teacher", "image_size", "episodes", "beta", "epochs", "batch_size", "lr",
            "keypoints", "channels", "kernel", "net_arch", "validation_episodes", "seed", "max_steps",
            "aux_weight")


# ---------------------------------------------------------------------------------------------- pieces
def make_env(cfg: dict[str, Any]) -> Any:
    """The student's env: the task of ``env_id`` on ``robot`` with pixel observations at ``image_size``."""


    return gym.make(cfg["env_id"], robot=cfg["robot"], obs_mode="pixels", image_size=tuple(cfg["image_size"]),
                    max_episode_steps=cfg["max_steps"])


def teacher_observation(obs: dict[str, Any], model: Any) -> dict[str, np.ndarray]:
    """The feature observation an agent ``model`` was trained on, from a pixel-mode observation (``observation``
    = ``s`` for camera-twist control, README "Observation")."""
    keys = model.observation_space.spaces
    out = {"achieved_goal": obs["achieved_goal"], "desired_goal": obs["desired_goal"]}
    if "observation" in keys:
        out["observation"] = obs["achieved_goal"]
    return {k: np.asarray(out[k]) for k in keys}


class AgentTeacher:
    """A shipped feature agent acting through :class:`agents.learn.wrappers.ErrorScaledAction` (``zoo:sac``): its
    command is ``a_T g(e)``, its label ``[a_T, code(g(e))]`` (the map's own ``floor``)."""

    def __init__(self, spec: str, env_id: str, robot: str) -> None:
        self.agent = load_agent(spec, env_id, robot=robot)
        if not isinstance(self.agent.action_map, ErrorScaledAction):
            raise ValueError(f"teacher {spec}: an agent teacher must act through ErrorScaledAction, it has "
                             f"{type(self.agent.action_map).__name__}")
        self.floor = float(self.agent.action_map.floor)
        self._gain = ErrorScaledAction.gain

    def reset(self) -> None:
        """Stateless."""

    def label(self, obs: dict[str, Any], gain_map: Any) -> tuple[np.ndarray, np.ndarray]:
        """(the 7-D label, the 6-D velocity command) at ``obs``."""
        amap, agent = self.agent.action_map, self.agent
        a, _ = agent.model.predict(agent._normalize(teacher_observation(obs, agent.model)), deterministic=True)
        a = np.clip(np.asarray(a, dtype=np.float32), -1.0, 1.0)
        e = amap.env.unwrapped.error_px(obs["achieved_goal"], obs["desired_goal"])
        g = float(self._gain(e, amap.ref_px, amap.floor))
        label = np.append(a, np.float32(gain_map.gain_code(g))).astype(np.float32)
        return label, (a * np.float32(g)).astype(np.float32)


class AnalyticTeacher:
    """A reference controller (``ibvs``, ... with the tuned gains of ``baselines/configs/``) on the env's features:
    its command ``v`` (clipped to the action box) is labelled ``[v / g, code(g)]`` with ``g = clip(max |v|, floor,
    1)``, so the label's direction part stays O(1) down to ``floor`` times the speed limits."""

    floor = 0.01

    def __init__(self, spec: str, env: Any, env_id: str) -> None:
        self.policy = make_policy(spec, env, env_id)

    def reset(self) -> None:
        if hasattr(self.policy, "reset"):
            self.policy.reset()

    def label(self, obs: dict[str, Any], gain_map: Any) -> tuple[np.ndarray, np.ndarray]:
        """(the 7-D label, the 6-D velocity command) at ``obs``."""
        v, _ = self.policy.predict(obs, deterministic=True)
        v = np.clip(np.asarray(v, dtype=np.float64).reshape(-1), -1.0, 1.0)
        g = float(np.clip(np.max(np.abs(v)), self.floor, 1.0))
        label = np.append(v / g, gain_map.gain_code(g)).astype(np.float32)
        return label, v.astype(np.float32)


def make_teacher(spec: str | PolicySpec, env: Any, cfg: dict[str, Any]) -> AgentTeacher | AnalyticTeacher:
    """``zoo:ALGO`` / ``PATH.json`` / ``PATH.zip``: an :class:`AgentTeacher`; a baseline name: an
    :class:`AnalyticTeacher` (:meth:`agents.policyspec.PolicySpec.parse`: a bad spec is a one-line ValueError)."""
    ps = PolicySpec.parse(spec)
    if ps.is_agent:
        return AgentTeacher(ps.text, cfg["env_id"], cfg["robot"])
    return AnalyticTeacher(ps.name, env, cfg["env_id"])


def build_student(env: Any, cfg: dict[str, Any]) -> Any:
    """A fresh :class:`agents.learn.policies.PixelKeypointPolicy` for ``env`` (pixels channel-first, as SB3 stores
    images; 7-D actions of :class:`agents.learn.wrappers.LearnedGainAction`)."""
    import torch

    from agents.learn.policies import PixelKeypointPolicy

    space = env.observation_space
    h, w, c = space["pixels"].shape
    obs_space = spaces.Dict({**space.spaces, "pixels": spaces.Box(0, 255, (c, h, w), dtype=np.uint8)})
    n = int(np.prod(env.action_space.shape)) + 1
    act_space = spaces.Box(-1.0, 1.0, (n,), dtype=np.float32)
    torch.manual_seed(int(cfg["seed"]))
    return PixelKeypointPolicy(obs_space, act_space, lambda _: float(cfg["lr"]),
                               net_arch={"pi": list(cfg["net_arch"]), "vf": [16]},
                               features_extractor_kwargs={"keypoints": int(cfg["keypoints"]),
                                                          "channels": int(cfg["channels"]),
                                                          "kernel": int(cfg["kernel"])})


def student_forward(policy: Any, pixels: Any, goal: Any) -> tuple[Any, Any]:
    """(the student's deterministic actions, its extractor's features) for a batch (``pixels`` uint8
    ``(B, C, H, W)`` tensors)."""
    feats = policy.features_extractor({"pixels": pixels.float() / 255.0, "desired_goal": goal})
    return policy.action_net(policy.mlp_extractor.forward_actor(feats)), feats


def student_action(policy: Any, obs: dict[str, Any]) -> np.ndarray:
    """The student's 7-D action at one observation (HWC pixels, as the env returns them)."""
    a, _ = policy.predict({k: np.asarray(v) for k, v in obs.items()}, deterministic=True)
    return np.clip(np.asarray(a, dtype=np.float32), -1.0, 1.0)


def fit(policy: Any, data: dict[str, np.ndarray], cfg: dict[str, Any], seed: int) -> list[float]:
    """Fit the student to all ``data`` (Adam, ``epochs`` passes); the mean loss per epoch. The loss is the
    mean-squared error of the student's action to the teacher's label, plus (``aux_weight`` > 0, training only)
    that of a linear read-out of its key points to the current features ``s``: privileged information that
    teaches the extractor where the markers are (the shipped student never sees ``s``)."""
    import torch

    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    aux_w = float(cfg.get("aux_weight", 0.0))
    params = list(policy.parameters())
    head = None
    if aux_w > 0:
        k = 2 * int(cfg["keypoints"])
        head = torch.nn.Linear(k, data["achieved"].shape[1])
        params += list(head.parameters())
        achieved = torch.from_numpy(data["achieved"])
    pix, goal, target = (torch.from_numpy(data[k]) for k in ("pixels", "goal", "target"))

    def loss_of(idx: Any) -> Any:
        mean, feats = student_forward(policy, pix[idx], goal[idx])
        loss = ((mean - target[idx]) ** 2).mean()
        if head is not None:
            kp = feats[:, :head.in_features]
            loss = loss + aux_w * ((head(kp) - 3.0 * achieved[idx]) ** 2).mean()
        return loss

    return fit_minibatches(policy, params, len(target), int(cfg["epochs"]), int(cfg["batch_size"]), float(cfg["lr"]),
                           loss_of, lambda n: torch.from_numpy(rng.permutation(n)))


def collect(env: Any, teacher: Any, policy: Any, gain_map: Any, beta: float, seeds: Sequence[int],
            rng: np.random.Generator) -> tuple[dict[str, np.ndarray], int]:
    """Episodes from ``reset(seed=s)`` for ``s`` in ``seeds``, each step the teacher's with probability ``beta``
    else the student's; every state with the teacher's label. (data, env steps)."""
    pix, goal, target, achieved = [], [], [], []
    for s in seeds:
        obs, _ = env.reset(seed=int(s))
        teacher.reset()
        done = False
        while not done:
            label, v_teacher = teacher.label(obs, gain_map)
            pix.append(np.transpose(obs["pixels"], (2, 0, 1)))
            goal.append(np.asarray(obs["desired_goal"], dtype=np.float32))
            achieved.append(np.asarray(obs["achieved_goal"], dtype=np.float32))
            target.append(label)
            v = v_teacher if rng.random() < beta else gain_map.transform(student_action(policy, obs))
            obs, _, term, trunc, _ = env.step(v)
            done = term or trunc
    data = {"pixels": np.stack(pix).astype(np.uint8), "goal": np.stack(goal), "target": np.stack(target),
            "achieved": np.stack(achieved)}
    return data, len(target)


# ---------------------------------------------------------------------------------------------- files
def _save_npz(path: Path, data: dict[str, np.ndarray]) -> None:

    buf = io.BytesIO()
    np.savez(buf, **data)
    atomic_write(path, buf.getvalue())


def export_student(policy: Any, dest: Path, cfg: dict[str, Any], extra: dict[str, Any] | None = None) -> Path:
    """``dest`` (``.json`` + ``.safetensors``, :mod:`agents.learn.safemodel`) with the agent's action map and the
    observation it needs (``observation_kwargs``); the JSON is written last, so its presence means complete."""

    return export(SimpleNamespace(policy=policy), "ppo", dest,
                  extra={"action_map": {"class": "LearnedGainAction", "kwargs": {"floor": float(cfg["floor"])}},
                         "observation_kwargs": {"obs_mode": "pixels", "image_size": list(cfg["image_size"])},
                         **(extra or {})})


def load_student(path: Path) -> Any:
    return load_policy(path)[0]


def _config(args: argparse.Namespace, floor: float) -> dict[str, Any]:
    return {"env_id": args.env, "robot": args.robot, "teacher": args.teacher, "image_size": list(args.image_size),
            "episodes": args.episodes, "beta": args.beta, "epochs": args.epochs, "batch_size": args.batch_size,
            "lr": args.lr, "keypoints": args.keypoints, "channels": args.channels,
            "kernel": args.kernel, "aux_weight": args.aux_weight, "net_arch": list(args.net_arch),
            "validation_episodes": args.validation_episodes, "seed": args.seed, "max_steps": args.max_steps,
            "iterations": args.iterations, "floor": floor}


def _check_config(out: Path, cfg: dict[str, Any]) -> None:
    path = out / "config.yaml"
    if path.is_file():
        old = yaml.safe_load(path.read_text()) or {}
        diff = [f"{k}: {old.get(k)!r} there, {cfg.get(k)!r} now" for k in SETTINGS if old.get(k) != cfg.get(k)]
        if diff:
            raise ValueError(f"{out} was distilled with other settings ({'; '.join(diff)}); use another --out")
    elif out.exists() and any(out.iterdir()):
        raise ValueError(f"{out} exists and is not a distillation run (no config.yaml); use another --out")


# ---------------------------------------------------------------------------------------------- the loop
def distill(cfg: dict[str, Any], out: Path, log: Any = print) -> list[dict[str, Any]]:
    """Run (or continue) the distillation of ``cfg`` into ``out``; the validation rows of every iteration."""


    iterations, episodes = int(cfg["iterations"]), int(cfg["episodes"])
    check_seed_range(int(cfg["seed"]), iterations * episodes, "training")
    val_seed = VALIDATION.start + int(cfg["seed"])
    check_seed_range(val_seed, int(cfg["validation_episodes"]), "validation")
    _check_config(out, cfg)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write(out / "config.yaml", yaml.safe_dump(cfg, sort_keys=False))
    env = make_env(cfg)
    try:
        teacher = make_teacher(cfg["teacher"], env, cfg)
        gain_map = LearnedGainAction(env, floor=teacher.floor)
        policy = build_student(env, cfg)
        rows: list[dict[str, Any]] = []
        data: dict[str, list[np.ndarray]] = {"pixels": [], "goal": [], "target": [], "achieved": []}
        steps, clock = 0, 0.0
        for k in range(iterations):
            done_json = out / f"iter_{k}" / "student.json"
            data_path = out / "data" / f"iter_{k}.npz"
            if done_json.is_file() and data_path.is_file():
                with np.load(data_path) as d:
                    for key in data:
                        data[key].append(d[key])
                meta = json.loads((out / f"iter_{k}" / "iteration.json").read_text())
                policy = load_student(done_json)
                steps, clock = meta["timesteps"], meta["wall_clock_s"]
                rows.append(meta["row"])
                log(f"iteration {k}: done before ({meta['row']['success_rate']:.0%} validation success)")
                continue
            t0 = time.perf_counter()
            rng = np.random.default_rng([int(cfg["seed"]), k])
            if data_path.is_file():
                with np.load(data_path) as d:
                    new = {key: d[key] for key in data}
                n_new = len(new["target"])
            else:
                seeds = range(int(cfg["seed"]) + k * episodes, int(cfg["seed"]) + (k + 1) * episodes)
                new, n_new = collect(env, teacher, policy, gain_map, float(cfg["beta"]) ** k, seeds, rng)
                _save_npz(data_path, new)
            for key in data:
                data[key].append(new[key])
            t1 = time.perf_counter()
            losses = fit(policy, {key: np.concatenate(v) for key, v in data.items()}, cfg,
                         seed=int(cfg["seed"]) * 1000 + k)
            t2 = time.perf_counter()
            val = validate(env, lambda o, p=policy: gain_map.transform(student_action(p, o)),
                           range(val_seed, val_seed + int(cfg["validation_episodes"])))
            steps += n_new
            clock += time.perf_counter() - t0
            row = {"env_id": cfg["env_id"], "robot": cfg["robot"], "tier": "easy", "algo": "dagger-pixels",
                   "seed": int(cfg["seed"]),
                   "timesteps": steps, "episodes": int(cfg["validation_episodes"]), "wall_clock_s": round(clock, 1),
                   "run": out.name, **val}
            rows.append({c: row[c] for c in COLUMNS})
            meta = {"iteration": k, "beta": float(cfg["beta"]) ** k, "new_samples": n_new,
                    "samples": int(sum(len(t) for t in data["target"])), "losses": losses,
                    "collect_s": round(t1 - t0, 1), "fit_s": round(t2 - t1, 1), "timesteps": steps,
                    "wall_clock_s": round(clock, 1), "row": rows[-1]}
            atomic_write(out / f"iter_{k}" / "iteration.json", json.dumps(meta, indent=1))
            export_student(policy, done_json, cfg, extra={"iteration": k})
            write_csv(rows, out / "eval" / "curve.csv")
            log(f"iteration {k}: beta {meta['beta']:.2f}, {n_new} new samples ({meta['samples']} in all), loss "
                f"{losses[0]:.4f} -> {losses[-1]:.4f}, validation success {val['success_rate']:.0%}, median final "
                f"error {val['median_final_error_px']:.2f} px ({meta['collect_s']} s collect, {meta['fit_s']} s fit)")
        write_csv(rows, out / "eval" / "curve.csv")
        return rows
    finally:
        env.close()


def best_iteration(out: Path) -> int:
    """The iteration whose student has the best validation success (then the lower final error; then later)."""
    rows = []
    for meta_path in sorted(Path(out).glob("iter_*/iteration.json")):
        meta = json.loads(meta_path.read_text())
        if (meta_path.parent / "student.json").is_file():
            r = meta["row"]
            err = r["median_final_error_px"]
            rows.append((r["success_rate"], -(err if math.isfinite(err) else math.inf), meta["iteration"]))
    if not rows:
        raise ValueError(f"{out} has no finished iteration")
    return max(rows)[2]


def ship(out: Path, zoo_dir: Path | None = None) -> Path:
    """Copy the best-validation student of ``out`` to ``<zoo>/<env>/<robot>/pixels.json`` (+ safetensors,
    ``pixels.config.yaml``, ``pixels.metadata.json``)."""


    out = Path(out)
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    k = best_iteration(out)
    src = out / f"iter_{k}" / "student.json"
    dest = (zoo_dir or ZOO_DIR) / env_short(cfg["env_id"]) / cfg["robot"]
    desc = json.loads(src.read_text())
    meta = json.loads((out / f"iter_{k}" / "iteration.json").read_text())
    # each file atomic, the agent's JSON last: where it is, the agent is complete
    atomic_write(dest / "pixels.metadata.json", json.dumps(
        {"method": "DAgger distillation (agents/learn/distill.py)", "teacher": cfg["teacher"], "iteration": k,
         "samples": meta["samples"], "timesteps": meta["timesteps"], "wall_clock_s": meta["wall_clock_s"],
         "validation": meta["row"], "trained_on_robot": cfg["robot"], "run": out.name}, indent=2))
    atomic_write(dest / "pixels.config.yaml", yaml.safe_dump(
        {"algo": "dagger-pixels", "env_id": cfg["env_id"], "env_kwargs": {"robot": cfg["robot"]},
         "distill": cfg}, sort_keys=False))
    atomic_write(dest / "pixels.safetensors", src.with_name(desc["weights"]).read_bytes())
    desc["weights"] = "pixels.safetensors"
    atomic_write(dest / "pixels.json", json.dumps(desc, indent=1))
    return dest / "pixels.json"


def record(agent_json: Path, dest: Path, env_id: str, robot: str = "free", n: int = 6) -> Path:
    """Observations of ``n`` validation starts and the shipped agent's raw actions on them (``tests/data``: the
    test that the shipped files still predict what they predicted when shipped)."""


    env = gym.make(env_id, robot=robot, **observation_kwargs(str(agent_json), env_id, robot))
    try:
        obs = [env.reset(seed=VALIDATION.start + 900 + i)[0] for i in range(n)]
    finally:
        env.close()
    batch = {k: np.stack([o[k] for o in obs]) for k in obs[0]}
    agent = load_agent(str(agent_json), env_id, robot=robot)
    actions, _ = agent.model.predict(batch, deterministic=True)
    dest.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(dest, actions=np.asarray(actions), **{f"obs_{k}": v for k, v in batch.items()})
    return dest


def main(argv: Sequence[str] | None = None, prog: str | None = None) -> int:
    parser = argparse.ArgumentParser(prog=prog or "python -m agents.learn.distill",
                                     description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command")
    p = sub.add_parser("run", help="distil (or continue distilling) a pixel agent")
    p.add_argument("--env", default="vs_gym/PointsFace-v2")
    p.add_argument("--robot", default="free")
    p.add_argument("--teacher", default="zoo:sac",
                   help="zoo:ALGO (a feature agent acting through ErrorScaledAction) or a baseline name (ibvs, ...)")
    p.add_argument("--image-size", type=int, nargs=2, default=[84, 84], metavar=("W", "H"))
    p.add_argument("--iterations", type=int, default=6)
    p.add_argument("--episodes", type=int, default=100, help="episodes collected per iteration")
    p.add_argument("--beta", type=float, default=0.5, help="teacher probability beta ** iteration")
    p.add_argument("--epochs", type=int, default=4, help="passes over all data per iteration")
    p.add_argument("--batch-size", type=int, default=64)
    p.add_argument("--lr", type=float, default=1e-3)
    p.add_argument("--keypoints", type=int, default=4, help="key points of the extractor (PointsFace: 4 markers)")
    p.add_argument("--channels", type=int, default=8)
    p.add_argument("--kernel", type=int, default=1, choices=(1, 3, 5), help="first convolution's size")
    p.add_argument("--net-arch", type=int, nargs="+", default=[256, 256])
    p.add_argument("--aux-weight", type=float, default=1.0,
                   help="weight of the training-only key-point read-out loss (0: actions only)")
    p.add_argument("--validation-episodes", type=int, default=20)
    p.add_argument("--max-steps", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--out", required=True)
    p = sub.add_parser("ship", help="copy the best-validation student into agents/zoo/<env>/<robot>/pixels.json")
    p.add_argument("out")
    p.add_argument("--record", default=None, metavar="NPZ",
                   help="also record observations and the shipped agent's actions (tests/data/...)")
    a = parser.parse_args(argv)
    if a.command == "ship":
        path = ship(Path(a.out))
        print(path)
        if a.record:
            cfg = yaml.safe_load((Path(a.out) / "config.yaml").read_text())
            print(record(path, Path(a.record), cfg["env_id"], cfg["robot"]))
        return 0
    if a.command != "run":
        parser.error("choose a command: run or ship")
    for name in ("iterations", "episodes", "epochs", "batch_size", "keypoints", "channels", "validation_episodes",
                 "max_steps"):
        if getattr(a, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be >= 1, got {getattr(a, name)}")
    if not a.aux_weight >= 0.0:
        parser.error(f"--aux-weight must be >= 0, got {a.aux_weight}")
    if not 0.0 <= a.beta <= 1.0:
        parser.error(f"--beta must lie in [0, 1], got {a.beta}")
    if min(a.image_size) < 16:
        parser.error(f"--image-size sides must be >= 16, got {a.image_size}")

    set_torch_threads(a.threads)
    probe = make_env({"env_id": a.env, "robot": a.robot, "image_size": a.image_size, "max_steps": a.max_steps})
    try:
        floor = make_teacher(a.teacher, probe, {"env_id": a.env, "robot": a.robot}).floor
    finally:
        probe.close()
    distill(_config(a, float(floor)), Path(a.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
