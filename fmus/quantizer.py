"""Signal FMU: quantizer y = h round(u / h), plants.signals.quantize."""
from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.plants.signals import quantize


def ports(n):
    """Class attributes of the n-channel variant."""
    shape = () if n == 1 else (n,)
    return dict(
        n=n,
        description="Quantizer (Simulink): y = h * round(u / h)",
        parameters=(Parameter("h", 1.0 if n == 1 else [1.0] * n, "", "quantization interval"),),
        inputs=(Input("u", shape, description="signal to quantize"),),
        outputs=(Output("y", shape, description="quantized signal", depends=("u",)),),
    )


class Quantizer(Component):
    output_before_step = False  # step() does nothing
    locals().update(ports(1))

    def setup(self):
        quantize(0.0, self.p["h"])  # refuses h <= 0 at initialisation

    def output(self):
        self.y["y"][...] = quantize(self.u["u"], self.p["h"])

    def step(self, t, h):
        pass


VARIANTS = {f"Quantizer{n}": n for n in (2, 3)}

