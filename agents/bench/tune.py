"""``vs-gym tune``: grid search of an analytic policy's gains on the tuning seeds; the winner becomes its default.

``vs-gym tune --policy ibvs --env vs_gym/PointsFace-v2 --robot free --grid lambda=0.5,1,2,4,8 --episodes 20``
evaluates every grid point on the same ``episodes`` starts drawn from the tuning seed range (:data:`agents.seeds.
TUNING`, disjoint from every suite and from training-time validation), ranks them by success rate first, then by
median time to success (shorter is better; ties keep the grid's order), and writes the winner to
``baselines/configs/<policy>.yaml`` (:func:`baselines.gains_path`), creating or updating only the entry of that env
id and robot::

    vs_gym/PointsFace-v2:
      free:
        kwargs: {gain: 2.0}
        tuned: {grid: {gain: [0.5, 1, 2, 4, 8]}, episodes: 20, seeds: [100000, 100019], success_pct: ...,
                median_time_to_success_s: ..., date: ...}

``baselines.make(name, env)`` then uses ``kwargs`` for that env id and robot; explicit keyword arguments override.
``lambda`` is the policy's main gain under its own name (:data:`GAIN_ALIASES`); other grid keys are keyword
arguments of the policy as they are.

``--tier robust`` tunes under the robust tier's gaps (the env wrappers of the shipped ``<env>-<robot>-robust`` suite:
calibration error, latency, noise, dropout) on the same tuning seeds, and writes the winner under the entry's
``tiers: {robust: {kwargs, tuned}}``, which only suites of that tier use (:func:`baselines.tuned_gains`); the grid
may name the settle gain schedule every policy has (``settle_px``, ``settle_scale``; docs/conventions.md).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import itertools
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

import baselines
import vs_gym
from agents.atomic import atomic_write
from agents.bench.episodes import evaluate_policy
from agents.bench.suites import Suite, load_suite, suite_matrix
from agents.seeds import TUNING, check_seed_range

#: ``lambda`` in a grid -> the policy's keyword argument
GAIN_ALIASES: dict[str, str] = {
    "ibvs": "gain", "pbvs": "gain", "nf": "gain", "image-potential": "gain", "barrier-potential": "gain",
    "planned-ibvs": "lambda1", "visibility-planner": "gain",
}

#: tiers with gains of their own: those that change the sensor and plant, not the starts (``easy``: the plain entry)
TUNED_TIERS = ("easy", "robust")


def parse_grid(items: list[str], policy: str) -> dict[str, list[Any]]:
    """``["lambda=0.5,1,2"]`` -> ``{"gain": [0.5, 1, 2]}`` (values parsed as YAML; a mapping value such as
    ``ibvs={gain: 4, rcond: 0.01},{gain: 8}`` keeps its commas: the values are read as one YAML flow sequence)."""
    grid: dict[str, list[Any]] = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"--grid expects KEY=V1,V2,..., got {item!r}")
        k, v = item.split("=", 1)
        k = k.strip()
        key = GAIN_ALIASES.get(policy, k) if k == "lambda" else k
        if not key or key in grid:
            raise ValueError(f"--grid names {k!r} twice or not at all")
        try:
            vals = yaml.safe_load(f"[{v}]")
        except yaml.YAMLError as e:
            raise ValueError(f"--grid {k}: {v!r} is not a comma-separated list of YAML values "
                             f"({' '.join(str(e).split())})") from None
        if not vals:
            raise ValueError(f"--grid {k}: no values")
        grid[key] = vals
    if not grid:
        raise ValueError("--grid is empty")
    return grid


def grid_points(grid: dict[str, list[Any]]) -> list[dict[str, Any]]:
    keys = list(grid)
    return [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]


def _rounded(t: float | None) -> float | None:
    """A time in seconds without float noise (steps x dt)."""
    return None if t is None else round(float(t), 4)


def objective(summary: dict[str, Any]) -> tuple[float, float]:
    """Sort key, smaller is better: (-success %, median time to success; none -> inf)."""
    t = summary.get("median_time_to_success_s")
    return (-float(summary["success_pct"]), math.inf if t is None else float(t))


def tier_wrappers(env_id: str, robot: str, tier: str) -> tuple[tuple[str, tuple[tuple[str, Any], ...]], ...]:
    """The env wrappers of the shipped suite of ``env_id``, ``robot`` and ``tier`` (``()`` for ``easy``);
    ValueError when the tier is not tunable or no such suite is shipped."""
    if tier not in TUNED_TIERS:
        raise ValueError(f"--tier {tier!r}: gains are tuned per tier for {list(TUNED_TIERS)} only (the others change "
                         "the starts, not the sensor, and use the plain gains)")
    if tier == "easy":
        return ()
    for name, entry in sorted(suite_matrix().items()):
        if entry.get("env_id") == env_id and entry.get("tier") == tier \
                and (entry.get("env_kwargs") or {}).get("robot") == robot:
            return load_suite(name).env_wrapper
    raise ValueError(f"no shipped {tier} suite for {env_id} with robot={robot}: nothing to tune against")


def tune(policy: str, env_id: str, robot: str, grid: dict[str, list[Any]], episodes: int = 20,
         seed: int = TUNING.start, env_kwargs: dict[str, Any] | None = None,
         log: Callable[[str], None] = print, tier: str = "easy") -> dict[str, Any]:
    """Evaluate every grid point on the tuning starts (under the wrappers of ``tier``, :func:`tier_wrappers`);
    ``{"best": kwargs, "best_summary", "points": [...]}``."""

    if policy not in baselines.POLICIES:
        raise ValueError(f"unknown policy {policy!r}; tune handles the analytic ones: {sorted(baselines.POLICIES)}")
    if env_id not in vs_gym.ENV_IDS:
        raise ValueError(f"unknown env id {env_id!r}; one of {list(vs_gym.ENV_IDS)}")
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"--episodes must be a positive integer, got {episodes!r}")
    check_seed_range(seed, episodes, "tuning")
    wrappers = tier_wrappers(env_id, robot, tier)
    suite = Suite(name=f"tune-{policy}", env_id=env_id, env_kwargs={"robot": robot, **(env_kwargs or {})},
                  seed=seed, episodes=episodes, tier=tier, env_wrapper=wrappers)
    points = []
    for kw in grid_points(grid):
        r = evaluate_policy(suite, policy, policy_kwargs=kw)
        s = r["summary"]
        log(f"tune {policy} {kw}: success {s['success_pct']:.1f}%, median time to success "
            f"{'-' if s['median_time_to_success_s'] is None else format(s['median_time_to_success_s'], '.2f')} s")
        points.append({"kwargs": kw, "summary": s})
    best = min(points, key=lambda p: objective(p["summary"]))  # min is stable: ties keep the grid's order
    return {"policy": policy, "env_id": env_id, "robot": robot, "tier": tier, "grid": grid, "episodes": episodes,
            "seeds": [seed, seed + episodes - 1], "best": best["kwargs"], "best_summary": best["summary"],
            "points": points}


def write_gains(result: dict[str, Any], path: Path) -> Path:
    """Create or update only the ``env_id`` / ``robot`` entry of the gains file ``path`` (atomic); for a tier
    other than easy only its ``tiers`` item, keeping the plain gains (which must exist: a tier's gains update
    them)."""
    path = Path(path)
    data: dict[str, Any] = {}
    if path.is_file():
        data = yaml.safe_load(path.read_text()) or {}
        if not isinstance(data, dict):
            raise ValueError(f"gains file {path} is not a mapping env_id -> robot -> entry")
    s = result["best_summary"]
    best = dict(result["best"])
    if best.get("settle_scale") == 1:  # the schedule off: no settle keys in the file
        best.pop("settle_scale")
        best.pop("settle_px", None)
    entry = {
        "kwargs": best,
        "tuned": {"grid": result["grid"], "episodes": result["episodes"], "seeds": result["seeds"],
                  "success_pct": float(s["success_pct"]),
                  "median_time_to_success_s": _rounded(s["median_time_to_success_s"]),
                  "date": _dt.date.today().isoformat()},
    }
    per_env = data.get(result["env_id"]) or {}
    tier = result.get("tier", "easy")
    old = per_env.get(result["robot"])
    if tier == "easy":
        if isinstance(old, dict) and old.get("tiers"):
            entry["tiers"] = old["tiers"]
        per_env[result["robot"]] = entry
    else:
        if not isinstance(old, dict) or not isinstance(old.get("kwargs"), dict):
            raise ValueError(f"gains file {path}: {result['env_id']} / {result['robot']} has no plain gains yet; "
                             f"tune the easy tier first (the {tier} gains update them)")
        old.setdefault("tiers", {})[tier] = entry
        per_env[result["robot"]] = old
    data[result["env_id"]] = per_env
    header = ("# Tuned default gains of the analytic policy, per env id and robot: written by `vs-gym tune`\n"
              "# (agents/bench/tune.py); baselines.make uses `kwargs` by default (explicit kwargs override).\n")
    if path.is_file():  # a file's own leading comment is kept
        own = "".join(itertools.takewhile(lambda ln: ln.startswith("#"), path.read_text().splitlines(True)))
        header = own or header
    atomic_write(path, header + yaml.safe_dump(data, sort_keys=True))
    return path


def add_parser(subparsers: Any, guard: Callable[..., int]) -> None:
    p = subparsers.add_parser(
        "tune", help="grid-search an analytic policy's gains on the tuning seeds",
        description="Evaluate each grid point on tuning seeds disjoint from every suite (success rate first, then "
                    "median time to success) and print the winner; --config-out PATH writes it to a gains file, "
                    "--write-shipped to the package's baselines/configs/<policy>.yaml (which every later result "
                    "uses).")
    p.add_argument("--policy", required=True, help="an analytic policy (baselines.POLICIES)")
    p.add_argument("--env", required=True, help="env id, e.g. vs_gym/PointsFace-v2")
    p.add_argument("--robot", default=None, choices=("free", "panda"), help="camera mount (default free)")
    p.add_argument("--grid", nargs="+", required=True, metavar="KEY=V1,V2",
                   help="lambda=0.5,1,2 (lambda: the policy's gain) or any policy keyword; several keys: product")
    p.add_argument("--tier", default="easy", choices=TUNED_TIERS,
                   help="easy (default: the plain gains) or robust (under the robust suite's wrappers; written as "
                        "the entry's tiers.robust, used by robust suites only)")
    p.add_argument("--episodes", type=int, default=20, help="tuning starts per grid point (default 20)")
    p.add_argument("--seed", type=int, default=TUNING.start,
                   help=f"first tuning seed (default {TUNING.start}; must stay in [{TUNING.start}, {TUNING.stop}))")
    p.add_argument("--config-out", default=None, metavar="PATH", help="gains file to create or update")
    p.add_argument("--write-shipped", action="store_true",
                   help="update the package's shipped gains (baselines/configs/<policy>.yaml): changes every later "
                        "result of this policy")
    p.add_argument("--dry-run", action="store_true", help="print the winner, write nothing (the default unless "
                                                          "--config-out or --write-shipped is given)")
    p.set_defaults(func=lambda a: guard(_main, a))


def _main(a: argparse.Namespace) -> int:
    if a.config_out and a.write_shipped:
        raise ValueError("give --config-out PATH or --write-shipped, not both")
    if a.robot is None:
        a.robot = "free"
    grid = parse_grid(a.grid, a.policy)
    res = tune(a.policy, a.env, a.robot, grid, a.episodes, a.seed, tier=a.tier)
    s = res["best_summary"]
    print(f"best {a.policy} on {a.env} robot={a.robot} tier={a.tier}: {res['best']} (success "
          f"{s['success_pct']:.1f}%, median time to success {_rounded(s['median_time_to_success_s'])} s over "
          "tuning seeds "
          f"{res['seeds'][0]}..{res['seeds'][1]})")
    if a.dry_run or not (a.config_out or a.write_shipped):
        print("nothing written (--config-out PATH or --write-shipped saves the winner)")
        return 0
    if a.tier != "easy" and float(s["success_pct"]) == 0.0:
        print(f"nothing written: no grid point succeeds on the {a.tier} tier, which keeps the plain gains")
        return 0
    path = write_gains(res, Path(a.config_out) if a.config_out else baselines.gains_path(a.policy))
    print(f"wrote {path}")
    return 0
