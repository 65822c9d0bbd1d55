"""Flexible-joint single-link manipulator in strict-feedback coordinates (paper 001, eqs. (11)-(16)).

Physical model (11): I q1'' + M g L sin q1 + K (q1 - q2) = 0,  J q2'' + K (q2 - q1) = u.
State x = (q1, q1', K q2 / I, K q2' / I)  [rad, rad/s, 1/s2, 1/s3]; input u [N m], input disturbance
v [N m] (a scenario signal, given from outside).

``model="printed"`` (the benchmark plant, (15) as printed; its row 4 is NOT the exact transform of (12)):

    x1' = x2
    x2' = x3 + d2,            d2 = -(1 - Delta) ((M g L / I) sin x1 + (K / I) x1)
    x3' = x4
    x4' = (1 + Delta) (a(x) + b u) + v / J,   a(x) = (K/J) x1 - (I/J) x3,  b = 1/J

``model="exact"`` (variant C4, the exact transform of (12), same parameter error on row 4):

    x4' = (1 + Delta) (a(x) + b u) + v / J,   a(x) = (K^2/(I J)) x1 - (K/J) x3,  b = K/(I J)

In both, d4 = x4' - a(x) - b u = Delta (a(x) + b u) + v / J  (16). Delta is a constant parameter error.
"""
from __future__ import annotations

import math

import numpy as np

from dobsim.plants.integrate import rk4

# Table I
TABLE_I = dict(I=1.0, J=2.0, M=1.0, g=10.0, L=2.0, K=100.0)
MODELS = ("printed", "exact")


class FlexibleJoint:
    """The single link (15) with a constant parameter error ``Delta`` and an input disturbance v.

    ``nominal()`` returns the linear coefficients (a1, a3, b) of the nominal a(x) = a1 x1 + a3 x3 and b,
    as a controller designer would read them off (14) (or off the exact transform).
    """

    def __init__(self, I=1.0, J=2.0, M=1.0, g=10.0, L=2.0, K=100.0, Delta=0.1,
                 x0=(0.5, 0.0, 0.0, 0.0), model="printed", substeps=1):
        for name, val in dict(I=I, J=J, K=K).items():
            if not val > 0:
                raise ValueError(f"{name} must be > 0, got {val}")
        if model not in MODELS:
            raise ValueError(f"model must be one of {MODELS}, got {model!r}")
        if not (isinstance(substeps, (int, np.integer)) and substeps >= 1):
            raise ValueError(f"substeps must be an integer >= 1, got {substeps}")
        x0 = np.asarray(x0, dtype=float)
        if x0.shape != (4,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"x0 must be 4 finite numbers, got {x0}")
        self.Delta, self.model, self.substeps = float(Delta), model, int(substeps)
        self.mgl_i = M * g * L / I
        self.k_i = K / I
        self.a1, self.a3, self.b = self.nominal_of(I, J, K, model)
        self.J = J
        self.x = x0.copy()

    @staticmethod
    def nominal_of(I, J, K, model="printed"):
        """(a1, a3, b) of a(x) = a1 x1 + a3 x3 and b for the printed (14) or the exact transform."""
        if model == "printed":
            return K / J, -I / J, 1.0 / J
        return K * K / (I * J), -K / J, K / (I * J)

    def nominal(self):
        return self.a1, self.a3, self.b

    # --- the disturbances (16); functions of (x, u, v), usable on arrays for post-processing ---
    def d2(self, x):
        x1 = np.asarray(x)[..., 0]
        return -(1.0 - self.Delta) * (self.mgl_i * np.sin(x1) + self.k_i * x1)

    def d4(self, x, u, v):
        x = np.asarray(x)
        return self.Delta * (self.a1 * x[..., 0] + self.a3 * x[..., 2] + self.b * np.asarray(u)) \
            + np.asarray(v) / self.J

    def derivative(self, x, u, v):
        """x' of (15) for one state x (4,), control u and input disturbance v (scalars)."""
        x1, x2, x3, x4 = x
        d2 = -(1.0 - self.Delta) * (self.mgl_i * math.sin(x1) + self.k_i * x1)
        x4dot = (1.0 + self.Delta) * (self.a1 * x1 + self.a3 * x3 + self.b * u) + v / self.J
        return np.array([x2, x3 + d2, x4, x4dot])

    def step(self, u, v, h):
        """Advance the state by h [s] with u and v held (``substeps`` classical RK4 steps)."""
        x = rk4(lambda x: self.derivative(x, u, v), self.x, h, self.substeps)
        if not np.all(np.isfinite(x)):
            raise ArithmeticError(f"flexible joint state not finite after step h={h}: {x}")
        self.x = x
        return x
