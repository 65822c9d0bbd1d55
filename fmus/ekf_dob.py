"""FMU wrapper of controllers.ekf_dob.EkfDob: the EKF disturbance observer (Mueller et al. 2020,
eqs. 6-15; spec section 2), one sample per doStep (dt = communication step).

Sampling (dobsim Gauss-Seidel, this component after the plant/noise/sum, before the control law):
sample k is taken at the first output evaluation at t_k (end of initialization for k = 0) from the
measurement y_k: x^_k = update(prior, y_k), xi^ clipped. Its outputs have direct feedthrough from
y. doStep from t_k commits sample k and predicts the prior of k+1 with the tau^DOB input, which
the control law set from x^_k (= tau^DOB_k, held over [t_k, t_k+1)); tau_dob has no feedthrough.
The model parameters are the controller's NOMINAL ones, never the plant's.
"""
import numpy as np

from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.controllers.ekf_dob import EkfDob, bench_tuning
from dobsim.plants import qcm


def ports(n):
    nominal = {4: qcm.robot_a_nominal, 7: qcm.robot_b_nominal}[n]()
    vals = qcm.parameter_values(nominal, friction=False)
    kind = nominal.kind[nominal.perm]
    Q, R, P0 = bench_tuning(kind)
    c_max = [0.2] * 4 if n == 4 else np.where(kind == qcm.CONTINUUM, 1.0, 2.0).tolist()
    return dict(
        n=n,
        description=f"EKF disturbance observer, n = {n}: state (q, q', xi), xi random walk, explicit Euler, "
                    "Joseph-form update, xi^ saturation (Mueller et al. 2020, eqs. 6-15)",
        parameters=tuple(Parameter(name, vals[name], unit, "nominal model: " + descr)
                         for name, unit, descr in qcm.MODEL_FIELDS) + (
            Parameter("Q", Q.tolist(), "", "process noise covariance diagonal per step (q, q', xi)"),
            Parameter("R", R.tolist(), "", "measurement noise covariance diagonal"),
            Parameter("P0", P0.tolist(), "", "initial covariance diagonal"),
            Parameter("c_max", list(c_max), "", "saturation |xi^_i| <= c_max_i (generalised-force units)"),
            Parameter("dt", 1e-3, "s", "sample time (must equal the communication step)"),
            Parameter("published_sign", 0.0, "", "1: eq. (10)'s printed + sign of dM^-1/dq (A1), 0: correct -"),
        ),
        inputs=(
            Input("y", shape=(n,), description="measured coordinates y = q + w"),
            Input("tau_dob", shape=(n,), description="tau^DOB = tau_ctrl + tau_NFF - xi^ of this sample (eq. 18)"),
        ),
        outputs=(
            Output("q_hat", shape=(n,), description="estimated q", depends=("y",)),
            Output("qd_hat", shape=(n,), description="estimated q'", depends=("y",)),
            Output("xi_hat", shape=(n,), description="estimated input disturbance xi (saturated)", depends=("y",)),
            Output("flag", description="1 after a non-finite EKF state (last estimate held)"),
        ),
    )


class EkfDob4(Component):
    locals().update(ports(4))

    def setup(self):
        p = self.p
        params = qcm.parameters_from_values({k: p[k] for k, _, _ in qcm.MODEL_FIELDS})
        if float(p["published_sign"]) not in (0.0, 1.0):
            raise ValueError(f"published_sign must be 0 or 1, got {p['published_sign']}")
        self.ekf = EkfDob(qcm.QcmModel(params), p["Q"], p["R"], p["P0"], p["c_max"], float(p["dt"]),
                          bool(p["published_sign"]))
        self._sample, self._take_sample = None, True

    def output(self):
        if self._take_sample or not self._initialized:
            self._sample = self.ekf.estimate(self.u["y"])
            self._take_sample = False
        x = self._sample[0]
        n = self.n
        self.y["q_hat"][...] = x[:n]
        self.y["qd_hat"][...] = x[n:2 * n]
        self.y["xi_hat"][...] = x[2 * n:]
        self.y["flag"][...] = 1.0 if self.ekf.flag else 0.0

    def step(self, t, h):
        if abs(h - self.ekf.dt) > 1e-9 * self.ekf.dt:
            raise ValueError(f"EKF sample time dt = {self.ekf.dt} s but doStep of {h} s; set dt or the step")
        self.ekf.commit(*self._sample)
        self.ekf.predict(self.u["tau_dob"])
        self._take_sample = True


VARIANTS = {"EkfDob7": 7}
