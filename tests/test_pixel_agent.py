"""The pixel agent (agents/learn/distill.py): key-point extractor, learned-gain action map, DAgger distillation, its
files, resume, shipping and evaluation through its own observation (docs/agents.md, "A pixel agent")."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest

import vs_gym  # noqa: F401

torch = pytest.importorskip("torch")

from agents.bench.episodes import evaluate_policy  # noqa: E402
from agents.bench.suites import make_suite  # noqa: E402
from agents.learn import distill  # noqa: E402
from agents.learn.policies import KeypointGoalFeatures  # noqa: E402
from agents.learn.wrappers import LearnedGainAction  # noqa: E402
from agents.learn.zoo import ZOO_DIR, env_short, load_agent, observation_kwargs  # noqa: E402

ENV = "vs_gym/PointsFace-v2"


def tiny_cfg(**kw):
    cfg = {"env_id": ENV, "robot": "free", "teacher": "zoo:sac", "image_size": [32, 32], "episodes": 2,
           "beta": 0.5, "epochs": 6, "batch_size": 32, "lr": 1e-3, "keypoints": 4, "channels": 8, "kernel": 3,
           "net_arch": [32, 32], "validation_episodes": 2, "seed": 0, "max_steps": 15, "iterations": 2,
           "floor": 0.05, "aux_weight": 1.0}
    cfg.update(kw)
    return cfg


# ------------------------------------------------------------------------------------------------ key points
def test_soft_argmax_is_the_centre_of_a_peaked_heat_map():
    space = gym.spaces.Dict({"pixels": gym.spaces.Box(0, 255, (3, 24, 32), np.uint8),
                             "desired_goal": gym.spaces.Box(-1, 1, (8,), np.float32)})
    ext = KeypointGoalFeatures(space, keypoints=2)
    rng = np.random.default_rng(0)
    for _ in range(20):
        heat = torch.zeros(1, 2, 24, 32)
        expect = []
        for k in range(2):
            i, j = int(rng.integers(0, 23)), int(rng.integers(0, 31))
            heat[0, k, i:i + 2, j:j + 2] = 60.0  # a 2x2 marker: its centre lies between pixel centres
            expect.append([(2 * (j + 0.5) + 1) / 32 - 1, (2 * (i + 0.5) + 1) / 24 - 1])
        kp, _ = ext.soft_argmax(heat)
        assert np.allclose(kp[0].numpy(), expect, atol=1e-5)


def test_the_student_sees_pixels_and_goal_never_the_current_features():
    cfg = tiny_cfg()
    env = distill.make_env(cfg)
    try:
        policy = distill.build_student(env, cfg)
        obs, _ = env.reset(seed=3)
        a = distill.student_action(policy, obs)
        assert a.shape == (7,)
        moved = dict(obs, achieved_goal=obs["achieved_goal"] + 0.3)
        assert np.array_equal(distill.student_action(policy, moved), a)
        other_goal = dict(obs, desired_goal=obs["desired_goal"] + 0.3)
        assert not np.allclose(distill.student_action(policy, other_goal), a)
        other_image = dict(obs, pixels=np.roll(obs["pixels"], 5, axis=1))
        assert not np.allclose(distill.student_action(policy, other_image), a)
    finally:
        env.close()


# ------------------------------------------------------------------------------------------------ action map
def test_learned_gain_action_maps_seven_components_to_the_env_command():
    env = gym.make(ENV, robot="free")
    amap = LearnedGainAction(env, floor=0.05)
    assert amap.action_space.shape == (7,)
    assert amap.gain(1.0) == pytest.approx(1.0) and amap.gain(-1.0) == pytest.approx(0.05)
    c = np.random.default_rng(1).uniform(-1, 1, 50)
    assert np.allclose(amap.gain_code(amap.gain(c)), c)
    a = np.random.default_rng(2).uniform(-1, 1, (5, 7)).astype(np.float32)
    v = amap.transform(a)
    assert v.shape == (5, 6)
    assert np.allclose(v, a[:, :6] * amap.gain(a[:, 6])[:, None], atol=1e-6)
    amap.reset(seed=0)
    amap.step(np.zeros(7, np.float32))
    with pytest.raises(ValueError, match="7 components"):
        amap.transform(np.zeros(6))
    with pytest.raises(ValueError, match="floor"):
        LearnedGainAction(env, floor=1.5)
    env.close()


@pytest.mark.parametrize("spec", ["zoo:sac", "ibvs"])
def test_teacher_labels_give_back_the_teachers_command(spec):
    cfg = tiny_cfg()
    env = distill.make_env(cfg)
    try:
        teacher = distill.make_teacher(spec, env, cfg)
        amap = LearnedGainAction(env, floor=teacher.floor)
        obs, _ = env.reset(seed=4)
        teacher.reset()
        reference = load_agent(spec, ENV, robot="free") if spec.startswith("zoo:") else None
        for _ in range(10):
            label, v = teacher.label(obs, amap)
            if reference is not None:
                expect, _ = reference.predict(distill.teacher_observation(obs, reference.model))
                assert np.allclose(v, expect, atol=1e-6)
            assert np.all(np.abs(label) <= 1.0 + 1e-6)
            assert np.allclose(amap.transform(label), v, atol=1e-5)
            obs, *_ = env.step(v)
    finally:
        env.close()


# ------------------------------------------------------------------------------------------------ the loop
def test_distillation_fits_resumes_refuses_other_settings_and_ships(tmp_path):
    out = tmp_path / "run"
    logs = []
    rows = distill.distill(tiny_cfg(), out, log=logs.append)
    assert [r["timesteps"] for r in rows] == sorted(r["timesteps"] for r in rows) and len(rows) == 2
    meta0 = json.loads((out / "iter_0" / "iteration.json").read_text())
    assert meta0["beta"] == 1.0 and meta0["losses"][-1] < meta0["losses"][0]  # the fit lowers the loss
    data0 = out / "data" / "iter_0.npz"
    stamp = data0.stat().st_mtime_ns
    with np.load(data0) as d:
        assert d["pixels"].dtype == np.uint8 and d["pixels"].shape[1:] == (3, 32, 32)
        assert d["target"].shape[1] == 7 and np.all(np.abs(d["target"]) <= 1.0 + 1e-6)
    # a longer run continues: iterations 0 and 1 are not redone
    logs.clear()
    rows3 = distill.distill(tiny_cfg(iterations=3), out, log=logs.append)
    assert len(rows3) == 3 and rows3[:2] == rows
    assert data0.stat().st_mtime_ns == stamp and sum("done before" in m for m in logs) == 2
    assert len((out / "eval" / "curve.csv").read_text().strip().splitlines()) == 4
    with pytest.raises(ValueError, match="episodes: 2 there, 3 now"):
        distill.distill(tiny_cfg(iterations=3, episodes=3), out, log=logs.append)
    # ship the best iteration and evaluate it on a features suite: it observes through its own pixels
    shipped = distill.ship(out, zoo_dir=tmp_path / "zoo")
    assert shipped.name == "pixels.json" and shipped.with_suffix(".safetensors").is_file()
    assert observation_kwargs(str(shipped), ENV) == {"obs_mode": "pixels", "image_size": (32, 32)}
    agent = load_agent(str(shipped), ENV, robot="free")
    assert isinstance(agent.action_map, LearnedGainAction)
    res = evaluate_policy(make_suite(ENV, episodes=1, seed=1000), str(shipped))
    assert res["summary"]["episodes"] == 1
    assert observation_kwargs("zoo:sac", ENV) == {} and observation_kwargs("ibvs", ENV) == {}
    # a suite whose features are measured in the rendered image: the agent's image size would change the task
    with pytest.raises(ValueError, match="feature_source='rendered'"):
        evaluate_policy(make_suite(ENV, episodes=1, seed=1000, env_kwargs={"feature_source": "rendered"}),
                        str(shipped))


def test_observation_kwargs_may_not_change_the_task(tmp_path):
    out = tmp_path / "run"
    distill.distill(tiny_cfg(iterations=1), out, log=lambda m: None)
    path = out / "iter_0" / "student.json"
    desc = json.loads(path.read_text())
    desc["observation_kwargs"]["reward_type"] = "sparse"
    path.write_text(json.dumps(desc))
    with pytest.raises(ValueError, match="observation_kwargs may set only"):
        observation_kwargs(str(path), ENV)


def test_distillation_refuses_a_folder_that_is_not_a_run(tmp_path):
    (tmp_path / "mine.txt").write_text("keep me")
    with pytest.raises(ValueError, match="not a distillation run"):
        distill.distill(tiny_cfg(), tmp_path, log=lambda m: None)
    assert (tmp_path / "mine.txt").read_text() == "keep me" and not (tmp_path / "config.yaml").exists()


# ------------------------------------------------------------------------------------------------ shipped
PIXELS = sorted(ZOO_DIR.glob("*/*/pixels.json"))


def test_the_pixel_agent_is_shipped():
    """What the README's leaderboard scores as ``zoo:pixels`` (the test below runs once per shipped file)."""
    assert ZOO_DIR / "pointsface" / "free" / "pixels.json" in PIXELS


