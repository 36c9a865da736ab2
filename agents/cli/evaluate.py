"""``vs-gym evaluate``: one policy on a seeded suite (a shipped or YAML suite, or an ad-hoc ``--env`` one)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from agents import set_torch_threads
from agents.bench.backends import Cell, add_backend_arguments, backend_of, evaluate_cells
from agents.bench.episodes import evaluate_policy
from agents.bench.results import check_no_results, result_lock, result_paths, write_result
from agents.bench.suites import ADHOC_ROBOT, Suite, load_suite, make_suite, with_episodes
from agents.cli.common import note, parse_env_kwargs, suite_robot_note, unpickling_warning, warn
from agents.learn.zoo import resolve_model_path
from agents.policyspec import PolicySpec
from agents.seeds import RANGES, SUITE

NAME = "evaluate"
#: episodes of an ``--env`` suite without ``--episodes``
ADHOC_EPISODES = 20


def register(subparsers: Any) -> argparse.ArgumentParser:
    p = subparsers.add_parser(NAME, help="evaluate one policy on a seeded suite",
                              description="Run a reference policy, a saved agent or zoo:ALGO on fixed starts.")
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--env", help=f"env id (an ad-hoc suite with --episodes/--seed/--env-kwargs; robot {ADHOC_ROBOT} "
                                 "unless --env-kwargs robot=...)")
    g.add_argument("--suite", help="suite YAML or a shipped suite's name (agents/suites/, e.g. pointsface-free-easy)")
    p.add_argument("--policy", required=True,
                   help="baseline NAME, PATH.json (a pickle-free agent), PATH.zip (unpickled: trusted files only) "
                        "or zoo:ALGO")
    p.add_argument("--episodes", type=int, default=None,
                   help=f"with --suite: run its first N starts (default: all); with --env: N seeded starts (default "
                        f"{ADHOC_EPISODES})")
    p.add_argument("--seed", type=int, default=None,
                   help=f"first seed of an --env suite: episode k resets with SEED+k (default {SUITE.start}, the "
                        f"start of the suites' evaluation seed range [{SUITE.start}, {SUITE.stop}), disjoint from "
                        f"the training seeds [{RANGES['training'].start}, {RANGES['training'].stop}); "
                        "agents/seeds.py)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="K=V",
                   help="env keyword arguments of an --env suite, values read as YAML")
    p.add_argument("--out", default=None, help="output directory (default results/<suite>/): <policy>.json, .csv")
    p.add_argument("--overwrite", action="store_true", help="replace existing <policy>.json/.csv in --out")
    p.add_argument("--threads", type=int, default=1, help="torch threads (default 1: honest per-step times)")
    add_backend_arguments(p, "chunks of episodes")
    p.add_argument("--video", default=None, metavar="DIR", help="film one episode to DIR/<policy>_ep<K>.mp4")
    p.add_argument("--video-episode", type=int, default=0, metavar="K", help="episode filmed by --video (default 0)")
    return p


def suite_of(a: argparse.Namespace) -> Suite:
    """The suite of ``--suite`` or ``--env`` (with ``--episodes``, ``--seed``, ``--env-kwargs``); notes the robot
    and seeds it chose by default."""
    if a.suite:
        if a.env_kwargs:
            raise ValueError("--env-kwargs cannot be combined with --suite (the suite fixes them)")
        if a.seed is not None:
            raise ValueError("--seed cannot be combined with --suite (the suite fixes its seeds)")
        suite = with_episodes(load_suite(a.suite), a.episodes)
        suite_robot_note(suite)
        return suite
    env_kwargs = parse_env_kwargs(a.env_kwargs)
    seed = SUITE.start if a.seed is None else a.seed
    suite = make_suite(a.env, ADHOC_EPISODES if a.episodes is None else a.episodes, seed, env_kwargs)
    if "robot" not in env_kwargs:
        note(f"robot: {suite.robot} (default for evaluate --env)")
    for r in RANGES.values():
        if r is not SUITE and r.overlaps(suite.seed, suite.episodes):
            warn(NAME, f"seeds {suite.seed}..{suite.seed + suite.episodes - 1} overlap the {r.name} seed range "
                       f"[{r.start}, {r.stop}) (agents/seeds.py); evaluation seeds are [{SUITE.start}, {SUITE.stop})")
    return suite


def run(a: argparse.Namespace) -> int:
    set_torch_threads(a.threads)
    backend = backend_of(a)
    suite = suite_of(a)
    spec = PolicySpec.parse(a.policy)  # a bad spec is refused before anything is written
    label = spec.label
    if spec.is_agent:  # the file it loads (zoo:ALGO: the suite's tier agent where one is shipped)
        print(f"{a.policy}: {resolve_model_path(spec, suite.env_id, suite.robot, suite.agent_tier)}")
    out = Path(a.out) if a.out else Path("results") / suite.name
    if out.exists() and not out.is_dir():
        raise FileExistsError(f"--out {out} exists and is not a directory")
    if a.video is not None and backend is not None and backend.name != "local":
        raise ValueError("--video films in this process: use it with --backend local")
    paths = list(result_paths(out, label))
    check_no_results(paths, a.overwrite)  # before the run, not after it
    unpickling_warning(NAME, [a.policy])
    with result_lock(out, label):  # a second writer of this label is refused now, not after its run
        check_no_results(paths, a.overwrite)
        if a.video is not None:
            result = evaluate_policy(suite, a.policy, video=a.video, video_episode=a.video_episode)
        else:
            result = evaluate_cells([Cell(suite, a.policy)], backend)[0][0]
        jpath, cpath = write_result(result, out, label, overwrite=a.overwrite)
    s = result["summary"]
    fmt = lambda v, d, u: "-" if v is None else f"{v:.{d}f} {u}"  # noqa: E731
    print(f"{a.policy} on {suite.name}: success {s['success_pct']:.1f}% ({s['episodes']} episodes), "
          f"FOV loss {s['fov_pct']:.1f}%, median final error {fmt(s['median_final_error_px'], 2, 'px')}, "
          f"median time to success {fmt(s['median_time_to_success_s'], 2, 's')}")
    print(f"wrote {jpath} and {cpath}" + (f" and {result['video']}" if "video" in result else ""))
    return 0
