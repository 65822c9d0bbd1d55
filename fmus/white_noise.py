"""Source FMU: band-limited white noise, plants.signals.BandLimitedWhiteNoise."""
from dobsim.fmus._component import Component, Output, Parameter
from dobsim.plants.signals import BandLimitedWhiteNoise


def ports(n):
    """Class attributes of the n-channel variant."""
    shape = () if n == 1 else (n,)
    start = 0.0 if n == 1 else [0.0] * n
    return dict(
        n=n,
        description=f"Band-limited white noise (Simulink block), {n} channel(s): ZOH Gaussian, "
                    "variance power/Ts, new value every Ts, numpy default_rng(seed)",
        parameters=(
            Parameter("power", start, "", "noise power (PSD height); variance = power / Ts"),
            Parameter("Ts", 0.1, "s", "sample time"),
            Parameter("seed", 0, "", "seed of numpy.random.default_rng", integer=True),
        ),
        outputs=(Output("y", shape, description="noise sample held over [k Ts, (k+1) Ts)"),),
    )


class WhiteNoise(Component):
    output_before_step = False  # step() does nothing
    locals().update(ports(1))

    def setup(self):
        self.noise = BandLimitedWhiteNoise(self.p["power"], float(self.p["Ts"]), int(self.p["seed"]), self.n,
                                           t0=self.time)

    def output(self):
        v = self.noise(self.time)
        self.y["y"][...] = v[0] if self.n == 1 else v

    def step(self, t, h):
        pass


VARIANTS = {f"WhiteNoise{n}": n for n in (2, 3, 4, 7)}

