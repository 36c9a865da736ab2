"""``vs-gym leaderboard``: rerun the shipped suites with every applicable policy and write ``docs/leaderboard.md``.

This module is the one writer of that page and of ``docs/figures/leaderboard/``. The page is a list of *sections*
(:data:`SECTIONS`), each a function of the run (:class:`Board`) that returns Markdown; later material (learning
curves, per-tier plots, ...) is added by registering a section, never by a second script::

    from agents.bench.leaderboard import register_section

    @register_section("learning-curves", order=200)
    def learning_curves(board):
        ...  # write figures under board.figures_dir, return Markdown linking board.figure_link(name)

Policies: every analytic policy (``baselines.POLICIES``) whose ``supported_targets`` holds the suite's target kind,
plus every shipped ``zoo:<algo>`` agent trained for the suite's env and robot; what does not apply is listed under
the suite with the reason. Every number except the timing columns (step time, wall clock) is a pure function of
(suite, policy, ``--episodes``): rerunning gives the same page up to those.
"""

from __future__ import annotations

# Lazy (inside the functions that need them; python3 -X importtime on top of `import agents.cli`): matplotlib (~0.1 s;
# pyplot via compare ~0.5 s), only when plotting. Every vs-gym command imports this module at start-up.
import argparse
import datetime as _dt
import json
import os
import platform
import shlex
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

import baselines
from agents.atomic import atomic_write
from agents.bench.backends import Cell, TasksFailed, add_backend_arguments, backend_of, evaluate_cells
from agents.bench.compare import COLUMN_NOTE, plot_success, table_rows
from agents.bench.episodes import display_name, evaluate_policy, make_policy, policy_label, policy_observation
from agents.bench.results import jsonable
from agents.bench.suites import SUITE_DIR, TIERS, Suite, available_suites, load_suite, make_suite_env, with_episodes
from agents.learn.curves import DEFAULT_CSV, aggregate, aggregate_markdown, plot, read_csv
from agents.learn.zoo import read_run_config, resolve_model_path, zoo_path
from agents.policyspec import ZOO_NAMES, ZOO_PREFIX, PolicySpec
from vs_gym.success_set import success_set_size

PAGE = "leaderboard.md"
FIGURES = Path("figures") / "leaderboard"


# ---------------------------------------------------------------------------------------------- the run
@dataclass
class SuiteRun:
    """One suite's results: per policy ``evaluate_policy`` results, the skipped policies with reasons, wall clock."""

    suite: Suite
    results: list[dict[str, Any]] = field(default_factory=list)
    skipped: dict[str, str] = field(default_factory=dict)
    wall_s: float = 0.0
    todo: list[str] = field(default_factory=list)


@dataclass
class Board:
    """Everything a section may read: the runs in page order, output folders, the command, date and machine."""

    runs: list[SuiteRun]
    out: Path
    command: str
    date: str
    machine: str
    episodes: int | None = None
    curves: Path | None = None  # the learning-curve CSV (agents.learn.curves), None: no such section
    wall_s: float = 0.0  # the command's wall clock, from its first episode to the page
    backend: str = "local"  # how the episodes ran ("local", "ray, 2 workers")

    @property
    def figures_dir(self) -> Path:
        return self.out / FIGURES

    def figure_link(self, name: str) -> str:
        """The page-relative link of a figure written to ``figures_dir / name``."""
        return (FIGURES / name).as_posix()

    def by_tier(self) -> list[tuple[str, list[SuiteRun]]]:
        return [(t, [r for r in self.runs if r.suite.tier_name == t]) for t in TIERS
                if any(r.suite.tier_name == t for r in self.runs)]


@dataclass(frozen=True)
class Section:
    name: str
    order: int
    render: Callable[[Board], str | None]


#: name -> section; the page is the sections in ``order``
SECTIONS: dict[str, Section] = {}


def register_section(name: str, order: int = 100) -> Callable[[Callable[[Board], str | None]], Callable]:
    """Decorator: add (or replace) the page section ``name``; ``render(board)`` returns Markdown or None (omit)."""
    def deco(fn: Callable[[Board], str | None]) -> Callable[[Board], str | None]:
        SECTIONS[name] = Section(name, order, fn)
        return fn
    return deco


# ---------------------------------------------------------------------------------------------- policies
def default_policies() -> list[str]:
    return [*baselines.POLICIES, *(f"{ZOO_PREFIX}{a}" for a in ZOO_NAMES)]


