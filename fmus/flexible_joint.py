"""FMU wrapper of plants.flexible_joint (paper 001, single link (15), Table I)."""
from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.plants.flexible_joint import TABLE_I, FlexibleJoint as Model


class FlexibleJoint(Component):
    output_reads_inputs = False  # outputs are the state
    description = ("Flexible-joint single link (paper 001, (15) as printed; exact=1: the exact transform "
                   "of (12)), x = (q1, q1', K q2/I, K q2'/I), parameter error Delta, input disturbance v; "
                   "RK4 substeps with u, v held")
    parameters = (
        Parameter("I", TABLE_I["I"], "kg.m2", "link inertia (Table I)"),
        Parameter("J", TABLE_I["J"], "kg.m2", "motor inertia (Table I)"),
        Parameter("M", TABLE_I["M"], "kg", "link mass (Table I)"),
        Parameter("g", TABLE_I["g"], "m/s2", "gravity (Table I)"),
        Parameter("L", TABLE_I["L"], "m", "link length (Table I)"),
        Parameter("K", TABLE_I["K"], "N.m/rad", "joint stiffness (Table I)"),
        Parameter("Delta", 0.1, "", "constant parameter error Delta in [-0.1, 0.1] (15)"),
        Parameter("x0", [0.5, 0.0, 0.0, 0.0], "", "initial state x(0)"),
        Parameter("exact", 0, "", "0: row 4 as printed in (15); 1: exact transform of (12)", integer=True),
        Parameter("substeps", 1, "", "RK4 substeps per communication step", integer=True),
    )
    inputs = (
        Input("u", unit="N.m", description="motor torque u"),
        Input("v", unit="N.m", description="input disturbance v(t) (a scenario signal)"),
    )
    outputs = (
        Output("x", shape=(4,), description="state (q1 [rad], q1' [rad/s], K q2/I [1/s2], K q2'/I [1/s3])"),
        Output("d2", unit="rad/s2", description="true mismatched disturbance d2(x) of (16), for inspection"),
    )

    def setup(self):
        p = self.p
        exact, substeps = int(p["exact"]), int(p["substeps"])
        if exact not in (0, 1):
            raise ValueError(f"exact must be 0 (printed (15)) or 1 (exact transform), got {exact}")
        if substeps < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps}")
        self.model = Model(float(p["I"]), float(p["J"]), float(p["M"]), float(p["g"]), float(p["L"]),
                           float(p["K"]), float(p["Delta"]), p["x0"], ("printed", "exact")[exact], substeps)

    def output(self):
        self.y["x"][...] = self.model.x
        self.y["d2"][...] = self.model.d2(self.model.x)

    def step(self, t, h):
        self.model.step(float(self.u["u"]), float(self.u["v"]), h)
