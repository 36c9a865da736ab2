"""Straight-line camera paths with polynomial FOV certificates (seed 001 section 3.2, SPEC II.7-II.11).

Pure numpy. Polynomials are coefficient vectors in **descending** powers of the path abscissa ``w`` (numpy
``polyval``); ``*`` in the paper is :func:`numpy.convolve`. Quaternions are ``(qx, qy, qz, qw)``.

The path (SPEC II.7, eqs. (11)-(13), AMB-001-6): in a reference frame ``F_ref`` the camera pose at ``w`` is
``{R(w), t(w)}`` with ``q(w) = U [w^2, w, 1]^T``, ``U = [qbar - e4 - b, b, e4]`` (``b`` in R^4) and ``t(w) = w t``,
so ``{R(0), t(0)} = {I, 0}`` and ``{R(1), t(1)} = {R, t}``. The translation is exactly linear (the straight line);
only ``b`` bends the rotation profile. Two readings (AMB-001-7), both with an explicit frame and end points:

* reading ``"I"``: ``F_ref = F°`` (the initial camera), ``w = 0`` at ``F°``, ``w = 1`` at ``F*``; tracking
  ``w = sigma``;
* reading ``"II"``: ``F_ref = F*`` (the goal camera), ``w = 0`` at ``F*``, ``w = 1`` at ``F°``; tracking
  ``w = 1 - sigma``. This one reproduces the paper's Fig. 3(d) (the ``b = 0`` plan leaves the image).

FOV certificate (SPEC II.8-II.11): with the homogeneous rotation (17), ``k_i = s^4 delta^2 K_i`` (circle) or
``s^2 K_i`` (sphere) are polynomials in ``w`` (FIX-001-1 scales ``r`` by ``s = |q|^2``); ``g1 = z0 - r s``,
``g2``, ``g3`` (22) and the border conditions ``g4..g7`` in the degree-36 ``Q`` form (AMB-001-8) or the degree-72
``P2`` form. For signed image borders ``xi`` (``x_lo < 0 < x_hi``), ``Q(xi) = g8 xi^2 + 2 m_x xi + c_x > 0`` says that
the line ``X = xi`` misses the ellipse (the paper's symmetric ``+-zeta/(2f)`` is the special case).
``g* = min_j min_[0,1] g_j`` (25) from the real roots of ``g_j'`` in ``(0, 1)`` plus the end points (AMB-001-9).

Optimisation (SPEC II.11, recommended): Nelder-Mead on ``b`` maximising the scale-free geometric margin (depth and
image-border distances of the exact ellipse on a grid of ``w``), then certification by the polynomial ``g* > 0``.
All lengths are divided by ``length_scale`` before the polynomials are built; signs do not change.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize

from vs_gym.camera import Camera
from vs_gym.geometry import inv_pose
from vs_gym.targets import CircleTarget, SpheresTarget, Target

Array = NDArray[np.float64]

E4 = np.array([0.0, 0.0, 0.0, 1.0])
READINGS = ("I", "II")


# ===================================================================== polynomial helpers
def padd(*ps: ArrayLike) -> Array:
    """Sum of polynomials of any lengths (descending coefficients)."""
    arrs = [np.atleast_1d(np.asarray(p, dtype=float)) for p in ps]
    n = max(len(p) for p in arrs)
    out = np.zeros(n)
    for p in arrs:
        out[n - len(p):] += p
    return out


def pmul(*ps: ArrayLike) -> Array:
    """Product of polynomials (the paper's ``*``, a convolution)."""
    out = np.atleast_1d(np.asarray(ps[0], dtype=float))
    for p in ps[1:]:
        out = np.convolve(out, np.atleast_1d(np.asarray(p, dtype=float)))
    return out


def poly_min_01(p: ArrayLike) -> tuple[float, float]:
    """``(min, argmin)`` of a polynomial on ``[0, 1]``: real roots of ``p'`` in ``(0, 1)`` and the end points (25).

    Leading coefficients below ``1e-14`` of the largest are dropped from ``p'`` before its roots are taken: on
    ``[0, 1]`` a monomial is at most its coefficient, so this changes ``p'`` by less than ``1e-12`` relative.
    """
    p = np.asarray(p, dtype=float)
    cand = [0.0, 1.0]
    if len(p) > 2:
        dp = np.polyder(p)
        scale = np.max(np.abs(dp))
        if scale > 0:
            dp = dp / scale
            dp = dp[int(np.argmax(np.abs(dp) >= 1e-14)):]
            roots = np.roots(dp) if len(dp) > 1 else []
            cand += [float(z.real) for z in roots if abs(z.imag) < 1e-6 and 0.0 < z.real < 1.0]
    vals = np.polyval(p, np.array(cand))
    i = int(np.argmin(vals))
    return float(vals[i]), cand[i]


# ===================================================================== quaternions
def quat_from_matrix(R: ArrayLike) -> Array:
    """Unit quaternion ``(qx, qy, qz, qw)`` of ``R`` with ``qw >= 0`` (the shorter rotation, SPEC II.7)."""
    R = np.asarray(R, dtype=float)
    tr = np.trace(R)
    if tr > 0:
        S = 2.0 * np.sqrt(tr + 1.0)
        q = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1], 0.25 * S * S]) / S
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        S = 2.0 * np.sqrt(max(1.0 + R[i, i] - R[j, j] - R[k, k], 1e-300))
        q = np.zeros(4)
        q[i] = 0.25 * S
        q[j] = (R[j, i] + R[i, j]) / S
        q[k] = (R[k, i] + R[i, k]) / S
        q[3] = (R[k, j] - R[j, k]) / S
    q = q / np.linalg.norm(q)
    return q if q[3] >= 0 else -q


