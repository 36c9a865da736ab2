"""``vs-gym leaderboard``: one command writes the page, its figures and the JSON; reruns give the same numbers."""

from __future__ import annotations

import json
import re

import pytest

from agents import cli
from agents.bench import leaderboard
from agents.bench.compare import COLUMNS, TIMING_KEYS
from agents.bench.leaderboard import SECTIONS, Board, register_section
from agents.bench.metrics import EPISODE_TIMING_FIELDS

SUITES = ["pointsface-free-easy", "circlepoint-free-easy"]
TIMING_COLS = [i for i, (_, k, _) in enumerate(COLUMNS) if k in TIMING_KEYS]


def tables(md: str) -> list[list[str]]:
    """Table rows without the timing cells; wall-clock rows dropped."""
    rows = []
    for ln in md.splitlines():
        if ln.startswith("| ") and not ln.startswith("| policy") and not ln.startswith("| suite"):
            cells = [c.strip() for c in ln.strip().strip("|").split("|")]
            if len(cells) == len(COLUMNS) + 1:
                rows.append([c for i, c in enumerate(cells[1:]) if i not in TIMING_COLS] + [cells[0]])
    return rows


def no_timing(body):
    for s in body["suites"]:
        s.pop("wall_clock_s")
        for r in s["results"]:
            for k in TIMING_KEYS:
                r["summary"].pop(k)
            for e in r["episodes"]:
                for k in EPISODE_TIMING_FIELDS:
                    e.pop(k)
    return {k: v for k, v in body.items() if k not in ("date", "machine")}


@pytest.fixture(scope="module")
def board_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("lb")
    args = ["leaderboard", "--suites", *SUITES, "--policies", "ibvs,planned-ibvs", "zoo:td3", "--episodes", "3",
            "--out", str(tmp / "docs"), "--json", str(tmp / "all.json")]
    return tmp, args


def test_leaderboard_writes_page_figures_json_and_prints_the_page(board_run, capsys):
    tmp, args = board_run
    assert cli.main(args) == 0
    out = capsys.readouterr().out
    page = (tmp / "docs" / "leaderboard.md").read_text()
    assert out.strip() == page.strip()
    assert "`vs-gym leaderboard --suites pointsface-free-easy circlepoint-free-easy " \
           "--policies ibvs planned-ibvs zoo:td3 " \
           "--episodes 3" in page
    assert re.search(r"on \d{4}-\d\d-\d\d \d\d:\d\d UTC", page) and "Machine: " in page
    assert "### easy" in page and "#### pointsface-free-easy" in page and "#### circlepoint-free-easy" in page
    assert "wall clock" in page
    # the command's own wall clock and how its episodes ran, not only the per-suite figures
    assert re.search(r"The command above: \d+ min \d+ s of wall clock in all \(backend: local\)", page)
    for title, _, _ in COLUMNS:
        assert title in page
    # planned IBVS handles circles, not points; td3 is shipped for PointsFace only: both listed as not run
    assert re.search(r"Not run: .*`planned-ibvs` \(supports circle/spheres targets, not points\)", page)
    assert "`zoo:td3` (no shipped agent for vs_gym/CirclePoint-v2 with robot=free)" in page
    rows = tables(page)
    # circlepoint first (sorted), then pointsface, where the shipped td3 agent runs
    # the shipped agents were trained on the v1 task: every table says so
    assert [r[-1] for r in rows] == ["ibvs", "planned-ibvs", "ibvs", "zoo:td3 (trained on v1)"]
    for s in SUITES:
        fig = tmp / "docs" / "figures" / "leaderboard" / f"{s}-success.png"
        assert fig.is_file() and f"figures/leaderboard/{s}-success.png" in page
    body = json.loads((tmp / "all.json").read_text())
    assert [s["suite"]["name"] for s in body["suites"]] == ["circlepoint-free-easy", "pointsface-free-easy"]
    assert all(len(r["episodes"]) == 3 for s in body["suites"] for r in s["results"])
    # the page's numbers are the JSON's
    cp = body["suites"][0]["results"][0]["summary"]
    assert rows[0][0] == f"{cp['success_pct']:.1f}"


def test_rerun_gives_the_same_numbers(board_run, capsys):
    tmp, args = board_run
    first_page = (tmp / "docs" / "leaderboard.md").read_text()
    first = json.loads((tmp / "all.json").read_text())
    assert cli.main(args) == 0
    capsys.readouterr()
    assert tables((tmp / "docs" / "leaderboard.md").read_text()) == tables(first_page)
    assert no_timing(json.loads((tmp / "all.json").read_text())) == no_timing(first)


