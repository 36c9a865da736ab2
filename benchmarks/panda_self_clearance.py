"""How close the Panda comes to itself in real episodes (self-collision is not modelled by the env).

For every env id, IBVS, PBVS and uniformly random actions run on the Panda; every other step (and the last), PyBullet's
``getClosestPoints`` measures the distance between every pair of arm links two or more joints apart (fingers among
themselves excepted) and between the camera housing and the links below the hand. Prints the smallest distance per
pair (capped at 5 cm) and the number of steps with a self-contact.

    python3 benchmarks/panda_self_clearance.py [--episodes 5]
"""

from __future__ import annotations

import argparse
import itertools
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pybullet as p

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

import markdown_block  # noqa: E402

import baselines  # noqa: E402
import vs_gym  # noqa: E402

#: PyBullet link indices of the Panda with a collision shape (-1 = link0; 8 = hand; 9, 10 = fingers)
LINKS = (-1, 0, 1, 2, 3, 4, 5, 6, 8, 9, 10)
CAP = 0.05


def link_pairs() -> list[tuple[int, int]]:
    out = []
    for a, b in itertools.combinations(LINKS, 2):
        if LINKS.index(b) - LINKS.index(a) >= 2 and not (a >= 8 and b >= 8):
            out.append((a, b))
    return out


def self_distances(plant: object, pairs: list[tuple[int, int]]) -> dict[tuple, float]:
    plant.sync_bodies()
    kw = {"physicsClientId": plant.client}
    d: dict[tuple, float] = {}
    for a, b in pairs:
        pts = p.getClosestPoints(plant.robot, plant.robot, CAP, linkIndexA=a, linkIndexB=b, **kw)
        d[(a, b)] = min([pt[8] for pt in pts], default=CAP)
    for a in LINKS[:-3]:
        pts = p.getClosestPoints(plant.camera_body, plant.robot, CAP, linkIndexA=-1, linkIndexB=a, **kw)
        d[("camera", a)] = min([pt[8] for pt in pts], default=CAP)
    return d


def main(argv: list[str] | None = None) -> str:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--episodes", type=int, default=5, help="episodes per env and policy")
    markdown_block.add_option(ap, "panda_self_clearance")
    args = ap.parse_args(argv)
    if args.markdown is not None:
        markdown_block.check(args.markdown, "panda_self_clearance")  # fail before measuring, not after
    pairs = link_pairs()
    worst: dict[tuple, float] = {}
    steps = checked = contacts = 0
    for env_id in vs_gym.ENV_IDS:
        env = gym.make(env_id, robot="panda")
        for name in ("ibvs", "pbvs", "random"):
            policy = None if name == "random" else baselines.make(name, env)
            rng = np.random.default_rng(0)
            for ep in range(args.episodes):
                obs, _ = env.reset(seed=100 + ep)
                if policy is not None:
                    policy.reset()
                for t in range(10_000):
                    a = rng.uniform(-1, 1, 6).astype(np.float32) if policy is None else policy.predict(obs)[0]
                    obs, _, terminated, truncated, _ = env.step(a)
                    steps += 1
                    if t % 2 == 0 or terminated or truncated:
                        d = self_distances(env.unwrapped.plant, pairs)
                        checked += 1
                        contacts += min(d.values()) <= 0.0
                        for k, v in d.items():
                            worst[k] = min(worst.get(k, CAP), v)
                    if terminated or truncated:
                        break
        env.close()
    lines = [f"Panda self-clearance: {steps} steps ({checked} checked), {contacts} with a self-contact", "",
             f"| pair (PyBullet link indices) | smallest distance (mm; {1e3 * CAP:.1f}: the cap, never closer) |",
             "|---|---:|"]
    for k, v in sorted(worst.items(), key=lambda kv: kv[1])[:8]:
        lines.append(f"| {k[0]} - {k[1]} | {1e3 * v:.1f} |")
    table = "\n".join(lines)
    print(table)
    if args.markdown is not None:
        markdown_block.publish(args.markdown, "panda_self_clearance", __file__, argv, table)
    return table


if __name__ == "__main__":
    main()