def rotation_hom(q: ArrayLike) -> Array:
    """Homogeneous quaternion matrix (17) on numbers: ``|q|^2 R(q / |q|)``; ``q`` of shape ``(..., 4)``."""
    q = np.asarray(q, dtype=float)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    R = np.empty(q.shape[:-1] + (3, 3))
    R[..., 0, 0] = x * x - y * y - z * z + w * w
    R[..., 0, 1] = 2 * (x * y - z * w)
    R[..., 0, 2] = 2 * (x * z + y * w)
    R[..., 1, 0] = 2 * (x * y + z * w)
    R[..., 1, 1] = -x * x + y * y - z * z + w * w
    R[..., 1, 2] = 2 * (y * z - x * w)
    R[..., 2, 0] = 2 * (x * z - y * w)
    R[..., 2, 1] = 2 * (y * z + x * w)
    R[..., 2, 2] = -x * x - y * y + z * z + w * w
    return R


# ===================================================================== the path (eqs. 11-13)
@dataclass(frozen=True, eq=False)
class StraightLinePath:
    """Camera path ``{R(w), t(w)}`` in the reference frame of ``reading`` (module docstring).

    ``ref_T_o`` is the target pose in the reference frame (= the camera-frame pose ``cTo`` at ``w = 0``) and
    ``ref_T_end`` the camera pose at ``w = 1`` in the reference frame.
    """

    reading: str
    ref_T_o: Array
    ref_T_end: Array
    b: Array = field(default_factory=lambda: np.zeros(4))

    def __post_init__(self) -> None:
        if self.reading not in READINGS:
            raise ValueError(f"reading must be one of {READINGS}, got {self.reading!r}")
        object.__setattr__(self, "b", np.asarray(self.b, dtype=float).reshape(4))
        object.__setattr__(self, "_q_end", quat_from_matrix(self.ref_T_end[:3, :3]))
        object.__setattr__(self, "_U", np.column_stack([self._q_end - E4 - self.b, self.b, E4]))

    @property
    def q_end(self) -> Array:
        """``qbar``: unit quaternion of ``R(1)`` with ``qw >= 0``."""
        return self._q_end.copy()

    @property
    def t_end(self) -> Array:
        return self.ref_T_end[:3, 3].copy()

    @property
    def U(self) -> Array:
        """``U = [qbar - e4 - b, b, e4]`` (4 x 3, columns multiply ``w^2, w, 1``; AMB-001-6)."""
        return self._U.copy()

    @property
    def V(self) -> Array:
        """``V = [t, 0_3]`` (3 x 2, columns multiply ``w, 1``): ``t(w) = w t``."""
        return np.column_stack([self.t_end, np.zeros(3)])

    def with_b(self, b: ArrayLike) -> StraightLinePath:
        return replace(self, b=np.asarray(b, dtype=float))

    def quaternion(self, w: ArrayLike) -> Array:
        """Unnormalised ``q(w)`` (``(..., 4)``)."""
        w = np.asarray(w, dtype=float)
        return np.stack([w * w, w, np.ones_like(w)], axis=-1) @ self._U.T

    def ref_T_c(self, w: ArrayLike) -> Array:
        """Camera poses ``(..., 4, 4)`` in the reference frame (unit-normalised rotation)."""
        w = np.asarray(w, dtype=float)
        q = self.quaternion(w)
        R = rotation_hom(q) / np.sum(q * q, axis=-1)[..., None, None]
        T = np.zeros(w.shape + (4, 4))
        T[..., :3, :3] = R
        T[..., :3, 3] = w[..., None] * self.t_end
        T[..., 3, 3] = 1.0
        return T

    def cTo(self, w: ArrayLike) -> Array:
        """Planned target pose seen from the camera at abscissa ``w``: ``inv(ref_T_c(w)) @ ref_T_o``."""
        T = self.ref_T_c(w)
        R, t = T[..., :3, :3], T[..., :3, 3]
        Rt = np.swapaxes(R, -1, -2)
        inv = np.zeros_like(T)
        inv[..., :3, :3] = Rt
        inv[..., :3, 3] = -np.einsum("...ij,...j->...i", Rt, t)
        inv[..., 3, 3] = 1.0
        return inv @ self.ref_T_o

    def w_of_sigma(self, sigma: ArrayLike) -> Array:
        """Abscissa for the elapsed fraction ``sigma`` (0 at the start ``F°``, 1 at the goal ``F*``)."""
        sigma = np.asarray(sigma, dtype=float)
        return sigma if self.reading == "I" else 1.0 - sigma

    def cTo_sigma(self, sigma: ArrayLike) -> Array:
        """Planned ``cTo`` at the elapsed fraction ``sigma`` (SPEC II.12)."""
        return self.cTo(self.w_of_sigma(sigma))


