"""``vs-gym sweep``: a grid of training runs from ``agents/sweeps/<name>.yaml``.

A sweep config::

    name: sac-pointsface-free          # default: the file's stem
    description: ...
    algo: sac                          # each of algo, env, robot, seed, n_timesteps: a value or a list (grid axis)
    env: vs_gym/PointsFace-v2
    robot: free
    seed: [0, 1, 2]
    n_timesteps: 20000                 # default: the hyperparameter file's
    env_kwargs: {}                     # extra env kwargs of every trial
    hyperparams: {learning_rate: 0.001}  # fixed overrides of agents/configs/<algo>.yaml's entry
    grid: {batch_size: [128, 256]}       # hyperparameter axes: every combination is a trial
    n_envs: 1
    eval_freq: 5000
    eval_episodes: 10
    save_freq: 5000

Every grid point is a trial trained by :func:`agents.learn.train.train` into ``OUT/<trial>/``, the trial's name a
deterministic function of its grid point. A failed trial is reported and the others finish; a rerun skips the
finished trials (``metadata.json`` not interrupted, ``model.zip``) and resumes interrupted ones from their newest
checkpoint. ``OUT/summary.md`` and ``OUT/summary.json`` list trial, status, final success rate and wall clock. With
Ray, a trial whose worker is lost is retried (:data:`agents.bench.backends.MAX_RETRIES`); one lost for good is a failed
trial like any other: the finished ones are written, each failed one is named on one line, exit status 1.
"""

from __future__ import annotations

import argparse
import itertools
import json
import re
import sys
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

import vs_gym
from agents import ALGOS
from agents.atomic import atomic_write
from agents.bench.backends import TasksFailed, add_backend_arguments, backend_of, run_tasks
from agents.bench.suites import check_name
from agents.configfile import read_mapping
from agents.learn.train import TrainingInterrupted, latest_checkpoint, load_hyperparams, train
from agents.learn.zoo import env_short
from vs_gym.schema import axis, build, mapping, non_negative_int, one_of, optional, positive_int, spec, text

#: sweep configs shipped with the package (agents/sweeps/)
SWEEP_DIR = Path(__file__).resolve().parents[1] / "sweeps"
ROBOTS = ("free", "panda")


def _grid(v: Any) -> dict[str, list[Any]]:
    """Hyperparameter axes: a mapping of names to non-empty lists of values."""
    m = mapping(v)
    for k, vals in m.items():
        if not isinstance(vals, list) or not vals:
            raise ValueError(f".{k} must be a non-empty list of values, got {vals!r}")
        if k in ("n_timesteps", "n_envs"):
            raise ValueError(f".{k}: use the {k} key")
    return m


@dataclass(frozen=True)
class SweepConfig:
    """The schema of a sweep YAML (the module docstring): each of ``algo``, ``env``, ``robot``, ``seed`` and
    ``n_timesteps`` a value or a list (a grid axis, held as a tuple)."""

    algo: tuple[str, ...] = spec(axis(one_of(ALGOS)))
    env: tuple[str, ...] = spec(axis(one_of(vs_gym.ENV_IDS)))
    name: str | None = spec(optional(text), default=None)  # default: the file's stem
    description: str = spec(text, default="")
    robot: tuple[str, ...] = spec(axis(one_of(ROBOTS)), default=("free",))
    seed: tuple[int, ...] = spec(axis(non_negative_int), default=(0,))
    n_timesteps: tuple[int | None, ...] = spec(axis(optional(positive_int)), default=(None,))
    env_kwargs: dict[str, Any] = spec(mapping, default_factory=dict)
    hyperparams: dict[str, Any] = spec(mapping, default_factory=dict)
    grid: dict[str, list[Any]] = spec(_grid, default_factory=dict)
    n_envs: int | None = spec(optional(positive_int), default=None)
    eval_freq: int | None = spec(optional(positive_int), default=None)
    eval_episodes: int | None = spec(optional(positive_int), default=None)
    save_freq: int | None = spec(optional(positive_int), default=None)


