"""Stock pythonfmu3 slave with Int32 and Boolean signals that can end the run or return early."""
import numpy as np
from pythonfmu3 import (Boolean, DefaultExperiment, Dimension, Fmi3Causality, Fmi3Slave, Fmi3StepResult,
                        Fmi3Variability, Float64, Int32)


class Tally(Fmi3Slave):
    author = "dobsim tests"
    description = "Counts its steps; copies its inputs to its outputs; ends the run at t_end"
    default_experiment = DefaultExperiment(start_time=0.0, stop_time=2.0, step_size=0.1)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.count, self.odd, self.n_in, self.n_out = 0, False, 0, 0
        self.flag_in, self.flag_out, self.x, self.y = False, False, 0.0, 0.0
        self.t_end, self.t_early = 1e9, 1e9
        self.ns, self.flags = np.zeros(3, dtype=np.int32), np.zeros(2, dtype=bool)  # pythonfmu3: arrays are numpy
        self.ns_code, self.flags_code = 0, 0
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
        # pythonfmu3 0.3.4's own array setter calls np.reshape(newshape=), which numpy 2.4 no longer accepts
        for var in (Int32("ns", causality=Fmi3Causality.input, start=self.ns.tolist(), dimensions=[Dimension(start="3")],
                          description="An integer array", getter=self.ns.tolist,
                          setter=lambda v: self.ns.__setitem__(slice(None), v)),
                    Boolean("flags", causality=Fmi3Causality.input, start=self.flags.tolist(),
                            dimensions=[Dimension(start="2")], description="A flag array", getter=self.flags.tolist,
                            setter=lambda v: self.flags.__setitem__(slice(None), v)),
                    Int32("ns_code", causality=Fmi3Causality.output, description="ns[1] + 10 ns[2] + 100 ns[3]"),
                    Int32("flags_code", causality=Fmi3Causality.output, description="flags[1] + 2 flags[2]")):
            self.register_variable(var)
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
        self.ns_code = int(self.ns[0]) + 10 * int(self.ns[1]) + 100 * int(self.ns[2])
        self.flags_code = int(bool(self.flags[0])) + 2 * int(bool(self.flags[1]))
        return Fmi3StepResult()
