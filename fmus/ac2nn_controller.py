"""FMU wrapper of controllers.ac2nn (two-network actor-critic baseline, spec section 6), 1 sample per doStep."""
from fmus._component import Component, Output, Parameter
from fmus.oadp_controller import MEASURED, critic_setup, inputs_of_learning_controller, learning_parameters
from controllers.ac2nn import AC2NN


class Ac2nnController(Component):
    description = ("Synchronous actor-critic baseline AC2NN (Vamvoudakis & Lewis 2010) for the arm of "
                   "Trinh et al. 2021: critic W_c and actor W_a (16 weights); forward Euler, one sample per doStep")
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

    def output(self):
        u = self.u
        self.y["tau"][...] = self.law.sample(u["q"], u["qdot"], u["qd"], u["qd_dot"], u["d_hat"], u["n"])
        self.y["Wc"][...] = self.law.Wc
        self.y["Wa"][...] = self.law.Wa
        self.y["e_H"][...] = self.law.hamiltonian_residual

    def step(self, t, h):
        self.law.advance(h)