@dataclass(frozen=True)
class Trial:
    """One grid point: what :func:`agents.learn.train.train` gets."""

    name: str
    algo: str
    env: str
    robot: str
    seed: int
    n_timesteps: int | None
    hyperparams: dict[str, Any] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    run: dict[str, int] = field(default_factory=dict)  # n_envs, eval_freq, eval_episodes, save_freq


@dataclass(frozen=True)
class Sweep:
    name: str
    trials: list[Trial]
    description: str = ""


def available_sweeps() -> list[str]:
    return sorted(p.stem for p in SWEEP_DIR.glob("*.yaml"))


def _slug(v: Any) -> str:
    s = re.sub(r"[^A-Za-z0-9_.+-]+", "_", str(v).replace("vs_gym/", "")).strip("._")
    return re.sub(r"\.{2,}", "_", s) or "x"


def load_sweep(path: str | Path, n_timesteps: int | None = None) -> Sweep:
    """Read and validate a sweep config (or a shipped sweep by name) against :class:`SweepConfig`: every problem,
    unknown keys included, is a ValueError naming the file and key, raised before anything runs. ``n_timesteps``
    (``vs-gym sweep --n-timesteps``): the budget of every trial of a config that sets none (its trial names then
    carry it, so another budget trains into other trial folders); refused where the config sets ``n_timesteps``
    itself."""

    path, data = read_mapping(path, SWEEP_DIR, "sweep", "sweep config", None, available_sweeps,
                              "algo, env, seed, ...")
    where = f"sweep {path}"
    if n_timesteps is not None:
        try:
            positive_int(n_timesteps)
        except ValueError as e:
            raise ValueError(f"--n-timesteps {e}") from None
        if data.get("n_timesteps") is not None:
            raise ValueError(f"{where} sets n_timesteps ({data['n_timesteps']!r}); --n-timesteps applies only "
                             "to a sweep that does not")
        data = {**data, "n_timesteps": n_timesteps}
    cfg = build(SweepConfig, data, where)
    if "robot" in cfg.env_kwargs:
        raise ValueError(f"{where}: env_kwargs.robot: use the robot key")
    for k in cfg.grid:
        if k in cfg.hyperparams:
            raise ValueError(f"{where}: {k} is both in hyperparams and in grid")
    for k in ("n_timesteps", "n_envs"):
        if k in cfg.hyperparams:
            raise ValueError(f"{where}: hyperparams.{k}: use the {k} key")
    run = {k: getattr(cfg, k) for k in ("n_envs", "eval_freq", "eval_episodes", "save_freq")
           if getattr(cfg, k) is not None}
    name = check_name(path.stem if cfg.name is None else cfg.name, f"{where}: name")
    gkeys = sorted(cfg.grid)
    trials, seen = [], set()
    for algo, env, robot, n, *gvals, seed in itertools.product(
            cfg.algo, cfg.env, cfg.robot, cfg.n_timesteps, *(cfg.grid[k] for k in gkeys), cfg.seed):
        over = dict(zip(gkeys, gvals))
        parts = [env_short(env), robot, algo, *(f"{k}{_slug(v)}" for k, v in over.items())]
        if n is not None:
            parts.append(f"n{n}")
        tname = "-".join([*map(_slug, parts), f"s{seed}"])
        if tname in seen:
            raise ValueError(f"{where}: two grid points share the trial name {tname!r}")
        seen.add(tname)
        trials.append(Trial(tname, algo, env, robot, int(seed), n, {**cfg.hyperparams, **over},
                            dict(cfg.env_kwargs), run))
    return Sweep(name, trials, cfg.description)


