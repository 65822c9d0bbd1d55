"""FMU wrapper of controllers.pid_like.PidLike: the PID-like baseline (spec section 5), one sample
per doStep. Sample k is taken at the first output evaluation at t_k from y_k (direct feedthrough
from y and the reference); doStep from t_k commits its filter/integrator state. Nominal model only.
"""
import numpy as np

from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.controllers.pid_like import PidLike
from dobsim.plants import qcm

IN = ("y", "q_des", "qd_des", "qdd_des", "tau_ff")


def ports(n):
    nominal = {4: qcm.robot_a_nominal, 7: qcm.robot_b_nominal}[n]()
    vals = qcm.parameter_values(nominal, friction=False)
    kind = nominal.kind[nominal.perm]
    c_max = [0.2] * 4 if n == 4 else np.where(kind == qcm.CONTINUUM, 1.0, 2.0).tolist()
    v_thr = np.where(kind == qcm.CONTINUUM, 0.5, 0.05).tolist()
    v = lambda name, d: Input(name, shape=(n,), description=d)
    return dict(
        n=n,
        description=f"PID-like QCM baseline, n = {n}: M^-weighted PD + gain-scheduled saturated integral + "
                    "nominal feed-forward on the raw measurement (spec section 5)",
        parameters=tuple(Parameter(name, vals[name], unit, "nominal model: " + descr)
                         for name, unit, descr in qcm.MODEL_FIELDS) + (
            Parameter("KP", [400.0] * n, "1/s2", "proportional gain K_P"),
            Parameter("KD", [40.0] * n, "1/s", "derivative gain K_D"),
            Parameter("KI", [400.0] * n, "1/s3", "integral gain K_I"),
            Parameter("c_max", list(c_max), "", "integral saturation |tau_I,i| <= c_max_i"),
            Parameter("v_threshold", list(v_thr), "", "|q'_des,i| above which the integrator gain is weakened"),
            Parameter("beta_motion", 0.25, "", "integrator gain factor beta during motion"),
            Parameter("Tf", 0.01, "s", "velocity filter time constant T_f"),
            Parameter("dt", 1e-3, "s", "sample time (must equal the communication step)"),
        ),
        inputs=(v("y", "measured coordinates y = q + w"), v("q_des", "reference q_des"),
                v("qd_des", "reference q'_des"), v("qdd_des", "reference q''_des"),
                v("tau_ff", "identified friction feed-forward tau_FF")),
        outputs=(
            Output("tau", shape=(n,), description="plant input", depends=IN),
            Output("tau_ctrl", shape=(n,), description="PD part M^(y)(K_P e + K_D e')", depends=IN),
            Output("tau_I", shape=(n,), description="saturated integral action", depends=IN),
        ),
    )


class PidLike4(Component):
    locals().update(ports(4))

    def setup(self):
        p = self.p
        params = qcm.parameters_from_values({k: p[k] for k, _, _ in qcm.MODEL_FIELDS})
        self.pid = PidLike(qcm.QcmModel(params), p["KP"], p["KD"], p["KI"], p["c_max"], float(p["Tf"]),
                           float(p["dt"]), p["v_threshold"], float(p["beta_motion"]))
        self._sample, self._take_sample = None, True

    def output(self):
        if self._take_sample or not self._initialized:
            u = self.u
            self._sample = self.pid.evaluate(u["y"], u["q_des"], u["qd_des"], u["qdd_des"], u["tau_ff"])
            self._take_sample = False
        tau, tau_ctrl, state = self._sample
        self.y["tau"][...], self.y["tau_ctrl"][...], self.y["tau_I"][...] = tau, tau_ctrl, state[2]

    def step(self, t, h):
        if abs(h - self.pid.dt) > 1e-9 * self.pid.dt:
            raise ValueError(f"PID-like sample time dt = {self.pid.dt} s but doStep of {h} s")
        self.pid.y_prev, self.pid.v, self.pid.tau_I = self._sample[2]
        self._take_sample = True


VARIANTS = {"PidLike7": 7}
