"""Source FMU: probing (persistent-excitation) signal of the OADP study, plants.oadp_signals.probing_signal."""
from dobsim.fmus._component import Component, Output, Parameter
from dobsim.plants.oadp_signals import probing_signal


class OadpProbing(Component):
    output_before_step = False  # step() does nothing
    description = "Probing signal n(t) = A (beta(t), beta(1.3 t + 2)), beta a sum of trigonometric terms (spec section 5)"
    parameters = (Parameter("A", 10.0, "N.m", "amplitude", tunable=True),)
    outputs = (Output("n", shape=(2,), unit="N.m", description="probing torque"),)

    def output(self):
        self.y["n"][...] = probing_signal(self.time, float(self.p["A"]))

    def step(self, t, h):
        pass
