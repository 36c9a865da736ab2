"""Select the starts of the free occluded tier v2, with a certificate each (docs/visibility-planner.md, 'Tier').

Scene (``vs_gym/scenarios/<env>-occluded.yaml``): one cube between camera and target, at ``f = 0.6``
(ThreeSpheres 0.75) of the goal depth from the target, beside the goal view's lines of sight, so that its
shadow (the camera centres from which it hides some target point) lies beside the goal and a detour around it
exists.

Candidates, seeded (``--seed``, one ``numpy.random.default_rng`` stream per env): camera centres in the goal
camera's frame, ``x`` in ``[-0.2, 1.6] X``, ``y`` in ``[-0.4, 0.4] X``, ``z`` within 12 % of the goal depth, with
``X`` the far edge of the shadow plus 4 cm; the orientation the goal's, rolled by up to 0.6 rad about the optical axis
and turned to look at the target (:func:`baselines.visibility_planner.look_at`), tilted by up to 0.03 rad. A
candidate is kept when

1. it is a valid start of the scene (``reset(options={"initial_pose": ...})``: visible, unoccluded, no collision);
2. the planner (:func:`baselines.visibility_planner.plan_path`, from the true start pose) certifies a path, and the
   certificate passes :func:`vs_gym.certificates.check_certificate` with the env's own core;
3. plain IBVS ends it with ``occlusion`` (group O) or ``success`` (group S); other endings are dropped. Its
   gains are :data:`SELECTION_IBVS`, the shipped ones when the tier was selected (a full-gain law, no settle
   schedule), pinned here so that later retuning of the shipped IBVS does not reshape the tier.

The tier takes the kept starts in candidate order, three of group O and two of group S in every five (O S O S O),
so every prefix of five has 60 % starts where IBVS loses the target behind the cube and 40 % it solves.

Writes ``agents/suites/starts/<env>-free-occluded.json`` (the obstacles, the rule, the rates, the starts with their
certificates) and prints the rule and the rates.

``--split train`` / ``--split validation``: the same rule, the candidate stream seeded from the training seed range
(default ``--seed 0``; validation: ``10000``; agents/seeds.py), written to
``agents/splits/starts/<env>-free-occluded-<split>.json``: the pool ``vs-gym train --tier occluded`` draws from
(docs/agents.md, "Training protocol").

Usage: ``python3 benchmarks/select_occluded_starts.py [--env pointsface circlepoint threespheres] [--episodes 50]
[--split suite|train|validation] [--seed S]``
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import gymnasium as gym  # noqa: E402

import baselines  # noqa: E402
import vs_gym  # noqa: E402, F401  (registers the ids)
from agents.seeds import RANGES, check_seed_range  # noqa: E402
from baselines.visibility_planner import look_at, plan_path  # noqa: E402
from vs_gym.certificates import check_certificate, obstacle_records  # noqa: E402
from vs_gym.geometry import inv_pose, rot_exp  # noqa: E402

#: the IBVS the selection runs (the shipped gains when the tier's files were written; explicit, so that retuning the
#: shipped IBVS, e.g. CirclePoint's gain 4 -> 16 with the settle schedule, leaves the selection as it was)
SELECTION_IBVS = {"pointsface": {"gain": 16.0, "settle_px": None, "settle_scale": 1.0},
                  "circlepoint": {"gain": 4.0, "settle_px": None, "settle_scale": 1.0},
                  "threespheres": {"gain": 24.0, "settle_px": None, "settle_scale": 1.0}}
ENVS = {"pointsface": "vs_gym/PointsFace-v2", "circlepoint": "vs_gym/CirclePoint-v2",
        "threespheres": "vs_gym/ThreeSpheres-v2"}
PATTERN = "OSOSO"
#: the cube's depth fraction ``f`` (from the target, per env) and the clearance of its shadow to the goal (m)
DEPTH_FRACTION, GOAL_CLEARANCE = {"pointsface": 0.6, "circlepoint": 0.6, "threespheres": 0.75}, 0.03
#: ``--split``: the seed range of the candidate stream's seed (agents/seeds.py) and the default seed
SPLIT_RANGES = {"suite": "suite", "train": "training", "validation": "validation"}
DEFAULT_SEEDS = {"suite": 2026, "train": RANGES["training"].start, "validation": RANGES["validation"].start}
SPLIT_DIR = ROOT / "agents" / "splits" / "starts"


def cube_placement(goal_depth: float, extent: float, half: float, f: float = 0.6) -> tuple[float, float, float]:
    """``(x, z, shadow_far)`` of the cube (goal camera frame, ``z`` from the camera): its shadow at the goal depth is
    a disc of radius ``R = (half sqrt 2 + extent (1 - f)) / f`` about ``x / f``; ``x`` puts it ``GOAL_CLEARANCE``
    beside the goal."""
    R = (half * math.sqrt(2) + extent * (1 - f)) / f
    c = R + GOAL_CLEARANCE
    return c * f, (1 - f) * goal_depth, c + R


def sample_start(rng: np.random.Generator, G: np.ndarray, far: float) -> np.ndarray:
    """One candidate start (module docstring)."""
    oG = inv_pose(G)
    D = float(G[2, 3])
    X = far + 0.04
    c_goal = np.array([rng.uniform(-0.2, 1.6) * X, rng.uniform(-0.4, 0.4) * X, rng.uniform(-0.12, 0.12) * D])
    center = oG[:3, :3] @ c_goal + oG[:3, 3]
    look = oG[:3, :3] @ np.array([0.0, 0.0, D]) + oG[:3, 3]
    R = oG[:3, :3] @ rot_exp([0.0, 0.0, rng.uniform(-0.6, 0.6)])
    T = look_at(center, R, look)
    tilt = rot_exp(rng.uniform(-0.03, 0.03, size=3))
    T[:3, :3] = tilt @ T[:3, :3]
    return T


def run(env: gym.Env, policy: object, T: np.ndarray, seed: int) -> str | None:
    """Termination reason of one episode from ``T`` (None: truncated)."""
    obs, info = env.reset(seed=seed, options={"initial_pose": T})
    policy.reset()
    while True:
        action, _ = policy.predict(obs)
        obs, _, term, trunc, info = env.step(action)
        if term or trunc:
            return info.get("termination_reason") if term else None


def select(name: str, episodes: int, seed: int, max_candidates: int = 3000, split: str = "suite") -> dict:
    env = gym.make(ENVS[name], robot="free", scenario=f"{name}-occluded", disable_env_checker=True)
    u = env.unwrapped
    G = np.asarray(u.model.goal_pose, dtype=float)
    cube = [ob for ob in u.scenario.obstacles if ob.shape == "box"][0]
    _, _, far = cube_placement(float(G[2, 3]), float(u.scenario.target.extent), float(cube.size[0]) / 2,
                                DEPTH_FRACTION[name])
    ibvs = baselines.make("ibvs", env, **SELECTION_IBVS[name])
    budget = int(u.model.max_episode_steps - u.model.success_hold_steps)
    rng = np.random.default_rng([seed, list(ENVS).index(name)])
    want = [PATTERN[i % len(PATTERN)] for i in range(episodes)]
    pools: dict[str, list[dict]] = {"O": [], "S": []}
    starts: list[dict] = []
    counts = {"candidates": 0, "invalid": 0, "uncertified": 0, "ibvs_other": 0}
    t0 = time.perf_counter()
    while len(starts) < episodes and counts["candidates"] < max_candidates:
        counts["candidates"] += 1
        T = sample_start(rng, G, far)
        try:
            env.reset(seed=seed, options={"initial_pose": T})
        except ValueError:
            counts["invalid"] += 1
            continue
        plan = plan_path(u.model, T, np.random.default_rng(0))
        if not plan.certified or not check_certificate(u.core, plan.waypoints, budget).ok:
            counts["uncertified"] += 1
            continue
        reason = run(env, ibvs, T, seed)
        group = {"occlusion": "O", "success": "S"}.get(reason)
        if group is None:
            counts["ibvs_other"] += 1
            continue
        pools[group].append({"initial_pose": T.tolist(), "certificate": [w.tolist() for w in plan.waypoints],
                             "candidate": counts["candidates"], "ibvs": reason})
        while len(starts) < episodes and pools[want[len(starts)]]:
            starts.append(pools[want[len(starts)]].pop(0))
    env.close()
    if len(starts) < episodes:
        raise RuntimeError(f"{name}: {counts} gave only {len(starts)} of {episodes} starts")
    share_o = sum(s["ibvs"] == "occlusion" for s in starts) / episodes
    return {"env_id": ENVS[name], "scenario": f"{name}-occluded", "robot": "free", "split": split,
            "selected_by": f"python3 benchmarks/select_occluded_starts.py --env {name} --episodes {episodes} "
                           f"--seed {seed}" + ("" if split == "suite" else f" --split {split}"),
            "rule": "valid start; planner-certified (certificate re-checked with the env's core); plain IBVS ends in "
                    "occlusion (O) or success (S); pattern " + PATTERN + " in candidate order",
            "summary": {**counts, "ibvs_occlusion": share_o, "ibvs_success": 1 - share_o,
                        "seconds": round(time.perf_counter() - t0, 1)},
            "obstacles": obstacle_records(u.scenario.obstacles), "starts": starts}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", nargs="+", choices=sorted(ENVS), default=list(ENVS))
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--split", choices=sorted(SPLIT_RANGES), default="suite",
                    help="suite (default): the suite's starts; train / validation: a training or validation pool "
                         "from that seed range, into agents/splits/starts/")
    ap.add_argument("--seed", type=int, default=None,
                    help="the candidate stream's seed (default 2026; --split train 0, validation 10000)")
    ap.add_argument("--out", type=Path, default=None,
                    help="output folder (default agents/suites/starts, or agents/splits/starts for --split)")
    args = ap.parse_args(argv)
    seed = DEFAULT_SEEDS[args.split] if args.seed is None else args.seed
    if args.split != "suite":
        try:
            check_seed_range(seed, 1, SPLIT_RANGES[args.split])
        except ValueError as e:
            ap.error(str(e))
    out = args.out or (ROOT / "agents" / "suites" / "starts" if args.split == "suite" else SPLIT_DIR)
    print("rule: valid start, planner-certified, IBVS ends in occlusion (O) or success (S), "
          f"pattern {PATTERN} (60 % O) in seeded candidate order")
    for name in args.env:
        data = select(name, args.episodes, seed, split=args.split)
        out.mkdir(parents=True, exist_ok=True)
        dest = out / (f"{name}-free-occluded.json" if args.split == "suite" else
                      f"{name}-free-occluded-{args.split}.json")
        tmp = dest.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(data, indent=1))
        tmp.replace(dest)
        print(f"{name}: {data['summary']}; wrote {dest}")


if __name__ == "__main__":
    main()
