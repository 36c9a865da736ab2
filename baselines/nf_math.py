"""Navigation-function mathematics of seed paper 000 (Cowan, Lopes, Koditschek), pure numpy (SPEC part I).

Everything here is a pure function of numbers; no environment is touched.

* FOV cone ``W_c`` of ``(alpha, beta)`` (SPEC I.2, AMB-000-1; ``alpha, beta`` and the safe apex offset ``d``
  (FIX-000-1) come from :func:`vs_gym.visibility.admissible_cone`, which the env's start sampler also uses).
* The chart ``h(q) = h1 h2 h3`` (SPEC I.5, seed 000 Appendix B, eqs. (11)-(12)) and its closed-form inverse, for the
  paper's chart (``variant="paper"``) and for the exact "pinhole" variant of SPEC I.5 [MINE] whose box is exactly
  ``W' ∩ F`` (rotation frame built on the pinhole line of sight).
* The model-space NF ``varphi`` on ``D^5 x S^1`` (eqs. (2)-(3)), the maps ``b1``, ``b2`` (eqs. (4)-(6)) and the
  composed ``Phi(q) = varphi(b2(b1(q)))`` with its chain-rule gradient (SPEC I.6, eq. (7)).
* The chart twist Jacobian ``J(q)`` (SPEC I.8 table) and the eye-in-hand twist ``xi_c = -J(q) qdot``.
* The comparison potentials (9) and (10) (SPEC I.9) and their gradients in the chart coordinates (AMB-000-7):
  ``dy/dq = -L(y, Z) J(q)`` with ``L`` the point interaction matrix, since ``y_dot = L xi_c`` and ``xi_c = -J qdot``.
* ``V'`` membership, a sampler of poses in ``V'`` (inside the chart box) and the free-camera plant
  ``cTo <- exp(-xi^ dt) cTo`` (SPEC I.8 case 2) for closed-loop checks without the environment.

Chart coordinates ``q = (q1..q6)``: ``q1 > 0`` the distance from the apex ``d e3`` of the admissible cone, ``(q2, q3)``
spherical angles of the centre direction, ``(q4, q5, q6)`` XYZ Euler angles of the body about that direction.
Table 1 box: ``|q2| < alpha``, ``|q3| < gamma``, ``|q4|, |q5| < pi/2``, ``q6`` mod 2 pi; ``gamma = beta`` (AMB-000-2).

Length unit of ``b1`` (SPEC I.6 allows any ``l > 0`` in ``(q1 - l) / (q1 + l)``): callers pass ``ell``; the NF policy
uses ``ell = q1*``, the goal's distance from the apex, so that the goal maps to ``a1* = 0``.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from vs_gym.features.points import point_interaction, project_points
from vs_gym.geometry import exp_se3

Array = NDArray[np.float64]
Variant = Literal["paper", "pinhole"]
VARIANTS: tuple[str, ...] = ("paper", "pinhole")

HALF_PI = 0.5 * math.pi
TWO_PI = 2.0 * math.pi
#: curvature of the model-space NF at its minimum, ``Hess varphi(0, 0) = diag(2, 2, 2, 2, 2, 1)`` (SPEC I.4)
PHI_HESS_AT_MIN = np.array([2.0, 2.0, 2.0, 2.0, 2.0, 1.0])
#: the four image triangles of eq. (10)
TRIPLES: tuple[tuple[int, int, int], ...] = ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3))


def _check_variant(variant: str) -> None:
    if variant not in VARIANTS:
        raise ValueError(f"chart variant must be one of {VARIANTS}, got {variant!r}")


def wrap_angle(a: float) -> float:
    """Angle in ``[-pi, pi)``."""
    return (a + math.pi) % TWO_PI - math.pi


def r2_matrix(q2: float, q3: float) -> Array:
    """``R2 = Ry(q2) Rx(-q3)`` of the spherical-coordinate factor ``h2`` (SPEC I.5); ``R2 e3 = T2 / q1``."""
    c2, s2, c3, s3 = math.cos(q2), math.sin(q2), math.cos(q3), math.sin(q3)
    return np.array([[c2, -s2 * s3, s2 * c3], [0.0, c3, s3], [-s2, -c2 * s3, c2 * c3]])


def r3_matrix(q4: float, q5: float, q6: float) -> Array:
    """``R3 = Rx(-q4) Ry(-q5) Rz(-q6)``, the XYZ Euler factor ``h3`` (SPEC I.5, seed 000 Appendix B)."""
    c4, s4, c5, s5, c6, s6 = math.cos(q4), math.sin(q4), math.cos(q5), math.sin(q5), math.cos(q6), math.sin(q6)
    return np.array(
        [
            [c5 * c6, c5 * s6, -s5],
            [s4 * s5 * c6 - c4 * s6, s4 * s5 * s6 + c4 * c6, s4 * c5],
            [c4 * s5 * c6 + s4 * s6, c4 * s5 * s6 - s4 * c6, c4 * c5],
        ]
    )


# ====================================================================== FOV cone (SPEC I.2)
def fov_vectors(alpha: float, beta: float) -> Array:
    """The four edge rays ``v_i = (±sin a cos b, ±sin b, cos a cos b)`` of ``W_c`` (SPEC I.2, AMB-000-1), in order."""
    sa, ca, sb, cb = math.sin(alpha), math.cos(alpha), math.sin(beta), math.cos(beta)
    return np.array(
        [[sa * cb, sb, ca * cb], [-sa * cb, sb, ca * cb], [-sa * cb, -sb, ca * cb], [sa * cb, -sb, ca * cb]]
    )


def fov_normals(alpha: float, beta: float) -> Array:
    """Inward unit normals (4, 3) of the faces of ``W_c``: ``(∓cos a, 0, sin a)`` and ``(0, ∓1, k) / sqrt(1 + k^2)``
    with ``k = tan(beta) / cos(alpha)`` (SPEC I.2)."""
    ca, sa = math.cos(alpha), math.sin(alpha)
    k = math.tan(beta) / ca
    nk = math.sqrt(1.0 + k * k)
    return np.array([[-ca, 0.0, sa], [ca, 0.0, sa], [0.0, -1.0 / nk, k / nk], [0.0, 1.0 / nk, k / nk]])


def in_fov_cone(p_cam: ArrayLike, alpha: float, beta: float, apex_z: float = 0.0) -> Array:
    """True where camera-frame points ``(..., 3)`` lie strictly inside ``W_c`` shifted to the apex ``apex_z e3``."""
    p = np.asarray(p_cam, dtype=float) - np.array([0.0, 0.0, apex_z])
    return np.all(p @ fov_normals(alpha, beta).T > 0.0, axis=-1)


def in_v_prime(cTo: ArrayLike, alpha: float, beta: float, d: float) -> bool:
    """``cTo ∈ V' = W' ∩ F``: ``T ∈ W_a`` (the cone ``W_c`` shifted to ``d e3``) and facing ``T . r3 > 0`` (eq. (1))."""
    H = np.asarray(cTo, dtype=float)
    T = H[:3, 3]
    return bool(in_fov_cone(T, alpha, beta, d)) and float(T @ H[:3, 2]) > 0.0


# ====================================================================== chart h and its inverse (SPEC I.5)
def _psi_of(T: Array) -> tuple[float, float]:
    """Spherical angles of the pinhole line of sight to ``T``: ``R2(psi2, psi3) e3 = T / |T|`` (pinhole variant)."""
    nT = math.sqrt(T[0] * T[0] + T[1] * T[1] + T[2] * T[2])
    return math.atan2(T[0], T[2]), math.asin(max(-1.0, min(1.0, T[1] / nT)))


def chart_h(q: ArrayLike, d: float, variant: Variant = "paper") -> Array:
    """``h(q)`` as a 4x4 ``cTo``: ``R = R2 R3``, ``T = d e3 + q1 (s2 c3, s3, c2 c3)`` (SPEC I.5).

    ``variant="pinhole"`` builds ``R2`` on the pinhole direction of ``T`` instead (SPEC I.5 [MINE] exact variant).
    """
    _check_variant(variant)
    q1, q2, q3, q4, q5, q6 = (float(v) for v in q)
    c3 = math.cos(q3)
    T = np.array([q1 * math.sin(q2) * c3, q1 * math.sin(q3), d + q1 * math.cos(q2) * c3])
    if variant == "paper":
        Ra = r2_matrix(q2, q3)
    else:
        Ra = r2_matrix(*_psi_of(T))
    H = np.eye(4)
    H[:3, :3] = Ra @ r3_matrix(q4, q5, q6)
    H[:3, 3] = T
    return H


def chart_h_inv(cTo: ArrayLike, d: float, variant: Variant = "paper") -> Array:
    """Closed-form ``h^{-1}`` (SPEC I.5): ``w = T - d e3``, ``q1 = |w|``, ``q3 = asin(u_y)``, ``q2 = atan2(u_x, u_z)``,
    ``M = R2^T R = R3``, ``q5 = asin(-M13)``, ``q4 = atan2(M23, M33)``, ``q6 = atan2(M12, M11)``.

    Unique on the Table-1 box; elsewhere it returns a representative with ``|q5| <= pi/2`` (``q1 = 0`` gives nan).
    """
    _check_variant(variant)
    H = np.asarray(cTo, dtype=float)
    T = H[:3, 3]
    wx, wy, wz = float(T[0]), float(T[1]), float(T[2]) - d
    q1 = math.sqrt(wx * wx + wy * wy + wz * wz)
    if not q1 > 0.0:
        return np.full(6, np.nan)
    q3 = math.asin(max(-1.0, min(1.0, wy / q1)))
    q2 = math.atan2(wx, wz)
    if variant == "paper":
        M = r2_matrix(q2, q3).T @ H[:3, :3]
    else:
        M = r2_matrix(*_psi_of(T)).T @ H[:3, :3]
    q5 = math.asin(max(-1.0, min(1.0, -float(M[0, 2]))))
    q4 = math.atan2(float(M[1, 2]), float(M[2, 2]))
    q6 = math.atan2(float(M[0, 1]), float(M[0, 0]))
    return np.array([q1, q2, q3, q4, q5, q6])


def in_chart_box(q: ArrayLike, alpha: float, gamma: float) -> bool:
    """``q`` inside the Table-1 box: ``q1 > 0``, ``|q2| < alpha``, ``|q3| < gamma``, ``|q4|, |q5| < pi/2``."""
    q1, q2, q3, q4, q5, q6 = (float(v) for v in q)
    return bool(
        q1 > 0.0 and abs(q2) < alpha and abs(q3) < gamma and abs(q4) < HALF_PI and abs(q5) < HALF_PI
        and math.isfinite(q1) and math.isfinite(q6)
    )


# ====================================================================== chart twist Jacobian (SPEC I.8)
def chart_jacobian(q: ArrayLike, d: float, variant: Variant = "paper") -> Array:
    """``J(q)`` (6 x 6): column ``k`` is the spatial twist ``(v_k; w_k)`` of the target in the camera frame,
    ``dH/dq_k H^{-1} = [[w_k]x, v_k; 0, 0]``, ``v_k = dT/dq_k - w_k x T`` (SPEC I.8 table).

    Pinhole variant: the columns 1-3 gain the rotation of ``R2(psi(T))``, ``w = e_y dpsi2 - Ry(psi2) e_x dpsi3``.
    Written with scalars: it runs in every control step.
    """
    _check_variant(variant)
    q1, q2, q3, q4, q5 = float(q[0]), float(q[1]), float(q[2]), float(q[3]), float(q[4])
    c2, s2, c3, s3 = math.cos(q2), math.sin(q2), math.cos(q3), math.sin(q3)
    c4, s4, c5, s5 = math.cos(q4), math.sin(q4), math.cos(q5), math.sin(q5)
    T = (q1 * s2 * c3, q1 * s3, d + q1 * c2 * c3)
    dT = [(s2 * c3, s3, c2 * c3), (q1 * c2 * c3, 0.0, -q1 * s2 * c3), (-q1 * s2 * s3, q1 * c3, -q1 * c2 * s3)]
    if variant == "paper":
        p2, p3 = q2, q3
        W = [(0.0, 0.0, 0.0), (0.0, 1.0, 0.0), (-c2, 0.0, s2)]
    else:
        p2, p3 = _psi_of(T)
        cp2, sp2 = math.cos(p2), math.sin(p2)
        rxz = T[0] * T[0] + T[2] * T[2]
        nT2 = rxz + T[1] * T[1]
        k3 = 1.0 / (nT2 * math.sqrt(rxz))
        W = []
        for t in dT:  # d psi2 = (Tz, 0, -Tx) . dT / rxz ; d psi3 = (|T|^2 e_y - Ty T) . dT / (|T|^2 sqrt(rxz))
            dp2 = (T[2] * t[0] - T[0] * t[2]) / rxz
            dp3 = (nT2 * t[1] - T[1] * (T[0] * t[0] + T[1] * t[1] + T[2] * t[2])) * k3
            W.append((-cp2 * dp3, dp2, sp2 * dp3))
    cb2, sb2, cb3, sb3 = math.cos(p2), math.sin(p2), math.cos(p3), math.sin(p3)
    # R2(p2, p3) rows: [cb2, -sb2 sb3, sb2 cb3], [0, cb3, sb3], [-sb2, -cb2 sb3, cb2 cb3]
    def r2(a: float, b: float, c: float) -> tuple[float, float, float]:
        return (cb2 * a - sb2 * sb3 * b + sb2 * cb3 * c, cb3 * b + sb3 * c, -sb2 * a - cb2 * sb3 * b + cb2 * cb3 * c)

    w4 = r2(-1.0, 0.0, 0.0)
    w5 = r2(0.0, -c4, s4)
    w6 = r2(s5, -s4 * c5, -c4 * c5)
    cols_w = [W[0], W[1], W[2], w4, w5, w6]
    cols_dt = [dT[0], dT[1], dT[2], (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)]
    Tx, Ty, Tz = T
    J = np.empty((6, 6))
    for k in range(6):
        wx, wy, wz = cols_w[k]
        tx, ty, tz = cols_dt[k]
        J[0, k] = tx - (wy * Tz - wz * Ty)
        J[1, k] = ty - (wz * Tx - wx * Tz)
        J[2, k] = tz - (wx * Ty - wy * Tx)
        J[3, k] = wx
        J[4, k] = wy
        J[5, k] = wz
    return J


def camera_twist(J: ArrayLike, qdot: ArrayLike) -> Array:
    """Eye-in-hand camera twist ``xi_c = -J(q) qdot`` (camera body twist ``(v, w)``, target fixed; SPEC I.8 case 2)."""
    return -np.asarray(J, dtype=float) @ np.asarray(qdot, dtype=float)


# ====================================================================== model-space NF (SPEC I.4, eqs. (2)-(3))
def phi_tilde(z: ArrayLike) -> float:
    """``(|x|^2 + 1 - cos theta) / prod(1 - x_i^2)`` on ``D^5 x S^1`` (eq. (2)); ``inf`` outside ``D^5``."""
    z = np.asarray(z, dtype=float)
    x = z[:5]
    D = float(np.prod(1.0 - x * x))
    if not (np.max(np.abs(x)) < 1.0 and D > 0.0):
        return math.inf
    return float((x @ x + 1.0 - math.cos(z[5])) / D)


def phi(z: ArrayLike) -> float:
    """``varphi = phi_tilde / (1 + phi_tilde) ∈ [0, 1)``; 1 on (and outside) the boundary ``|x|_inf = 1`` (eq. (3))."""
    pt = phi_tilde(z)
    return 1.0 if math.isinf(pt) else pt / (1.0 + pt)


def grad_phi_tilde(z: ArrayLike) -> Array:
    """``d phi_tilde / dx_i = 2 x_i (1 - x_i^2 + N) / ((1 - x_i^2) D)``, ``d/dtheta = sin(theta) / D`` (SPEC I.4)."""
    z = np.asarray(z, dtype=float)
    x = z[:5]
    omx = 1.0 - x * x
    D = float(np.prod(omx))
    N = float(x @ x + 1.0 - math.cos(z[5]))
    g = np.empty(6)
    g[:5] = 2.0 * x * (omx + N) / (omx * D)
    g[5] = math.sin(z[5]) / D
    return g


def grad_phi(z: ArrayLike) -> Array:
    """``grad varphi = grad phi_tilde / (1 + phi_tilde)^2`` (SPEC I.4); zero outside ``D^5``."""
    z = np.asarray(z, dtype=float)
    x = z[:5]
    omx = 1.0 - x * x
    D = float(np.prod(omx))
    if not (np.max(np.abs(x)) < 1.0 and D > 0.0):
        return np.zeros(6)
    N = float(x @ x + 1.0 - math.cos(z[5]))
    # grad phi_tilde / (1 + N/D)^2 = grad phi_tilde * D^2 / (D + N)^2 (stable for tiny D)
    s = D / (D + N) ** 2
    g = np.empty(6)
    g[:5] = 2.0 * x * (omx + N) / omx * s
    g[5] = math.sin(z[5]) * s
    return g


# ====================================================================== b1, b2 and the composed NF (SPEC I.6)
def b1(q: ArrayLike, alpha: float, gamma: float, ell: float = 1.0) -> Array:
    """``b1(q) = ((q1 - l)/(q1 + l), q2/alpha, q3/gamma, q4/(pi/2), q5/(pi/2), q6)`` (eq. (4), unit ``l``)."""
    q = np.asarray(q, dtype=float)
    return np.array(
        [(q[0] - ell) / (q[0] + ell), q[1] / alpha, q[2] / gamma, q[3] / HALF_PI, q[4] / HALF_PI, q[5]]
    )


def db1(q: ArrayLike, alpha: float, gamma: float, ell: float = 1.0) -> Array:
    """Diagonal of ``D b1``: ``(2l/(q1 + l)^2, 1/alpha, 1/gamma, 2/pi, 2/pi, 1)``."""
    q = np.asarray(q, dtype=float)
    return np.array([2.0 * ell / (q[0] + ell) ** 2, 1.0 / alpha, 1.0 / gamma, 1.0 / HALF_PI, 1.0 / HALF_PI, 1.0])


def b2(a: ArrayLike, astar: ArrayLike) -> Array:
    """``m_{a*}(a) = (a - a*)/(1 - a a*)`` on the first five coordinates, ``a6 - a6*`` mod 2 pi (eqs. (5)-(6))."""
    a, s = np.asarray(a, dtype=float), np.asarray(astar, dtype=float)
    out = np.empty(6)
    out[:5] = (a[:5] - s[:5]) / (1.0 - a[:5] * s[:5])
    out[5] = wrap_angle(float(a[5] - s[5]))
    return out


def db2(a: ArrayLike, astar: ArrayLike) -> Array:
    """Diagonal of ``D b2``: ``m'(a) = (1 - a*^2)/(1 - a a*)^2``, and 1 for the angle."""
    a, s = np.asarray(a, dtype=float), np.asarray(astar, dtype=float)
    out = np.ones(6)
    out[:5] = (1.0 - s[:5] ** 2) / (1.0 - a[:5] * s[:5]) ** 2
    return out


