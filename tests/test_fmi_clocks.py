"""FMI 3.0 clocks in co-simulation (issue 24), on the C test FMU Clocked3 (tests/cfmu/models3).

FMPy 0.3 does not host co-simulation clocks (``fmpy.simulate_fmu`` never activates an input clock,
see the first test), so the expected values come from the standard's text, FMI 3.0 2.2.8
"Clocks": a periodic clock with a constant interval ticks at t_i = startTime + shiftDecimal +
i * intervalDecimal (i = 0, 1, ...); the importer activates an input clock with fmi3SetClock in
Event Mode, where the FMU evaluates the clock's partition; the FMU activates a triggered output
clock, which the importer reads with fmi3GetClock and hands on (here, over an SSP connection
between Clock connectors) to the input clocks it drives at the same time instant; a clocked
variable keeps the value of its clock's last tick in between.
"""
import numpy as np
import pytest

from cfmu.system import make_ssp
from dobsim import simulate
from dobsim.orchestrator import SSPError
from dobsim.orchestrator.check import check_paths
from test_fmi_features import variant

pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")

INTERVAL, SHIFT, EVERY = 0.2, 0.1, 3  # Clocked3.xml: tick's intervalDecimal and shiftDecimal; every


def ticks_until(t, shift=SHIFT, interval=INTERVAL):
    """How many times a periodic clock has ticked at or before t (FMI 3.0 2.2.8)."""
    return np.where(t >= shift - 1e-9, np.floor((t - shift) / interval + 1e-9) + 1, 0)


def test_the_c_fmu_serves_its_clocks_as_the_standard_says(c_fmus3):
    """Clocked3 at the FMI call level: fmi3SetClock only in Event Mode, which runs the clocked
    partition; an output clock reads active from fmi3GetClock once; a constant clock reports its
    interval (qualifier fmi3IntervalUnchanged) and shift, a triggered one has no interval."""
    import ctypes

    import fmpy
    from fmpy.fmi3 import FMU3Slave, fmi3IntervalQualifier
    from fmpy.model_description import read_model_description
    fmu = str(c_fmus3["Clocked3"])
    md, log = read_model_description(fmu), []
    vr = {v.name: v.valueReference for v in md.modelVariables}
    s = FMU3Slave(guid=md.guid, unzipDirectory=fmpy.extract(fmu), modelIdentifier="Clocked3", instanceName="c")
    s.instantiate(eventModeUsed=True, logMessage=lambda env, status, cat, msg: log.append(msg.decode()))
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()  # with eventModeUsed: into Event Mode
    for _ in range(EVERY):
        s.setClock([vr["tick"]], [True])
        s.updateDiscreteStates()
    assert s.getInt32([vr["count"], vr["batches"]]) == [3, 1]
    assert s.getClock([vr["every3"]]) == [False]  # fmi3UpdateDiscreteStates deactivated it
    s.setClock([vr["tick"]], [True]), s.setClock([vr["tick"]], [True])  # active already: one tick
    s.setClock([vr["tick"]], [False]), s.setClock([vr["tick"]], [True])
    assert s.getInt32([vr["count"]]) == [5]
    s.setClock([vr["tick"]], [False]), s.setClock([vr["tick"]], [True])
    assert s.getClock([vr["every3"]]) == [True] and s.getClock([vr["every3"]]) == [False]  # read once
    interval, qualifier, shift = (ctypes.c_double * 1)(), (fmi3IntervalQualifier * 1)(), (ctypes.c_double * 1)()
    refs = (ctypes.c_uint * 1)(vr["tick"])
    s.fmi3GetIntervalDecimal(s.component, refs, 1, interval, qualifier)
    s.fmi3GetShiftDecimal(s.component, refs, 1, shift)
    assert (interval[0], qualifier[0], shift[0]) == (INTERVAL, 1, SHIFT)  # 1: fmi3IntervalUnchanged
    with pytest.raises(Exception):
        s.fmi3GetIntervalDecimal(s.component, (ctypes.c_uint * 1)(vr["trigger"]), 1, interval, qualifier)
    s.enterStepMode()
    with pytest.raises(Exception):
        s.setClock([vr["tick"]], [True])
    assert "fmi3SetClock: not allowed in Step Mode" in log[-1]
    s.terminate()
    s.freeInstance()


def test_fmpy_does_not_host_clocks(c_fmus3):
    import fmpy
    res = fmpy.simulate_fmu(str(c_fmus3["Clocked3"]), stop_time=1.0, output_interval=0.1)
    assert res["count"].max() == 0  # never ticks: hence the standard's text as the reference


