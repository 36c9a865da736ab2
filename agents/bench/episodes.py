"""``vs-gym evaluate``: run one policy on a fixed suite of initial conditions (:mod:`agents.bench.suites`).

Episode ``i`` of a suite resets with ``seed + i`` and ``options={"initial_pose": cTo}`` (plus ``goal_pose``), so every
policy sees the same starts, and every episode record carries its ``initial_pose``: it can be replayed alone.
:func:`evaluate_policy` is a pure function of (suite, policy): same inputs, same outputs (up to the measured compute
time). The policy factory (:func:`make_policy`) builds a baseline or loads a learned agent.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import baselines
import vs_gym
from agents.bench.metrics import camera_position, keypoints_px, summarize
from agents.bench.results import jsonable
from agents.bench.suites import Suite, make_suite_env, suite_goals, suite_starts
from agents.learn.zoo import load_agent, observation_kwargs, trained_task_version
from agents.policyspec import PolicySpec, label_of


def policy_observation(spec: str, suite: Suite) -> dict[str, Any]:
    """The env keyword arguments the policy ``spec`` observes through (``{}`` for most). ValueError where they
    would change the suite's task: an ``image_size`` on a suite that measures its features in the rendered image."""

    kw = observation_kwargs(spec, suite.env_id, suite.robot, suite.agent_tier)
    size = kw.get("image_size")
    if size is not None and suite.env_kwargs.get("feature_source") == "rendered" \
            and tuple(suite.env_kwargs.get("image_size") or ()) != tuple(size):
        raise ValueError(f"{spec} observes {size[0]}x{size[1]} images, but suite {suite.name!r} measures its "
                         "features in the rendered image (feature_source='rendered'): another image size would "
                         "change the task")
    return kw



# ---------------------------------------------------------------------------------------------- policies
def policy_label(spec: str | PolicySpec) -> str:
    """A file-name-safe label of a policy spec (``runs/x/model.zip`` -> ``runs_x_model``; ``.json`` alike); see
    :func:`agents.policyspec.label_of` (also used for other names, e.g. suites)."""
    return spec.label if isinstance(spec, PolicySpec) else label_of(spec)


def make_policy(spec: str | PolicySpec, env: gym.Env, env_id: str, policy_kwargs: dict[str, Any] | None = None,
                tier: str | None = None) -> Any:
    """``NAME`` (``baselines.make``, with ``policy_kwargs`` over the gains tuned for ``tier``), ``PATH.zip``,
    ``PATH.json`` (a safe agent) or ``zoo:ALGO`` (:meth:`agents.policyspec.PolicySpec.parse`; the agent of ``tier``,
    see :func:`agents.learn.zoo.zoo_path`) -> an object with ``reset`` and ``predict``."""
    ps = PolicySpec.parse(spec)
    if ps.is_agent:
        if policy_kwargs:
            raise ValueError(f"policy options {sorted(policy_kwargs)} apply to analytic policies, not {ps.text!r}")
        return load_agent(ps, env_id, env, tier=tier)

    try:
        return baselines.make(ps.name, env, tier=tier, **(policy_kwargs or {}))
    except ImportError as e:
        raise ValueError(f"policy {ps.text!r} is not available: {e}") from e


