"""FMU wrapper of controllers.oadp (critic-only OADP, Trinh et al. 2021, eqs. 18, 19, 26), 1 sample per doStep.

Sampling: sample k is evaluated right after the step that ends at t_k (k = 0: at the end of
initialization), from the inputs held then; tau and e_H have direct feedthrough from those inputs,
W shows W_k. doStep from t_k applies the forward-Euler update of sample k. In dobsim's
Gauss-Seidel master the plant, the sources and the observer step before the controller in each
macro step, so the inputs it holds at the end of the step to t_k are their values at t_k and
tau_k = u(W_k, q(t_k), d_hat_k, n_k) is what the plant holds over [t_k, t_k+1) (the loop of
studies/oadp/direct.py). Under a Jacobi master the inputs are one step old: one sample more delay.
"""
import numpy as np

from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.controllers.oadp import LAMBDA1, Q_COST, R_COST, W_STAR, OADP, CriticModel, initial_weights
from dobsim.plants.planar_arm2 import A_NOMINAL

MEASURED = ("q", "qdot", "qd", "qd_dot")


def learning_parameters():
    """Parameters of the critic, its cost and its initial weights."""
    return (
        Parameter("lam1", [list(r) for r in LAMBDA1], "1/s", "sliding-variable gain lambda1"),
        Parameter("Q", [list(r) for r in Q_COST], "", "state weight of r(x, u) = x'Qx + u'Ru"),
        Parameter("R", [list(r) for r in R_COST], "", "control weight of r(x, u)"),
        Parameter("a_hat", list(A_NOMINAL), "", "nominal arm parameters a1..a5 of the controller's model"),
        Parameter("time_term", 1, "", "1: sigma includes dPhi/dt (spec B4), 0: eq. (18) as printed"),
        Parameter("random_init", 1, "", "1: W(0) ~ U[0,1) from default_rng(seed), 0: W(0) = W0"),
        Parameter("seed", 7, "", "seed of numpy.random.default_rng for W(0)", integer=True),
        Parameter("W0", list(W_STAR), "", "initial critic weights when random_init = 0"),
    )


def inputs_of_learning_controller():
    return (
        Input("q", shape=(2,), unit="rad", description="measured joint angles"),
        Input("qdot", shape=(2,), unit="rad/s", description="measured joint velocities"),
        Input("qd", shape=(2,), unit="rad", description="reference q_d"),
        Input("qd_dot", shape=(2,), unit="rad/s", description="reference velocity q_d'"),
        Input("d_hat", shape=(2,), unit="N.m", description="disturbance estimate of the observer"),
        Input("n", shape=(2,), unit="N.m", description="probing signal (persistent excitation)"),
    )


def critic_setup(p):
    """CriticModel and W(0) from the shared parameters; ValueError naming a bad one."""
    for name in ("time_term", "random_init"):
        if float(p[name]) not in (0.0, 1.0):
            raise ValueError(f"{name} must be 0 or 1, got {p[name]}")
    model = CriticModel(p["lam1"], p["Q"], p["R"], p["a_hat"], bool(p["time_term"]))
    W0 = initial_weights(int(p["seed"])) if p["random_init"] else np.array(p["W0"])
    return model, W0


class OadpController(Component):
    description = ("Critic-only online ADP tracking control tau = u_r + d_hat + n with the modified "
                   "Levenberg-Marquardt critic law and W_RB (Trinh et al. 2021, eqs. 18, 19, 26); "
                   "forward Euler, one sample per doStep")
    evaluate_inputs_before_step = False  # step() advances the sample output() took
    parameters = (
        Parameter("alpha1", 800.0, "", "critic learning rate alpha1"),
        Parameter("alpha2", 5e-3, "", "robustifying-term gain alpha2 (W_RB)"),
        Parameter("robustifying", 1, "", "1: add W_RB when x'(f + g u_r) > 0, 0: never"),
    ) + learning_parameters()
    inputs = inputs_of_learning_controller()
    outputs = (
        Output("tau", shape=(2,), unit="N.m", description="joint torque command (eq. 26), held over the sample",
               depends=MEASURED + ("d_hat", "n")),
        Output("W", shape=(8,), description="critic weights W_hat of this sample"),
        Output("e_H", description="Hamiltonian (Bellman) residual e_H of this sample (eq. 18)", depends=MEASURED),
    )

    def setup(self):
        p = self.p
        if float(p["robustifying"]) not in (0.0, 1.0):
            raise ValueError(f"robustifying must be 0 or 1, got {p['robustifying']}")
        model, W0 = critic_setup(p)
        self.law = OADP(W0, float(p["alpha1"]), float(p["alpha2"]), bool(p["robustifying"]), model)
        self._sample, self._take_sample = None, False

    def output(self):
        u = self.u
        smp = self.law.evaluate(u["q"], u["qdot"], u["qd"], u["qd_dot"], u["d_hat"], u["n"])
        if self._take_sample or not self._initialized:
            self._sample, self._take_sample = smp, False
        self.y["tau"][...] = smp["tau"]
        self.y["W"][...] = self.law.W
        self.y["e_H"][...] = smp["e_h"]

    def step(self, t, h):
        self.law.advance(self._sample, h)
        self._take_sample = True
