"""FMU wrapper of controllers.nonlinear_dob (observer (20)-(24) of Trinh et al. 2021), 1 sample per doStep.

Sample k is the evaluation at communication point t_k made right after the step that ended there
(k = 0: end of initialization); d_hat has direct feedthrough from q, q', q_d, q_d' but not from u.
doStep from t_k updates eta with sample k and the u held at that moment: in dobsim's Gauss-Seidel
master the observer steps before the controller, so u is the controller's tau_k.
"""
from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.controllers.nonlinear_dob import NonlinearDOB
from dobsim.controllers.oadp import LAMBDA1
from dobsim.plants.planar_arm2 import A_NOMINAL

MEASURED = ("q", "qdot", "qd", "qd_dot")


class NonlinearDob(Component):
    description = ("Nonlinear disturbance observer d_hat = eta + k_d M(q) s, eta' = k_d (u + V_m s - d_hat) "
                   "(Trinh et al. 2021, eqs. 20-24); forward Euler, one sample per doStep")
    evaluate_inputs_before_step = False  # step() advances the sample output() took
    parameters = (
        Parameter("kd", 150.0, "1/s", "observer gain k_d"),
        Parameter("lam1", [list(r) for r in LAMBDA1], "1/s", "sliding-variable gain lambda1 of s = e1' + lambda1 e1"),
        Parameter("a_hat", list(A_NOMINAL), "", "nominal arm parameters a1..a5 of the observer's model"),
    )
    inputs = (
        Input("q", shape=(2,), unit="rad", description="measured joint angles"),
        Input("qdot", shape=(2,), unit="rad/s", description="measured joint velocities"),
        Input("qd", shape=(2,), unit="rad", description="reference q_d"),
        Input("qd_dot", shape=(2,), unit="rad/s", description="reference velocity q_d'"),
        Input("u", shape=(2,), unit="N.m", description="applied torque of this sample (used in the update only)"),
    )
    outputs = (Output("d_hat", shape=(2,), unit="N.m", description="lumped-disturbance estimate (eq. 20)",
                      depends=MEASURED),)

    def setup(self):
        self.dob = NonlinearDOB(float(self.p["kd"]), self.p["lam1"], self.p["a_hat"])
        self._sample, self._take_sample = None, False

    def output(self):
        u = self.u
        smp = self.dob.evaluate(u["q"], u["qdot"], u["qd"], u["qd_dot"])
        if self._take_sample or not self._initialized:
            self._sample, self._take_sample = smp, False
        self.y["d_hat"][...] = smp["d_hat"]

    def step(self, t, h):
        self.dob.advance(self._sample, self.u["u"], h)
        self._take_sample = True
