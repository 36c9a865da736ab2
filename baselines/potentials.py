"""The two image potentials seed paper 000 compares its NF with (eqs. (9), (10); SPEC I.9).

Both are driven exactly like the NF (AMB-000-7): the gradient flow ``qdot = -K_p dU/dq`` in the same chart
coordinates ``q`` (SPEC I.5) and the same eye-in-hand twist ``xi_c = -J(q) qdot`` (SPEC I.8), with
``dU/dq = (dy/dq)^T dU/dy`` and ``dy/dq = -L(y, Z) J(q)`` (depths from the estimated pose). The image ``y`` is the
observed one. ``K_p = gain * Hess U(q*)^{-1}`` [MINE] (for (9): ``(2 (dy/dq)*^T (dy/dq)*)^{-1}``, for (10) the same
divided by its denominator at the goal), so that, like the NF, each controller converges at the rate ``gain`` near the
goal; the twist is scaled uniformly into the speed limits. Unlike the NF they are defined off the chart box too.

* ``image-potential``, eq. (9): ``sum |y_i - y_i*|^2`` (IBVS-like).
* ``barrier-potential``, eq. (10): the same divided by ``prod |det[y_i y_j y_k; 1 1 1]|^{1/2}`` over the four
  triangles (a barrier against collinear images, i.e. edge-on views); it scales like ``1/s^2`` under image
  magnification, so it is lowered by pulling the target towards the camera (SPEC I.9).
"""

from __future__ import annotations

import numpy as np

from baselines import nf_math as nm
from baselines.base import Array
from baselines.nf import ChartGradientPolicy


class _ImageGradientPolicy(ChartGradientPolicy):
    """Gradient flow of an image potential ``U(y)`` in the chart coordinates."""

    box_domain = False

    def _setup_potential(self) -> None:
        J = nm.chart_jacobian(self.qstar, self.d, self.chart)
        Jy = nm.image_jacobian_q(self.goal_pose, self.points, J)
        H = self._hess_yy_at_goal() * (Jy.T @ Jy)
        self._Kp = np.linalg.inv(0.5 * (H + H.T))

    def _hess_yy_at_goal(self) -> float:
        raise NotImplementedError

    def _grad_y(self, y: Array) -> Array:
        raise NotImplementedError

    def _grad(self, q: Array, H: Array, y: Array) -> Array:
        J = nm.chart_jacobian(q, self.d, self.chart)
        return nm.image_jacobian_q(H, self.points, J).T @ self._grad_y(y).reshape(-1)


class ImagePotentialPolicy(_ImageGradientPolicy):
    """Gradient flow of eq. (9), ``hat varphi(y) = sum_i |y_i - y_i*|^2`` (SPEC I.9)."""

    name = "image-potential"

    def _hess_yy_at_goal(self) -> float:
        return 2.0

    def _grad_y(self, y: Array) -> Array:
        return nm.image_potential_grad_y(y, self.ystar)

    def value(self, cTo: Array) -> float:
        y, Z = nm.project(cTo, self.points)
        return nm.image_potential(y, self.ystar) if np.all(Z > 0) else np.inf


class BarrierPotentialPolicy(_ImageGradientPolicy):
    """Gradient flow of eq. (10), the image error over the product of the triangle-area square roots (SPEC I.9)."""

    name = "barrier-potential"

    def _hess_yy_at_goal(self) -> float:
        dets, _ = nm.triangle_dets(self.ystar)
        return 2.0 / float(np.prod(np.sqrt(np.abs(dets))))

    def _grad_y(self, y: Array) -> Array:
        return nm.barrier_potential_grad_y(y, self.ystar)

    def value(self, cTo: Array) -> float:
        y, Z = nm.project(cTo, self.points)
        return nm.barrier_potential(y, self.ystar) if np.all(Z > 0) else np.inf
