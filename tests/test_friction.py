"""Issue 22: what a user running their own FMUs trips over, one small test each (tests/cfmu FMUs)."""
from pathlib import Path

import numpy as np
import pytest

from dobsim.cli import main
from dobsim.orchestrator import SimulationError, simulate
from dobsim.orchestrator.system import read_ssd

# an FMU run on its own leaves its inputs unconnected, and says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")
SSP = Path(__file__).resolve().parent.parent / "ssp"


def run_cli(*argv):
    return main(list(map(str, argv)))


# --- divergence limit (item 8) ------------------------------------------------------------
def test_no_divergence_limit_by_default(c_fmus):
    # k = -16: x grows as exp(3.8 t), past 1e8 at t ~ 5 s; a valid run, not a fault
    res = simulate(c_fmus["Oscillator"], parameters={"Oscillator.k": -16.0})
    assert res.rows == 1001 and abs(res["Oscillator.x"][-1]) > 1e8
    with pytest.raises(SimulationError, match=r"Oscillator.x = .* exceeds the divergence limit 1e\+08"):
        simulate(c_fmus["Oscillator"], parameters={"Oscillator.k": -16.0}, divergence_limit=1e8)


def test_cli_divergence_limit(c_fmus, tmp_path, capsys):
    assert run_cli("run", c_fmus["Oscillator"], "--param", "Oscillator.k=-16", "--out", tmp_path / "a", "-q") == 0
    assert run_cli("run", c_fmus["Oscillator"], "--param", "Oscillator.k=-16", "--divergence-limit", "1e8",
                   "--out", tmp_path / "b", "-q") == 1
    assert "exceeds the divergence limit 1e+08" in capsys.readouterr().err


