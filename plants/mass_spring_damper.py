"""Mass-spring-damper, the bundled example plant.

    m x'' + c x' + k x = F                                   [m, kg, N/m, N s/m, N]

State s = [x, v]. Stepped exactly under a zero-order-held force (matrix exponential),
so a co-simulation of it carries only the coupling error of the master. numpy only, so that
its FMU runs wherever numpy does.
"""
import numpy as np

from dobsim.plants.integrate import hold_discretisation


def expm(a):
    """Matrix exponential of a small square matrix by scaling and squaring a Taylor series.

    exp(a) = (sum_k (a/2^s)^k / k!)^(2^s), with 2^s >= 2 ||a||_1 so that the series, summed
    until its terms stop changing the sum, converges to machine precision.
    """
    norm = np.abs(a).sum(axis=0).max()
    s = max(0, int(np.ceil(np.log2(norm))) + 1) if norm > 0 else 0
    x = a / 2.0 ** s
    result, term = np.eye(len(a)), np.eye(len(a))
    for k in range(1, 40):
        term = term @ x / k
        if not np.any(result + term != result):
            break
        result = result + term
    for _ in range(s):
        result = result @ result
    return result


class MassSpringDamper:
    def __init__(self, m=1.0, c=0.4, k=4.0, x0=0.0, v0=0.0):
        if m <= 0:
            raise ValueError(f"mass m must be > 0, got {m}")
        self.A = np.array([[0.0, 1.0], [-k / m, -c / m]])
        self.B = np.array([0.0, 1.0 / m])
        self.s = np.array([x0, v0], dtype=float)
        self._h = None

    def step(self, force, h):
        """Advance the state by h [s] with the force held constant (exact ZOH)."""
        if h != self._h:
            self._Ad, self._Bd = hold_discretisation(self.A, self.B, h, expm)
            self._h = h
        self.s = self._Ad @ self.s + self._Bd * force
        return self.s
