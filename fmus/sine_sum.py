"""Source FMU: sum of sinusoids, plants.signals.sine_sum."""
from dobsim.fmus._component import Component, Output, Parameter
from dobsim.plants.signals import sine_sum

TERMS = 6


class SineSum(Component):
    output_before_step = False  # step() does nothing
    description = "y = offset + sum_k a_k sin(w_k t + phi_k), k = 1..6"
    parameters = (
        Parameter("offset", 0.0, "", "constant offset", tunable=True),
        Parameter("amplitude", [0.0] * TERMS, "", "amplitudes a_k", tunable=True),
        Parameter("omega", [0.0] * TERMS, "rad/s", "angular frequencies w_k", tunable=True),
        Parameter("phase", [0.0] * TERMS, "rad", "phases phi_k", tunable=True),
    )
    outputs = (Output("y", description="sum of sinusoids"),)

    def output(self):
        p = self.p
        self.y["y"][...] = sine_sum(self.time, p["offset"], p["amplitude"], p["omega"], p["phase"])

    def step(self, t, h):
        pass  # a function of time only; output() evaluates it at the new time
