"""Learned agents and the comparison harness: real SB3 training on tiny budgets, seeded suites, leaderboard."""

from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

import gymnasium as gym  # noqa: E402

import vs_gym  # noqa: E402, F401
from agents import cli  # noqa: E402
from agents.bench.compare import COLUMNS, compare, parse_markdown_table  # noqa: E402
from agents.bench.episodes import evaluate_policy
from agents.bench.metrics import EPISODE_TIMING_FIELDS, camera_position
from agents.bench.suites import Suite, load_suite, make_suite_env, suite_starts
from agents.learn import zoo  # noqa: E402
from agents.learn.train import ShapedReward, latest_checkpoint, load_hyperparams  # noqa: E402
from agents.learn.train import train as _train  # noqa: E402

ENV = "vs_gym/PointsFace-v2"
TINY = {
    "ppo": {"n_steps": 64, "batch_size": 32, "n_epochs": 1, "policy_kwargs": {"net_arch": [16]}},
    "sac": {"learning_starts": 50, "batch_size": 32, "buffer_size": 2000, "policy_kwargs": {"net_arch": [16]}},
    "td3": {"learning_starts": 50, "batch_size": 32, "buffer_size": 2000, "noise_type": "normal", "noise_std": 0.1,
            "policy_kwargs": {"net_arch": [16]}},
}
COMMON = {"normalize": "dict(norm_obs=True, norm_reward=False)", "gamma": 0.98,
          "env_wrapper": [{"agents.learn.train.ShapedReward": {"scale_px": 100.0, "cap": 3.0, "bonus": 10.0}}]}
#: run settings (command-line options of vs-gym train, not hyperparameters)
RUN = {"eval_freq": 100, "eval_episodes": 1, "save_freq": 100}


def train(*args, **kw):
    return _train(*args, **{**RUN, **kw})


def tiny_config(tmp_path, algo, **extra):
    """A Zoo-format file: the env id's entry is complete (the Zoo reads no 'default' when the id has one)."""
    path = tmp_path / f"{algo}-tiny.yaml"
    path.write_text(yaml.safe_dump({ENV: {**COMMON, **TINY[algo], **extra}}))
    return path


def small_suite(episodes=3, seed=7, **kw):
    return Suite(name="tiny", env_id=ENV, env_kwargs={"robot": "free", **kw}, seed=seed, episodes=episodes)


def strip_time(episodes):
    return [{k: v for k, v in e.items() if k not in EPISODE_TIMING_FIELDS} for e in episodes]


@pytest.fixture(scope="module")
def sac_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sac")
    model = train("sac", ENV, n_timesteps=300, seed=3, config=tiny_config(tmp, "sac"), out=tmp / "run",
                  progress_bar=False)
    return model


# ------------------------------------------------------------------------------------------------ training
@pytest.mark.parametrize("algo, n_envs", [("ppo", 2), ("td3", 1)])
def test_train_writes_model_config_logs_and_evaluate_loads_it(tmp_path, algo, n_envs):
    model = train(algo, ENV, n_timesteps=200, seed=1, config=tiny_config(tmp_path, algo), out=tmp_path / "run",
                  progress_bar=False, n_envs=n_envs)
    _check_run(model, algo, 200)
    assert yaml.safe_load((model.parent / "config.yaml").read_text())["hyperparams"]["n_envs"] == n_envs


def test_sac_run_is_complete_and_loads(sac_run):
    _check_run(sac_run, "sac", 300)


def _check_run(model, algo, steps):
    out = model.parent
    assert model.is_file() and (out / "vecnormalize.pkl").is_file()
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert cfg["algo"] == algo and cfg["env_id"] == ENV and cfg["hyperparams"]["n_timesteps"] == steps
    assert "n_timesteps" not in cfg  # one n_timesteps in the saved config
    assert cfg["env_kwargs"] == {"robot": "free"} and cfg["hyperparams"]["gamma"] == 0.98
    assert any((out / "tb").rglob("events.out.tfevents*"))
    assert latest_checkpoint(out) is not None
    assert "successes" in np.load(out / "eval" / "evaluations.npz")
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["timesteps"] >= steps and meta["wall_clock_s"] > 0
    # the saved config reproduces the hyperparameters
    assert load_hyperparams(algo, ENV, out / "config.yaml") == cfg["hyperparams"]
    res = evaluate_policy(small_suite(2), str(model))
    assert len(res["episodes"]) == 2
    for e in res["episodes"]:
        assert e["outcome"] in ("success", "fov", "occlusion", "self_occlusion", "collision", "timeout")
        assert 1 <= e["steps"] <= 200 and e["final_error_px"] >= 0


