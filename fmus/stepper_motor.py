"""FMU wrapper of plants.stepper_motor (Liu et al. 2024 section 5.2, spec section 8)."""
import math

from dobsim.fmus._component import Component, Input, Output, Parameter, StepFailed
from dobsim.plants.stepper_motor import AM, BM, THETA_REF, X0, StepperMotor as Model


class StepperMotor(Component):
    output_reads_inputs = False  # outputs are the state
    description = ("Stepper-motor drive unit of Liu et al. 2024 section 5.2: x' = Am x + Bm (u + f), "
                   "x = [theta - theta_ref, omega, Eq]; y = x + [theta_ref, 0, 0]; RK4 substeps, inputs held")
    parameters = (
        Parameter("Am", AM.tolist(), "", "state matrix Am (deviation coordinates)"),
        Parameter("Bm", BM[:, 0].tolist(), "", "input vector Bm (also the disturbance input, D = B)"),
        Parameter("theta_ref", THETA_REF, "rad", "target angle theta* (x1 = theta - theta*)"),
        Parameter("x0", X0.tolist(), "", "initial deviation state x(0) = [theta-theta*, omega, Eq]"),
        Parameter("max_substep", 1e-3, "s", "largest RK4 substep inside doStep"),
    )
    inputs = (
        Input("u", unit="", description="control input u"),
        Input("f", unit="", description="lumped disturbance f(t) (load, clamp fault)"),
    )
    outputs = (
        Output("y", shape=(3,), unit="", description="[theta rad, omega rad/s, Eq] (not measured; z = y + xi)"),
        Output("e", unit="rad", description="tracking error theta - theta_ref (for scoring)"),
    )

    def setup(self):
        p = self.p
        self.model = Model(p["Am"], p["Bm"], float(p["theta_ref"]), p["x0"], float(p["max_substep"]))

    def output(self):
        self.y["y"][...] = self.model.y_abs
        self.y["e"][...] = self.model.x[0]

    def step(self, t, h):
        x = self.model.step(float(self.u["u"]), float(self.u["f"]), h)
        if not all(map(math.isfinite, x.tolist())):  # np.all(np.isfinite(x)) costs 10x on 3 values
            raise StepFailed(f"state x is not finite at t={t + h:g} s (diverged): x = {x}")
