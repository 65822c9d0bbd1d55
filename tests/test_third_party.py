"""Ordinary, valid FMUs that dobsim did not build run and pass `dobsim check` (issue: any valid
FMI 2.0 co-simulation FMU runs): C FMUs from tests/cfmu, stock pythonfmu FMUs from
tests/stockfmu, in plain SSP 1.0 archives written the way another tool would (no dobsim
annotation unless asked)."""
import csv
import json
import re
import subprocess
import sys
import zipfile

import fmpy
import numpy as np
import pytest
from mcap.reader import make_reader

from cfmu.system import make_ssp
from dobsim.orchestrator import SSPError, simulate
from dobsim.orchestrator.check import check_paths

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")

VALID = ("Counter", "Feedthrough", "Oscillator", "NoDeps", "Gain", "Lag")


def dobsim(*args):
    return subprocess.run([sys.executable, "-m", "dobsim", *map(str, args)],
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("name", VALID)
def test_check_gives_no_message_on_a_valid_third_party_fmu(c_fmus, name):
    assert check_paths([c_fmus[name]]) == []


def test_check_strict_names_the_missing_descriptions(c_fmus):
    strict = check_paths([c_fmus["Oscillator"]], dynamic=False, strict=True)
    assert {p.rule for p in strict} == {"description"}
    assert any('variable "der(x)"' in p.element for p in strict)
    assert any(p.element == "fmiModelDescription" for p in strict)


def test_check_gives_no_message_on_stock_pythonfmu_fmus_and_exits_0(stock_fmus):
    proc = dobsim("check", *stock_fmus.values())
    assert proc.returncode == 0 and proc.stdout == "" and proc.stderr == "", proc.stdout + proc.stderr


@pytest.mark.parametrize("name,start", [("Counter", {"t_end": 0.5}), ("Oscillator", {"F": 1.0}),
                                        ("Lag", {}), ("NoDeps", {"u": 1.5}), ("Feedthrough", {"real_in": 2.0})])
def test_a_single_fmu_gives_what_fmpy_simulate_fmu_gives(c_fmus, tmp_path, name, start):
    fmu = c_fmus[name]
    md = fmpy.read_model_description(str(fmu))
    h, stop = float(md.defaultExperiment.stepSize), 1.0
    theirs = fmpy.simulate_fmu(str(fmu), start_values=start, stop_time=stop, step_size=h, output_interval=h)
    ssp = make_ssp(tmp_path / f"{name}.ssp", {"m": fmu}, parameters={f"m.{k}": v for k, v in start.items()},
                   stop=stop)
    ours = simulate(ssp)  # step: the FMU's DefaultExperiment
    assert ours.meta["step"] == float(h)
    alone = simulate(fmu, parameters={f"{name}.{k}": v for k, v in start.items()}, stop=stop)
    assert alone.meta["step"] == float(h) and np.array_equal(alone.time, ours.time)
    assert alone.names == [n.replace("m.", f"{name}.", 1) for n in ours.names]
    assert all(np.array_equal(alone[n], ours[m], equal_nan=True) if n not in alone.strings else alone[n] == ours[m]
               for n, m in zip(alone.names, ours.names))
    if name == "Counter":  # fmpy repeats the last row at fmi2LastSuccessfulTime; dobsim does not
        assert ours.meta["ended_by"] == ["m", pytest.approx(0.5)]
        theirs = theirs[:-1]
    assert ours.rows == len(theirs)
    np.testing.assert_allclose(ours.time, theirs["time"], rtol=0, atol=1e-12)
    for v in md.modelVariables:
        if v.causality == "output" and v.type != "String":
            np.testing.assert_allclose(ours[f"m.{v.name}"], np.asarray(theirs[v.name], dtype=float),
                                       rtol=0, atol=1e-12, err_msg=v.name)


def test_dobsim_run_takes_an_fmu_with_its_default_experiment(c_fmus, tmp_path):
    proc = dobsim("run", c_fmus["Lag"], "--param", "Lag.T=0.5", "--out", tmp_path / "o", "-q")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("Lag: gauss-seidel, step 0.001 s, t = 0 .. 10 s, 10001 rows")
    rows = list(csv.reader(open(tmp_path / "o" / "results.csv")))
    assert rows[0] == ["time", "Lag.y"] and float(rows[-1][1]) == pytest.approx(np.exp(-10 / 0.5), rel=1e-9)


def test_an_fmu_without_a_binary_for_this_platform_says_which_it_has(c_fmus, tmp_path):
    win = tmp_path / "LagWin.fmu"
    with zipfile.ZipFile(c_fmus["Lag"]) as src, zipfile.ZipFile(win, "w") as dst:
        for item in src.infolist():
            dst.writestr(item.filename.replace("binaries/linux64/Lag.so", "binaries/win64/Lag.dll"),
                         src.read(item.filename))
    proc = dobsim("run", win, "--out", tmp_path / "o", "-q")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.splitlines()[-1] == (f"error: component 'LagWin': cannot load the binary of {win}: no "
                                            "binaries/linux64/Lag.so for this platform; the FMU has binaries for win64")


def test_counter_ends_the_run_normally_with_its_last_row(c_fmus, tmp_path):
    ssp = make_ssp(tmp_path / "counter.ssp", {"counter": c_fmus["Counter"]}, parameters={"counter.t_end": 0.5},
                   stop=2.0)
    proc = dobsim("run", ssp, "--out", tmp_path / "out", "-q")
    assert proc.returncode == 0, proc.stderr
    assert "component counter ended the simulation at t=0.5" in proc.stdout
    rows = list(csv.reader(open(tmp_path / "out" / "results.csv")))
    assert rows[0] == ["time", "counter.count"]
    assert [float(r[0]) for r in rows[1:]] == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.4, 0.5])
    assert [r[1] for r in rows[1:]] == ["0", "1", "2", "3", "4", "5"]
    with open(tmp_path / "out" / "results.mcap", "rb") as f:
        msgs = [json.loads(m.data) for _, _, m in make_reader(f).iter_messages()]
    assert [m["count"] for m in msgs] == [0, 1, 2, 3, 4, 5] and all(isinstance(m["count"], int) for m in msgs)


