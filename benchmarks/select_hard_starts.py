"""Select the starts of the planner-selected hard tiers (CirclePoint, ThreeSpheres; seed 001's claim).

Candidates are the env's own starts of the wide scenario ``<env>-hard`` (``reset(seed=s)``, seeds from the suite
range, in order). For each, seed 001's straight-line plan is made from the **true** start pose
(:func:`baselines.planning.plan_path`, reading II, the FOV bounds planned IBVS uses): ``g*(b = 0)`` says whether the
straight path with ``b = 0`` keeps every ellipse in the image, ``certified`` whether the optimised ``b`` does
(``g* > 0``). The suite takes the paper's set-up first (Fig. 3 for CirclePoint, Fig. 5 for ThreeSpheres), then
candidates in seed order, ``--b0-fails`` of them whose ``b = 0`` path leaves the image and the rest whose does not,
all certified and, for balls, with no ball hiding another along the planned path (seed 001's certificate covers
the image border only; starts where balls hide one another belong to the occluded tier). The selection lives
here, not in the env's reset (``vs_gym`` never imports ``baselines``).

Writes ``agents/suites/starts/<env>-<robot>-hard.json`` (poses and each start's plan figures) and prints the counts.

``--split train`` / ``--split validation``: the same rule on candidates from the training seed range ``[0, 1000)``
(or the validation range, from ``10000``; agents/seeds.py), without the paper's start (a suite start), written to
``agents/splits/starts/<env>-<robot>-hard-<split>.json``: the pool ``vs-gym train --tier hard`` draws from
(docs/agents.md, "Training protocol").

Usage: ``python3 benchmarks/select_hard_starts.py [--episodes 50] [--b0-fails 30] [--env circlepoint|threespheres]
[--robot free|panda] [--split suite|train|validation]``
(the Panda's starts are reachable by the arm without collision; the paper's start is left out
where the arm cannot reach it).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import gymnasium as gym  # noqa: E402

import vs_gym  # noqa: E402, F401  (registers the ids)
from agents.seeds import RANGES  # noqa: E402
from baselines.planning import fov_bounds, plan_path  # noqa: E402
from benchmarks.reproduce_001 import BALLS_POSE, T0_CIRCLE  # noqa: E402
from vs_gym.geometry import inv_pose  # noqa: E402

ENVS = {"circlepoint": "vs_gym/CirclePoint-v2", "threespheres": "vs_gym/ThreeSpheres-v2"}
FIRST_SEED = 1000  # the suite seed range (agents/seeds.py)
#: ``--split``: the seed range the candidates come from (agents/seeds.py)
SPLIT_RANGES = {"suite": "suite", "train": "training", "validation": "validation"}
SPLIT_DIR = ROOT / "agents" / "splits" / "starts"
PLAN_MARGIN_PX = 3.0  # planned IBVS's default plan_margin_px


def paper_start(env_short: str, goal: np.ndarray) -> np.ndarray:
    """The paper's initial pose ``cTo`` (Fig. 3: ``F°`` given in ``F*``; Fig. 5: ``F*`` given in ``F°``)."""
    if env_short == "circlepoint":
        return inv_pose(T0_CIRCLE) @ goal
    return BALLS_POSE @ goal


def plan_figures(env: gym.Env, cTo: np.ndarray) -> dict[str, float | bool]:
    m = env.unwrapped.model
    bounds = fov_bounds(m.camera, m.fov_margin_px + PLAN_MARGIN_PX)
    plan = plan_path(cTo, m.goal_pose, m.target, bounds, "II", "auto")
    b0_leaves = not (plan.g_star_b0 > 0 and plan.margin_b0 > 0)
    feats = env.unwrapped.features
    hidden = any(feats.mutual_occlusion(P) for P in plan.path.cTo_sigma(np.linspace(0.0, 1.0, 201)))
    return {"g_star_b0": float(plan.g_star_b0), "g_star": float(plan.g_star), "certified": bool(plan.certified),
            "b0_leaves_image": bool(b0_leaves), "b_norm": float(np.linalg.norm(plan.b)),
            "mutual_occlusion_on_path": bool(hidden)}


