"""Start distributions: where an episode's camera starts (``initial:`` in a scenario YAML).

A sampler proposes candidate relative poses ``cTo`` in small batches from ``env.np_random``; the env keeps the
first candidate that is visible with ``min_margin_px``, inside seed 000's ``V'`` when ``admissible`` is set, and
reachable without collision by the plant (docs/benchmark.md, 'Start distributions'). One class per kind of
distribution; :func:`make_sampler` is the one factory (``initial.sampler``). The native batch draws the same
uniforms with :meth:`StartSampler.draw_batch` (one call per generator) and maps any batch of them to poses with
:meth:`StartSampler.poses_from`, so it can check a few candidates of many sub-envs at once.

* ``goal_offset`` (:class:`GoalOffsetSampler`, the default): the camera offset ``(t, rpy)`` from the goal camera,
  uniform in per-axis ranges (the easy tiers).
* ``visible_set`` (:class:`VisibleSetSampler`): the target origin anywhere in the image at a depth in ``depth``
  and any relative rotation up to ``max_rotation`` (uniform on SO(3), rejected above the bound), so that starts
  reach close range, the image border and rotations beyond 90 degrees (the hard PointsFace tier).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from vs_gym.camera import Camera
from vs_gym.core import starts
from vs_gym.geometry import rpy_to_matrix
from vs_gym.schema import Refusal, array, boolean, fields_from, number, spec, text

Array = NDArray[np.float64]


@dataclass(frozen=True, kw_only=True)
class SamplerSection:
    """The keys of every ``initial:`` section (the schema of :mod:`vs_gym.schema`): which sampler, and the env's
    acceptance settings."""

    sampler: str = spec(text, default="goal_offset")
    min_margin_px: float = spec(number(), default=10.0)
    admissible: bool = spec(boolean, default=False)


class StartSampler(ABC):
    """Proposes candidate starts ``cTo`` for a goal ``cTo*``; the env filters them (module docstring).

    Each kind reads its own ``initial:`` section: its schema :attr:`Section` (a :class:`SamplerSection` with the
    kind's keys), turned into the sampler by :meth:`from_section`."""

    #: the schema of this kind's ``initial:`` section
    Section: ClassVar[type[SamplerSection]] = SamplerSection

    @classmethod
    @abstractmethod
    def from_section(cls, sec: Any) -> StartSampler:
        """The sampler of a checked section (an instance of :attr:`Section`); a ValueError for values its schema
        cannot refuse alone (a range's order)."""

    #: the shared acceptance keys of every sampler
    min_margin_px: float
    admissible: bool

    @abstractmethod
    def candidates(self, rng: np.random.Generator, goal_pose: Array, camera: Camera) -> Array:
        """A small batch ``(n, 4, 4)`` of candidate relative poses ``cTo``."""

    @property
    @abstractmethod
    def uniforms_per_call(self) -> int:
        """How many uniform doubles one :meth:`candidates` call draws from its generator (in one stream)."""

    @abstractmethod
    def split_uniforms(self, u: Array) -> Array:
        """The draws ``(..., uniforms_per_call)`` of :meth:`candidates` calls, regrouped per candidate
        ``(..., batch, d)`` (the input of :meth:`poses_from`)."""

    @abstractmethod
    def poses_from(self, c: Array, goal_pose: Array, camera: Camera) -> tuple[Array, NDArray[np.bool_]]:
        """Candidate poses ``(..., 4, 4)`` and their validity ``(...)`` from per-candidate uniforms ``(..., d)``
        (:meth:`split_uniforms`): the math of :meth:`candidates`, over leading axes."""

    #: how the sampling kernels map a candidate's uniforms (:func:`vs_gym.core.starts.candidate_row`)
    core_mode: ClassVar[int]

    @abstractmethod
    def core_params(self, camera: Camera) -> Array:
        """The parameters of this kind's candidate map in the sampling kernels (:attr:`core_mode`)."""

    @property
    def layout(self) -> NDArray[np.int64]:
        """``(batch, 6)``: the index in one call's uniforms of each candidate's uniforms (:meth:`split_uniforms` of
        the indices), for the sampling kernels."""
        idx = self.split_uniforms(np.arange(self.uniforms_per_call, dtype=float))
        return np.ascontiguousarray(idx.astype(np.int64))

    def draw_batch(self, rngs: list[np.random.Generator]) -> Array:
        """One :meth:`candidates` call's uniforms per generator, ``(M, batch, d)`` (:meth:`split_uniforms`): each
        generator is consumed exactly as by :meth:`candidates` (doubles are drawn one 64-bit word each, so one
        ``random(out=...)`` call equals the call's several draws)."""
        u = np.empty((len(rngs), self.uniforms_per_call))
        for r, row in zip(rngs, u):
            r.random(out=row)
        return self.split_uniforms(u)


@dataclass(frozen=True, eq=False)
class GoalOffsetSampler(StartSampler):
    """Camera offset ``(t, rpy)`` from the goal camera (goal camera frame), uniform in ``translation`` (3 x 2) and
    ``rpy`` (3 x 2): ``cTo = inv([R(rpy), t]) cTo*``."""

    translation: Array
    rpy: Array
    min_margin_px: float = 10.0
    admissible: bool = False
    batch: int = 8

    @dataclass(frozen=True, kw_only=True)
    class Section(SamplerSection):
        """``translation`` and ``rpy``: 3 ``[low, high]`` ranges each (m, rad)."""

        translation: Array = spec(array((3, 2)))
        rpy: Array = spec(array((3, 2)))

    @classmethod
    def from_section(cls, sec: Section) -> GoalOffsetSampler:
        if np.any(sec.translation[:, 0] > sec.translation[:, 1]) or np.any(sec.rpy[:, 0] > sec.rpy[:, 1]):
            raise ValueError("each range must be [low, high] with low <= high")
        return cls(sec.translation, sec.rpy, min_margin_px=sec.min_margin_px, admissible=sec.admissible)

    def _box(self) -> tuple[Array, Array]:
        """``(low, high - low)`` of the offset ``(t, rpy)``."""
        lo = np.concatenate([self.translation[:, 0], self.rpy[:, 0]])
        return lo, np.concatenate([self.translation[:, 1], self.rpy[:, 1]]) - lo

    def candidates(self, rng: np.random.Generator, goal_pose: Array, camera: Camera) -> Array:
        lo, span = self._box()
        gR, gt = goal_pose[:3, :3], goal_pose[:3, 3]
        out = np.empty((self.batch, 4, 4))
        for k, p in enumerate(lo + rng.random((self.batch, 6)) * span):  # fewer RNG calls in small batches
            Rt = rpy_to_matrix(p[3:]).T
            out[k, :3, :3] = Rt @ gR  # inv([R, t]) @ goal
            out[k, :3, 3] = Rt @ (gt - p[:3])
            out[k, 3] = (0.0, 0.0, 0.0, 1.0)
        return out

    @property
    def uniforms_per_call(self) -> int:
        return 6 * self.batch

    def split_uniforms(self, u: Array) -> Array:
        return u.reshape(u.shape[:-1] + (self.batch, 6))

    def poses_from(self, c: Array, goal_pose: Array, camera: Camera) -> tuple[Array, NDArray[np.bool_]]:
        flat = np.ascontiguousarray(c, dtype=float).reshape(-1, 6)
        out = np.empty((flat.shape[0], 4, 4))
        starts.goal_offset_poses(flat, self.core_params(camera), np.ascontiguousarray(goal_pose, dtype=float),
                                 out)  # compiled
        return out.reshape(c.shape[:-1] + (4, 4)), np.ones(c.shape[:-1], dtype=bool)

    core_mode: ClassVar[int] = starts.GOAL_OFFSET

    def core_params(self, camera: Camera) -> Array:
        """``(lo (6), span (6))`` of the offset ``(t, rpy)``."""
        return np.concatenate(self._box())


@dataclass(frozen=True, eq=False)
class VisibleSetSampler(StartSampler):
    """The target origin at a pixel uniform in the image (``border_px`` inside it) and a depth uniform in
    ``depth``; the camera rotation relative to the goal camera uniform on SO(3) with angle at most
    ``max_rotation`` (rad)."""

    depth: tuple[float, float]
    max_rotation: float = math.pi
    border_px: float = 0.0
    min_margin_px: float = 10.0
    admissible: bool = False
    batch: int = 32

    @dataclass(frozen=True, kw_only=True)
    class Section(SamplerSection):
        """``depth`` ``[near, far]`` (m), ``max_rotation_deg`` (0-180, default 180), ``border_px`` (default 0)."""

        depth: Array = spec(array((2,)))
        max_rotation_deg: float = spec(number(positive=True, high=180.0), default=180.0)
        border_px: float = spec(number(low=0.0), default=0.0)

    @classmethod
    def from_section(cls, sec: Section) -> VisibleSetSampler:
        if not 0.0 < sec.depth[0] <= sec.depth[1]:
            raise ValueError(f".depth must be [near, far] with 0 < near <= far, got {sec.depth.tolist()}")
        return cls((float(sec.depth[0]), float(sec.depth[1])), math.radians(sec.max_rotation_deg), sec.border_px,
                   min_margin_px=sec.min_margin_px, admissible=sec.admissible)

    def candidates(self, rng: np.random.Generator, goal_pose: Array, camera: Camera) -> Array:
        out, valid = self.poses_from(self.split_uniforms(rng.random(self.uniforms_per_call)), goal_pose, camera)
        return out if self.max_rotation >= math.pi else out[valid]

    @property
    def uniforms_per_call(self) -> int:
        return 6 * self.batch

    def split_uniforms(self, u: Array) -> Array:
        """A call's ``6 n`` draws are ``uv (n, 2)``, ``z (n)``, ``u (3, n)`` in this order (the layout of the
        sampler's first version, which fixed the starts of its suites): per candidate ``(u, v, z, u1, u2, u3)``."""
        n, lead = self.batch, u.shape[:-1]
        out = np.empty(lead + (n, 6))
        out[..., :2] = u[..., :2 * n].reshape(lead + (n, 2))
        out[..., 2] = u[..., 2 * n:3 * n]
        out[..., 3:] = np.swapaxes(u[..., 3 * n:].reshape(lead + (3, n)), -1, -2)
        return out

    def poses_from(self, c: Array, goal_pose: Array, camera: Camera) -> tuple[Array, NDArray[np.bool_]]:
        flat = np.ascontiguousarray(c, dtype=float).reshape(-1, 6)
        out, ok = np.empty((flat.shape[0], 4, 4)), np.empty(flat.shape[0], dtype=bool)
        starts.visible_set_poses(flat, self.core_params(camera), np.ascontiguousarray(goal_pose, dtype=float), out,
                                 ok)  # compiled
        return out.reshape(c.shape[:-1] + (4, 4)), ok.reshape(c.shape[:-1])

    core_mode: ClassVar[int] = starts.VISIBLE_SET

    def core_params(self, camera: Camera) -> Array:
        """``(border, W, H, cx, cy, fx, fy, z0, z1, max_rotation)`` (:func:`vs_gym.core.starts.visible_set_poses`)."""
        return np.array([self.border_px, camera.width, camera.height, camera.cx, camera.cy, camera.fx, camera.fy,
                         self.depth[0], self.depth[1], self.max_rotation], dtype=float)


SAMPLERS: dict[str, type[StartSampler]] = {"goal_offset": GoalOffsetSampler, "visible_set": VisibleSetSampler}


def make_sampler(init: Any) -> StartSampler:
    """The sampler of a scenario's ``initial`` mapping: its ``sampler`` key (default ``goal_offset``) picks the
    kind, whose :attr:`StartSampler.Section` checks the section; a :class:`~vs_gym.schema.Refusal` names the key
    (relative to the section)."""
    if not isinstance(init, dict):
        raise Refusal("", f"must be a mapping, got {init!r}")
    kind = init.get("sampler", "goal_offset")
    if kind not in SAMPLERS:
        raise Refusal("sampler", f"must be one of {sorted(SAMPLERS)}, got {kind!r}")
    cls = SAMPLERS[kind]
    return cls.from_section(fields_from(cls.Section, init))
