"""Start candidates from uniforms, as kernels (the samplers of :mod:`vs_gym.samplers` call them).

* :func:`goal_offset_poses`: the camera offset ``p = (t, rpy) = lo + u span`` from the goal camera,
  ``cTo = inv([R(rpy), t]) cTo*`` with ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (conventions, 'Rotations').
* :func:`draw_uniforms`: one sampling call's uniforms from each of many generators (given by the addresses of
  their bit generators, :func:`vs_gym.core.jit.bitgen_address`), drawn as ``Generator.random(out=row)`` draws
  them: the same streams, bit for bit; :class:`GeneratorTable` holds the generators with their addresses, so that
  an address is always that of a live generator.
* :func:`visible_set_poses`: the target anywhere in the image at a depth in a range, the relative rotation uniform
  on SO(3) (Shoemake's map from three uniforms) up to a bound.
"""

from __future__ import annotations

import math

import numpy as np

from vs_gym.core.jit import allocating, bitgen_address, kernel, next_double


@allocating
def goal_offset_poses(u: np.ndarray, lo: np.ndarray, span: np.ndarray, goal: np.ndarray, out: np.ndarray) -> None:
    """``out (M, 4, 4)``: the candidates of uniforms ``u (M, 6)`` (``R^T`` applied to the goal's rotation and to
    ``t* - t``)."""
    goal_offset_rows(u, lo, span, goal, out, np.empty(6), np.empty((3, 3)))


