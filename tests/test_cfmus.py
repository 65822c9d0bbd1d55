"""The third-party-style C FMUs (tests/cfmu) and stock pythonfmu FMUs (tests/stockfmu) are
valid FMI 2.0 and behave as documented, checked against fmpy and hand-computed values.

Other tests use them as FMUs that dobsim did not build; this file makes sure that a failure
there is dobsim's, not the test FMU's.
"""
import signal
import subprocess
import sys
import zipfile

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Model, FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, fmi2Discard, fmi2Error,
                       fmi2LastSuccessfulTime, fmi2Terminated)
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import read_ssd
from fmpy.validation import validate_fmu

import cfmu
from cfmu.system import make_ssp


def slave(fmu, messages=None, cls=FMU2Slave, guid=None):
    """An instantiated FMU2Slave (or FMU2Model) whose log messages go to ``messages``."""
    md = read_model_description(str(fmu))
    s = cls(guid=guid or md.guid, unzipDirectory=fmpy.extract(str(fmu)),
            modelIdentifier=md.coSimulation.modelIdentifier, instanceName="inst")
    cb = None
    if messages is not None:
        from fmpy.fmi2 import calloc, free
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: messages.append((status, msg.decode())))
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    s.instantiate(callbacks=cb)
    return s


def initialized(fmu, messages=None, start=None):
    s = slave(fmu, messages)
    md = read_model_description(str(fmu))
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    for name, value in (start or {}).items():
        s.setReal([vrs[name]], [value])
    s.exitInitializationMode()
    return s, vrs


def status_of(call):
    with pytest.raises(FMICallException) as e:
        call()
    return e.value.status


# --- validity ------------------------------------------------------------------------------
@pytest.mark.parametrize("name", cfmu.MODELS)
def test_c_fmu_validates_with_zero_messages(c_fmus, name):
    assert validate_fmu(str(c_fmus[name])) == []
    with zipfile.ZipFile(c_fmus[name]) as z:
        assert f"binaries/linux64/{name}.so" in z.namelist()


def test_oscillator_has_no_descriptions_and_lists_derivatives_as_initial_unknowns(c_fmus):
    text = zipfile.ZipFile(c_fmus["Oscillator"]).read("modelDescription.xml").decode()
    assert "description=" not in text
    md = read_model_description(str(c_fmus["Oscillator"]))
    assert md.modelExchange and md.coSimulation
    assert [u.variable.name for u in md.derivatives] == ["der(x)", "der(v)"]
    assert [u.variable.name for u in md.initialUnknowns] == ["der(x)", "der(v)"]
    assert md.outputs[0].variable.name == "x" and md.outputs[0].dependencies == []  # a state: no input


def test_nodeps_outputs_carry_no_dependencies_and_gain_lag_declare_theirs(c_fmus):
    md = read_model_description(str(c_fmus["NoDeps"]))
    assert [(u.variable.name, u.dependencies) for u in md.outputs] == [("y", None), ("z", None)]
    (gain,) = read_model_description(str(c_fmus["Gain"])).outputs
    assert [v.name for v in gain.dependencies] == ["u"]
    (lag,) = read_model_description(str(c_fmus["Lag"])).outputs
    assert lag.dependencies == []


def test_build_is_cached_by_content(c_fmus, tmp_path):
    first = cfmu.build("Gain", tmp_path)
    mtime = first.stat().st_mtime_ns
    assert cfmu.build("Gain", tmp_path).stat().st_mtime_ns == mtime
    with pytest.raises(cfmu.BuildError, match="unknown C FMU 'Nope'"):
        cfmu.build("Nope", tmp_path)