def every_type_chain(c_fmus, tmp_path, **kw):
    """Feedthrough a (inputs bound) -> Feedthrough b, every type; a Counter drives a Real input."""
    types = ("real", "int", "bool", "string", "enum")
    return make_ssp(tmp_path / "chain.ssp", {"a": c_fmus["Feedthrough"], "b": c_fmus["Feedthrough"],
                                             "counter": c_fmus["Counter"], "lag": c_fmus["Lag"]},
                    [(f"a.{t}_out", f"b.{t}_in") for t in types] + [("counter.count", "lag.u")],
                    {"a.real_in": 2.5, "a.int_in": -7, "a.bool_in": True, "a.string_in": "hello, world",
                     "a.enum_in": 3, "counter.t_end": 10.0}, stop=0.5, **kw)


@pytest.mark.parametrize("master", ["jacobi", "gauss-seidel"])
def test_every_type_crosses_connections_and_is_recorded(c_fmus, tmp_path, master):
    ssp = every_type_chain(c_fmus, tmp_path)
    res = simulate(ssp, master=master, step=0.1, out_dir=tmp_path / master)
    assert res.meta["notes"] and "an Integer output drives a Real input" in res.meta["notes"][0]
    k = 1 if master == "jacobi" else 0  # Jacobi: b sees a's outputs one step later
    assert set(res["b.real_out"][k:]) == {2.5} and set(res["b.int_out"][k:]) == {-7}
    assert set(res["b.bool_out"][k:]) == {1.0} and set(res["b.enum_out"][k:]) == {3}
    assert res["b.string_out"][k:] == ["hello, world"] * (res.rows - k)
    np.testing.assert_array_equal(res["counter.count"], np.arange(6))
    rows = list(csv.DictReader(open(tmp_path / master / "results.csv")))
    assert rows[-1]["b.string_out"] == "hello, world" and rows[-1]["b.bool_out"] == "1"
    with open(tmp_path / master / "results.mcap", "rb") as f:
        last = {}
        for _, ch, m in make_reader(f).iter_messages():
            last[ch.topic] = json.loads(m.data)
    assert last["/b"]["bool_out"] is True and last["/b"]["string_out"] == "hello, world"
    assert last["/b"]["int_out"] == -7 and last["/b"]["real_out"] == 2.5


def test_a_real_output_cannot_drive_an_integer_input(c_fmus, tmp_path):
    comps = {"a": c_fmus["Feedthrough"], "b": c_fmus["Feedthrough"]}
    with pytest.raises(SSPError, match=r"a Real output cannot drive an Integer input \[ssp-connection-type\]"):
        make_ssp(tmp_path / "bad.ssp", comps, [("a.real_out", "b.int_in")], stop=1.0)  # dobsim.System refuses it
    ssp = make_ssp(tmp_path / "bad.ssp", comps, [("a.real_out", "b.int_in")], stop=1.0, checked=False)
    with pytest.raises(SSPError, match=r"connection a.real_out -> b.int_in .*a Real output cannot drive an "
                                       r"Integer input \[ssp-connection-type\]"):
        simulate(ssp)
    assert [p.rule for p in check_paths([ssp], dynamic=False)] == ["ssp-connection-type"]


