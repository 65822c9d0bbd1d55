"""Two-network synchronous actor-critic baseline (AC2NN, Vamvoudakis & Lewis 2010) for the
2-DOF arm; spec oadp-dob-2dof-arm.md section 6. Same basis, cost, observer and probing as
controllers.oadp, with separate actor weights W_a (16 weights stored vs 8):

    u_a    = -1/2 R^-1 g_u^T Phi_x^T W_a,        tau = u_a + d_hat + n
    sigma  = Phi_x (f + g_u u_a) + dPhi/dt,      m = sigma / (sigma^T sigma + 1)^2
    W_c'   = -alpha_c m (sigma^T W_c + x^T Q x + u_a^T R u_a)          (no W_RB term)
    W_a'   = -alpha_a { F2 (W_a - W_c) - 1/4 D_bar W_a m^T W_c },  D_bar = Phi_x g_u R^-1 g_u^T Phi_x^T

F2 = I, alpha_a = 1 1/s, W_a(0) = W_c(0); forward Euler at the sample time.
"""
from __future__ import annotations

import math

import numpy as np

from dobsim.controllers.oadp import N_WEIGHTS, CriticModel


class AC2NN:
    """Protocol per sample k: ``smp = evaluate(q, q', q_d, q_d', d_hat, n)``, then ``advance(smp, h)``."""

    def __init__(self, W0, alpha_c=800.0, alpha_a=1.0, model=None):
        self.Wc = np.array(W0, dtype=float)
        if self.Wc.shape != (N_WEIGHTS,) or not np.all(np.isfinite(self.Wc)):
            raise ValueError(f"W0 must be {N_WEIGHTS} finite numbers, got {W0!r}")
        if not (alpha_c >= 0 and alpha_a >= 0):
            raise ValueError(f"learning rates alpha_c, alpha_a must be >= 0, got {alpha_c}, {alpha_a}")
        self.Wa = self.Wc.copy()
        self.alpha_c, self.alpha_a = float(alpha_c), float(alpha_a)
        self.model = model or CriticModel()

    def evaluate(self, q, qdot, qd, qd_dot, d_hat, n):
        """One sample: u_a, tau = u_a + d_hat + n [N m], sigma and the critic's e_H."""
        m = self.model
        ev = m.evaluate(q, qdot, qd, qd_dot)
        u_a = m.policy(ev, self.Wa)
        sigma, e_h = m.residual(ev, self.Wc, u_a)
        ev.update(u_a=u_a, sigma=sigma, e_h=e_h, tau=u_a + d_hat + n)
        return ev

    def advance(self, smp, h):
        """Forward-Euler update of W_c and W_a from sample k."""
        sigma = smp["sigma"]
        mvec = sigma / (sigma @ sigma + 1.0) ** 2
        wc_dot = -self.alpha_c * mvec * smp["e_h"]
        G = smp["Phi_x"] @ smp["g_u"]                     # (8, 2)
        D_bar = G @ self.model.Rinv @ G.T
        wa_dot = -self.alpha_a * ((self.Wa - self.Wc) - 0.25 * (D_bar @ self.Wa) * (mvec @ self.Wc))
        self.Wc = self.Wc + h * wc_dot
        self.Wa = self.Wa + h * wa_dot
        if not math.isfinite(self.Wc.sum() + self.Wa.sum()):  # NaN/inf propagate into the sum
            raise ArithmeticError(f"AC2NN weights became non-finite: Wc={self.Wc}, Wa={self.Wa}")

    @property
    def W(self):
        return self.Wc
