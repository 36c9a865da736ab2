"""Start candidates from uniforms, as kernels (the samplers of :mod:`vs_gym.samplers` call them).

* :func:`goal_offset_poses`: the camera offset ``p = (t, rpy) = lo + u span`` from the goal camera,
  ``cTo = inv([R(rpy), t]) cTo*`` with ``R = Rz(yaw) Ry(pitch) Rx(roll)`` (conventions, 'Rotations').
* :func:`draw_uniforms`: one sampling call's uniforms from each of many generators (given by the addresses of
  their bit generators, :func:`vs_gym.core.jit.bitgen_address`), drawn as ``Generator.random(out=row)`` draws
  them: the same streams, bit for bit; :class:`GeneratorTable` holds the generators with their addresses, so that
  an address is always that of a live generator.
* :func:`visible_set_poses`: the target anywhere in the image at a depth in a range, the relative rotation uniform
  on SO(3) (Shoemake's map from three uniforms) up to a bound.

**The sampling rule** (each target kind's ``sample`` kernel, :meth:`vs_gym.core.task.TaskCore.sample`; the single
env's ``_sample_initial_pose`` in Python): a row draws one sampler call's uniforms from its generator
(:func:`draw_row`), maps its candidates in order (:func:`candidate_row`) and keeps the first valid one that the
kind's ``accept_row`` accepts; every valid candidate checked counts as a try, and a row that reaches ``max_tries``
tries at the end of a call without a start has failed. Rows use only their own generators, so they run on any
threads in any order. Each kind writes this loop around its own ``accept_row`` (a dozen lines): one loop taking the
kind's function as an argument, or made by a factory closing over it, is recompiled in every process, because
numba's on-disk cache cannot key a kernel on the function it receives.
"""

from __future__ import annotations

import math

import numpy as np

from vs_gym.core.jit import allocating, bitgen_address, kernel, next_double, row


@allocating
def goal_offset_poses(u: np.ndarray, prm: np.ndarray, goal: np.ndarray, out: np.ndarray) -> None:
    """``out (M, 4, 4)``: the candidates of uniforms ``u (M, 6)``, ``prm = (lo (6), span (6))`` of the offset ``(t,
    rpy)`` (``R^T`` applied to the goal's rotation and to ``t* - t``)."""
    goal_offset_rows(u, prm, goal, out, np.empty(6), np.empty((3, 3)))


@kernel
def goal_offset_rows(u: np.ndarray, prm: np.ndarray, goal: np.ndarray, out: np.ndarray, p: np.ndarray,
                     R: np.ndarray) -> None:
    """:func:`goal_offset_poses` with its workspaces ``p (6,)``, ``R (3, 3)``."""
    for i in range(u.shape[0]):
        goal_offset_row(u[i], prm, goal, out[i], p, R)


@row
def goal_offset_row(c: np.ndarray, prm: np.ndarray, goal: np.ndarray, out: np.ndarray, p: np.ndarray,
                    R: np.ndarray) -> None:
    """One candidate ``out (4, 4)`` of :func:`goal_offset_poses` from its 6 uniforms ``c``."""
    for k in range(6):
        p[k] = prm[k] + c[k] * prm[6 + k]
    cr, sr, cp, sp = math.cos(p[3]), math.sin(p[3]), math.cos(p[4]), math.sin(p[4])
    cy, sy = math.cos(p[5]), math.sin(p[5])
    R[0, 0], R[0, 1], R[0, 2] = cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr
    R[1, 0], R[1, 1], R[1, 2] = sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr
    R[2, 0], R[2, 1], R[2, 2] = -sp, cp * sr, cp * cr
    d0, d1, d2 = goal[0, 3] - p[0], goal[1, 3] - p[1], goal[2, 3] - p[2]
    for r in range(3):
        for c_ in range(3):
            out[r, c_] = R[0, r] * goal[0, c_] + R[1, r] * goal[1, c_] + R[2, r] * goal[2, c_]
        out[r, 3] = R[0, r] * d0 + R[1, r] * d1 + R[2, r] * d2
        out[3, r] = 0.0
    out[3, 3] = 1.0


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
    for i in range(c.shape[0]):
        ok[i] = visible_set_row(c[i], prm, goal, out[i], Q)


