"""FMU wrapper of plants.qcm.QcmPlant: the 'true' quasi continuum manipulator (spec section 3).

Inputs: generalised forces tau (coordinate order; N.m for swivel drives, N.m.m for curvatures)
and the tip force F_tip (N) from a source FMU. Outputs the true q, q' (scored; the measurement
noise is added in the SSP by WhiteNoise + Sum). RK4 with ``substeps`` sub-steps per doStep.
Variants: QcmPlantA (robot A, n = 4) and QcmPlantB (robot B, n = 7).
"""

from dobsim.fmus._component import Component, Input, Output, Parameter
from dobsim.plants import qcm


def ports(robot):
    """Class attributes of robot 'A' (n = 4) or 'B' (n = 7)."""
    params = {"A": qcm.robot_a, "B": qcm.robot_b}[robot]()
    n = params.n
    vals = qcm.parameter_values(params, friction=True)
    fields = qcm.MODEL_FIELDS + qcm.FRICTION_FIELDS
    return dict(
        n=n,
        description=f"Quasi continuum manipulator, robot {robot} (n = {n}): M q'' + C q' + N + D q' + "
                    "Fc tanh(q'/vs) = tau_act + J_tip^T F_tip, Ta tau_act' = tau - tau_act (Mueller et al. 2020 "
                    "eq. 1; spec section 3), RK4",
        parameters=tuple(Parameter(name, vals[name], unit, descr) for name, unit, descr in fields) + (
            Parameter("q0", [0.0] * n, "", "initial q (coordinate order; rad or 1/m)"),
            Parameter("qd0", [0.0] * n, "", "initial q' (coordinate order)"),
            Parameter("substeps", 2, "", "RK4 sub-steps per communication step", integer=True),
        ),
        inputs=(
            Input("tau", shape=(n,), description="generalised force command (coordinate order), ZOH"),
            Input("F_tip", shape=(2,), unit="N", description="external force at the tip (x, y), world frame"),
        ),
        outputs=(
            Output("q", shape=(n,), description="true coordinates q (rad swivel / 1/m curvature)"),
            Output("qd", shape=(n,), description="true velocities q'"),
            Output("tau_act", shape=(n,), description="actuator force after the lag"),
            Output("tip", shape=(2,), unit="m", description="tip position (x, y)"),
        ),
    )


class QcmPlantA(Component):
    output_reads_inputs = False  # outputs are the state
    locals().update(ports("A"))

    def setup(self):
        p = self.p
        params = qcm.parameters_from_values({k: p[k] for k, _, _ in qcm.MODEL_FIELDS + qcm.FRICTION_FIELDS})
        if params.n != self.n:
            raise ValueError(f"expected {self.n} joints, got {params.n}")
        if int(p["substeps"]) < 1:
            raise ValueError(f"substeps must be >= 1, got {p['substeps']}")
        self.plant = qcm.QcmPlant(params, p["q0"], p["qd0"], int(p["substeps"]))

    def output(self):
        pl = self.plant
        self.y["q"][...] = pl.q
        self.y["qd"][...] = pl.qd
        self.y["tau_act"][...] = pl.tau_act
        self.y["tip"][...] = pl.model.tip_position(pl.q)

    def step(self, t, h):
        self.plant.step(self.u["tau"], self.u["F_tip"], h)


VARIANTS = {"QcmPlantB": "B"}