def make_path(cTo_start: ArrayLike, cTo_goal: ArrayLike, reading: str = "II", b: ArrayLike | None = None
              ) -> StraightLinePath:
    """The straight path from the camera that sees ``cTo_start`` to the one that sees ``cTo_goal`` (AMB-001-7).

    Reading I: ``F_ref = F°``, end ``°T* = cTo_start @ inv(cTo_goal)``. Reading II: ``F_ref = F*``, end
    ``*T° = cTo_goal @ inv(cTo_start)`` (the pose ``{R, t}`` of ``F°`` in ``F*`` of SPEC II.1).
    """
    cTo_start, cTo_goal = np.asarray(cTo_start, dtype=float), np.asarray(cTo_goal, dtype=float)
    b = np.zeros(4) if b is None else b
    if reading == "I":
        return StraightLinePath("I", cTo_start.copy(), cTo_start @ inv_pose(cTo_goal), b)
    if reading == "II":
        return StraightLinePath("II", cTo_goal.copy(), cTo_goal @ inv_pose(cTo_start), b)
    raise ValueError(f"reading must be one of {READINGS}, got {reading!r}")


# ===================================================================== bodies in the reference frame
@dataclass(frozen=True, eq=False)
class Body:
    """A circle (``normal`` given) or a sphere (``normal`` None), in the reference frame."""

    center: Array
    radius: float
    normal: Array | None = None

    @property
    def is_circle(self) -> bool:
        return self.normal is not None


def bodies_in_reference(target: Target, ref_T_o: ArrayLike) -> list[Body]:
    """The target's circle or spheres expressed in the reference frame (``ref_T_o`` = target pose there)."""
    T = np.asarray(ref_T_o, dtype=float)
    R, t = T[:3, :3], T[:3, 3]
    if isinstance(target, CircleTarget):
        return [Body(R @ target.center + t, float(target.radius), R @ target.normal)]
    if isinstance(target, SpheresTarget):
        return [Body(R @ c + t, float(r)) for c, r in zip(target.centers, target.radii)]
    raise ValueError(f"straight-line planning handles circle and spheres targets, not {target.kind!r}")


