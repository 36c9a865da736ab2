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


_TOP_KEYS = {
    "name": True, "description": False, "target": True, "camera": True, "goal_pose": True, "initial": True,
    "dt": True, "max_linear_speed": True, "max_angular_speed": True, "success_threshold_px": True,
    "success_hold_steps": False, "success_settle_m": False, "success_settle_rad": False,
    "fov_margin_px": False, "max_episode_steps": True, "reward_scale_px": False, "failure_penalty": False,
    "body": False, "world": False, "obstacles": False, "colors": False, "camera_radius": False, "base": False,
}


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


class _Reader:
    def __init__(self, path: Path, data: dict[str, Any]) -> None:
        self.path, self.data = path, data

    def err(self, key: str, msg: str) -> ScenarioError:
        return ScenarioError(f"scenario {str(self.path)!r}: key {key!r}: {msg}")

    def get(self, d: dict[str, Any], key: str, where: str, default: Any = ...) -> Any:
        if key not in d:
            if default is ...:
                raise self.err(f"{where}{key}", "is missing")
            return default
        return d[key]

    def num(self, d: dict[str, Any], key: str, where: str = "", default: Any = ..., positive: bool = False) -> float:
        v = self.get(d, key, where, default)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.err(f"{where}{key}", f"must be a finite number, got {v!r}")
        if positive and v <= 0:
            raise self.err(f"{where}{key}", f"must be > 0, got {v!r}")
        return float(v)

    def arr(self, v: Any, key: str, shape: tuple[int, ...] | None = None) -> np.ndarray:
        try:
            a = np.array(v, dtype=float)
        except (TypeError, ValueError) as e:
            raise self.err(key, f"must be numeric, got {v!r}") from e
        if shape is not None and a.shape != shape:
            raise self.err(key, f"must have shape {shape}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise self.err(key, f"must be finite, got {v!r}")
        return a

    def pose(self, d: Any, key: str) -> np.ndarray:
        if not isinstance(d, dict):
            raise self.err(key, "must be a mapping with 'translation' and 'rpy'")
        extra = set(d) - {"translation", "rpy"}
        if extra:
            raise self.err(f"{key}.{sorted(extra)[0]}", "unknown key (allowed: translation, rpy)")
        t = self.arr(self.get(d, "translation", f"{key}."), f"{key}.translation", (3,))
        rpy = self.arr(d.get("rpy", [0.0, 0.0, 0.0]), f"{key}.rpy", (3,))
        return make_pose(rpy_to_matrix(rpy), t)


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


def _check_goal_view(r: _Reader, target: Any, camera: Camera, goal_pose: np.ndarray,
                     obstacles: tuple[Obstacle, ...]) -> None:
    """An obstacle must not hide the goal view (the task would have no solution)."""
    if not obstacles:
        return
    from vs_gym.visibility import occluded_by_obstacles

    feats = target.features
    samples = feats.occlusion_samples(goal_pose)
    for i, ob in enumerate(obstacles):
        if occluded_by_obstacles(goal_pose, samples, (ob,)):
            raise r.err(f"obstacles[{i}]", "hides the target in the goal view (goal_pose)")


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Load and validate a scenario; every error names the file and the key."""
    path = resolve_scenario_path(name_or_path)
    data = load_scenario_data(path)
    r = _Reader(path, data)
    for key in data:
        if key not in _TOP_KEYS:
            raise r.err(key, f"unknown key (allowed: {sorted(_TOP_KEYS)})")
    for key, required in _TOP_KEYS.items():
        if required and key not in data:
            raise r.err(key, "is missing")

    tgt = data["target"]
    if not isinstance(tgt, dict):
        raise r.err("target", "must be a mapping")
    body = data.get("body", {}) or {}
    if not isinstance(body, dict):
        raise r.err("body", "must be a mapping")
    try:
        target = make_target(tgt, body)
    except TypeError as e:
        raise r.err("target", f"unknown field: {e}") from e
    except ValueError as e:
        raise r.err("target", str(e)) from e

    cam = data["camera"]
    if not isinstance(cam, dict):
        raise r.err("camera", "must be a mapping")
    allowed_cam = {"fx", "fy", "cx", "cy", "width", "height", "near", "far"}
    for k in cam:
        if k not in allowed_cam:
            raise r.err(f"camera.{k}", f"unknown key (allowed: {sorted(allowed_cam)})")
    try:
        camera = Camera(**cam)
    except TypeError as e:
        raise r.err("camera", str(e)) from e
    except ValueError as e:
        raise r.err("camera", str(e)) from e

    init = data["initial"]
    if not isinstance(init, dict):
        raise r.err("initial", "must be a mapping")
    sampler = make_sampler(init, r)
    if sampler.admissible and not isinstance(target, PointsTarget):
        raise r.err("initial.admissible", "is only defined for planar point targets (seed 000's V')")

    world = data.get("world", {}) or {}
    if not isinstance(world, dict):
        raise r.err("world", "must be a mapping")
    for k in world:
        if k not in ("target_pose", "table_height"):
            raise r.err(f"world.{k}", "unknown key (allowed: target_pose, table_height)")
    wTo = r.pose(world["target_pose"], "world.target_pose") if "target_pose" in world else make_pose(
        rpy_to_matrix([math.pi, 0.0, 0.0]), [0.5, 0.0, 0.1]
    )
    table_height = r.num(world, "table_height", "world.", default=0.0)

    obstacles = []
    for i, ob in enumerate(data.get("obstacles", []) or []):
        key = f"obstacles[{i}]"
        if not isinstance(ob, dict):
            raise r.err(key, "must be a mapping")
        shape = ob.get("shape")
        if shape not in ("box", "sphere"):
            raise r.err(f"{key}.shape", f"must be 'box' or 'sphere', got {shape!r}")
        pos = r.arr(r.get(ob, "position", f"{key}."), f"{key}.position", (3,))
        rgba = tuple(r.arr(ob.get("rgba", [0.5, 0.5, 0.5, 1.0]), f"{key}.rgba", (4,)).tolist())
        if shape == "box":
            size = r.arr(r.get(ob, "size", f"{key}."), f"{key}.size", (3,))
            if np.any(size <= 0):
                raise r.err(f"{key}.size", "must be > 0")
            obstacles.append(Obstacle("box", pos, size=size, rgba=rgba))
        else:
            obstacles.append(Obstacle("sphere", pos, radius=r.num(ob, "radius", f"{key}.", positive=True), rgba=rgba))
        extra = set(ob) - {"shape", "position", "size", "radius", "rgba"}
        if extra:
            raise r.err(f"{key}.{sorted(extra)[0]}", "unknown key (allowed: position, radius, rgba, shape, size)")
        if obstacles[-1].distance(np.zeros(3)) < target.extent:
            raise r.err(key, f"overlaps the target (closer than {target.extent:.3f} m to the target origin)")

    hold = data.get("success_hold_steps", DEFAULT_SUCCESS_HOLD_STEPS)
    if isinstance(hold, bool) or not isinstance(hold, int) or hold < 1:
        raise r.err("success_hold_steps", f"must be a positive integer, got {hold!r}")
    penalty = r.num(data, "failure_penalty", default=100.0)
    if penalty < 0:
        raise r.err("failure_penalty", f"must be >= 0 (it is subtracted from the reward), got {penalty!r}")
    max_steps = r.get(data, "max_episode_steps", "")
    if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
        raise r.err("max_episode_steps", f"must be a positive integer, got {max_steps!r}")
    name = data["name"]
    if not isinstance(name, str):
        raise r.err("name", f"must be a string, got {name!r}")

    goal_pose = r.pose(data["goal_pose"], "goal_pose")
    _check_goal_view(r, target, camera, goal_pose, tuple(obstacles))
    return Scenario(
        name=name,
        path=str(path),
        target=target,
        camera=camera,
        goal_pose=goal_pose,
        sampler=sampler,
        dt=r.num(data, "dt", positive=True),
        max_linear_speed=r.num(data, "max_linear_speed", positive=True),
        max_angular_speed=r.num(data, "max_angular_speed", positive=True),
        success_threshold_px=r.num(data, "success_threshold_px", positive=True),
        fov_margin_px=r.num(data, "fov_margin_px", default=0.0),
        success_hold_steps=hold,
        max_episode_steps=max_steps,
        reward_scale_px=r.num(data, "reward_scale_px", default=200.0, positive=True),
        failure_penalty=penalty,
        body=body,
        world_target_pose=wTo,
        table_height=table_height,
        obstacles=tuple(obstacles),
        colors=data.get("colors", {}) or {},
        camera_radius=r.num(data, "camera_radius", default=DEFAULT_CAMERA_RADIUS, positive=True),
        base=data.get("base"),
        success_settle_m=r.num(data, "success_settle_m", default=DEFAULT_SETTLE_M, positive=True),
        success_settle_rad=r.num(data, "success_settle_rad", default=DEFAULT_SETTLE_RAD, positive=True),
    )
