"""Source FMU: time window (clamp fault, probing switch-off), plants.signals.window."""
from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.plants.signals import window


def ports(n):
    """Class attributes of the n-channel variant."""
    shape = () if n == 1 else (n,)
    zero = 0.0 if n == 1 else [0.0] * n
    return dict(
        n=n,
        description="y = gain_on u + offset_on for t_on <= t < t_off, else gain_off u + offset_off",
        parameters=(
            Parameter("t_on", 10.0, "s", "window start"),
            Parameter("t_off", 20.0, "s", "window end"),
            Parameter("gain_on", 1.0, "", "gain inside the window"),
            Parameter("gain_off", 1.0, "", "gain outside the window"),
            Parameter("offset_on", zero, "", "offset inside the window"),
            Parameter("offset_off", zero, "", "offset outside the window"),
        ),
        inputs=(Input("u", shape, description="signal to switch"),),
        outputs=(Output("y", shape, description="windowed signal", depends=("u",)),),
    )


class Window(Component):
    output_before_step = False  # step() does nothing
    locals().update(ports(1))

    def output(self):
        p = self.p
        y = window(self.time, self.u["u"], p["t_on"], p["t_off"], p["gain_on"], p["gain_off"],
                   p["offset_on"], p["offset_off"])
        self.y["y"][...] = y

    def step(self, t, h):
        pass


VARIANTS = {f"Window{n}": n for n in (2, 3, 4, 7)}