def fov_bounds(camera: Camera, margin_px: float = 0.0) -> Array:
    """Image borders ``(x_lo, x_hi, y_lo, y_hi)`` in normalised coordinates, ``margin_px`` inside the image."""
    x_lo, x_hi, y_lo, y_hi = camera.normalized_bounds
    mx, my = margin_px / camera.fx, margin_px / camera.fy
    return np.array([x_lo + mx, x_hi - mx, y_lo + my, y_hi - my])


# ===================================================================== polynomials (eqs. 15-24)
def rotation_polynomials(U: ArrayLike) -> tuple[Array, Array]:
    """Entries ``r_ij`` (17) as a ``(3, 3, 5)`` array and ``s = |q(w)|^2`` (FIX-001-1)."""
    u1, u2, u3, u4 = np.asarray(U, dtype=float)
    c = np.convolve
    r = np.empty((3, 3, 5))
    r[0, 0] = c(u1, u1) - c(u2, u2) - c(u3, u3) + c(u4, u4)
    r[0, 1] = 2 * (c(u1, u2) - c(u3, u4))
    r[0, 2] = 2 * (c(u1, u3) + c(u2, u4))
    r[1, 0] = 2 * (c(u1, u2) + c(u3, u4))
    r[1, 1] = -c(u1, u1) + c(u2, u2) - c(u3, u3) + c(u4, u4)
    r[1, 2] = 2 * (c(u2, u3) - c(u1, u4))
    r[2, 0] = 2 * (c(u1, u3) - c(u2, u4))
    r[2, 1] = 2 * (c(u2, u3) + c(u1, u4))
    r[2, 2] = -c(u1, u1) - c(u2, u2) + c(u3, u3) + c(u4, u4)
    s = c(u1, u1) + c(u2, u2) + c(u3, u3) + c(u4, u4)
    return r, s


def centre_polynomials(r: Array, V: ArrayLike, o: ArrayLike) -> Array:
    """``x0(w), y0(w), z0(w)`` (15)-(16): ``R_hom(w)^T (o - t(w))``, a ``(3, 6)`` array (degree 5)."""
    h = np.column_stack([np.zeros(3), np.asarray(o, dtype=float)]) - np.asarray(V, dtype=float)  # rows h_j (15)
    return np.array([padd(*[np.convolve(r[i, j], h[i]) for i in range(3)]) for j in range(3)])


def normal_polynomials(r: Array, n: ArrayLike) -> Array:
    """``alpha(w), beta(w), gamma(w)`` (16): ``R_hom(w)^T n``, a ``(3, 5)`` array (degree 4)."""
    n = np.asarray(n, dtype=float)
    return np.einsum("i,ijk->jk", n, r)


def conic_polynomials(path: StraightLinePath, body: Body, length_scale: float = 1.0) -> dict[str, Any]:
    """Polynomials ``k0..k5`` (19)-(20) and ``g1`` of one body along ``path`` (lengths divided by ``length_scale``).

    Circle: ``k_i = s^4 delta^2 K_i`` (deg 18). Sphere (SPEC II.10 [MINE]): ``k_i = s^2 K_i`` (deg 10).
    ``g1 = z0 - r s`` (deg 5) in both cases (FIX-001-1).
    """
    r, s = rotation_polynomials(path.U)
    V = path.V / length_scale
    o, rad = body.center / length_scale, body.radius / length_scale
    x0, y0, z0 = centre_polynomials(r, V, o)
    lam = padd(pmul(x0, x0), pmul(y0, y0), pmul(z0, z0), -rad**2 * pmul(s, s))
    if body.is_circle:
        al, be, ga = normal_polynomials(r, body.normal)
        de = padd(pmul(al, x0), pmul(be, y0), pmul(ga, z0))
        k = [
            padd(pmul(al, al, lam), pmul(de, de), -2 * pmul(al, de, x0)),
            padd(pmul(be, be, lam), pmul(de, de), -2 * pmul(be, de, y0)),
            padd(pmul(al, be, lam), -pmul(be, de, x0), -pmul(al, de, y0)),
            padd(pmul(al, ga, lam), -pmul(ga, de, x0), -pmul(al, de, z0)),
            padd(pmul(be, ga, lam), -pmul(ga, de, y0), -pmul(be, de, z0)),
            padd(pmul(ga, ga, lam), pmul(de, de), -2 * pmul(ga, de, z0)),
        ]
    else:
        k = [padd(lam, -pmul(x0, x0)), padd(lam, -pmul(y0, y0)), -pmul(x0, y0),
             -pmul(x0, z0), -pmul(y0, z0), padd(lam, -pmul(z0, z0))]
    return {"k": k, "g1": padd(z0, -rad * s), "s": s, "center": np.array([x0, y0, z0])}


