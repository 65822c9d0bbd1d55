"""FMU wrapper of controllers.smc_do for the flexible joint (paper 001, case 1): DO-based finite-time
SMC (4) with observers on d2 and d4; variant FlexjointSmc is the plain SMC baseline (no observer)."""
import numpy as np

from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.controllers.smc_do import SampledSmcDo, flexjoint_controller

RMAX = 4  # largest observer order the FMU offers (the numpy class takes any r)


def ports(observer):
    """Class attributes of the SMC+DO controller (observer=True) or the plain SMC baseline."""
    common = (
        Parameter("surface_poles", [5.0, 5.0, 5.0], "1/s",
                  "surface pole magnitudes: (s+s4)(s+s5)(s+s6) = s^3 + c3 s^2 + c2 s + c1"),
        Parameter("c", [0.0, 0.0, 0.0], "", "surface coefficients (c1, c2, c3) given directly; "
                  "all 0: from surface_poles"),
        Parameter("k_l", 50.0, "", "linear gain k_l of (4)"),
        Parameter("k_s", 5.0, "", "switching gain k_s of (4)"),
        Parameter("alpha", 5.0, "1/s", "decay rate of sigma(0) e^{-alpha t} in sigma*"),
        Parameter("eps", 0.05, "", "boundary layer of sat(sigma*)"),
        Parameter("a1", 50.0, "", "nominal a(x) = a1 x1 + a3 x3: a1 (printed (14): K/J)"),
        Parameter("a3", -0.5, "", "nominal a(x): a3 (printed (14): -I/J)"),
        Parameter("b", 0.5, "", "nominal input gain b (printed (14): 1/J)"),
        Parameter("input_hold", 1, "", "1: first-order hold of x between samples (inputs at doStep are "
                  "the sample at its end: Gauss-Seidel, plant first); 0: zero-order hold", integer=True),
    )
    dos = (
        Parameter("order", 3, "", f"order r of both disturbance observers (1..{RMAX})", integer=True),
        Parameter("do_poles", [50.0] * RMAX, "1/s",
                  "DO pole magnitudes s_j (first r used): (s+s1)..(s+sr) = s^r + l1 s^(r-1) + .. + lr"),
        Parameter("l2", [0.0] * RMAX, "", "d2-observer gains given directly (first r); all 0: from do_poles"),
        Parameter("l4", [0.0] * RMAX, "", "d4-observer gains given directly (first r); all 0: from do_poles"),
        Parameter("full_cancel", 0, "", "0: literal law (4); 1: also cancel c3 d2h' + d2h''", integer=True),
    ) if observer else ()
    outs = (
        Output("u", unit="N.m", description="control u of (4)", depends=("x",)),
        Output("sigma", description="sliding variable sigma", depends=("x",)),
        Output("sigma_star", description="modified sliding variable sigma* = sigma - sigma(0) e^{-alpha t}",
               depends=("x",)),
    )
    if observer:
        outs += (
            Output("d2h", shape=(RMAX,), description="estimates (d2h, d2h', d2h'', ..) (0 beyond order r)",
                   depends=("x",)),
            Output("d4h", shape=(RMAX,), description="estimates (d4h, d4h', d4h'', ..) (0 beyond order r)",
                   depends=("x",)),
        )
    what = ("DO-based finite-time SMC (paper 001, (2)-(4), case 1): order-r observers of d2 and d4, "
            "sigma* = sigma - sigma(0) e^{-alpha t}, u = -(1/b)[..]; observers stepped exactly between samples"
            if observer else
            "Plain finite-time SMC baseline (paper 001 law (4) with every disturbance estimate fixed at 0)")
    return dict(observer=observer, description=what, parameters=common + dos,
                inputs=(Input("x", shape=(4,), description="measured state x1..x4"),), outputs=outs)


def _gains(p, name, order):
    g = np.asarray(p[name], dtype=float)
    if np.all(g == 0.0):
        return None
    if np.any(g[order:] != 0.0):
        raise ValueError(f"{name}: only the first order={order} gains may be non-zero, got {g.tolist()}")
    if np.any(g[:order] <= 0.0):
        raise ValueError(f"{name}: the first order={order} gains must be > 0, got {g.tolist()}")
    return g[:order]


class FlexjointSmcDo(Component):
    output_before_step = False  # step() integrates from the held u and the new sample alone
    locals().update(ports(True))

    def setup(self):
        p = self.p
        hold = int(p["input_hold"])
        if hold not in (0, 1):
            raise ValueError(f"input_hold must be 0 (zero-order) or 1 (first-order), got {hold}")
        kw = {}
        if self.observer:
            order = int(p["order"])
            if not 1 <= order <= RMAX:
                raise ValueError(f"order must be in 1..{RMAX}, got {order}")
            fc = int(p["full_cancel"])
            if fc not in (0, 1):
                raise ValueError(f"full_cancel must be 0 or 1, got {fc}")
            kw = dict(order=order, do_poles=p["do_poles"][:order], l2=_gains(p, "l2", order),
                      l4=_gains(p, "l4", order), full_cancel=bool(fc))
        c = None if np.all(p["c"] == 0.0) else p["c"]
        law = flexjoint_controller(surface_poles=p["surface_poles"], c=c, k_l=float(p["k_l"]),
                                   k_s=float(p["k_s"]), alpha=float(p["alpha"]), eps=float(p["eps"]),
                                   a1=float(p["a1"]), a3=float(p["a3"]), b=float(p["b"]),
                                   observer=self.observer, **kw)
        self.ctrl = SampledSmcDo(law, first_order_hold=hold == 1)

    def output(self):
        x = self.u["x"]
        if not self._initialized:  # initialisation: p(0) and sigma(0) follow the latest x(0)
            self.ctrl.initialise(self.time, x)
        out = self.ctrl.output(self.time, x)
        y = self.y
        y["u"][...], y["sigma"][...], y["sigma_star"][...] = out["u"], out["sigma"], out["sigma_star"]
        if self.observer:
            for ch, name in ((2, "d2h"), (4, "d4h")):
                h = out["est"][ch]
                y[name][...] = 0.0
                y[name][:h.size] = h

    def step(self, t, h):
        self.ctrl.advance(t, h, self.u["x"])


VARIANTS = {"FlexjointSmc": False}