def applicability(spec: str | PolicySpec, suite: Suite, target: Any, obs_mode: str) -> str | None:
    """None if ``spec`` applies to ``suite``, else the reason it does not. An agent description (``zoo:ALGO``,
    ``PATH.json``) applies where it observes what the suite's env gives (or brings its own observation); a
    ``PATH.zip`` is not checked before it is loaded."""
    ps = PolicySpec.parse(spec)
    if ps.has_description:
        if ps.kind == "zoo":
            try:
                # shipped by env, robot (and tier): agents/zoo/<env>/<robot>/<algo>[-<tier>].json
                path = zoo_path(suite.env_id, ps.name, suite.robot, suite.agent_tier)
            except ValueError as e:
                return str(e)
            if not path.is_file():
                return f"no shipped agent for {suite.env_id} with robot={suite.robot}"
        else:
            path = resolve_model_path(ps, suite.env_id, suite.robot, suite.agent_tier)
        try:
            if policy_observation(ps, suite):
                return None  # the agent brings its own observation (e.g. pixels) to the suite's task
        except ValueError as e:
            return str(e)
        kw = read_run_config(path).get("env_kwargs") or {}
        if str(kw.get("obs_mode", "features")) != obs_mode:
            return f"trained with obs_mode={kw.get('obs_mode', 'features')}, the suite uses {obs_mode}"
        return None
    if ps.kind == "zip":
        return None

    cls = baselines.policy_class(ps.name)
    if not cls.supports(target):
        names = "/".join(getattr(c, "kind", c.__name__) for c in cls.supported_targets)
        return f"supports {names} targets, not {getattr(target, 'kind', type(target).__name__)}"
    return None


# ---------------------------------------------------------------------------------------------- running
def resolve_suites(names: list[str] | None) -> list[Suite]:
    """Shipped suites (all by default) or the given names/paths, in page order (tier, then name)."""
    names = names or available_suites()
    if not names:
        raise FileNotFoundError(f"no suites in {SUITE_DIR}")
    suites = [load_suite(n) for n in names]
    seen: set[str] = set()
    for s in suites:
        if s.name in seen:
            raise ValueError(f"--suites names the suite {s.name!r} twice")
        seen.add(s.name)
    return sorted(suites, key=lambda s: (TIERS.index(s.tier_name), s.name))


def run_suite(suite: Suite, specs: list[str], log: Callable[[str], None] = print, evaluate: bool = True
              ) -> SuiteRun:
    """The suite's applicable policies (the others in ``skipped``), evaluated unless ``evaluate`` is False (then
    ``results`` is empty and ``todo`` lists the cells left to run, as :func:`leaderboard` does with a backend)."""
    run = SuiteRun(suite)
    t0 = time.perf_counter()
    env = make_suite_env(suite)
    try:
        u = env.unwrapped
        target, obs_mode = u.model.target, str(getattr(u, "obs_mode", "features"))
        todo = []
        for spec in specs:
            why = applicability(spec, suite, target, obs_mode)
            if why is None:
                try:
                    make_policy(spec, env, suite.env_id, tier=suite.agent_tier)
                except (ValueError, FileNotFoundError, ImportError) as e:
                    why = str(e)
            if why is None:
                todo.append(spec)
            else:
                run.skipped[spec] = why
    finally:
        env.close()
    run.todo = todo
    if evaluate:
        for spec in todo:
            log(f"leaderboard: {suite.name}: {spec} ...")
            run.results.append(evaluate_policy(suite, spec))
    run.wall_s = time.perf_counter() - t0
    return run


def machine_info() -> str:
    try:
        from importlib.metadata import version

        pb = version("pybullet")
    except Exception:  # noqa: BLE001
        pb = "?"
    cpu = platform.processor() or platform.machine()
    return (f"{platform.system()} {platform.release()} {platform.machine()}, {cpu}, {os.cpu_count()} CPUs; "
            f"Python {platform.python_version()}, numpy {np.__version__}, pybullet {pb}")


