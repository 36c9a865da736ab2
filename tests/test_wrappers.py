"""Robustness wrappers: deterministic per seed, and doing what they claim."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import vs_gym  # noqa: F401  (registers the ids)
from vs_gym.wrappers import (
    ActionLatency,
    CalibrationError,
    DetectionDropout,
    FeatureNoise,
    ImageNoise,
    feature_blocks,
    perturbed_camera,
    renormalize,
)

ACTION = np.array([0.2, -0.1, 0.1, 0.05, -0.05, 0.1], dtype=np.float32)


def rollout(env: gym.Env, seed: int, steps: int = 10) -> tuple[list[dict], list[dict], list[float]]:
    obs, info = env.reset(seed=seed)
    obs_l, info_l, rew = [obs], [info], []
    for _ in range(steps):
        obs, r, terminated, truncated, info = env.step(ACTION)
        obs_l.append(obs)
        info_l.append(info)
        rew.append(r)
        if terminated or truncated:
            break
    return obs_l, info_l, rew


def same(a: list[dict], b: list[dict]) -> bool:
    return len(a) == len(b) and all(
        x.keys() == y.keys() and all(np.array_equal(x[k], y[k]) for k in x) for x, y in zip(a, b)
    )


WRAPPERS = {
    "noise": lambda e: FeatureNoise(e, sigma_px=2.0, sigma_moment=0.01),
    "dropout": lambda e: DetectionDropout(e, p=0.3),
    "calibration": lambda e: CalibrationError(e, rel_error=0.05),
    "robust": lambda e: DetectionDropout(FeatureNoise(ActionLatency(CalibrationError(e, rel_error=0.03)), 0.5), 0.02),
}


@pytest.mark.parametrize("name", list(WRAPPERS))
@pytest.mark.parametrize("env_id", ["vs_gym/PointsFace-v2", "vs_gym/CirclePoint-v2"])
def test_wrappers_are_deterministic_per_seed(name: str, env_id: str) -> None:
    make = lambda: WRAPPERS[name](gym.make(env_id, robot="free"))  # noqa: E731
    a, b, c = rollout(make(), 7), rollout(make(), 7), rollout(make(), 8)
    assert same(a[0], b[0]) and a[2] == b[2]
    assert not same(a[0], c[0])


@pytest.mark.parametrize("name", list(WRAPPERS))
def test_wrappers_are_deterministic_on_the_panda(name: str) -> None:
    env = WRAPPERS[name](gym.make("vs_gym/ThreeSpheres-v2", robot="panda"))
    a, b = rollout(env, 7, 5), rollout(env, 7, 5)
    assert same(a[0], b[0]) and a[2] == b[2]
    env.close()


def test_feature_noise_has_the_claimed_standard_deviation() -> None:
    env = FeatureNoise(gym.make("vs_gym/PointsFace-v2", robot="free"), sigma_px=1.5)
    cam = env.unwrapped.camera
    env.reset(seed=0)
    dev = []
    for _ in range(150):
        obs, r, terminated, truncated, info = env.step(np.zeros(6, dtype=np.float32))
        dev.append(info["features_px"] - info["features_px_true"])
        s_px = np.asarray(obs["achieved_goal"], dtype=float) * np.repeat([[cam.fx, cam.fy]], 4, 0).ravel()
        assert np.allclose(s_px + np.tile([cam.cx, cam.cy], 4), info["features_px"], atol=1e-3)
        assert np.array_equal(obs["observation"], obs["achieved_goal"])
    std = np.std(np.array(dev))
    assert 1.3 < std < 1.7
    env.close()


def test_zero_noise_is_the_identity() -> None:
    a = rollout(FeatureNoise(gym.make("vs_gym/ThreeSpheres-v2", robot="free"), sigma_px=0.0), 3)
    b = rollout(gym.make("vs_gym/ThreeSpheres-v2", robot="free"), 3)
    assert all(np.allclose(x["achieved_goal"], y["achieved_goal"], atol=1e-6) for x, y in zip(a[0], b[0]))


def test_feature_blocks_cover_every_component_once() -> None:
    for env_id in vs_gym.ENV_IDS:
        u = gym.make(env_id, robot="free").unwrapped
        idx = np.concatenate(feature_blocks(u.model.target))
        assert np.array_equal(np.sort(idx), np.arange(u.features.dim))


def test_dropout_hold_keeps_the_last_value_of_lost_blocks() -> None:
    env = DetectionDropout(gym.make("vs_gym/PointsFace-v2", robot="free"), p=0.4, mode="hold")
    obs, info = env.reset(seed=1)
    prev = obs["achieved_goal"].copy()
    n_lost, n_all = 0, 0
    for _ in range(60):
        obs, r, terminated, truncated, info = env.step(np.zeros(6, dtype=np.float32))
        s = obs["achieved_goal"]
        true = (info["features_px_true"] - env.unwrapped._feat_offset) / env.unwrapped._feat_scale
        for b, blk in enumerate(env.blocks):
            if b in info["dropped"]:
                assert np.array_equal(s[blk], prev[blk])
            else:
                assert np.allclose(s[blk], true[blk], atol=1e-6)
        n_lost += len(info["dropped"])
        n_all += len(env.blocks)
        prev = s.copy()
        assert not terminated
    assert 0.3 < n_lost / n_all < 0.5
    env.close()


def test_dropout_terminate_ends_the_episode_with_occlusion_and_the_penalty() -> None:
    env = DetectionDropout(gym.make("vs_gym/CirclePoint-v2", robot="free"), p=1.0, mode="terminate")
    env.reset(seed=2)
    obs, r, terminated, truncated, info = env.step(np.zeros(6, dtype=np.float32))
    assert terminated and info["termination_reason"] == "occlusion" and not info["is_success"]
    assert r <= -env.unwrapped.scenario.failure_penalty
    env = DetectionDropout(gym.make("vs_gym/CirclePoint-v2", robot="free"), p=0.0, mode="terminate")
    a = rollout(env, 2, 5)
    b = rollout(gym.make("vs_gym/CirclePoint-v2", robot="free"), 2, 5)
    assert a[2] == b[2]
    with pytest.raises(ValueError):
        DetectionDropout(gym.make("vs_gym/CirclePoint-v2", robot="free"), mode="sometimes")


def test_renormalize_is_the_pixel_round_trip() -> None:
    env = gym.make("vs_gym/CirclePoint-v2", robot="free")
    u = env.unwrapped
    cam = u.camera
    model_cam = perturbed_camera(cam, [0.04, -0.03, 0.02, -0.05])
    s = u.model.desired_features
    s2 = renormalize(s, u.features, cam, model_cam)
    # independent closed form (circle: xg, yg, n20, n11, n02, xm, ym): x' = (fx x + cx - cx') / fx', moments rescaled
    t, m = cam, model_cam
    kx, ky = t.fx / m.fx, t.fy / m.fy
    ref = np.array([
        (t.fx * s[0] + t.cx - m.cx) / m.fx, (t.fy * s[1] + t.cy - m.cy) / m.fy,
        s[2] * kx**2, s[3] * kx * ky, s[4] * ky**2,
        (t.fx * s[5] + t.cx - m.cx) / m.fx, (t.fy * s[6] + t.cy - m.cy) / m.fy,
    ])
    assert u.features.kinds == ("x", "y", "n20", "n11", "n02", "x", "y")
    assert np.allclose(s2, ref, rtol=1e-12, atol=1e-12)
    assert np.allclose(renormalize(s2, u.features, model_cam, cam), s)


def test_calibration_error_perturbs_the_model_not_the_simulator() -> None:
    plain = gym.make("vs_gym/PointsFace-v2", robot="free")
    env = CalibrationError(gym.make("vs_gym/PointsFace-v2", robot="free"), rel_error=0.05)
    a, b = rollout(env, 3, 8), rollout(plain, 3, 8)
    u = env.unwrapped
    true, model = u.camera, u.model.camera
    assert model is env.model_camera and model != true
    e = np.array([model.fx / true.fx, model.fy / true.fy, model.cx / true.cx, model.cy / true.cy]) - 1.0
    assert np.allclose(e, env.errors) and np.all(np.abs(e) <= 0.05) and np.any(np.abs(e) > 1e-3)
    # the simulator's projection and rewards are untouched; the controller's features are re-normalised
    for x, _y, ix, iy in zip(a[0], b[0], a[1], b[1]):
        assert np.allclose(ix["features_px_true"], iy["features_px_true"])
        assert np.allclose(ix["features_px"], iy["features_px"])
        sc2, off2 = u.features.pixel_affine(model)
        assert np.allclose(np.asarray(x["achieved_goal"], dtype=float) * sc2 + off2, ix["features_px"], atol=1e-3)
        assert np.allclose(np.asarray(x["desired_goal"], dtype=float) * sc2 + off2,
                           u.model.desired_features * u._feat_scale + u._feat_offset, atol=1e-3)
    assert a[2] == b[2]


def test_calibration_error_resampling() -> None:
    env = CalibrationError(gym.make("vs_gym/PointsFace-v2", robot="free"), rel_error=0.1, resample="once")
    env.reset(seed=0)
    e0 = env.errors.copy()
    env.reset(seed=1)
    assert np.array_equal(env.errors, e0)
    env = CalibrationError(gym.make("vs_gym/PointsFace-v2", robot="free"), rel_error=0.1)
    env.reset(seed=0)
    e0 = env.errors.copy()
    env.reset()
    assert not np.array_equal(env.errors, e0)
    env = CalibrationError(gym.make("vs_gym/PointsFace-v2", robot="free"), errors=[0.01, 0.02, 0.03, 0.04])
    env.reset(seed=5)
    assert np.allclose(env.errors, [0.01, 0.02, 0.03, 0.04])


def test_image_noise_is_deterministic_and_has_the_claimed_noise() -> None:
    make = lambda **kw: ImageNoise(  # noqa: E731
        gym.make("vs_gym/PointsFace-v2", robot="free", obs_mode="pixels", image_size=(64, 48)), **kw
    )
    a, b, c = rollout(make(), 4, 4), rollout(make(), 4, 4), rollout(make(), 5, 4)
    assert same(a[0], b[0]) and not same(a[0], c[0])
    clean = rollout(gym.make("vs_gym/PointsFace-v2", robot="free", obs_mode="pixels", image_size=(64, 48)), 4, 4)[0]
    noisy = rollout(make(noise_std=6.0, brightness=0.0, color=0.0, gradient=0.0), 4, 4)[0]
    d = np.concatenate([n["pixels"].astype(float) - c["pixels"] for n, c in zip(noisy, clean)])
    mid = d[np.abs(d) < 40]  # values clipped at 255 are excluded by construction (white is rare here)
    assert 5.0 < mid.std() < 7.0 and abs(mid.mean()) < 0.5
    lit = rollout(make(noise_std=0.0, brightness=0.3, color=0.0, gradient=0.0), 4, 1)[0]
    ratio = lit[0]["pixels"].astype(float).mean() / clean[0]["pixels"].astype(float).mean()
    assert abs(ratio - 1.0) > 1e-3 and 0.69 < ratio < 1.31


def test_image_noise_reaches_rendered_features() -> None:
    def make() -> gym.Env:
        return gym.make("vs_gym/PointsFace-v2", robot="free", feature_source="rendered", image_size=(320, 240))

    env = ImageNoise(make(), noise_std=40.0, brightness=0.2)  # strong: some marker pixels lose their hue
    plain = make()
    _, ia, _ = rollout(env, 1, 5)
    _, ib, _ = rollout(plain, 1, 5)
    da = [np.abs(x["features_px"] - x["features_px_true"]).max() for x in ia[1:]]
    db = [np.abs(x["features_px"] - x["features_px_true"]).max() for x in ib[1:]]
    assert da != db, "the measured features come from the perturbed image"
    assert max(da) < 5.0, "noisy images still give usable features"
    with pytest.raises(ValueError):
        ImageNoise(gym.make("vs_gym/PointsFace-v2", robot="free"))


def test_action_latency_executes_each_action_one_step_late() -> None:
    """Against an independent replay: the latency env's trajectory equals the plain env's driven by the actions
    shifted by one step (zero first)."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.3, 0.3, (12, 6)).astype(np.float32)
    late = ActionLatency(gym.make("vs_gym/PointsFace-v2", robot="free"), steps=1)
    plain = gym.make("vs_gym/PointsFace-v2", robot="free")
    late.reset(seed=4)
    plain.reset(seed=4)
    shifted = [np.zeros(6, dtype=np.float32), *actions[:-1]]
    for a, b in zip(actions, shifted):
        o1, r1, t1, _, i1 = late.step(a)
        o2, r2, t2, _, i2 = plain.step(b)
        assert np.array_equal(i1["executed_action"], b)
        assert np.array_equal(i1["target_pose_cam"], i2["target_pose_cam"]) and r1 == r2 and t1 == t2
    late.reset(seed=4)  # a reset empties the queue: the camera starts at rest again
    assert np.array_equal(late.step(actions[0])[4]["executed_action"], np.zeros(6, dtype=np.float32))


