"""A lost Ray worker is retried (``max_retries``); a task still failing (its worker lost again and again, or an
exception, which is not retried) does not lose the others: :class:`TasksFailed` keeps their results and names it.
The local backend behaves the same. One local Ray (2 CPUs) for the whole module."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

from agents.bench import backends
from agents.bench.backends import MAX_RETRIES, BackendSpec, Cell, TasksFailed, evaluate_cells, run_tasks

RAY = BackendSpec("ray", 2)


@pytest.fixture(scope="module")
def local_ray():
    ray = pytest.importorskip("ray")
    from ray import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # a Ray worker cannot import this test module
    started = backends.init_ray(RAY)
    yield
    if started:
        ray.shutdown()


def crash_once(marker: str, x: int) -> int:
    """``10 x``; task 1's worker dies the first time it runs (``marker`` says whether it did)."""
    if x == 1 and not os.path.exists(marker):
        Path(marker).write_text("crashed")
        os._exit(1)
    return 10 * x


def always_crash(tries: str, x: int) -> int:
    """``10 x``; task 1's worker dies every time (each try counted in ``tries``)."""
    if x == 1:
        with open(tries, "a") as f:
            f.write("x")
        os._exit(1)
    return 10 * x


def raise_value_error(marker: str, x: int) -> int:
    """``10 x``; task 1 raises ValueError (each call counted in ``marker``)."""
    if x == 1:
        with open(marker, "a") as f:
            f.write("x")
        raise ValueError("bad input 1")
    return 10 * x


def test_a_lost_worker_is_retried_and_the_run_completes(tmp_path, local_ray):
    marker = tmp_path / "crashed"
    assert run_tasks(crash_once, [(str(marker), x) for x in range(3)], RAY) == [0, 10, 20]
    assert marker.read_text() == "crashed"  # task 1's worker did die once
    assert run_tasks(crash_once, [(str(marker), x) for x in range(3)]) == [0, 10, 20]  # what local gives


def test_a_worker_lost_on_every_try_fails_and_the_others_are_kept(tmp_path, local_ray):
    tries = tmp_path / "tries"
    seen = []
    with pytest.raises(TasksFailed) as info:
        run_tasks(always_crash, [(str(tries), x) for x in range(3)], RAY, names=["a", "b", "c"],
                  on_done=lambda i, r: seen.append((i, r)))
    e = info.value
    assert e.names == ["a", "b", "c"] and e.results == [0, None, 20] and e.done == {"a": 0, "c": 20}
    assert list(e.failed) == ["b"] and e.lost == ["b"] and "worker lost" in e.failed["b"]
    assert "WorkerCrashedError" in e.failed["b"] and "\n" not in str(e) and "b: worker lost" in str(e)
    assert sorted(seen) == [(0, 0), (2, 20)]
    assert tries.read_text() == "x" * (MAX_RETRIES + 1)  # the first try and every retry


@pytest.mark.parametrize("backend", ["local", "ray"])
def test_an_exception_is_not_retried_and_is_named(tmp_path, local_ray, backend):
    marker = tmp_path / "calls"
    with pytest.raises(TasksFailed) as info:
        run_tasks(raise_value_error, [(str(marker), x) for x in range(3)], BackendSpec(backend, 2 if backend == "ray"
                                                                                      else None))
    e = info.value
    assert e.results == [0, None, 20] and list(e.done) == ["raise_value_error[0]", "raise_value_error[2]"]
    assert e.failed == {"raise_value_error[1]": "ValueError: bad input 1"} and e.lost == []
    assert isinstance(e.errors["raise_value_error[1]"], ValueError) and isinstance(e.__cause__, ValueError)
    assert marker.read_text() == "x"  # one call: an exception is a real failure, not retried


def test_a_complete_run_returns_what_it_always_did(local_ray):
    assert run_tasks(lambda x: x + 1, [(1,), (2,)], RAY) == [2, 3]
    assert run_tasks(lambda x: x + 1, [(1,), (2,)]) == [2, 3]


class _KillOnLoad:
    """Kills the process that unpickles it (a Ray worker receiving it as an argument): a worker lost every try."""

    def __reduce__(self):
        return os._exit, (1,)


def _suite():
    from agents.bench.suites import load_suite, with_episodes

    return with_episodes(load_suite("pointsface-free-easy"), 1)  # one chunk a cell


@pytest.mark.parametrize("backend", ["local", "ray"])
def test_evaluate_cells_keeps_the_finished_cells(local_ray, backend):
    suite = _suite()
    spec = BackendSpec(backend, 2 if backend == "ray" else None)
    cells = [Cell(suite, "ibvs"), Cell(suite, "nope")]
    if backend == "ray":
        cells.append(Cell(suite, "pbvs", policy_kwargs={"x": _KillOnLoad()}))
    with pytest.raises(TasksFailed) as info:
        evaluate_cells(cells, spec)
    e = info.value
    ok = evaluate_cells([Cell(suite, "ibvs")])[0][0]  # local: the same episodes
    assert list(e.done) == ["pointsface-free-easy:ibvs"] and e.results[1:] == [None] * (len(cells) - 1)
    assert e.done["pointsface-free-easy:ibvs"] is e.results[0]
    assert [x["success"] for x in e.results[0]["episodes"]] == [x["success"] for x in ok["episodes"]]
    assert e.seconds[0] > 0 and e.seconds[1:] == [None] * (len(cells) - 1)
    assert "unknown policy 'nope'" in e.failed["pointsface-free-easy:nope"]
    if backend == "ray":
        assert e.lost == ["pointsface-free-easy:pbvs"] and "worker lost" in e.failed["pointsface-free-easy:pbvs"]


def test_a_sweep_that_loses_a_trial_writes_the_others_and_names_it(tmp_path, capsys, monkeypatch):
    pytest.importorskip("stable_baselines3")
    import yaml

    from agents import cli
    from agents.bench import sweep

    def losing_run_tasks(fn, args, backend=None, num_cpus=None, on_done=None, names=None, reraise=()):
        """The local run, but task 1's worker lost for good (what Ray reports after the retries)."""
        results = [None if i == 1 else fn(*a) for i, a in enumerate(args)]
        raise TasksFailed(names, results, {names[1]: f"worker lost, {MAX_RETRIES} retries spent "
                                                     "(WorkerCrashedError)"}, lost=[names[1]])

    monkeypatch.setattr(sweep, "run_tasks", losing_run_tasks)  # the run_tasks the sweep imported
    data = yaml.safe_load((Path(__file__).resolve().parents[1] / "agents" / "sweeps" / "tiny.yaml").read_text())
    data.update(seed=0, grid={"gamma": [0.98, 0.99]})
    cfg = tmp_path / "sweep.yaml"
    cfg.write_text(yaml.safe_dump(data))
    out = tmp_path / "sw"
    assert cli.main(["sweep", "--config", str(cfg), "--out", str(out)]) == 1
    rows = json.loads((out / "summary.json").read_text())["rows"]
    assert [r["status"] for r in rows] == ["trained", "failed"] and (out / rows[0]["trial"] / "model.zip").is_file()
    assert "worker lost" in rows[1]["error"] and (out / rows[1]["trial"] / "error.txt").is_file()
    captured = capsys.readouterr()
    assert f"| {rows[1]['trial']} | failed: worker lost" in captured.out
    named = [ln for ln in captured.err.splitlines() if ln.startswith(f"vs-gym sweep: {rows[1]['trial']}: failed: ")]
    assert len(named) == 1 and "Traceback" not in captured.err