@pytest.mark.parametrize("ssd", sorted(SSP.glob("*/*.ssd")), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_paper_systems_keep_their_divergence_limit(ssd):
    system, _ = read_ssd(ssd)
    assert system.experiment.divergence_limit == (1e3 if ssd.parent.name == "qcm" else 1e8)


# --- --param for every type, initial states, one-FMU names, min/max (item 3) ----------------
def test_param_every_type_end_to_end(c_fmus, tmp_path):
    out = tmp_path / "r"
    given = ["Feedthrough.real_in=2.5", "int_in=-7", "bool_in=true", "string_in=hello, world", "enum_in=blue"]
    assert run_cli("run", c_fmus["Feedthrough"], *[a for g in given for a in ("--param", g)], "--out", out, "-q") == 0
    from dobsim.orchestrator.results import read_csv
    res = read_csv(out / "results.csv")
    last = {n: res[n][-1] for n in res.names}
    assert last == {"Feedthrough.real_out": 2.5, "Feedthrough.int_out": -7, "Feedthrough.bool_out": 1,
                    "Feedthrough.enum_out": 3, "Feedthrough.string_out": "hello, world"}
    # Python: the same conversions, and 0/1 for a Boolean, an Enumeration by value
    res = simulate(c_fmus["Feedthrough"], parameters={"bool_in": 1, "enum_in": 2, "int_in": "3"})
    assert res["Feedthrough.bool_out"][-1] == 1 and res["Feedthrough.enum_out"][-1] == 2
    assert res["Feedthrough.int_out"][-1] == 3


@pytest.mark.parametrize("given, why", [
    ("bool_in=yes", "'yes' is not a Boolean (true, false, 1 or 0)"),
    ("enum_in=purple", "'purple' is not an item of its enumeration (red=1, green=2, blue=3)"),
    ("enum_in=7", "'7' is not an item of its enumeration"),
    ("int_in=1.5", "'1.5' is not an integer (Integer)"),
    ("real_in=abc", "'abc' is not a number (Real)"),
])
def test_param_bad_values_are_one_line(c_fmus, tmp_path, capsys, given, why):
    assert run_cli("run", c_fmus["Feedthrough"], "--param", given, "--out", tmp_path, "-q") == 2
    err = capsys.readouterr().err
    assert why in err and f'parameter "Feedthrough.{given.split("=")[0]}"' in err and err.count("\n") == 1


def test_initial_states_and_the_rule_when_refused(c_fmus):
    import fmpy
    # x (output) and v (local) have initial="exact": settable before initialisation, as in FMPy
    res = simulate(c_fmus["Oscillator"], parameters={"x": 2.0, "Oscillator.v": 1.0})
    ref = fmpy.simulate_fmu(str(c_fmus["Oscillator"]), start_values={"x": 2.0, "v": 1.0}, output_interval=0.01)
    assert res["Oscillator.x"][0] == 2.0
    np.testing.assert_allclose(res["Oscillator.x"], ref["x"], rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match=r'parameter "Oscillator.der\(x\)": is not a settable parameter .*'
                                         r'initial="calculated"\): FMI 2.0 sets a variable before initialisation '
                                         r'only when its initial is "exact" or "approx"'):
        simulate(c_fmus["Oscillator"], parameters={"der(x)": 1.0})


def test_fmi3_initial_state_and_independent(c_fmus3):
    res = simulate(c_fmus3["Lag3"], parameters={"y": 0.5}, stop=0.1)
    assert res["Lag3.y"][0] == 0.5
    with pytest.raises(ValueError, match=r'"Lag3.time": .*the independent variable is the time'):
        simulate(c_fmus3["Lag3"], parameters={"time": 1.0})
    # an FMI 3.0 Boolean parameter from text: Stop3 fails the step that reaches t_end
    with pytest.raises(SimulationError, match=r"fmi3DoStep.* returned fmi3Error"):
        simulate(c_fmus3["Stop3"], parameters={"fail": "true", "t_end": "0.5"})
    assert simulate(c_fmus3["Stop3"], parameters={"fail": "0", "t_end": "0.5"}).meta["ended_by"][0] == "Stop3"


def test_values_outside_min_max_are_refused(c_fmus, c_fmus3, tmp_path, capsys):
    assert run_cli("run", c_fmus["Oscillator"], "--param", "m=0", "--out", tmp_path, "-q") == 2
    assert 'parameter "Oscillator.m": 0.0 is below its min 1e-09' in capsys.readouterr().err
    with pytest.raises(ValueError, match=r'"Lag3.T": -1.0 is below its min 1e-09'):
        simulate(c_fmus3["Lag3"], parameters={"T": -1})


# --- --input and --record (item 4) ------------------------------------------------------------
def _table(path, header, rows):
    path.write_text(",".join(header) + "\n" + "".join(",".join(map(str, r)) + "\n" for r in rows))
    return path


def test_input_matches_fmpy_continuous_with_an_event(c_fmus, tmp_path):
    import fmpy
    from fmpy.util import read_csv as fmpy_csv
    # a ramp, a step at t = 0.3 (two rows with one time) and a hold after the last row
    table = _table(tmp_path / "u.csv", ["time", "Lag.u"], [(0, 0), (0.3, 1), (0.3, 2), (0.62, -1), (0.9, 0.5)])
    assert run_cli("run", c_fmus["Lag"], "--input", table, "--stop", "1.2", "--step", "0.1",
                   "--out", tmp_path / "r", "-q") == 0
    from dobsim.orchestrator.results import read_csv
    res = read_csv(tmp_path / "r" / "results.csv")
    ref = fmpy.simulate_fmu(str(c_fmus["Lag"]), input=fmpy_csv(str(_table(tmp_path / "f.csv", ["time", "u"],
                            [(0, 0), (0.3, 1), (0.3, 2), (0.62, -1), (0.9, 0.5)]))), stop_time=1.2, output_interval=0.1)
    assert res.rows == len(ref) == 13
    np.testing.assert_allclose(res["Lag.y"], ref["y"], rtol=0, atol=1e-12)


def test_input_matches_fmpy_for_discrete_types(c_fmus, tmp_path):
    import fmpy
    header = ["time", "real_in", "int_in", "bool_in", "enum_in"]
    rows = [(0, 0.0, 1, 0, 1), (0.3, 1.0, 5, 1, 3), (0.5, -2.0, -3, 0, 2), (0.8, 4.0, 7, 1, 1)]  # on the 0.1 s grid
    res = simulate(c_fmus["Feedthrough"], input=_table(tmp_path / "in.csv", header, rows), kernel="python")
    signals = np.array(rows, dtype=[("time", float), ("real_in", float), ("int_in", np.int32),
                                    ("bool_in", np.bool_), ("enum_in", np.int32)])
    ref = fmpy.simulate_fmu(str(c_fmus["Feedthrough"]), input=signals, output_interval=0.1,
                            output=["real_out", "int_out", "bool_out", "enum_out"])
    assert res.rows == len(ref)
    for v in ("real", "int", "bool", "enum"):
        np.testing.assert_allclose(res[f"Feedthrough.{v}_out"], ref[f"{v}_out"].astype(float), rtol=0, atol=1e-12)
    assert set(res["Feedthrough.int_out"]) == {1, 5, -3, 7}  # previous value, not interpolated


def test_input_refuses_connected_unknown_and_string_inputs(c_fmus, tmp_path):
    from cfmu.system import make_ssp
    ssp = make_ssp(tmp_path / "loop.ssp", {"gain": c_fmus["Gain"], "lag": c_fmus["Lag"]},
                   [("lag.y", "gain.u"), ("gain.y", "lag.u")], stop=1.0)
    with pytest.raises(ValueError, match=r"column 'lag.u': input lag.u is connected \(gain.y -> lag.u\)"):
        simulate(ssp, input=_table(tmp_path / "a.csv", ["time", "lag.u"], [(0, 1)]), step=0.1)
    with pytest.raises(ValueError, match=r"column 'lag.nope' names no input of the system"):
        simulate(ssp, input=_table(tmp_path / "b.csv", ["time", "lag.nope"], [(0, 1)]), step=0.1)
    with pytest.raises(ValueError, match=r"column 'string_in': String inputs cannot be driven"):
        simulate(c_fmus["Feedthrough"], input=_table(tmp_path / "c.csv", ["time", "string_in"], [(0, 1)]))
    with pytest.raises(ValueError, match=r"expected a header line 'time,"):
        simulate(c_fmus["Lag"], input=_table(tmp_path / "d.csv", ["t", "u"], [(0, 1)]))


def test_record_chooses_columns_locals_and_parameters(c_fmus, tmp_path):
    full = simulate(c_fmus["Oscillator"], stop=1)
    for kernel in ("compiled", "python"):
        res = simulate(c_fmus["Oscillator"], stop=1, record=["x", "Oscillator.v", "Oscillator.[mk]"], kernel=kernel)
        assert res.names == ["Oscillator.x", "Oscillator.v", "Oscillator.m", "Oscillator.k"]
        np.testing.assert_array_equal(res["Oscillator.x"], full["Oscillator.x"])
        assert set(res["Oscillator.k"]) == {4.0} and res["Oscillator.v"][0] == 0 and res["Oscillator.v"][-1] != 0
    assert run_cli("run", c_fmus["Feedthrough"], "--record", "*_out", "--param", "string_in=s",
                   "--out", tmp_path / "r", "-q") == 0
    header = (tmp_path / "r" / "results.csv").read_text().splitlines()[0]
    assert header == "time,Feedthrough.real_out,Feedthrough.int_out,Feedthrough.bool_out,Feedthrough.enum_out," \
                     "Feedthrough.string_out"
    with pytest.raises(ValueError, match=r"--record 'nothing\*' selects no variable"):
        simulate(c_fmus["Oscillator"], record=["nothing*"])


def test_fmi3_input_and_record(c_fmus3):
    sig = np.array([(0, 1., 2., 3.), (0.5, 2., 3., 4.)],
                   dtype=[("time", float), ("Gain3.u[1]", float), ("u[2]", float), ("u[3]", float)])
    res = simulate(c_fmus3["Gain3"], input=sig, record=["y", "Gain3.M"])
    assert res.names == [f"Gain3.y[{i}]" for i in (1, 2, 3)] + [f"Gain3.M[{i},{j}]" for i in (1, 2) for j in (1, 2)]
    u1 = np.interp(np.maximum(res.time - 0.1, 0), [0, 0.5], [1, 2])  # y = k u, read after the step from t - h
    np.testing.assert_allclose(res["Gain3.y[1]"], 2 * u1, rtol=0, atol=1e-12)
    assert list(res.data[-1, 3:]) == [1, 2, 3, 4]


# --- reading results back (item 5) -------------------------------------------------------------
@pytest.mark.parametrize("model, params, record", [
    ("Oscillator", {"x": 2.0}, ()), ("Oscillator", {}, ("v", "Oscillator.k", "x")),
    ("Feedthrough", {"string_in": 'a, "b"', "enum_in": "blue"}, ())])
def test_read_results_of_one_run_three_ways(c_fmus, tmp_path, model, params, record):
    from dobsim import read_results
    from dobsim.orchestrator.campaign.worker import run_case
    # one run writes results.csv and results.mcap (out_dir) and, as a campaign's worker, runs/<id>.parquet
    out = run_case(str(c_fmus[model]), "case1", params, [], {"out_dir": tmp_path / "r", "record": record}, [],
                   str(tmp_path / "c" / "case1"), None)  # written to <parent>/runs/<id>.parquet
    assert out["status"] == "ok", out["message"]
    csv_, mcap, parquet = (read_results(p) for p in (tmp_path / "r" / "results.csv", tmp_path / "r" / "results.mcap",
                                                    tmp_path / "c" / "runs" / "case1.parquet"))
    for other in (mcap, parquet):
        assert other.names == csv_.names and other.units == csv_.units and other.types == csv_.types
        np.testing.assert_array_equal(other.time, csv_.time)
        np.testing.assert_array_equal(other.data, csv_.data)
        assert other.strings == csv_.strings
    frame = mcap.to_pandas()
    assert list(frame.columns) == ["time"] + csv_.names and len(frame) == csv_.rows
    if record:  # a local and a parameter recorded, in the modelDescription's order
        assert csv_.names == ["Oscillator.x", "Oscillator.v", "Oscillator.k"] and csv_.units == ["m", "m/s", "N/m"]
    elif model == "Oscillator":
        assert csv_.units == ["m"] and frame.attrs["units"]["Oscillator.x"] == "m"
    else:
        assert "Feedthrough.string_out" in csv_.names and csv_.types[-2:] == ["Enumeration", "String"]
        assert frame["Feedthrough.string_out"].iloc[-1] == 'a, "b"'


def test_mcap_schemas_carry_units(c_fmus, tmp_path):
    import json

    from mcap.reader import make_reader
    simulate(c_fmus["Oscillator"], out_dir=tmp_path, stop=0.1)
    with open(tmp_path / "results.mcap", "rb") as f:
        schema = json.loads(next(iter(make_reader(f).get_summary().schemas.values())).data)
    assert schema["properties"]["x"] == {"type": "number", "fmiType": "Real", "unit": "m", "description": "[m]"}


def test_plot_reads_every_format_and_overlays(c_fmus, tmp_path, capsys):
    from cfmu.system import make_ssp
    ssp = make_ssp(tmp_path / "chain.ssp", {"osc": c_fmus["Oscillator"], "gain": c_fmus["Gain"]},
                   [("osc.x", "gain.u")], stop=1.0)
    assert run_cli("run", ssp, "--step", "0.01", "--out", tmp_path / "r", "-q") == 0
    for f in ("results.csv", "results.mcap"):
        png = tmp_path / f"{f}.png"
        assert run_cli("plot", tmp_path / "r" / f, "osc.x", "gain.y", "--same-axes", "-o", png) == 0
        assert png.stat().st_size > 0
    (tmp_path / "bad.mcap").write_bytes(b"not mcap")
    assert run_cli("plot", tmp_path / "bad.mcap") == 2
    assert "bad.mcap: not a results.mcap of dobsim" in capsys.readouterr().err
    (tmp_path / "r.txt").write_text("x")
    assert run_cli("plot", tmp_path / "r.txt") == 2
    assert "expected a results.csv, results.mcap or a campaign's runs/<case-id>.parquet" in capsys.readouterr().err


# --- the friction list (item 7) ---------------------------------------------------------------
def test_rerun_replaces_an_earlier_run_in_cli_and_python_alike(c_fmus, tmp_path, capsys):
    out = tmp_path / "r"
    for _ in range(2):  # the same command twice: the second replaces the first's results
        assert run_cli("run", c_fmus["Lag"], "--stop", "0.5", "--out", out, "-q") == 0
    assert simulate(c_fmus["Lag"], stop=0.2, out_dir=out).rows == 201
    assert len((out / "results.csv").read_text().splitlines()) == 202
    (out / "notes.txt").write_text("mine")  # a folder holding other files is not dobsim's to replace
    assert run_cli("run", c_fmus["Lag"], "--stop", "0.5", "--out", out, "-q") == 2
    assert "holds other files than dobsim's results (notes.txt)" in capsys.readouterr().err
    with pytest.raises(ValueError, match=r"holds other files than dobsim's results \(notes.txt\)"):
        simulate(c_fmus["Lag"], stop=0.2, out_dir=out)
    assert (out / "notes.txt").read_text() == "mine"


def test_one_warning_per_array_at_the_callers_line(c_fmus):
    import warnings
    with warnings.catch_warnings(record=True) as said:
        warnings.simplefilter("always")
        simulate(c_fmus["Vector"])  # u[1], u[2], u[3]: one FMI 2.0 vector, one line
    assert [str(w.message) for w in said] == ["input Vector.u (3 elements) is not connected; it keeps its "
                                              "start values 1 2 3"]
    assert said[0].filename == __file__  # this line, not dobsim's


def test_quiet_silences_warnings(c_fmus, tmp_path):
    import warnings
    for quiet, expected in ((False, 1), (True, 0)):
        with warnings.catch_warnings(record=True) as said:
            warnings.simplefilter("always")
            assert run_cli("run", c_fmus["Vector"], "--out", tmp_path / str(quiet), *["-q"] * quiet) == 0
        assert len(said) == expected


def test_stop_time_from_the_fmus_default_experiment(c_fmus, tmp_path):
    from cfmu.system import make_ssp
    ssp = make_ssp(tmp_path / "s.ssp", {"osc": c_fmus["Oscillator"], "v": c_fmus["Vector"]}, [("osc.x", "v.u[1]")])
    with pytest.warns(UserWarning, match=r"different stop times \(osc: 10, v: 1\); using the longest, 10 s"):
        res = simulate(ssp, step=0.1)
    assert res.meta["stop"] == 10 and res.time[-1] == pytest.approx(10)


def _without_default_experiment(fmu, out):
    import re
    import zipfile
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb"\s*<DefaultExperiment[^>]*/>", b"", data)
            dst.writestr(item, data)
    return out


