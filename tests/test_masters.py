"""Master algorithms on the bundled example (mass-spring-damper under PD control, unit step).

Closed loop: m x'' + (c + kd) x' + (k + kp) x = kp r, m=1, c=0.4, k=4, kp=16, kd=4, so
x(t) = [A^-1 (e^{At} - I) b]_1 exactly. The plant FMU steps exactly under a held force, so all
error is coupling error. Gauss-Seidel (plant first, then the controller with the new x) holds
F(t_k) = f(x(t_k)) over the step; Jacobi holds F computed from x(t_{k-1}), one step older. Both
are first order in h: |e| <= C h with C = max|dx/d(delay)| times the effective delay (h/2 for
Gauss-Seidel, 3h/2 for Jacobi, plus the derivative term's share). We bound C by 5 (Jacobi) and
1.25 (Gauss-Seidel); measured: 3.92 and 0.91.
"""

import numpy as np
import pytest

from dobsim.orchestrator import simulate

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")

M, C, K, KP, KD = 1.0, 0.4, 4.0, 16.0, 4.0
A = np.array([[0.0, 1.0], [-(K + KP) / M, -(C + KD) / M]])
B = np.array([0.0, KP / M])


def exact_x(t):
    """[A^-1 (e^{At} - I) b]_1 at every t, e^{At} = V e^{Lambda t} V^-1 (A's distinct eigenvalues):
    to 1e-14 of scipy's expm at each point, without an expm call per time point (10 001 per run)."""
    lam, V = np.linalg.eig(A)
    w = np.linalg.solve(A, V)[0] * np.linalg.solve(V, B)
    return (np.exp(np.multiply.outer(np.asarray(t), lam)) @ w).real - np.linalg.solve(A, B)[0]


def run(ssp, **kw):
    return simulate(ssp, parameters={"noise.power": 0.0, **kw.pop("parameters", {})}, **kw)


@pytest.fixture(scope="module")
def errors(example_ssp):
    out = {}
    for master in ("jacobi", "gauss-seidel"):
        for h in (2e-3, 1e-3):
            res = run(example_ssp, master=master, step=h)
            out[master, h] = np.max(np.abs(res["plant.x"] - exact_x(res.time)))
    return out


def test_both_masters_match_the_analytic_solution_to_first_order(errors):
    for h in (2e-3, 1e-3):
        assert errors["jacobi", h] < 5.0 * h
        assert errors["gauss-seidel", h] < 1.25 * h


def test_gauss_seidel_is_closer_than_jacobi_at_the_same_step(errors):
    for h in (2e-3, 1e-3):
        assert errors["gauss-seidel", h] < 0.5 * errors["jacobi", h]


def test_halving_the_step_halves_the_jacobi_error(errors):
    ratio = errors["jacobi", 2e-3] / errors["jacobi", 1e-3]
    assert 1.9 < ratio < 2.1


def test_gauss_seidel_order_puts_the_feedthrough_controller_after_its_sources(example_ssp):
    from dobsim.orchestrator import Simulation
    sim = Simulation(example_ssp)
    try:
        order = sim.order
    finally:
        sim.close()
    assert order.index("plant") < order.index("sensor") < order.index("controller")
    assert order.index("noise") < order.index("sensor")


def test_same_seed_is_bit_identical_across_runs_and_masters(example_ssp):
    a = run(example_ssp, parameters={"noise.power": 1e-4, "noise.seed": 7}, stop=2.0)
    b = run(example_ssp, parameters={"noise.power": 1e-4, "noise.seed": 7}, stop=2.0)
    c = run(example_ssp, parameters={"noise.power": 1e-4, "noise.seed": 7}, stop=2.0, master="jacobi")
    d = run(example_ssp, parameters={"noise.power": 1e-4, "noise.seed": 8}, stop=2.0)
    assert np.array_equal(a.data, b.data)
    assert np.array_equal(a["noise.y"], c["noise.y"])
    assert not np.array_equal(a["noise.y"], d["noise.y"])
    assert a.meta["seeds"] == {"noise.seed": 7}
    # band-limited white noise: variance power / Ts, new value every Ts = 0.01 s
    steps = a["noise.y"][::10]
    assert np.all(np.diff(a["noise.y"][:10]) == 0)
    assert 0.5 < np.var(steps) / (1e-4 / 0.01) < 1.5


@pytest.mark.parametrize("master", ["jacobi", "gauss-seidel"])
def test_multirate_component_publishes_when_its_step_completes(example_ssp, master):
    # the reference source steps every 5th macro step, from t_k over 5 h; its output for t_k + 5h
    # is handed on when that step completes (libcosim's rule), so the recorded signal is exact
    # at the source's own communication points and held in between
    res = run(example_ssp, stop=0.05, step=1e-3, rates={"reference": 5}, master=master,
              parameters={"reference.amplitude[1]": 1.0, "reference.omega[1]": 10.0, "reference.offset": 0.0})
    y, t = res["reference.y"], res.time
    for k in range(0, 50, 5):
        assert np.all(y[k:k + 5] == y[k])
        assert y[k] == pytest.approx(np.sin(10.0 * t[k]), abs=1e-12)
    assert y[5] != y[4]


def test_many_simulations_in_one_process_are_safe(example_ssp):
    finals = [run(example_ssp, stop=0.2)["plant.x"][-1] for _ in range(12)]
    assert len(set(finals)) == 1


def test_save_and_restore_continue_the_same_trajectory(example_ssp):
    whole = run(example_ssp, parameters={"noise.power": 1e-4}, stop=2.0)
    first = run(example_ssp, parameters={"noise.power": 1e-4}, stop=2.0, save_state_at=1.0)
    second = run(example_ssp, parameters={"noise.power": 1e-4}, stop=2.0, resume_from=first.snapshot)
    assert np.isclose(second.time[0], 1.0)
    assert np.array_equal(second.data, whole.data[1000:])
