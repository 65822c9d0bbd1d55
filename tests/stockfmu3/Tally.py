"""Stock pythonfmu3 slave with Int32 and Boolean signals that can end the run or return early."""
from pythonfmu3 import (Boolean, DefaultExperiment, Fmi3Causality, Fmi3Slave, Fmi3StepResult, Fmi3Variability,
                        Float64, Int32)


class Tally(Fmi3Slave):
    author = "dobsim tests"
    description = "Counts its steps; copies its inputs to its outputs; ends the run at t_end"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=0.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.count, self.odd, self.n_in, self.n_out = 0, False, 0, 0
        self.flag_in, self.flag_out, self.x, self.y = False, False, 0.0, 0.0
        self.t_end, self.t_early = 1e9, 1e9
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous))
        for cls, name, causality, doc in (
                (Int32, "count", Fmi3Causality.output, "Steps done"),
                (Boolean, "odd", Fmi3Causality.output, "count is odd"),
                (Int32, "n_out", Fmi3Causality.output, "n_in of the last step"),
                (Boolean, "flag_out", Fmi3Causality.output, "flag_in of the last step"),
                (Float64, "y", Fmi3Causality.output, "x of the last step"),
                (Int32, "n_in", Fmi3Causality.input, "An integer"),
                (Boolean, "flag_in", Fmi3Causality.input, "A flag"),
                (Float64, "x", Fmi3Causality.input, "A real")):
            self.register_variable(cls(name, causality=causality, description=doc))
        for name, doc in (("t_end", "Time from which a step ends the run (terminateSimulation)"),
                          ("t_early", "Time from which a step returns early (earlyReturn)")):
            self.register_variable(Float64(name, causality=Fmi3Causality.parameter,
                                           variability=Fmi3Variability.fixed, description=doc))

    def do_step(self, current_time, step_size):
        if current_time >= self.t_end - 1e-9 * step_size:
            return Fmi3StepResult(terminateSimulation=True)
        if current_time >= self.t_early - 1e-9 * step_size:
            return Fmi3StepResult(earlyReturn=True)
        self.count += 1
        self.odd = self.count % 2 == 1
        self.n_out, self.flag_out, self.y = self.n_in, self.flag_in, self.x
        return Fmi3StepResult()
