"""Signal FMU: weighted sum y = k1 u1 + k2 u2 + k3 u3 + offset, so signals combine in the SSP."""
from dobsim.fmus._component import Component, Input, Output, Parameter


def ports(n):
    """Class attributes of the n-channel variant."""
    shape = () if n == 1 else (n,)
    return dict(
        n=n,
        description="Sum/gain block: y = k1 u1 + k2 u2 + k3 u3 + offset",
        parameters=(
            Parameter("k1", 1.0, "", "gain of u1", tunable=True),
            Parameter("k2", 1.0, "", "gain of u2", tunable=True),
            Parameter("k3", 1.0, "", "gain of u3", tunable=True),
            Parameter("offset", 0.0 if n == 1 else [0.0] * n, "", "offset", tunable=True),
        ),
        inputs=tuple(Input(f"u{i}", shape, description=f"summand {i}") for i in (1, 2, 3)),
        outputs=(Output("y", shape, description="weighted sum", depends=("u1", "u2", "u3")),),
    )


class Sum(Component):
    output_before_step = False  # step() does nothing
    locals().update(ports(1))

    def output(self):
        p, u = self.p, self.u
        if self.n == 1:  # Python floats: the same operations, in the same order, as on 0-d arrays, faster
            self.y["y"][...] = (float(p["k1"]) * float(u["u1"]) + float(p["k2"]) * float(u["u2"])
                                + float(p["k3"]) * float(u["u3"]) + float(p["offset"]))
            return
        self.y["y"][...] = p["k1"] * u["u1"] + p["k2"] * u["u2"] + p["k3"] * u["u3"] + p["offset"]

    def step(self, t, h):
        pass


VARIANTS = {f"Sum{n}": n for n in (2, 3, 4, 7)}

