"""FMU wrapper of controllers.ac2nn (two-network actor-critic baseline, spec section 6), 1 sample per doStep.

Sampling as in oadp_controller.py: sample k is the evaluation right after the step that ended at
t_k (k = 0: end of initialization); tau has direct feedthrough; doStep applies sample k's update.
"""
from dobsim.fmus._component import Component, Output, Parameter
from dobsim.fmus.oadp_controller import MEASURED, critic_setup, inputs_of_learning_controller, learning_parameters
from dobsim.controllers.ac2nn import AC2NN


class Ac2nnController(Component):
    description = ("Synchronous actor-critic baseline AC2NN (Vamvoudakis & Lewis 2010) for the arm of "
                   "Trinh et al. 2021: critic W_c and actor W_a (16 weights); forward Euler, one sample per doStep")
    evaluate_inputs_before_step = False  # step() advances the sample output() took
    parameters = (
        Parameter("alpha_c", 800.0, "", "critic learning rate"),
        Parameter("alpha_a", 1.0, "1/s", "actor learning rate"),
    ) + learning_parameters()
    inputs = inputs_of_learning_controller()
    outputs = (
        Output("tau", shape=(2,), unit="N.m", description="joint torque command u_a + d_hat + n",
               depends=MEASURED + ("d_hat", "n")),
        Output("Wc", shape=(8,), description="critic weights"),
        Output("Wa", shape=(8,), description="actor weights"),
        Output("e_H", description="Hamiltonian residual of the critic at this sample", depends=MEASURED),
    )

    def setup(self):
        p = self.p
        model, W0 = critic_setup(p)
        self.law = AC2NN(W0, float(p["alpha_c"]), float(p["alpha_a"]), model)
        self._sample, self._take_sample = None, False

    def output(self):
        u = self.u
        smp = self.law.evaluate(u["q"], u["qdot"], u["qd"], u["qd_dot"], u["d_hat"], u["n"])
        if self._take_sample or not self._initialized:
            self._sample, self._take_sample = smp, False
        self.y["tau"][...] = smp["tau"]
        self.y["Wc"][...] = self.law.Wc
        self.y["Wa"][...] = self.law.Wa
        self.y["e_H"][...] = smp["e_h"]

    def step(self, t, h):
        self.law.advance(self._sample, h)
        self._take_sample = True
