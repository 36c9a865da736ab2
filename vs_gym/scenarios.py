"""Scenarios: YAML files in ``vs_gym/scenarios/`` turned into validated, frozen dataclasses."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from vs_gym.camera import Camera
from vs_gym.geometry import make_pose, rpy_to_matrix
from vs_gym.obstacles import Obstacle
from vs_gym.samplers import StartSampler, make_sampler
from vs_gym.schema import (
    Refusal,
    array,
    at,
    fields_from,
    items,
    mapping,
    number,
    one_of,
    optional,
    positive_int,
    refused,
    section,
    spec,
    text,
)
from vs_gym.targets import CircleTarget, PointsTarget, SpheresTarget, Target

# the scenario YAMLs ship inside the package (package data), in a checkout and in an installed wheel alike.
SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
#: consecutive steps inside ``success_threshold_px`` that count as success (success test v1): a camera crossing the
#: goal at half the speed limit along one axis stays inside 2 px for at most 3 steps (``tests/test_success.py``)
DEFAULT_SUCCESS_HOLD_STEPS = 10
#: success v2's settle bound over the hold (camera-centre distance in m, rotation angle in rad, both from the hold's
#: first pose): a constant action with ``max |a_i| >= 0.05`` moves >= 4.5 mm or >= 1.3 deg over a 10-step hold
DEFAULT_SETTLE_M = 0.002
DEFAULT_SETTLE_RAD = 0.0035
#: radius (m) of the free camera's collision ball
DEFAULT_CAMERA_RADIUS = 0.02


class ScenarioError(ValueError):
    """A scenario file is missing or malformed; the message names the file and the key."""


#: ``target.kind`` of a scenario YAML -> its :class:`~vs_gym.targets.Target` class: the one place that dispatches
#: on the kind (add one with :func:`register_target_kind`)
TARGET_KINDS: dict[str, type[Target]] = {"points": PointsTarget, "circle": CircleTarget, "spheres": SpheresTarget}


def register_target_kind(name: str, cls: type[Target]) -> None:
    """Make ``target.kind: <name>`` in a scenario YAML build ``cls`` (a subclass of :class:`~vs_gym.targets.Target`;
    its ``from_spec(fields, body)`` gets the other keys of ``target:`` and the scenario's ``body:`` mapping)."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"a target kind name must be a non-empty string, got {name!r}")
    if not (isinstance(cls, type) and issubclass(cls, Target)):
        raise TypeError(f"target kind {name!r}: {cls!r} is not a subclass of vs_gym.targets.Target")
    if getattr(cls, "kind", "") != name:
        cls.kind = name
    TARGET_KINDS[name] = cls


def make_target(spec: dict[str, Any], body: dict[str, Any] | None = None) -> Target:
    """The target of a ``target:`` mapping (``kind`` plus the class's fields); ``ValueError`` for an unknown kind
    or a bad field, ``TypeError`` for an unknown field."""
    spec = dict(spec)
    kind = spec.pop("kind", None)
    cls = TARGET_KINDS.get(kind) if isinstance(kind, str) else None
    if cls is None:
        raise ValueError(f"target kind must be one of {tuple(TARGET_KINDS)}, got {kind!r}")
    return cls.from_spec(spec, body)


@dataclass(frozen=True, eq=False)
class Scenario:
    """Everything that defines a task instance (see ``vs_gym/scenarios/*.yaml`` for the documented keys)."""

    name: str
    path: str
    target: Target
    camera: Camera
    goal_pose: np.ndarray
    sampler: StartSampler  # the start distribution (``initial``; :mod:`vs_gym.samplers`)
    dt: float
    max_linear_speed: float
    max_angular_speed: float
    success_threshold_px: float
    success_hold_steps: int  # consecutive steps inside the threshold that count as success
    fov_margin_px: float
    max_episode_steps: int
    reward_scale_px: float
    failure_penalty: float
    body: dict[str, Any]
    world_target_pose: np.ndarray  # wTo for the Panda scene
    table_height: float
    obstacles: tuple[Obstacle, ...] = field(default=())
    colors: dict[str, Any] = field(default_factory=dict)
    camera_radius: float = DEFAULT_CAMERA_RADIUS  # the free camera's body: a ball that collides with obstacles
    base: str | None = None  # the scenario this one inherits from (``base:``)
    success_settle_m: float = DEFAULT_SETTLE_M  # every pose of the hold this close to its first (camera centre, m)
    success_settle_rad: float = DEFAULT_SETTLE_RAD  # and this close in rotation angle (rad)

    @property
    def init_min_margin_px(self) -> float:
        return self.sampler.min_margin_px

    @property
    def init_admissible(self) -> bool:
        return self.sampler.admissible

    @property
    def init_translation(self) -> np.ndarray | None:
        """(3, 2) ranges of the camera offset from the goal (``goal_offset`` sampler), else None."""
        return getattr(self.sampler, "translation", None)

    @property
    def init_rpy(self) -> np.ndarray | None:
        return getattr(self.sampler, "rpy", None)


@dataclass(frozen=True, kw_only=True)
class PoseSection:
    """A pose ``{translation: [x, y, z], rpy: [r, p, y]}`` (m, rad; ``rpy`` default zero)."""

    translation: np.ndarray = spec(array((3,)))
    rpy: np.ndarray = spec(array((3,)), default_factory=lambda: np.zeros(3))


def pose(v: Any) -> np.ndarray:
    """The 4x4 pose of a :class:`PoseSection` mapping."""
    p = fields_from(PoseSection, v)
    return make_pose(rpy_to_matrix(p.rpy), p.translation)


@dataclass(frozen=True, kw_only=True)
class WorldSection:
    """``world:``: the Panda scene's target pose (world frame) and table height."""

    target_pose: np.ndarray = spec(pose, default_factory=lambda: make_pose(rpy_to_matrix([math.pi, 0.0, 0.0]),
                                                                           [0.5, 0.0, 0.1]))
    table_height: float = spec(number(), default=0.0)


@dataclass(frozen=True, kw_only=True)
class ObstacleSection:
    """One ``obstacles:`` item: a ``box`` (``size``, full extents) or a ``sphere`` (``radius``), target frame."""

    shape: str = spec(one_of(("box", "sphere")))
    position: np.ndarray = spec(array((3,)))
    size: np.ndarray | None = spec(optional(array((3,), positive=True)), default=None)
    radius: float | None = spec(optional(number(positive=True)), default=None)
    rgba: np.ndarray = spec(array((4,)), default_factory=lambda: np.array([0.5, 0.5, 0.5, 1.0]))


def obstacle(v: Any) -> Obstacle:
    """The :class:`~vs_gym.obstacles.Obstacle` of an :class:`ObstacleSection` mapping."""
    o = fields_from(ObstacleSection, v)
    need = "size" if o.shape == "box" else "radius"
    if getattr(o, need) is None:
        raise Refusal(need, "is missing", missing=True)
    rgba = tuple(o.rgba.tolist())
    if o.shape == "box":
        return Obstacle("box", o.position, size=o.size, rgba=rgba)
    return Obstacle("sphere", o.position, radius=o.radius, rgba=rgba)


def camera(v: Any) -> Camera:
    """The :class:`~vs_gym.camera.Camera` of a ``camera:`` mapping (its fields are the keys)."""
    return fields_from(Camera, v)


@dataclass(frozen=True, kw_only=True)
class ScenarioFile:
    """The schema of a scenario YAML (after its ``base:`` chain is resolved; :func:`load_scenario`)."""

    name: str = spec(text)
    description: str | None = spec(optional(text), default=None)
    base: str | None = spec(optional(text), default=None)
    target: dict[str, Any] = spec(mapping)  # kind and fields: built with ``body`` (:func:`make_target`)
    body: dict[str, Any] = spec(mapping, default_factory=dict)
    camera: Camera = spec(camera)
    goal_pose: np.ndarray = spec(pose)
    initial: StartSampler = spec(make_sampler)
    dt: float = spec(number(positive=True))
    max_linear_speed: float = spec(number(positive=True))
    max_angular_speed: float = spec(number(positive=True))
    success_threshold_px: float = spec(number(positive=True))
    success_hold_steps: int = spec(positive_int, default=DEFAULT_SUCCESS_HOLD_STEPS)
    success_settle_m: float = spec(number(positive=True), default=DEFAULT_SETTLE_M)
    success_settle_rad: float = spec(number(positive=True), default=DEFAULT_SETTLE_RAD)
    fov_margin_px: float = spec(number(), default=0.0)
    max_episode_steps: int = spec(positive_int)
    reward_scale_px: float = spec(number(positive=True), default=200.0)
    failure_penalty: float = spec(number(low=0.0), default=100.0)  # subtracted from the reward
    world: WorldSection = spec(section(WorldSection), default_factory=WorldSection)
    obstacles: tuple[Obstacle, ...] = spec(items(obstacle), default=())
    colors: dict[str, Any] = spec(mapping, default_factory=dict)
    camera_radius: float = spec(number(positive=True), default=DEFAULT_CAMERA_RADIUS)


def available_scenarios() -> list[str]:
    """Names of the scenarios shipped in ``vs_gym/scenarios``."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def resolve_scenario_path(name_or_path: str | Path) -> Path:
    """A scenario name (``vs_gym/scenarios/<name>.yaml``) or a path to a YAML file."""
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml"):
        if not p.is_file():
            raise ScenarioError(f"scenario file {str(p)!r} does not exist")
        return p
    cand = SCENARIO_DIR / f"{name_or_path}.yaml"
    if not cand.is_file():
        raise ScenarioError(
            f"unknown scenario {str(name_or_path)!r}; known: {available_scenarios()} (or give a .yaml path)"
        )
    return cand


def _read_yaml(path: Path) -> dict[str, Any]:
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as e:
        raise ScenarioError(f"scenario {str(path)!r} is not valid YAML: {e}") from e
    except UnicodeDecodeError as e:
        raise ScenarioError(f"scenario {str(path)!r} is not a text file ({e.reason})") from e
    if not isinstance(data, dict):
        raise ScenarioError(f"scenario {str(path)!r} must be a YAML mapping, got {type(data).__name__}")
    return data


def load_scenario_data(path: Path, _chain: tuple[Path, ...] = ()) -> dict[str, Any]:
    """The scenario mapping of ``path`` with its ``base:`` chain resolved: the base scenario (a shipped name, or a
    path relative to this file) is loaded first and every top-level key of this file replaces the base's whole
    (``initial``, ``obstacles``, ... are not merged key by key), so tiers share everything they do not restate."""
    path = Path(path).resolve()
    if path in _chain:
        raise ScenarioError(f"scenario {str(path)!r}: key 'base': inheritance cycle {[str(p) for p in _chain]}")
    data = _read_yaml(path)
    base = data.get("base")
    if base is None:
        return data
    if not isinstance(base, str):
        raise ScenarioError(f"scenario {str(path)!r}: key 'base': must be a scenario name or path, got {base!r}")
    rel = path.parent / base
    base_path = resolve_scenario_path(rel if rel.suffix in (".yaml", ".yml") and rel.is_file() else base)
    merged = dict(load_scenario_data(base_path, _chain + (path,)))
    merged.pop("description", None)
    merged.update(data)
    merged["base"] = base
    return merged


def _target(spec: dict[str, Any], body: dict[str, Any]) -> Target:
    try:
        return make_target(spec, body)
    except TypeError as e:
        raise ValueError(f"unknown field: {e}") from None


def _check_obstacle(ob: Obstacle, target: Target, goal_pose: np.ndarray) -> None:
    """An obstacle must not overlap the target, nor hide it in the goal view (the task would have no solution)."""
    from vs_gym.visibility import occluded_by_obstacles

    if ob.distance(np.zeros(3)) < target.extent:
        raise ValueError(f"overlaps the target (closer than {target.extent:.3f} m to the target origin)")
    if occluded_by_obstacles(goal_pose, target.features.occlusion_samples(goal_pose), (ob,)):
        raise ValueError("hides the target in the goal view (goal_pose)")


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load and validate a scenario (schema :class:`ScenarioFile`); every error names the file and the key."""
    path = resolve_scenario_path(name_or_path)
    data = load_scenario_data(path)
    with refused(f"scenario {str(path)!r}", ScenarioError, quote=True):
        f = fields_from(ScenarioFile, data)
        target = at("target", _target, f.target, f.body)
        if f.initial.admissible and not isinstance(target, PointsTarget):
            raise Refusal("initial.admissible", "is only defined for planar point targets (seed 000's V')")
        for i, ob in enumerate(f.obstacles):
            at(f"obstacles[{i}]", _check_obstacle, ob, target, f.goal_pose)
    return Scenario(
        name=f.name,
        path=str(path),
        target=target,
        camera=f.camera,
        goal_pose=f.goal_pose,
        sampler=f.initial,
        dt=f.dt,
        max_linear_speed=f.max_linear_speed,
        max_angular_speed=f.max_angular_speed,
        success_threshold_px=f.success_threshold_px,
        fov_margin_px=f.fov_margin_px,
        success_hold_steps=f.success_hold_steps,
        max_episode_steps=f.max_episode_steps,
        reward_scale_px=f.reward_scale_px,
        failure_penalty=f.failure_penalty,
        body=f.body,
        world_target_pose=f.world.target_pose,
        table_height=f.world.table_height,
        obstacles=f.obstacles,
        colors=f.colors,
        camera_radius=f.camera_radius,
        base=f.base,
        success_settle_m=f.success_settle_m,
        success_settle_rad=f.success_settle_rad,
    )
