"""Partly unknown two-state strict-feedback system, paper 001 case 2 (the form (6)).

    x1' = x2 + d1,          d1 = x2 w(t) + x1^2      (paper: w(t) = sin t, a scenario signal here)
    x2' = theta1 x1 + theta2 x2 + u + cos x2,        y = x1

State x (2,) [-], control u [-], w [-]. theta is the unknown parameter vector (the controller does not
see it); the paper gives no value, the spec's choice is theta = (2, 1) (open loop unstable).
"""
from __future__ import annotations

import math

import numpy as np

from dobsim.plants.integrate import rk4


class StrictFeedback2:
    def __init__(self, theta=(2.0, 1.0), x0=(0.1, 0.0), substeps=1):
        theta, x0 = np.asarray(theta, dtype=float), np.asarray(x0, dtype=float)
        if theta.shape != (2,) or not np.all(np.isfinite(theta)):
            raise ValueError(f"theta must be 2 finite numbers, got {theta}")
        if x0.shape != (2,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be 2 finite numbers, got {x0}")
        if not (isinstance(substeps, (int, np.integer)) and substeps >= 1):
            raise ValueError(f"substeps must be an integer >= 1, got {substeps}")
        self.theta, self.x, self.substeps = theta, x0.copy(), int(substeps)

    @staticmethod
    def d1(x, w):
        """The mismatched disturbance d1 = x2 w + x1^2 (arrays allowed: x (..., 2))."""
        x = np.asarray(x)
        return x[..., 1] * np.asarray(w) + x[..., 0] ** 2

    def derivative(self, x, u, w):
        x1, x2 = x
        return np.array([x2 + x2 * w + x1 * x1,
                         self.theta[0] * x1 + self.theta[1] * x2 + u + math.cos(x2)])

    def step(self, u, w, h):
        """Advance by h [s] with u and w held (``substeps`` RK4 steps)."""
        x = rk4(lambda x: self.derivative(x, u, w), self.x, h, self.substeps)
        if not np.all(np.isfinite(x)):
            raise ArithmeticError(f"case-2 state not finite after step h={h}: {x}")
        self.x = x
        return x