def canonical_command(suites: list[str] | None, policies: list[str] | None, episodes: int | None,
                      out: Path, json_path: Path | None, readme: str | Path | None = None,
                      curves: str | Path | None = None) -> str:
    parts = ["vs-gym", "leaderboard"]
    if suites:
        parts += ["--suites", *suites]
    if policies:
        parts += ["--policies", *policies]
    if episodes is not None:
        parts += ["--episodes", str(episodes)]
    parts += ["--out", str(out)]
    if json_path is not None:
        parts += ["--json", str(json_path)]
    if readme is not None:
        parts += ["--readme", str(readme)]
    if curves is not None and Path(curves) != DEFAULT_CSV:
        parts += ["--curves", str(curves)]
    return shlex.join(parts)


def leaderboard(suites: list[str] | None = None, policies: list[str] | None = None, episodes: int | None = None,
                out: str | Path = "docs", json_path: str | Path | None = None,
                log: Callable[[str], None] = print, readme: str | Path | None = None,
                backend: Any = None, curves: str | Path | None = None) -> tuple[str, dict[str, Path]]:
    """Run and write the page (``out/leaderboard.md``, figures under ``out/figures/leaderboard/``, optionally the
    JSON of all results, and with ``readme`` the README's summary block); returns (Markdown, written paths). Checks
    every input before the first episode. ``backend`` (:class:`agents.bench.backends.BackendSpec`, default local): with
    Ray every (suite, policy) cell's episodes run as parallel tasks, and a suite's wall clock is its applicability
    check plus its tasks' seconds. ``curves``: the learning-curve CSV of the "Learning curves" section (default
    ``benchmarks/results/learning_curves.csv`` where it exists; a given path must exist)."""

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"--out {out} exists and is not a directory")
    specs = list(policies) if policies else default_policies()
    for spec in specs:
        PolicySpec.parse(spec)  # every command accepts the same specs (one-line error naming a bad one)
    if len(set(specs)) != len(specs):
        raise ValueError(f"--policies lists a policy twice: {specs}")
    if episodes is not None and (isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1):
        raise ValueError(f"--episodes must be a positive integer, got {episodes!r}")
    if readme is not None:
        text = Path(readme).read_text() if Path(readme).is_file() else ""
        if README_START not in text or README_END not in text:
            raise ValueError(f"--readme {readme}: no {README_START} ... {README_END} block to rewrite")
    if curves is not None and not Path(curves).is_file():
        raise FileNotFoundError(f"--curves {curves}: no such file")
    curves_path = Path(curves) if curves is not None else (DEFAULT_CSV if DEFAULT_CSV.is_file() else None)
    if curves_path is not None:
        read_csv(curves_path)  # a bad file fails before the first episode
    chosen = resolve_suites(suites)
    chosen = [with_episodes(s, min(episodes, s.episodes)) if episodes is not None else s for s in chosen]
    command = canonical_command(suites, policies, episodes, out, None if json_path is None else Path(json_path),
                                readme, curves_path)
    t_start = time.perf_counter()
    partial = None
    if backend is None or backend.name == "local":
        runs = [run_suite(s, specs, log) for s in chosen]
    else:
        runs = [run_suite(s, specs, log, evaluate=False) for s in chosen]
        cells = [(r, Cell(r.suite, spec)) for r in runs for spec in r.todo]
        try:
            results, secs = evaluate_cells([c for _, c in cells], backend, log=lambda m: log(f"leaderboard: {m}"))
        except TasksFailed as e:  # the page keeps what finished and names what did not; raised after writing
            results, partial = e.results, e
            secs = [t or 0.0 for t in (e.seconds or [0.0] * len(e.results))]
        for (r, cell), res, sec in zip(cells, results, secs):
            if res is None:
                why = partial.failed.get(f"{r.suite.name}:{cell.spec}", "see the log")
                r.skipped[str(cell.spec)] = f"failed: {why}"
                continue
            r.results.append(res)
            r.wall_s += sec
    board = Board(runs=runs, out=out, command=command, date=_dt.datetime.now(_dt.timezone.utc).strftime(
        "%Y-%m-%d %H:%M UTC"), machine=machine_info(), episodes=episodes, curves=curves_path,
        wall_s=time.perf_counter() - t_start, backend=_backend_words(backend))
    if board.figures_dir.is_dir():  # this command owns the folder: no figure of an earlier run stays behind
        for stale in board.figures_dir.glob("*.png"):
            stale.unlink()
    md = render(board)
    paths = {"markdown": out / PAGE}
    atomic_write(paths["markdown"], md)
    if readme is not None:
        paths["readme"] = Path(readme)
        write_readme_block(paths["readme"], summary_markdown(board) + f"\n\nAll tables and figures: "
                           f"[{(Path(out) / PAGE).as_posix()}]({(Path(out) / PAGE).as_posix()}).")
        curves_md = curves_markdown(board, readme_dir=Path(readme).parent)
        if curves_md is not None and CURVES_START in paths["readme"].read_text():
            write_readme_block(paths["readme"], curves_md, CURVES_START, CURVES_END)
    if json_path is not None:
        paths["json"] = Path(json_path)
        body = {"command": command, "date": board.date, "machine": board.machine,
                "suites": [{"suite": asdict(r.suite),
                            "wall_clock_s": r.wall_s, "skipped": r.skipped,
                            "results": r.results} for r in runs]}
        atomic_write(paths["json"], json.dumps(jsonable(body), indent=2))
    if partial is not None:
        raise partial
    return md, paths


