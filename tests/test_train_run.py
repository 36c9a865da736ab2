"""What ``vs-gym train`` says at its end (no gradient step, the final validation success, the resume hint) and
SIGTERM to the whole process group with subprocess workers (what Slurm sends)."""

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
from agents.learn.train import checkpoints, latest_checkpoint, train  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ENV = "vs_gym/PointsFace-v2"
TINY = {"normalize": "dict(norm_obs=True, norm_reward=False)", "gamma": 0.98, "learning_starts": 50,
        "batch_size": 32, "buffer_size": 2000, "policy_kwargs": "dict(net_arch=[16])"}


def tiny(tmp_path: Path, **extra) -> Path:
    path = tmp_path / "sac-tiny.yaml"
    path.write_text(yaml.safe_dump({ENV: {**TINY, **extra}}))
    return path


# ---------------------------------------------------------------------------------------------- the last lines
def test_a_run_within_learning_starts_runs_warns_once_and_ends_with_the_final_validation_success(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["train", "--algo", "sac", "--env", ENV, "--config", str(tiny(tmp_path, learning_starts=500)), "--out",
            str(out), "-n", "120", "--eval-freq", "60", "--eval-episodes", "2", "--no-progress"]
    assert main(args) == 0
    cap = capsys.readouterr()
    warned = [line for line in cap.err.splitlines() if "gradient step" in line]
    assert warned == [line for line in cap.err.splitlines() if "warning" in line]
    (line,) = warned
    assert "no gradient step was taken" in line and "learning_starts=500" in line and "-n 120" in line
    succ = np.load(out / "eval" / "evaluations.npz")["successes"]
    assert len(succ) == 2
    last = [x for x in cap.out.strip().splitlines()][-2:]
    (final,) = [x for x in last if x.startswith("final validation success:")]
    assert f"{100 * np.mean(succ[-1]):.1f}%" in final and "at 120 steps" in final
    # past learning_starts: no warning
    train("sac", ENV, n_timesteps=540, out=out, resume=True, progress_bar=False)
    assert "gradient step" not in capsys.readouterr().err


# ---------------------------------------------------------------------------------------------- SIGTERM
def live_members(pgid: int) -> dict[int, str]:
    """pid -> command line of the processes of group ``pgid`` that are not zombies (Linux /proc)."""
    found = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
            if int(fields[2]) == pgid and fields[0] != "Z":
                found[int(stat.parent.name)] = (stat.parent / "cmdline").read_bytes().decode(errors="replace")
        except (OSError, IndexError, ValueError):
            continue
    return found


def workers(pgid: int) -> list[int]:
    return [pid for pid, cmd in live_members(pgid).items() if "spawn_main" in cmd]


@pytest.mark.skipif(not Path("/proc/self/stat").is_file(), reason="reads /proc")
@pytest.mark.parametrize("when", ["stepping", "workers_starting"])
def test_sigterm_to_the_process_group_with_subprocess_envs_saves_a_checkpoint_and_exits_143(tmp_path, when):
    """``when``: after the first evaluation, or while the workers are still starting (importing)."""
    cfg, out = tiny(tmp_path), tmp_path / "run"
    code = "import sys; from agents.cli import main; sys.exit(main(sys.argv[1:]))"
    cmd = [sys.executable, "-c", code, "train", "--algo", "sac", "--env", ENV, "--config", str(cfg), "--out",
           str(out), "-n", "1000000", "--vec", "subproc", "--n-envs", "2", "--eval-freq", "100",
           "--eval-episodes", "1", "--save-freq", "1000000", "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    pgid = proc.pid
    try:
        deadline = time.time() + 120
        ready = (lambda: (out / "eval" / "evaluations.npz").is_file()) if when == "stepping" else \
            (lambda: bool(workers(pgid)))
        while not ready():
            assert proc.poll() is None, proc.communicate()
            assert time.time() < deadline, "training never got there"
            time.sleep(0.05)
        if when == "stepping":
            assert len(workers(pgid)) == 2
        os.killpg(pgid, signal.SIGTERM)  # what Slurm does
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(pgid, signal.SIGKILL)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert "Traceback" not in err and "ConnectionResetError" not in err and "error" not in err
    assert f"Resume with: vs-gym train --algo sac --env {ENV} --out {out} --resume" in err
    assert "agents.cli" not in err
    ckpt, steps = latest_checkpoint(out)
    assert steps >= (100 if when == "stepping" else 2)
    for kind in ("replay_buffer", "vecnormalize"):
        assert (ckpt.parent / f"ckpt_{kind}_{steps}_steps.pkl").is_file()
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["interrupted"] and meta["timesteps"] == steps and meta["n_envs"] == 2
    deadline = time.time() + 10
    while live_members(pgid) and time.time() < deadline:  # the workers were closed, not orphaned
        time.sleep(0.1)
    assert not live_members(pgid)
    if when == "stepping":  # and the run continues (here in this process, the two envs stepped in turn)
        train("sac", ENV, n_timesteps=steps + 50, out=out, resume=True, vec="dummy", progress_bar=False)
        assert checkpoints(out)[0][1] == steps + 50
