"""Shipped agents without pickle: JSON description + safetensors, zoo by env and robot, a safe loader that refuses
code, clean errors for files that are not models."""

from __future__ import annotations

import json
import os
import pickle
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")
pytest.importorskip("safetensors")

import gymnasium as gym  # noqa: E402

import vs_gym  # noqa: E402
from agents import cli  # noqa: E402
from agents.bench.episodes import evaluate_policy  # noqa: E402
from agents.bench.metrics import EPISODE_TIMING_FIELDS  # noqa: E402
from agents.bench.suites import Suite  # noqa: E402
from agents.learn import zoo  # noqa: E402
from agents.learn.safemodel import load_policy, read_description  # noqa: E402
from agents.learn.train import train  # noqa: E402

DATA = Path(__file__).resolve().parent / "data"
ENV = "vs_gym/PointsFace-v2"
TINY = {"normalize": "dict(norm_obs=True, norm_reward=False)", "gamma": 0.98, "learning_starts": 50,
        "batch_size": 32, "buffer_size": 2000, "policy_kwargs": "dict(net_arch=[16])"}


def recorded(short: str, robot: str = "free", algo: str = "sac") -> tuple[dict[str, np.ndarray], np.ndarray]:
    d = np.load(DATA / f"zoo_{short}_{robot}_{algo}.npz")
    return {k[4:]: d[k] for k in d.files if k.startswith("obs_")}, d["actions"]


#: every shipped SB3-trained agent: (env id, robot, algo), from agents/zoo/<env>/<robot>/<algo>.json (the pixel
#: agent, ``pixels.json``, is distilled, not trained by an SB3 algorithm: tests/test_pixel_agent.py)
SHIPPED = sorted((env_id, j.parent.name, j.stem) for env_id in vs_gym.ENV_IDS
                 for j in (zoo.ZOO_DIR / zoo.env_short(env_id)).glob("*/*.json")
                 if not j.name.endswith(".metadata.json") and j.stem != "pixels")


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("run")
    cfg = tmp / "sac.yaml"
    cfg.write_text(yaml.safe_dump({ENV: TINY}))
    return train("sac", ENV, n_timesteps=150, config=cfg, out=tmp / "run", progress_bar=False, eval_freq=10_000,
                 eval_episodes=1, save_freq=10_000)


# ---------------------------------------------------------------------------------------------- shipped agents
def test_every_env_has_a_shipped_sac_agent_for_the_free_camera():
    assert {e for e, r, a in SHIPPED if (r, a) == ("free", "sac")} == set(vs_gym.ENV_IDS)


@pytest.mark.parametrize(("env_id", "robot", "name"), SHIPPED)
def test_shipped_agent_predicts_what_its_zip_predicted(env_id, robot, name):
    """The zip's actions on recorded observations (tests/data, recorded when shipped) are reproduced exactly; a
    tier's agent (``<algo>-<tier>.json``) is what ``zoo:<algo>`` loads on that tier, and records its tier."""
    short = zoo.env_short(env_id)
    algo, _, tier = name.partition("-")
    path = zoo.zoo_path(env_id, algo, robot, tier or None)
    assert path == zoo.ZOO_DIR / short / robot / f"{name}.json" and path.with_suffix(".safetensors").is_file()
    assert not list((zoo.ZOO_DIR / short).rglob("*.zip")) and not list((zoo.ZOO_DIR / short).rglob("*.pkl"))
    obs, actions = recorded(short, robot, name)
    agent = zoo.load_agent(f"zoo:{algo}", env_id, robot=robot, tier=tier or None)
    assert agent.path == path
    got, _ = agent.model.predict(obs, deterministic=True)
    np.testing.assert_allclose(got, actions, rtol=0, atol=1e-6)
    desc = read_description(path)
    assert desc["algo"] == algo and desc["policy_kwargs"]["features_extractor_class"] == "ErrorFeatures"
    cfg = yaml.safe_load(path.with_name(f"{name}.config.yaml").read_text())
    assert vs_gym.successor_id(cfg["env_id"]) == env_id and cfg["algo"] == algo  # v1-trained, or trained on v2 (ppo)
    assert cfg.get("tier", "easy") == (tier or "easy")
    meta = json.loads(path.with_name(f"{name}.metadata.json").read_text())
    assert meta.get("trained_on_robot", "free") in ("free", robot)