@kernel
def goal_offset_rows(u: np.ndarray, lo: np.ndarray, span: np.ndarray, goal: np.ndarray, out: np.ndarray,
                     p: np.ndarray, R: np.ndarray) -> None:
    """:func:`goal_offset_poses` with its workspaces ``p (6,)``, ``R (3, 3)``."""
    for i in range(u.shape[0]):
        for k in range(6):
            p[k] = lo[k] + u[i, k] * span[k]
        cr, sr, cp, sp = math.cos(p[3]), math.sin(p[3]), math.cos(p[4]), math.sin(p[4])
        cy, sy = math.cos(p[5]), math.sin(p[5])
        R[0, 0], R[0, 1], R[0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
        R[1, 0], R[1, 1], R[1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
        R[2, 0], R[2, 1], R[2, 2] = -sp, cp * sr, cp * cr
        d0, d1, d2 = goal[0, 3] - p[0], goal[1, 3] - p[1], goal[2, 3] - p[2]
        for r in range(3):
            for c in range(3):
                out[i, r, c] = R[0, r] * goal[0, c] + R[1, r] * goal[1, c] + R[2, r] * goal[2, c]
            out[i, r, 3] = R[0, r] * d0 + R[1, r] * d1 + R[2, r] * d2
            out[i, 3, r] = 0.0
        out[i, 3, 3] = 1.0


@allocating
def visible_set_poses(c: np.ndarray, prm: np.ndarray, goal: np.ndarray, out: np.ndarray, ok: np.ndarray) -> None:
    """``out (M, 4, 4)``, ``ok (M,)``: candidates of per-candidate uniforms ``c (M, 6) = (u, v, z, u1, u2, u3)``:
    the target origin at pixel ``(border + u (W - 2 border) - 0.5, border + v (H - 2 border) - 0.5)`` and depth
    ``z0 + z (z1 - z0)``; the camera rotation ``Q`` (goal camera to start camera) uniform on SO(3) by Shoemake's map,
    ``cRo = Q^T c*Ro``; ``ok`` where its angle is at most ``max_rotation``. ``prm = (border, W, H, cx, cy, fx, fy, z0,
    z1, max_rotation)``."""
    visible_set_rows(c, prm, goal, out, ok, np.empty((3, 3)))


@kernel
def visible_set_rows(c: np.ndarray, prm: np.ndarray, goal: np.ndarray, out: np.ndarray, ok: np.ndarray,
                     Q: np.ndarray) -> None:
    """:func:`visible_set_poses` with its workspace ``Q (3, 3)``."""
    border, W, H, cx, cy, fx, fy, z0, z1, max_rot = (prm[0], prm[1], prm[2], prm[3], prm[4], prm[5], prm[6], prm[7],
                                                     prm[8], prm[9])
    two_pi = 2 * np.pi
    for i in range(c.shape[0]):
        u_px = border + c[i, 0] * (W - 2 * border) - 0.5
        v_px = border + c[i, 1] * (H - 2 * border) - 0.5
        z = z0 + c[i, 2] * (z1 - z0)
        a, b = math.sqrt(1.0 - c[i, 3]), math.sqrt(c[i, 3])
        w, x = a * math.sin(two_pi * c[i, 4]), a * math.cos(two_pi * c[i, 4])
        y, zz = b * math.sin(two_pi * c[i, 5]), b * math.cos(two_pi * c[i, 5])
        Q[0, 0], Q[0, 1], Q[0, 2] = 1 - 2 * (y * y + zz * zz), 2 * (x * y - zz * w), 2 * (x * zz + y * w)
        Q[1, 0], Q[1, 1], Q[1, 2] = 2 * (x * y + zz * w), 1 - 2 * (x * x + zz * zz), 2 * (y * zz - x * w)
        Q[2, 0], Q[2, 1], Q[2, 2] = 2 * (x * zz - y * w), 2 * (y * zz + x * w), 1 - 2 * (x * x + y * y)
        for r in range(3):
            for k in range(3):
                out[i, r, k] = Q[0, r] * goal[0, k] + Q[1, r] * goal[1, k] + Q[2, r] * goal[2, k]
            out[i, 3, r] = 0.0
        out[i, 0, 3] = (u_px - cx) / fx * z
        out[i, 1, 3] = (v_px - cy) / fy * z
        out[i, 2, 3] = z
        out[i, 3, 3] = 1.0
        cos = 0.5 * ((Q[0, 0] + Q[1, 1] + Q[2, 2]) - 1.0)
        ok[i] = max_rot >= np.pi or math.acos(min(1.0, max(-1.0, cos))) <= max_rot


@kernel
def draw_uniforms(bitgens: np.ndarray, rows: np.ndarray, out: np.ndarray) -> None:
    """``out[k] = gens[rows[k]].random(out.shape[1])`` for each ``k``, ``bitgens[i]`` the address of generator
    ``i``'s bit generator (:func:`vs_gym.core.jit.bitgen_address`; the generators must be alive): each draw is the
    bit generator's ``next_double``, as numpy's ``random`` draws it, so the states advance as numpy's would."""
    for k in range(rows.shape[0]):
        a = bitgens[rows[k]]
        for j in range(out.shape[1]):
            out[k, j] = next_double(a)


class GeneratorTable:
    """One ``np.random.Generator`` per row (None until set) and the addresses of their bit generators, for
    :func:`draw_uniforms`: the table holds every generator whose address it hands out, so none is freed while it
    may be drawn from, and :meth:`draw` draws only from rows that hold one."""

    def __init__(self, n: int) -> None:
        self._gens: list[np.random.Generator | None] = [None] * int(n)
        self._addresses = np.zeros(int(n), dtype=np.int64)

    def __len__(self) -> int:
        return len(self._gens)

    def __getitem__(self, i: int) -> np.random.Generator | None:
        return self._gens[i]

    def __setitem__(self, i: int, rng: np.random.Generator) -> None:
        if not isinstance(rng, np.random.Generator):
            raise TypeError(f"row {i}: expected a numpy Generator, got {type(rng).__name__}")
        self._gens[i] = rng
        self._addresses[i] = bitgen_address(rng)

    def draw(self, rows: np.ndarray, out: np.ndarray) -> None:
        """``out[k] = table[rows[k]].random(out.shape[1])`` (:func:`draw_uniforms`); ValueError for a row outside
        the table or without a generator."""
        rows = np.ascontiguousarray(rows, dtype=np.int64)
        if rows.ndim != 1 or out.ndim != 2 or out.dtype != np.float64 or len(out) != len(rows) \
                or not out.flags.c_contiguous:
            raise ValueError(f"draw needs rows (M,) and a C-contiguous float64 out (M, d), got {rows.shape}, "
                             f"{out.dtype} {out.shape}")
        if rows.size and (rows.min() < 0 or rows.max() >= len(self._gens) or not self._addresses[rows].all()):
            raise ValueError(f"rows {rows.tolist()[:8]} must hold generators of this table of {len(self._gens)}")
        draw_uniforms(self._addresses, rows, out)