# ---------------------------------------------------------------------------------------------- running
def trial_state(out: Path) -> str:
    """``done`` (finished), ``interrupted`` (a checkpoint to resume), ``new`` (nothing usable: start afresh)."""

    meta = out / "metadata.json"
    if (out / "model.zip").is_file() and meta.is_file():
        try:
            if not json.loads(meta.read_text()).get("interrupted", True):
                return "done"
        except (OSError, ValueError):
            pass
    if (out / "config.yaml").is_file() and latest_checkpoint(out) is not None:
        return "interrupted"
    return "new"


def _read_meta(out: Path) -> dict[str, Any]:
    try:
        return json.loads((out / "metadata.json").read_text())
    except (OSError, ValueError):
        return {}


def run_trial(trial: Trial, root: str) -> dict[str, Any]:
    """Train one trial into ``root/<name>`` (resume or skip as its state says); a row of the summary, never
    raises (a failure is ``status: failed`` with the error, also written to ``<name>/error.txt``)."""

    out = Path(root) / trial.name
    state = trial_state(out)
    row: dict[str, Any] = {"trial": trial.name, "status": "skipped (done)" if state == "done" else "",
                           "success_rate": None, "wall_clock_s": None, "error": None}
    if state != "done":
        t0 = time.time()
        try:
            config = None
            if state == "new":
                hp = load_hyperparams(trial.algo, trial.env)
                hp.update(trial.hyperparams)
                config = Path(root) / ".configs" / f"{trial.name}.yaml"
                atomic_write(config, yaml.safe_dump({"hyperparams": hp}, sort_keys=False))
            r = trial.run
            train(trial.algo, trial.env, n_timesteps=trial.n_timesteps, seed=trial.seed,
                  env_kwargs={**trial.env_kwargs, "robot": trial.robot}, config=config, out=out,
                  n_envs=r.get("n_envs") if state == "new" else None, resume=state == "interrupted",
                  overwrite=state == "new", progress_bar=False, eval_freq=r.get("eval_freq"),
                  eval_episodes=r.get("eval_episodes"), save_freq=r.get("save_freq"))
            row["status"] = "resumed" if state == "interrupted" else "trained"
            (out / "error.txt").unlink(missing_ok=True)
        except BaseException as e:  # noqa: BLE001  (one trial's failure must not end the sweep)
            if isinstance(e, (KeyboardInterrupt, TrainingInterrupted)):
                raise  # the sweep stops (a checkpoint is saved); a rerun resumes
            row.update(status="failed", error=f"{type(e).__name__}: {e}", wall_clock_s=round(time.time() - t0, 2))
            try:
                out.mkdir(parents=True, exist_ok=True)
                (out / "error.txt").write_text(traceback.format_exc())
            except OSError:
                pass
            return row
    meta = _read_meta(out)
    row["success_rate"] = meta.get("eval_success_rate_last")
    row["wall_clock_s"] = meta.get("wall_clock_s")
    return row


def failed_row(trial: str, reason: str, root: Path) -> dict[str, Any]:
    """The summary row of a trial whose task failed outside :func:`run_trial` (its Ray worker lost), the reason
    also written to ``<trial>/error.txt``."""
    try:
        (root / trial).mkdir(parents=True, exist_ok=True)
        (root / trial / "error.txt").write_text(reason + "\n")
    except OSError:
        pass
    return {"trial": trial, "status": "failed", "success_rate": None, "wall_clock_s": None, "error": reason}


def summary_markdown(sweep: Sweep, rows: list[dict[str, Any]]) -> str:
    lines = [f"# Sweep {sweep.name}", "", "| trial | status | final success rate | wall clock s |",
             "|---|---|---:|---:|"]
    for r in rows:
        sr = "-" if r["success_rate"] is None else f"{r['success_rate']:.2f}"
        wc = "-" if r["wall_clock_s"] is None else f"{r['wall_clock_s']:.1f}"
        status = r["status"] + (f": {r['error']}" if r["error"] else "")
        lines.append(f"| {r['trial']} | {status.replace('|', '/')} | {sr} | {wc} |")
    return "\n".join(lines) + "\n"