def test_missing_step_message_names_the_fmu_not_an_ssd(c_fmus, tmp_path, capsys):
    fmu = _without_default_experiment(c_fmus["Gain"], tmp_path / "Gain.fmu")
    assert run_cli("run", fmu, "--stop", "1", "--out", tmp_path / "r", "-q") == 2
    err = capsys.readouterr().err
    assert "no communication step: give --step (the FMU declares no DefaultExperiment stepSize)" in err
    assert "SSD" not in err
    assert run_cli("run", fmu, "--step", "0.1", "--out", tmp_path / "r", "-q") == 2
    assert "no stop time: give --stop (no DefaultExperiment stopTime in the FMU)" in capsys.readouterr().err


def test_a_file_that_is_no_system_says_what_was_expected(tmp_path, capsys):
    (tmp_path / "campaign.json").write_text('{"system": "x.ssp"}')
    assert run_cli("run", tmp_path / "campaign.json", "-q") == 2
    err = capsys.readouterr().err
    assert "campaign.json: not a system: expected an .ssp archive, an .ssd file (SSP XML) or an .fmu" in err
    assert "XML" not in err.replace("(SSP XML)", "")


def test_missing_ssv_lists_the_archives_parameter_sets(c_fmus, tmp_path, capsys):
    import zipfile

    from cfmu.system import make_ssp
    from dobsim.ssp._writer import write_ssv
    ssp = make_ssp(tmp_path / "s.ssp", {"lag": c_fmus["Lag"]}, stop=1.0, step=0.1)
    for name in ("slow", "fast"):
        write_ssv(tmp_path / f"{name}.ssv", name, {"lag.T": 2.0})
        with zipfile.ZipFile(ssp, "a") as z:
            z.write(tmp_path / f"{name}.ssv", f"resources/{name}.ssv")
    assert run_cli("run", ssp, "--ssv", "resources/slow.ssv", "--out", tmp_path / "r", "-q") == 0
    assert run_cli("run", ssp, "--ssv", "resources/nope.ssv", "--out", tmp_path / "r", "-q") == 2
    assert "--ssv resources/nope.ssv: no such parameter set; the system has resources/fast.ssv, " \
           "resources/slow.ssv" in capsys.readouterr().err


def test_help_is_plain_text_and_exits_0(capsys):
    with pytest.raises(SystemExit) as done:
        run_cli("--help")
    text = capsys.readouterr().out
    assert done.value.code == 0 and "``" not in text
    assert text.count("The dobsim command line: a thin shell over the Python API.") == 1
    for cmd, listed in (("synth", "liu2024"), ("reproduce", "liu2024, flexjoint, qcm, oadp"),
                        ("check", "{text,json,junit,github}")):
        try:
            code = run_cli(cmd, "--help")
        except SystemExit as exit_:
            code = exit_.code
        text = capsys.readouterr().out
        assert code in (0, None) and listed in text and "``" not in text, cmd


def test_sweep_names_the_option_of_a_bad_design_parameter(c_fmus, tmp_path, capsys):
    pytest.importorskip("distributed")
    assert run_cli("sweep", c_fmus["Lag"], "--grid", "Lag.Tx=1,2", "--out", tmp_path, "-q") == 2
    err = capsys.readouterr().err
    assert 'error: --grid: parameter "Lag.Tx": component "Lag" has no variable "Tx"' in err
