"""Source FMU: two-channel harmonic signal with derivatives, plants.oadp_signals.harmonic_reference."""
from dobsim.fmus._component import Component, Output, Parameter
from dobsim.plants.oadp_signals import harmonic_reference


class HarmonicSource2(Component):
    output_before_step = False  # step() does nothing
    description = ("y_i = offset_i + A_i sin(w_i t + phi_i), i = 1, 2, with y' and y'' "
                   "(reference q_d and its derivatives, or a disturbance d0)")
    parameters = (
        Parameter("offset", [0.0, 0.0], "", "offsets", tunable=True),
        Parameter("amplitude", [0.0, 0.0], "", "amplitudes A_i", tunable=True),
        Parameter("omega", [0.0, 0.0], "rad/s", "angular frequencies w_i", tunable=True),
        Parameter("phase", [0.0, 0.0], "rad", "phases phi_i", tunable=True),
    )
    outputs = (
        Output("y", shape=(2,), description="signal"),
        Output("dy", shape=(2,), description="first time derivative [unit/s]"),
        Output("ddy", shape=(2,), description="second time derivative [unit/s2]"),
    )

    def output(self):
        p = self.p
        y, dy, ddy = harmonic_reference(self.time, p["offset"], p["amplitude"], p["omega"], p["phase"])
        self.y["y"][...], self.y["dy"][...], self.y["ddy"][...] = y, dy, ddy

    def step(self, t, h):
        pass  # a function of time only