# --- behaviour in fmpy.simulate_fmu (co-simulation) -----------------------------------------
def test_counter_ends_the_simulation_at_t_end(c_fmus):
    # fmpy.simulate_fmu on fmi2Discard from doStep: it asks fmi2GetBooleanStatus(fmi2Terminated);
    # when true it sets time = fmi2GetRealStatus(fmi2LastSuccessfulTime), records one more row
    # there (a duplicate of the last row: same time, same count) and stops without an error.
    # (Discard without Terminated would make fmpy retry the same step forever.)
    res = fmpy.simulate_fmu(str(c_fmus["Counter"]), start_values={"t_end": 0.5}, stop_time=2.0)
    n = np.arange(6)  # DefaultExperiment stepSize 0.1: steps end at 0.1 ... 0.5
    np.testing.assert_allclose(res["time"], np.append(n * 0.1, 0.5), rtol=0, atol=1e-12)
    assert res["count"].tolist() == [*n.tolist(), 5]


def test_counter_status_calls(c_fmus):
    messages = []
    s, vrs = initialized(c_fmus["Counter"], messages, {"t_end": 0.3})
    for k in range(3):
        s.doStep(k * 0.1, 0.1)
    assert s.getInteger([vrs["count"]]) == [3]
    assert not s.getBooleanStatus(fmi2Terminated)
    assert status_of(lambda: s.doStep(3 * 0.1, 0.1)) == fmi2Discard
    assert s.getBooleanStatus(fmi2Terminated)
    assert s.getRealStatus(fmi2LastSuccessfulTime) == 3 * 0.1
    assert s.getInteger([vrs["count"]]) == [3]
    assert (fmi2Discard, "t_end = 0.3 reached at t = 0.3: the simulation ends") in messages
    assert status_of(lambda: s.doStep(0.4, 0.1)) == fmi2Error  # no step after the end
    s.terminate()
    s.freeInstance()


def test_feedthrough_copies_every_type(c_fmus):
    s, vrs = initialized(c_fmus["Feedthrough"])
    for k, (r, i, b, text, e) in enumerate([(1.5, -3, True, "hé ∑", 2), (-0.25, 7, False, "", 3)]):
        s.setReal([vrs["real_in"]], [r])
        s.setInteger([vrs["int_in"], vrs["enum_in"]], [i, e])
        s.setBoolean([vrs["bool_in"]], [b])
        s.setString([vrs["string_in"]], [text])
        # direct feedthrough: visible before the step, and after it
        for _ in range(2):
            assert s.getReal([vrs["real_out"]]) == [r]
            assert s.getInteger([vrs["int_out"], vrs["enum_out"]]) == [i, e]
            assert s.getBoolean([vrs["bool_out"]]) == [b]
            assert s.getString([vrs["string_out"]]) == [text.encode()]
            s.doStep(k * 0.1, 0.1)
    s.terminate()
    s.freeInstance()


def test_feedthrough_in_simulate_fmu(c_fmus):
    t = np.array([0.0, 1.0])
    signal_in = np.array(list(zip(t, [0.0, 2.0])), dtype=[("time", float), ("real_in", float)])
    res = fmpy.simulate_fmu(str(c_fmus["Feedthrough"]), input=signal_in,
                            start_values={"int_in": -4, "bool_in": True, "enum_in": 3})
    # fmpy sets the inputs at t_k (interpolated linearly), steps, and records at t_k+1 before
    # it sets the next inputs: a direct-feedthrough output shows the input of one step before
    np.testing.assert_allclose(res["real_out"], 2.0 * np.maximum(res["time"] - 0.1, 0.0), rtol=0, atol=1e-12)
    assert set(res["int_out"]) == {-4} and set(res["enum_out"]) == {3} and all(res["bool_out"])


def oscillator_rk4(h, n, x=1.0, v=0.0, F=0.0, m=1.0, c=0.5, k=4.0):
    """The documented CS integrator, in numpy: one RK4 step per communication step."""
    def f(x, v):
        return np.array([v, (F - c * v - k * x) / m])
    out = [x]
    y = np.array([x, v])
    for _ in range(n):
        k1 = f(*y)
        k2 = f(*(y + h / 2 * k1))
        k3 = f(*(y + h / 2 * k2))
        k4 = f(*(y + h * k3))
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(y[0])
    return np.array(out)


