"""FMU wrapper of controllers.pd."""
from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.controllers.pd import PD


class PdController(Component):
    output_before_step = False  # step() does nothing
    description = "PD position controller F = kp (r - x) - kd v"
    parameters = (
        Parameter("kp", 16.0, "N/m", "proportional gain", tunable=True),
        Parameter("kd", 4.0, "N.s/m", "derivative gain", tunable=True),
    )
    inputs = (
        Input("r", unit="m", description="position reference"),
        Input("x", unit="m", description="measured position"),
        Input("v", unit="m/s", description="measured velocity"),
    )
    outputs = (Output("F", unit="N", description="force command", depends=("r", "x", "v")),)

    def setup(self):
        self.law = PD(self.p["kp"], self.p["kd"])

    def output(self):
        self.law.kp, self.law.kd = float(self.p["kp"]), float(self.p["kd"])  # tunable
        u = self.u
        self.y["F"][...] = self.law.force(float(u["r"]), float(u["x"]), float(u["v"]))

    def step(self, t, h):
        pass  # static law: nothing to advance
