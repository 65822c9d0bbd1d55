"""The third-party-style FMI 3.0 C FMUs (tests/cfmu, models3/) are valid FMI 3.0 and behave as
documented, checked in fmpy against hand-computed and analytic values.

Other tests use them as FMI 3.0 FMUs that dobsim did not build (arrays, Int32 and Boolean
ports, an FMU-requested end); this file makes sure that a failure there is dobsim's, not the
test FMU's.
"""
import ctypes
import re
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave, fmi3Error
from fmpy.validation import validate_fmu
from lxml import etree

import cfmu
from cfmu.system import SSC, SSD, SSV, make_ssp

ROOT = Path(__file__).resolve().parent.parent


def slave(fmu, messages, token=None):
    """An instantiated FMU3Slave whose log messages go to ``messages`` as (status, text)."""
    md = read_model_description(str(fmu))
    s = FMU3Slave(guid=token or md.guid, unzipDirectory=fmpy.extract(str(fmu)),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="inst")
    s.instantiate(logMessage=lambda env, status, cat, msg: messages.append((status, msg.decode())))
    return s, {v.name: v.valueReference for v in md.modelVariables}


def initialized(fmu, messages, **start):
    """A slave in Step Mode after setting ``start`` ({name: list of values}) in Initialization Mode."""
    s, vrs = slave(fmu, messages)
    s.enterInitializationMode(startTime=0.0)
    for name, values in start.items():
        s.setFloat64([vrs[name]], list(np.ravel(values)))
    s.exitInitializationMode()
    return s, vrs


def step(s, t, h):
    """fmi3DoStep; returns (eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime)."""
    return s.doStep(currentCommunicationPoint=t, communicationStepSize=h)


def status_of(call):
    with pytest.raises(FMICallException) as e:
        call()
    return e.value.status


# --- validity ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", cfmu.MODELS3)
def test_fmi3_c_fmu_validates_with_zero_messages(c_fmus3, name):
    # fmpy 0.3 lists an <Alias> as a variable of its own and expects it among the
    # InitialUnknowns, where FMI 3.0 gives it no place (no value reference of its own)
    alias = "f64_alias, f64_out"
    assert [m for m in validate_fmu(str(c_fmus3[name])) if name not in ("Feedthrough3", "Typed3", "Numbers3") or alias not in m] == []
    md = read_model_description(str(c_fmus3[name]))
    assert md.fmiVersion == "3.0" and md.coSimulation and not md.modelExchange
    with zipfile.ZipFile(c_fmus3[name]) as z:
        assert f"binaries/x86_64-linux/{name}.so" in z.namelist()


@pytest.mark.parametrize("name", cfmu.MODELS3)
def test_fmi3_c_fmu_exports_every_function_of_the_fmi3_headers(c_fmus3, name, tmp_path):
    header = (cfmu.HEADERS / "fmi3FunctionTypes.h").read_text()
    functions = re.findall(r"typedef\s+[\w*\s]+?\b(fmi3\w+)TYPE\s*\(", header)
    assert len(functions) > 60  # the header parsed: every common, ME, CS and SE function
    so = zipfile.ZipFile(c_fmus3[name]).extract(f"binaries/x86_64-linux/{name}.so", tmp_path)
    lib = ctypes.CDLL(so)
    assert [f for f in functions if not hasattr(lib, f)] == []


@pytest.mark.parametrize("name, stop, rows", [("Gain3", 1.0, 11), ("Lag3", 5.0, 501), ("Stop3", 1.0, 11)])
def test_fmi3_c_fmu_runs_in_fmpy_on_its_default_experiment(c_fmus3, name, stop, rows):
    res = fmpy.simulate_fmu(str(c_fmus3[name]))  # Stop3 ends itself at t_end = 1 of stopTime 2
    assert len(res) == rows and res["time"][-1] == pytest.approx(stop)
    assert all(np.all(np.isfinite(res[k].astype(float))) for k in res.dtype.names)


def test_gain3_declares_arrays_and_direct_feedthrough(c_fmus3):
    md = read_model_description(str(c_fmus3["Gain3"]))
    by_name = {v.name: v for v in md.modelVariables}
    assert [int(d.start) for d in by_name["u"].dimensions] == [3]
    assert [int(d.start) for d in by_name["M"].dimensions] == [2, 2]
    deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    assert deps == {"y": ["u"], "count": [], "positive": ["u"], "My": ["u"]}


