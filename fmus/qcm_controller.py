"""FMU wrapper of controllers.qcm_control.QcmDobControl: the DOB-based control law (Mueller et
al. 2020, eqs. 16-18; spec section 4). Static: tau = tau^DOB + tau_FF with tau^DOB = M^(q^)(K_P e +
K_D e') + M^(q^) q''_des + N^(q^) - xi^ from the EKF estimates; tau_dob goes back to the EKF.
Nominal model parameters only.
"""
from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.controllers.qcm_control import QcmDobControl
from dobsim.plants import qcm

IN = ("q_hat", "qd_hat", "xi_hat", "q_des", "qd_des", "qdd_des", "tau_ff")


def ports(n):
    nominal = {4: qcm.robot_a_nominal, 7: qcm.robot_b_nominal}[n]()
    vals = qcm.parameter_values(nominal, friction=False)
    v = lambda name, d: Input(name, shape=(n,), description=d)
    return dict(
        n=n,
        description=f"DOB-based QCM control law, n = {n}: PD on EKF estimates + nominal feed-forward - xi^ "
                    "+ friction feed-forward (Mueller et al. 2020, eqs. 16-18)",
        parameters=tuple(Parameter(name, vals[name], unit, "nominal model: " + descr)
                         for name, unit, descr in qcm.MODEL_FIELDS) + (
            Parameter("KP", [400.0] * n, "1/s2", "proportional gain K_P (eq. 16)"),
            Parameter("KD", [40.0] * n, "1/s", "derivative gain K_D (eq. 16)"),
        ),
        inputs=(v("q_hat", "EKF estimate of q"), v("qd_hat", "EKF estimate of q'"),
                v("xi_hat", "EKF estimate of the input disturbance xi"), v("q_des", "reference q_des"),
                v("qd_des", "reference q'_des"), v("qdd_des", "reference q''_des"),
                v("tau_ff", "identified friction feed-forward tau_FF (not fed to the EKF)")),
        outputs=(
            Output("tau", shape=(n,), description="plant input tau = tau^DOB + tau_FF (eq. 18)", depends=IN),
            Output("tau_dob", shape=(n,), description="EKF input tau^DOB = tau_ctrl + tau_NFF - xi^", depends=IN),
            Output("tau_ctrl", shape=(n,), description="PD part tau_ctrl (eq. 16)", depends=IN),
        ),
    )


class QcmController4(Component):
    output_before_step = False  # step() does nothing
    locals().update(ports(4))

    def setup(self):
        p = self.p
        params = qcm.parameters_from_values({k: p[k] for k, _, _ in qcm.MODEL_FIELDS})
        self.law = QcmDobControl(qcm.QcmModel(params), p["KP"], p["KD"])

    def output(self):
        u = self.u
        tau, tau_dob, tau_ctrl = self.law.law(u["q_hat"], u["qd_hat"], u["xi_hat"], u["q_des"], u["qd_des"],
                                              u["qdd_des"], u["tau_ff"])
        self.y["tau"][...], self.y["tau_dob"][...], self.y["tau_ctrl"][...] = tau, tau_dob, tau_ctrl

    def step(self, t, h):
        pass  # static law


VARIANTS = {"QcmController7": 7}