def test_loaded_agent_normalises_like_vecnormalize(sac_run):
    """AgentPolicy acts on raw observations exactly as the trained model does on VecNormalize'd ones."""
    with open(sac_run.parent / "vecnormalize.pkl", "rb") as f:
        vn = pickle.load(f)
    agent = zoo.load_agent(str(sac_run), ENV)
    env = gym.make(ENV, robot="free")
    obs, _ = env.reset(seed=0)
    a1, _ = agent.predict(obs)
    norm = {k: np.clip((obs[k] - vn.obs_rms[k].mean) / np.sqrt(vn.obs_rms[k].var + vn.epsilon), -vn.clip_obs,
                       vn.clip_obs).astype(np.float32) for k in obs}
    a2, _ = agent.model.predict(norm, deterministic=True)
    np.testing.assert_allclose(a1, a2, atol=1e-6)
    assert np.all(np.abs(a1) <= 1.0)


def test_shipped_zoo_agent_behaves_like_its_run(sac_run, tmp_path, monkeypatch):
    monkeypatch.setattr(zoo, "ZOO_DIR", tmp_path / "zoo")
    ckpt, steps = latest_checkpoint(sac_run.parent)
    shipped = zoo.ship_agent(sac_run.parent, ckpt)
    assert shipped == tmp_path / "zoo" / "pointsface" / "free" / "sac.json"  # by env and robot, no pickle
    for ext in ("config.yaml", "safetensors", "metadata.json"):
        assert (shipped.parent / f"sac.{ext}").is_file()
    assert not list(shipped.parent.glob("*.pkl")) and not list(shipped.parent.glob("*.zip"))
    assert json.loads((shipped.parent / "sac.metadata.json").read_text())["timesteps_shipped"] == steps
    suite = small_suite(2)
    a, b = evaluate_policy(suite, "zoo:sac")["episodes"], evaluate_policy(suite, str(ckpt))["episodes"]
    assert strip_time(a) == strip_time(b)


def test_sac_with_her_trains(tmp_path):
    cfg = tiny_config(tmp_path, "sac", replay_buffer_class="HerReplayBuffer",
                      replay_buffer_kwargs="dict(n_sampled_goal=2)", normalize=False,
                      policy="agents.learn.policies.SACErrorPolicy", policy_kwargs="dict(net_arch=[16])")
    model = train("sac", ENV, n_timesteps=200, config=cfg, out=tmp_path / "her", progress_bar=False)
    from stable_baselines3.common.save_util import load_from_zip_file

    data, _, _ = load_from_zip_file(str(model))
    assert data["replay_buffer_class"].__name__ == "HerReplayBuffer"
    assert data["policy_kwargs"]["features_extractor_class"].__name__ == "ErrorFeatures"
    assert evaluate_policy(small_suite(1), str(model))["episodes"][0]["steps"] >= 1  # loads without the buffer


def test_resume_continues_from_last_checkpoint(tmp_path):
    cfg = tiny_config(tmp_path, "sac")
    out = tmp_path / "run"
    train("sac", ENV, n_timesteps=200, config=cfg, out=out, progress_bar=False)
    assert latest_checkpoint(out)[1] == 200
    train("sac", ENV, n_timesteps=300, out=out, resume=True, progress_bar=False)
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["timesteps"] == 300 and meta["resumed_from"] == 200
    assert latest_checkpoint(out)[1] == 300


def test_shaped_reward_is_vectorised_and_matches_env_error():
    env = ShapedReward(gym.make(ENV, robot="free"), scale_px=100.0, cap=3.0, bonus=10.0)
    u = env.unwrapped
    rng = np.random.default_rng(0)
    ach = u.model.desired_features + rng.normal(scale=0.05, size=(16, u.features.dim))
    des = np.tile(u.model.desired_features, (16, 1))
    infos = [{"termination_reason": r} for r in ([None, "fov", "success", None] * 4)]
    batch = env.compute_reward(ach, des, np.array(infos))
    one = [env.compute_reward(a, d, i) for a, d, i in zip(ach, des, infos)]
    np.testing.assert_allclose(batch, one)
    err = u.error_px(ach, des)
    pen = u.scenario.failure_penalty
    assert np.allclose(batch[0], -min(err[0] / 100, 3)) and np.allclose(batch[1], -min(err[1] / 100, 3) - pen)
    assert env.compute_reward(des[0], des[0], {"termination_reason": "success"}) == pytest.approx(10.0)