class NavigationFunction:
    """``Phi(q) = varphi(b2(b1(q)))`` on the chart box, minimum at ``q*`` (SPEC I.6, seed 000 eq. (7)).

    ``alpha``, ``gamma`` are the box half-widths of ``q2``, ``q3`` (``gamma = beta``, AMB-000-2); ``ell`` the length
    unit of ``b1``; ``qstar`` the goal coordinates ``h^{-1}(H*)`` (must lie inside the box).
    """

    def __init__(self, qstar: ArrayLike, alpha: float, gamma: float, ell: float | None = None) -> None:
        self.qstar = np.array(qstar, dtype=float)
        self.alpha, self.gamma = float(alpha), float(gamma)
        if not in_chart_box(self.qstar, self.alpha, self.gamma):
            raise ValueError(f"the goal q* = {self.qstar.round(4).tolist()} lies outside the chart box")
        self.ell = float(self.qstar[0] if ell is None else ell)
        if not self.ell > 0.0:
            raise ValueError(f"the length unit ell must be > 0, got {ell!r}")
        self.astar = b1(self.qstar, self.alpha, self.gamma, self.ell)
        # constants of the per-coordinate chain rule
        self._inv = np.array([0.0, 1.0 / self.alpha, 1.0 / self.gamma, 1.0 / HALF_PI, 1.0 / HALF_PI, 1.0])
        self._s = self.astar[:5].copy()
        self._one_m_s2 = 1.0 - self._s**2

    def z(self, q: ArrayLike) -> Array:
        """Model-space point ``b2(b1(q)) ∈ D^5 x S^1``."""
        return b2(b1(q, self.alpha, self.gamma, self.ell), self.astar)

    def in_domain(self, q: ArrayLike) -> bool:
        """``q`` in the Table-1 box (where ``Phi < 1``)."""
        return in_chart_box(q, self.alpha, self.gamma)

    def value(self, q: ArrayLike) -> float:
        """``Phi(q)``; 1 outside the box."""
        if not self.in_domain(q):
            return 1.0
        return phi(self.z(q))

    def grad(self, q: ArrayLike) -> Array:
        """``dPhi/dq_k = dvarphi/dz_k m'_k(a_k) b1'_k(q_k)`` (SPEC I.6); zero outside the box."""
        if not self.in_domain(q):
            return np.zeros(6)
        ell = self.ell
        q1 = float(q[0])
        a = ((q1 - ell) / (q1 + ell), q[1] * self._inv[1], q[2] * self._inv[2], q[3] * self._inv[3],
             q[4] * self._inv[4])
        b1p = (2.0 * ell / (q1 + ell) ** 2, self._inv[1], self._inv[2], self._inv[3], self._inv[4])
        # z = b2(a), dz/dq = m'(a) b1'(q), then grad varphi(z) with D = prod(1 - z^2), N = |z|^2 + 1 - cos(theta)
        z, dz = [0.0] * 5, [0.0] * 5
        D, N = 1.0, 0.0
        for k in range(5):
            sk = float(self._s[k])
            den = 1.0 - float(a[k]) * sk
            zk = (float(a[k]) - sk) / den
            z[k] = zk
            dz[k] = float(self._one_m_s2[k]) / (den * den) * float(b1p[k])
            D *= 1.0 - zk * zk
            N += zk * zk
        th = float(q[5]) - float(self.astar[5])
        N += 1.0 - math.cos(th)
        if not D > 0.0:
            return np.zeros(6)
        c = D / (D + N) ** 2  # grad phi_tilde / (1 + N/D)^2
        g = np.empty(6)
        for k in range(5):
            omz = 1.0 - z[k] * z[k]
            g[k] = 2.0 * z[k] * (omz + N) / omz * c * dz[k]
        g[5] = math.sin(th) * c
        return g

    def hessian_diag_at_goal(self) -> Array:
        """``Hess Phi(q*)`` (diagonal): ``diag(2, 2, 2, 2, 2, 1) * (m'_k(a*_k) b1'_k(q*_k))^2`` (grad varphi = 0)."""
        dz = db2(self.astar, self.astar) * db1(self.qstar, self.alpha, self.gamma, self.ell)
        return PHI_HESS_AT_MIN * dz**2