# --- Gain3: arrays, Int32, Boolean ---------------------------------------------------------
def test_gain3_in_fmpy_gives_y_k_u_exactly_and_M_u_row_major(c_fmus3):
    u, k, M = np.array([0.5, -1.25, 4.0]), -3.0, np.array([[1.0, -2.0], [0.5, 7.0]])
    res = fmpy.simulate_fmu(str(c_fmus3["Gain3"]), stop_time=1.0, output_interval=0.1,
                            start_values={"u": list(u), "k": k, "M": list(M.ravel())})
    assert len(res) == 11
    assert np.array_equal(res["y"], np.tile(k * u, (11, 1)))
    # row-major: My[0] = M[0,0] u[0] + M[0,1] u[1] = 0.5 + 2.5; column-major would give 0.5 - 0.625
    assert np.array_equal(res["My"][-1], M @ u[:2]) and res["My"][-1][0] == 3.0
    assert list(res["count"]) == list(range(11))
    assert not res["positive"].any()  # y[1] = -1.5


def test_gain3_with_default_start_values_in_fmpy(c_fmus3):
    res = fmpy.simulate_fmu(str(c_fmus3["Gain3"]))  # DefaultExperiment: stop 1, step 0.1
    assert res["time"][-1] == pytest.approx(1.0)
    assert np.array_equal(res["y"][-1], [2.0, -4.0, 6.0]) and np.array_equal(res["My"][-1], [-3.0, -5.0])
    assert res["positive"].all() and res["count"][-1] == 10


def test_gain3_output_follows_an_input_set_in_step_mode_and_typed_getters(c_fmus3):
    messages = []
    s, vrs = initialized(c_fmus3["Gain3"], messages)
    s.setFloat64([vrs["u"]], [-1.0, 0.25, 8.0])
    assert s.getFloat64([vrs["y"], vrs["My"]], nValues=5) == [-2.0, 0.5, 16.0, -0.5, -2.0]
    assert s.getBoolean([vrs["positive"]]) == [False]
    step(s, 0.0, 0.5)
    assert s.getInt32([vrs["count"]]) == [1] and s.getFloat64([vrs["time"]]) == [0.5]
    assert messages == []
    s.terminate()
    s.freeInstance()


def test_gain3_refuses_bad_calls_with_a_log_line(c_fmus3):
    messages = []
    s, vrs = initialized(c_fmus3["Gain3"], messages)
    assert status_of(lambda: s.getFloat64([vrs["u"]], nValues=2)) == fmi3Error  # u has 3 elements
    assert "nValues is 2, the variables have 3 elements" in messages[-1][1]
    assert status_of(lambda: s.setFloat64([vrs["k"]], [1.0])) == fmi3Error  # fixed parameter
    assert "value reference 3 cannot be set in Step Mode" in messages[-1][1]
    assert status_of(lambda: s.getInt32([vrs["u"]])) == fmi3Error  # u is Float64
    assert "no variable of this type has value reference 1" in messages[-1][1]
    assert status_of(s.enterEventMode) == fmi3Error
    assert "fmi3EnterEventMode: hasEventMode is false" in messages[-1][1]
    assert all(status == fmi3Error for status, _ in messages) and len(messages) == 4
    s.terminate()
    s.freeInstance()


@pytest.mark.parametrize("name", cfmu.MODELS3)
def test_fmi3_c_fmu_checks_the_instantiation_token(c_fmus3, name):
    messages = []
    with pytest.raises(Exception, match="Failed to instantiate"):
        slave(c_fmus3[name], messages, token="{00000000-0000-0000-0000-000000000000}")
    assert "instantiationToken '{00000000-0000-0000-0000-000000000000}' is not this FMU's" in messages[0][1]


# --- Lag3: exact step response, FMU state ---------------------------------------------------
def test_lag3_matches_the_analytic_step_response_in_fmpy(c_fmus3):
    T, u, y0 = 0.3, 2.0, -0.5
    res = fmpy.simulate_fmu(str(c_fmus3["Lag3"]), stop_time=3.0, output_interval=0.01,
                            start_values={"T": T, "u": u, "y": y0})
    t = res["time"]
    assert len(t) == 301
    assert np.max(np.abs(res["y"] - (u + (y0 - u) * np.exp(-t / T)))) < 1e-12