def test_zoo_files_follow_the_naming_rules():
    """Every algo with a file in ``agents/zoo/<env>/<robot>/`` ships its plain ``<algo>.json``; tier agents are
    ``<algo>-<tier>.json`` of a known tier; no sidecar is a ``*.json`` with a dot in its stem but ``.metadata``."""
    for d in {p.parent for p in zoo.ZOO_DIR.glob("*/*/*")}:
        algos = {p.name.split(".")[0].partition("-")[0] for p in d.iterdir()}
        for algo in algos:
            assert (d / f"{algo}.json").is_file(), f"{d}: {algo} files but no {algo}.json"
        for p in d.glob("*.json"):
            stem = p.name[:-len(".json")]
            assert "." not in stem or stem.endswith(".metadata") and "." not in stem[:-len(".metadata")], p
            algo, _, tier = stem.removesuffix(".metadata").partition("-")
            assert algo in zoo.ZOO_NAMES and (not tier or tier in zoo.TIER_AGENTS), p


def test_zoo_picks_the_tier_agent_where_one_is_shipped(monkeypatch, tmp_path):
    """``zoo:ALGO`` on a suite loads ``<algo>-<tier>.json`` for the suite's tier if shipped, else ``<algo>.json``;
    rendered suites use their base tier, wide suites and --env suites the plain file."""
    from agents.bench.suites import load_suite

    src = zoo.ZOO_DIR / "pointsface" / "free"
    dest = tmp_path / "zoo" / "pointsface" / "free"
    dest.mkdir(parents=True)
    for f in src.glob("sac.*"):
        shutil.copyfile(f, dest / f.name)
        shutil.copyfile(f, dest / f.name.replace("sac", "sac-hard", 1))
    monkeypatch.setattr(zoo, "ZOO_DIR", tmp_path / "zoo")
    want = {"pointsface-free-easy": "sac.json", "pointsface-free-hard": "sac-hard.json",
            "pointsface-free-hard-rendered": "sac-hard.json", "pointsface-free-easy-rendered": "sac.json",
            "pointsface-free-occluded": "sac.json", "pointsface-free-robust": "sac.json"}
    for name, file in want.items():
        suite = load_suite(name)
        assert zoo.zoo_path(suite.env_id, "sac", suite.robot, suite.agent_tier).name == file, name
    assert load_suite("circlepoint-free-wide").agent_tier is None
    assert zoo.resolve_model_path("zoo:sac", ENV, "free", "hard").name == "sac-hard.json"
    assert zoo.resolve_model_path("zoo:sac", ENV, "free").name == "sac.json"


def test_zoo_resolves_by_robot_and_names_what_exists(monkeypatch, tmp_path):
    import shutil

    monkeypatch.setattr(zoo, "ZOO_DIR", tmp_path / "zoo")  # a zoo with one free-camera agent
    src = Path(zoo.__file__).parents[1] / "zoo"
    dest = tmp_path / "zoo" / "pointsface" / "free"
    dest.mkdir(parents=True)
    for f in (src / "pointsface" / "free").glob("sac.*"):
        shutil.copyfile(f, dest / f.name)
    env = gym.make(ENV)  # robot panda (the env's default): nothing shipped for it here
    with pytest.raises(FileNotFoundError, match=r"robot 'panda'.*shipped for this env: free/sac$"):
        zoo.load_agent("zoo:sac", ENV, env)
    env.close()
    suite = Suite(name="panda", env_id=ENV, env_kwargs={"robot": "panda"}, seed=0, episodes=1, max_steps=5)
    with pytest.raises(FileNotFoundError, match="robot 'panda'"):
        evaluate_policy(suite, "zoo:sac")
    env = gym.make(ENV, robot="free")
    assert isinstance(zoo.load_agent("zoo:sac", ENV, env).model.predict(env.reset(seed=0)[0])[0], np.ndarray)
    assert zoo.shipped_agents(ENV) == ["free/sac"]  # metadata files are not agents