def render(board: Board) -> str:
    """The page: every registered section in order."""
    parts = []
    for sec in sorted(SECTIONS.values(), key=lambda s: (s.order, s.name)):
        text = sec.render(board)
        if text:
            parts.append(text.rstrip("\n"))
    return "\n\n".join(parts) + "\n"


# ---------------------------------------------------------------------------------------------- sections
@register_section("header", order=0)
def _header(board: Board) -> str:
    return "\n".join([
        "# vs-gym leaderboard",
        "",
        "<!-- generated by `vs-gym leaderboard` (agents/bench/leaderboard.py); do not edit by hand -->",
        "",
        f"Produced by `{board.command}` on {board.date}.",
        "",
        f"Machine: {board.machine}.",
    ])


#: the block of a README that ``--readme`` rewrites with :func:`summary_markdown`
README_START, README_END = "<!-- leaderboard:summary:start -->", "<!-- leaderboard:summary:end -->"
_ENV_SHORT = {"vs_gym/PointsFace-v2": "PointsFace", "vs_gym/CirclePoint-v2": "CirclePoint",
              "vs_gym/ThreeSpheres-v2": "ThreeSpheres"}


def _cell(summary: dict[str, Any]) -> str:
    """``success % / precise success % (median final pose error mm / deg)`` (precise: a success that ends within
    :data:`agents.bench.metrics.PRECISE_POSE_M` and ``PRECISE_POSE_DEG`` of the goal pose)."""
    mm, deg = summary.get("median_final_pose_error_mm"), summary.get("median_final_pose_error_deg")
    err = "" if mm is None or deg is None else f" ({mm:.1f} mm / {deg:.1f}°)"
    precise = summary.get("precise_success_pct")
    both = f"{summary['success_pct']:.0f}" + ("" if precise is None else f" / {precise:.0f}")
    return both + err


def _tier_label(s: Suite) -> str:
    """``easy`` of ``pointsface-free-easy``; ``hard`` of ``pointsface-free-hard-rendered``; ``occluded
    (uncertified)`` of an occluded suite without certificates (:attr:`Suite.certified`)."""
    parts = s.name.split("-")
    label = parts[-2] if s.tier_name == "rendered" and len(parts) > 1 else s.tier_name
    return f"{label} (uncertified)" if s.certified is False else label


