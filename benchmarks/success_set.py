"""What the success test lets through: constant twists through the goal, and the largest pose error inside it.

For every id (free camera), at the goal pose: the Jacobian ``J = d(info["features_px"]) / d(action)`` of one step
(central differences), its right singular vectors for the two smallest singular values (the goal's weakest image
directions), then

* **pass-through**: a constant action ``a = +-speed * v / max|v|`` (twist ``a * speed_limits``) started 12 steps
  before the goal, so that it crosses the goal at step 12; does the episode report ``info["is_success"]``?
* **success set**: the largest camera pose error (mm, deg) at which the feature error is still under the success
  threshold, by bisection along each weak direction (the pose moved by ``exp(-k xi dt)``).

    python3 benchmarks/success_set.py [--ids ID ...] [--speeds 0.06 0.1 0.25 0.5 1.0]

Prints one table per part with the command line. The test of the success rule (tests/test_success.py) uses the
same construction.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import vs_gym  # noqa: E402  (registers the ids)
from vs_gym.success_set import SPEEDS, largest_inside, passes, weak_directions  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ids", nargs="*", default=list(vs_gym.ENV_IDS))
    p.add_argument("--speeds", nargs="*", type=float, default=list(SPEEDS))
    a = p.parse_args(argv)
    print("# command: python3 benchmarks/success_set.py " + shlex.join(argv if argv is not None else sys.argv[1:]))
    rows_pass, rows_set = [], []
    for env_id in a.ids:
        env = gym.make(env_id, robot="free").unwrapped
        m = env.model
        goal, limits, dt, thr = m.goal_pose, m.speed_limits, m.dt, m.success_threshold_px
        for rank, (sv, v) in enumerate(weak_directions(env, goal)):
            direction = v / np.max(np.abs(v))
            for sgn in (1.0, -1.0):
                hits = [passes(env, goal, sgn * speed * direction, limits, dt) for speed in a.speeds]
                rows_pass.append((env_id, rank, sv, sgn, hits))
            mm, deg = 0.0, 0.0
            for sgn in (1.0, -1.0):
                e_m, e_rad = largest_inside(env, goal, sgn * direction * limits, dt, thr)
                mm, deg = max(mm, 1e3 * e_m), max(deg, float(np.degrees(e_rad)))
            rows_set.append((env_id, rank, sv, mm, deg))
        env.close()
    speeds = " | ".join(f"{s:g}" for s in a.speeds)
    print(f"\n| id | weak direction | singular value (px per unit action) | sign | passes at speed {speeds} |")
    print("|---|---:|---:|---:|" + "---|" * len(a.speeds))
    for env_id, rank, sv, sgn, hits in rows_pass:
        cells = " | ".join({True: "**success**", False: "no", None: "start refused"}[h] for h in hits)
        print(f"| {env_id} | {rank + 1} | {sv:.3g} | {'+' if sgn > 0 else '-'} | {cells} |")
    print("\n| id | weak direction | singular value | largest pose error inside the success threshold |")
    print("|---|---:|---:|---|")
    for env_id, rank, sv, mm, deg in rows_set:
        print(f"| {env_id} | {rank + 1} | {sv:.3g} | {mm:.1f} mm / {deg:.2f} deg |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