def test_log_shaped_reward_is_bounded_monotone_and_keeps_failure_worst():
    env = ShapedReward(gym.make(ENV, robot="free"), linear_weight=0.0, log_weight=1.0, log_px=2.0, log_cap_px=300.0)
    u = env.unwrapped
    d = u.model.desired_features
    errs = np.linspace(2.5, 600.0, 60)
    ach = np.tile(d, (60, 1))
    ach[:, 0] += errs / u.camera.fx  # one point moved by err px along x
    r = env.compute_reward(ach, np.tile(d, (60, 1)), [{}] * 60)
    assert np.all(np.diff(r) <= 1e-12) and np.all(r >= -1.0) and np.all(r < 0)
    assert r[-1] == pytest.approx(-1.0)
    # a slow episode of 200 steps at the worst reward, discounted (0.98), costs less than one failure
    assert -sum(0.98 ** k for k in range(200)) > -u.scenario.failure_penalty


def test_pose_terms_of_the_shaped_reward_pay_a_precise_success_and_are_vectorised():
    env = ShapedReward(gym.make(ENV, robot="free"), linear_weight=0.0, pose_weight=2.0, precise_bonus=50.0,
                       imprecise_bonus=-20.0)
    d = env.unwrapped.model.desired_features
    infos = [{"termination_reason": "success", "pose_error_m": 0.001, "pose_error_rad": 0.001},
             {"termination_reason": "success", "pose_error_m": 0.02, "pose_error_rad": 0.001},
             {"termination_reason": None, "pose_error_m": 0.001, "pose_error_rad": 0.05},
             {"termination_reason": None, "pose_error_m": 1.0, "pose_error_rad": 0.0}]
    r = env.compute_reward(np.tile(d, (4, 1)), np.tile(d, (4, 1)), np.array(infos))
    np.testing.assert_allclose(r, [env.compute_reward(d, d, i) for i in infos])
    assert r[0] > 40 and -30 < r[1] < -20 and -2 < r[2] < 0 and r[3] == pytest.approx(-2.0)
    assert ShapedReward(gym.make(ENV, robot="free")).compute_reward(d, d, infos[1]) == 0.0  # off by default


def test_the_shaped_rewards_bonus_pays_inside_its_own_radius():
    """``bonus`` is paid inside the 2 px success threshold by default, inside ``bonus_px`` when given (HER-safe: a
    function of the two goals only); a bad radius is refused, naming it."""
    base = gym.make(ENV, robot="free")
    d = base.unwrapped.model.desired_features
    near = d + np.float32(1.0 / base.unwrapped.model.camera.fx)  # every coordinate 1 px off: about 1.4 px
    err = float(base.unwrapped.error_px(near, d))
    assert 1.0 < err < 2.0
    default, tight = ShapedReward(base, bonus=10.0), ShapedReward(base, bonus=10.0, bonus_px=0.5)
    no_bonus = ShapedReward(base)
    assert default.compute_reward(near, d, {}) == pytest.approx(no_bonus.compute_reward(near, d, {}) + 10.0)
    assert tight.compute_reward(near, d, {}) == pytest.approx(no_bonus.compute_reward(near, d, {}))
    assert tight.compute_reward(d, d, {}) == pytest.approx(10.0)
    for bad in (0.0, -1.0, float("nan"), "1"):
        with pytest.raises(ValueError, match="bonus_px"):
            ShapedReward(base, bonus_px=bad)


