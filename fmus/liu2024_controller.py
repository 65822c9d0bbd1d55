"""FMU wrapper of controllers.liu2024 (noise estimator (13) + control law (22), Liu et al. 2024)."""
import numpy as np

from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.controllers.liu2024 import AntiInterferenceController
from dobsim.plants.continuum_arm import A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE
from dobsim.plants.stepper_motor import AM, BM


def ports(m):
    """Class attributes of the variant with m measured outputs (n = 3 states, l = 1 input)."""
    if m == 2:   # section 5.1 continuum-arm example
        A, B, D, L, i = A_EXAMPLE, B_EXAMPLE[:, 0], D_EXAMPLE[:, 0], L_EXAMPLE, 2
    else:        # section 5.2 motor: L = I, D = B
        A, B, D, L, i = AM, BM[:, 0], BM[:, 0], np.eye(3), 3
    return dict(
        m=m,
        description=(f"Anti-interference controller of Liu et al. 2024, m = {m}: noise estimator (13), "
                     "y_hat (16), control law (22); u = -(1/mu)[(LD)^+ (y_hat - theta) - s]; "
                     "states w, s advanced exactly (ZOH) with z held"),
        parameters=(
            Parameter("A", A.tolist(), "", "model state matrix A"),
            Parameter("B", B.tolist(), "", "model input vector B"),
            Parameter("D", D.tolist(), "", "model disturbance vector D"),
            Parameter("L", L.tolist(), "", "model output matrix L"),
            Parameter("i", i, "", "index (1-based) of the small noise component xi_i", integer=True),
            Parameter("mu", 0.005 if m == 2 else 0.01, "s", "auxiliary-loop time constant mu > 0 (22)"),
            Parameter("gamma", [0.0] * (m - 1), "", "estimator offset gamma (13)"),
            Parameter("theta", [0.0] * m, "", "control-law offset theta (22)"),
            Parameter("x_ref", [0.0] * m, "", "set point: the law acts on z - x_ref"),
        ),
        inputs=(Input("z", shape=(m,), unit="", description="measured output z = y + xi"),),
        outputs=(Output("u", unit="", description="control u of law (22)", depends=("z",)),),
    )


class Liu2024Controller(Component):
    output_before_step = False  # step() advances w, s from z alone
    locals().update(ports(2))

    def setup(self):
        p = self.p
        self.law = AntiInterferenceController(p["A"], p["B"], p["D"], p["L"], int(p["i"]), float(p["mu"]),
                                              p["gamma"], p["theta"])

    def output(self):
        self.y["u"][...] = self.law.output(self.u["z"] - self.p["x_ref"])[0]

    def step(self, t, h):
        self.law.step(self.u["z"] - self.p["x_ref"], h)


VARIANTS = {"Liu2024Controller3": 3}