def oscillator_exact(t, x0=1.0, v0=0.0, F=0.0, m=1.0, c=0.5, k=4.0):
    wn, zeta = np.sqrt(k / m), c / (2 * np.sqrt(k * m))
    wd, a = wn * np.sqrt(1 - zeta**2), x0 - F / k
    return F / k + np.exp(-zeta * wn * t) * (a * np.cos(wd * t) + (v0 + zeta * wn * a) / wd * np.sin(wd * t))


@pytest.mark.parametrize("force", [0.0, 1.0])
def test_oscillator_co_simulation_is_rk4_and_near_the_analytic_solution(c_fmus, force):
    res = fmpy.simulate_fmu(str(c_fmus["Oscillator"]), start_values={"F": force})  # 10 s, h = 0.01
    assert len(res) == 1001
    np.testing.assert_allclose(res["x"], oscillator_rk4(0.01, 1000, F=force), rtol=0, atol=1e-12)
    assert np.max(np.abs(res["x"] - oscillator_exact(res["time"], F=force))) < 1e-8  # documented in the .c


def test_oscillator_model_exchange_matches_the_analytic_solution(c_fmus):
    res = fmpy.simulate_fmu(str(c_fmus["Oscillator"]), fmi_type="ModelExchange", relative_tolerance=1e-10,
                            output_interval=0.01, start_values={"F": 1.0, "k": 3.0})
    assert np.max(np.abs(res["x"] - oscillator_exact(res["time"], F=1.0, k=3.0))) < 1e-7


def test_lag_nodeps_and_gain_follow_their_equations(c_fmus):
    kw = dict(stop_time=2.0, output_interval=0.01, step_size=0.01)
    lag = fmpy.simulate_fmu(str(c_fmus["Lag"]), start_values={"u": 3.0, "T": 0.5}, **kw)  # y starts at 1
    np.testing.assert_allclose(lag["y"], 3 - 2 * np.exp(-lag["time"] / 0.5), rtol=0, atol=1e-12)
    nodeps = fmpy.simulate_fmu(str(c_fmus["NoDeps"]), start_values={"u": 3.0, "k": -2.0}, **kw)
    np.testing.assert_allclose(nodeps["y"], 3 * (1 - np.exp(-nodeps["time"])), rtol=0, atol=1e-12)
    assert set(nodeps["z"]) == {-6.0}
    gain = fmpy.simulate_fmu(str(c_fmus["Gain"]), start_values={"u": 1.5}, **kw)
    assert set(gain["y"]) == {-1.5}


def test_crash_and_hang_run_normally_before_their_time(c_fmus):
    for name, par in (("Crash", "t_crash"), ("Hang", "t_hang")):
        res = fmpy.simulate_fmu(str(c_fmus[name]), start_values={par: 5.0})  # stop 1, step 0.1
        np.testing.assert_allclose(res["y"], res["time"], rtol=0, atol=1e-12)
        assert res["time"][-1] == pytest.approx(1.0)


RUN = "import fmpy, sys; fmpy.simulate_fmu(sys.argv[1], start_values={sys.argv[2]: 0.3})"


def test_crash_aborts_the_host_process(c_fmus):
    run = subprocess.run([sys.executable, "-u", "-c", RUN, str(c_fmus["Crash"]), "t_crash"],
                         capture_output=True, text=True, timeout=60)
    assert run.returncode == -signal.SIGABRT, run
    assert "t_crash = 0.3 reached at t = 0.3: calling abort()" in run.stdout