def summary_markdown(board: Board) -> str:
    """The headline: one table per robot (and one for rendered features), rows policies, columns suites, cells
    ``success % / precise success % (median final pose error)``; every number is the per-suite tables'."""
    groups: dict[str, list[SuiteRun]] = {}
    for r in board.runs:
        if r.suite.tier_name == "rendered":
            key = "rendered features, free camera"
        else:
            key = "free camera" if r.suite.robot == "free" else "Panda arm"
        groups.setdefault(key, []).append(r)
    lines = ["Success % / precise success % (a success ending within 5 mm and 1° of the goal pose), then the "
             "median final pose error (camera-centre distance / rotation to the goal pose), "
             f"from `{board.command}`. A `-` is a policy that does not apply (or did not run)."]
    order = {t: i for i, t in enumerate(TIERS)}
    for key in sorted(groups, key=lambda k: ("rendered" in k, "Panda" in k)):
        runs = sorted(groups[key], key=lambda r: (list(_ENV_SHORT).index(r.suite.env_id)
                                                  if r.suite.env_id in _ENV_SHORT else 9,
                                                  order.get(r.suite.tier_name, 9), r.suite.name))
        policies: list[str] = []
        for r in runs:
            policies += [display_name(x) for x in r.results if display_name(x) not in policies]
        head = [f"{_ENV_SHORT.get(r.suite.env_id, r.suite.env_id)} {_tier_label(r.suite)}" for r in runs]
        lines += ["", f"**{key}**", "", "| policy | " + " | ".join(head) + " |", "|---|" + "---:|" * len(runs)]
        for pol in policies:
            cells = []
            for r in runs:
                hit = [x for x in r.results if display_name(x) == pol]
                cells.append(_cell(hit[0]["summary"]) if hit else "-")
            lines.append(f"| {pol} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_readme_block(path: Path, text: str, start: str = README_START, end: str = README_END) -> None:
    """Replace the README's block between ``start`` and ``end`` (default the summary's markers) with ``text``
    (atomic)."""
    page = path.read_text()
    i, j = page.find(start), page.find(end)
    if i < 0 or j < i:
        raise ValueError(f"{path} has no {start} ... {end} block for the leaderboard")
    atomic_write(path, page[:i + len(start)] + "\n" + text.rstrip("\n") + "\n" + page[j:])


@register_section("summary", order=5)
def _summary(board: Board) -> str:
    return "## Summary\n\n" + summary_markdown(board)


def _suite_line(s: Suite) -> str:
    src = f"starts `{Path(s.starts).name}`" if s.starts else f"seeds {s.seed}..{s.seed + s.episodes - 1}"
    return f"`{s.env_id}` `{s.env_kwargs}`, {s.episodes} episodes ({src})"


#: every tier's start distribution and selection rule, in full (the README has one line per tier)
TIER_RULES = {
    "easy": "seeded starts (`reset(seed=1000 + k)`) from the base scenario's ranges (camera offset from the goal "
            "camera: PointsFace +-8 cm laterally, -10..+15 cm in depth, tilts up to 0.25 rad, 0.8 rad about the "
            "optical axis; CirclePoint +-6 cm, -5..+12 cm, 0.25 / 0.8 rad; ThreeSpheres +-5 cm, -5..+10 cm, "
            "0.15 / 0.6 rad), every feature 10 px inside the image (PointsFace also inside seed 000's V'). No "
            "selection.",
    "hard": "PointsFace: seeded starts anywhere in seed 000's V' (0.2-0.45 m, any rotation, uniform on SO(3)), no "
            "selection. CirclePoint / ThreeSpheres: `python3 benchmarks/select_hard_starts.py`: candidates are the "
            "seeded starts of the wide scenario `<env>-hard` in seed order; kept when seed 001's optimised straight "
            "plan is certified (g* > 0), 30 of 50 where the plan with b = 0 leaves the image and 20 where it does "
            "not, the paper's set-up first; ThreeSpheres also drops candidates where a ball hides another along the "
            "planned path (those belong to the occluded tier). The `wide` tier is the first 50 of the same "
            "candidates with no selection (so it shares many starts with the hard tier: the kept ones among its "
            "first 50).",
    "occluded": "`python3 benchmarks/select_occluded_starts.py`: one cube per scene beside the goal view's lines of "
                "sight; seeded candidate camera poses pointed at the target beyond and around the cube's shadow; "
                "kept when the start is valid, the visibility planner certifies a path from the true pose "
                "(re-checked with the env's exact tests at every dt), and IBVS ends in occlusion or success, in the "
                "pattern occlusion-success-occlusion-success-occlusion (IBVS loses the target on 60 %; the selection "
                "runs IBVS at its pinned gains, `SELECTION_IBVS`, so retuning the shipped IBVS leaves the tier as it "
                "is). Every start "
                "ships its certificate; the suite refuses to load without valid ones. Panda occluded suites: seeded "
                "starts in the same scene, uncertified.",
    "wide": "the first 50 seeded starts of the wide scenarios `circlepoint-hard` / `threespheres-hard` (circle or "
            "balls anywhere in the image at 0.15-0.45 m, rotations up to 70 deg), no selection: the numbers beside "
            "the hard tier's that no selection shaped.",
    "robust": "the easy starts (same seeds) under calibration error (fx, fy, cx, cy each off by up to 3 %), one step "
              "of action latency, 0.5 px feature noise and 2 % detection dropout (a lost block keeps its last "
              "value), each drawn per episode from the episode's seed (`vs_gym.wrappers`). The analytic policies "
              "run with their robust-tier gains where tuned (`vs-gym tune --tier robust` on the tuning seeds under "
              "the same gaps, with the settle gain schedule of docs/conventions.md in the grid), else their plain "
              "ones; `zoo:ALGO` with its `<algo>-robust.json` where shipped.",
    "rendered": "the easy and hard starts with features measured from the rendered image (OpenCV); free camera.",
}


@register_section("tier-rules", order=7)
def _tier_rules(board: Board) -> str:
    tiers = [t for t in TIERS if any(r.suite.tier_name == t for r in board.runs)]
    lines = ["## Tier rules", "", "How each tier's starts are drawn or selected (the commands regenerate them).", ""]
    lines += [f"* **{t}**: {TIER_RULES[t]}" for t in tiers if t in TIER_RULES]
    return "\n".join(lines)


@register_section("success-set", order=8)
def _success_set(board: Board) -> str:
    ids = sorted({r.suite.env_id for r in board.runs if r.suite.env_id in _ENV_SHORT},
                 key=list(_ENV_SHORT).index)
    lines = ["## How far from the goal pose a success may end", "",
             "The largest camera pose error inside the 2 px success set, along the two weakest image directions at "
             "the goal, both signs (`vs_gym.success_set.success_set_size`, free camera): a success (v2, settled) "
             "may end this far from the goal pose, which is why the tables also give `precise success %` (final "
             "pose error <= 5 mm and <= 1 deg).", "", "| env | largest pose error inside the success set |",
             "|---|---|"]
    for env_id in ids:
        mm, deg = success_set_size(env_id)
        lines.append(f"| {_ENV_SHORT[env_id]} | {mm:.1f} mm / {deg:.2f} deg |")
    return "\n".join(lines)


@register_section("headline", order=10)
def _headline(board: Board) -> str:
    lines = ["## Results by tier", "", COLUMN_NOTE]
    import matplotlib

    matplotlib.use("Agg")
    for tier, runs in board.by_tier():
        lines += ["", f"### {tier}"]
        for r in runs:
            lines += ["", f"#### {r.suite.name}", "", f"{_suite_line(r.suite)}; wall clock {r.wall_s:.1f} s.", ""]
            if r.results:
                lines += table_rows(r.results)
                name = f"{policy_label(r.suite.name)}-success.png"
                board.figures_dir.mkdir(parents=True, exist_ok=True)
                plot_success(r.results, board.figures_dir / name, r.suite.name)
                lines += ["", f"![{r.suite.name} outcomes]({board.figure_link(name)})"]
            else:
                lines.append("No applicable policy.")
            if r.skipped:
                lines += ["", "Not run: " + "; ".join(f"`{k}` ({v})" for k, v in r.skipped.items()) + "."]
    return "\n".join(lines)


#: the README block of the learning curves (rewritten by ``--readme`` when the README has it)
CURVES_START, CURVES_END = "<!-- leaderboard:curves:start -->", "<!-- leaderboard:curves:end -->"
CURVES_FIGURE = "learning-curves.png"


def curves_markdown(board: Board, readme_dir: Path | None = None) -> str | None:
    """The learning curves of ``board.curves``: the figure (success vs env steps, mean and 95 % bootstrap band over
    runs) and the aggregate table (IQM of the final validation success over runs, stratified-bootstrap 95 % CI,
    rliable). Links relative to the page; with ``readme_dir`` (the README's block) relative to it, the figure and a
    link to the page's table only. None without a CSV."""
    if board.curves is None:
        return None

    rows = read_csv(board.curves)
    if not rows:
        return None
    fig = board.figures_dir / CURVES_FIGURE
    if not fig.is_file():
        plot(rows, fig)
    link = board.figure_link(CURVES_FIGURE) if readme_dir is None else \
        os.path.relpath(fig, readme_dir).replace(os.sep, "/")
    episodes = " or ".join(str(e) for e in sorted({int(r["episodes"]) for r in rows}))
    text = (f"Validation success (the success test of the run's task version; the same {episodes} validation "
            "starts at every evaluation of a run, seeds of `agents/seeds.py`'s validation range or the tier's "
            f"validation pool, never a suite's) against environment steps (imitation runs: teacher samples), from "
            f"`{board.curves.as_posix()}` (written by `python -m agents.learn.curves collect RUN ...`; figure and "
            "table also by `python3 benchmarks/plot_learning_curves.py`). Band: 95 % bootstrap interval over runs.")
    if readme_dir is not None:
        page = os.path.relpath(board.out / PAGE, readme_dir).replace(os.sep, "/")
        return "\n".join([text, "", f"![learning curves]({link})", "",
                          f"The IQM per env x tier with its 95 % interval: [{page}]({page}#learning-curves)."])
    lines = [text, "", f"![learning curves]({link})", "",
             "Final validation success over runs: interquartile mean (IQM) with a stratified-bootstrap 95 % "
             "confidence interval (rliable, 2000 resamples).", ""]
    return "\n".join(lines + aggregate_markdown(aggregate(rows)))


@register_section("learning-curves", order=50)
def _learning_curves(board: Board) -> str | None:
    text = curves_markdown(board)
    return None if text is None else "## Learning curves\n\n" + text


def _backend_words(backend: Any) -> str:
    """``local``, or ``ray, N workers`` (``Ray's CPUs`` when unset), with the cluster address where one was given."""
    if backend is None or backend.name == "local":
        return "local"
    workers = "Ray's CPUs" if backend.workers is None else f"{backend.workers} worker{'s' * (backend.workers != 1)}"
    return f"{backend.name}, {workers}" + (f", cluster {backend.address}" if backend.address else "")


@register_section("wall-clock", order=90)
def _wall_clock(board: Board) -> str:
    m, sec = divmod(round(board.wall_s), 60)
    lines = ["## Wall clock", "",
             f"The command above: {m} min {sec} s of wall clock in all (backend: {board.backend}). "
             "A suite's figure is its own run " + ("(its applicability check plus its tasks' seconds, summed over "
                                                  "the workers)" if board.backend != "local" else "(wall clock)")
             + ".", "", "| suite | policies | episodes | wall clock s |", "|---|---:|---:|---:|"]
    for r in board.runs:
        lines.append(f"| {r.suite.name} | {len(r.results)} | {r.suite.episodes} | {r.wall_s:.1f} |")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------- CLI
def _split(items: list[str] | None) -> list[str] | None:
    if not items:
        return None
    return [x.strip() for it in items for x in it.split(",") if x.strip()]


def add_parser(subparsers: Any, guard: Callable[..., int]) -> None:
    p = subparsers.add_parser(
        "leaderboard", help="rerun the suites with every applicable policy; write OUT/leaderboard.md (--out)",
        description="Rerun the shipped suites (or --suites) with every applicable policy (or --policies) and write "
                    "<out>/leaderboard.md and <out>/figures/leaderboard/; prints the page.")
    p.add_argument("--suites", nargs="+", default=None, metavar="SUITE",
                   help="suite names or YAML paths (space or comma separated; default: every shipped suite)")
    p.add_argument("--policies", nargs="+", default=None, metavar="POLICY",
                   help="baseline names, zoo:ALGO, PATH.zip or PATH.json (default: every baseline and shipped zoo "
                        "agent)")
    p.add_argument("--episodes", type=int, default=None, help="run each suite's first N starts (default: all)")
    p.add_argument("--out", default="results/leaderboard",
                   help="folder of leaderboard.md and figures/leaderboard/ (default results/leaderboard; the "
                        "project's page is written with --out docs)")
    p.add_argument("--json", default=None, metavar="PATH", help="also write every result (episodes included)")
    p.add_argument("--readme", default=None, metavar="PATH",
                   help="also rewrite the summary block of this README (between leaderboard:summary markers) and "
                        "its learning-curves block (leaderboard:curves markers) where it has one")
    p.add_argument("--curves", default=None, metavar="CSV",
                   help=f"learning-curve CSV of the 'Learning curves' section (default {DEFAULT_CSV} if present)")


    add_backend_arguments(p, "every (suite, policy) cell's episodes")
    p.set_defaults(func=lambda a: guard(_main, a))


def _main(a: argparse.Namespace) -> int:

    backend = backend_of(a)
    md, paths = leaderboard(_split(a.suites), _split(a.policies), a.episodes, Path(a.out),
                            None if a.json is None else Path(a.json), log=lambda m: print(m, file=sys.stderr),
                            readme=a.readme, backend=backend, curves=a.curves)
    print(md)
    print("wrote " + ", ".join(str(p) for p in paths.values()), file=sys.stderr)
    return 0
