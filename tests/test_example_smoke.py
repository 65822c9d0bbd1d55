import numpy as np
import pytest

from dobsim.orchestrator import simulate

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")


def test_example_runs_to_the_pd_steady_state(example_ssp):
    res = simulate(example_ssp, parameters={"noise.power": 0.0})
    # static gain of the closed loop kp / (k + kp) = 16 / 20
    assert abs(res["plant.x"][-1] - 0.8) < 1e-3
    assert np.isclose(res.time[-1], 10.0)