def test_error_features_measure_pixels_and_are_zero_at_the_goal():
    import torch

    from agents.learn.train import ErrorFeatures, error_scale

    env = gym.make(ENV, robot="free")
    u = env.unwrapped
    scale = np.array(error_scale(env))
    goal_px = u.model.desired_features * u.features.pixel_affine(u.camera)[0] + u.features.pixel_affine(u.camera)[1]
    for seed in range(5):
        obs, info = env.reset(seed=seed)
        e = (obs["achieved_goal"].astype(float) - obs["desired_goal"].astype(float)) * scale
        np.testing.assert_allclose(e, info["features_px"] - goal_px, atol=1e-3)  # float32 observation
    fe = ErrorFeatures(env.observation_space, scale=list(scale), zoom_px=2.0)
    g = torch.as_tensor(u.model.desired_features, dtype=torch.float32)[None]
    at_goal = fe({"observation": g, "achieved_goal": g, "desired_goal": g})
    assert at_goal.shape == (1, 3 * u.features.dim) and torch.all(at_goal[0, : u.features.dim] == 0)
    moved = g.clone()
    moved[0, 0] += 2.0 / u.camera.fx  # 2 px to the right
    out = fe({"observation": moved, "achieved_goal": moved, "desired_goal": g})
    assert float(out[0, 0]) == pytest.approx(np.log(2.0), rel=1e-4)  # sign(e) log(1 + 2/2)
    import agents.learn.train as tr

    assert tr.ErrorFeatures is ErrorFeatures and pickle.loads(pickle.dumps(ErrorFeatures)) is ErrorFeatures


# ------------------------------------------------------------------------------------------------ evaluation
def test_suite_starts_are_the_env_samples_and_identical_for_every_policy(sac_run):
    suite = small_suite(3)
    starts = suite_starts(suite)
    fresh = gym.make(ENV, robot="free")
    for i, cTo in enumerate(starts):
        np.testing.assert_array_equal(cTo, fresh.reset(seed=suite.seed + i)[1]["target_pose_cam"])
    a = evaluate_policy(suite, "ibvs", record=True)
    b = evaluate_policy(suite, str(sac_run), record=True)
    for i, cTo in enumerate(starts):
        for r in (a, b):
            np.testing.assert_allclose(r["trajectories"][i]["camera"][0], camera_position(cTo), atol=1e-12)
            assert r["episodes"][i]["initial_error_px"] == a["episodes"][i]["initial_error_px"]
    assert len({tuple(np.round(s[:3, 3], 6)) for s in starts}) == 3  # distinct starts


@pytest.mark.parametrize("spec", ["ibvs", "agent"])
def test_evaluation_is_a_pure_function_of_suite_and_policy(sac_run, spec):
    spec = str(sac_run) if spec == "agent" else spec
    suite = small_suite(3)
    assert strip_time(evaluate_policy(suite, spec)["episodes"]) == strip_time(evaluate_policy(suite, spec)["episodes"])


def test_episode_metrics_are_consistent():
    res = evaluate_policy(small_suite(4), "ibvs", record=True)
    env = make_suite_env(small_suite(1))
    thr = env.unwrapped.model.success_threshold_px
    for e, tr in zip(res["episodes"], res["trajectories"]):
        assert e["success"] == (e["outcome"] == "success") == (e["final_error_px"] < thr)
        path = np.sum(np.linalg.norm(np.diff(tr["camera"], axis=0), axis=1))
        assert e["path_length_m"] == pytest.approx(path)
        assert e["path_ratio"] == pytest.approx(path / np.linalg.norm(tr["goal_camera"] - tr["camera"][0]))
        assert tr["camera"].shape == (e["steps"] + 1, 3) and e["min_fov_margin_px"] > 0
    # IBVS converges from these starts: a known outcome for the reference controller
    assert res["summary"]["success_pct"] == 100.0


def test_camera_position_is_the_translation_of_the_inverse_pose():
    from vs_gym.geometry import inv_pose, make_pose, rpy_to_matrix

    rng = np.random.default_rng(1)
    for _ in range(20):
        T = make_pose(rpy_to_matrix(rng.uniform(-1, 1, 3)), rng.uniform(-1, 1, 3))
        np.testing.assert_allclose(camera_position(T), inv_pose(T)[:3, 3], atol=1e-12)


# ------------------------------------------------------------------------------------------------ compare
def test_compare_writes_table_plots_and_table_equals_json(tmp_path, sac_run):
    suite = small_suite(3)
    specs = ["ibvs", str(sac_run), "nf", "image-potential"]
    paths = compare(suite, specs, tmp_path / "cmp", episode=1)
    for p in paths.values():
        assert p.is_file() and p.stat().st_size > 0
    board = json.loads(paths["json"].read_text())["policies"]
    table = parse_markdown_table(paths["markdown"].read_text())
    assert set(table) == set(specs)
    for spec in specs:
        for _, key, d in COLUMNS:
            v = board[spec][key]
            assert (table[spec][key] is None) if v is None else table[spec][key] == pytest.approx(round(v, d))
        per_policy = json.loads((tmp_path / "cmp" / f"{_label(spec)}.json").read_text())
        assert per_policy["summary"] == board[spec]
        assert sum(e["success"] for e in per_policy["episodes"]) / 3 * 100 == pytest.approx(board[spec]["success_pct"])


