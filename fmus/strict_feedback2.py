"""FMU wrapper of plants.strict_feedback2 (paper 001, case 2)."""
from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.plants.strict_feedback2 import StrictFeedback2 as Model


class StrictFeedback2(Component):
    output_reads_inputs = False  # outputs are the state
    description = ("Paper 001 case 2: x1' = x2 + x2 w + x1^2, x2' = theta . x + u + cos x2 (w = sin t from "
                   "a source); RK4 substeps with u, w held")
    parameters = (
        Parameter("theta", [2.0, 1.0], "", "unknown parameters theta (spec's choice (2, 1))"),
        Parameter("x0", [0.1, 0.0], "", "initial state x(0)"),
        Parameter("substeps", 1, "", "RK4 substeps per communication step", integer=True),
    )
    inputs = (
        Input("u", description="control u"),
        Input("w", description="time-varying factor w(t) of d1 = x2 w + x1^2 (paper: sin t)"),
    )
    outputs = (Output("x", shape=(2,), description="state x"),)

    def setup(self):
        p = self.p
        if int(p["substeps"]) < 1:
            raise ValueError(f"substeps must be >= 1, got {int(p['substeps'])}")
        self.model = Model(p["theta"], p["x0"], int(p["substeps"]))

    def output(self):
        self.y["x"][...] = self.model.x

    def step(self, t, h):
        self.model.step(float(self.u["u"]), float(self.u["w"]), h)
