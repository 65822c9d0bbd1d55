"""FMU wrapper of plants.continuum_arm (Liu et al. 2024, eq. (1)-(2), section 5.1 example)."""
import math

from dobsim.fmus._component import Component, Input, Output, Parameter, StepFailed
from dobsim.plants.continuum_arm import (A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE, X0_EXAMPLE,
                                  UncertainLinearPlant)


class ContinuumArm(Component):
    output_reads_inputs = False  # outputs are the state
    description = ("Continuum-arm model of Liu et al. 2024 eq. (1)-(2): x' = A x + B u + D (psi(x) + c0 u + phi), "
                   "y = L x, psi = psi_gain*sum(x_i + sin x_i); RK4 substeps <= max_substep, inputs held")
    parameters = (
        Parameter("A", A_EXAMPLE.tolist(), "", "state matrix A (Hurwitz)"),
        Parameter("B", B_EXAMPLE[:, 0].tolist(), "", "input vector B"),
        Parameter("D", D_EXAMPLE[:, 0].tolist(), "", "disturbance input vector D"),
        Parameter("L", L_EXAMPLE.tolist(), "", "output matrix L (y = L x)"),
        Parameter("c0", 0.0, "", "unknown input gain c0 inside f = psi + c0 u + phi"),
        Parameter("psi_gain", 1.0, "", "scale of psi(x) = sum(x_i + sin x_i) (1 = paper)"),
        Parameter("x0", X0_EXAMPLE.tolist(), "", "initial state x(0)"),
        Parameter("max_substep", 1e-3, "s", "largest RK4 substep inside doStep"),
    )
    inputs = (
        Input("u", unit="", description="control input u"),
        Input("phi", unit="", description="external disturbance phi(t) (part of f)"),
    )
    outputs = (
        Output("y", shape=(2,), unit="", description="true output y = L x (not measured; z = y + xi)"),
        Output("x", shape=(3,), unit="", description="state x (for scoring only)"),
    )

    def setup(self):
        p = self.p
        self.model = UncertainLinearPlant(p["A"], p["B"], p["D"], p["L"], float(p["c0"]), p["x0"],
                                          float(p["psi_gain"]), float(p["max_substep"]))

    def output(self):
        self.y["y"][...] = self.model.y
        self.y["x"][...] = self.model.x

    def step(self, t, h):
        x = self.model.step(float(self.u["u"]), float(self.u["phi"]), h)
        if not all(map(math.isfinite, x.tolist())):  # np.all(np.isfinite(x)) costs 10x on 3 values
            raise StepFailed(f"state x is not finite at t={t + h:g} s (diverged): x = {x}")