@row
def visible_set_row(c: np.ndarray, prm: np.ndarray, goal: np.ndarray, out: np.ndarray, Q: np.ndarray) -> bool:
    """One candidate ``out (4, 4)`` of :func:`visible_set_poses` from its 6 uniforms ``c``; whether its rotation is
    within the bound."""
    border, W, H, cx, cy, fx, fy, z0, z1, max_rot = (prm[0], prm[1], prm[2], prm[3], prm[4], prm[5], prm[6], prm[7],
                                                     prm[8], prm[9])
    two_pi = 2 * np.pi
    u_px = border + c[0] * (W - 2 * border) - 0.5
    v_px = border + c[1] * (H - 2 * border) - 0.5
    z = z0 + c[2] * (z1 - z0)
    a, b = math.sqrt(1.0 - c[3]), math.sqrt(c[3])
    w, x = a * math.sin(two_pi * c[4]), a * math.cos(two_pi * c[4])
    y, zz = b * math.sin(two_pi * c[5]), b * math.cos(two_pi * c[5])
    Q[0, 0], Q[0, 1], Q[0, 2] = 1 - 2 * (y * y + zz * zz), 2 * (x * y - zz * w), 2 * (x * zz + y * w)
    Q[1, 0], Q[1, 1], Q[1, 2] = 2 * (x * y + zz * w), 1 - 2 * (x * x + zz * zz), 2 * (y * zz - x * w)
    Q[2, 0], Q[2, 1], Q[2, 2] = 2 * (x * zz - y * w), 2 * (y * zz + x * w), 1 - 2 * (x * x + y * y)
    for r in range(3):
        for k in range(3):
            out[r, k] = Q[0, r] * goal[0, k] + Q[1, r] * goal[1, k] + Q[2, r] * goal[2, k]
        out[3, r] = 0.0
    out[0, 3] = (u_px - cx) / fx * z
    out[1, 3] = (v_px - cy) / fy * z
    out[2, 3] = z
    out[3, 3] = 1.0
    cos = 0.5 * ((Q[0, 0] + Q[1, 1] + Q[2, 2]) - 1.0)
    return max_rot >= np.pi or math.acos(min(1.0, max(-1.0, cos))) <= max_rot


#: the kinds of start candidates a sampling kernel maps uniforms with (:func:`candidate_row`)
GOAL_OFFSET, VISIBLE_SET = 0, 1


@row
def candidate_row(u: np.ndarray, k: int, layout: np.ndarray, mode: int, prm: np.ndarray, goal: np.ndarray,
                  c: np.ndarray, C: np.ndarray, p: np.ndarray, R: np.ndarray) -> bool:
    """Candidate ``k`` ``C (4, 4)`` of one sampling call's uniforms ``u``: its 6 uniforms are ``u[layout[k]]``
    (the sampler's ``split_uniforms`` layout), mapped by :func:`goal_offset_row` (``mode`` :data:`GOAL_OFFSET`) or
    :func:`visible_set_row` (:data:`VISIBLE_SET`); whether the candidate is valid (the rotation bound)."""
    for j in range(6):
        c[j] = u[layout[k, j]]
    if mode == GOAL_OFFSET:
        goal_offset_row(c, prm, goal, C, p, R)
        return True
    return visible_set_row(c, prm, goal, C, R)


@row
def copy_pose(C: np.ndarray, out: np.ndarray) -> None:
    """``out[:] = C`` for a ``(4, 4)`` pose, element by element (a slice copy would allocate)."""
    for r in range(4):
        for k in range(4):
            out[r, k] = C[r, k]


@row
def draw_row(bitgen: int, u: np.ndarray) -> None:
    """``u`` filled with the next doubles of the bit generator at ``bitgen`` (``Generator.random(out=u)``)."""
    for j in range(u.shape[0]):
        u[j] = next_double(bitgen)


@kernel
def draw_uniforms(bitgens: np.ndarray, rows: np.ndarray, out: np.ndarray) -> None:
    """``out[k] = gens[rows[k]].random(out.shape[1])`` for each ``k``, ``bitgens[i]`` the address of generator
    ``i``'s bit generator (:func:`vs_gym.core.jit.bitgen_address`; the generators must be alive): each draw is the
    bit generator's ``next_double``, as numpy's ``random`` draws it, so the states advance as numpy's would."""
    for k in range(rows.shape[0]):
        draw_row(bitgens[rows[k]], out[k])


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

    def addresses(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(addresses, rows)`` for a kernel that draws from the generators of ``rows`` (:func:`draw_row` of
        ``addresses[rows[k]]``): the table's addresses, and ``rows`` as int64; ValueError for a row outside the table
        or without a generator. The table holds those generators as long as it lives."""
        rows = np.ascontiguousarray(rows, dtype=np.int64)
        if rows.ndim != 1:
            raise ValueError(f"rows must be one-dimensional, got shape {rows.shape}")
        if rows.size and (rows.min() < 0 or rows.max() >= len(self._gens) or not self._addresses[rows].all()):
            raise ValueError(f"rows {rows.tolist()[:8]} must hold generators of this table of {len(self._gens)}")
        return self._addresses, rows

    def draw(self, rows: np.ndarray, out: np.ndarray) -> None:
        """``out[k] = table[rows[k]].random(out.shape[1])`` (:func:`draw_uniforms`); ValueError for a row outside
        the table or without a generator."""
        addresses, rows = self.addresses(rows)
        if out.ndim != 2 or out.dtype != np.float64 or len(out) != len(rows) or not out.flags.c_contiguous:
            raise ValueError(f"draw needs rows (M,) and a C-contiguous float64 out (M, d), got {rows.shape}, "
                             f"{out.dtype} {out.shape}")
        draw_uniforms(addresses, rows, out)