def test_export_of_a_trained_run_predicts_like_its_zip_with_normalisation(tiny_run, tmp_path, monkeypatch):
    monkeypatch.setattr(zoo, "ZOO_DIR", tmp_path / "zoo")
    shipped = zoo.ship_agent(tiny_run.parent)
    assert shipped == tmp_path / "zoo" / "pointsface" / "free" / "sac.json"
    assert read_description(shipped)["normalization"]["keys"]["observation"]["mean"]
    env = gym.make(ENV, robot="free")
    safe, unsafe = zoo.load_agent("zoo:sac", ENV, env), zoo.load_agent(str(tiny_run), ENV, env)
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        for _ in range(5):
            a, _ = safe.predict(obs)
            np.testing.assert_allclose(a, unsafe.predict(obs)[0], rtol=0, atol=1e-6)
            obs = env.step(a)[0]
    suite = Suite(name="t", env_id=ENV, env_kwargs={"robot": "free"}, seed=3, episodes=2, max_steps=15)
    strip = lambda r: [{k: v for k, v in e.items() if k not in EPISODE_TIMING_FIELDS} for e in r["episodes"]]  # noqa: E731
    assert strip(evaluate_policy(suite, str(shipped))) == strip(evaluate_policy(suite, str(tiny_run)))
    # --format zip exports the SB3 files instead (never loaded by zoo:)
    z = zoo.ship_agent(tiny_run.parent, zoo_dir=tmp_path / "zipzoo", fmt="zip")
    assert z.suffix == ".zip" and z.with_name("sac.vecnormalize.pkl").is_file()


def test_ship_the_best_model_with_its_own_normalisation(tmp_path, monkeypatch):
    """``ship_agent(run, "best")`` ships ``best_model.zip`` with ``best_model.vecnormalize.pkl`` (not the final
    model's statistics): the shipped agent acts as the best model does."""
    cfg = tmp_path / "sac.yaml"
    cfg.write_text(yaml.safe_dump({ENV: TINY}))
    run = train("sac", ENV, n_timesteps=300, config=cfg, out=tmp_path / "run", progress_bar=False, eval_freq=100,
                eval_episodes=1, save_freq=10_000).parent
    best = run / "best_model.zip"
    assert best.is_file() and (run / "best_model.vecnormalize.pkl").is_file()
    monkeypatch.setattr(zoo, "ZOO_DIR", tmp_path / "zoo")
    shipped = zoo.ship_agent(run, "best")
    meta = json.loads(shipped.with_name("sac.metadata.json").read_text())
    assert meta["shipped_checkpoint"] == "best_model.zip" and meta["timesteps_shipped"] in (100, 200, 300)
    env = gym.make(ENV, robot="free")
    safe, unsafe = zoo.load_agent("zoo:sac", ENV, env), zoo.load_agent(str(best), ENV, env)
    obs, _ = env.reset(seed=4)
    for _ in range(5):
        a, _ = safe.predict(obs)
        np.testing.assert_allclose(a, unsafe.predict(obs)[0], rtol=0, atol=1e-6)
        obs = env.step(a)[0]
    best.unlink()
    with pytest.raises(FileNotFoundError, match="best_model.zip"):
        zoo.ship_agent(run, "best", zoo_dir=tmp_path / "z2")


# ---------------------------------------------------------------------------------------------- security
class _Payload:
    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (os.system, (f"touch {self.marker}",))


def _copy_shipped(tmp_path: Path, name: str) -> Path:
    src = zoo.zoo_path(ENV, "sac")
    dest = tmp_path / name
    dest.mkdir()
    for f in src.parent.iterdir():
        shutil.copyfile(f, dest / f.name)
    return dest / "sac.json"


