"""The abstract target: one subclass per target kind.

A :class:`Target` owns everything that depends on what the target is:

* its fields (target frame ``o``, metres) and their validation (``ValueError`` naming the field and the value);
* its feature set (:attr:`Target.features`, a :class:`vs_gym.features.FeatureSet`): ``s = project(cTo)``, the
  interaction matrix at a pose, key points, names, pixel affine. The pose math accepts leading batch axes
  (``cTo`` of shape ``(..., 4, 4)``);
* the interaction matrix from *measured* features and a depth model (:meth:`depth_model`,
  :meth:`constant_depth_model`, :meth:`interaction_from`), used by IBVS;
* its measurement from an image (:meth:`feature_colors`, :meth:`blob_specs`, :meth:`assemble`,
  :meth:`feature_blocks`);
* its bodies (:meth:`parts`, :meth:`post_segments`, :meth:`outline_samples`): what the PyBullet scene, the
  render-only scene and the Panda scene draw and collide with. ``body`` (the scenario's ``body:`` mapping) is
  resolved once, in the constructor.

The scenario loader maps ``target.kind`` to a class (:data:`vs_gym.scenarios.TARGET_KINDS`,
:func:`vs_gym.scenarios.register_target_kind`); nothing else looks at the kind.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vs_gym.camera import Camera
from vs_gym.features.base import FeatureSet
from vs_gym.imaging import blob_measurement

Array = NDArray[np.float64]

# ------------------------------------------------------------ drawing constants (were in vs_gym.scene)
BODY_RGBA = (0.92, 0.92, 0.92, 1.0)
MARKER_LIFT = 0.0006
MARKER_THICKNESS = 0.0008
POINT_MARKER_RADIUS = 0.008
CIRCLE_MARKER_RADIUS = 0.004
POST_RADIUS = 0.004
DEFAULT_PLATE_SIZE = (0.16, 0.16, 0.01)
DEFAULT_BOX_SIZE = (0.12, 0.12, 0.06)


# ------------------------------------------------------------------ validation helpers
def frozen_array(a: object, shape: tuple[int, ...] | None = None, name: str = "value") -> Array:
    """``a`` as a read-only float array; ``ValueError`` naming ``name`` if its shape is wrong or it is not finite."""
    try:
        arr = np.array(a, dtype=float)
    except (TypeError, ValueError) as e:
        raise ValueError(f"target {name} must be numeric, got {a!r}") from e
    if shape is not None and arr.shape != shape:
        raise ValueError(f"target {name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"target {name} must be finite, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def positive_number(v: object, name: str) -> float:
    """``v`` as a float > 0 (``ValueError`` naming ``name`` for NaN, inf, <= 0 or non-numbers)."""
    if isinstance(v, bool):
        raise ValueError(f"target {name} must be a number > 0, got {v!r}")
    try:
        f = float(v)  # type: ignore[arg-type]
    except (TypeError, ValueError) as e:
        raise ValueError(f"target {name} must be a number > 0, got {v!r}") from e
    if not (np.isfinite(f) and f > 0):
        raise ValueError(f"target {name} must be a number > 0, got {v!r}")
    return f


def distinct_rows(a: Array, name: str, tol: float = 1e-9) -> None:
    """``ValueError`` if two rows of ``a`` coincide (within ``tol``)."""
    d = np.linalg.norm(a[:, None, :] - a[None, :, :], axis=-1)
    i, j = np.triu_indices(len(a), 1)
    bad = np.nonzero(d[i, j] <= tol)[0]
    if bad.size:
        k = bad[0]
        raise ValueError(f"target {name} {i[k]} and {j[k]} coincide: {a[i[k]].tolist()}")


def rgba(color: Any, default: Sequence[float] = (1.0, 0.0, 0.0, 1.0)) -> list[float]:
    """An RGBA list from 3 or 4 numbers in [0, 1] (alpha defaults to 1)."""
    if color is None:
        return list(default)
    c = [float(v) for v in color]
    if len(c) == 3:
        c.append(1.0)
    if len(c) != 4:
        raise ValueError(f"a colour must have 3 or 4 components, got {color!r}")
    return c


def color_list(colors: Mapping[str, Any], key: str, n: int, default: Sequence[float]) -> list[list[float]]:
    """``n`` RGBA colours from ``colors[key]`` (one colour, or a list of colours, cycled)."""
    c = colors.get(key)
    if c is None:
        return [list(default)] * n
    if len(c) in (3, 4) and all(isinstance(v, (int, float)) for v in c):
        return [rgba(c)] * n
    return [rgba(c[i % len(c)]) for i in range(n)]


# ------------------------------------------------------------------ bodies, as data
@dataclass(frozen=True)
class FaceBody:
    """The box/plate behind the target face ``z = 0`` (target frame), extending along ``+z``; collides."""

    name: str
    size: Array
    rgba: tuple[float, ...]


@dataclass(frozen=True)
class Disc:
    """A visual-only disc on the face: centre and outward normal (target frame). ``layer`` 0 lies on the face,
    1 on top of layer 0 (the circle's marker). ``raycast``: the render scene draws it analytically
    (:mod:`vs_gym.imaging.raycast`) instead of rasterising a mesh."""

    name: str
    center: Array
    normal_out: Array
    radius: float
    rgba: tuple[float, ...]
    layer: int = 0
    raycast: bool = False


@dataclass(frozen=True)
class Ball:
    """A ball (target frame centre); collides; ray-cast by the render scene."""

    name: str
    center: Array
    radius: float
    rgba: tuple[float, ...]


Part = FaceBody | Disc | Ball


class Target(ABC):
    """A target kind (module docstring). Subclasses set :attr:`kind`, validate their fields in ``__init__`` (and
    call ``super().__init__(body=body)``), and implement the abstract methods."""

    #: the name under which the class is registered (``target.kind`` in a scenario YAML); for messages only
    kind: ClassVar[str] = ""
    #: markers on one planar face: a face seen (nearly) edge-on loses them without any obstacle
    planar_face: ClassVar[bool] = False
    #: bound on the distance of any target point from the target origin (m)
    extent: float
    #: the ``body.shape`` values this kind draws (empty: any); checked when the target is built
    body_shapes: ClassVar[tuple[str, ...]] = ()

    def __init__(self, body: Mapping[str, Any] | None = None) -> None:
        self.body: dict[str, Any] = dict(body or {})
        shape = self.body.get("shape")
        if self.body_shapes and shape is not None and shape not in self.body_shapes:
            raise ValueError(f"body.shape={shape!r} is not drawn for a {self.kind or type(self).__name__} target; "
                             f"choose one of {list(self.body_shapes)}")
        self.body_rgba = tuple(rgba(self.body.get("rgba"), BODY_RGBA))

    @classmethod
    def from_spec(cls, spec: Mapping[str, Any], body: Mapping[str, Any] | None = None) -> Target:
        """The target of a scenario's ``target:`` mapping (without ``kind``); ``TypeError`` on unknown fields."""
        return cls(**dict(spec), body=body)

    # ------------------------------------------------------------------ features
    @abstractmethod
    def make_features(self) -> FeatureSet:
        """A new feature set of this target (the math; :attr:`features` caches one)."""

    @cached_property
    def features(self) -> FeatureSet:
        """The feature set that observes this target (SPEC II)."""
        return self.make_features()

    def project(self, cTo: ArrayLike) -> Array:
        """``s`` ``(..., dim)`` at poses ``(..., 4, 4)``."""
        return self.features.project(cTo)

    def interaction(self, cTo: ArrayLike) -> Array:
        """``L`` ``(..., dim, 6)`` at poses ``(..., 4, 4)`` (true depths)."""
        return self.features.interaction(cTo)

    def keypoints(self, s: ArrayLike) -> Array:
        """Key points ``(..., k, 2)`` of feature vectors ``(..., dim)`` (the FOV margin's inputs)."""
        return self.features.keypoints(s)

    def min_depth(self, cTo: ArrayLike) -> float | Array:
        """Smallest depth of any imaged part: a float, or ``(...)`` for poses ``(..., 4, 4)``."""
        return self.features.min_depth(cTo)

    def facing(self, cTo: ArrayLike) -> bool | NDArray[np.bool_]:
        """Face seen from the front (SPEC I.2 for planar points); ``(...)`` for poses ``(..., 4, 4)``."""
        return self.features.facing(cTo)

    def mutual_occlusion(self, cTo: ArrayLike) -> bool | NDArray[np.bool_]:
        """One part hides another (sphere behind sphere); ``(...)`` for poses ``(..., 4, 4)``."""
        return self.features.mutual_occlusion(cTo)

    @abstractmethod
    def depth_model(self, cTo: ArrayLike) -> tuple[Array, Array | None]:
        """Depth information at the pose ``cTo`` for :meth:`interaction_from` (and optional extra moments)."""

    @abstractmethod
    def constant_depth_model(self, depth: float) -> tuple[Array, Array | None]:
        """Depth information for one constant depth ``d`` (fronto-parallel plane ``1/Z = 1/d``)."""

    @abstractmethod
    def interaction_from(self, s: ArrayLike, depth: Array, moments: Array | None = None) -> Array:
        """Interaction matrix ``L(s, depth)`` of measured features ``s`` (IBVS, SPEC II.5)."""

    # ------------------------------------------------------------------ measurement
    @abstractmethod
    def feature_colors(self, colors: Mapping[str, Any]) -> dict[str, list[float]]:
        """RGBA of every feature-carrying part, in feature order, from the scenario's ``colors:`` mapping: the one
        place that resolves colours and their defaults, so that what is drawn is what is segmented."""

    @abstractmethod
    def blob_kind(self, name: str) -> tuple[str, int | None]:
        """``(vision kind, dent_from)`` of the blob of part ``name``: ``"point"`` (centroid) or ``"ellipse"``."""

    def blob_specs(self, colors: Mapping[str, Any], scenario_name: str = "") -> tuple[blob_measurement.BlobSpec, ...]:
        """The blobs that make up ``s``, in feature order; ``ValueError`` if two hues are too close to tell apart."""
        specs = [blob_measurement.BlobSpec(name, blob_measurement.hue_of(c), *self.blob_kind(name))
                 for name, c in self.feature_colors(colors).items()]
        hues = [s.hue for s in specs]
        for i in range(len(hues)):
            for j in range(i + 1, len(hues)):
                d = abs(hues[i] - hues[j])
                if min(d, 180 - d) <= 2 * blob_measurement.HUE_TOL:
                    raise ValueError(
                        f"scenario {scenario_name!r}: colours of {specs[i].name} and {specs[j].name} are too close in "
                        f"hue to tell apart (need > {2 * blob_measurement.HUE_TOL} OpenCV hue units)"
                    )
        return tuple(specs)

    @abstractmethod
    def assemble(self, blobs: list[blob_measurement.Blob], camera: Camera) -> Array:
        """Feature vector (conventions, 'Feature vectors') from the measured blobs of :meth:`blob_specs`."""

    @abstractmethod
    def feature_blocks(self) -> list[NDArray[np.int64]]:
        """Index arrays of the feature components that are detected (and lost) together."""

    # ------------------------------------------------------------------ bodies
    @abstractmethod
    def parts(self, colors: Mapping[str, Any]) -> list[Part]:
        """The bodies the scenes draw (target frame): face body, discs, balls (posts: :meth:`post_segments`)."""

    def post_segments(self, wTo: ArrayLike, table_height: float) -> list[tuple[Array, Array]]:
        """World end points ``(top, bottom)`` of posts that hold parts above the table (none by default)."""
        return []

    @abstractmethod
    def outline_samples(self, wTo: ArrayLike, table_height: float) -> Array:
        """Target-frame points whose images bound every rasterised body of the render scene, each a little outside
        its body (ray-cast bodies are not included)."""

    def face_body(self) -> FaceBody | None:
        """The collision box/plate behind the face, if the target has one."""
        return next((q for q in self.parts({}) if isinstance(q, FaceBody)), None)