@pytest.mark.parametrize("bad", [0, -1, 1.5, True, "1"])
def test_action_latency_refuses_a_bad_step_count(bad) -> None:
    with pytest.raises(ValueError, match="latency steps"):
        ActionLatency(gym.make("vs_gym/PointsFace-v2", robot="free"), steps=bad)


def test_error_scaled_action_inverse_gives_back_the_command():
    """``transform(inverse(v))`` is ``v`` wherever ``|v| <= g(e)`` (the gain), and saturates at ``g(e)`` beyond."""
    from agents.learn.wrappers import ErrorScaledAction

    env = gym.make("vs_gym/PointsFace-v2", robot="free")
    m = ErrorScaledAction(env, ref_px=5.0, floor=0.005)
    rng = np.random.default_rng(0)
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        for _ in range(3):
            e = float(env.unwrapped.error_px(obs["achieved_goal"], obs["desired_goal"]))
            g = float(m.gain(e, 5.0, 0.005))
            v = rng.uniform(-1, 1, 6) * g
            np.testing.assert_allclose(m.transform(m.inverse(v, obs), obs), v, rtol=1e-5, atol=1e-7)
            w = np.sign(v) * np.minimum(1.0, 2.0 * g)  # beyond the gain: saturates at g
            np.testing.assert_allclose(np.abs(m.transform(m.inverse(w, obs), obs)), g, rtol=1e-5)
            obs = env.step(v * 0.5)[0]
    env.close()
