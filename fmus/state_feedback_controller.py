"""FMU wrapper of controllers.state_feedback (reference [22] law of Liu et al. 2024 section 5.2)."""
from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.controllers.state_feedback import K_REF22, StateFeedback
from dobsim.plants.stepper_motor import THETA_REF


class StateFeedbackController(Component):
    output_before_step = False  # step() does nothing
    description = "Static feedback of the measured state u = -K (z - x_ref) (Liu et al. 2024 ref. [22])"
    parameters = (
        Parameter("K", K_REF22[0].tolist(), "", "feedback gain K (1 x 3)", tunable=True),
        Parameter("x_ref", [THETA_REF, 0.0, 0.0], "", "set point x*", tunable=True),
    )
    inputs = (Input("z", shape=(3,), unit="", description="measured state z = x + xi"),)
    outputs = (Output("u", unit="", description="control u = -K (z - x_ref)", depends=("z",)),)

    def setup(self):
        self.law = StateFeedback(self.p["K"], self.p["x_ref"])

    def output(self):
        self.law.K[0, :], self.law.x_ref[:] = self.p["K"], self.p["x_ref"]  # tunable
        self.y["u"][...] = self.law.output(self.u["z"])[0]

    def step(self, t, h):
        pass  # static law