@pytest.mark.parametrize("path", PIXELS, ids=lambda p: f"{p.parent.parent.name}-{p.parent.name}")
def test_shipped_pixel_agent_predicts_what_it_predicted_when_shipped(path):
    from pathlib import Path

    from agents.learn.safemodel import read_description

    short, robot = path.parent.parent.name, path.parent.name
    d = np.load(Path(__file__).resolve().parent / "data" / f"zoo_{short}_{robot}_pixels.npz")
    obs = {k[4:]: d[k] for k in d.files if k.startswith("obs_")}
    env_id = next(e for e in vs_gym.ENV_IDS if env_short(e) == short)
    agent = load_agent("zoo:pixels", env_id, robot=robot)
    got, _ = agent.model.predict(obs, deterministic=True)
    np.testing.assert_allclose(got, d["actions"], rtol=0, atol=1e-5)
    moved = dict(obs, achieved_goal=obs["achieved_goal"] + 0.2)  # it never reads the current features
    np.testing.assert_array_equal(agent.model.predict(moved, deterministic=True)[0], got)
    desc = read_description(path)
    assert desc["observation_kwargs"]["obs_mode"] == "pixels" and desc["action_map"]["class"] == "LearnedGainAction"
    assert desc["policy_kwargs"]["features_extractor_class"] == "KeypointGoalFeatures"