def sweep(config: str | Path, out: str | Path | None = None, backend: Any = None,
          log: Any = print, n_timesteps: int | None = None) -> tuple[list[dict[str, Any]], dict[str, Path]]:
    """Run every trial of the sweep ``config`` (local: one after another; Ray: one task per trial, ``n_envs`` CPUs
    each); write ``OUT/summary.{md,json}`` (default ``OUT``: ``runs/sweeps/<name>``). Returns (rows, paths)."""

    sw = load_sweep(config, n_timesteps)
    out = Path(out) if out else Path("runs") / "sweeps" / sw.name
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"--out {out} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    states = {t.name: trial_state(out / t.name) for t in sw.trials}
    log(f"sweep {sw.name}: {len(sw.trials)} trials ({sum(s == 'done' for s in states.values())} done, "
        f"{sum(s == 'interrupted' for s in states.values())} to resume) in {out}")

    def done(i: int, row: dict[str, Any]) -> None:
        log(f"sweep: {row['trial']}: {row['status']}" + (f" ({row['error']})" if row["error"] else ""))


    try:
        rows = run_tasks(run_trial, [(t, str(out.resolve())) for t in sw.trials], backend,
                         num_cpus=[float(t.run.get("n_envs", 1)) for t in sw.trials], on_done=done,
                         names=[t.name for t in sw.trials], reraise=(TrainingInterrupted,))
    except TasksFailed as e:  # a trial whose Ray worker was lost (after the retries): the finished rows are kept
        rows = [r if r is not None else failed_row(n, e.failed[n], out) for n, r in zip(e.names, e.results)]
        for n in e.failed:
            done(0, next(r for r in rows if r["trial"] == n))
    md = summary_markdown(sw, rows)
    paths = {"markdown": out / "summary.md", "json": out / "summary.json"}
    atomic_write(paths["markdown"], md)
    atomic_write(paths["json"], json.dumps({"sweep": sw.name, "config": str(config),
                                            "trials": [asdict(t) for t in sw.trials], "rows": rows}, indent=2))
    return rows, paths


# ---------------------------------------------------------------------------------------------- CLI
def add_parser(subparsers: Any, guard: Any) -> None:
    p = subparsers.add_parser("sweep", help="a grid of training runs from agents/sweeps/<name>.yaml",
                              description="Train every grid point of a sweep config into OUT/<trial>/; a rerun skips "
                                          "finished trials and resumes interrupted ones; prints a summary table.")
    p.add_argument("--config", required=True, help="sweep YAML or a shipped sweep's name (agents/sweeps/)")
    p.add_argument("--out", default=None, help="folder of the trial directories (default runs/sweeps/<name>)")
    p.add_argument("-n", "--n-timesteps", type=int, default=None,
                   help="training steps of every trial, for a sweep that sets no n_timesteps (default: each "
                        "algorithm's hyperparameter file); the trial names carry it")
    add_backend_arguments(p, "trials")
    p.set_defaults(func=lambda a: guard(_main, a))


def _main(a: argparse.Namespace) -> int:
    backend = backend_of(a)
    load_sweep(a.config, a.n_timesteps)  # refuse a bad config before Ray starts
    try:
        rows, paths = sweep(a.config, a.out, backend, log=lambda m: print(m, file=sys.stderr),
                            n_timesteps=a.n_timesteps)
    except TrainingInterrupted as e:
        print(f"vs-gym sweep: interrupted ({e}); rerun the same command to resume", file=sys.stderr)
        return e.exit_status
    print(paths["markdown"].read_text())
    print("wrote " + ", ".join(str(p) for p in paths.values()), file=sys.stderr)
    failed = [r for r in rows if r["status"] == "failed"]
    for r in failed:
        print(f"vs-gym sweep: {r['trial']}: failed: {r['error']}", file=sys.stderr)
    return 1 if failed else 0
