"""Ship trained runs into ``agents/zoo`` and record what the tests compare them with::

    python3 benchmarks/ship_agents.py RUN_DIR [RUN_DIR ...] [--robot panda] [--checkpoint best|final]

Per (env, robot, algo, tier) among the runs: the run whose shipped checkpoint has the best validation success
(``eval/curve.csv``; ties: higher mean return) is shipped with ``agents.learn.zoo.ship_agent`` (safe format: JSON +
safetensors, its action map recorded; ``<algo>-<tier>.json`` for a run on the hard, occluded or robust tier): its
``best_model.zip`` by default (the evaluation with the best mean return on the validation starts, an imitation
run's iteration with the best validation success: ``agents.learn.curves.best_row``; never a suite),
or ``--checkpoint final``. ``tests/data/zoo_<env>_<robot>_<algo>[-<tier>].npz`` then records observations of a
few validation episodes in the run's own env kwargs (the tier's scenario, ``obstacle_obs``) and the zip's
deterministic actions on them, which ``tests/test_zoo.py`` compares with the shipped agent. Every run given is
also merged into ``benchmarks/results/learning_curves.csv`` (``--no-curves``: not). ``--robot`` ships a run for
another robot than it was trained on (a transferred agent; its metadata says so).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium as gym  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"


def record(model_zip: Path, env_id: str, robot: str, algo: str, out: Path, episodes: int = 3,
           steps: int = 20, env_kwargs: dict | None = None) -> Path:
    """Observations of ``episodes`` validation episodes (``steps`` each; env kwargs ``env_kwargs`` with ``robot``)
    and the zip's deterministic actions."""
    import vs_gym  # noqa: F401
    from agents import algo_class
    from agents.seeds import VALIDATION

    kw = {"device": "cpu"}
    if algo in ("sac", "td3"):
        kw["custom_objects"] = {"replay_buffer_class": None, "replay_buffer_kwargs": {}}
    model = algo_class(algo).load(str(model_zip), **kw)
    env = gym.make(env_id, **{**(env_kwargs or {}), "robot": robot})
    obs_l = []
    for k in range(episodes):
        obs, _ = env.reset(seed=VALIDATION.start + 500 + k)
        for _ in range(steps):
            obs_l.append(obs)
            a, _ = model.predict(obs, deterministic=True)
            obs, _, term, trunc, _ = env.step(np.clip(a, -1, 1) * 0.3)
            if term or trunc:
                break
    obs = {k: np.stack([o[k] for o in obs_l]) for k in obs_l[0]}
    actions, _ = model.predict(obs, deterministic=True)
    out.parent.mkdir(parents=True, exist_ok=True)
    np.savez(out, actions=actions, **{f"obs_{k}": v for k, v in obs.items()})
    return out


def main(argv: list[str] | None = None) -> int:
    from agents.learn import curves
    from agents.learn.zoo import env_short, ship_agent

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("runs", nargs="+")
    p.add_argument("--robot", default=None, help="ship for this robot (default: the run's)")
    p.add_argument("--checkpoint", choices=("best", "final"), default="best")
    p.add_argument("--no-curves", action="store_true", help="do not merge the runs into the curves CSV")
    a = p.parse_args(argv)
    groups: dict[tuple[str, str, str], list[tuple[float, float, Path]]] = {}
    all_rows = []
    for d in map(Path, a.runs):
        cfg = yaml.safe_load((d / "config.yaml").read_text())
        rows = curves.run_rows(d)
        all_rows += rows
        # the evaluation of the checkpoint shipped (best_model.zip: the run's own rule, curves.best_row)
        best = curves.best_row(d, rows) if a.checkpoint == "best" else max(rows, key=lambda r: r["timesteps"])
        key = (cfg["env_id"], cfg["env_kwargs"].get("robot", "free"), cfg["algo"], str(cfg.get("tier") or "easy"))
        groups.setdefault(key, []).append((best["success_rate"], best["mean_return"], d))
    if not a.no_curves:
        old = curves.read_csv(curves.DEFAULT_CSV) if curves.DEFAULT_CSV.is_file() else []
        curves.write_csv(curves.merge(old, all_rows), ROOT / curves.DEFAULT_CSV)
        print(f"updated {curves.DEFAULT_CSV}")
    for (env_id, trained_robot, algo, tier), cands in sorted(groups.items()):
        success, ret, run = max(cands, key=lambda c: (c[0], c[1]))
        robot = a.robot or trained_robot
        src = run / ("best_model.zip" if a.checkpoint == "best" else "model.zip")
        extra = {"shipped_from": f"{run.name}/{src.name}", "validation_success_shipped": success,
                 "runs_considered": sorted(c[2].name for c in cands)}
        out = ship_agent(run, checkpoint="best" if a.checkpoint == "best" else None, extra=extra, robot=robot)
        name = algo if tier == "easy" else f"{algo}-{tier}"
        rec = record(src, env_id, robot, algo, DATA / f"zoo_{env_short(env_id)}_{robot}_{name}.npz",
                     env_kwargs=yaml.safe_load((run / "config.yaml").read_text())["env_kwargs"])
        print(f"{env_id} {robot} {name}: shipped {run.name}/{src.name} (validation success {success:.0%}) "
              f"-> {out}; recorded {rec.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
