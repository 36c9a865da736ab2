"""``vs-gym train --resume``: new target and frequencies accepted, other identities refused, a corrupt
metadata.json named, a truncated evaluations.npz survived, the wall clock counted across a ``kill -9``."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from agents.cli import main  # noqa: E402
from agents.learn import curves  # noqa: E402
from agents.learn.train import checkpoints, latest_checkpoint, train  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ENV = "vs_gym/PointsFace-v2"
TINY = {"normalize": "dict(norm_obs=True, norm_reward=False)", "gamma": 0.98, "learning_starts": 50,
        "batch_size": 32, "buffer_size": 2000, "policy_kwargs": "dict(net_arch=[16])"}
RUN = {"eval_freq": 100, "eval_episodes": 1, "save_freq": 100, "progress_bar": False}


def tiny(tmp_path: Path, **extra) -> Path:
    path = tmp_path / f"sac-tiny{len(extra)}.yaml"
    path.write_text(yaml.safe_dump({ENV: {**TINY, **extra}}))
    return path


def history(out: Path) -> list[int]:
    return [int(t) for t in np.load(out / "eval" / "evaluations.npz")["timesteps"]]


def snapshot(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}


@pytest.fixture
def run100(tmp_path):
    cfg, out = tiny(tmp_path), tmp_path / "run"
    train("sac", ENV, n_timesteps=100, config=cfg, out=out, **RUN)
    return cfg, out


# ---------------------------------------------------------------------------------------------- settings
def test_resume_accepts_a_new_target_and_frequencies(run100):
    cfg, out = run100
    train("sac", ENV, n_timesteps=200, out=out, resume=True, progress_bar=False, save_freq=50, eval_freq=50,
          config=cfg)
    assert [n for _, n in checkpoints(out)] == [200, 150, 100]
    assert history(out) == [100, 150, 200]
    saved = yaml.safe_load((out / "config.yaml").read_text())
    assert saved["hyperparams"]["n_timesteps"] == 200
    assert saved["run"]["save_freq"] == 50 and saved["run"]["eval_freq"] == 50


def test_resume_refuses_only_another_algo_env_config_or_env_kwargs_and_writes_nothing(run100, tmp_path):
    cfg, out = run100
    before = snapshot(out)
    refusals = [
        ({"algo": "td3"}, "holds a sac run on vs_gym/PointsFace-v2, not td3"),
        ({"env_id": "vs_gym/CirclePoint-v2"}, "not sac on vs_gym/CirclePoint-v2"),
        ({"config": tiny(tmp_path, gamma=0.9)}, r"gamma: 0\.98 \(run\) vs 0\.9 \(now\)"),
        ({"env_kwargs": {"feature_noise_px": 1.0}}, r"feature_noise_px: '<unset>' \(run\) vs 1\.0 \(now\)"),
        ({"n_timesteps": 50}, r"-n/--n-timesteps 50 is below the 100 steps the run has already trained"),
        ({"n_timesteps": 0}, r"-n/--n-timesteps must be an integer >= 1, got 0"),
        ({"save_freq": -1}, r"--save-freq must be an integer >= 1, got -1"),
    ]
    for kw, match in refusals:
        args = {"algo": "sac", "env_id": ENV, "n_timesteps": 200, "out": out, "resume": True, **RUN, **kw}
        with pytest.raises(ValueError, match=match):
            train(args.pop("algo"), args.pop("env_id"), **args)
        assert snapshot(out) == before, kw


def test_corrupt_metadata_on_resume_is_one_line_naming_the_file(run100, capsys):
    _, out = run100
    meta = out / "metadata.json"
    meta.write_text('{"wall_clock_s": 1.0, "timeste')
    args = ["train", "--algo", "sac", "--env", ENV, "--out", str(out), "--resume", "-n", "200", "--no-progress"]
    assert main(args) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip() and not line.startswith("robot:")]
    assert len(err) == 1 and str(meta) in err[0] and "corrupt" in err[0] and "Traceback" not in err[0]
    assert latest_checkpoint(out)[1] == 100  # nothing trained
    meta.write_text('{"wall_clock_s": "soon"}')  # valid JSON, but not a clock
    with pytest.raises(ValueError, match=f"{meta}.* is corrupt"):
        train("sac", ENV, n_timesteps=200, out=out, resume=True, **RUN)


# ---------------------------------------------------------------------------------------------- evaluations.npz
def test_truncated_evaluations_do_not_prevent_resume_and_the_history_stays_readable(tmp_path, capsys):
    out = tmp_path / "run"
    train("sac", ENV, n_timesteps=200, config=tiny(tmp_path), out=out, **RUN)
    npz = out / "eval" / "evaluations.npz"
    npz.write_bytes(npz.read_bytes()[: npz.stat().st_size // 2])  # a kill while SB3 wrote it in place
    train("sac", ENV, n_timesteps=300, out=out, resume=True, **RUN)
    err = capsys.readouterr().err
    (line,) = [x for x in err.splitlines() if "evaluations.npz" in x]
    assert line.startswith("warning: ") and "unreadable" in line and "curve.csv" in line
    assert (out / "eval" / "evaluations.unreadable.npz").is_file()
    assert history(out) == [300]  # the resumed run's evaluations, readable
    assert [r["timesteps"] for r in curves.run_rows(out)] == [100, 200, 300]  # the whole history
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["timesteps"] == 300 and meta["resumed_from"] == 200 and not meta["interrupted"]


def test_evaluations_npz_is_replaced_atomically(tmp_path, monkeypatch):
    """A crash while the evaluations are written leaves the previous complete file, not a truncated one."""
    out = tmp_path / "run"
    real, calls = np.savez, []

    def dies_on_the_second(file, *args, **kwargs):
        calls.append(file)
        if len(calls) == 2:  # numpy's naming: ".npz" appended where missing
            Path(str(file) if str(file).endswith(".npz") else f"{file}.npz").write_bytes(b"PK\x03\x04half")
            raise OSError("disk full")
        return real(file, *args, **kwargs)

    monkeypatch.setattr(np, "savez", dies_on_the_second)
    with pytest.raises(OSError, match="disk full"):
        train("sac", ENV, n_timesteps=300, config=tiny(tmp_path), out=out, **RUN)
    assert history(out) == [100]


# ---------------------------------------------------------------------------------------------- kill -9
def test_wall_clock_counts_the_session_killed_with_sigkill(tmp_path):
    cfg, out = tiny(tmp_path), tmp_path / "run"
    code = "import sys; from agents.cli import main; sys.exit(main(sys.argv[1:]))"
    cmd = [sys.executable, "-c", code, "train", "--algo", "sac", "--env", ENV, "--config", str(cfg), "--out",
           str(out), "-n", "1000000", "--eval-freq", "100", "--eval-episodes", "1", "--save-freq", "100",
           "--vec", "dummy", "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        deadline = time.time() + 120
        while not (out / "checkpoints" / "ckpt_200_steps.zip").is_file():
            assert proc.poll() is None, proc.communicate()
            assert time.time() < deadline, "training never reached 200 steps"
            time.sleep(0.1)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == -signal.SIGKILL
    curve = out / "eval" / "curve.csv"
    text = curve.read_text()
    curve.write_text(text[: text.rfind("\n") + 1])
    before = {r["timesteps"]: r["wall_clock_s"] for r in curves.run_rows(out)}
    with open(curve, "a") as f:  # a row cut short by the kill
        f.write(f"{ENV},free,sac,0,10")
    steps = latest_checkpoint(out)[1]
    assert steps >= 200 and before[200] > 0
    killed = json.loads((out / "metadata.json").read_text())  # written at each checkpoint, before it
    # the curve rounds its clock to 0.01 s, the checkpoint's to 0.001 s: compare within the curve's rounding
    assert killed["interrupted"] and killed["checkpoint_wall_clock_s"][str(steps)] >= before[200] - 0.005
    train("sac", ENV, n_timesteps=steps + 100, out=out, resume=True, **RUN)
    rows = curves.run_rows(out)
    walls = [r["wall_clock_s"] for r in rows]
    assert [r["timesteps"] for r in rows][-1] == steps + 100
    assert walls == sorted(walls) and walls[-1] > before[200]  # the clock goes on from the killed session
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["sessions"] == 2 and meta["resumed_from"] == steps and not meta["interrupted"]
    assert meta["wall_clock_s"] > killed["checkpoint_wall_clock_s"][str(steps)]
    assert meta["wall_clock_total_s"] >= meta["wall_clock_s"]