def _label(spec):
    from agents.bench.episodes import policy_label

    return policy_label(spec)


# ------------------------------------------------------------------------------------------------ bad input
def test_unknown_algorithm_is_a_clear_error(tmp_path, capsys):
    with pytest.raises(ValueError, match="unknown algorithm 'dqn'"):
        train("dqn", ENV, out=tmp_path / "x")
    assert cli.main(["train", "--algo", "dqn", "--env", ENV, "--out", str(tmp_path / "y")]) == 2
    assert "unknown algorithm 'dqn'" in capsys.readouterr().err


def test_unknown_policy_and_missing_model_are_clear_errors(tmp_path, capsys, monkeypatch):
    with pytest.raises(ValueError, match="unknown policy 'nope'"):
        evaluate_policy(small_suite(1), "nope")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        evaluate_policy(small_suite(1), str(tmp_path / "missing.zip"))
    monkeypatch.setattr(zoo, "ZOO_DIR", tmp_path)
    with pytest.raises(FileNotFoundError, match="no shipped agent 'zoo:td3'"):
        evaluate_policy(small_suite(1), "zoo:td3")
    with pytest.raises(ValueError, match="unknown algorithm 'foo'"):
        zoo.resolve_model_path("zoo:foo", ENV)
    args = ["evaluate", "--env", ENV, "--policy", "nope", "--episodes", "1", "--out", str(tmp_path / "e")]
    assert cli.main(args) == 2
    assert "unknown policy 'nope'" in capsys.readouterr().err


@pytest.mark.parametrize("text, match", [
    ("env_id: [unclosed", "not valid YAML"),
    ("- a list", "expected a mapping"),
    ("env_id: vs_gym/Nope-v0\nseed: 1\nepisodes: 3", "not a registered env id"),
    (f"env_id: {ENV}\nepisodes: 0", "episodes must be a positive integer"),
    (f"env_id: {ENV}\nseed: -1", "seed must be a non-negative integer"),
    (f"env_id: {ENV}\nepisode: 3", "unknown key"),
    (f"env_id: {ENV}\nenv_kwargs: 3", "env_kwargs must be a mapping"),
])
def test_malformed_suite_is_a_clear_error(tmp_path, text, match):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_suite(p)
    with pytest.raises(FileNotFoundError):
        load_suite(tmp_path / "none.yaml")


