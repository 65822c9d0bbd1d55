import warnings

import numpy as np

from dobsim.orchestrator import simulate


def test_example_runs_to_the_pd_steady_state(example_ssp):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = simulate(example_ssp, parameters={"noise.power": 0.0})
    # static gain of the closed loop kp / (k + kp) = 16 / 20
    assert abs(res["plant.x"][-1] - 0.8) < 1e-3
    assert np.isclose(res.time[-1], 10.0)
