"""FMU wrapper of plants.mass_spring_damper."""
from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.plants.mass_spring_damper import MassSpringDamper as Model


class MassSpringDamper(Component):
    output_reads_inputs = False  # outputs are the state
    description = "Mass-spring-damper m x'' + c x' + k x = F, exact ZOH stepping"
    parameters = (
        Parameter("m", 1.0, "kg", "mass"),
        Parameter("c", 0.4, "N.s/m", "viscous damping"),
        Parameter("k", 4.0, "N/m", "spring stiffness"),
        Parameter("x0", 0.0, "m", "initial position"),
        Parameter("v0", 0.0, "m/s", "initial velocity"),
    )
    inputs = (Input("F", start=0.0, unit="N", description="applied force"),)
    outputs = (
        Output("x", unit="m", description="position"),
        Output("v", unit="m/s", description="velocity"),
    )

    def setup(self):
        p = self.p
        self.model = Model(p["m"], p["c"], p["k"], p["x0"], p["v0"])

    def output(self):
        self.y["x"][...], self.y["v"][...] = self.model.s

    def step(self, t, h):
        self.model.step(float(self.u["F"]), h)