def test_existing_out_dir_is_never_overwritten_silently(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    with pytest.raises(FileExistsError, match="--overwrite"):
        train("sac", ENV, n_timesteps=10, out=out)
    assert (out / "keep.txt").is_file()
    with pytest.raises(FileExistsError):
        compare(small_suite(1), ["ibvs"], out)
    (out / "ibvs.json").write_text("{}")  # evaluate refuses to replace a result file, not other files
    args = ["evaluate", "--env", ENV, "--policy", "ibvs", "--episodes", "1", "--out", str(out)]
    assert cli.main(args) == 2 and "exists" in capsys.readouterr().err
    assert (out / "ibvs.json").read_text() == "{}"
    assert cli.main([*args, "--overwrite"]) == 0 and json.loads((out / "ibvs.json").read_text())["episodes"]
    with pytest.raises(FileNotFoundError, match="no config.yaml"):
        train("sac", ENV, out=tmp_path / "fresh", resume=True)


def test_shipped_suites_are_the_cells_of_one_matrix(tmp_path, monkeypatch):
    """Every shipped suite is a cell ``<env>-<robot>-<tier>`` of agents/suites/matrix.yaml, loadable by name, its
    robot and scenario those its name says; every shipped starts file is some suite's; a malformed matrix is an error
    naming the matrix and the key."""
    from agents.bench import suites as S

    names = S.available_suites()
    used = set()
    for name in names:
        s = load_suite(name)
        env, robot, *tier = name.split("-")
        assert s.env_kwargs["robot"] == robot and s.env_id.lower().startswith(f"vs_gym/{env}")
        base = tier[0]
        if base in ("hard", "occluded", "wide"):
            assert s.env_kwargs["scenario"] == f"{env}-{'hard' if base == 'wide' else base}"
        assert s.tier_name == ("rendered" if tier[-1] == "rendered" else base)
        if s.starts:
            used.add(Path(s.starts).name)
    assert used == {p.name for p in (S.SUITE_DIR / "starts").glob("*.json")}
    assert {f"{e}-free-easy" for e in ("pointsface", "circlepoint", "threespheres")} <= set(names)
    bad = tmp_path / "matrix.yaml"
    bad.write_text("envs:\n  pointsface: {env_id: vs_gym/PointsFace-v2, suites: [free-nope]}\ncells: {}\n")
    monkeypatch.setattr(S, "MATRIX", bad)
    with pytest.raises(ValueError, match=r"matrix.yaml: envs.pointsface.suites\[0\] 'free-nope' is not a cell"):
        S.available_suites()
    for text, match in [("envs:\n  pointsface: {env_id: vs_gym/Nope-v2}\n",
                         r"envs.pointsface.env_id 'vs_gym/Nope-v2' is not"),
                        ("envs:\n  pointsface: {env_id: vs_gym/PointsFace-v2, colour: red}\n",
                         r"unknown key\(s\) \['envs.pointsface.colour'\]"),
                        ("defaults: {episodes: 0}\n", r"defaults.episodes must be a positive integer"),
                        ("cells: {free-easy: {}}\nenvs:\n  pointsface: {env_id: vs_gym/PointsFace-v2, "
                         "override: {free-nope: {}}}\n", r"envs.pointsface.override names cells \['free-nope'\]")]:
        bad.write_text(text)
        S._matrix.cache_clear()
        with pytest.raises(ValueError, match=match):
            S.available_suites()


@pytest.mark.parametrize("name", ["pointsface", "circlepoint", "threespheres"])
def test_rendered_suites_start_where_the_analytic_suites_start(name):
    """`<env>-free-easy-rendered` differs from `<env>-free-easy` only in feature_source: the same seeded starts."""
    analytic, rendered = load_suite(f"{name}-free-easy"), load_suite(f"{name}-free-easy-rendered")
    assert rendered.env_kwargs == {**analytic.env_kwargs, "feature_source": "rendered"}
    assert (rendered.seed, rendered.episodes, rendered.env_id) == (analytic.seed, analytic.episodes, analytic.env_id)
    a, r = suite_starts(analytic), suite_starts(rendered)
    assert len(a) == len(r) == analytic.episodes
    assert all(np.array_equal(x, y) for x, y in zip(a, r))


# ------------------------------------------------------------------------------------------------ pixels
def test_pixel_observation_training(tmp_path):
    """PPO trains on pixel observations with a CNN on the image (SB3's CombinedExtractor -> NatureCNN)."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.torch_layers import NatureCNN

    kw = {"obs_mode": "pixels", "image_size": [64, 48]}
    cfg = tiny_config(tmp_path, "ppo", env_kwargs=kw)
    model = train("ppo", ENV, n_timesteps=64, config=cfg, out=tmp_path / "px", progress_bar=False, eval_freq=10_000)
    extractor = PPO.load(model, device="cpu").policy.features_extractor
    assert isinstance(extractor.extractors["pixels"], NatureCNN)
    # the goal-error extractor of the shipped configs keeps its error features and adds the CNN on the image
    cfg = tiny_config(tmp_path, "ppo", env_kwargs=kw, normalize=False, policy="agents.learn.policies.PPOErrorPolicy")
    model = train("ppo", ENV, n_timesteps=64, config=cfg, out=tmp_path / "px-error", progress_bar=False,
                  eval_freq=10_000)
    extractor = PPO.load(model, device="cpu").policy.features_extractor
    assert type(extractor).__name__ == "ErrorFeatures" and isinstance(extractor.cnn, NatureCNN)
    assert extractor.features_dim == 3 * 8 + 256
    small = tiny_config(tmp_path, "ppo", env_kwargs={"obs_mode": "pixels", "image_size": [32, 24]}, normalize=False,
                        policy="agents.learn.policies.PPOErrorPolicy")
    with pytest.raises(ValueError, match="at least 36x36"):
        train("ppo", ENV, n_timesteps=64, config=small, out=tmp_path / "px-small", progress_bar=False)
    suite = Suite(name="px", env_id=ENV, env_kwargs={"robot": "free", **kw}, seed=0, episodes=1, max_steps=10)
    res = evaluate_policy(suite, str(model))
    assert 1 <= res["episodes"][0]["steps"] <= 10
