"""Learning curves: the per-run CSV written during training, the merged CSV, rliable's IQM with its interval, the
figure; agent-side action maps (agents.learn.wrappers) in training, on the native batch and in shipped agents."""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")
pytest.importorskip("rliable")

import vs_gym  # noqa: E402,F401
from agents.learn import curves  # noqa: E402
from agents.learn.train import train  # noqa: E402
from agents.learn.wrappers import ErrorScaledAction, action_map_of, build_action_map  # noqa: E402

ENV = "vs_gym/PointsFace-v2"
TINY = {"gamma": 0.98, "learning_starts": 50, "batch_size": 32, "buffer_size": 2000, "policy_kwargs":
        "dict(net_arch=[16])", "env_wrapper": [{"agents.learn.train.ShapedReward": {"bonus": 10.0}},
                                                {"agents.learn.wrappers.ErrorScaledAction": {"ref_px": 100.0,
                                                                                        "floor": 0.05}}]}
RUN = {"eval_freq": 100, "eval_episodes": 2, "save_freq": 100, "progress_bar": False}


def row(seed: int, t: int, s: float, algo: str = "sac") -> dict:
    return {"env_id": ENV, "robot": "free", "algo": algo, "seed": seed, "timesteps": t, "success_rate": s,
            "episodes": 10, "mean_return": -1.0, "median_final_error_px": 1.5, "wall_clock_s": 2.0 * t,
            "run": f"r{seed}"}


def test_best_row_is_the_checkpoint_each_kind_of_run_saves_as_best_model(tmp_path):
    """``best_model.zip`` is SB3's first evaluation with the best mean return for a training run, and the first
    iteration with the best validation success for an imitation run: ``best_row`` follows the run's own rule (one
    rule for both would ship and report the wrong checkpoint's success)."""
    rows = [{**row(0, 100 * k, s), "mean_return": r} for k, (s, r) in
            enumerate([(0.04, -15.0), (0.84, -22.0), (0.84, -20.0), (0.32, -42.0)])]
    for kind, cfg, want in (("train", {"algo": "ppo"}, 0), ("imitate", {"algo": "ppo", "imitation": {}}, 100)):
        run = tmp_path / kind
        run.mkdir()
        (run / "config.yaml").write_text(yaml.safe_dump(cfg))
        assert curves.best_row(run, rows)["timesteps"] == want, kind
    with pytest.raises(ValueError, match="no evaluation rows"):
        curves.best_row(tmp_path / "train", [])


# ---------------------------------------------------------------------------------------------- statistics
def test_iqm_and_its_stratified_bootstrap_interval():
    rows = [row(s, 100, v) for s, v in enumerate([0.0, 0.4, 0.6, 1.0])] + [row(s, 50, 0.0) for s in range(4)]
    (a,) = curves.aggregate(rows, reps=500)
    assert a["seeds"] == 4 and a["timesteps"] == 100
    assert a["final"] == {"r0": 0.0, "r1": 0.4, "r2": 0.6, "r3": 1.0}  # the last evaluation of each run
    assert a["iqm"] == pytest.approx(0.5)  # the mean of the middle two of four
    assert 0.0 <= a["ci_low"] <= a["iqm"] <= a["ci_high"] <= 1.0 and a["ci_high"] - a["ci_low"] > 0.1
    (one,) = curves.aggregate([row(0, 10, 0.7)], reps=100)
    assert one["iqm"] == one["ci_low"] == one["ci_high"] == pytest.approx(0.7)  # one seed: no spread


def test_curve_band_is_the_mean_over_seeds_at_common_steps():
    rows = [row(0, 10, 0.0), row(0, 20, 1.0), row(1, 10, 1.0), row(1, 20, 1.0), row(1, 30, 1.0)]
    band = curves.curve_band(rows)
    assert band["timesteps"].tolist() == [10, 20]  # seed 0 never reached 30
    assert band["mean"].tolist() == [0.5, 1.0]
    assert band["low"][0] <= 0.5 <= band["high"][0] and band["low"][1] == band["high"][1] == 1.0


def test_csv_round_trip_merge_and_bad_files(tmp_path):
    path = tmp_path / "lc.csv"
    curves.write_csv([row(1, 20, 0.5), row(0, 10, 0.25)], path)
    back = curves.read_csv(path)
    assert [(r["seed"], r["timesteps"]) for r in back] == [(0, 10), (1, 20)]  # sorted
    assert back[0]["success_rate"] == 0.25 and isinstance(back[0]["timesteps"], int)
    merged = curves.merge(back, [row(1, 30, 1.0)])  # run r1 replaced, r0 kept
    assert sorted((r["seed"], r["timesteps"]) for r in merged) == [(0, 10), (1, 30)]
    bad = tmp_path / "bad.csv"
    bad.write_text("env_id,robot\nx,y\n")
    with pytest.raises(ValueError, match="missing column"):
        curves.read_csv(bad)
    curves.write_csv([row(0, 10, 0.5)], bad)
    bad.write_text(bad.read_text().replace(",0.5,", ",1.5,"))
    with pytest.raises(ValueError, match="success_rate 1.5"):
        curves.read_csv(bad)
    fig = curves.plot([row(0, 10, 0.0), row(0, 20, 1.0), row(1, 10, 0.5), row(1, 20, 1.0)], tmp_path / "c.png")
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert curves.main(["collect", str(tmp_path / "nothing"), "--out", str(path)]) == 2


