"""Coplanar (or general) point targets: ``s = [x1, y1, ..., xN, yN]`` (seed 000)."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

import vs_gym.features.batch as batch
from vs_gym.core import points as kernels
from vs_gym.features.base import Array, FeatureSet
from vs_gym.features.points import point_interaction, transform_points


class PointsFeature(FeatureSet):
    """N points ``p_i`` in the target frame; facing test ``T . r3 > 0`` for a planar face (SPEC I.2)."""

    def __init__(self, points_o: ArrayLike) -> None:
        self.points = np.array(points_o, dtype=float)
        n = self.points.shape[0]
        self.names = tuple(f"{c}{i + 1}" for i in range(n) for c in ("x", "y"))
        self.kinds = ("x", "y") * n
        self._planar = bool(np.allclose(self.points[:, 2], 0.0))

    def project(self, cTo: ArrayLike) -> Array:
        cTo = np.asarray(cTo, dtype=float)
        if batch.is_batch(cTo):
            return self.project_depth_batch(cTo)[0]
        pc = transform_points(cTo, self.points)
        return (pc[:, :2] / pc[:, 2:3]).reshape(-1)

    def project_depth_batch(self, cTo: Array) -> tuple[Array, Array]:
        pc = batch.transform(cTo, self.points)
        return (pc[..., :2] / pc[..., 2:3]).reshape(cTo.shape[:-2] + (-1,)), batch.amin(pc[..., 2])

    def interaction(self, cTo: ArrayLike) -> Array:
        cTo = np.asarray(cTo, dtype=float)
        if batch.is_batch(cTo):
            pc = batch.transform(cTo, self.points)
            return batch.point_interaction(pc[..., :2] / pc[..., 2:3], pc[..., 2])
        pc = transform_points(cTo, self.points)
        return point_interaction(pc[:, :2] / pc[:, 2:3], pc[:, 2])

    def keypoints(self, s: ArrayLike) -> Array:
        s = np.asarray(s, dtype=float)
        return s.reshape(*s.shape[:-1], -1, 2)

    def min_depth(self, cTo: ArrayLike) -> float | Array:
        cTo = np.asarray(cTo, dtype=float)
        if batch.is_batch(cTo):
            return self.project_depth_batch(cTo)[1]
        return float(np.min(transform_points(cTo, self.points)[:, 2]))

    def occlusion_samples(self, cTo: ArrayLike) -> Array:
        return self.points

    def facing(self, cTo: ArrayLike) -> bool | NDArray[np.bool_]:
        """Planar face: ``T . r3 > 0`` (SPEC I.2); batched over leading axes of ``cTo``."""
        cTo = np.asarray(cTo, dtype=float)
        if batch.is_batch(cTo):
            if not self._planar:
                return np.ones(cTo.shape[:-2], dtype=bool)
            return np.einsum("...i,...i->...", cTo[..., :3, 3], cTo[..., :3, 2]) > 0.0
        if not self._planar:
            return True
        return bool(cTo[:3, 3] @ cTo[:3, 2] > 0.0)


    # --------------------------------------------------------------- the task core's kernels (vs_gym.core.points)
    def core_view(self, cTo: Array, s_prev: Array, delta: Array, noisy: bool, quantize: bool, cfg: Array,
                  boxes: Array, balls: Array, collide: bool, initial: Any, ext_code: Any, *out: Any) -> None:
        kernels.view(cTo, s_prev, delta, noisy, quantize, self.points, self._planar, cfg, boxes, balls, collide,
                     initial, ext_code, *out)

    def core_accept(self, cTo: Array, cfg: Array, boxes: Array, balls: Array, collide: bool, cone: Array,
                    ok: Any) -> None:
        kernels.accept(cTo, self.points, self._planar, cfg, boxes, balls, collide, cone, ok)

    def core_sample(self, bitgens: Any, rows: Any, layout: Any, mode: int, prm: Array, goal: Array, max_tries: int,
                    cfg: Array, boxes: Array, balls: Array, collide: bool, cone: Array, out: Array,
                    found: Any) -> None:
        kernels.sample(bitgens, rows, layout, mode, prm, goal, max_tries, self.points, self._planar, cfg, boxes, balls,
                       collide, cone, out, found)

    def core_keypoints(self, s: Array, kp: Array) -> None:
        kernels.keypoints(s, kp)