# ---------------------------------------------------------------------------------------------- evaluation
def run_episode(env: gym.Env, policy: Any, cTo0: np.ndarray, seed: int, goal_pose: np.ndarray | None = None,
                on_step: Callable[[gym.Env, dict[str, Any]], None] | None = None,
                ) -> tuple[dict[str, Any], dict[str, Any]]:
    """One episode from ``cTo0`` (and ``goal_pose``, default the scenario's): (metrics, trajectory with
    ``keypoints_px`` (T+1,k,2) and ``camera`` (T+1,3)). ``metrics["initial_pose"]`` (and ``goal_pose``) with
    ``seed`` replay the episode: ``run_episode(env, policy, metrics["initial_pose"], metrics["seed"])``.
    ``on_step(env, info)`` is called after the reset and after every step (e.g.
    :class:`agents.bench.video.EpisodeVideo`)."""
    options: dict[str, Any] = {"initial_pose": np.array(cTo0, dtype=float)}
    if goal_pose is not None:
        options["goal_pose"] = np.array(goal_pose, dtype=float)
    obs, info = env.reset(seed=seed, options=options)
    if hasattr(policy, "reset"):
        policy.reset()
    if hasattr(policy, "observe_info"):
        policy.observe_info(info)
    u = env.unwrapped
    if on_step is not None:
        on_step(env, info)
    feats, cams = [keypoints_px(u, info["target_pose_cam"])], [camera_position(info["target_pose_cam"])]
    err0 = float(info["feature_error_px"])
    margin = float(info["min_fov_margin_px"])
    compute, steps, reason, truncated = 0.0, 0, None, False
    step_times: list[float] = []
    while True:
        t0 = time.perf_counter()
        action, _ = policy.predict(obs, deterministic=True)
        dt_compute = time.perf_counter() - t0
        compute += dt_compute
        step_times.append(dt_compute)
        action = np.clip(np.asarray(action, dtype=np.float32).reshape(env.action_space.shape), -1.0, 1.0)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
        if hasattr(policy, "observe_info"):
            policy.observe_info(info)
        if on_step is not None:
            on_step(env, info)
        feats.append(keypoints_px(u, info["target_pose_cam"]))
        cams.append(camera_position(info["target_pose_cam"]))
        margin = min(margin, float(info["min_fov_margin_px"]))
        if terminated or truncated:
            reason = info.get("termination_reason") if terminated else None
            break
    cams_a = np.array(cams)
    goal_cam = camera_position(u.model.goal_pose)
    path = float(np.sum(np.linalg.norm(np.diff(cams_a, axis=0), axis=1)))
    straight = float(np.linalg.norm(goal_cam - cams_a[0]))
    success = bool(info.get("is_success", False))
    pinfo = policy.policy_info() if hasattr(policy, "policy_info") else {}
    metrics = {
        "seed": int(seed),
        "outcome": reason if reason is not None else "timeout",
        "termination_reason": reason,
        "success": success,
        "steps": steps,
        "time_to_success_s": steps * float(u.model.dt) if success else None,  # the hold steps included
        "initial_error_px": err0,
        "final_error_px": float(info["feature_error_px"]),
        "final_pose_error_m": float(info["pose_error_m"]),
        "final_pose_error_rad": float(info["pose_error_rad"]),
        "path_length_m": path,
        "straight_line_m": straight,
        "path_ratio": path / straight if straight > 1e-9 else float("nan"),
        "min_fov_margin_px": margin,
        "step_time_ms": 1e3 * compute / max(steps, 1),
        "first_step_time_ms": 1e3 * step_times[0],  # a planner plans here
        "step_times_ms": [round(1e3 * t, 4) for t in step_times[1:]],  # every later step (the pooled median)
        "initial_pose": np.array(cTo0, dtype=float).tolist(),
    }
    if goal_pose is not None:
        metrics["goal_pose"] = np.array(goal_pose, dtype=float).tolist()
    # planning: the policy's own planning time where it reports one (the visibility planner plans after its
    # probing steps on CirclePoint), else the first step's compute time (where a planner plans)
    planned = pinfo.get("planning_time_s")
    metrics["planning_time_ms"] = 1e3 * float(planned) if planned is not None else metrics["first_step_time_ms"]
    if pinfo:
        metrics["policy_info"] = jsonable(pinfo)
    goal_kp = keypoints_px(u, u.model.goal_pose)
    traj = {"keypoints_px": np.array(feats), "camera": cams_a, "goal_camera": goal_cam, "goal_keypoints_px": goal_kp}
    return metrics, traj