# ---------------------------------------------------------------------------------------------- training
def test_training_writes_one_row_per_evaluation_on_fixed_validation_starts(tmp_path):
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(yaml.safe_dump({ENV: {**TINY, "learning_starts": 10_000}}))  # no learning: a constant policy
    out = tmp_path / "run"
    train("sac", ENV, n_timesteps=300, config=cfg, out=out, seed=3, **RUN)
    rows = curves.run_rows(out)
    assert [r["timesteps"] for r in rows] == [100, 200, 300]
    assert {(r["env_id"], r["robot"], r["algo"], r["seed"], r["run"]) for r in rows} == {(ENV, "free", "sac", 3,
                                                                                          "run")}
    # the same policy on the same validation starts: every evaluation identical
    assert len({(r["mean_return"], r["median_final_error_px"]) for r in rows}) == 1
    assert all(r["episodes"] == 2 and not math.isnan(r["median_final_error_px"]) for r in rows)
    walls = [r["wall_clock_s"] for r in rows]
    assert walls == sorted(walls) and walls[0] > 0
    # resume: rows after the checkpoint are dropped, the clock goes on
    (out / "checkpoints" / "ckpt_300_steps.zip").unlink()
    train("sac", ENV, n_timesteps=400, out=out, resume=True, **RUN)
    again = curves.run_rows(out)
    assert [r["timesteps"] for r in again] == [100, 200, 300, 400]
    assert again[-1]["wall_clock_s"] > walls[-1]
    target = tmp_path / "lc.csv"
    assert curves.main(["collect", str(out), "--out", str(target)]) == 0
    assert len(curves.read_csv(target)) == 4


