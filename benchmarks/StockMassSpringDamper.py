"""The mass-spring-damper as a stock pythonfmu FMU (pythonfmu's own Fmi2Slave, get/set/do_step):
the same arithmetic as dobsim's MassSpringDamper FMU (plants.mass_spring_damper), for
benchmarks/bench_fmu_calls.py to compare the cost of the FMI calls."""
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real

from dobsim.plants.mass_spring_damper import MassSpringDamper


class StockMassSpringDamper(Fmi2Slave):
    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.m, self.c, self.k, self.x0, self.v0 = 1.0, 0.4, 4.0, 0.0, 0.0
        self.F = 0.0
        self.x = self.v = 0.0
        self.model = None
        for name in ("m", "c", "k", "x0", "v0"):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.fixed))
        self.register_variable(Real("F", causality=Fmi2Causality.input,
                                    variability=Fmi2Variability.continuous))
        for name in ("x", "v"):
            self.register_variable(Real(name, causality=Fmi2Causality.output,
                                        variability=Fmi2Variability.continuous))

    def exit_initialization_mode(self):
        self.model = MassSpringDamper(self.m, self.c, self.k, self.x0, self.v0)
        self.x, self.v = self.model.s

    def do_step(self, current_time, step_size):
        self.x, self.v = self.model.step(self.F, step_size)
        return True