def test_a_periodic_input_clock_ticks_at_shift_plus_multiples_of_its_interval(c_fmus3):
    """tick (interval 0.2 s, shift 0.1 s) counts and samples u = 2 at 0.1, 0.3, ...; the triggered
    output clock every3 fires at every third tick and sets batches = count / 3; between ticks
    each clocked output keeps its last tick's value. Step 0.1 s: the ticks are communication points."""
    res = simulate(str(c_fmus3["Clocked3"]), stop=2.0, step=0.1, parameters={"Clocked3.u": 2.0}, keep=True)
    expected = ticks_until(res.time)
    assert expected[-1] == 10 and res.meta["kernel"] == "python"
    np.testing.assert_array_equal(res["Clocked3.count"], expected)
    np.testing.assert_array_equal(res["Clocked3.sum"], 2.0 * expected)
    np.testing.assert_array_equal(res["Clocked3.batches"], expected // EVERY)
    np.testing.assert_array_equal(res["Clocked3.triggered"], 0)  # its input clock is not connected


def test_a_clock_with_shift_zero_ticks_at_the_start_time(c_fmus3, tmp_path):
    fmu = variant(c_fmus3["Clocked3"], tmp_path / "Clocked3.fmu",
                  lambda x: x.replace('shiftDecimal="0.1"', 'shiftDecimal="0"'))
    res = simulate(str(fmu), stop=1.0, step=0.1, keep=True)
    np.testing.assert_array_equal(res["Clocked3.count"], ticks_until(res.time, shift=0.0))
    assert res["Clocked3.count"][0] == 1  # t = 0 is t_0


def clock_chain(tmp_path, c_fmus3, **kw):
    fmu = c_fmus3["Clocked3"]
    return make_ssp(tmp_path / "chain.ssp", {"a": fmu, "b": fmu}, [("a.every3", "b.trigger"), ("a.sum", "b.u")],
                    stop=2.0, **kw)


@pytest.mark.parametrize("master", ["jacobi", "gauss-seidel"])
def test_a_triggered_output_clock_drives_the_input_clock_of_another_component(c_fmus3, tmp_path, master):
    """a.every3 -> b.trigger: b's triggered input clock ticks in the same instant as a's output
    clock, so b.triggered equals a.batches on every row; a.sum -> b.u is an ordinary signal, seen
    by b from the next step on (b samples the a.sum of the previous communication point)."""
    res = simulate(str(clock_chain(tmp_path, c_fmus3)), step=0.1, master=master, keep=True)
    n = ticks_until(res.time)
    np.testing.assert_array_equal(res["a.batches"], n // EVERY)
    np.testing.assert_array_equal(res["b.triggered"], res["a.batches"])
    assert res["b.triggered"][-1] == 3
    # b.sum: at its k-th tick b.u is a.sum one step (0.1 s) before, i.e. k - 1
    np.testing.assert_array_equal(res["b.sum"], n * (n - 1) / 2)


def test_an_output_clock_raised_in_do_step_drives_another_component(c_fmus3, tmp_path):
    """a.alarm is raised by a's doStep (eventHandlingNeeded) at the end of every 4th step: the
    Event Mode it asks for reads the output clock, and b.trigger ticks at that communication point."""
    fmu = c_fmus3["Clocked3"]
    ssp = make_ssp(tmp_path / "alarm.ssp", {"a": fmu, "b": fmu}, [("a.alarm", "b.trigger")], stop=2.0)
    res = simulate(str(ssp), step=0.1, keep=True)
    k = np.round(res.time / 0.1)
    np.testing.assert_array_equal(res["a.alarms"], k // 4)
    np.testing.assert_array_equal(res["b.triggered"], res["a.alarms"])
    assert res["b.triggered"][-1] == 5


def test_a_run_resumed_from_a_snapshot_at_a_tick_continues_the_clocks(c_fmus3, tmp_path):
    ssp = clock_chain(tmp_path, c_fmus3)
    full = simulate(str(ssp), step=0.1, keep=True)
    first = simulate(str(ssp), step=0.1, keep=True, save_state_at=0.9)  # 0.9: a tick of tick
    rest = simulate(str(ssp), step=0.1, keep=True, resume_from=first.snapshot)
    assert rest.time[0] == pytest.approx(0.9) and len(rest.time) == 12
    for name in ("a.count", "a.batches", "a.alarms", "b.triggered", "b.sum"):
        np.testing.assert_array_equal(rest[name], full[name][9:], err_msg=name)


def test_check_and_run_agree_on_a_clocked_system(c_fmus3, tmp_path, capsys):
    from dobsim.cli import main
    ssp = clock_chain(tmp_path, c_fmus3)
    assert check_paths([c_fmus3["Clocked3"], ssp]) == []
    assert main(["check", str(ssp)]) == 0, capsys.readouterr().out
    assert main(["run", str(ssp), "--out", str(tmp_path / "out"), "-q"]) == 0, capsys.readouterr().err
    assert (tmp_path / "out" / "results.csv").read_text().splitlines()[0].split(",")[1:] == [
        f"{c}.{v}" for c in "ab" for v in ("count", "sum", "batches", "triggered", "alarms")]  # a Clock is no column


def test_a_periodic_clock_off_the_communication_grid_is_refused_in_one_line(c_fmus3, tmp_path):
    with pytest.raises(SSPError) as err:
        simulate(str(c_fmus3["Clocked3"]), stop=0.9, step=0.15, keep=True)
    message = str(err.value)
    assert "\n" not in message and "'Clocked3'" in message and '"tick"' in message and "0.15" in message
    # off the grid of the FMU's own default step (0.1 s): check warns as run refuses
    fmu = variant(c_fmus3["Clocked3"], tmp_path / "Off.fmu",
                  lambda x: x.replace('intervalDecimal="0.2"', 'intervalDecimal="0.25"'))
    assert [(p.rule, p.severity, p.element) for p in check_paths([fmu])] == [
        ("unsupported-feature", "warning", 'Clock "tick"')]
    with pytest.raises(SSPError, match='"tick" .intervalDecimal 0.25 s'):
        simulate(str(fmu), keep=True)


def test_clocks_dobsim_does_not_host_are_refused_by_name(c_fmus3, tmp_path):
    fmu = variant(c_fmus3["Clocked3"], tmp_path / "Countdown.fmu", lambda x: x.replace(
        'name="trigger" valueReference="3" causality="input" variability="discrete" intervalVariability="triggered"',
        'name="trigger" valueReference="3" causality="input" variability="discrete" intervalVariability="countdown"'))
    assert [(p.rule, '"trigger"' in p.message and "countdown" in p.message) for p in check_paths([fmu])] == [
        ("unsupported-feature", True)]
    with pytest.raises(SSPError, match='"trigger".*countdown'):
        simulate(str(fmu), stop=1.0, step=0.1, keep=True)
    no_events = variant(c_fmus3["Clocked3"], tmp_path / "NoEvents.fmu",
                        lambda x: x.replace('hasEventMode="true"', 'hasEventMode="false"'))
    with pytest.raises(SSPError, match='hasEventMode is false.*"tick", "every3", "trigger"'):
        simulate(str(no_events), stop=1.0, step=0.1, keep=True)
    with pytest.raises(SSPError, match="clocks need Event Mode, which this run declines"):
        simulate(str(c_fmus3["Clocked3"]), stop=1.0, step=0.1, keep=True, event_mode=False)
    with pytest.raises(SSPError, match='"Clocked3.tick": is a Clock: FMI 3.0 activates it in Event Mode'):
        simulate(str(c_fmus3["Clocked3"]), stop=1.0, step=0.1, keep=True, parameters={"Clocked3.tick": 1})
    with pytest.raises(SSPError, match="Clocked3.tick is an input Clock, which a table cannot drive"):
        simulate(str(c_fmus3["Clocked3"]), stop=1.0, step=0.1, keep=True,
                 input=np.array([(0.0, 1.0), (1.0, 0.0)], dtype=[("time", float), ("Clocked3.tick", float)]))


def test_a_loop_of_clock_connections_is_refused(c_fmus3, tmp_path):
    fmu = c_fmus3["Clocked3"]
    ssp = make_ssp(tmp_path / "loop.ssp", {"a": fmu, "b": fmu}, [("a.every3", "b.trigger"), ("b.every3", "a.trigger")],
                   stop=1.0)
    with pytest.raises(SSPError, match="loop of clock connections between components a, b"):
        simulate(str(ssp), step=0.1, keep=True)
    assert [(p.rule, p.severity) for p in check_paths([ssp]) if "loop of clock connections" in p.message] == [
        ("unsupported-feature", "warning")]  # check agrees: a warning where run refuses
    off = make_ssp(tmp_path / "off.ssp", {"a": fmu}, stop=0.9, step=0.15)
    assert [(p.rule, p.severity) for p in check_paths([off]) if '"tick"' in p.message and "0.15" in p.message] == [
        ("unsupported-feature", "warning")]