# ---------------------------------------------------------------------------------------------- action maps
def test_error_scaled_action_is_the_gain_times_the_action():
    env = ErrorScaledAction(gym.make(ENV, robot="free"), ref_px=100.0, floor=0.05)
    obs, info = env.reset(seed=4)
    a = np.array([0.5, -0.5, 0.2, 0.1, -0.1, 1.0], dtype=np.float32)
    g = min(max(info["feature_error_px"] / 100.0, 0.05), 1.0)  # the info's error: an independent computation
    np.testing.assert_allclose(env.transform(a, obs), a * g, rtol=1e-5)
    far = np.clip(np.array([300.0, 50.0, 0.0]) / 100.0, 0.05, 1.0)
    np.testing.assert_allclose(ErrorScaledAction.gain([300.0, 50.0, 0.0], 100.0, 0.05), far)
    ref = gym.make(ENV, robot="free")
    ref.reset(seed=4)
    o1, *_ = env.step(a)
    o2, *_ = ref.step(a * g)
    np.testing.assert_array_equal(o1["achieved_goal"], o2["achieved_goal"])
    for bad in ({"ref_px": 0.0}, {"floor": 0.0}, {"floor": 2.0}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            ErrorScaledAction(gym.make(ENV, robot="free"), **bad)
    with pytest.raises(ValueError, match="unknown action map 'Evil'"):
        build_action_map({"class": "Evil"}, ref)
    with pytest.raises(ValueError, match="kwargs"):
        build_action_map({"class": "ErrorScaledAction", "kwargs": {"ref_px": "os.system"}}, ref)
    assert action_map_of([(ErrorScaledAction, {"ref_px": 50})]) == {"class": "ErrorScaledAction",
                                                                     "kwargs": {"ref_px": 50.0}}


def test_native_batch_applies_the_action_map_as_single_envs_do():
    from agents.learn.train import make_env
    from agents.learn.vector import make_vec_env

    maps = [(ErrorScaledAction, {"ref_px": 80.0, "floor": 0.1})]
    venv = make_vec_env(ENV, 3, seed=7, reward_wrappers=maps)
    singles = [make_env(ENV, {"robot": "free"}, maps, seed=7 + i) for i in range(3)]
    obs = venv.reset()
    single_obs = [e.reset(seed=7 + i)[0] for i, e in enumerate(singles)]
    rng = np.random.default_rng(0)
    for _ in range(15):
        act = rng.uniform(-1, 1, (3, 6)).astype(np.float32)
        obs, _, done, _ = venv.step(act)
        for i, e in enumerate(singles):
            o, _, term, trunc, _ = e.step(act[i])
            if term or trunc:
                o, _ = e.reset()
            single_obs[i] = o
        if done.any():
            break
        for i in range(3):
            np.testing.assert_allclose(obs["achieved_goal"][i], single_obs[i]["achieved_goal"], atol=1e-6)


def test_shipped_agent_records_and_applies_its_action_map(tmp_path):
    from agents.learn.zoo import load_agent, ship_agent

    cfg = tmp_path / "tiny.yaml"
    cfg.write_text(yaml.safe_dump({ENV: TINY}))
    out = tmp_path / "run"
    train("sac", ENV, n_timesteps=100, config=cfg, out=out, **{**RUN, "eval_freq": 1000})
    path = ship_agent(out, zoo_dir=tmp_path / "zoo")
    desc = yaml.safe_load(Path(path).read_text())
    assert desc["action_map"] == {"class": "ErrorScaledAction", "kwargs": {"ref_px": 100.0, "floor": 0.05}}
    env = gym.make(ENV, robot="free")
    obs, info = env.reset(seed=2)
    safe = load_agent(str(path), ENV, env)
    raw = load_agent(str(out / "model.zip"), ENV, env)
    g = min(max(info["feature_error_px"] / 100.0, 0.05), 1.0)
    a_safe, _ = safe.predict(obs)
    a_raw, _ = raw.predict(obs)
    plain, _ = raw.model.predict(obs, deterministic=True)
    np.testing.assert_allclose(a_safe, a_raw, atol=1e-6)
    np.testing.assert_allclose(a_raw, np.clip(plain, -1, 1) * g, rtol=1e-5)


def test_pixel_policy_sees_the_image_and_the_goal_not_the_current_features():
    from stable_baselines3 import PPO

    from agents.learn.policies import PixelGoalFeatures, PPOPixelPolicy

    env = gym.make(ENV, robot="free", obs_mode="pixels", image_size=(48, 48))
    model = PPO(PPOPixelPolicy, env, n_steps=8, batch_size=8, seed=0, device="cpu")
    obs, _ = env.reset(seed=1)
    a, _ = model.predict(obs, deterministic=True)
    moved = {**obs, "achieved_goal": obs["achieved_goal"] + 0.5}
    np.testing.assert_array_equal(model.predict(moved, deterministic=True)[0], a)  # current features unused
    other = {**obs, "pixels": np.zeros_like(obs["pixels"])}
    assert not np.array_equal(model.predict(other, deterministic=True)[0], a)  # the image is used
    with pytest.raises(ValueError, match="obs_mode='pixels'"):
        PixelGoalFeatures(gym.make(ENV, robot="free").observation_space)


def test_train_to_target_stops_at_the_target_and_excludes_evaluation_time():
    """The training benchmarks' clock: evaluations every ``every_s`` of training time, stop at the target."""
    import time

    from stable_baselines3 import PPO

    model = PPO("MultiInputPolicy", gym.make("vs_gym/PointsFace-v2", robot="free"), n_steps=16, batch_size=16,
                n_epochs=1, device="cpu", seed=0)
    rates = iter([0.0, 0.5, 0.9, 1.0])

    def evaluate() -> float:
        time.sleep(1.0)  # evaluation time, not training time
        return next(rates)

    log = curves.train_to_target(model, evaluate, budget_s=60.0, every_s=0.01, target=0.9, label="test")
    assert [r for _, _, r in log] == [0.0, 0.5, 0.9]  # stopped at the first evaluation at the target
    times = [t for t, _, _ in log]
    assert times == sorted(times) and times[-1] < 2.0  # not the 2 s of sleeps before it
    assert [s for _, s, _ in log] == sorted(s for _, s, _ in log) and log[-1][1] >= log[0][1]


def test_tier_column_groups_and_reads_files_without_it(tmp_path):
    """Rows of a run on another tier are another group (IQM per env x tier); a CSV written before the column
    existed reads as the easy tier."""
    rows = [{**row(s, 1000, 0.5 + 0.1 * s), "tier": tier, "run": f"r{s}-{tier}"} for s in range(3)
            for tier in ("easy", "occluded")]
    path = curves.write_csv(rows, tmp_path / "lc.csv")
    back = curves.read_csv(path)
    assert {r["tier"] for r in back} == {"easy", "occluded"}
    agg = curves.aggregate(back, reps=200)
    assert [(a["tier"], a["seeds"]) for a in agg] == [("easy", 3), ("occluded", 3)]
    old = tmp_path / "old.csv"
    old.write_text(",".join(c for c in curves.COLUMNS if c != "tier")
                   + "\nvs_gym/PointsFace-v2,free,sac,0,1000,0.5,20,-1,2,1.0,r0\n")
    assert curves.read_csv(old)[0]["tier"] == "easy"


def test_curve_band_puts_runs_evaluated_at_other_steps_on_one_grid():
    """Two runs with different evaluation steps: the band spans the steps both cover, each run held at its last
    evaluation between its own steps."""
    rows = [{**row(0, t, v), "run": "a"} for t, v in ((100, 0.2), (300, 0.6))]
    rows += [{**row(1, t, v), "run": "b"} for t, v in ((150, 0.4), (350, 0.8))]
    band = curves.curve_band(rows, reps=100)
    assert band["timesteps"].tolist() == [150, 300]
    np.testing.assert_allclose(band["mean"], [(0.2 + 0.4) / 2, (0.6 + 0.4) / 2])