@pytest.mark.parametrize("master", ["jacobi", "gauss-seidel"])
def test_c_fmus_in_a_closed_loop_with_dobsim_fmus(example_built, c_fmus, tmp_path, master):
    # a mass-spring-damper (dobsim) under proportional feedback F = k x from the C Gain
    ssp = make_ssp(tmp_path / "loop.ssp", {"plant": example_built / "fmus" / "MassSpringDamper.fmu",
                                           "gain": c_fmus["Gain"]},
                   [("plant.x", "gain.u"), ("gain.y", "plant.F")],
                   {"plant.m": 1.0, "plant.c": 0.0, "plant.k": 1.0, "plant.x0": 1.0, "gain.k": -3.0}, stop=2.0)
    res = simulate(ssp, master=master, step=1e-3)
    # m x'' = -(k + 3) x: x = cos(2 t), to first order in h
    assert np.max(np.abs(res["plant.x"] - np.cos(2.0 * res.time))) < 1e-2
    np.testing.assert_allclose(res["gain.y"][1:], -3.0 * res["plant.x"][1 if master == "gauss-seidel" else 0:
                                                                         None if master == "gauss-seidel" else -1])


def test_stock_pythonfmu_loop_without_dependencies(stock_fmus, tmp_path):
    ssp = make_ssp(tmp_path / "stock.ssp", {"plant": stock_fmus["FirstOrderPlant"],
                                            "ctrl": stock_fmus["PController"]},
                   [("plant.y", "ctrl.y"), ("ctrl.u", "plant.u")], stop=1.0)
    ok = dobsim("run", ssp, "--master", "jacobi", "--step", "0.01", "--out", tmp_path / "j", "-q")
    assert ok.returncode == 0, ok.stderr
    gs = dobsim("run", ssp, "--master", "gauss-seidel", "--step", "0.01", "--out", tmp_path / "g", "-q")
    assert gs.returncode == 2
    assert gs.stderr.strip().splitlines() == [
        "error: algebraic loop between components plant, ctrl: direct feedthrough along ctrl.u -> plant.u; "
        "plant.y -> ctrl.y. Gauss-Seidel cannot order it; give --order or use Jacobi"]
    assert dobsim("run", ssp, "--order", "plant,ctrl", "--step", "0.01", "--out", tmp_path / "o", "-q").returncode == 0


def test_step_comes_from_the_fmus_when_the_ssp_has_none(c_fmus, stock_fmus, tmp_path):
    loop = make_ssp(tmp_path / "gl.ssp", {"gain": c_fmus["Gain"], "lag": c_fmus["Lag"]},
                    [("lag.y", "gain.u"), ("gain.y", "lag.u")], stop=0.01)
    assert simulate(loop).meta["step"] == 1e-3
    mixed = make_ssp(tmp_path / "mixed.ssp", {"counter": c_fmus["Counter"], "lag": c_fmus["Lag"]},
                     [("counter.count", "lag.u")], stop=0.2)
    with pytest.warns(UserWarning, match=r"the FMUs declare different steps \(counter: 0.1, lag: 0.001\); "
                                         r"using the smallest, 0.001 s"):
        assert simulate(mixed).meta["step"] == 1e-3
    bare = tmp_path / "Bare.fmu"  # the stock plant without a DefaultExperiment
    with zipfile.ZipFile(stock_fmus["FirstOrderPlant"]) as zin, zipfile.ZipFile(bare, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb"<DefaultExperiment[^>]*/>", b"", data)
            zout.writestr(item, data)
    stock = make_ssp(tmp_path / "stock.ssp", {"plant": bare}, stop=1.0)
    proc = dobsim("run", stock, "-q", "--out", tmp_path / "s")
    assert proc.returncode == 2 and proc.stderr.startswith("error: ") and len(proc.stderr.splitlines()) == 1
    assert "no communication step: give --step" in proc.stderr


def test_conventions_are_cli_options(c_fmus, tmp_path):
    ssp = make_ssp(tmp_path / "gl.ssp", {"gain": c_fmus["Gain"], "lag": c_fmus["Lag"]},
                   [("lag.y", "gain.u"), ("gain.y", "lag.u")], {"gain.k": -3.0}, stop=0.01)
    for conv in ("dobsim", "fmpy", "libcosim"):
        proc = dobsim("run", ssp, "--convention", conv, "--out", tmp_path / conv, "-q")
        assert proc.returncode == 0, proc.stderr
    fm = list(csv.DictReader(open(tmp_path / "fmpy" / "results.csv")))
    own = list(csv.DictReader(open(tmp_path / "dobsim" / "results.csv")))
    assert own[0]["gain.y"] == "-3.0"   # bindings applied, outputs exchanged at initialisation
    assert fm[0]["gain.y"] == "-0.0"    # FMPy: no bindings (k = -1 by default), no initial exchange
    assert fm[2]["gain.y"] != own[2]["gain.y"]
