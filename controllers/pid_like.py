"""PID-like baseline (Müller et al., SII 2020), our reconstruction; spec section 5 (ambiguity A6).

Same PD gains and nominal feed-forward as the DOB law, on the raw measurement y:

    v_k = alpha v_{k-1} + (1 - alpha) (y_k - y_{k-1}) / dt,   alpha = exp(-dt / T_f)
    tau_I,k = clip(tau_I,k-1 + dt beta_k K_I M^(y_k) e_k, +-c_max)
    tau = M^(y) (K_P e + K_D e') + tau_I + M^(y) q''_des + N^(y) + tau_FF

with e = q_des - y, e' = q'_des - v, and gain scheduling beta_k,i = 0.25 while |q'_des,i| exceeds
the joint's threshold (0.5 1/m/s continuum, 0.05 rad/s swivel), else 1. Shapes (n,).
"""
from __future__ import annotations

import numpy as np

from dobsim.controllers.qcm_control import _gain


class PidLike:
    def __init__(self, model, KP=400.0, KD=40.0, KI=400.0, c_max=0.2, Tf=0.010, dt=1e-3,
                 v_threshold=0.5, beta_motion=0.25):
        """model: NOMINAL plants.qcm.QcmModel; KI [1/s^3]; c_max, v_threshold per joint or scalar."""
        n = model.n
        self.model, self.n, self.dt = model, n, float(dt)
        self.KP, self.KD, self.KI = _gain(KP, n, "KP"), _gain(KD, n, "KD"), _gain(KI, n, "KI")
        self.c_max = _gain(c_max, n, "c_max")
        self.v_threshold = _gain(v_threshold, n, "v_threshold")
        if Tf <= 0 or self.dt <= 0:
            raise ValueError(f"Tf and dt must be > 0, got Tf={Tf}, dt={dt}")
        self.alpha = float(np.exp(-self.dt / Tf))
        self.beta_motion = float(beta_motion)
        self.y_prev = None
        self.v = np.zeros(n)
        self.tau_I = np.zeros(n)

    def evaluate(self, y, q_des, qd_des, qdd_des, tau_ff=0.0):
        """(tau, tau_ctrl, state) for sample y_k without storing the state (FMU output)."""
        y = np.array(y, dtype=float)   # a copy: y is kept as y_{k-1}
        y_prev = y if self.y_prev is None else self.y_prev
        v = self.alpha * self.v + (1 - self.alpha) * (y - y_prev) / self.dt
        M, N = self.model.terms(y, derivatives=False)
        e = q_des - y
        beta = np.where(np.abs(qd_des) > self.v_threshold, self.beta_motion, 1.0)
        tau_I = np.clip(self.tau_I + self.dt * beta * self.KI * (M @ e), -self.c_max, self.c_max)
        tau_ctrl = M @ (self.KP * e + self.KD * (qd_des - v))
        tau = tau_ctrl + tau_I + M @ qdd_des + N + tau_ff
        return tau, tau_ctrl, (y, v, tau_I)

    def step(self, y, q_des, qd_des, qdd_des, tau_ff=0.0):
        """Sample k: returns (tau, tau_ctrl) and stores the filter/integrator state."""
        tau, tau_ctrl, state = self.evaluate(y, q_des, qd_des, qdd_des, tau_ff)
        self.y_prev, self.v, self.tau_I = state
        return tau, tau_ctrl