def test_lag3_fmu_state_get_set_and_serialize_restore_the_trajectory(c_fmus3):
    messages = []
    s, vrs = initialized(c_fmus3["Lag3"], messages)
    for i in range(5):
        step(s, 0.1 * i, 0.1)
    state = s.getFMUState()
    blob = s.serializeFMUState(state)
    ahead = []
    for i in range(5, 10):
        step(s, 0.1 * i, 0.1)
        ahead.append(s.getFloat64([vrs["y"]])[0])
    for restore in (state, s.deserializeFMUState(blob)):
        s.setFMUState(restore)
        assert s.getFloat64([vrs["time"]]) == [0.1 * 4 + 0.1]
        again = []
        for i in range(5, 10):
            step(s, 0.1 * i, 0.1)
            again.append(s.getFloat64([vrs["y"]])[0])
        assert again == ahead
    s.freeFMUState(state)
    assert messages == []
    s.terminate()
    s.freeInstance()


def test_lag3_refuses_a_non_positive_time_constant_at_exit_initialization(c_fmus3):
    messages = []
    s, vrs = slave(c_fmus3["Lag3"], messages)
    s.enterInitializationMode(startTime=0.0)
    s.setFloat64([vrs["T"]], [0.0])
    assert status_of(s.exitInitializationMode) == fmi3Error
    assert messages == [(fmi3Error, "fmi3ExitInitializationMode: parameter T (value reference 3) must be > 0")]
    s.freeInstance()


# --- Stop3: the FMU ends the simulation ------------------------------------------------------
def test_stop3_ends_the_fmpy_run_at_t_end(c_fmus3):
    res = fmpy.simulate_fmu(str(c_fmus3["Stop3"]), stop_time=2.0, output_interval=0.1, start_values={"t_end": 0.7})
    assert res["time"][-1] == pytest.approx(0.7) and len(res) == 8
    assert list(res["count"]) == list(range(8))


def test_stop3_do_step_reports_terminate_simulation_and_refuses_a_further_step(c_fmus3):
    messages = []
    s, vrs = initialized(c_fmus3["Stop3"], messages, t_end=[0.3])
    assert step(s, 0.0, 0.1) == (False, False, False, pytest.approx(0.1))
    assert step(s, 0.1, 0.1) == (False, False, False, pytest.approx(0.2))
    assert step(s, 0.2, 0.1) == (False, True, False, pytest.approx(0.3))  # reaches t_end
    assert s.getInt32([vrs["count"]]) == [3]
    assert status_of(lambda: step(s, 0.3, 0.1)) == fmi3Error
    assert "the FMU asked to end the simulation at t = 0.3; call fmi3Terminate" in messages[-1][1]
    s.terminate()
    s.freeInstance()


def test_stop3_with_fail_returns_fmi3error_and_logs_why(c_fmus3):
    messages = []
    with pytest.raises(FMICallException) as e:
        fmpy.simulate_fmu(str(c_fmus3["Stop3"]), start_values={"fail": True},
                          logger=lambda env, status, cat, msg: messages.append((status, msg.decode())))
    assert e.value.status == fmi3Error
    assert messages == [(fmi3Error, "fmi3DoStep: t_end = 1 reached at t = 1 with fail = true")]


# --- SSP 2.0 systems around them (cfmu.system.make_ssp) --------------------------------------
def ssd(ssp):
    with zipfile.ZipFile(ssp) as z:
        return etree.fromstring(z.read("SystemStructure.ssd"))


