"""Training that survives SIGINT/SIGTERM, resumes (appended history, fallback, refusals), RL Zoo-format configs."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

pytest.importorskip("stable_baselines3")

from agents import cli  # noqa: E402
from agents.bench.episodes import evaluate_policy  # noqa: E402
from agents.bench.suites import Suite  # noqa: E402
from agents.learn.train import checkpoints, latest_checkpoint, load_hyperparams, train  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
ENV = "vs_gym/PointsFace-v2"
TINY = {"normalize": "dict(norm_obs=True, norm_reward=False)", "gamma": 0.98, "learning_starts": 50,
        "batch_size": 32, "buffer_size": 2000, "policy_kwargs": "dict(net_arch=[16])",
        "env_wrapper": [{"agents.learn.train.ShapedReward": {"scale_px": 100.0, "cap": 3.0, "bonus": 10.0}}]}
RUN = {"eval_freq": 100, "eval_episodes": 1, "save_freq": 100, "progress_bar": False}


def tiny(tmp_path: Path, **extra) -> Path:
    path = tmp_path / "sac-tiny.yaml"
    path.write_text(yaml.safe_dump({ENV: {**TINY, **extra}}))
    return path


def history(out: Path) -> list[int]:
    return [int(t) for t in np.load(out / "eval" / "evaluations.npz")["timesteps"]]


def suite(episodes: int = 1) -> Suite:
    return Suite(name="t", env_id=ENV, env_kwargs={"robot": "free"}, seed=5, episodes=episodes, max_steps=20)


# ---------------------------------------------------------------------------------------------- signals
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_saves_a_checkpoint_and_resume_continues_with_appended_history(tmp_path, sig):
    cfg, out = tiny(tmp_path), tmp_path / "run"
    cmd = [sys.executable, "-m", "agents.cli", "train", "--algo", "sac", "--env", ENV, "--config", str(cfg),
           "--out", str(out), "-n", "1000000", "--eval-freq", "100", "--eval-episodes", "1",
           "--save-freq", "1000000", "--no-progress"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 120
        while not (out / "eval" / "evaluations.npz").is_file():  # stepping: the first evaluation (100 steps) is in
            assert proc.poll() is None, proc.communicate()
            assert time.time() < deadline, "training never started stepping"
            time.sleep(0.2)
        assert latest_checkpoint(out) is None  # interrupted before the first periodic checkpoint
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 128 + sig, err
    assert "Resume with:" in err and "--resume" in err and "Traceback" not in err
    save_s = float(re.search(r"saved in ([0-9.]+) s", err).group(1))
    assert save_s < 10
    ckpt, steps = latest_checkpoint(out)
    assert steps >= 100
    for kind in ("replay_buffer", "vecnormalize"):
        assert (ckpt.parent / f"ckpt_{kind}_{steps}_steps.pkl").is_file()
    assert not list(out.rglob("*.tmp"))
    meta1 = json.loads((out / "metadata.json").read_text())
    assert meta1["interrupted"] and meta1["timesteps"] == steps
    first = history(out)
    assert first and first[0] == 100
    # a plain rerun is refused with a hint; --resume continues to the new target
    assert cli.main(["train", "--algo", "sac", "--env", ENV, "--out", str(out)]) == 2
    target = steps + 150
    train("sac", ENV, n_timesteps=target, out=out, resume=True, **RUN)
    meta2 = json.loads((out / "metadata.json").read_text())
    assert meta2["timesteps"] == target and meta2["resumed_from"] == steps and not meta2["interrupted"]
    assert meta2["wall_clock_s"] > meta1["wall_clock_s"] and meta2["sessions"] == 2
    second = history(out)
    assert second[: len([t for t in first if t <= steps])] == [t for t in first if t <= steps]  # appended
    assert second[-1] == target and len(second) > len(first) - 1
    assert yaml.safe_load((out / "config.yaml").read_text())["hyperparams"]["n_timesteps"] == target
    print(f"\n{signal.Signals(sig).name}: checkpoint of {steps} steps saved in {save_s:.3f} s")


# ---------------------------------------------------------------------------------------------- resume
def test_truncated_last_checkpoint_falls_back_to_the_previous_one(tmp_path):
    out = tmp_path / "run"
    train("sac", ENV, n_timesteps=200, config=tiny(tmp_path), out=out, **RUN)
    assert [n for _, n in checkpoints(out)] == [200, 100]
    last = out / "checkpoints" / "ckpt_200_steps.zip"
    last.write_bytes(last.read_bytes()[: last.stat().st_size // 2])
    with pytest.warns(RuntimeWarning, match="ckpt_200_steps.zip is unreadable"):
        train("sac", ENV, n_timesteps=300, out=out, resume=True, **RUN)
    meta = json.loads((out / "metadata.json").read_text())
    assert meta["resumed_from"] == 100 and meta["timesteps"] == 300
    assert history(out) == [100, 200, 300]  # the evaluation after the lost checkpoint is redone, not duplicated


def test_resume_refuses_other_env_kwargs_or_hyperparameters(tmp_path, capsys):
    out = tmp_path / "run"
    cfg = tiny(tmp_path)
    train("sac", ENV, n_timesteps=100, config=cfg, out=out, **RUN)
    with pytest.raises(ValueError, match="feature_noise_px"):
        train("sac", ENV, n_timesteps=200, out=out, resume=True, env_kwargs={"feature_noise_px": 1.0}, **RUN)
    other = tmp_path / "other"
    other.mkdir()
    with pytest.raises(ValueError, match=r"gamma: 0\.98 \(run\) vs 0\.9 \(now\)"):
        train("sac", ENV, n_timesteps=200, out=out, resume=True, config=tiny(other, gamma=0.9), **RUN)
    args = ["train", "--algo", "sac", "--env", ENV, "--out", str(out), "--resume", "--env-kwargs", "robot=panda"]
    assert cli.main(args) == 2
    assert "robot: 'free' (run) vs 'panda' (now)" in capsys.readouterr().err
    # the same config and env kwargs are accepted
    train("sac", ENV, n_timesteps=150, out=out, resume=True, config=cfg, env_kwargs={"robot": "free"}, **RUN)
    assert latest_checkpoint(out)[1] == 150


def test_short_run_evaluates_at_the_end_and_best_model_loads_in_evaluate(tmp_path):
    out = tmp_path / "run"
    train("sac", ENV, n_timesteps=120, config=tiny(tmp_path), out=out, **{**RUN, "eval_freq": 10_000})
    assert history(out) == [120]
    cfg = yaml.safe_load((out / "config.yaml").read_text())
    assert "n_timesteps" not in cfg and cfg["hyperparams"]["n_timesteps"] == 120
    assert (out / "best_model.zip").is_file() and (out / "best_model.vecnormalize.pkl").is_file()
    res = evaluate_policy(suite(), str(out / "best_model.zip"))
    assert 1 <= res["episodes"][0]["steps"] <= 20
    assert load_hyperparams("sac", ENV, out / "config.yaml")["n_timesteps"] == 120


def test_checkpoints_are_written_atomically(tmp_path, monkeypatch):
    """A save that dies half-way leaves the previous file intact and no partial file behind."""
    from agents.learn import train as tr

    path = tmp_path / "f.bin"
    path.write_bytes(b"old")

    def dies(f):
        f.write(b"partial")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        tr.atomic_write(path, dies)
    assert path.read_bytes() == b"old" and os.listdir(tmp_path) == ["f.bin"]


def test_old_vs_gym_only_keys_name_their_replacement(tmp_path):
    path = tmp_path / "old.yaml"
    path.write_text(yaml.safe_dump({ENV: {"her": True, "reward_shaping": {"cap": 2.0}}}))
    with pytest.raises(ValueError, match="HerReplayBuffer.*ShapedReward"):
        load_hyperparams("sac", ENV, path)
    path.write_text(yaml.safe_dump({ENV: {"policy_kwargs": {"features_extractor": "error"}}}))
    with pytest.raises(ValueError, match="ErrorPolicy"):
        load_hyperparams("sac", ENV, path)


# ---------------------------------------------------------------------------------------------- RL Zoo
@pytest.mark.parametrize("algo", ["sac", "td3", "ppo"])
def test_shipped_configs_are_complete_zoo_entries(algo):
    data = yaml.safe_load((ROOT / "agents" / "configs" / f"{algo}.yaml").read_text())
    import vs_gym

    assert set(vs_gym.ENV_IDS) <= set(data)
    for env_id in vs_gym.ENV_IDS:
        hp = data[env_id]
        assert {"policy", "n_timesteps", "n_envs", "normalize", "policy_kwargs", "env_wrapper"} <= set(hp)
        assert isinstance(hp["policy_kwargs"], str) and env_id in hp["policy_kwargs"]
        assert hp["policy"] == f"agents.learn.policies.{algo.upper()}ErrorPolicy"
        if algo != "ppo":
            assert hp["replay_buffer_class"] == "HerReplayBuffer" and isinstance(hp["replay_buffer_kwargs"], str)


def test_rl_zoo_trains_from_the_shipped_config(tmp_path):
    pytest.importorskip("rl_zoo3")
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "sac", "--env", ENV, "--gym-packages", "vs_gym",
           "--conf-file", "agents/configs/sac.yaml", "--env-kwargs", "robot:'free'", "-n", "300",
           "--eval-freq", "-1", "-f", str(tmp_path / "logs"), "--seed", "1", "--log-interval", "-1"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    model = next((tmp_path / "logs" / "sac").rglob("vs_gym-PointsFace-v2.zip"))
    from stable_baselines3 import SAC

    m = SAC.load(model, device="cpu", custom_objects={"replay_buffer_class": None, "replay_buffer_kwargs": {}})
    assert type(m.policy).__name__ == "SACErrorPolicy"
    assert type(m.policy.actor.features_extractor).__name__ == "ErrorFeatures"
    assert m.num_timesteps >= 300
    # vs-gym evaluate of the Zoo's model applies the action map the Zoo trained it with (its <env>/config.yml)
    from agents.learn.zoo import load_agent

    agent = load_agent(str(model), ENV, robot="free")
    assert type(agent.action_map).__name__ == "ErrorScaledAction"

    # vs-gym train makes the same agent from the same entry and seed: the Zoo's ExperimentManager preprocesses both
    # (agents.learn.zoo_manager); 300 steps are before learning_starts, so both hold their initial weights
    ours = train("sac", ENV, n_timesteps=300, seed=1, out=tmp_path / "ours", eval_freq=10_000, eval_episodes=1,
                 save_freq=10_000, progress_bar=False)
    mine = SAC.load(ours, device="cpu", custom_objects={"replay_buffer_class": None, "replay_buffer_kwargs": {}})
    a, b = m.policy.state_dict(), mine.policy.state_dict()
    assert a.keys() == b.keys() and all(bool((a[k] == b[k]).all()) for k in a)  # bit for bit
    for key in ("gamma", "batch_size", "buffer_size", "learning_starts", "tau", "gradient_steps", "target_entropy"):
        assert getattr(m, key) == getattr(mine, key), key
    assert m.train_freq == mine.train_freq and m.replay_buffer_kwargs == mine.replay_buffer_kwargs
    assert [m.lr_schedule(p) for p in (1.0, 0.5, 0.0)] == [mine.lr_schedule(p) for p in (1.0, 0.5, 0.0)]
    assert m.policy.actor.features_extractor.scale.tolist() == mine.policy.actor.features_extractor.scale.tolist()
    theirs = load_agent(str(ours), ENV, robot="free").action_map
    assert (type(theirs), vars(theirs).get("ref_px"), vars(theirs).get("floor")) == (
        type(agent.action_map), vars(agent.action_map).get("ref_px"), vars(agent.action_map).get("floor"))


def test_a_model_without_a_run_config_says_its_action_map_is_not_applied(tmp_path, capsys):
    from stable_baselines3 import SAC

    from agents.learn.zoo import load_agent

    env = gym.make(ENV, robot="free")
    SAC("MultiInputPolicy", env, learning_starts=10, buffer_size=100, device="cpu").save(tmp_path / "sac.zip")
    agent = load_agent(str(tmp_path / "sac.zip"), ENV, env=env)  # the algorithm from the file name
    assert agent.action_map is None and "action map" in capsys.readouterr().err
    env.close()


def test_zoo_linear_schedules_are_read_and_bad_ones_named():
    """``lin_<x>`` becomes the Zoo's own linear schedule (rl_zoo3's preprocessing, as under python -m
    rl_zoo3.train); a malformed schedule is refused naming its key before the Zoo sees it."""
    from agents.learn.train import build_model_kwargs, load_hyperparams

    env = gym.make(ENV, robot="free")
    try:
        hp = load_hyperparams("sac", ENV)
        _, kw = build_model_kwargs("sac", {**hp, "learning_rate": "lin_0.0005"}, env)
        lr = kw["learning_rate"]
        assert type(lr).__module__.startswith("rl_zoo3") and [lr(p) for p in (1.0, 0.5, 0.0)] == [5e-4, 2.5e-4, 0.0]
        _, kw = build_model_kwargs("sac", {**hp, "learning_rate": 3e-4}, env)
        assert kw["learning_rate"](0.5) == 3e-4
        for bad in ("lin_fast", "exp_0.1", "0.001"):
            with pytest.raises(ValueError, match=f"learning_rate: '{bad}'"):
                build_model_kwargs("sac", {**hp, "learning_rate": bad}, env)
    finally:
        env.close()


def test_auto_vector_env_is_the_native_batch_where_it_applies():
    import gymnasium as gym

    from agents.learn.train import ShapedReward, resolve_vec
    from agents.learn.wrappers import ErrorScaledAction

    maps = [(ShapedReward, {}), (ErrorScaledAction, {})]
    assert resolve_vec(None, {"robot": "free"}, maps) == "native"
    assert resolve_vec("auto", {}, maps) == "native"  # vs-gym train's default robot is the free camera
    assert resolve_vec("auto", {"robot": "panda"}, maps) == "subproc"
    assert resolve_vec("auto", {"robot": "free", "obs_mode": "pixels"}) == "subproc"
    assert resolve_vec("auto", {"robot": "free"}, [(gym.wrappers.ClipAction, {})]) == "subproc"
    assert resolve_vec("dummy", {"robot": "free"}) == "dummy"
    with pytest.raises(ValueError, match="unknown vec 'fast'"):
        resolve_vec("fast", {})


# ---------------------------------------------------------------------------------------------- --init-from
TINY_PPO = {"policy": "MultiInputPolicy", "n_envs": 2, "n_steps": 16, "batch_size": 16, "n_epochs": 1,
            "normalize": False, "policy_kwargs": "dict(net_arch=[16], log_std_init=-2.0)"}


def _ppo_config(tmp_path: Path, name: str, **extra) -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump({ENV: {**TINY_PPO, **extra}}))
    return path


def test_init_from_copies_every_weight_but_the_configs_log_std(tmp_path, capsys):
    from stable_baselines3 import PPO

    first = train("ppo", ENV, n_timesteps=32, config=_ppo_config(tmp_path, "a.yaml"), out=tmp_path / "a", **RUN)
    source = PPO.load(first, device="cpu").policy.state_dict()
    # learning rate 0: the fine-tuning run's update leaves the copied weights as they are
    cfg = _ppo_config(tmp_path, "b.yaml", learning_rate=0.0,
                      policy_kwargs="dict(net_arch=[16], log_std_init=-3.0)")
    args = ["train", "--algo", "ppo", "--env", ENV, "-n", "32", "--config", str(cfg), "--out", str(tmp_path / "b"),
            "--init-from", str(first), "--eval-freq", "100", "--eval-episodes", "1", "--no-progress"]
    assert cli.main(args) == 0
    assert "loaded with pickle" in capsys.readouterr().err  # a .zip is unpickled: the CLI says so
    tuned = PPO.load(tmp_path / "b" / "model.zip", device="cpu").policy.state_dict()
    assert source.keys() == tuned.keys()
    for k in source:
        if k == "log_std":
            assert bool((tuned[k] == -3.0).all()) and bool((source[k] > -2.5).all())
        else:
            assert bool((tuned[k] == source[k]).all()), k
    run = yaml.safe_load((tmp_path / "b" / "config.yaml").read_text())
    assert run["init_from"]["path"] == str(first) and len(run["init_from"]["sha256"]) == 64


def test_init_from_refuses_another_network_algorithm_or_resume_and_writes_nothing(tmp_path):
    first = train("ppo", ENV, n_timesteps=32, config=_ppo_config(tmp_path, "a.yaml"), out=tmp_path / "a", **RUN)
    wider = _ppo_config(tmp_path, "w.yaml", policy_kwargs="dict(net_arch=[32])")
    with pytest.raises(ValueError, match=r"--init-from .*model\.zip: weight .* has shape"):
        train("ppo", ENV, n_timesteps=32, config=wider, out=tmp_path / "w", init_from=first, **RUN)
    assert not (tmp_path / "w").exists()
    with pytest.raises(ValueError, match="not a sac model"):
        train("sac", ENV, n_timesteps=32, config=tiny(tmp_path), out=tmp_path / "s", init_from=first, **RUN)
    with pytest.raises(ValueError, match="--resume continues"):
        train("ppo", ENV, n_timesteps=64, out=tmp_path / "a", resume=True, init_from=first, **RUN)
    with pytest.raises(FileNotFoundError, match="no such file"):
        train("ppo", ENV, n_timesteps=32, out=tmp_path / "n", init_from=tmp_path / "missing.zip", **RUN)
    shipped = ROOT / "agents" / "zoo" / "pointsface" / "free" / "sac.json"
    with pytest.raises(ValueError, match="a sac agent, not ppo"):
        train("ppo", ENV, n_timesteps=32, out=tmp_path / "j", init_from=shipped, **RUN)
    assert not any((tmp_path / d).exists() for d in ("s", "n", "j"))
    # a model trained with VecNormalize (the tiny SAC config normalises): its statistics would be lost, refused
    normed = train("sac", ENV, n_timesteps=60, config=tiny(tmp_path), out=tmp_path / "v", **RUN)
    for model in (normed, tmp_path / "v" / "best_model.zip"):
        with pytest.raises(ValueError, match="normalises its observations"):
            train("sac", ENV, n_timesteps=32, config=tiny(tmp_path), out=tmp_path / "vv", init_from=model, **RUN)
    assert not (tmp_path / "vv").exists()


def test_critic_warmup_holds_the_actor_still_and_is_refused_where_there_is_none(tmp_path):
    from stable_baselines3 import SAC

    kw = {"custom_objects": {"replay_buffer_class": None, "replay_buffer_kwargs": {}}, "device": "cpu"}
    cfg = tiny(tmp_path, normalize=False)
    first = train("sac", ENV, n_timesteps=60, config=cfg, out=tmp_path / "a", **RUN)
    start = SAC.load(first, **kw).policy.state_dict()

    def changed(out: Path) -> tuple[bool, bool]:
        after = SAC.load(out / "model.zip", **kw).policy.state_dict()
        moved = {k for k in start if not bool((after[k] == start[k]).all())}
        return any(k.startswith("actor.") for k in moved), any(k.startswith("critic.") for k in moved)

    # 150 steps after learning_starts 50: about 100 gradient updates, all inside a warm-up of 1000
    train("sac", ENV, n_timesteps=150, config=cfg, out=tmp_path / "w", init_from=first, critic_warmup=1000, **RUN)
    assert changed(tmp_path / "w") == (False, True)
    assert yaml.safe_load((tmp_path / "w" / "config.yaml").read_text())["run"]["critic_warmup"] == 1000
    train("sac", ENV, n_timesteps=150, config=cfg, out=tmp_path / "f", init_from=first, **RUN)
    assert changed(tmp_path / "f") == (True, True)
    with pytest.raises(ValueError, match="--critic-warmup: ppo has no separate actor"):
        train("ppo", ENV, n_timesteps=32, config=_ppo_config(tmp_path, "p.yaml"), out=tmp_path / "p",
              critic_warmup=10, **RUN)
    with pytest.raises(ValueError, match="--critic-warmup must be a non-negative integer"):
        train("sac", ENV, n_timesteps=32, config=cfg, out=tmp_path / "n", critic_warmup=-1, **RUN)
    assert not (tmp_path / "p").exists() and not (tmp_path / "n").exists()
