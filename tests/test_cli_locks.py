"""Results are written under a lock (``out/.<label>.lock``, never ``*.json``): two writers of one ``--out`` label
cannot both succeed, and the JSON and CSV of a label always come from one writer."""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from agents.bench.episodes import evaluate_policy
from agents.bench.results import ResultLockedError, lock_path, result_lock, write_result
from agents.bench.suites import make_suite
from agents.cli import main

fcntl = pytest.importorskip("fcntl")
ENV = "vs_gym/PointsFace-v2"
ROOT = Path(__file__).resolve().parents[1]


def _hold(path: Path) -> int:
    """Take the lock as another writer would (its own open file, as another process has)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    os.write(fd, b"pid 12345 on elsewhere\n")
    return fd


def test_the_lock_file_is_not_json() -> None:
    p = lock_path(Path("out"), "ibvs")
    assert p == Path("out/.ibvs.lock") and p.suffix != ".json"


def test_evaluate_is_refused_while_another_writer_holds_the_label(tmp_path, capsys) -> None:
    out = tmp_path / "e"
    fd = _hold(lock_path(out, "ibvs"))
    try:
        assert main(["evaluate", "--env", ENV, "--policy", "ibvs", "--episodes", "1", "--out", str(out)]) == 2
    finally:
        os.close(fd)
    err = [ln for ln in capsys.readouterr().err.strip().splitlines() if not ln.startswith("robot:")]
    assert len(err) == 1 and "another writer" in err[0] and "pid 12345" in err[0]
    assert sorted(p.name for p in out.iterdir()) == [".ibvs.lock"], "the refused run wrote nothing"


def test_a_lock_file_left_by_a_dead_writer_is_taken_and_removed(tmp_path) -> None:
    out = tmp_path / "e"
    out.mkdir()
    lock_path(out, "ibvs").write_text("pid 1 on a machine that was killed\n")  # kill -9: file left, no lock held
    assert main(["evaluate", "--env", ENV, "--policy", "ibvs", "--episodes", "1", "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["ibvs.csv", "ibvs.json"]


def test_write_result_checks_and_writes_under_the_lock(tmp_path) -> None:
    result = evaluate_policy(make_suite(ENV, 1), "ibvs")
    fd = _hold(lock_path(tmp_path, "ibvs"))
    try:
        with pytest.raises(ResultLockedError, match="another writer"):
            write_result(result, tmp_path, "ibvs")
    finally:
        os.close(fd)
    assert not (tmp_path / "ibvs.json").exists() and not (tmp_path / "ibvs.csv").exists()
    with result_lock(tmp_path, "ibvs"):  # re-entrant in the process that holds it
        write_result(result, tmp_path, "ibvs", overwrite=False)
        with pytest.raises(FileExistsError, match="--overwrite"):
            write_result(result, tmp_path, "ibvs", overwrite=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ibvs.csv", "ibvs.json"]


def test_a_refused_lock_leaves_no_folder(tmp_path) -> None:
    out = tmp_path / "a" / "b"
    with pytest.raises(RuntimeError), result_lock(out, "x"):
        assert out.is_dir()
        raise RuntimeError("the run failed")
    assert not (tmp_path / "a").exists()


def test_compare_is_refused_while_an_evaluate_writes_one_of_its_labels(tmp_path, capsys) -> None:
    out = tmp_path / "cmp"
    fd = _hold(lock_path(out, "pbvs"))
    try:
        args = ["compare", "--suite", "pointsface-free-easy", "--policies", "ibvs", "pbvs", "--episodes", "1",
                "--out", str(out), "--overwrite"]
        assert main(args) == 2
    finally:
        os.close(fd)
    assert "another writer" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == [".pbvs.lock"]


def test_two_concurrent_evaluate_writers_cannot_both_succeed(tmp_path) -> None:
    out = tmp_path / "e"
    cmd = [sys.executable, "-m", "agents.cli", "evaluate", "--env", ENV, "--policy", "ibvs", "--episodes", "3",
           "--out", str(out)]
    procs = []
    for seed in ("1000", "2000"):  # different starts: the files tell which writer wrote them
        procs.append(subprocess.Popen([*cmd, "--seed", seed], cwd=ROOT, stdout=subprocess.PIPE,
                                      stderr=subprocess.PIPE, text=True))
        time.sleep(0.05)
    outs = [(p.wait(timeout=300), *p.communicate()) for p in procs]
    codes = sorted(rc for rc, _, _ in outs)
    assert codes == [0, 2], outs
    loser_err = next(err for rc, _, err in outs if rc == 2).strip().splitlines()
    assert "Traceback" not in "".join(loser_err) and ": error: " in loser_err[-1]
    assert "another writer" in loser_err[-1] or "--overwrite" in loser_err[-1]
    body = json.loads((out / "ibvs.json").read_text())
    with open(out / "ibvs.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["seed"]) for r in rows] == [e["seed"] for e in body["episodes"]], "JSON and CSV of one writer"
    assert sorted(p.name for p in out.iterdir()) == ["ibvs.csv", "ibvs.json"]