def test_safe_loader_refuses_a_pickle_payload_without_running_it(tmp_path):
    marker = tmp_path / "pwned"
    payload = pickle.dumps(_Payload(marker))
    desc = _copy_shipped(tmp_path, "a")
    weights = desc.with_suffix(".safetensors")
    # 1. weights replaced by a pickle (description's hash updated so only the format stops it)
    weights.write_bytes(payload)
    d = json.loads(desc.read_text())
    d.pop("weights_sha256")
    desc.write_text(json.dumps(d))
    with pytest.raises(ValueError, match="not a safetensors file"):
        load_policy(desc)
    # 2. a description that is itself a pickle
    desc.write_bytes(payload)
    with pytest.raises(ValueError, match="not a vs-gym agent description"):
        load_policy(desc)
    # 3. a description naming a callable outside the allow-list
    desc = _copy_shipped(tmp_path, "b")
    d = json.loads(desc.read_text())
    for key, value in (("policy_class", "os.system"), ("policy_kwargs", {"features_extractor_class": "os.system"}),
                       ("policy_kwargs", {"activation_fn": "posix.system"})):
        bad = {**d, key: value}
        desc.write_text(json.dumps(bad))
        with pytest.raises(ValueError, match="allow-list"):
            load_policy(desc)
    # 4. weights swapped behind the description's back
    desc.write_text(json.dumps(d))
    weights = desc.with_suffix(".safetensors")
    weights.write_bytes(weights.read_bytes()[:-8] + b"\0" * 8)
    with pytest.raises(ValueError, match="SHA-256"):
        load_policy(desc)
    assert not marker.exists()
    pickle.loads(payload)  # sanity: the payload is live
    assert marker.exists()


def test_a_file_that_is_not_a_model_is_a_clean_error(tmp_path, capsys):
    suite = Suite(name="t", env_id=ENV, env_kwargs={"robot": "free"}, seed=0, episodes=1, max_steps=5)
    for name, body in (("notes.zip", b"just text"), ("agent.json", b"{not json"), ("other.json", b'{"a": 1}')):
        f = tmp_path / name
        f.write_bytes(body)
        with pytest.raises(ValueError, match=name):
            evaluate_policy(suite, str(f))
        args = ["evaluate", "--env", ENV, "--policy", str(f), "--episodes", "1", "--out", str(tmp_path / name[:-5])]
        assert cli.main(args) == 2
        err = capsys.readouterr().err
        assert name in err and "Traceback" not in err and "AssertionError" not in err


def test_evaluate_and_compare_pin_torch_threads(tmp_path):
    import torch

    from agents import set_torch_threads

    before = torch.get_num_threads()
    try:
        assert set_torch_threads(1) == 1
        args = ["evaluate", "--env", ENV, "--policy", "ibvs", "--episodes", "1", "--out", str(tmp_path / "e"),
                "--threads", "2"]
        assert cli.main(args) == 0 and torch.get_num_threads() == 2
        with pytest.raises(ValueError, match="positive"):
            set_torch_threads(0)
    finally:
        torch.set_num_threads(before)


@pytest.mark.parametrize(("suite", "file"), [("pointsface-free-easy", "ppo.json"),
                                             ("pointsface-free-occluded", "ppo-occluded.json")])
def test_evaluate_prints_the_agent_file_it_loads(tmp_path, capsys, suite, file):
    """The occluded suite's agent observes the obstacles (its observation_kwargs) and plays the certified starts."""
    rc = cli.main(["evaluate", "--suite", suite, "--policy", "zoo:ppo", "--episodes", "1", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0 and f"zoo:ppo: {zoo.ZOO_DIR / 'pointsface' / 'free' / file}" in out.splitlines()
    result = json.loads((tmp_path / "zoo_ppo.json").read_text())
    assert result["suite"]["name"] == suite and len(result["episodes"]) == 1
