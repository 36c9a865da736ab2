"""The built wheel carries everything a non-editable install needs: scenarios, agent configs, suites, zoo agents."""

from __future__ import annotations

import shutil
import subprocess
import sys
import textwrap
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SKIP = shutil.ignore_patterns(".git", "runs", "results", "build", "dist", "*.egg-info", "__pycache__", ".hypothesis",
                              ".pytest_cache", ".ruff_cache", "benchmarks", "tests")


@pytest.fixture(scope="module")
def unpacked_wheel(tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    shutil.copytree(ROOT, src, symlinks=True, ignore=SKIP)  # build from a copy: the checkout stays clean
    out = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(tmp / "dist"),
         str(src)], capture_output=True, text=True,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    (wheel,) = (tmp / "dist").glob("vs_gym-*.whl")
    site = tmp / "site"
    with zipfile.ZipFile(wheel) as z:
        names = set(z.namelist())
        z.extractall(site)
    for required in ("vs_gym/scenarios/pointsface.yaml", "agents/configs/sac.yaml",
                     "agents/suites/matrix.yaml", "agents/suites/starts/pointsface-free-occluded.json",
                     "agents/zoo/pointsface/free/sac.json",
                     "agents/zoo/pointsface/free/sac.safetensors", "agents/sweeps/sac-pointsface-free.yaml",
                     "agents/sweeps/tiny.yaml"):
        assert required in names, f"{required} missing from the wheel"
    return site


def test_an_installed_wheel_finds_its_scenarios_configs_suites_and_agents(unpacked_wheel: Path, tmp_path: Path) -> None:
    code = textwrap.dedent(
        """
        import gymnasium as gym
        import vs_gym
        from agents.bench.suites import load_suite
        from agents.learn.train import load_hyperparams
        from agents.learn.zoo import zoo_path

        assert vs_gym.__file__.startswith(SITE), vs_gym.__file__
        for env_id in vs_gym.ENV_IDS:
            gym.make(env_id, robot="free").reset(seed=0)
        hp = load_hyperparams("sac", "vs_gym/PointsFace-v2")
        assert hp["policy"] == "agents.learn.policies.SACErrorPolicy", hp
        suite = load_suite("pointsface-free-easy")
        assert suite.env_id == "vs_gym/PointsFace-v2" and suite.episodes >= 20
        assert zoo_path("vs_gym/PointsFace-v2", "sac").is_file()
        from agents.bench.sweep import load_sweep

        assert len(load_sweep("sac-pointsface-free").trials) == 3
        from agents.learn.zoo import load_agent

        assert load_agent("zoo:sac", "vs_gym/PointsFace-v2", robot="free").model is not None
        print("ok")
        """
    ).replace("SITE", repr(str(unpacked_wheel)))
    env = {"PYTHONPATH": str(unpacked_wheel), "PATH": "/usr/bin:/bin", "HOME": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, env=env)
    assert out.returncode == 0 and out.stdout.strip().endswith("ok"), out.stderr[-3000:]
