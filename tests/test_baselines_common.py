"""The policy contract, driven by the registry: every name in ``baselines.POLICIES`` x every env id it supports.

A policy whose module does not import yet (another engineer's work in progress) is skipped; ``ibvs`` and ``pbvs``
never are. Support is the class attribute ``supported_targets`` (Target classes, an isinstance test); a class
without it is probed by construction (``ValueError`` = unsupported) and flagged by
:func:`test_policy_declares_supported_targets`.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import baselines
import vs_gym
from vs_gym.targets import Target

OWN = ("ibvs", "pbvs")
TARGETS = {eid: vs_gym.load_scenario(name).target for eid, name in vs_gym.ENV_SCENARIOS.items()}




def supports(name: str, env_id: str) -> bool:
    cls = baselines.policy_class(name)
    kinds = getattr(cls, "supported_targets", None)
    if kinds is not None:
        return isinstance(TARGETS[env_id], kinds)
    try:
        cls(gym.make(env_id, robot="free"))
    except ValueError:
        return False
    return True


def _cases() -> list[Any]:
    out = []
    for name in baselines.POLICIES:
        for env_id in vs_gym.ENV_IDS:
            if supports(name, env_id):
                out.append(pytest.param(name, env_id, id=f"{name}-{env_id.split('/')[1]}"))
    return out


CASES = _cases()


class SpyInfo(dict):
    """An info dict that records every read (and holds a wrong pose, to make a read visible in the action)."""

    def __init__(self, *a: Any, **kw: Any) -> None:
        super().__init__(*a, **kw)
        self.reads: list[str] = []

    def __getitem__(self, k: Any) -> Any:
        self.reads.append(f"[{k!r}]")
        return super().__getitem__(k)

    def get(self, k: Any, default: Any = None) -> Any:
        self.reads.append(f"get({k!r})")
        return super().get(k, default)

    def __contains__(self, k: Any) -> bool:
        self.reads.append(f"in {k!r}")
        return super().__contains__(k)

    def __iter__(self):  # type: ignore[override]
        self.reads.append("iter")
        return super().__iter__()

    def keys(self):  # type: ignore[override]
        self.reads.append("keys")
        return super().keys()

    def items(self):  # type: ignore[override]
        self.reads.append("items")
        return super().items()

    def values(self):  # type: ignore[override]
        self.reads.append("values")
        return super().values()


def setup(name: str, env_id: str, seed: int = 0, **kw: Any):
    env = gym.make(env_id, robot="free")
    obs, info = env.reset(seed=seed)
    return env, baselines.make(name, env, **kw), obs, info


def check_action(env: gym.Env, a: Any, shape: tuple[int, ...] = (6,)) -> None:
    assert isinstance(a, np.ndarray) and a.dtype == np.float32 and a.shape == shape
    flat = a.reshape(-1, 6)
    for row in flat:
        assert env.action_space.contains(row), row
        assert np.all(np.isfinite(row))


# ---------------------------------------------------------------------------------------------- registry


def test_own_policies_import_and_support_every_env():
    for name in OWN:
        cls = baselines.policy_class(name)
        assert cls is not None and all(cls.supports(t) for t in TARGETS.values())
        assert all(supports(name, eid) for eid in vs_gym.ENV_IDS)


def test_make_unknown_name_raises_and_names_the_known_policies():
    env = gym.make(vs_gym.ENV_IDS[0], robot="free")
    with pytest.raises(ValueError) as err:
        baselines.make("nope", env)
    for name in baselines.POLICIES:
        assert repr(name) in str(err.value) or name in str(err.value)


@pytest.mark.parametrize("name", list(baselines.POLICIES))
def test_policy_declares_supported_targets(name):
    cls = baselines.policy_class(name)
    kinds = getattr(cls, "supported_targets", None)
    assert kinds is not None, f"{cls.__name__} should expose supported_targets = (PointsTarget, ...)"
    assert len(kinds) > 0 and all(isinstance(k, type) and issubclass(k, Target) for k in kinds)
    for env_id in vs_gym.ENV_IDS:  # an unsupported target is refused at construction
        if not isinstance(TARGETS[env_id], kinds):
            with pytest.raises(ValueError):
                cls(gym.make(env_id, robot="free"))


# ---------------------------------------------------------------------------------------------- contract


@pytest.mark.parametrize("name,env_id", CASES)
def test_predict_returns_float32_action_in_space(name, env_id):
    env, pol, obs, _ = setup(name, env_id)
    pol.reset()
    for _ in range(5):
        a, state = pol.predict(obs)
        check_action(env, a)
        assert state is None
        obs, _, term, trunc, _ = env.step(a)
        if term or trunc:
            break


@pytest.mark.parametrize("name,env_id", CASES)
def test_batched_observation_of_one(name, env_id):
    env, pol, obs, _ = setup(name, env_id, seed=1)
    pol.reset()
    a1, _ = pol.predict(obs)
    pol.reset()
    ab, _ = pol.predict({k: v[None] for k, v in obs.items()}, episode_start=np.array([True]))
    check_action(env, ab, (1, 6))
    np.testing.assert_array_equal(ab[0], a1)


@pytest.mark.parametrize("name,env_id", CASES)
def test_deterministic(name, env_id):
    env, pol, obs, _ = setup(name, env_id, seed=2)
    pol.reset()
    a1, _ = pol.predict(obs)
    pol.reset()
    a2, _ = pol.predict(obs)
    a3, _ = baselines.make(name, env).predict(obs)
    np.testing.assert_array_equal(a1, a2)
    np.testing.assert_array_equal(a1, a3)


@pytest.mark.parametrize("name,env_id", CASES)
def test_never_reads_info_without_oracle(name, env_id):
    env, pol, obs, info = setup(name, env_id, seed=3)
    ref = baselines.make(name, env)
    ref.reset()
    pol.reset()
    for _ in range(3):
        spy = SpyInfo(info)
        dict.__setitem__(spy, "target_pose_cam", np.eye(4))  # a wrong pose: reading it would change the action
        pol.observe_info(spy)
        a, _ = pol.predict(obs)
        a_ref, _ = ref.predict(obs)
        np.testing.assert_array_equal(a, a_ref)
        assert spy.reads == [], f"{name} read info without oracle_pose: {spy.reads}"
        obs, _, term, trunc, info = env.step(a)
        if term or trunc:
            break


@pytest.mark.parametrize("name,env_id", CASES)
def test_unknown_kwargs_raise(name, env_id):
    env = gym.make(env_id, robot="free")
    with pytest.raises(ValueError):
        baselines.make(name, env, no_such_option=1)


@pytest.mark.parametrize("env_id", vs_gym.ENV_IDS)
@pytest.mark.parametrize("name", OWN)
def test_oracle_pose_reads_the_true_pose(name, env_id):
    """With oracle_pose=True the pose-dependent laws act on info['target_pose_cam'] (and need it)."""
    kw = {"depth": "estimated", "interaction": "current"} if name == "ibvs" else {}
    env, pol, obs, info = setup(name, env_id, seed=4, oracle_pose=True, **kw)
    with pytest.raises(RuntimeError):
        pol.predict(obs)
    spy = SpyInfo(info)
    pol.observe_info(spy)
    a, _ = pol.predict(obs)
    check_action(env, a)
    assert any("target_pose_cam" in r for r in spy.reads)
    est, _ = baselines.make(name, env, **kw).predict(obs)  # the estimated pose is exact here
    np.testing.assert_allclose(a, est, atol=2e-3)


@pytest.mark.parametrize("env_id", ["vs_gym/PointsFace-v2", "vs_gym/CirclePoint-v2", "vs_gym/ThreeSpheres-v2"])
def test_settle_schedule_scales_the_twist_under_its_threshold_only(env_id: str) -> None:
    """``image_error_px`` is the largest key-point distance in pixels (checked against the key points taken to
    pixels by the camera, an independent route), measured through the *model's* camera; the schedule scales the
    twist only under ``settle_px``, and is off by default."""
    from vs_gym.wrappers import CalibrationError

    env = CalibrationError(gym.make(env_id, robot="free"), errors=(0.03, -0.02, 0.01, 0.02))
    try:
        obs, _ = env.reset(seed=5)
        p = baselines.make("ibvs", env, gain=2.0, settle_px=3.0, settle_scale=0.1)
        cam, feats = env.unwrapped.model.camera, env.unwrapped.model.target.features
        px = [cam.to_pixels(feats.keypoints(np.asarray(obs[k], dtype=float))) for k in ("achieved_goal",
                                                                                        "desired_goal")]
        assert p.image_error_px(obs) == pytest.approx(float(np.max(np.linalg.norm(px[0] - px[1], axis=-1))),
                                                      rel=1e-9)
        assert cam.fx != env.unwrapped.camera.fx  # the model's (perturbed) camera, not the simulator's
        xi = np.arange(1.0, 7.0)
        assert p.image_error_px(obs) > 3.0 and np.array_equal(p.scheduled(xi, obs), xi)
        g, a = (np.asarray(obs[k], dtype=float) for k in ("desired_goal", "achieved_goal"))
        near = {**obs, "achieved_goal": g + 1e-3 * (a - g)}  # a thousandth of the way from the goal
        assert p.image_error_px(near) < 3.0
        moved = {**obs, "desired_goal": a}  # another goal: the cached goal key points are not reused
        assert p.image_error_px(moved) == 0.0 and p.image_error_px(obs) > 3.0
        assert np.allclose(p.scheduled(xi, near), 0.1 * xi)
        assert np.allclose(p.predict(near)[0], p.action_of(0.1 * p.twist(near)))  # predict applies it
        off = baselines.policy_class("ibvs")(env, gain=2.0)  # the class default, without the shipped gains
        assert off.settle_px is None and np.array_equal(off.scheduled(xi, near), xi)
        for bad in ({"settle_px": -1.0}, {"settle_px": "2"}, {"settle_scale": 0.0}, {"settle_scale": 1.5}):
            with pytest.raises(ValueError, match=next(iter(bad))):
                baselines.make("ibvs", env, **bad)
    finally:
        env.close()