def test_hang_blocks_the_host_process(c_fmus):
    with pytest.raises(subprocess.TimeoutExpired) as e:  # subprocess.run kills the child
        subprocess.run([sys.executable, "-u", "-c", RUN, str(c_fmus["Hang"]), "t_hang"],
                       capture_output=True, text=True, timeout=4)
    out = e.value.stdout.decode() if isinstance(e.value.stdout, bytes) else e.value.stdout
    assert "t_hang = 0.3 reached at t = 0.3: sleeping forever" in (out or "")


# --- FMI plumbing: FMU state, instances, bad calls -------------------------------------------
@pytest.mark.parametrize("name", ["Oscillator", "Counter", "Feedthrough", "Lag"])
def test_fmu_state_get_set_and_serialise(c_fmus, name):
    s, vrs = initialized(c_fmus[name])
    md = read_model_description(str(c_fmus[name]))
    outs = [v for v in md.modelVariables if v.causality == "output" and v.type in ("Real", "Integer")]
    if name == "Lag":
        s.setReal([vrs["u"]], [1.0])

    def run(t0, n=5):
        for k in range(n):
            s.doStep(t0 + k * 0.01, 0.01)
        return [s.getReal([v.valueReference]) if v.type == "Real" else s.getInteger([v.valueReference])
                for v in outs]

    run(0.0)
    state = s.getFMUstate()
    blob = s.serializeFMUstate(state)
    after = run(0.05)
    s.setFMUstate(state)
    assert run(0.05) == after
    restored = s.deSerializeFMUstate(blob)
    s.setFMUstate(restored)
    assert run(0.05) == after
    s.freeFMUstate(state)
    s.freeFMUstate(restored)
    assert status_of(lambda: s.deSerializeFMUstate(blob[:-1])) == fmi2Error
    s.terminate()
    s.freeInstance()


def test_instances_are_independent_and_can_be_made_repeatedly(c_fmus):
    for _ in range(50):
        s = slave(c_fmus["Counter"])
        s.freeInstance()
    a, vrs = initialized(c_fmus["Counter"])
    b, _ = initialized(c_fmus["Counter"])
    for k in range(4):
        a.doStep(k * 0.1, 0.1)
    b.doStep(0.0, 0.1)
    assert a.getInteger([vrs["count"]]) == [4] and b.getInteger([vrs["count"]]) == [1]
    for s in (a, b):
        s.reset()
        s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        assert s.getInteger([vrs["count"]]) == [0]
        s.terminate()
        s.freeInstance()


def test_bad_calls_return_fmi2error_and_log_why(c_fmus):
    messages = []
    s = slave(c_fmus["Gain"], messages)
    assert status_of(lambda: s.doStep(0.0, 0.1)) == fmi2Error  # before initialisation
    assert status_of(lambda: s.setDebugLogging(True, ["noSuchCategory"])) == fmi2Error
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    assert status_of(lambda: s.getReal([99])) == fmi2Error
    assert status_of(lambda: s.setReal([3], [5.0])) == fmi2Error  # k is fixed after initialisation
    assert status_of(lambda: s.setReal([2], [5.0])) == fmi2Error  # y is an output
    assert status_of(lambda: s.doStep(0.0, -0.1)) == fmi2Error
    assert status_of(lambda: s.enterInitializationMode()) == fmi2Error
    assert s.getReal([2]) == [0.0]  # still usable
    s.doStep(0.0, 0.1)
    got = [m for st, m in messages if st == fmi2Error]
    for expected in ("fmi2DoStep: not allowed in Instantiated", "unknown log category 'noSuchCategory'",
                     "fmi2GetReal: variable with value reference 99: unknown value reference",
                     "fmi2SetReal: variable with value reference 3: not settable now",
                     "communicationStepSize > 0", "fmi2EnterInitializationMode: not allowed in Step Mode"):
        assert any(expected in m for m in got), (expected, got)
    s.terminate()
    s.freeInstance()
    messages.clear()
    with pytest.raises(Exception, match="Failed to instantiate"):
        slave(c_fmus["Gain"], messages, cls=FMU2Model)
    with pytest.raises(Exception, match="Failed to instantiate"):
        slave(c_fmus["Gain"], messages, guid="{not-the-guid}")
    assert [m for _, m in messages] == [
        "fmi2Instantiate: this FMU offers no Model Exchange",
        "fmi2Instantiate: GUID '{not-the-guid}' is not this FMU's '{0d6f4c1b-7e2a-4f59-b3c8-9a1e5d2f4b07}'"]


