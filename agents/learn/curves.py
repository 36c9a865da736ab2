"""Learning curves: periodic validation success of training runs, one CSV for all runs, and aggregate scores.

* During training, :class:`ValidationCurve` (the ``callback_after_eval`` of ``agents/learn/train.py``'s evaluation)
  appends one row per evaluation to ``<run>/eval/curve.csv``; the evaluation resets on the same validation starts
  every time (seeds ``VALIDATION_SEED + k``, :mod:`agents.seeds`), so two points of a curve differ by the policy only.
* ``python -m agents.learn.curves collect RUN_DIR ... --out benchmarks/results/learning_curves.csv`` merges the runs'
  rows into one CSV (columns :data:`COLUMNS`; rows of a run already in the file are replaced, others kept).
* :func:`aggregate` is the interquartile mean (IQM) of the final success rate over seeds with a stratified-bootstrap
  95 % confidence interval (Agarwal et al., "Deep RL at the edge of the statistical precipice", NeurIPS 2021, via the
  ``rliable`` library); :func:`curve_band` the mean success and a 95 % bootstrap interval across seeds at each
  evaluation step. ``benchmarks/plot_learning_curves.py`` draws both; ``vs-gym leaderboard`` puts them on its page.
"""

from __future__ import annotations

# Lazy (inside the functions that need them; python3 -X importtime on top of `import agents.cli`): stable_baselines3
# (~2.2 s with torch), rliable.library (seconds: torch, arch, pandas) and matplotlib.pyplot (~0.5 s). Every vs-gym
# command imports this module at start-up.
import argparse
import csv
import io
import math
import sys
import time
import warnings
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.atomic import atomic_write

#: the CSV's columns, in order (``tier``: the training split's tier, whose validation split the row scores,
#: :mod:`agents.learn.splits`; ``wall_clock_s``: training seconds up to the evaluation, over every session)
COLUMNS = ("env_id", "robot", "tier", "algo", "seed", "timesteps", "success_rate", "episodes", "mean_return",
           "median_final_error_px", "wall_clock_s", "run")
#: the tier of a row from a file written before the column existed (every run then trained on the easy tier)
LEGACY_TIER = "easy"
#: the default CSV of a checkout
DEFAULT_CSV = Path("benchmarks") / "results" / "learning_curves.csv"
_INT = ("seed", "timesteps", "episodes")
_FLOAT = ("success_rate", "mean_return", "median_final_error_px", "wall_clock_s")


# ---------------------------------------------------------------------------------------------- rows
def _typed(row: dict[str, str], source: Any) -> dict[str, Any]:
    if "tier" not in row:
        row = {**row, "tier": LEGACY_TIER}
    missing = [c for c in COLUMNS if c not in row]
    if missing:
        raise ValueError(f"{source}: missing column(s) {missing}; expected {list(COLUMNS)}")
    out: dict[str, Any] = {c: row[c] for c in COLUMNS}
    try:
        for c in _INT:
            out[c] = int(row[c])
        for c in _FLOAT:
            out[c] = float(row[c]) if row[c] not in ("", None) else math.nan
    except ValueError as e:
        raise ValueError(f"{source}: bad value in row {row!r}: {e}") from e
    if not 0.0 <= out["success_rate"] <= 1.0:
        raise ValueError(f"{source}: success_rate {out['success_rate']} outside [0, 1] in row {row!r}")
    return out


