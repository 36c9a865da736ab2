"""``--backend local`` (the default) needs no Ray; ``--backend ray`` without Ray is a one-line error."""

from __future__ import annotations

import json
import sys

from agents import cli
from agents.bench.backends import BackendSpec, check_backend, chunks, run_tasks


def test_local_backend_needs_no_ray(tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError
    assert check_backend() == BackendSpec("local", None, None)
    assert run_tasks(lambda x: 2 * x, [(1,), (2,)]) == [2, 4]
    out = tmp_path / "r"
    assert cli.main(["evaluate", "--suite", "pointsface-free-easy", "--policy", "ibvs", "--episodes", "2",
                     "--out", str(out), "--backend", "local"]) == 0
    assert len(json.loads((out / "ibvs.json").read_text())["episodes"]) == 2
    capsys.readouterr()
    assert cli.main(["evaluate", "--suite", "pointsface-free-easy", "--policy", "ibvs", "--out", str(tmp_path / "x"),
                     "--backend", "ray"]) == 2
    err = capsys.readouterr().err
    assert "--backend ray needs Ray: pip install -e '.[distributed]'" in err and "Traceback" not in err
    assert not (tmp_path / "x").exists()


def test_chunks_cover_the_episodes_in_order():
    assert chunks(5, 2) == [[0, 1, 2], [3, 4]]
    assert chunks(2, 8) == [[0], [1]]
    assert [i for c in chunks(50, 7) for i in c] == list(range(50))
