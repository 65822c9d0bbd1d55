"""FMU wrapper of controllers.ac2nn (two-network actor-critic baseline, spec section 6), 1 sample per doStep.

Sampling as in oadp_controller.py: sample k is the evaluation right after the step that ended at
t_k (k = 0: end of initialization); tau has direct feedthrough; doStep applies sample k's update.
"""
import numpy as np

from fmus._component import Component, Input, Output, Parameter
from controllers.ac2nn import AC2NN
from controllers.oadp import LAMBDA1, Q_COST, R_COST, W_STAR, CriticModel, initial_weights
from plants.planar_arm2 import A_NOMINAL

MEASURED = ("q", "qdot", "qd", "qd_dot")


class Ac2nnController(Component):
    description = ("Synchronous actor-critic baseline AC2NN (Vamvoudakis & Lewis 2010) for the arm of "
                   "Trinh et al. 2021: critic W_c and actor W_a (16 weights); forward Euler, one sample per doStep")
    evaluate_inputs_before_step = False  # step() advances the sample output() took
    parameters = (
        Parameter("alpha_c", 800.0, "", "critic learning rate"),
        Parameter("alpha_a", 1.0, "1/s", "actor learning rate"),
        Parameter("lam1", [list(r) for r in LAMBDA1], "1/s", "sliding-variable gain lambda1"),
        Parameter("Q", [list(r) for r in Q_COST], "", "state weight of r(x, u) = x'Qx + u'Ru"),
        Parameter("R", [list(r) for r in R_COST], "", "control weight of r(x, u)"),
        Parameter("a_hat", list(A_NOMINAL), "", "nominal arm parameters a1..a5 of the controller's model"),
        Parameter("time_term", 1, "", "1: sigma includes dPhi/dt (spec B4), 0: as printed"),
        Parameter("random_init", 1, "", "1: W(0) ~ U[0,1) from default_rng(seed), 0: W(0) = W0"),
        Parameter("seed", 7, "", "seed of numpy.random.default_rng for W(0)", integer=True),
        Parameter("W0", list(W_STAR), "", "initial weights (critic and actor) when random_init = 0"),
    )
    inputs = (
        Input("q", shape=(2,), unit="rad", description="measured joint angles"),
        Input("qdot", shape=(2,), unit="rad/s", description="measured joint velocities"),
        Input("qd", shape=(2,), unit="rad", description="reference q_d"),
        Input("qd_dot", shape=(2,), unit="rad/s", description="reference velocity q_d'"),
        Input("d_hat", shape=(2,), unit="N.m", description="disturbance estimate of the observer"),
        Input("n", shape=(2,), unit="N.m", description="probing signal (persistent excitation)"),
    )
    outputs = (
        Output("tau", shape=(2,), unit="N.m", description="joint torque command u_a + d_hat + n",
               depends=MEASURED + ("d_hat", "n")),
        Output("Wc", shape=(8,), description="critic weights"),
        Output("Wa", shape=(8,), description="actor weights"),
        Output("e_H", description="Hamiltonian residual of the critic at this sample", depends=MEASURED),
    )

    def setup(self):
        p = self.p
        for name in ("time_term", "random_init"):
            if float(p[name]) not in (0.0, 1.0):
                raise ValueError(f"{name} must be 0 or 1, got {p[name]}")
        model = CriticModel(p["lam1"], p["Q"], p["R"], p["a_hat"], bool(p["time_term"]))
        W0 = initial_weights(int(p["seed"])) if p["random_init"] else np.array(p["W0"])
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