def read_csv(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a learning-curve CSV (typed); ValueError naming a missing column or a bad value."""
    path = Path(path)
    with open(path, newline="") as f:
        return [_typed(r, path) for r in csv.DictReader(f)]


def _format(v: Any) -> str:
    if isinstance(v, float):
        return "" if math.isnan(v) else f"{v:.6g}"
    return str(v)


def to_csv(rows: Iterable[dict[str, Any]]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow([_format(r.get(c, LEGACY_TIER) if c == "tier" else r[c]) for c in COLUMNS])
    return buf.getvalue()


def _key(r: dict[str, Any]) -> tuple:
    return (r["env_id"], r["robot"], r.get("tier", LEGACY_TIER), r["algo"], int(r["seed"]), r["run"])


def write_csv(rows: Iterable[dict[str, Any]], path: str | Path) -> Path:
    """Write ``rows`` (sorted by env, robot, tier, algo, seed, timesteps) atomically."""

    rows = sorted(rows, key=lambda r: (*_key(r), int(r["timesteps"])))
    return atomic_write(path, to_csv(rows))


def best_row(run_dir: str | Path, rows: list[dict[str, Any]] | None = None) -> dict[str, Any]:
    """The evaluation row of a run's ``best_model.zip``: for ``vs-gym train`` (SB3's EvalCallback) the first with
    the best mean return; for an imitation run (``vs-gym imitate``, its ``config.yaml`` has ``imitation``) the first
    iteration with the best validation success, which is what it saves there. ValueError without rows."""
    run_dir = Path(run_dir)
    rows = run_rows(run_dir) if rows is None else rows
    if not rows:
        raise ValueError(f"{run_dir} has no evaluation rows")
    cfg = yaml.safe_load((run_dir / "config.yaml").read_text())
    key = "success_rate" if "imitation" in (cfg or {}) else "mean_return"
    return max(rows, key=lambda r: r[key])  # max keeps the first of equal keys, as both savers do


def run_rows(run_dir: str | Path) -> list[dict[str, Any]]:
    """The curve of one ``vs-gym train`` output directory: ``eval/curve.csv``, or (runs from before it existed)
    ``eval/evaluations.npz`` without wall clock and final error. ValueError if the run has neither."""

    run_dir = Path(run_dir)
    cfg_path = run_dir / "config.yaml"
    if not cfg_path.is_file():
        raise ValueError(f"{run_dir} is not a training run (no config.yaml)")
    cfg = yaml.safe_load(cfg_path.read_text())
    curve = run_dir / "eval" / "curve.csv"
    if curve.is_file():
        return read_csv(curve)
    npz = run_dir / "eval" / "evaluations.npz"
    if not npz.is_file():
        raise ValueError(f"{run_dir} has no evaluations yet (no eval/curve.csv or eval/evaluations.npz)")
    d = np.load(npz)
    if "successes" not in d:
        raise ValueError(f"{npz} records no successes")
    base = {"env_id": cfg["env_id"], "robot": cfg["env_kwargs"].get("robot", "free"),
            "tier": str(cfg.get("tier") or LEGACY_TIER), "algo": cfg["algo"], "seed": int(cfg["seed"]),
            "run": run_dir.name}
    return [{**base, "timesteps": int(t), "success_rate": float(np.mean(s)), "episodes": len(s),
             "mean_return": float(np.mean(r)), "median_final_error_px": math.nan, "wall_clock_s": math.nan}
            for t, s, r in zip(d["timesteps"], d["successes"], d["results"])]


def merge(old: Sequence[dict[str, Any]], new: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """``old`` without the runs that ``new`` holds, plus ``new``."""
    fresh = {_key(r) for r in new}
    return [r for r in old if _key(r) not in fresh] + list(new)


# ---------------------------------------------------------------------------------------------- the callback
def _callback_class() -> type:
    from stable_baselines3.common.callbacks import BaseCallback

    class ValidationCurve(BaseCallback):
        """``callback_after_eval``: one row of ``curve.csv`` per evaluation (its parent is the EvalCallback).

        ``run`` holds env id, robot, algo, seed and the run name; ``wall_offset_s`` the training seconds of earlier
        sessions (a resumed run continues its clock). Rows are appended and flushed one by one, so an interrupted
        run keeps the evaluations it made; on resume, rows after the checkpoint are dropped first.
        """

        def __init__(self, path: Path, run: dict[str, Any], wall_offset_s: float = 0.0) -> None:
            super().__init__()
            self.path, self.run, self.wall_offset_s = Path(path), dict(run), float(wall_offset_s)
            self.t0 = time.time()
            self.final_errors: list[float] = []

        def _on_step(self) -> bool:
            ev = self.parent
            succ = ev.evaluations_successes[-1] if ev.evaluations_successes else []
            errs = getattr(ev, "last_final_errors", [])
            row = {**self.run, "timesteps": int(self.num_timesteps), "success_rate": float(np.mean(succ)) if succ
                   else math.nan, "episodes": len(succ), "mean_return": float(ev.last_mean_reward),
                   "median_final_error_px": float(np.median(errs)) if len(errs) else math.nan,
                   "wall_clock_s": round(self.wall_offset_s + time.time() - self.t0, 2)}
            new = not self.path.is_file()
            with open(self.path, "a", newline="") as f:
                if new:
                    f.write(",".join(COLUMNS) + "\n")
                f.write(",".join(_format(row[c]) for c in COLUMNS) + "\n")
                f.flush()
            return True

    return ValidationCurve


def __getattr__(name: str) -> Any:
    if name == "ValidationCurve":  # built lazily: importing this module must not import SB3
        return _callback_class()
    raise AttributeError(name)


def validate(env: Any, act: Any, seeds: Iterable[int]) -> dict[str, float]:
    """``act(obs) -> action`` alone on ``env.reset(seed=s)`` for each ``s``: the v1 success rate, the mean return
    and the median final feature error (px) -- one point of a validation curve."""
    succ, rets, errs = [], [], []
    for s in seeds:
        obs, _ = env.reset(seed=int(s))
        done, ret, info = False, 0.0, {}
        while not done:
            obs, r, term, trunc, info = env.step(act(obs))
            ret += float(r)
            done = term or trunc
        succ.append(bool(info.get("is_success", False)))
        rets.append(ret)
        errs.append(float(info["feature_error_px"]))
    return {"success_rate": float(np.mean(succ)), "mean_return": float(np.mean(rets)),
            "median_final_error_px": float(np.median(errs))}


def train_to_target(model: Any, evaluate: Any, budget_s: float, every_s: float, target: float,
                    label: str = "") -> list[tuple[float, int, float]]:
    """Train ``model`` (SB3) until ``evaluate() -> success rate`` reaches ``target`` or ``budget_s`` seconds of
    training wall clock have passed, evaluating every ``every_s`` seconds of it (evaluation time excluded, as the
    training benchmarks report it): the log ``(training seconds, env steps, success)``, one row per evaluation."""
    from stable_baselines3.common.callbacks import BaseCallback

    log: list[tuple[float, int, float]] = []

    class Clock(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.train_s, self.t, self.next_eval = 0.0, time.perf_counter(), every_s

        def _on_step(self) -> bool:
            now = time.perf_counter()
            self.train_s += now - self.t
            self.t = now
            if self.train_s >= self.next_eval or self.train_s >= budget_s:
                self.next_eval += every_s
                rate = float(evaluate())
                log.append((self.train_s, self.num_timesteps, rate))
                print(f"  {label} t={self.train_s:6.1f}s steps={self.num_timesteps:8d} success={rate:.2f}", flush=True)
                self.t = time.perf_counter()  # evaluation time excluded
                return rate < target and self.train_s < budget_s
            return True

    model.learn(total_timesteps=10**9, callback=Clock(), progress_bar=False)
    return log


def truncate_curve(path: str | Path, steps: int) -> None:
    """Drop the rows of ``curve.csv`` after ``steps`` (a run resumed from the checkpoint at ``steps``)."""
    path = Path(path)
    if not path.is_file():
        return

    rows = [r for r in read_csv(path) if r["timesteps"] <= steps]
    atomic_write(path, to_csv(rows))


# ---------------------------------------------------------------------------------------------- statistics
def groups(rows: Iterable[dict[str, Any]]) -> dict[tuple[str, str, str, str], list[dict[str, Any]]]:
    """(env_id, robot, tier, algo) -> rows."""
    out: dict[tuple[str, str, str, str], list[dict[str, Any]]] = {}
    for r in rows:
        out.setdefault((r["env_id"], r["robot"], r.get("tier", LEGACY_TIER), r["algo"]), []).append(r)
    return out


def final_success(rows: Sequence[dict[str, Any]]) -> dict[str, float]:
    """run -> the success rate of its last evaluation (a run is one sample: two runs of one seed, e.g. with other
    settings, are two)."""
    last: dict[str, dict[str, Any]] = {}
    for r in rows:
        if r["run"] not in last or r["timesteps"] > last[r["run"]]["timesteps"]:
            last[r["run"]] = r
    return {k: float(r["success_rate"]) for k, r in sorted(last.items())}


def aggregate(rows: Iterable[dict[str, Any]], reps: int = 2000, seed: int = 0) -> list[dict[str, Any]]:
    """Per (env, robot, tier, algo): runs (``seeds``), mean and IQM of the final success rate, with the
    stratified-bootstrap 95 % interval of the IQM (``rliable.library.get_interval_estimates``; one task per group,
    so the bootstrap resamples its runs)."""
    from rliable import library as rly
    from rliable import metrics

    out = []
    for (env_id, robot, tier, algo), rs in sorted(groups(rows).items()):
        fin = final_success(rs)
        scores = np.array(list(fin.values()), dtype=float)[:, None]  # (runs, tasks=1)
        with warnings.catch_warnings():  # arch 7 deprecates the RandomState that rliable 1.2 passes
            warnings.simplefilter("ignore", FutureWarning)
            point, ci = rly.get_interval_estimates(
                {"x": scores}, lambda x: np.array([metrics.aggregate_iqm(x)]), reps=reps,
                random_state=np.random.RandomState(seed))
        steps = max(r["timesteps"] for r in rs)
        out.append({"env_id": env_id, "robot": robot, "tier": tier, "algo": algo, "seeds": len(fin), "timesteps": steps,
                    "mean": float(scores.mean()), "iqm": float(point["x"][0]), "ci_low": float(ci["x"][0][0]),
                    "ci_high": float(ci["x"][1][0]), "final": fin})
    return out


def curve_band(rows: Sequence[dict[str, Any]], reps: int = 2000, seed: int = 0) -> dict[str, np.ndarray]:
    """At each evaluation step inside the span every run covers: mean success across runs and a percentile-bootstrap
    95 % interval over runs (a single run: the interval is the point). A run's success between two of its
    evaluations is its last one (a step function), so runs evaluated at other steps (imitation runs count teacher
    samples) share one grid; runs on one grid are compared at their common steps as they are."""
    by_run: dict[str, dict[int, float]] = {}  # per run (see final_success)
    for r in rows:
        by_run.setdefault(r["run"], {})[int(r["timesteps"])] = float(r["success_rate"])
    if not by_run:
        return {"timesteps": np.zeros(0), "mean": np.zeros(0), "low": np.zeros(0), "high": np.zeros(0)}
    lo = max(min(v) for v in by_run.values())
    hi = min(max(v) for v in by_run.values())
    grid = sorted(t for v in by_run.values() for t in v if lo <= t <= hi)
    grid = sorted(set(grid))
    runs = sorted(by_run)
    y = np.empty((len(runs), len(grid)))
    for i, k in enumerate(runs):
        ts = np.array(sorted(by_run[k]))
        vals = np.array([by_run[k][t] for t in ts])
        y[i] = vals[np.searchsorted(ts, grid, side="right") - 1]
    if not grid:
        return {"timesteps": np.zeros(0), "mean": np.zeros(0), "low": np.zeros(0), "high": np.zeros(0)}
    rng = np.random.default_rng(seed)
    idx = rng.integers(0, y.shape[0], size=(reps, y.shape[0]))
    boot = y[idx].mean(axis=1)  # (reps, steps)
    return {"timesteps": np.array(grid), "mean": y.mean(axis=0), "low": np.percentile(boot, 2.5, axis=0),
            "high": np.percentile(boot, 97.5, axis=0), "seeds": np.array(runs)}


def aggregate_markdown(agg: Sequence[dict[str, Any]]) -> list[str]:
    """The aggregate table (percent)."""
    lines = ["| env | robot | tier | algo | runs | env steps | final success per run % | mean % | IQM % [95 % CI] |",
             "|---|---|---|---|---:|---:|---|---:|---|"]
    for a in agg:
        per = ", ".join(f"{100 * v:.0f}" for v in a["final"].values())
        lines.append(f"| {a['env_id']} | {a['robot']} | {a['tier']} | {a['algo']} | {a['seeds']} | "
                     f"{a['timesteps']:,} | {per} | "
                     f"{100 * a['mean']:.0f} | {100 * a['iqm']:.0f} [{100 * a['ci_low']:.0f}, "
                     f"{100 * a['ci_high']:.0f}] |")
    return lines


def plot(rows: Sequence[dict[str, Any]], path: str | Path) -> Path:
    """Success vs environment steps, one panel per (env, robot) (a row per robot), one line per algorithm and
    tier (mean over seeds, shaded 95 % bootstrap interval; the tier named unless easy)."""
    import matplotlib
    import matplotlib.ticker

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels: dict[tuple[str, str], dict[str, list[dict[str, Any]]]] = {}
    for (env_id, robot, tier, algo), rs in groups(rows).items():
        panels.setdefault((env_id, robot), {})[algo if tier == "easy" else f"{algo} {tier}"] = rs
    envs = sorted({e for e, _ in panels})
    robots = sorted({r for _, r in panels}, key=lambda r: (r != "free", r))  # one row per robot, free first
    fig, axes = plt.subplots(len(robots), len(envs), figsize=(4.4 * len(envs), 3.3 * len(robots)), squeeze=False)
    for i, robot in enumerate(robots):
        for j, env_id in enumerate(envs):
            ax = axes[i][j]
            if (env_id, robot) not in panels:
                ax.set_axis_off()
                continue
            for algo, rs in sorted(panels[(env_id, robot)].items()):
                band = curve_band(rs)
                n = len(band.get("seeds", []))
                line, = ax.plot(band["timesteps"], 100 * band["mean"], label=f"{algo} ({n} seed{'s' * (n != 1)})")
                ax.fill_between(band["timesteps"], 100 * band["low"], 100 * band["high"], alpha=0.25,
                                color=line.get_color())
            ax.set_title(f"{env_id.split('/')[-1]} ({robot})")
            ax.set_xlabel("environment steps")
            ax.xaxis.set_major_formatter(matplotlib.ticker.FuncFormatter(
                lambda x, _: f"{x / 1e6:g}M" if x >= 1e6 else f"{x / 1e3:g}k"))
            ax.set_ylim(-3, 103)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8, loc="lower right")
            if j == 0:
                ax.set_ylabel("validation success %")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# ---------------------------------------------------------------------------------------------- CLI
def main(argv: Sequence[str] | None = None, prog: str | None = None) -> int:
    p = argparse.ArgumentParser(prog=prog or "python -m agents.learn.curves", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("collect", help="merge training runs' validation curves into one CSV")
    c.add_argument("runs", nargs="+", help="vs-gym train output directories")
    c.add_argument("--out", default=str(DEFAULT_CSV), help=f"CSV to update (default {DEFAULT_CSV})")
    a = p.parse_args(argv)
    try:
        new = [r for d in a.runs for r in run_rows(d)]
        old = read_csv(a.out) if Path(a.out).is_file() else []
        rows = merge(old, new)
        write_csv(rows, a.out)
    except (ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {a.out}: {len(rows)} rows, {len({_key(r) for r in rows})} runs")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