def fov_polynomials(k: list[Array], g1: Array, bounds: ArrayLike, form: str = "Q") -> dict[int, Array]:
    """``g1..g7`` (21)-(23) and ``g8 = k0 k1 - k2^2`` from the conic polynomials (AMB-001-8).

    ``form="Q"``: ``g4..g7 = Q(xi) = g8 xi^2 + 2 m xi + c`` (deg 36 for a circle); ``form="P2"``:
    ``(xi g8 + m)^2 - g_{2|3}`` (deg 72) = ``g8 Q``. ``bounds = (x_lo, x_hi, y_lo, y_hi)``, signed.
    """
    k0, k1, k2, k3, k4, k5 = k
    g8 = padd(pmul(k0, k1), -pmul(k2, k2))
    mx = padd(pmul(k1, k3), -pmul(k2, k4))
    my = padd(pmul(k0, k4), -pmul(k2, k3))
    cx = padd(pmul(k1, k5), -pmul(k4, k4))
    cy = padd(pmul(k0, k5), -pmul(k3, k3))
    g2 = padd(pmul(mx, mx), -pmul(g8, cx))
    g3 = padd(pmul(my, my), -pmul(g8, cy))
    G = {1: np.asarray(g1, dtype=float), 2: g2, 3: g3, 8: g8}
    x_lo, x_hi, y_lo, y_hi = (float(v) for v in bounds)
    for j, (xi, m, c, g) in zip((4, 5, 6, 7), ((x_lo, mx, cx, g2), (x_hi, mx, cx, g2),
                                               (y_lo, my, cy, g3), (y_hi, my, cy, g3))):
        if form == "Q":
            G[j] = padd(xi * xi * g8, 2 * xi * m, c)
        elif form == "P2":
            P = padd(xi * g8, m)
            G[j] = padd(pmul(P, P), -g)
        else:
            raise ValueError(f"form must be 'Q' or 'P2', got {form!r}")
    return G


def default_length_scale(bodies: list[Body]) -> float:
    """Mean distance of the bodies from the reference origin: makes the polynomial coefficients O(1)."""
    return float(np.mean([np.linalg.norm(bd.center) for bd in bodies])) or 1.0


def path_polynomials(path: StraightLinePath, bodies: list[Body], bounds: ArrayLike, form: str = "Q",
                     length_scale: float | None = None) -> list[dict[int, Array]]:
    """``g1..g8`` for every body (one dict per body)."""
    ls = default_length_scale(bodies) if length_scale is None else float(length_scale)
    out = []
    for bd in bodies:
        cp = conic_polynomials(path, bd, ls)
        out.append(fov_polynomials(cp["k"], cp["g1"], bounds, form))
    return out


def g_star(polys: list[dict[int, Array]], js: tuple[int, ...] = (1, 2, 3, 4, 5, 6, 7)) -> tuple[float, Array]:
    """``g*`` (25) over all bodies and ``g_j``, and the ``(n_bodies, len(js))`` table of per-polynomial minima."""
    table = np.array([[poly_min_01(G[j])[0] for j in js] for G in polys])
    return float(np.min(table)), table