# ====================================================================== comparison potentials (SPEC I.9)
def image_potential(y: ArrayLike, ystar: ArrayLike) -> float:
    """``hat varphi(y) = sum_i |y_i - y_i*|^2`` (eq. (9))."""
    e = np.asarray(y, dtype=float) - np.asarray(ystar, dtype=float)
    return float(np.sum(e * e))


def image_potential_grad_y(y: ArrayLike, ystar: ArrayLike) -> Array:
    """``d hat varphi / dy = 2 (y - y*)`` (same shape as ``y``)."""
    return 2.0 * (np.asarray(y, dtype=float) - np.asarray(ystar, dtype=float))


def triangle_dets(y: Array) -> tuple[Array, Array]:
    """Signed ``det[[y_i, y_j, y_k], [1, 1, 1]]`` for the four triples and their gradients (4, N, 2)."""
    dets = np.empty(4)
    grads = np.zeros((4, y.shape[0], 2))
    for t, (i, j, k) in enumerate(TRIPLES):
        ej, ek = y[j] - y[i], y[k] - y[i]
        dets[t] = ej[0] * ek[1] - ej[1] * ek[0]
        gj = np.array([ek[1], -ek[0]])
        gk = np.array([-ej[1], ej[0]])
        grads[t, j] = gj
        grads[t, k] = gk
        grads[t, i] = -(gj + gk)
    return dets, grads


