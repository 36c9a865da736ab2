"""Bad input gets a clear error that names the bad value, never a silent clip or a crash deep inside."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import yaml

from vs_gym.scenarios import SCENARIO_DIR, ScenarioError, load_scenario


@pytest.fixture()
def env():
    e = gym.make("vs_gym/PointsFace-v2", robot="free")
    e.reset(seed=0)
    yield e
    e.close()


@pytest.mark.parametrize(
    "action, match",
    [
        (np.array([np.nan, 0, 0, 0, 0, 0]), "NaN or inf"),
        (np.array([0, 0, np.inf, 0, 0, 0]), "NaN or inf"),
        (np.zeros(5), r"shape \(6,\)"),
        (np.zeros((1, 6)), r"shape \(6,\)"),
        (np.array([3.0, 0, 0, 0, 0, 0]), r"\[-1, 1\]"),
        ("fast", "6 numbers"),
    ],
)
def test_bad_actions(env, action, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        env.unwrapped.step(action)


def test_step_before_reset() -> None:
    e = gym.make("vs_gym/PointsFace-v2", robot="free").unwrapped
    with pytest.raises(RuntimeError, match="reset"):
        e.step(np.zeros(6))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(robot="ur5"), r"robot='ur5'.*'free', 'panda'"),
        (dict(control="torque"), r"control='torque'.*'twist', 'joints'"),
        (dict(control="joints"), "needs robot='panda'"),
        (dict(reward_type="shaped"), r"reward_type='shaped'.*'dense', 'sparse'"),
        (dict(obs_mode="depth"), r"obs_mode='depth'"),
        (dict(feature_source="magic"), r"feature_source='magic'"),
        (dict(feature_noise_px=-1.0), "feature_noise_px"),
        (dict(feature_noise_px=float("nan")), "feature_noise_px"),
        (dict(image_size=(0, 10)), "image_size"),
        (dict(image_size=(100_000, 100_000)), "100000"),
        (dict(render_mode="ansi"), "render_mode='ansi'"),
        (dict(speed=3), r"unknown keyword argument\(s\) \['speed'\]"),
        (dict(scenario="nowhere"), r"unknown scenario 'nowhere'.*pointsface"),
    ],
)
def test_bad_env_kwargs(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        gym.make("vs_gym/PointsFace-v2", **{"robot": "free", **kwargs})


def test_bad_reset_options(env) -> None:
    with pytest.raises(ValueError, match=r"unknown reset option\(s\) \['start'\]"):
        env.reset(options={"start": np.eye(4)})
    with pytest.raises(ValueError, match="4x4"):
        env.reset(options={"initial_pose": np.eye(3)})
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(ValueError, match="rigid"):
        env.reset(options={"initial_pose": bad})
    behind = np.eye(4)
    behind[2, 3] = -0.3
    with pytest.raises(ValueError, match="initial_pose is not visible: fov"):
        env.reset(options={"initial_pose": behind})
    away = np.diag([1.0, -1.0, -1.0, 1.0])
    away[2, 3] = 0.35
    with pytest.raises(ValueError, match="initial_pose is not visible: self_occlusion"):
        env.reset(options={"initial_pose": away})
    with pytest.raises(ValueError, match="goal_pose is not visible"):
        env.reset(options={"goal_pose": behind})


def _write(tmp_path: Path, data, name: str = "s.yaml") -> Path:
    p = tmp_path / name
    p.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return p


def _base() -> dict:
    return yaml.safe_load((SCENARIO_DIR / "pointsface.yaml").read_text())


def test_missing_scenario_file(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="does not exist"):
        load_scenario(tmp_path / "missing.yaml")


def test_malformed_yaml_names_the_file(tmp_path: Path) -> None:
    p = _write(tmp_path, "name: [unclosed\n")
    with pytest.raises(ScenarioError, match=f"{p}.*not valid YAML"):
        load_scenario(p)


@pytest.mark.parametrize(
    "edit, key",
    [
        (lambda d: d.pop("dt"), "'dt'"),
        (lambda d: d.update(dt="fast"), "'dt'"),
        (lambda d: d.update(dt=-0.1), "'dt'"),
        (lambda d: d.update(colour="red"), "'colour'"),
        (lambda d: d["camera"].update(fx=-5.0), "'camera'"),
        (lambda d: d["camera"].update(focal=5.0), "'camera.focal'"),
        (lambda d: d["camera"].update(width=[640]), "'camera'"),  # the Camera's own check raises TypeError
        (lambda d: d["target"].update(kind="cube"), "'target'"),
        (lambda d: d["goal_pose"].update(translation=[0, 0]), "'goal_pose.translation'"),
        (lambda d: d["initial"].update(translation=[[0.1, -0.1], [0, 0], [0, 0]]), "'initial'"),
        (lambda d: d.update(max_episode_steps=0), "'max_episode_steps'"),
        (lambda d: d.update(obstacles=[{"shape": "cone", "position": [0, 0, 0]}]), r"'obstacles\[0\].shape'"),
    ],
)
def test_malformed_scenario_names_file_and_key(tmp_path: Path, edit, key: str) -> None:
    d = _base()
    edit(d)
    p = _write(tmp_path, d)
    with pytest.raises(ScenarioError, match=key) as err:
        load_scenario(p)
    assert str(p) in str(err.value)


def test_scenario_error_is_a_value_error_through_gym_make(tmp_path: Path) -> None:
    d = _base()
    d.pop("camera")
    with pytest.raises(ValueError, match="'camera'"):
        gym.make("vs_gym/PointsFace-v2", robot="free", scenario=str(_write(tmp_path, d)))


def test_custom_scenario_path_is_used(tmp_path: Path) -> None:
    d = _base()
    d["goal_pose"]["translation"] = [0.0, 0.0, 0.5]
    env = gym.make("vs_gym/PointsFace-v2", robot="free", scenario=str(_write(tmp_path, d)))
    assert env.unwrapped.model.goal_pose[2, 3] == pytest.approx(0.5)


# ---------------------------------------------------------------------------------------------- atomic reset
def test_a_failed_reset_leaves_the_env_needing_a_reset() -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot="free")
    obs, _ = env.reset(seed=0)
    env.step(np.zeros(6, dtype=np.float32))
    behind = np.eye(4)
    behind[2, 3] = -0.3  # target behind the camera
    for bad in ({"initial_pose": behind}, {"goal_pose": behind}, {"initial_pose": np.eye(3)}):
        with pytest.raises(ValueError):
            env.reset(seed=1, options=bad)
        with pytest.raises(RuntimeError, match="last reset"):
            env.step(np.zeros(6, dtype=np.float32))
    obs2, info = env.reset(seed=0)  # a good reset recovers, with the scenario's own goal
    assert np.array_equal(obs2["desired_goal"], obs["desired_goal"]) and info["steps"] == 0
    env.step(np.zeros(6, dtype=np.float32))


def test_an_unreachable_panda_goal_is_a_quick_value_error() -> None:
    import time

    env = gym.make("vs_gym/PointsFace-v2", robot="panda")
    far = np.eye(4)
    far[:3, 3] = [0.0, 0.0, 1.6]  # 1.6 m above the target: out of the arm's reach, but a visible view
    t0 = time.perf_counter()
    with pytest.raises(ValueError, match="goal_pose is not reachable"):
        env.reset(seed=0, options={"goal_pose": far})
    assert time.perf_counter() - t0 < 5.0  # was 39 s of start sampling, then a RuntimeError
    env.reset(seed=0)


@pytest.mark.parametrize("kwargs, match", [
    ({"image_size": (1, 1)}, "image_size"),
    ({"image_size": (15, 200)}, "image_size"),
    ({"scenario": 123}, "scenario=123"),
])
def test_more_bad_kwargs_name_the_key(kwargs: dict, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        gym.make("vs_gym/PointsFace-v2", robot="free", **kwargs)


def test_huge_feature_noise_keeps_observations_in_the_space() -> None:
    env = gym.make("vs_gym/PointsFace-v2", robot="free", feature_noise_px=1e6)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    obs, *_ = env.step(np.zeros(6, dtype=np.float32))
    assert env.observation_space.contains(obs)


@pytest.mark.parametrize("edit, key", [
    (("width: 640, height: 480", "width: 6000, height: 6000"), "camera"),
    (("failure_penalty: 100.0", "failure_penalty: -1000"), "failure_penalty"),
])
def test_more_bad_scenario_values_name_the_key(tmp_path, edit: tuple[str, str], key: str) -> None:
    from vs_gym.scenarios import ScenarioError, load_scenario

    text = open(load_scenario("pointsface").path).read()
    assert edit[0] in text
    p = tmp_path / "bad.yaml"
    p.write_text(text.replace(*edit))
    with pytest.raises(ScenarioError) as e:
        load_scenario(p)
    assert repr(key) in str(e.value)


def test_a_binary_scenario_file_is_a_clear_error(tmp_path) -> None:
    from vs_gym.scenarios import ScenarioError, load_scenario

    p = tmp_path / "bin.yaml"
    p.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ScenarioError, match="bin.yaml"):
        load_scenario(p)


def test_a_body_shape_the_target_does_not_draw_is_refused(tmp_path) -> None:
    from vs_gym.scenarios import ScenarioError, load_scenario

    p = tmp_path / "cyl.yaml"
    p.write_text(open(load_scenario("pointsface").path).read().replace("shape: box", "shape: cylinder"))
    with pytest.raises(ScenarioError, match="body.shape='cylinder'"):
        load_scenario(p)
