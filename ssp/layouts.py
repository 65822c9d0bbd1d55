"""The paper systems' Foxglove layouts (``ssp/<paper>/<system>.foxglove.json``): their panels,
written by :func:`dobsim.orchestrator.layout.layout`, the one layout generator.

    python -m dobsim.ssp.layouts     # rewrite the .foxglove.json files from PANELS
"""
from __future__ import annotations

from pathlib import Path

PANELS = {'flexjoint/c1': [('link angle x1 [rad]', [('plant.x[1]', 'x1')]),
                  ('sliding variable sigma*', [('controller.sigma_star', 'sigma*')]),
                  ('disturbance d2 estimate', [('controller.d2h[1]', 'd2h'), ('controller.d4h[1]', 'd4h')]),
                  ('control u [N m]', [('controller.u', 'u')])],
 'liu2024/s1': [('output y (true) — bound 0.3 after 4 s', [('plant.y[1]', 'y1'), ('plant.y[2]', 'y2')]),
                ('measurement z (noisy)', [('z.y[1]', 'z1'), ('z.y[2]', 'z2')]),
                ('control u', [('ctrl.u', 'u')])],
 'oadp/oadp': [('joint angles q vs q_d [rad]',
                [('plant.q[1]', 'q1'),
                 ('plant.q[2]', 'q2'),
                 ('reference.y[1]', 'q_d1'),
                 ('reference.y[2]', 'q_d2')]),
               ('critic weights W (probing off at 200 s)',
                [('controller.W[1]', 'W1'),
                 ('controller.W[2]', 'W2'),
                 ('controller.W[3]', 'W3'),
                 ('controller.W[4]', 'W4'),
                 ('controller.W[5]', 'W5'),
                 ('controller.W[6]', 'W6'),
                 ('controller.W[7]', 'W7'),
                 ('controller.W[8]', 'W8')]),
               ('disturbance estimate d_hat [N m]',
                [('observer.d_hat[1]', 'd_hat1'), ('observer.d_hat[2]', 'd_hat2')]),
               ('torque tau [N m]', [('controller.tau[1]', 'tau1'), ('controller.tau[2]', 'tau2')])],
 'qcm/s2_dob': [('swivel drives q vs q_des [rad]',
                 [('plant.q[1]', 'q1'),
                  ('plant.q[2]', 'q2'),
                  ('plant.q[3]', 'q3'),
                  ('reference.q_des[1]', 'q_des1'),
                  ('reference.q_des[2]', 'q_des2'),
                  ('reference.q_des[3]', 'q_des3')]),
                ('continuum actuators q vs q_des [1/m]',
                 [('plant.q[4]', 'q4'),
                  ('plant.q[5]', 'q5'),
                  ('plant.q[6]', 'q6'),
                  ('plant.q[7]', 'q7'),
                  ('reference.q_des[4]', 'q_des4'),
                  ('reference.q_des[5]', 'q_des5'),
                  ('reference.q_des[6]', 'q_des6'),
                  ('reference.q_des[7]', 'q_des7')]),
                ('EKF disturbance estimate xi^',
                 [('ekf.xi_hat[1]', 'xi1'),
                  ('ekf.xi_hat[2]', 'xi2'),
                  ('ekf.xi_hat[3]', 'xi3'),
                  ('ekf.xi_hat[4]', 'xi4'),
                  ('ekf.xi_hat[5]', 'xi5'),
                  ('ekf.xi_hat[6]', 'xi6'),
                  ('ekf.xi_hat[7]', 'xi7')]),
                ('tau_ctrl',
                 [('controller.tau_ctrl[1]', 'tau_ctrl1'),
                  ('controller.tau_ctrl[2]', 'tau_ctrl2'),
                  ('controller.tau_ctrl[3]', 'tau_ctrl3'),
                  ('controller.tau_ctrl[4]', 'tau_ctrl4'),
                  ('controller.tau_ctrl[5]', 'tau_ctrl5'),
                  ('controller.tau_ctrl[6]', 'tau_ctrl6'),
                  ('controller.tau_ctrl[7]', 'tau_ctrl7')])]}
"""{"paper/system": [(panel title, [("component.variable", legend label), ...]), ...]}"""


def text(key):
    """The layout file of one paper system.

    Parameters
    ----------
    key : str
        ``"paper/system"`` (a key of :data:`PANELS`).

    Returns
    -------
    str
        The .foxglove.json text.
    """
    from dobsim.orchestrator.layout import layout, to_text
    return to_text(layout(PANELS[key]))


def main():
    """Write every paper layout beside its SSP source."""
    here = Path(__file__).resolve().parent
    for key in PANELS:
        path = here / f"{key}.foxglove.json"
        path.write_text(text(key), encoding="utf-8")
        print(f"wrote {path}")


if __name__ == "__main__":
    main()