# ===================================================================== exact geometry along the path
def conics_along(path: StraightLinePath, body: Body, w: ArrayLike) -> tuple[Array, Array, Array]:
    """Exact conics ``K`` ``(W, 6)``, camera-frame centres ``(W, 3)`` and ``delta = n . c`` (circle) at ``w``."""
    T = path.ref_T_c(np.atleast_1d(np.asarray(w, dtype=float)))
    R, t = T[:, :3, :3], T[:, :3, 3]
    c = np.einsum("wji,wj->wi", R, body.center - t)
    x0, y0, z0 = c.T
    lam = np.sum(c * c, axis=1) - body.radius**2
    if body.is_circle:
        n = np.einsum("wji,j->wi", R, body.normal)
        de = np.sum(n * c, axis=1)
        sd = np.where(np.abs(de) < 1e-300, 1e-300, de)
        a, bb, cc = n[:, 0] / sd, n[:, 1] / sd, n[:, 2] / sd
        K = np.stack([a * a * lam + 1 - 2 * a * x0, bb * bb * lam + 1 - 2 * bb * y0, a * bb * lam - bb * x0 - a * y0,
                      a * cc * lam - cc * x0 - a * z0, bb * cc * lam - cc * y0 - bb * z0,
                      cc * cc * lam + 1 - 2 * cc * z0], axis=1)
    else:
        de = np.ones_like(x0)
        K = np.stack([lam - x0 * x0, lam - y0 * y0, -x0 * y0, -x0 * z0, -y0 * z0, lam - z0 * z0], axis=1)
    return K, c, de


def margins_along(path: StraightLinePath, bodies: list[Body], bounds: ArrayLike, w: ArrayLike) -> Array:
    """Scale-free geometric margins ``(W, n_bodies, 5)`` along the path (SPEC II.11 recommended).

    Per body: ``(z0 - r) / r``, ``X_min - x_lo``, ``x_hi - X_max``, ``Y_min - y_lo``, ``y_hi - Y_max`` of the exact
    ellipse (extreme values in K form, SPEC II.3). A degenerate or back-facing view gets ``-1`` everywhere.
    """
    x_lo, x_hi, y_lo, y_hi = (float(v) for v in bounds)
    out = []
    for bd in bodies:
        K, c, de = conics_along(path, bd, w)
        K0, K1, K2, K3, K4, K5 = K.T
        g8 = K0 * K1 - K2 * K2
        mx, my = K1 * K3 - K2 * K4, K0 * K4 - K2 * K3
        G2 = mx * mx - g8 * (K1 * K5 - K4 * K4)
        G3 = my * my - g8 * (K0 * K5 - K3 * K3)
        ok = (g8 > 0) & (G2 >= 0) & (G3 >= 0) & (de > 0) & (c[:, 2] > 0)
        sg = np.where(ok, g8, 1.0)
        sx, sy = np.sqrt(np.where(ok, G2, 0.0)), np.sqrt(np.where(ok, G3, 0.0))
        m = np.stack([(c[:, 2] - bd.radius) / bd.radius, (-mx - sx) / sg - x_lo, x_hi - (-mx + sx) / sg,
                      (-my - sy) / sg - y_lo, y_hi - (-my + sy) / sg], axis=1)
        m[~ok] = -1.0
        out.append(m)
    return np.stack(out, axis=1)


def min_margin(path: StraightLinePath, bodies: list[Body], bounds: ArrayLike, w: ArrayLike,
               min_q_norm2: float = 0.1) -> float:
    """Smallest geometric margin along the path; a ``|q(w)|^2`` below ``min_q_norm2`` is penalised (FIX-001-1)."""
    w = np.asarray(w, dtype=float)
    m = float(np.min(margins_along(path, bodies, bounds, w)))
    s = np.sum(path.quaternion(w) ** 2, axis=-1)
    return min(m, 10.0 * (float(np.min(s)) - min_q_norm2))


# ===================================================================== planning (eq. 25, SPEC II.11)
@dataclass
class Plan:
    """A planned straight path, its certificate and bookkeeping."""

    path: StraightLinePath
    bodies: list[Body]
    bounds: Array
    g_star: float
    g_star_b0: float
    g_table: Array
    margin: float
    margin_b0: float
    certified: bool
    optimised: bool
    nfev: int = 0
    time_s: float = 0.0

    @property
    def b(self) -> Array:
        return self.path.b