def test_make_ssp_writes_ssp2_array_connectors_element_connections_and_array_parameters(c_fmus, c_fmus3, tmp_path):
    ssp = make_ssp(tmp_path / "mixed.ssp", {"g": c_fmus3["Gain3"], "lag": c_fmus3["Lag3"], "old": c_fmus["Lag"],
                                            "g2": c_fmus3["Gain3"]},
                   [("g.y[2]", "lag.u"), ("lag.y", "old.u"), ("g.y", "g2.u"), ("old.y", "g.u[1]"),
                    ("g.My[2]", "g.u[3]")],
                   {"g.M": [[1.0, 2.0], [3.0, 4.0]], "lag.T": 0.2}, version="2.0")
    root = ssd(ssp)
    schema = etree.XMLSchema(etree.parse(str(ROOT / "orchestrator" / "schema" / "ssp2" / "SystemStructureDescription.xsd")))
    assert schema.validate(root), schema.error_log.last_error
    assert root.get("version") == "2.0"
    con = {(c.getparent().getparent().get("name"), c.get("name")): c for c in root.iter(f"{{{SSD}}}Connector")}
    shape = {k: ([etree.QName(e).localname for e in c if etree.QName(e).localname != "Dimension"],
                 [e.get("size") for e in c.iter(f"{{{SSC}}}Dimension")]) for k, c in con.items()}
    assert shape[("g", "u")] == (["Float64"], ["3"]) and shape[("g", "M")] == (["Float64"], ["2", "2"])
    assert shape[("g", "count")] == (["Int32"], []) and shape[("g", "positive")] == (["Boolean"], [])
    assert shape[("old", "u")] == (["Real"], [])  # the FMI 2.0 component keeps SSP's Real
    wires = [(c.get("startElement"), c.get("startConnector"), c.get("startIndices"), c.get("endElement"),
              c.get("endConnector"), c.get("endIndices")) for c in root.iter(f"{{{SSD}}}Connection")]
    assert wires == [("g", "y", "2", "lag", "u", None), ("lag", "y", None, "old", "u", None),
                     ("g", "y", None, "g2", "u", None), ("old", "y", None, "g", "u", "1"),
                     ("g", "My", "2", "g", "u", "3")]
    (m,) = [p for p in root.iter(f"{{{SSV}}}Parameter") if p.get("name") == "M"]
    assert m.find(f"{{{SSV}}}Float64").get("value") == "1.0 2.0 3.0 4.0"  # row-major
    assert [d.get("size") for d in m.iter(f"{{{SSC}}}Dimension")] == ["2", "2"]


@pytest.mark.parametrize("connections, version, message", [
    ([("g.y", "h.u")], "1.0", "g.y: an array of shape (3,); SSP 1.0 has no arrays (write SSP 2.0)"),
    ([("g.My", "h.u")], "2.0", "connects an array of shape (2,) to one of shape (3,)"),
    ([("g.My[3]", "h.u[1]")], "2.0", "g.My: indices 3 do not name an element of shape (2,) (1-based)"),
    ([("g.count[1]", "h.u[1]")], "2.0", "g.count: indices 1 do not name an element of shape () (1-based)"),
])
def test_make_ssp_refuses_what_the_ssp_version_cannot_say(c_fmus3, tmp_path, connections, version, message):
    with pytest.raises(ValueError, match=re.escape(message)):
        make_ssp(tmp_path / "bad.ssp", {"g": c_fmus3["Gain3"], "h": c_fmus3["Gain3"]}, connections, version=version)
    assert not (tmp_path / "bad.ssp").exists()


def test_ecos_runs_a_mixed_fmi2_fmi3_ssp1_system_of_c_fmus(c_fmus, c_fmus3, tmp_path):
    """SSP 1.0 around an FMI 3.0 Lag3 and an FMI 2.0 Lag feeding each other: ecos reads both
    standards, and its Jacobi loop (initial exchange, exchange after each step) gives the
    two-lag recursion exactly."""
    try:
        from ecospy import EcosSimulation
    except (ImportError, OSError) as err:
        pytest.skip(f"ecospy unavailable: {err}")
    ssp = make_ssp(tmp_path / "loop.ssp", {"lag3": c_fmus3["Lag3"], "lag2": c_fmus["Lag"]},
                   [("lag2.y", "lag3.u"), ("lag3.y", "lag2.u")], stop=1.0)
    h, n = 0.01, 50
    with EcosSimulation(ssp_path=str(ssp), step_size=h) as sim:
        assert sim.init()
        got = []
        for _ in range(n):
            sim.step()
            got.append((sim.get_real("lag3::y"), sim.get_real("lag2::y")))
    y3, y2, expected = 0.0, 1.0, []  # start values: Lag3 y 0, T 0.5; Lag y 1, T 1
    u3, u2 = y2, y3
    for _ in range(n):
        y3, y2 = y3 + (u3 - y3) * -np.expm1(-h / 0.5), y2 + (u2 - y2) * -np.expm1(-h / 1.0)
        u3, u2 = y2, y3
        expected.append((y3, y2))
    assert expected[-1][0] > 0.3 and expected[-1][1] < 0.8  # the loop moved both lags
    assert np.array_equal(np.array(got), np.array(expected))
