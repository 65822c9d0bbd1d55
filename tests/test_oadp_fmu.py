"""OADP paper (spec oadp-dob-2dof-arm.md) through real FMUs and the real SSP archives:
acceptance numbers of spec section 8 on one full 300 s run, the save/restore split at 150 s,
the HJB residual at W*, the variants (.ssv) and the AC2NN baseline on short runs."""

import numpy as np
import pytest

from dobsim.controllers.oadp import W_STAR
from dobsim.orchestrator import Simulation, SimulationError, simulate
from dobsim.orchestrator import RunOptions as Options
from dobsim.studies.oadp.direct import simulate_direct
from dobsim.studies.oadp.metrics import score

T_SPLIT = 150.0


@pytest.fixture(scope="module")
def oadp_ssp(built):
    return built / "ssp" / "oadp" / "oadp.ssp"


@pytest.fixture(scope="module")
def ac2nn_ssp(built):
    return built / "ssp" / "oadp" / "ac2nn.ssp"


def run(path, **kw):
    return simulate(path, **kw)


def cols(res, name, n):
    return np.column_stack([res[f"{name}[{i}]"] for i in range(1, n + 1)])


def scored(time, get, **kw):
    return score(time, get("controller.W", 8), get("plant.q", 2), get("plant.qdot", 2), get("reference.y", 2),
                 get("reference.dy", 2), get("reference.ddy", 2), get("disturbance.y", 2),
                 get("observer.d_hat", 2), **kw)


@pytest.fixture(scope="module")
def full_run(oadp_ssp):
    """The default 300 s scenario, unbroken, with a state snapshot taken at 150 s on the way."""
    sim = Simulation(oadp_ssp, Options())
    try:
        sim.initialize()
        n = int(round((sim.settings.stop - sim.settings.start) / sim.settings.step))
        k_split = int(round(T_SPLIT / sim.settings.step))
        data = np.empty((n + 1, len(sim.sig)))
        time = np.empty(n + 1)
        data[0], time[0] = sim.sig, sim.t
        snapshot = None
        while sim.k < n:
            sim.step()
            data[sim.k], time[sim.k] = sim.sig, sim.t
            if sim.k == k_split:
                snapshot = sim.save_state()
        names = list(sim.names)
    finally:
        sim.close()
    index = {nm: i for i, nm in enumerate(names)}

    def get(name, n):
        return data[:, [index[f"{name}[{i}]"] for i in range(1, n + 1)]]
    return dict(time=time, data=data, names=names, get=get, snapshot=snapshot)


def test_acceptance_numbers_of_the_300s_run(full_run):
    """Spec section 8 acceptance: s-block within 5 % of W* at 200 s (A = 10), every convergence time
    <= 200 s, max |e1| (t >= 220 s) < 5e-3 rad, RMS ||d_tilde|| (t >= 220 s) in 0.01-0.03 N m."""
    assert np.isclose(full_run["time"][-1], 300.0)
    m = scored(full_run["time"], full_run["get"])
    W200 = m["W_end"]
    np.testing.assert_allclose(W200[3:], W_STAR[3:], rtol=0.05)
    assert np.all(m["conv_times"] <= 200.0)
    assert m["max_e1_after"] < 5e-3
    assert 0.01 <= m["rms_d_tilde"] <= 0.03
    # during probing the arm is far off the reference (spec: RMS ||e1|| ~ 1 rad over 100-200 s)
    assert m["rms_e1_probing"] > 0.1


def test_split_at_150s_through_saved_fmu_states_reproduces_the_unbroken_run(full_run, oadp_ssp):
    assert full_run["snapshot"] is not None
    # the resumed half runs past the probing switch-off at 200 s; 210 s keeps the test short
    second = run(oadp_ssp, resume_from=full_run["snapshot"], stop=210.0)
    assert second.names == full_run["names"]
    k0, k1 = int(round(T_SPLIT / 1e-3)), int(round(210.0 / 1e-3))
    assert np.isclose(second.time[0], T_SPLIT) and np.isclose(second.time[-1], 210.0)
    np.testing.assert_allclose(second.time, full_run["time"][k0:k1 + 1], rtol=0, atol=1e-12)
    ref = full_run["data"][k0:k1 + 1]
    assert second.data.shape == ref.shape
    err = np.abs(second.data - ref).max(axis=0)
    assert err.max() <= 1e-12, f"largest deviation {err.max():g} in {second.names[int(err.argmax())]}"


def test_fmu_loop_matches_the_direct_python_loop(oadp_ssp):
    """Same classes, same sample order: the SSP system and simulate_direct agree (5 s, probing on)."""
    res = run(oadp_ssp, stop=5.0)
    d = simulate_direct(stop=5.0)
    np.testing.assert_allclose(res.time, d["time"], atol=1e-12)
    for fmu_name, key, n in (("controller.W", "W", 8), ("plant.q", "q", 2), ("plant.qdot", "qdot", 2),
                             ("observer.d_hat", "d_hat", 2), ("controller.tau", "tau", 2)):
        np.testing.assert_allclose(cols(res, fmu_name, n), d[key], rtol=1e-9, atol=1e-9, err_msg=fmu_name)


def test_hjb_residual_at_w_star_through_the_controller_fmu(oadp_ssp):
    """Acceptance (2) through the FMU: given W* (learning off), e_H = 0 along the trajectory."""
    res = run(oadp_ssp, stop=2.0, parameters={
        "controller.random_init": 0.0, "controller.alpha1": 0.0, "controller.alpha2": 0.0,
        **{f"controller.W0[{i + 1}]": w for i, w in enumerate(W_STAR)}})
    np.testing.assert_allclose(cols(res, "controller.W", 8), np.tile(W_STAR, (len(res.time), 1)), atol=0)
    e1 = cols(res, "reference.y", 2) - cols(res, "plant.q", 2)
    assert np.abs(e1).max() > 0.1                      # a real, probed trajectory
    assert np.abs(res["controller.e_H"]).max() < 1e-9


@pytest.mark.parametrize("ssv, kw", [("resources/no_time_term.ssv", dict(time_term=False)),
                                     ("resources/friction.ssv", dict(friction=True)),
                                     ("resources/probing_A1.ssv", dict(amplitude=1.0))])
def test_variants_from_the_ssv_files_match_the_direct_loop(oadp_ssp, ssv, kw):
    res = run(oadp_ssp, stop=3.0, ssv=[ssv])
    d = simulate_direct(stop=3.0, **kw)
    np.testing.assert_allclose(cols(res, "controller.W", 8), d["W"], rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(cols(res, "plant.q", 2), d["q"], rtol=1e-9, atol=1e-9)


def test_ac2nn_system_runs_and_matches_its_direct_loop(ac2nn_ssp):
    res = run(ac2nn_ssp, stop=3.0)
    d = simulate_direct(stop=3.0, controller="ac2nn")
    np.testing.assert_allclose(cols(res, "controller.Wc", 8), d["W"], rtol=1e-9, atol=1e-9)
    Wa = cols(res, "controller.Wa", 8)
    assert np.all(np.isfinite(Wa)) and np.abs(Wa[-1] - Wa[0]).max() > 0   # the actor learns


def test_bad_observer_gain_is_refused_by_name(oadp_ssp):
    with pytest.raises(SimulationError, match="kd"):
        run(oadp_ssp, stop=0.01, parameters={"observer.kd": -5.0})


def test_bad_plant_parameters_are_refused_by_name(oadp_ssp):
    with pytest.raises(SimulationError, match="positive definite"):
        run(oadp_ssp, stop=0.01, parameters={"plant.a[2]": 3.0})