def select(env_short: str, episodes: int, b0_fails: int, robot: str = "free", max_candidates: int = 3000,
           split: str = "suite") -> dict:
    env = gym.make(ENVS[env_short], robot=robot, scenario=f"{env_short}-hard")
    goal = env.unwrapped.model.goal_pose
    starts = []
    rng = RANGES[SPLIT_RANGES[split]]
    first = FIRST_SEED if split == "suite" else rng.start
    max_candidates = min(max_candidates, rng.stop - first - 1)
    if split == "suite":  # the paper's set-up is a suite start: never in a training or validation pool
        T = paper_start(env_short, goal)
        try:
            env.reset(seed=FIRST_SEED, options={"initial_pose": T})
            starts.append({"initial_pose": T.tolist(), "seed": FIRST_SEED, "source": "paper", **plan_figures(env, T)})
        except ValueError as e:  # the arm cannot reach the paper's start
            print(f"{env_short} {robot}: the paper's start is left out ({e})")
    paper_b0 = sum(st["b0_leaves_image"] for st in starts)
    want = {True: b0_fails - paper_b0, False: episodes - len(starts) - b0_fails + paper_b0}
    t0 = time.perf_counter()
    tried = 0
    for seed in range(first + 1, first + 1 + max_candidates):
        if not any(want.values()):
            break
        _, info = env.reset(seed=seed)
        tried += 1
        T = info["target_pose_cam"]
        fig = plan_figures(env, T)
        if fig["certified"] and not fig["mutual_occlusion_on_path"] and want[fig["b0_leaves_image"]] > 0:
            want[fig["b0_leaves_image"]] -= 1
            starts.append({"initial_pose": T.tolist(), "seed": seed, "source": "candidate", **fig})
    if any(want.values()):
        raise RuntimeError(f"{env_short}: {tried} candidates gave too few starts (still wanted {want})")
    n = len(starts)
    summary = {"b0_leaves_image": sum(s["b0_leaves_image"] for s in starts) / n,
               "certified": sum(s["certified"] for s in starts) / n, "candidates_tried": tried,
               "seconds": round(time.perf_counter() - t0, 1)}
    print(f"{env_short} {robot}: {n} starts from {tried} candidates; "
          f"b=0 leaves the image in {summary['b0_leaves_image']:.0%}, "
          f"certified {summary['certified']:.0%} ({summary['seconds']} s)")
    return {"env_id": ENVS[env_short], "scenario": f"{env_short}-hard", "robot": robot, "split": split,
            "selected_by": f"python3 benchmarks/select_hard_starts.py --env {env_short} --robot {robot} "
                           f"--episodes {episodes} --b0-fails {b0_fails}"
                           + ("" if split == "suite" else f" --split {split}"), "summary": summary, "starts": starts}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--env", choices=sorted(ENVS), action="append")
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--b0-fails", type=int, default=30)
    ap.add_argument("--robot", choices=("free", "panda"), default="free")
    ap.add_argument("--split", choices=sorted(SPLIT_RANGES), default="suite",
                    help="suite (default): the suite's starts; train / validation: a training or validation pool "
                         "from that seed range, into agents/splits/starts/")
    ap.add_argument("--out", type=Path, default=None,
                    help="output folder (default agents/suites/starts, or agents/splits/starts for --split)")
    args = ap.parse_args(argv)
    out = args.out or (ROOT / "agents" / "suites" / "starts" if args.split == "suite" else SPLIT_DIR)
    for e in args.env or sorted(ENVS):
        data = select(e, args.episodes, args.b0_fails, args.robot, split=args.split)
        out.mkdir(parents=True, exist_ok=True)
        tail = "" if args.split == "suite" else f"-{args.split}"
        dest = out / f"{e}-{args.robot}-hard{tail}.json"
        tmp = dest.with_suffix(".json.tmp")
        tmp.write_text(json.dumps(data, indent=1))
        tmp.replace(dest)
        print(f"wrote {dest}")


if __name__ == "__main__":
    main()