def evaluate_policy(suite: Suite, spec: str, record: bool = False, policy_kwargs: dict[str, Any] | None = None,
                    video: str | Path | None = None, video_episode: int = 0) -> dict[str, Any]:
    """Run the policy ``spec`` on every start of ``suite``; ``{"suite", "policy", "summary", "episodes"}``
    (plus ``"trajectories"`` when ``record``). ``video``: a folder; episode ``video_episode`` is filmed to
    ``video/<policy label>_ep<K>.mp4`` (:mod:`agents.bench.video`; its path is ``result["video"]``).
    :mod:`agents.bench.backends` runs the same episodes in parallel chunks (:func:`run_episodes`) and assembles the same
    result (:func:`make_result`)."""
    if video is not None and (isinstance(video_episode, bool) or not isinstance(video_episode, int)
                              or not 0 <= video_episode < suite.episodes):
        raise ValueError(f"--video-episode {video_episode} is outside the suite's {suite.episodes} episodes")
    films: list[str] = []
    episodes, trajs = run_episodes(suite, spec, range(suite.episodes), record, policy_kwargs,
                                   video=video, video_episode=video_episode, films=films)
    result = make_result(suite, spec, episodes, trajs, record, policy_kwargs)
    if films:
        result["video"] = films[0]
    return result


def run_episodes(suite: Suite, spec: str, indices: Any, record: bool = False,
                 policy_kwargs: dict[str, Any] | None = None, video: str | Path | None = None,
                 video_episode: int = 0, films: list[str] | None = None
                 ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Episodes ``indices`` of ``suite`` with a fresh env and policy: (episode records, trajectories if ``record``).
    Every episode resets with its own seed and start, so any split of the indices gives the same records. With
    ``video``, episode ``video_episode`` (if among ``indices``) is filmed; its path is appended to ``films``."""
    starts, goals = suite_starts(suite), suite_goals(suite)
    env = make_suite_env(suite, policy_observation(spec, suite))
    film = None
    try:
        policy = make_policy(spec, env, suite.env_id, policy_kwargs, suite.agent_tier)
        episodes, trajs = [], []
        for i in indices:
            on_step = None
            if video is not None and i == video_episode:
                label = policy_label(spec)
                # lazy: agents.bench.video loads PyBullet (vs_gym.imaging.views, ~35 ms), whose build banner would
                # print on every command's stdout
                from agents.bench.video import EpisodeVideo, video_path

                film = on_step = EpisodeVideo(video_path(video, label, i), label, 1.0 / float(env.unwrapped.model.dt))
            m, tr = run_episode(env, policy, starts[i], suite.seed + i, goals[i], on_step=on_step)
            if on_step is not None:
                path = film.close()
                film = None
                if films is not None:
                    films.append(str(path))
            episodes.append({"episode": i, **m})
            if record:
                trajs.append(tr)
    except BaseException:
        if film is not None:
            film.abort()
        raise
    finally:
        env.close()
    return episodes, trajs


def display_name(result: dict[str, Any]) -> str:
    """A result's policy as tables show it: ``zoo:sac (trained on v1)`` for an agent trained on an older task."""
    old = result.get("trained_on_task")
    return f"{result['policy']} (trained on {old})" if old else str(result["policy"])


def make_result(suite: Suite, spec: str, episodes: list[dict[str, Any]], trajs: list[dict[str, Any]],
                record: bool = False, policy_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """The result dict of :func:`evaluate_policy` from its episode records (in episode order)."""
    result = {"suite": asdict(suite), "policy": str(spec), "summary": summarize(episodes), "episodes": episodes}
    trained = trained_task_version(spec, suite.env_id, suite.robot, suite.agent_tier)
    if trained is not None and trained < vs_gym.TASK_VERSION:
        result["trained_on_task"] = f"v{trained}"  # an agent trained before the task changed (tables mark it)
    if policy_kwargs:
        result["policy_kwargs"] = dict(policy_kwargs)
    ps = PolicySpec.parse(spec)
    if not ps.is_agent and ps.name in baselines.POLICIES:  # the shipped gains this cell used (its tier's, if any)
        result["tuned_gains"] = baselines.tuned_gains(ps.name, suite.env_id, suite.robot, suite.agent_tier)
    if record:
        result["trajectories"] = trajs
    return result


