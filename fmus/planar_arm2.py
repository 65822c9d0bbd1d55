"""FMU wrapper of plants.planar_arm2 (2-DOF arm, Trinh, Vu & Nguyen 2021, eq. 1)."""
from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.plants.planar_arm2 import A_NOMINAL, FRICTION_FC, FRICTION_FV, FRICTION_K
from dobsim.plants.planar_arm2 import PlanarArm2 as Model


class PlanarArm2(Component):
    output_reads_inputs = False  # outputs are the state
    description = ("2-DOF planar arm M(q) q'' + V_m q' + G + F(q') + d0 = tau (Trinh et al. 2021, eq. 1); "
                   "RK4 with `substeps` sub-steps per doStep, tau and d0 held")
    parameters = (
        Parameter("a", list(A_NOMINAL), "", "inertia/gravity parameters a1..a5 [kg m2, kg m2, kg m2, N m, N m]"),
        Parameter("q0", [0.5, 2.5], "rad", "initial joint angles"),
        Parameter("qdot0", [0.0, 0.0], "rad/s", "initial joint velocities"),
        Parameter("friction", 0, "", "1: add F = diag(Fv) q' + diag(Fc) tanh(k_tanh q'), 0: F = 0"),
        Parameter("Fv", list(FRICTION_FV), "N.m.s/rad", "viscous friction coefficients"),
        Parameter("Fc", list(FRICTION_FC), "N.m", "Coulomb-like friction levels"),
        Parameter("k_tanh", FRICTION_K, "", "tanh slope of the Coulomb term [s/rad]"),
        Parameter("substeps", 2, "", "RK4 sub-steps per communication step", integer=True),
    )
    inputs = (
        Input("tau", shape=(2,), unit="N.m", description="joint torques"),
        Input("d0", shape=(2,), unit="N.m", description="external disturbance d0(t), enters opposing tau"),
    )
    outputs = (
        Output("q", shape=(2,), unit="rad", description="joint angles"),
        Output("qdot", shape=(2,), unit="rad/s", description="joint velocities"),
    )

    def setup(self):
        p = self.p
        if float(p["friction"]) not in (0.0, 1.0):
            raise ValueError(f"friction must be 0 or 1, got {p['friction']}")
        self.arm = Model(p["a"], p["q0"], p["qdot0"], bool(p["friction"]), p["Fv"], p["Fc"],
                         float(p["k_tanh"]), int(p["substeps"]))

    def output(self):
        x = self.arm.x
        self.y["q"][...] = x[:2]
        self.y["qdot"][...] = x[2:]

    def step(self, t, h):
        self.arm.step(self.u["tau"], self.u["d0"], h)
