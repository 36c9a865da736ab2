"""``VisualServoVectorEnv``: N free-camera :class:`~vs_gym.env.VisualServoEnv` episodes stepped as one batch.

``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point", robot="free", ...)`` builds it. Every step
quantity comes from the task core (:class:`vs_gym.core.task.TaskCore`, the single env's with N rows): the camera
update (SPEC I.8), features, visibility, the success test and the reward; this class keeps the state arrays, the
time limit, the autoreset and the starts. Starts come from a :class:`~vs_gym.start_queue.StartQueue`, sampled ahead
for many sub-envs at once, each sub-env's uniforms from its own ``np_random`` (so that starts equal
``SyncVectorEnv``'s on the same seeds); the candidates are checked as one batch.

Semantics are those of N single envs (``gym.make``, TimeLimit) in a ``SyncVectorEnv`` with the default autoreset
(``NEXT_STEP``): observations, rewards, terminations, truncations and the info keys (Gymnasium's vector format,
``_key`` masks) agree within float32 rounding. With ``feature_noise_px`` the noise of all envs comes from one
generator (seeded from the reset seed): equal in distribution, deterministic per seed.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from vs_gym.core.reasons import REASON_OBJECTS, REASONS
from vs_gym.core.starts import GeneratorTable
from vs_gym.env import MAX_START_TRIES, VisualServoEnv, check_seed
from vs_gym.obstacles import obstacle_observation, obstacle_table
from vs_gym.start_queue import StartQueue

Array = NDArray[np.float64]

__all__ = ["REASONS", "VisualServoVectorEnv", "unbatchable"]
#: what the batch cannot do, and the value it needs
_UNBATCHABLE = {"robot": "free", "control": "twist", "obs_mode": "features", "feature_source": "analytic",
                "render_mode": None}
_ALTERNATIVE = "use gym.make_vec(..., vectorization_mode='async') or 'sync' (one VisualServoEnv per sub-env)"


def unbatchable(env_kwargs: dict[str, Any]) -> str | None:
    """None if the native batch runs ``VisualServoEnv(**env_kwargs)``, else why not (naming the key and value)."""
    kw = {"robot": "panda", **env_kwargs}  # VisualServoEnv's default robot
    for key, need in _UNBATCHABLE.items():
        value = kw.get(key, need)
        if value != need:
            return (f"the native batch (vectorization_mode='vector_entry_point') needs {key}={need!r}, "
                    f"got {key}={value!r}")
    return None


class VisualServoVectorEnv(VectorEnv):
    """The native batch (module docstring). Keyword arguments are :class:`VisualServoEnv`'s plus ``num_envs``,
    ``max_episode_steps`` (the id's TimeLimit, passed by ``gym.make_vec``) and ``start_pool``.

    ``start_pool``: a sequence of start poses ``cTo`` (e.g. a training split's pool, :mod:`agents.learn.splits`);
    each start is then one of them, drawn uniformly by the sub-env's own generator (``np_random.integers(len)``,
    the draws of ``agents.learn.splits.StartPool`` around a single env on the same seeds) instead of the
    scenario's sampler. Every pose is checked once here as ``reset(options={"initial_pose": ...})`` checks it."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 1, max_episode_steps: int | None = None,
                 start_pool: Any = None, **env_kwargs: Any) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs={num_envs!r} must be an integer >= 1")
        if max_episode_steps is not None and (isinstance(max_episode_steps, bool) or not isinstance(
                max_episode_steps, (int, np.integer)) or max_episode_steps < 1):
            raise ValueError(f"max_episode_steps={max_episode_steps!r} must be None or an integer >= 1")
        env_kwargs.setdefault("robot", "panda")  # VisualServoEnv's default, refused below with the alternative
        why = unbatchable(env_kwargs)
        if why is not None:
            raise ValueError(f"{why}; {_ALTERNATIVE}")
        self._env = env = VisualServoEnv(**env_kwargs)  # validation, spaces, model, sampler: the template
        self.num_envs = int(num_envs)
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.single_observation_space = env.observation_space
        self.single_action_space = env.action_space
        self.observation_space = batch_space(env.observation_space, self.num_envs)
        self.action_space = batch_space(env.action_space, self.num_envs)
        self.render_mode = None
        self.scenario, self.model, self.features = env.scenario, env.model, env.features
        self.core = env.core  # the task, written once (vs_gym.core.task.TaskCore)
        self._obstacle_table = obstacle_table(self.scenario.obstacles) if env.obstacle_obs else None
        n = self.num_envs
        self._cone = env.start_cone
        self._goal32 = env.goal_observation
        self._noise_std = env.noise_std
        self._noisy = bool(self._noise_std.any())
        self._noise_rng = np.random.default_rng()
        self._rngs = GeneratorTable(n)  # each sub-env's start generator (None until the first reset)
        self._sampling = self.core.sampling(self.scenario.sampler, self.model.goal_pose,
                                            self.scenario.sampler.min_margin_px, self._cone)
        self._pool = None if start_pool is None else self._check_pool(start_pool)
        self._starts = StartQueue(n, self._sample_starts if self._pool is None else self._draw_pool,
                                  failure=f"could not sample a valid initial pose in {MAX_START_TRIES} tries")
        self._cTo = np.tile(np.eye(4), (n, 1, 1))
        self._s_obs = np.tile(self._goal32.astype(np.float64), (n, 1))
        self._hold = np.zeros(n, dtype=np.int64)
        self._anchor = np.zeros((n, 4, 4))  # each hold's first pose (success v2's settle test)
        self._steps = np.zeros(n, dtype=np.int64)
        self._autoreset = np.zeros(n, dtype=bool)
        self._needs_reset = True
        self._all = np.arange(n)

    # ------------------------------------------------------------------ Gymnasium VectorEnv API
    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[dict[str, Any], dict[str, Any]]:
        """Reset every sub-env: sub-env ``i`` is seeded with ``seed + i`` (a list: one seed each), as
        ``SyncVectorEnv`` does; ``None`` keeps each one's generator (a fresh random one the first time)."""
        n = self.num_envs
        self._needs_reset = True  # until this reset succeeds: whatever raises below leaves the batch needing one
        if options:
            raise ValueError(f"reset options {sorted(options)} are not supported by the native batch; {_ALTERNATIVE}")
        if seed is None:
            seeds: list[int | None] = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            check_seed(seed)
            seeds = [int(seed) + i for i in range(n)]
        elif isinstance(seed, (list, tuple, np.ndarray)):
            seeds = list(seed)
            if len(seeds) != n:
                raise ValueError(f"reset(seed=list) needs {n} seeds, got {len(seeds)}")
            for i, s_i in enumerate(seeds):  # every seed checked before any generator changes
                try:
                    check_seed(s_i)
                except ValueError as e:
                    raise ValueError(f"sub-env {i}: {e}") from None
        else:
            raise ValueError(f"seed={seed!r} must be None, an integer >= 0 or a list of {n} of them")
        reseeded = [i for i, s in enumerate(seeds) if s is not None or self._rngs[i] is None]
        for i in reseeded:
            self._rngs[i] = gym.utils.seeding.np_random(seeds[i])[0]
        self._starts.clear(np.array(reseeded, dtype=np.int64))
        if seeds[0] is not None:
            self._noise_rng = np.random.default_rng([int(seeds[0]), 11])
        self._cTo = self._starts.take(self._all)
        self._hold[:] = 0
        self._steps[:] = 0
        initial = np.ones(n, dtype=bool)
        obs, _, _, info = self._evaluate(initial)
        self._autoreset = np.zeros(n, dtype=bool)
        self._needs_reset = False
        return obs, info

    def step(self, actions: Any) -> tuple[dict[str, Any], Array, NDArray[np.bool_], NDArray[np.bool_], dict]:
        """One step of every sub-env; those that ended at the previous step are reset instead (``NEXT_STEP``)."""
        if self._needs_reset:
            raise RuntimeError("call reset() before step()")
        ar = self._autoreset
        any_reset = bool(ar.any())
        a = self._validate(actions, ar if any_reset else None)
        if any_reset:  # first: a start that cannot be sampled raises before anything changed
            idx = np.flatnonzero(ar)
            starts = self._starts.take(idx)
        self.core.move(self._cTo, a)
        self._steps += 1
        if any_reset:
            self._cTo[idx] = starts
            self._steps[idx] = 0
            self._hold[idx] = 0
        obs, reward, terminated, info = self._evaluate(ar)
        if self.max_episode_steps is not None:
            truncated = self._steps >= self.max_episode_steps
            if any_reset:
                truncated &= ~ar
        else:
            truncated = np.zeros(self.num_envs, dtype=bool)
        self._autoreset = terminated | truncated
        return obs, reward, terminated, truncated, info

    def reset_envs(self, rows: NDArray[np.int64]) -> tuple[dict[str, Any], dict[str, Any]]:
        """Reset the sub-envs ``rows`` now (for same-step autoreset, e.g. Stable-Baselines3's ``VecEnv``): their
        observations and reset infos (arrays over ``rows``); they are not reset again at the next :meth:`step`."""
        if self._needs_reset:
            raise RuntimeError("call reset() before reset_envs()")
        try:
            rows = np.asarray(rows)
        except (TypeError, ValueError) as e:
            raise ValueError(f"reset_envs needs sub-env indices, got {rows!r}") from e
        if rows.ndim != 1 or rows.size == 0 or not np.issubdtype(rows.dtype, np.integer):
            raise ValueError(f"reset_envs needs a non-empty list of sub-env indices, got {rows.tolist()!r}")
        if rows.min() < 0 or rows.max() >= self.num_envs:
            raise ValueError(f"reset_envs rows must lie in [0, {self.num_envs}), got {rows.tolist()}")
        rows = rows.astype(np.int64)
        if len(np.unique(rows)) != len(rows):
            raise ValueError(f"reset_envs needs distinct rows, got {rows.tolist()}")
        self._cTo[rows] = self._starts.take(rows)
        self._steps[rows] = 0
        self._hold[rows] = 0
        obs, _, _, info = self._evaluate(np.ones(len(rows), dtype=bool), rows)
        self._autoreset[rows] = False
        return obs, info

    def close_extras(self, **kwargs: Any) -> None:
        self._env.close()

    # ------------------------------------------------------------------ HER helpers (vectorised)
    def compute_reward(self, achieved_goal: Any, desired_goal: Any, info: Any) -> Any:
        """:meth:`VisualServoEnv.compute_reward` (dense / sparse, failure penalty), vectorised; ``info`` may also be
        this batch's vector-format info dict."""
        if isinstance(info, dict) and isinstance(info.get("termination_reason"), np.ndarray):
            info = [{"termination_reason": r} for r in info["termination_reason"]]
        return self._env.compute_reward(achieved_goal, desired_goal, info)

    def error_px(self, achieved: Any, desired: Any) -> Array:
        """:meth:`VisualServoEnv.error_px` (largest key-point distance, pixels), vectorised."""
        return self._env.error_px(achieved, desired)

    # ------------------------------------------------------------------ internals
    def _validate(self, actions: Any, skip: NDArray[np.bool_] | None) -> Array:
        """The single env's action check on every stepped row (rows being reset are ignored, as by SyncVectorEnv:
        their actions move a pose that the reset replaces). Float actions inside the box pass as they are (the
        twist is computed in float64 from them, :meth:`vs_gym.core.task.TaskCore.move`)."""
        shape = (self.num_envs,) + self.single_action_space.shape
        try:
            a = np.asarray(actions)
            if a.dtype.kind != "f":
                a = np.asarray(actions, dtype=float)
        except (TypeError, ValueError) as e:
            raise ValueError(f"actions must be an array of shape {shape}, got {actions!r}") from e
        if a.shape != shape:
            raise ValueError(f"actions must have shape {shape}, got shape {a.shape}")
        if max(float(a.max()), -float(a.min())) <= 1.0:  # NaN fails this test too
            return a
        a = np.asarray(a, dtype=float)
        if skip is not None:
            a = np.where(skip[:, None], 0.0, a)
        peak = float(np.abs(a).max())
        if not peak <= 1.0:
            bad = np.flatnonzero(~np.all(np.isfinite(a), axis=1))
            if bad.size:
                raise ValueError(f"actions of sub-env(s) {bad[:8].tolist()} contain NaN or inf: "
                                 f"{a[bad[0]].tolist()} (sub-env {int(bad[0])})")
            if peak > 1.0 + 1e-6:
                bad = np.flatnonzero(np.abs(a).max(axis=1) > 1.0 + 1e-6)
                raise ValueError(f"action components must lie in [-1, 1]; sub-env(s) {bad[:8].tolist()} exceed it, "
                                 f"e.g. sub-env {int(bad[0])}: {a[bad[0]].tolist()}")
            a = np.clip(a, -1.0, 1.0)
        return a

    def _sample_starts(self, idx: NDArray[np.int64],
                       max_tries: int = MAX_START_TRIES) -> tuple[Array, NDArray[np.bool_]]:
        """The next start of each sub-env in ``idx`` and whether it was found: each draws candidate batches from
        its own generator with the scenario's sampler (as :meth:`VisualServoEnv._sample_initial_pose`) and keeps the
        first that is visible with the sampler's margin, inside V' if asked, and collision-free; a sub-env that has
        drawn ``max_tries`` candidates without one fails (False), as the single env's reset raises then. One
        compiled call for all of them (:meth:`vs_gym.core.task.TaskCore.sample`)."""
        bitgens, rows = self._rngs.addresses(idx)
        return self.core.sample(bitgens, rows, self._sampling, max_tries)

    def _check_pool(self, start_pool: Any) -> Array:
        """``start_pool`` as ``(P, 4, 4)``, each pose accepted by the template env's ``reset(initial_pose=...)``;
        ValueError naming the entry otherwise."""
        try:
            pool = np.array([np.asarray(p, dtype=float) for p in start_pool])
        except (TypeError, ValueError) as e:
            raise ValueError(f"start_pool must be a sequence of 4x4 poses: {e}") from None
        if pool.ndim != 3 or pool.shape[1:] != (4, 4) or len(pool) == 0:
            raise ValueError(f"start_pool must be a non-empty sequence of 4x4 poses, got shape {pool.shape}")
        for i, cTo in enumerate(pool):
            try:
                self._env.reset(options={"initial_pose": cTo})
            except ValueError as e:
                raise ValueError(f"start_pool entry {i}: {e}") from None
        return pool

    def _draw_pool(self, idx: NDArray[np.int64]) -> tuple[Array, NDArray[np.bool_]]:
        """The next start of each sub-env in ``idx`` from ``start_pool``: one uniform index from its generator."""
        pool = self._pool
        k = np.array([self._rngs[i].integers(len(pool)) for i in idx], dtype=np.int64)
        return pool[k].copy(), np.ones(len(idx), dtype=bool)

    def _evaluate(self, initial: NDArray[np.bool_],
                  rows: NDArray[np.int64] | None = None) -> tuple[dict[str, Any], Array, NDArray[np.bool_], dict]:
        """The single env's evaluation (the task core's view and outcome) for every sub-env at once, or for the
        sub-envs ``rows`` only (``initial``: rows just reset)."""
        cTo = self._cTo if rows is None else self._cTo[rows]
        s_prev = self._s_obs if rows is None else self._s_obs[rows]
        hold = self._hold if rows is None else self._hold[rows]
        anchor = self._anchor if rows is None else self._anchor[rows]
        steps = self._steps if rows is None else self._steps[rows]
        n = len(cTo)
        delta = None
        if self._noisy:
            delta = self._noise_rng.normal(size=s_prev.shape) * self._noise_std
        view = self.core.view(cTo, s_prev, initial, None, delta)
        out = self.core.outcome(cTo, view, initial, hold, anchor)
        if rows is None:
            self._s_obs = view.s_obs
        else:
            self._s_obs[rows], self._hold[rows], self._anchor[rows] = view.s_obs, hold, anchor
        s32 = view.s32
        goal = np.broadcast_to(self._goal32, s32.shape).copy()
        obs = {"observation": s32.copy(), "achieved_goal": s32, "desired_goal": goal}
        if self._obstacle_table is not None:
            obs["obstacles"] = obstacle_observation(self._obstacle_table, cTo)
        values = {
            "is_success": out.success,
            "termination_reason": REASON_OBJECTS[np.where(out.terminated, out.code, 0)],
            "features_px": out.px_obs,
            "features_px_true": out.px_true,
            "feature_error_px": out.err_px,
            "target_pose_cam": cTo.copy(),
            "min_fov_margin_px": view.margin_px,
            "hold_steps": hold.copy(),
            "pose_error_m": out.pose_m,
            "pose_error_rad": out.pose_rad,
            "steps": steps.copy(),
        }
        info: dict[str, Any] = {}
        for k, v in values.items():
            info[k] = v
            info["_" + k] = np.ones(n, dtype=bool)
        return obs, out.reward, out.terminated, info
