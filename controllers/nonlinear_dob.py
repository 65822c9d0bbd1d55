"""Nonlinear disturbance observer for the 2-DOF arm, Trinh, Vu & Nguyen (2021), eqs. (20)-(24);
spec oadp-dob-2dof-arm.md section 4, steps 3 and 5.

In the error coordinates x = (e1, s), M s' = -V_m s - u + d, the observer

    d_hat = eta + rho(x),          rho = k_d M_hat(q) s                          (eq. 20, 23)
    eta'  = -h(x) {g_d (eta + rho) + f + g_u u},  h = k_d (0  M_hat)             (eq. 21-22)
          = k_d (u + V_m_hat s - d_hat)                                          (simplified)

gives d_hat' = k_d (d - d_hat) (first order, G = h g_d = k_d I) when the dM/de1 term of
drho/dx is dropped (spec B5). u is the applied torque (probing included). eta(0) = -rho(x(0)),
so d_hat(0) = 0. Discrete: forward Euler of eta at the sample time h.

Shapes: q, q', q_d, q_d', u, d_hat (2,) [rad, rad/s, N m]; k_d [1/s].
"""
from __future__ import annotations

import numpy as np

from controllers.oadp import LAMBDA1, error_state
from plants.planar_arm2 import A_NOMINAL, check_parameters, coriolis, inertia


class NonlinearDOB:
    """Protocol per sample: ``d_hat = estimate(q, q', q_d, q_d')``, then ``advance(u, h)``."""

    def __init__(self, kd=150.0, lam1=LAMBDA1, a_hat=A_NOMINAL):
        if not np.isfinite(kd) or kd <= 0:
            raise ValueError(f"observer gain kd must be > 0 [1/s], got {kd}")
        self.kd = float(kd)
        self.lam1 = np.array(lam1, dtype=float)
        if self.lam1.shape != (2, 2):
            raise ValueError(f"lam1 must be 2x2, got shape {self.lam1.shape}")
        self.a_hat = tuple(check_parameters(a_hat))
        self.eta = None  # set from the first sample so that d_hat(0) = 0
        self._last = None

    def rho(self, q, s):
        """rho(x) = k_d M_hat(q) s (eq. 23) [N m]."""
        return self.kd * inertia(q, self.a_hat) @ s

    def estimate(self, q, qdot, qd, qd_dot):
        """d_hat = eta + rho(x) (eq. 20) [N m]; 0 before the first ``advance``."""
        q, qdot = np.asarray(q, dtype=float), np.asarray(qdot, dtype=float)
        _, s = error_state(q, qdot, qd, qd_dot, self.lam1)
        rho = self.rho(q, s)
        eta = -rho if self.eta is None else self.eta
        d_hat = eta + rho
        self._last = dict(q=q, qdot=qdot, s=s, eta=eta, d_hat=d_hat)
        return d_hat

    def advance(self, u, h):
        """eta_{k+1} = eta_k + h k_d (u + V_m_hat s - d_hat) with the applied u of this sample."""
        if self._last is None:
            raise RuntimeError("NonlinearDOB.advance called before estimate")
        ev = self._last
        Vs = coriolis(ev["q"], ev["qdot"], self.a_hat) @ ev["s"]
        self.eta = ev["eta"] + h * self.kd * (np.asarray(u, dtype=float) + Vs - ev["d_hat"])
        if not np.all(np.isfinite(self.eta)):
            raise ArithmeticError(f"observer state eta became non-finite: {self.eta}")
