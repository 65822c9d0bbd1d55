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

import math

import numpy as np

from dobsim.controllers.oadp import LAMBDA1
from dobsim.plants.planar_arm2 import A_NOMINAL, check_parameters, inertia


class NonlinearDOB:
    """Protocol per sample k: ``smp = evaluate(q, q', q_d, q_d')`` (pure: d_hat = smp["d_hat"]),
    then ``advance(smp, u, h)`` with the torque u applied over the sample."""

    def __init__(self, kd=150.0, lam1=LAMBDA1, a_hat=A_NOMINAL):
        if not np.isfinite(kd) or kd <= 0:
            raise ValueError(f"observer gain kd must be > 0 [1/s], got {kd}")
        self.kd = float(kd)
        self.lam1 = np.array(lam1, dtype=float)
        if self.lam1.shape != (2, 2):
            raise ValueError(f"lam1 must be 2x2, got shape {self.lam1.shape}")
        self.a_hat = tuple(check_parameters(a_hat))
        self.lam1_t = tuple(tuple(float(v) for v in row) for row in self.lam1)
        self.eta = None  # set from the first sample so that d_hat(0) = 0

    def rho(self, q, s):
        """rho(x) = k_d M_hat(q) s (eq. 23) [N m]."""
        return self.kd * inertia(q, self.a_hat) @ s

    def evaluate(self, q, qdot, qd, qd_dot):
        """Sample k: d_hat = eta + rho(x) (eq. 20) [N m] (0 before the first ``advance``), with
        what the update needs (eta, V_m_hat s)."""
        (l11, l12), (l21, l22) = self.lam1_t
        a1, a2, a3 = self.a_hat[:3]
        q1, q2 = float(q[0]), float(q[1])
        w1, w2 = float(qdot[0]), float(qdot[1])
        e1, e2 = float(qd[0]) - q1, float(qd[1]) - q2
        s1 = float(qd_dot[0]) - w1 + l11 * e1 + l12 * e2
        s2 = float(qd_dot[1]) - w2 + l21 * e1 + l22 * e2
        c, as2 = math.cos(q2), a2 * math.sin(q2)
        m12 = a3 + a2 * c
        rho = self.kd * np.array([(a1 + 2 * a2 * c) * s1 + m12 * s2, m12 * s1 + a3 * s2])
        eta = -rho if self.eta is None else self.eta
        d_hat = eta + rho
        Vs = np.array([-as2 * w2 * s1 - as2 * (w1 + w2) * s2, as2 * w1 * s1])   # V_m_hat s
        return dict(eta=eta, d_hat=d_hat, Vs=Vs)

    def advance(self, smp, u, h):
        """eta_{k+1} = eta_k + h k_d (u + V_m_hat s - d_hat) with the applied u of sample k."""
        self.eta = smp["eta"] + h * self.kd * (np.asarray(u, dtype=float) + smp["Vs"] - smp["d_hat"])
        if not math.isfinite(self.eta.sum()):  # NaN/inf propagate into the sum
            raise ArithmeticError(f"observer state eta became non-finite: {self.eta}")
