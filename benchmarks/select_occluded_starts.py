"""Select the starts of the ThreeSpheres occluded tier: half where the balls hide one another on the direct path.

Candidates are the env's own starts (``reset(seed=s)``, seeds from the suite range in order) of ``threespheres-
occluded`` (posts between camera and balls) and, for the ball-on-ball half, of the wide ``threespheres-hard``
distribution (balls line up only in views well off the goal's), each kept only if it is a valid start of the
occluded scene too (visible, unoccluded, no collision). The *direct path* from a start to the goal moves the camera
centre on the straight segment and turns it about one fixed axis (``rot_exp(w rot_log(R0^T R1))``, w in [0, 1]); a
start is a *ball-on-ball* start when some ball hides another along it (``Target.mutual_occlusion``, the visibility
test the env uses). The suite takes ``--mutual`` ball-on-ball starts (15 shipped) and fills the rest with the
others, each group in seed order, so both ways of losing the target (behind a post, behind another ball) are in
the tier. Purely geometric: no controller or planner is consulted.

Writes ``configs/suites/starts/threespheres-<robot>-occluded.json`` and prints the counts.

Usage: ``python3 benchmarks/select_occluded_starts.py [--episodes 50] [--mutual 15] [--robot free|panda]``
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import gymnasium as gym  # noqa: E402

import vs_gym  # noqa: E402, F401  (registers the ids)
from vs_gym.geometry import inv_pose, make_pose, rot_exp, rot_log  # noqa: E402

FIRST_SEED = 1000  # the suite seed range (agents/seeds.py)


def direct_path(cTo_start: np.ndarray, cTo_goal: np.ndarray, n: int = 101) -> np.ndarray:
    """``(n, 4, 4)`` poses ``cTo`` along the direct path (module docstring)."""
    A, B = inv_pose(cTo_start), inv_pose(cTo_goal)  # oTc
    w_axis = rot_log(A[:3, :3].T @ B[:3, :3])
    out = []
    for w in np.linspace(0.0, 1.0, n):
        oTc = make_pose(A[:3, :3] @ rot_exp(w * w_axis), (1.0 - w) * A[:3, 3] + w * B[:3, 3])
        out.append(inv_pose(oTc))
    return np.array(out)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--mutual", type=int, default=15)
    ap.add_argument("--robot", choices=("free", "panda"), default="free")
    ap.add_argument("--out", type=Path, default=ROOT / "configs" / "suites" / "starts")
    args = ap.parse_args(argv)
    env = gym.make("vs_gym/ThreeSpheres-v1", robot=args.robot, scenario="threespheres-occluded")
    wide = gym.make("vs_gym/ThreeSpheres-v1", robot=args.robot, scenario="threespheres-hard")
    u = env.unwrapped
    want = {True: args.mutual, False: args.episodes - args.mutual}
    starts, tried = [], 0
    for seed in range(FIRST_SEED, FIRST_SEED + 5000):
        if not any(want.values()):
            break
        for source, e in (("occluded", env), ("wide", wide)):
            _, info = e.reset(seed=seed)
            tried += 1
            T = info["target_pose_cam"]
            hidden = bool(np.any(u.scenario.target.mutual_occlusion(direct_path(T, u.model.goal_pose))))
            if want[hidden] <= 0 or (source == "wide" and not hidden):
                continue
            if source == "wide":
                try:
                    env.reset(seed=seed, options={"initial_pose": T})  # a valid start of the occluded scene too
                except ValueError:
                    continue
            want[hidden] -= 1
            starts.append({"initial_pose": T.tolist(), "seed": seed, "source": source,
                           "mutual_occlusion_on_direct_path": hidden})
    if any(want.values()):
        raise RuntimeError(f"{tried} candidates gave too few starts (still wanted {want})")
    starts.sort(key=lambda s: (s["seed"], s["source"]))
    data = {"env_id": "vs_gym/ThreeSpheres-v1", "scenario": "threespheres-occluded", "robot": args.robot,
            "selected_by": f"python3 benchmarks/select_occluded_starts.py --robot {args.robot} "
                           f"--episodes {args.episodes} --mutual {args.mutual}",
            "summary": {"mutual_occlusion_on_direct_path": args.mutual / args.episodes, "candidates_tried": tried},
            "starts": starts}
    args.out.mkdir(parents=True, exist_ok=True)
    dest = args.out / f"threespheres-{args.robot}-occluded.json"
    tmp = dest.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(data, indent=1))
    tmp.replace(dest)
    print(f"threespheres {args.robot}: {len(starts)} starts from {tried} candidates, {args.mutual} with balls hiding "
          f"one another on the direct path; wrote {dest}")


if __name__ == "__main__":
    main()