def test_sections_are_added_through_the_registry(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(leaderboard, "SECTIONS", dict(SECTIONS))

    @register_section("learning-curves", order=50)
    def curves(board: Board) -> str:
        return f"## Learning curves\n\n{len(board.runs)} suites; figures in {board.figure_link('curves.png')}"

    md, paths = leaderboard.leaderboard(["pointsface-free-easy"], ["ibvs"], 1, tmp_path / "d", log=lambda m: None)
    assert "## Learning curves\n\n1 suites; figures in figures/leaderboard/curves.png" in md
    assert md.index("## Results by tier") < md.index("## Learning curves") < md.index("## Wall clock")
    assert (tmp_path / "d" / "leaderboard.md").read_text() == md


@pytest.mark.parametrize("args, match", [
    (["--policies", "nope"], "unknown policy 'nope'"),
    (["--suites", "no-such"], "shipped suites"),
    (["--episodes", "0"], "--episodes must be a positive integer"),
])
def test_bad_leaderboard_arguments_write_nothing(tmp_path, capsys, args, match):
    out = tmp_path / "d"
    assert cli.main(["leaderboard", "--out", str(out), *args]) == 2
    assert match in capsys.readouterr().err and not out.exists()


def test_readme_block_is_rewritten_with_the_summary_and_nothing_else(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("# head\n\n<!-- leaderboard:summary:start -->\nstale\n<!-- leaderboard:summary:end -->\n\ntail\n")
    md, paths = leaderboard.leaderboard(["pointsface-free-easy", "pointsface-free-hard"], ["ibvs", "nf"], 2,
                                        tmp_path / "docs", readme=readme, log=lambda m: None)
    text = readme.read_text()
    assert text.startswith("# head\n") and text.endswith("\ntail\n") and "stale" not in text
    block = text.split("<!-- leaderboard:summary:start -->")[1].split("<!-- leaderboard:summary:end -->")[0]
    assert "| policy | PointsFace easy | PointsFace hard |" in block and "--readme" in block
    assert block.strip().splitlines()[2:-2] == md.split("## Summary\n\n")[1].split("\n\n## ")[0].splitlines()[2:]
    bad = tmp_path / "no_block.md"
    bad.write_text("# nothing here\n")
    with pytest.raises(ValueError, match="leaderboard:summary"):
        leaderboard.leaderboard(["pointsface-free-easy"], ["ibvs"], 1, tmp_path / "d2", readme=bad, log=lambda m: None)
    assert not (tmp_path / "d2").exists()


def test_learning_curves_section_and_readme_block(tmp_path):
    pytest.importorskip("rliable")
    from agents.learn import curves

    csv = tmp_path / "lc.csv"
    rows = [{"env_id": "vs_gym/PointsFace-v2", "robot": "free", "algo": "sac", "seed": s, "timesteps": t,
             "success_rate": v, "episodes": 20, "mean_return": -1.0, "median_final_error_px": 1.5,
             "wall_clock_s": 1.0, "run": f"r{s}"}
            for s, vals in enumerate([[0.0, 0.9], [0.1, 1.0], [0.0, 0.8]]) for t, v in zip((1000, 2000), vals)]
    curves.write_csv(rows, csv)
    readme = tmp_path / "README.md"
    readme.write_text("<!-- leaderboard:summary:start -->\n<!-- leaderboard:summary:end -->\n\n"
                      "<!-- leaderboard:curves:start -->\nstale\n<!-- leaderboard:curves:end -->\n")
    md, paths = leaderboard.leaderboard(["pointsface-free-easy"], ["ibvs"], 1, tmp_path / "docs", readme=readme,
                                        curves=csv, log=lambda m: None)
    assert "## Learning curves" in md
    assert "| vs_gym/PointsFace-v2 | free | easy | sac | 3 | 2,000 | 90, 100, 80 | 90 |" in md
    assert "--curves" in md.split("\n")[4]  # the command that made the page names the CSV
    assert (tmp_path / "docs" / "figures" / "leaderboard" / "learning-curves.png").is_file()
    block = readme.read_text().split("<!-- leaderboard:curves:start -->")[1]
    assert "stale" not in block and "](docs/figures/leaderboard/learning-curves.png)" in block
    with pytest.raises(FileNotFoundError, match="--curves"):
        leaderboard.leaderboard(["pointsface-free-easy"], ["ibvs"], 1, tmp_path / "d2", curves=tmp_path / "none.csv",
                                log=lambda m: None)
    assert not (tmp_path / "d2").exists()
