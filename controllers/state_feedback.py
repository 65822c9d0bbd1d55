"""Static state feedback of the measured state, the comparison law of Liu et al. 2024 section 5.2
(their reference [22]):

    u = -K (z - x*)          z (m,) measured state, x* (m,) set point, K (l, m), u (l,)

It feeds the noisy measurement straight back and has no disturbance compensation.
"""
import numpy as np

K_REF22 = np.array([[1.0, 1.5, 2.1]])


class StateFeedback:
    def __init__(self, K, x_ref=None):
        K = np.asarray(K, dtype=float)
        if K.ndim == 1:
            K = K.reshape(1, -1)
        if K.ndim != 2 or not np.all(np.isfinite(K)):
            raise ValueError(f"gain K must be a finite (l, m) matrix, got {K!r}")
        self.K = K
        self.x_ref = np.zeros(K.shape[1]) if x_ref is None else np.asarray(x_ref, dtype=float).reshape(K.shape[1])

    def output(self, z):
        return -self.K @ (np.asarray(z, dtype=float) - self.x_ref)