# --- SSP archives -------------------------------------------------------------------------------
def test_make_ssp_writes_a_valid_plain_ssp_that_fmpy_runs(c_fmus, tmp_path):
    ssp = make_ssp(tmp_path / "chain.ssp", {"osc": c_fmus["Oscillator"], "gain": c_fmus["Gain"],
                                            "lag": c_fmus["Lag"]},
                   [("osc.x", "gain.u"), ("gain.y", "lag.u")], {"gain.k": 3.0}, stop=1.0)
    ssd = read_ssd(str(ssp), validate=True)  # fmpy's SSP 1.0 schema
    assert [c.name for c in ssd.system.elements] == ["osc", "gain", "lag"]
    text = zipfile.ZipFile(ssp).read("SystemStructure.ssd").decode()
    assert "org.dobsim.master" not in text and 'stopTime="1.0"' in text
    # fmpy's SSP runner ignores the SSD's parameter bindings (gain keeps k = -1) and is Jacobi:
    # every input sees the output of the previous step, 0 before the first one.
    res = simulate_ssp(str(ssp), stop_time=1.0, step_size=0.01)
    x = oscillator_rk4(0.01, len(res))[1:]
    np.testing.assert_allclose(res["osc.x"], x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(res["gain.y"], -np.append(0.0, x[:-1]), rtol=0, atol=1e-12)


def test_gain_lag_loop_runs_in_fmpys_ssp_runner(c_fmus, tmp_path):
    ssp = make_ssp(tmp_path / "loop.ssp", {"gain": c_fmus["Gain"], "lag": c_fmus["Lag"]},
                   [("lag.y", "gain.u"), ("gain.y", "lag.u")], stop=1.0)
    res = simulate_ssp(str(ssp), stop_time=1.0, step_size=1e-3)
    # by hand, with fmpy's Jacobi semantics: connector values start at 0, lag.y at its start 1
    lag_y, gain_y, y, expected = 0.0, 0.0, 1.0, []
    for _ in range(len(res)):
        gain_u, lag_u = lag_y, gain_y
        y += (lag_u - y) * -np.expm1(-1e-3 / 1.0)
        lag_y, gain_y = y, -1.0 * gain_u
        expected.append(y)
    assert len(res) == 1000
    np.testing.assert_allclose(res["lag.y"], expected, rtol=0, atol=1e-15)
    assert 0 < res["lag.y"][-1] < 0.5  # a decaying, non-trivial loop


def test_make_ssp_types_connectors_and_writes_dobsim_step_only_when_asked(c_fmus, tmp_path):
    ssp = make_ssp(tmp_path / "ft.ssp", {"c": c_fmus["Counter"], "ft": c_fmus["Feedthrough"],
                                         "ft2": c_fmus["Feedthrough"]},
                   [("c.count", "ft.int_in"), ("ft.enum_out", "ft2.enum_in")], {"c.t_end": 0.5}, step=0.1,
                   master="jacobi")
    read_ssd(str(ssp), validate=True)
    text = zipfile.ZipFile(ssp).read("SystemStructure.ssd").decode()
    for snippet in ('<ssc:Integer/>', '<ssc:Boolean/>', '<ssc:String/>', '<ssc:Enumeration name="Colour"/>',
                    '<ssc:Item name="green" value="2"/>', '<ssv:Real value="0.5"/>',
                    'algorithm="jacobi" step="0.1"'):
        assert snippet in text, snippet
    assert text.count("<ssc:Enumeration ") == 3  # ft.enum_out, ft2.enum_in and the definition
    assert sorted(zipfile.ZipFile(ssp).namelist()) == ["SystemStructure.ssd", "resources/Counter.fmu",
                                                       "resources/Feedthrough.fmu"]


def test_make_ssp_names_what_is_wrong(c_fmus, tmp_path):
    comps = {"g": c_fmus["Gain"]}
    # the SSP reader's messages (dobsim.System checks with its rules)
    with pytest.raises(ValueError, match='connection g.y -> g.w: component "g" has no connector "w"'):
        make_ssp(tmp_path / "x.ssp", comps, [("g.y", "g.w")])
    with pytest.raises(ValueError, match='connection h.y -> g.u: no component "h"'):
        make_ssp(tmp_path / "x.ssp", comps, [("h.y", "g.u")])
    with pytest.raises(ValueError, match=r'parameter "g.y": is not a settable parameter \(causality="output"'):
        make_ssp(tmp_path / "x.ssp", comps, parameters={"g.y": 1.0})


# --- stock pythonfmu FMUs ----------------------------------------------------------------------
def test_stock_fmus_are_valid_and_declare_no_dependencies(stock_fmus):
    for fmu in stock_fmus.values():
        assert validate_fmu(str(fmu)) == []
        assert [u.dependencies for u in read_model_description(str(fmu)).outputs] == [None]


def test_stock_plant_and_controller_follow_their_equations(stock_fmus):
    plant = fmpy.simulate_fmu(str(stock_fmus["FirstOrderPlant"]), start_values={"u": 1.0}, stop_time=0.1)
    n = np.arange(len(plant))  # explicit Euler, h = 1 ms, T = 0.5, K = 1
    np.testing.assert_allclose(plant["y"], 1 - (1 - 1e-3 / 0.5) ** n, rtol=0, atol=1e-12)
    ctrl = fmpy.simulate_fmu(str(stock_fmus["PController"]), start_values={"y": 0.25}, stop_time=0.01)
    assert ctrl["u"][0] == 0.0 and set(ctrl["u"][1:]) == {2.0 * (1.0 - 0.25)}


def test_once_refuses_a_second_instance_from_the_same_library(c_fmus):
    md = read_model_description(str(c_fmus["Once"]))
    folder = fmpy.extract(str(c_fmus["Once"]))
    first = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier="Once", instanceName="a")
    first.instantiate()
    second = FMU2Slave(guid=md.guid, unzipDirectory=folder, modelIdentifier="Once", instanceName="b")
    with pytest.raises(Exception, match="Failed to instantiate"):
        second.instantiate()
    first.freeInstance()


@pytest.mark.filterwarnings("ignore:input lag.u is not connected:UserWarning")  # Lag alone, its input unwired
@pytest.mark.parametrize("kernel", ["compiled", "python"])
def test_an_fmu_instantiable_once_per_process_serves_two_components(c_fmus, tmp_path, kernel):
    """Each component loads its own unpacked copy of the FMU's library, so two instances of a
    canBeInstantiatedOnlyOncePerProcess FMU live side by side in one run."""
    from dobsim.orchestrator import simulate
    path = make_ssp(tmp_path / "once.ssp", {"lag": c_fmus["Lag"], "a": c_fmus["Once"], "b": c_fmus["Once"]},
                    [("lag.y", "a.u"), ("a.y", "b.u")], {"a.k": 2.0, "b.k": -3.0}, stop=0.1, step=0.01,
                    master="gauss-seidel")
    r = simulate(path, kernel=kernel)
    assert r.rows == 11 and r["lag.y"][0] == 1.0
    np.testing.assert_array_equal(r["a.y"], 2.0 * r["lag.y"])
    np.testing.assert_array_equal(r["b.y"], -3.0 * r["a.y"])
