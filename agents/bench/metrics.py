"""What an episode measures (its record's fields, camera path and key points) and the summary of a list of
episode records (the leaderboard's numbers)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

OUTCOMES = ("success", "fov", "occlusion", "self_occlusion", "collision", "timeout")
EPISODE_FIELDS = (
    "episode", "seed", "outcome", "termination_reason", "success", "steps", "time_to_success_s", "initial_error_px",
    "final_error_px", "final_pose_error_m", "final_pose_error_rad", "path_length_m", "straight_line_m", "path_ratio",
    "min_fov_margin_px", "step_time_ms", "first_step_time_ms", "planning_time_ms", "initial_pose", "goal_pose",
    "policy_info",
)
#: the episode fields that depend on the machine (measured compute time), not on the suite and policy
EPISODE_TIMING_FIELDS = ("step_time_ms", "first_step_time_ms", "planning_time_ms", "step_times_ms")
#: a precise success: the episode succeeds and ends within these of the goal pose (camera centre, rotation)
PRECISE_POSE_M, PRECISE_POSE_DEG = 0.005, 1.0


def camera_position(cTo: np.ndarray) -> np.ndarray:
    """Camera centre in the target frame: ``-R^T t`` of ``cTo``."""
    cTo = np.asarray(cTo, dtype=float)
    return -cTo[:3, :3].T @ cTo[:3, 3]


def keypoints_px(env: Any, cTo: np.ndarray) -> np.ndarray:
    """Image key points (k, 2) in pixels of the true pose ``cTo`` (conventions, 'Key points'); NaN if not imaged."""
    with np.errstate(all="ignore"):
        try:
            kp = env.camera.to_pixels(env.features.keypoints(env.features.project(np.asarray(cTo, dtype=float))))
        except (ValueError, FloatingPointError, np.linalg.LinAlgError):
            kp = None
    if kp is None or not np.all(np.isfinite(kp)):
        n = env.features.keypoints(env.model.desired_features).shape[0]
        return np.full((n, 2), np.nan)
    return kp



def _median(xs: list[float]) -> float | None:
    xs = [x for x in xs if x is not None and math.isfinite(x)]
    return float(np.median(xs)) if xs else None


#: the targets of the benchmark hold on a whole suite and on its first this-many starts (a shorter run's figure)
FIRST_STARTS = 20


def is_precise(e: dict[str, Any]) -> bool:
    """A success that ends within :data:`PRECISE_POSE_M` and :data:`PRECISE_POSE_DEG` of the goal pose."""
    return bool(e["success"]) and e["final_pose_error_m"] <= PRECISE_POSE_M \
        and math.degrees(e["final_pose_error_rad"]) <= PRECISE_POSE_DEG


def _rate(episodes: list[dict[str, Any]], hit: Any) -> float:
    return 100.0 * sum(bool(hit(e)) for e in episodes) / len(episodes) if episodes else 0.0


def summarize(episodes: list[dict[str, Any]]) -> dict[str, Any]:
    """Leaderboard numbers of a list of episode metrics (rates in percent; ``*_first20_pct``: over the first
    :data:`FIRST_STARTS` episodes, the suite's first starts, where the run has more)."""
    n = len(episodes)
    pct = lambda k: 100.0 * sum(e["outcome"] == k for e in episodes) / n if n else 0.0  # noqa: E731
    succ = [e for e in episodes if e["success"]]
    first = sorted(episodes, key=lambda e: e.get("episode", 0))[:FIRST_STARTS]
    later = [t for e in episodes for t in e.get("step_times_ms", ())]
    return {
        "episodes": n,
        **{f"{k}_pct": pct(k) for k in OUTCOMES},
        "precise_success_pct": _rate(episodes, is_precise),
        "success_first20_pct": _rate(first, lambda e: e["success"]),
        "precise_success_first20_pct": _rate(first, is_precise),
        "median_steps_success": _median([e["steps"] for e in succ]),
        "median_time_to_success_s": _median([e["time_to_success_s"] for e in succ]),
        "median_final_error_px": _median([e["final_error_px"] for e in episodes]),
        "median_final_pose_error_mm": _median([1e3 * e["final_pose_error_m"] for e in episodes]),
        "median_final_pose_error_deg": _median([math.degrees(e["final_pose_error_rad"]) for e in episodes]),
        "median_path_ratio_success": _median([e["path_ratio"] for e in succ]),
        "mean_step_time_ms": float(np.mean([e["step_time_ms"] for e in episodes])) if n else None,
        "planning_time_ms": _median([e.get("planning_time_ms", e.get("first_step_time_ms")) for e in episodes]),
        "median_step_time_ms": _median(later),
        "min_fov_margin_px": float(min(e["min_fov_margin_px"] for e in episodes)) if n else None,
    }