def barrier_potential(y: ArrayLike, ystar: ArrayLike) -> float:
    """``varphi'(y) = sum_i |y_i - y_i*|^2 / prod_S |det[y_i y_j y_k; 1 1 1]|^{1/2}`` (eq. (10), AMB-000-6);
    ``inf`` on a degenerate (collinear) image."""
    y = np.asarray(y, dtype=float).reshape(-1, 2)
    dets, _ = triangle_dets(y)
    den = float(np.prod(np.sqrt(np.abs(dets))))
    num = image_potential(y, np.asarray(ystar, dtype=float).reshape(-1, 2))
    return num / den if den > 0.0 else math.inf


def barrier_potential_grad_y(y: ArrayLike, ystar: ArrayLike) -> Array:
    """Gradient of eq. (10) in ``y``: ``(grad N - N/2 sum_t grad det_t / det_t) / D`` (shape ``(N, 2)``)."""
    y = np.asarray(y, dtype=float).reshape(-1, 2)
    ys = np.asarray(ystar, dtype=float).reshape(-1, 2)
    dets, grads = triangle_dets(y)
    den = float(np.prod(np.sqrt(np.abs(dets))))
    if not den > 0.0:
        return np.full(y.shape, np.nan)
    e = y - ys
    num = float(np.sum(e * e))
    g = 2.0 * e - 0.5 * num * np.tensordot(1.0 / dets, grads, axes=1)
    return g / den


