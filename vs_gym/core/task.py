"""``TaskCore``: one task's constants, and the calls that make a step of it from poses (docs/architecture.md).

The single env calls it with ``N = 1``, the native batch with its ``N`` sub-envs; only the plant differs (the
free camera's pose update is :meth:`TaskCore.move`; the Panda feeds its poses and its collision flag). A step is
two kernel calls: :meth:`TaskCore.view` (the target kind's kernel: features, key points, visibility code, the
observation's rounding) and :meth:`TaskCore.outcome` (error, success hold, reward, termination, pose error).
Large batches split their rows into blocks run on threads (:func:`run_rows`; the kernels release the GIL), so a
batch uses every core it may without numba's parallel compiler.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from vs_gym.core import outcome as _outcome
from vs_gym.core import se3
from vs_gym.core.reasons import NONE
from vs_gym.core.view import observe_row, view_cfg

Array = NDArray[np.float64]
#: rows per thread below which a kernel runs on the calling thread alone
MIN_ROWS_PER_THREAD = 512
_POOL: ThreadPoolExecutor | None = None
_POOL_SIZE = 0
#: per (kernel, thread count): the calling thread's share of a large batch's rows (:func:`run_rows`)
_SHARE: dict[tuple[Callable[..., None], int], float] = {}


def core_threads() -> int:
    """Threads a large batch's kernels run on: ``VS_GYM_CORE_THREADS`` if set, else the CPUs this process may use.
    Kernels release the GIL and rows are independent, so results are the same for any count."""
    value = os.environ.get("VS_GYM_CORE_THREADS")
    if value is not None:
        if not value.isdigit() or int(value) < 1:
            raise ValueError(f"VS_GYM_CORE_THREADS={value!r} must be an integer >= 1")
        return int(value)
    return allowed_cores()


def allowed_cores() -> int:
    """The CPUs this process may run on (its affinity mask where the OS has one, else the machine's count)."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


def _timed(fn: Callable[..., None], *args: Any) -> float:
    """Run ``fn(*args)``; the clock when it ended."""
    fn(*args)
    return time.perf_counter()


def run_rows(fn: Callable[..., None], n: int, args: tuple[Any, ...], rowwise: frozenset[int],
             threads: int | None = None) -> None:
    """``fn(*args)`` over ``n`` rows, split into contiguous blocks of rows run on threads where the batch is large
    (the arguments at positions ``rowwise`` are sliced by rows; ``fn`` writes its outputs in place). The first
    block runs on the calling thread, the others on the pool; since those start later (a thread handoff), the
    calling thread's share of the rows is adapted, per kernel, towards the split where every block ends together
    (:data:`_SHARE`). Rows are independent, so the split changes no result."""
    if n < 2 * MIN_ROWS_PER_THREAD:  # one block: no thread needed (the single env's every call)
        fn(*args)
        return
    k = min(core_threads() if threads is None else threads, n // MIN_ROWS_PER_THREAD)
    if k <= 1:
        fn(*args)
        return
    global _POOL, _POOL_SIZE
    if _POOL is None or _POOL_SIZE < k:  # made on first use, grown when more threads are asked for
        _POOL, _POOL_SIZE = ThreadPoolExecutor(max_workers=k - 1, thread_name_prefix="vs-gym-core"), k
    key = (getattr(fn, "__func__", fn), k)  # a bound method by its function: the share is the kernel's
    share = _SHARE.get(key, 1.0 / k)
    first = min(max(int(n * share), MIN_ROWS_PER_THREAD // 2), n - (k - 1) * (MIN_ROWS_PER_THREAD // 2))
    bounds = [0] + [first + (n - first) * j // (k - 1) for j in range(k)]
    blocks = [[a[lo:hi] if i in rowwise else a for i, a in enumerate(args)] for lo, hi in zip(bounds[:-1], bounds[1:])]
    jobs = [_POOL.submit(_timed, fn, *block) for block in blocks[1:]]
    t0 = time.perf_counter()
    try:
        t1 = _timed(fn, *blocks[0])
    finally:
        ends = [job.result() for job in jobs]
    # the calling thread's rows per second, and how long the last block ran after it: move that many rows (half of
    # them, to damp the noise of a shared machine) to the calling thread's next share
    late = max(ends) - t1
    rate = first / max(t1 - t0, 1e-9)
    _SHARE[key] = min(max(share + 0.5 * late * rate / n, 1.0 / k / 2), 1.0 - 1.0 / k / 2)


_VIEW_ROWS = frozenset({0, 1, 2, *range(9, 19)})
_OUTCOME_ROWS = frozenset({*range(0, 10), *range(16, 24)})


def obstacle_arrays(obstacles: Any) -> tuple[Array, Array]:
    """``(boxes (nb, 6), balls (ns, 4))`` of a scenario's obstacles (:class:`vs_gym.obstacles.Obstacle`): each box as
    centre and half extents, each ball as centre and radius (the layout of :func:`vs_gym.core.view.view_row`)."""
    boxes = [np.concatenate([ob.position, 0.5 * np.asarray(ob.size)]) for ob in obstacles if ob.shape == "box"]
    balls = [np.append(ob.position, float(ob.radius)) for ob in obstacles if ob.shape != "box"]
    return np.array(boxes, dtype=float).reshape(-1, 6), np.array(balls, dtype=float).reshape(-1, 4)


class View(NamedTuple):
    """What the camera sees at each of ``N`` poses (all arrays over rows)."""

    s_true: Array  # (N, dim) exact features rounded to float32 (the last observation where not in front)
    kp_true: Array  # (N, k, 2) their key points
    s32: NDArray[np.float32]  # (N, dim) the observation's features
    s_obs: Array  # (N, dim) the same as float64
    kp_obs: Array  # (N, k, 2) their key points
    code: NDArray[np.int64]  # (N,) reason code (vs_gym.core.reasons), before the success test
    margin_px: Array  # (N,) smallest key-point distance to the image border (-inf behind the camera plane)
    altered: NDArray[np.bool_]  # (N,) the observation differs from the true features


class Outcome(NamedTuple):
    """What a view means for the task (all arrays over rows)."""

    code: NDArray[np.int64]  # (N,) final reason code (SUCCESS where the hold is complete)
    terminated: NDArray[np.bool_]
    success: NDArray[np.bool_]
    reward: Array
    err_px: Array  # error of the true features to the goal (pixels)
    px_true: Array  # (N, dim) true features in pixel units
    px_obs: Array  # (N, dim) observed features in pixel units
    pose_m: Array
    pose_rad: Array


class TaskCore:
    """The constants of one task (target kind, camera, obstacles, goal, thresholds, reward) and its kernels.

    ``features`` is the target's :class:`~vs_gym.features.base.FeatureSet`, whose ``core_view``/``core_accept``/
    ``core_keypoints`` run its kind's kernels; ``collide``: the camera ball collides with obstacles (free camera).
    """

    def __init__(self, features: Any, camera: Any, scenario: Any, goal_pose: Array, goal_kp: Array,
                 reward_type: str, collide: bool, obs_bound: float) -> None:
        sc = scenario
        self.features = features
        self.dim = features.dim
        self.n_kp = int(goal_kp.shape[0])
        self.boxes, self.balls = obstacle_arrays(sc.obstacles)
        self.collide = bool(collide)
        self.limits = np.array([sc.max_linear_speed] * 3 + [sc.max_angular_speed] * 3, dtype=float)
        self.dt = float(sc.dt)
        self.camera = camera
        self.obs_bound = float(obs_bound)
        self.radius = float(sc.camera_radius)
        self.cfg = self.view_cfg(sc.fov_margin_px, obs_bound)
        self.ocfg = np.array([camera.fx, camera.fy, sc.success_threshold_px, sc.success_hold_steps,
                              1.0 if reward_type == "dense" else 0.0, sc.reward_scale_px, sc.failure_penalty,
                              sc.success_settle_m, sc.success_settle_rad])
        self.goal_kp = np.ascontiguousarray(goal_kp, dtype=float)
        G = np.asarray(goal_pose, dtype=float)
        self.goal_center = -(G[:3, :3].T @ G[:3, 3])
        self.goal_R = np.ascontiguousarray(G[:3, :3])
        self.feat_scale, self.feat_offset = features.pixel_affine(camera)
        self._scratch: dict[int, dict[str, np.ndarray]] = {}
        #: threads for large batches (None: :func:`core_threads`)
        self.threads: int | None = None

    def view_cfg(self, margin_px: float, obs_bound: float = 0.0) -> Array:
        """The ``cfg`` of :mod:`vs_gym.core.view` for a FOV margin (the env's, or a start sampler's)."""
        return view_cfg(self.camera, margin_px, self.radius, obs_bound)

    # ------------------------------------------------------------------ kernels
    def move(self, cTo: Array, actions: Array) -> None:
        """Free camera: every pose ``cTo (N, 4, 4)`` moved in place by its normalised action (twist = action x speed
        limits) for ``dt`` (SPEC I.8)."""
        xi = np.ascontiguousarray(actions * self.limits)
        run_rows(se3.move, len(cTo), (cTo, xi, self.dt), frozenset({0, 1}), self.threads)

    def view(self, cTo: Array, s_prev: Array, initial: NDArray[np.bool_], ext_code: NDArray[np.int64] | None = None,
             delta: Array | None = None, quantize: bool = True, scratch: bool = False) -> View:
        """Features and visibility of poses ``(N, 4, 4)``; ``s_prev`` the last observations (kept where the target
        reaches the camera plane), ``initial`` rows just reset (no collision, no hold), ``ext_code`` a plant's own
        reason codes (e.g. the arm's collision), ``delta`` feature noise added before rounding. ``scratch``: the
        fields other than ``s32`` and ``s_obs`` live in this core's workspace, valid until its next call (for a
        caller that reads them at once, like the single env)."""
        n = cTo.shape[0]
        d, k = self.dim, self.n_kp
        noisy = delta is not None
        if delta is None:
            delta = s_prev  # unused
        if scratch:
            ws = self._workspace(n)
            if ext_code is None:
                ext_code = ws["zeros"]
            out = View(ws["s_true"], ws["kp_true"], np.empty((n, d), dtype=np.float32), np.empty((n, d)),
                       ws["kp_obs"], ws["code"], ws["margin"], ws["altered"])
        else:
            if ext_code is None:
                ext_code = np.zeros(n, dtype=np.int64)
            out = View(np.empty((n, d)), np.empty((n, k, 2)), np.empty((n, d), dtype=np.float32), np.empty((n, d)),
                       np.empty((n, k, 2)), np.empty(n, dtype=np.int64), np.empty(n), np.empty(n, dtype=bool))
        run_rows(self.features.core_view, n, (cTo, s_prev, delta, noisy, quantize, self.cfg, self.boxes, self.balls,
                                              self.collide, initial, ext_code, *out), _VIEW_ROWS, self.threads)
        return out

    def outcome(self, cTo: Array, view: View, initial: NDArray[np.bool_], hold: NDArray[np.int64], anchor: Array,
                scratch: bool = False) -> Outcome:
        """Error, success hold (``hold`` and the hold's first poses ``anchor (N, 4, 4)`` updated in place), reward,
        termination and pose error of ``view``;
        ``scratch``: the fields other than ``px_true`` and ``px_obs`` in the workspace (:meth:`view`)."""
        n = cTo.shape[0]
        if scratch:
            ws = self._workspace(n)
            code = ws["code2"]
            code[:] = view.code
            out = Outcome(code, ws["terminated"], ws["success"], ws["reward"], ws["err"], np.empty((n, self.dim)),
                          np.empty((n, self.dim)), ws["pose_m"], ws["pose_rad"])
        else:
            code = view.code.copy()
            out = Outcome(code, np.empty(n, dtype=bool), np.empty(n, dtype=bool), np.empty(n), np.empty(n),
                          np.empty((n, self.dim)), np.empty((n, self.dim)), np.empty(n), np.empty(n))
        run_rows(_outcome.outcome, n, (cTo, view.s_true, view.s_obs, view.kp_true, view.kp_obs, view.altered, code,
                                       initial, hold, anchor, self.goal_kp, self.ocfg, self.goal_center, self.goal_R,
                                       self.feat_scale, self.feat_offset, out.err_px, out.px_true, out.px_obs,
                                       out.reward, out.terminated, out.success, out.pose_m, out.pose_rad),
                 _OUTCOME_ROWS, self.threads)
        return out

    def _workspace(self, n: int) -> dict[str, np.ndarray]:
        """Arrays for :meth:`view` / :meth:`outcome` with ``scratch`` (one set per row count)."""
        ws = self._scratch.get(n)
        if ws is None:
            d, k = self.dim, self.n_kp
            ws = self._scratch[n] = {
                "s_true": np.empty((n, d)), "kp_true": np.empty((n, k, 2)), "kp_obs": np.empty((n, k, 2)),
                "code": np.empty(n, dtype=np.int64), "code2": np.empty(n, dtype=np.int64), "margin": np.empty(n),
                "altered": np.empty(n, dtype=bool), "zeros": np.zeros(n, dtype=np.int64),
                "terminated": np.empty(n, dtype=bool), "success": np.empty(n, dtype=bool), "reward": np.empty(n),
                "err": np.empty(n), "pose_m": np.empty(n), "pose_rad": np.empty(n)}
        return ws

    def accept(self, cTo: Array, margin_px: float, cone: tuple[float, float, float] | None) -> NDArray[np.bool_]:
        """Start candidates ``(M, 4, 4)`` visible with ``margin_px``, collision-free (free camera) and inside V' if
        ``cone`` is given (the start sampler's acceptance test)."""
        ok = np.empty(cTo.shape[0], dtype=bool)
        c = np.zeros(4) if cone is None else np.array([*cone, 1.0])
        run_rows(self.features.core_accept, len(ok), (np.ascontiguousarray(cTo), self.view_cfg(margin_px), self.boxes,
                                                     self.balls, self.collide, c, ok), frozenset({0, 6}), self.threads)
        return ok

    def sampling(self, sampler: Any, goal_pose: Array, margin_px: float,
                 cone: tuple[float, float, float] | None) -> tuple[Any, ...]:
        """The constant arguments of :meth:`sample` for a sampler, a goal and the acceptance settings (computed once,
        at construction: the candidate layout and map parameters, the goal, the view config, the cone)."""
        return (sampler.layout, sampler.core_mode, sampler.core_params(self.camera),
                np.ascontiguousarray(goal_pose, dtype=float), self.view_cfg(margin_px),
                np.zeros(4) if cone is None else np.array([*cone, 1.0]))

    def sample(self, bitgens: NDArray[np.int64], rows: NDArray[np.int64], sampling: tuple[Any, ...],
               max_tries: int) -> tuple[Array, NDArray[np.bool_]]:
        """The next start of each of ``rows`` (distinct), drawn from generator ``rows[k]`` (``bitgens`` the
        addresses of :meth:`vs_gym.core.starts.GeneratorTable.addresses`) with the candidate map of ``sampling``
        (:meth:`sampling`) and accepted as by :meth:`accept`: ``(starts (M, 4, 4), found (M,))`` (the sampling rule
        of :mod:`vs_gym.core.starts`; identity where not found). Rows draw from their own generators only, so large
        batches run on threads with the same result."""
        layout, mode, prm, goal, cfg, cone = sampling
        n = len(rows)
        out, found = np.tile(np.eye(4), (n, 1, 1)), np.zeros(n, dtype=bool)
        run_rows(self.features.core_sample, n, (bitgens, rows, layout, mode, prm, goal, int(max_tries), cfg,
                                               self.boxes, self.balls, self.collide, cone, out, found),
                 frozenset({1, 12, 13}), self.threads)
        return out, found

    def observe_measured(self, s_true: Array, s_raw: Array, clip: bool) -> tuple[Any, Array, Array,
                                                                                 NDArray[np.bool_]]:
        """``(s32, s_obs, kp_obs, altered)`` of features observed outside the core (the rendered sensor's), rounded
        to float32 and, if ``clip``, clipped into the observation box as :func:`vs_gym.core.view.observe_row` does."""
        raw = np.ascontiguousarray(s_raw, dtype=float).reshape(-1, self.dim)
        s32, s_obs, zeros = np.empty(raw.shape, dtype=np.float32), np.empty(raw.shape), np.zeros(self.dim)
        for i in range(raw.shape[0]):  # the core's rounding rule; "noisy" = clip: clipped when outside the box
            observe_row(raw[i], zeros, clip, NONE, self.obs_bound, s32[i], s_obs[i])
        kp = np.empty((s32.shape[0], self.n_kp, 2))
        self.features.core_keypoints(s_obs, kp)
        return s32, s_obs, kp, ~np.all(s_obs == s_true, axis=1)
