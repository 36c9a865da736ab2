"""Target models: what a controller designer may know about the target, in the target frame."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

TARGET_KINDS = ("points", "circle", "spheres")


def _frozen(a: object, shape: tuple[int, ...] | None = None, name: str = "value") -> Array:
    arr = np.array(a, dtype=float)
    if shape is not None and arr.shape != shape:
        raise ValueError(f"target {name} must have shape {shape}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"target {name} must be finite, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class TargetModel:
    """Geometry of the target in its own frame ``o`` (metres).

    * ``kind="points"``: ``points`` (N x 3) on the face plane ``z = 0``; the face normal ``+z`` points into the body.
    * ``kind="circle"``: ``center``, unit ``normal`` (into the body), ``radius`` and a ``marker`` point on the circle.
    * ``kind="spheres"``: ``centers`` (k x 3) and ``radii`` (k,).
    """

    kind: str
    points: Array | None = None
    center: Array | None = None
    normal: Array | None = None
    radius: float | None = None
    marker: Array | None = None
    centers: Array | None = None
    radii: Array | None = None
    extent: float = field(default=0.0)

    def __post_init__(self) -> None:
        if self.kind not in TARGET_KINDS:
            raise ValueError(f"target kind must be one of {TARGET_KINDS}, got {self.kind!r}")
        set_ = object.__setattr__
        if self.kind == "points":
            if self.points is None:
                raise ValueError("target kind 'points' needs 'points'")
            pts = _frozen(self.points, name="points")
            if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 3:
                raise ValueError(f"target points must be an N x 3 list with N >= 3, got shape {pts.shape}")
            set_(self, "points", pts)
            set_(self, "extent", float(np.max(np.linalg.norm(pts, axis=1))))
        elif self.kind == "circle":
            for key in ("center", "normal", "radius", "marker"):
                if getattr(self, key) is None:
                    raise ValueError(f"target kind 'circle' needs {key!r}")
            c = _frozen(self.center, (3,), "center")
            n = np.array(self.normal, dtype=float)
            if n.shape != (3,) or not np.isfinite(n).all() or np.linalg.norm(n) < 1e-9:
                raise ValueError(f"target normal must be a non-zero 3-vector, got {self.normal!r}")
            n = _frozen(n / np.linalg.norm(n), (3,), "normal")
            r = float(self.radius)
            if not (np.isfinite(r) and r > 0):
                raise ValueError(f"target radius must be > 0, got {self.radius!r}")
            m = _frozen(self.marker, (3,), "marker")
            if abs(np.linalg.norm(m - c) - r) > 1e-6 * max(r, 1.0) or abs((m - c) @ n) > 1e-6 * max(r, 1.0):
                raise ValueError(f"target marker {m.tolist()} must lie on the circle (centre {c.tolist()}, radius {r})")
            set_(self, "center", c)
            set_(self, "normal", n)
            set_(self, "radius", r)
            set_(self, "marker", m)
            set_(self, "extent", float(np.linalg.norm(c) + r))
        else:
            if self.centers is None or self.radii is None:
                raise ValueError("target kind 'spheres' needs 'centers' and 'radii'")
            cs = _frozen(self.centers, name="centers")
            if cs.ndim != 2 or cs.shape[1] != 3:
                raise ValueError(f"target centers must be k x 3, got shape {cs.shape}")
            rs = _frozen(self.radii, (cs.shape[0],), "radii")
            if np.any(rs <= 0):
                raise ValueError(f"target radii must be > 0, got {rs.tolist()}")
            set_(self, "centers", cs)
            set_(self, "radii", rs)
            set_(self, "extent", float(np.max(np.linalg.norm(cs, axis=1) + rs)))