def image_jacobian_q(cTo: ArrayLike, points_o: ArrayLike, J: ArrayLike) -> Array:
    """``dy/dq = -L(y, Z) J(q)`` (2N x 6): the chain rule through the projection (AMB-000-7)."""
    y, Z = project(cTo, points_o)
    return -point_interaction(y, Z) @ np.asarray(J, dtype=float)


def project(cTo: ArrayLike, points_o: ArrayLike) -> tuple[Array, Array]:
    """Normalised image points ``(N, 2)`` and depths ``(N,)`` of target-frame points (SPEC I.1)."""
    return project_points(cTo, points_o)


def potential_q(kind: str, q: ArrayLike, points_o: ArrayLike, ystar: ArrayLike, d: float,
                variant: Variant = "paper") -> float:
    """Potential (9) (``kind="image"``) or (10) (``kind="barrier"``) as a function of the chart coordinates."""
    H = chart_h(q, d, variant)
    y, Z = project(H, points_o)
    if np.any(Z <= 0.0):
        return math.inf
    return image_potential(y, ystar) if kind == "image" else barrier_potential(y, ystar)


def potential_grad_q(kind: str, q: ArrayLike, points_o: ArrayLike, ystar: ArrayLike, d: float,
                     variant: Variant = "paper") -> Array:
    """``d/dq`` of (9) or (10) at ``q``: ``(dy/dq)^T dpot/dy`` with ``dy/dq = -L J`` (AMB-000-7)."""
    H = chart_h(q, d, variant)
    y, _ = project(H, points_o)
    ys = np.asarray(ystar, dtype=float).reshape(-1, 2)
    gy = image_potential_grad_y(y, ys) if kind == "image" else barrier_potential_grad_y(y, ys)
    return image_jacobian_q(H, points_o, chart_jacobian(q, d, variant)).T @ gy.reshape(-1)