def optimise_b(path: StraightLinePath, bodies: list[Body], bounds: ArrayLike, n_grid: int = 101,
               reg: float = 1e-3, maxiter: int = 1500, b0: ArrayLike | None = None, good_enough: float = 0.9
               ) -> tuple[Array, int]:
    """Nelder-Mead on ``b`` maximising ``min_margin - reg |b|^2`` over a ``w`` grid (SPEC II.11 recommended).

    ``b`` does not move the end views, so their margin bounds the path's; the search stops once the path reaches
    ``good_enough`` times that bound (the paper stops as soon as ``g* > 0``, which leaves almost no margin).
    """
    wg = np.linspace(0.0, 1.0, n_grid)
    ends = float(np.min(margins_along(path, bodies, bounds, np.array([0.0, 1.0]))))
    target = good_enough * ends if ends > 0 else np.inf

    def cost(b: Array) -> float:
        return -min_margin(path.with_b(b), bodies, bounds, wg) + reg * float(b @ b)

    def stop(intermediate_result: Any) -> None:
        x = intermediate_result.x
        if -intermediate_result.fun + reg * float(x @ x) >= target:
            raise StopIteration

    x0 = np.zeros(4) if b0 is None else np.asarray(b0, dtype=float)
    res = minimize(cost, x0, method="Nelder-Mead", callback=stop,
                   options={"xatol": 1e-5, "fatol": 1e-7, "maxiter": maxiter, "initial_simplex": x0 + np.vstack(
                       [np.zeros(4), 0.1 * np.eye(4)])})
    return np.asarray(res.x, dtype=float), int(res.nfev)


def plan_path(
    cTo_start: ArrayLike,
    cTo_goal: ArrayLike,
    target: Target,
    bounds: ArrayLike,
    reading: str = "II",
    optimise: bool | str = "auto",
    form: str = "Q",
    length_scale: float | None = None,
    n_check: int = 401,
) -> Plan:
    """Plan the straight path (SPEC II.7-II.11): certify ``b = 0``; if ``g* <= 0`` (or ``optimise=True``),
    optimise ``b`` on the geometric margin and certify the result with the polynomial ``g*``.

    ``optimise``: ``"auto"`` (the paper: only when ``g*(b=0) <= 0``), ``True`` or ``False``.
    ``margin`` is the geometric margin on ``n_check`` values of ``w``.
    """
    t0 = time.perf_counter()
    path = make_path(cTo_start, cTo_goal, reading)
    bodies = bodies_in_reference(target, path.ref_T_o)
    bounds = np.asarray(bounds, dtype=float)
    wc = np.linspace(0.0, 1.0, n_check)
    gs0, table0 = g_star(path_polynomials(path, bodies, bounds, form, length_scale))
    m0 = min_margin(path, bodies, bounds, wc)
    best = (path, gs0, table0, m0)
    nfev = 0
    do_opt = (optimise is True) or (optimise == "auto" and not (gs0 > 0 and m0 > 0))
    if do_opt:
        b = None
        for n_grid in (101, 401):
            b, n = optimise_b(path, bodies, bounds, n_grid=n_grid, b0=b)
            nfev += n
            cand = path.with_b(b)
            gs, table = g_star(path_polynomials(cand, bodies, bounds, form, length_scale))
            m = min_margin(cand, bodies, bounds, wc)
            if (gs > 0, m) > (best[1] > 0, best[3]):
                best = (cand, gs, table, m)
            if gs > 0 and m > 0:
                break
    p, gs, table, m = best
    return Plan(p, bodies, bounds, gs, gs0, table, m, m0, bool(gs > 0 and m > 0), do_opt, nfev,
                time.perf_counter() - t0)


def planned_features(path: StraightLinePath, features: Any, sigma: ArrayLike) -> Array:
    """Planned image trajectory ``s_p(sigma)`` (SPEC II.12): the model's features at the planned poses."""
    sig = np.atleast_1d(np.asarray(sigma, dtype=float))
    poses = path.cTo_sigma(sig)
    out = np.array([features.project(T) for T in poses])
    return out if np.ndim(sigma) else out[0]


def camera_positions(path: StraightLinePath, cTo_goal: ArrayLike, sigma: ArrayLike) -> Array:
    """Planned camera positions in the goal-camera frame ``F*`` (``F*`` at the origin): ``(..., 3)``."""
    T = np.asarray(cTo_goal, dtype=float) @ np.linalg.inv(path.cTo_sigma(sigma))
    return T[..., :3, 3]
