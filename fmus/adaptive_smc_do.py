"""FMU wrapper of controllers.smc_do for paper 001 case 2: DO-based SMC with the adaptive law (7)-(8)."""

from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.controllers.smc_do import SampledSmcDo, case2_controller


class AdaptiveSmcDo(Component):
    output_before_step = False  # step() integrates from the held u and the new sample alone
    description = ("Paper 001 case 2: 2nd-order DO of d1, sigma = c1 x1 + x2 + d1h, control (7) "
                   "u = -[theta_hat.x + d2h + alpha sigma(0) e^{-alpha t} + c1 (x2 + d1h) + k1 sat + k2 sigma*], "
                   "adaptive law (8) theta_hat' = rho x sigma*")
    parameters = (
        Parameter("c1", 10.0, "", "surface coefficient c1 (c2 = 1)"),
        Parameter("alpha", 1.0, "1/s", "decay rate of sigma(0) e^{-alpha t}"),
        Parameter("k1", 10.0, "", "switching gain k1 (on sat(sigma*))"),
        Parameter("k2", 0.0, "", "linear gain k2 (on sigma*)"),
        Parameter("eps", 0.01, "", "boundary layer of sat(sigma*)"),
        Parameter("l1", [100.0, 20.0], "", "d1-observer gains (l11, l12)"),
        Parameter("rho", 10.0, "", "adaptation gain rho of (8)"),
        Parameter("adaptive", 1, "", "1: adaptive law (8); 0: theta_hat fixed at 0", integer=True),
        Parameter("cos_known", 0, "", "1: d2h = cos x2 (known); 0: d2h = 0", integer=True),
        Parameter("input_hold", 1, "", "1: first-order hold of x between samples (inputs at doStep are "
                  "the sample at its end: Gauss-Seidel, plant first); 0: zero-order hold", integer=True),
    )
    inputs = (Input("x", shape=(2,), description="measured state x1, x2"),)
    outputs = (
        Output("u", description="control u of (7)", depends=("x",)),
        Output("sigma", description="sliding variable sigma", depends=("x",)),
        Output("sigma_star", description="sigma* = sigma - sigma(0) e^{-alpha t}", depends=("x",)),
        Output("d1h", shape=(2,), description="estimates (d1h, d1h')", depends=("x",)),
        Output("theta_hat", shape=(2,), description="parameter estimate theta_hat of (8)"),
    )

    def setup(self):
        p = self.p
        flags = {k: int(p[k]) for k in ("adaptive", "cos_known", "input_hold")}
        for k, v in flags.items():
            if v not in (0, 1):
                raise ValueError(f"{k} must be 0 or 1, got {v}")
        law = case2_controller(float(p["c1"]), float(p["alpha"]), float(p["k1"]), float(p["k2"]),
                               float(p["eps"]), p["l1"], float(p["rho"]), bool(flags["adaptive"]),
                               bool(flags["cos_known"]))
        self.ctrl = SampledSmcDo(law, first_order_hold=flags["input_hold"] == 1)

    def output(self):
        x = self.u["x"]
        if not self._initialized:  # initialisation: p(0) and sigma(0) follow the latest x(0)
            self.ctrl.initialise(self.time, x)
        out = self.ctrl.output(self.time, x)
        y = self.y
        y["u"][...], y["sigma"][...], y["sigma_star"][...] = out["u"], out["sigma"], out["sigma_star"]
        y["d1h"][...] = out["est"][1]
        y["theta_hat"][...] = self.ctrl.law.theta_hat

    def step(self, t, h):
        self.ctrl.advance(t, h, self.u["x"])