# ====================================================================== sampling V' and the free-camera plant
def sample_v_prime(
    rng: np.random.Generator,
    n: int,
    alpha: float,
    beta: float,
    d: float,
    q1_range: tuple[float, float],
    shrink: float = 0.9,
    variant: Variant = "paper",
) -> list[Array]:
    """``n`` random poses ``cTo`` in ``V'`` that also lie in the chart box (the NF's domain, SPEC FIX-000-2).

    ``q1`` is log-uniform in ``q1_range``; ``q2..q5`` uniform in ``shrink`` times the box; ``q6`` uniform on the circle.
    Candidates are rejected unless ``in_v_prime`` holds (the paper chart's box is not always facing, FIX-000-2).
    """
    if not (0.0 < shrink <= 1.0):
        raise ValueError(f"shrink must be in (0, 1], got {shrink}")
    lo, hi = (float(v) for v in q1_range)
    if not (0.0 < lo <= hi):
        raise ValueError(f"q1_range must satisfy 0 < low <= high, got {q1_range}")
    out: list[Array] = []
    half = np.array([alpha, beta, HALF_PI, HALF_PI]) * shrink
    while len(out) < n:
        q = np.empty(6)
        q[0] = math.exp(rng.uniform(math.log(lo), math.log(hi)))
        q[1:5] = rng.uniform(-half, half)
        q[5] = rng.uniform(-math.pi, math.pi)
        H = chart_h(q, d, variant)
        if in_v_prime(H, alpha, beta, d):
            out.append(H)
    return out


def apply_camera_twist(cTo: ArrayLike, xi: ArrayLike, dt: float) -> Array:
    """Free-camera plant ``cTo <- exp(-xi^ dt) cTo`` (SPEC I.8 case 2; the update of ``vs_gym.plants.free``)."""
    return exp_se3(-np.asarray(xi, dtype=float) * dt) @ np.asarray(cTo, dtype=float)
