"""``--backend ray``: the same JSON as ``--backend local`` (timing aside) for evaluate, compare, leaderboard and
sweep, one thread per worker, clear errors within seconds. One local Ray (2 CPUs) for the whole module."""

from __future__ import annotations

import json
import socket
import time
from pathlib import Path

import pytest

from agents.bench.compare import TIMING_KEYS
from agents.bench.metrics import EPISODE_TIMING_FIELDS

ray = pytest.importorskip("ray")
pytest.importorskip("stable_baselines3")

from agents import cli  # noqa: E402
from agents.bench import backends  # noqa: E402
from agents.bench.backends import BackendSpec, check_backend, run_tasks  # noqa: E402

RAY = ["--backend", "ray", "--workers", "2"]
TIMING = {*EPISODE_TIMING_FIELDS, *TIMING_KEYS, "wall_clock_s", "date"}


@pytest.fixture(scope="module", autouse=True)
def local_ray():
    started = backends.init_ray(BackendSpec("ray", 2))
    yield
    if started:
        ray.shutdown()


def untimed(x):
    """``x`` without its timing fields (the measured compute time and wall clock)."""
    if isinstance(x, dict):
        return {k: untimed(v) for k, v in x.items() if k not in TIMING}
    if isinstance(x, list):
        return [untimed(v) for v in x]
    return x


def closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_evaluate_ray_writes_the_local_json(tmp_path, capsys):
    base = ["evaluate", "--suite", "pointsface-free-easy", "--policy", "zoo:sac", "--episodes", "3"]
    assert cli.main([*base, "--out", str(tmp_path / "local")]) == 0
    assert cli.main([*base, "--out", str(tmp_path / "ray"), *RAY]) == 0
    a, b = (json.loads((tmp_path / d / "zoo_sac.json").read_text()) for d in ("local", "ray"))
    assert [e["episode"] for e in b["episodes"]] == [0, 1, 2]
    assert untimed(a) == untimed(b)
    assert list(a) == list(b) and list(a["summary"]) == list(b["summary"])  # same keys, same order


def test_compare_and_leaderboard_ray_match_local(tmp_path, capsys):
    cmp = ["compare", "--suite", "circlepoint-free-easy", "--policies", "ibvs,pbvs", "--episodes", "3"]
    assert cli.main([*cmp, "--out", str(tmp_path / "c-local")]) == 0
    assert cli.main([*cmp, "--out", str(tmp_path / "c-ray"), *RAY]) == 0
    for name in ("leaderboard.json", "ibvs.json", "pbvs.json"):
        a, b = (json.loads((tmp_path / d / name).read_text()) for d in ("c-local", "c-ray"))
        assert untimed(a) == untimed(b), name
    lb = ["leaderboard", "--suites", "circlepoint-free-easy,threespheres-free-easy", "--policies",
          "ibvs,zoo:sac,zoo:td3", "--episodes", "2"]
    assert cli.main([*lb, "--out", str(tmp_path / "l-local"), "--json", str(tmp_path / "l-local.json")]) == 0
    assert cli.main([*lb, "--out", str(tmp_path / "l-ray"), "--json", str(tmp_path / "l-ray.json"), *RAY]) == 0
    a, b = (json.loads((tmp_path / f).read_text()) for f in ("l-local.json", "l-ray.json"))
    a["command"] = b["command"] = None  # names --out
    assert untimed(a) == untimed(b)
    assert [len(s["results"]) for s in b["suites"]] == [2, 2] and all("zoo:td3" in s["skipped"] for s in b["suites"])


def test_every_worker_runs_torch_on_one_thread():
    def probe() -> tuple[int, str, str]:
        import os

        import torch

        return torch.get_num_threads(), os.environ.get("OMP_NUM_THREADS"), os.environ.get("MKL_NUM_THREADS")

    assert run_tasks(probe, [(), ()], BackendSpec("ray", 2)) == [(1, "1", "1")] * 2


@pytest.mark.parametrize("args, match", [
    (["--backend", "dask"], "unknown --backend 'dask'"),
    (["--backend", "ray", "--workers", "0"], "--workers must be a positive integer"),
    (["--workers", "2"], "--workers needs --backend ray"),
    (["--backend", "ray", "--address", "nonsense"], "must be auto or HOST:PORT"),
])
def test_bad_backend_arguments_are_refused(tmp_path, capsys, args, match):
    out = tmp_path / "out"
    assert cli.main(["evaluate", "--suite", "pointsface-free-easy", "--policy", "ibvs", "--out", str(out),
                     *args]) == 2
    assert match in capsys.readouterr().err and not out.exists()


@pytest.mark.parametrize("command", [
    ["evaluate", "--suite", "pointsface-free-easy", "--policy", "ibvs"],
    ["compare", "--suite", "pointsface-free-easy", "--policies", "ibvs"],
    ["leaderboard", "--suites", "pointsface-free-easy", "--policies", "ibvs"],
    ["sweep", "--config", "tiny"],
])
def test_an_unreachable_address_fails_within_seconds(tmp_path, capsys, command):
    port = closed_port()
    t0 = time.perf_counter()
    rc = cli.main([*command, "--out", str(tmp_path / "o"), "--backend", "ray", "--address", f"127.0.0.1:{port}"])
    assert rc == 2 and time.perf_counter() - t0 < 10
    err = capsys.readouterr().err
    assert f"cannot reach a Ray cluster at 127.0.0.1:{port}" in err
    assert not (tmp_path / "o").exists()


def test_address_auto_without_a_cluster(monkeypatch):
    monkeypatch.setattr(backends, "_ray_current_cluster", lambda: None)
    with pytest.raises(ValueError, match="no running Ray cluster"):
        check_backend("ray", 2, "auto")


def test_sweep_on_ray_matches_local_names_and_skips_on_rerun(tmp_path, capsys):
    out = tmp_path / "sw"
    assert cli.main(["sweep", "--config", "tiny", "--out", str(out), *RAY]) == 0
    summary = json.loads((out / "summary.json").read_text())
    rows = summary["rows"]
    assert [r["status"] for r in rows] == ["trained"] * 4
    assert [r["trial"] for r in rows] == [t["name"] for t in summary["trials"]]
    for r in rows:
        assert (out / r["trial"] / "model.zip").is_file() and r["success_rate"] is not None
    capsys.readouterr()
    assert cli.main(["sweep", "--config", "tiny", "--out", str(out), *RAY]) == 0
    assert [r["status"] for r in json.loads((out / "summary.json").read_text())["rows"]] == ["skipped (done)"] * 4
    assert "| trial | status | final success rate | wall clock s |" in capsys.readouterr().out


def test_shipped_sweeps_are_in_the_package():
    from agents.bench.sweep import SWEEP_DIR, available_sweeps, load_sweep

    assert {"tiny", "sac-pointsface-free"} <= set(available_sweeps())
    assert Path(SWEEP_DIR).resolve() == (Path(__file__).resolve().parents[1] / "agents" / "sweeps")
    assert [t.seed for t in load_sweep("sac-pointsface-free").trials] == [0, 1, 2]
