"""DOB-based control law of Müller, Veil, Sawodny (IFAC 2020), eqs. (16)-(18); spec section 4.

With e = q_des - q^ and e' = q'_des - q^' (EKF estimates):

    tau_ctrl = M^(q^) (K_P e + K_D e')                          (16)
    tau_NFF  = M^(q^) q''_des + N^(q^)                          (17)
    tau^DOB  = tau_ctrl + tau_NFF - xi^,   tau = tau^DOB + tau_FF   (18)

tau^DOB (without the friction feed-forward tau_FF) is what the EKF receives at the next sample
(ambiguity A2). Static law: no state. Shapes (n,); units of the nominal model.
"""
from __future__ import annotations

import numpy as np


class QcmDobControl:
    def __init__(self, model, KP=400.0, KD=40.0):
        """model: the NOMINAL plants.qcm.QcmModel; KP [1/s^2], KD [1/s] scalars or (n,)."""
        self.model = model
        self.KP = _gain(KP, model.n, "KP")
        self.KD = _gain(KD, model.n, "KD")

    def law(self, q_hat, qd_hat, xi_hat, q_des, qd_des, qdd_des, tau_ff=0.0):
        """Returns (tau, tau_dob, tau_ctrl), each (n,)."""
        M, N = self.model.terms(q_hat, derivatives=False)
        tau_ctrl = M @ (self.KP * (q_des - q_hat) + self.KD * (qd_des - qd_hat))
        tau_dob = tau_ctrl + M @ qdd_des + N - xi_hat
        return tau_dob + tau_ff, tau_dob, tau_ctrl


def _gain(v, n, name):
    v = np.asarray(v, dtype=float)
    v = np.full(n, float(v)) if v.ndim == 0 else v.ravel()
    if v.shape != (n,) or np.any(v < 0) or not np.all(np.isfinite(v)):
        raise ValueError(f"{name} must be finite, >= 0 with {n} entries, got {v}")
    return v
