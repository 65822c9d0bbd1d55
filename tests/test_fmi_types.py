"""Every FMI 3.0 variable type end to end, FMI 3.0 aliases, and the FMI 2.0 FMU-requested end
(issue 24), on the C test FMUs Feedthrough3 (one input and one output of every FMI 3.0 type, an
<Alias>) and Stair (FMI 2.0, ends itself inside a communication step).

Compared with FMPy's own run of the same FMU (``fmpy.simulate_fmu``, which hosts FMI 3.0
co-simulation) where FMPy records the type, otherwise with the values the FMU was given.
"""
import base64
import csv
import json

import fmpy
import numpy as np
import pytest
from mcap.reader import make_reader

from cfmu.system import make_ssp
from dobsim import simulate
from dobsim.orchestrator import SSPError
from dobsim.orchestrator.check import check_paths

pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")

NUMERIC = ("f32", "f64", "i8", "u8", "i16", "u16", "i32", "u32", "i64", "u64", "bool", "enum")
BIG_I64, BIG_U64 = 9007199254740993, 18000000000000000000  # Feedthrough3's starts: beyond 2**53


@pytest.fixture(scope="module")
def chain(c_fmus3, tmp_path_factory):
    """a -> b, two Feedthrough3 wired output to input for every type; a's inputs bound to values
    a float64 cannot hold (Int64 -2**53 - 3, UInt64 2**64 - 1), Binary and non-ASCII String, and
    b.f64_in fed through a's alias f64_alias."""
    fmu = c_fmus3["Feedthrough3"]
    cons = [(f"a.{n}_out", f"b.{n}_in") for n in NUMERIC + ("str", "bin") if n != "f64"]
    cons.append(("a.f64_alias", "b.f64_in"))
    params = {"a.bin_in": bytes.fromhex("deadbeef00"), "a.i64_in": -9007199254740995, "a.u64_in": 2**64 - 1,
              "a.f64_in": 2.25, "a.enum_in": 3, "a.str_in": "hé, \"quoted\"", "a.i8_in": -128, "a.u32_in": 2**32 - 1}
    return make_ssp(tmp_path_factory.mktemp("types") / "chain.ssp", {"a": fmu, "b": fmu}, cons, params,
                    version="2.0", stop=0.3, step=0.1), params


@pytest.mark.parametrize("kernel", ["python", "compiled"])
def test_every_fmi3_type_crosses_a_connection_exactly(chain, kernel, tmp_path):
    path, params = chain
    res = simulate(path, kernel=kernel, out_dir=tmp_path / "r", keep=True)
    assert len(res.time) == 4
    assert res["b.i64_out"] == [-9007199254740995] * 4  # exact: no float64 round trip
    assert res["b.u64_out"] == [2**64 - 1] * 4
    assert res["b.bin_out"] == [bytes.fromhex("deadbeef00")] * 4
    assert res["b.str_out"] == [params["a.str_in"]] * 4
    assert np.all(res["b.f64_out"] == 2.25) and np.all(res["b.enum_out"] == 3)
    assert np.all(res["b.i8_out"] == -128) and np.all(res["b.u32_out"] == 2**32 - 1)
    # the alias is the variable it aliases: recorded once, under the variable's name
    assert "a.f64_alias" not in res and "a.f64_out" in res

    rows = list(csv.reader(open(tmp_path / "r" / "results.csv")))
    head = rows[0]
    last = dict(zip(head, rows[-1]))
    assert last["b.i64_out"] == "-9007199254740995" and last["b.u64_out"] == "18446744073709551615"
    assert last["b.bin_out"] == "deadbeef00"  # Binary as hex text
    assert last["b.str_out"] == params["a.str_in"]

    with open(tmp_path / "r" / "results.mcap", "rb") as f:
        reader = make_reader(f)
        schemas = {c.topic: json.loads(s.data) for s, c, _ in reader.iter_messages() if c.topic == "/b"}
        f.seek(0)
        msg = [json.loads(m.data) for _, c, m in make_reader(f).iter_messages() if c.topic == "/b"][-1]
    props = schemas["/b"]["properties"]
    assert props["bin_out"] == {"type": "string", "contentEncoding": "base64", "fmiType": "Binary"}
    assert base64.b64decode(msg["bin_out"]) == bytes.fromhex("deadbeef00")
    # a 64-bit integer beyond 2**53 is decimal text (a JSON reader's double would round it)
    assert msg["i64_out"] == "-9007199254740995" and msg["u64_out"] == "18446744073709551615"
    assert msg["i8_out"] == -128 and msg["enum_out"] == 3 and msg["str_out"] == params["a.str_in"]


def test_feedthrough3_alone_equals_fmpy_on_every_numeric_output(c_fmus3, tmp_path):
    fmu = str(c_fmus3["Feedthrough3"])
    ref = fmpy.simulate_fmu(fmu, stop_time=1.0, output_interval=0.1)
    res = simulate(fmu, stop=1.0, step=0.1, out_dir=tmp_path / "r", keep=True)
    assert np.array_equal(res.time, ref["time"])
    for n in NUMERIC:
        got = np.asarray(res[f"Feedthrough3.{n}_out"])
        assert np.array_equal(got, ref[f"{n}_out"].astype(got.dtype)), n
    assert res["Feedthrough3.i64_out"][0] == BIG_I64 == int(ref["i64_out"][0])
    assert res["Feedthrough3.u64_out"][0] == BIG_U64 == int(ref["u64_out"][0])
    assert res["Feedthrough3.bin_out"][0] == bytes.fromhex("00ff10") and res["Feedthrough3.str_out"][0] == "abc"


def test_an_alias_name_sets_and_reads_the_aliased_variable(c_fmus3, tmp_path):
    """FMI 3.0 2.4.7.5: an alias has the value of the variable it belongs to."""
    fmu = c_fmus3["Feedthrough3"]
    path = make_ssp(tmp_path / "alias.ssp", {"a": fmu, "b": fmu}, [("a.f64_alias", "b.f64_in")],
                    {"a.f64_in": -4.5}, version="2.0", stop=0.2, step=0.1)
    res = simulate(path, keep=True)
    assert np.all(res["b.f64_out"] == -4.5)


def test_feedthrough3_passes_check_and_runs(c_fmus3, tmp_path):
    """Failed before: check passed an FMU whose Alias broke the run, and failed Binary as the
    FMU's fault ('smoke run not started: Binary [dynamic-status]')."""
    assert check_paths([c_fmus3["Feedthrough3"]], dynamic=True, strict=True) == []


@pytest.mark.parametrize("kernel", ["python", "compiled"])
def test_fmi2_fmu_requested_end_records_the_last_successful_time(c_fmus, kernel, tmp_path):
    """Stair ends itself at t_end = 9 inside the step 8.8 -> 9.0 (fmi2Discard, fmi2Terminated,
    fmi2LastSuccessfulTime = 9): its outputs at 9 are valid and recorded, as FMPy does (46 rows;
    dobsim gave 45, ending at 8.8)."""
    fmu = str(c_fmus["Stair"])
    ref = fmpy.simulate_fmu(fmu, stop_time=10, output_interval=0.2)
    res = simulate(fmu, stop=10, step=0.2, kernel=kernel, keep=True)
    assert len(res.time) == len(ref) == 46
    assert res.time[-1] == ref["time"][-1] == 9.0 and res["Stair.counter"][-1] == ref["counter"][-1] == 10
    assert np.array_equal(res["Stair.counter"], ref["counter"])
    assert res.meta["ended_by"] == ["Stair", 9.0] or tuple(res.meta["ended_by"]) == ("Stair", 9.0)


@pytest.mark.parametrize("kernel", ["python", "compiled"])
def test_fmi2_end_at_the_steps_start_adds_no_row(c_fmus, kernel):
    """Counter's fmi2Discard at t = t_end has fmi2LastSuccessfulTime = t: the run ends at t
    (FMPy samples t a second time; one row per time here)."""
    res = simulate(str(c_fmus["Counter"]), parameters={"Counter.t_end": 0.5}, kernel=kernel, keep=True)
    assert res.time[-1] == 0.5 and len(set(res.time.tolist())) == len(res.time) == 6


# --- FMI 3.0 Event Mode and early return (Sampler3) -----------------------------------------
def _fmpy_at_grid(ref, times):
    """FMPy's row at each time (the last at a time: after its event iteration, as dobsim records)."""
    last = {round(float(t), 9): row for t, row in zip(ref["time"], ref)}
    return [last[round(float(t), 9)] for t in times]


@pytest.mark.parametrize("event_mode, early_return, held", [
    (False, False, [0, 0, 0, .25, .25, .5, .5, .5, .75, .75, 1]),  # the FMU samples inside its step
    (True, False, [0, 0, 0, .3, .3, .5, .5, .5, .8, .8, 1]),       # sampled in Event Mode at the step's end
    (True, True, [0, 0, 0, .25, .25, .5, .5, .5, .75, .75, 1]),    # returned early at the event, sampled there
])
def test_event_mode_and_early_return_equal_fmpy(c_fmus3, event_mode, early_return, held):
    """FMI 3.0 4.2.3-4.2.5: Sampler3's time events every 0.25 s on a 0.1 s grid, hosted three
    ways, equal fmpy.simulate_fmu(use_event_mode=, early_return_allowed=) at every grid point."""
    fmu = str(c_fmus3["Sampler3"])
    ref = fmpy.simulate_fmu(fmu, stop_time=1.0, output_interval=0.1, use_event_mode=event_mode,
                            early_return_allowed=early_return)
    res = simulate(fmu, stop=1.0, step=0.1, event_mode=event_mode, early_return=early_return, keep=True)
    rows = _fmpy_at_grid(ref, res.time)
    for name in ("x", "held", "samples"):
        assert np.allclose(res[f"Sampler3.{name}"], [r[name] for r in rows], rtol=0, atol=1e-12), name
    assert np.allclose(res["Sampler3.held"], held, rtol=0, atol=1e-12)
    assert "Sampler3.sample" not in res  # the alias of held is not a second column


def test_event_mode_fmu_passes_check_and_the_kernel_names_why_it_steps_in_python(c_fmus3):
    assert check_paths([c_fmus3["Sampler3"]], dynamic=True, strict=True) == []
    res = simulate(str(c_fmus3["Sampler3"]), kernel="compiled", keep=True)
    assert any("Event Mode" in n for n in res.meta.get("notes", [])) or res.meta["kernel"] == "python"


# --- the compiled kernel carries every numeric FMI 3.0 type a double holds ------------------
TYPED = ("f32", "i8", "u8", "i16", "u16", "i32", "u32", "bool", "enum")


@pytest.fixture(scope="module")
def typed_chain(c_fmus3, tmp_path_factory):
    """a -> b, two Typed3, every numeric type wired (f64 through a's alias, with a
    LinearTransformation into b's Float32 input too)."""
    fmu = c_fmus3["Typed3"]
    cons = [(f"a.{n}_out", f"b.{n}_in") for n in TYPED if n != "f32"]
    cons += [("a.f64_alias", "b.f64_in"), ("a.f64_out", "b.f32_in", 2.0, 0.125)]
    params = {"a.f64_in": 0.1, "a.i8_in": -3, "a.u32_in": 2**32 - 1, "a.enum_in": 3, "a.u8_in": 255}
    return make_ssp(tmp_path_factory.mktemp("typed") / "typed.ssp", {"a": fmu, "b": fmu}, cons, params,
                    version="2.0", stop=0.3, step=0.1)


@pytest.mark.parametrize("master", ["jacobi", "gauss-seidel"])
def test_the_compiled_kernel_carries_float32_and_small_integers_bit_for_bit(typed_chain, master):
    runs = [simulate(typed_chain, kernel=k, master=master, keep=True) for k in ("python", "compiled")]
    assert [r.meta["kernel"] for r in runs] == ["python", "compiled"]  # no fallback
    assert np.array_equal(runs[0].data, runs[1].data) and runs[0].names == runs[1].names
    last = runs[1]
    assert last["b.f32_out"][-1] == np.float32(0.1 * 2.0 + 0.125)  # through Float32, as numpy rounds
    assert (last["b.i8_out"][-1], last["b.u8_out"][-1], last["b.u32_out"][-1], last["b.enum_out"][-1]) == (
        -3, 255, 2**32 - 1, 3)


def test_a_float32_output_diverges_alike_in_both_kernels(typed_chain):
    errors = []
    for k in ("python", "compiled"):
        with pytest.raises(Exception) as err:
            simulate(typed_chain, kernel=k, parameters={"a.f32_in": 1e30}, divergence_limit=1e20)
        errors.append(str(err.value))
    assert errors[0] == errors[1] and "a.f32_out" in errors[0] and "exceeds the divergence limit" in errors[0]


@pytest.fixture(scope="module")
def wide_chain(c_fmus3, tmp_path_factory):
    """a -> b -> c, three Numbers3 (every numeric type, Int64 / UInt64 included), every type
    wired; a's 64-bit inputs bound beyond 2**53 (-2**53 - 3, 2**64 - 1), c stepping every 2nd
    macro step (its pending 64-bit outputs cross chunk ends)."""
    fmu = c_fmus3["Numbers3"]
    names = [n for n in NUMERIC]
    cons = [(f"{x}.{n}_out", f"{y}.{n}_in") for x, y in (("a", "b"), ("b", "c")) for n in names]
    params = {"a.i64_in": -9007199254740995, "a.u64_in": 2**64 - 1, "a.i8_in": -3, "a.enum_in": 3}
    return make_ssp(tmp_path_factory.mktemp("wide") / "wide.ssp", {"a": fmu, "b": fmu, "c": fmu}, cons, params,
                    version="2.0", stop=0.5, step=0.1)


@pytest.mark.parametrize("master", ["jacobi", "gauss-seidel"])
def test_the_compiled_kernel_carries_int64_and_uint64_exactly(wide_chain, master, tmp_path):
    """Issue 24 item 1: Int64 / UInt64 on the compiled kernel (its int64 signal vector), equal to
    the Python loop's exact ints in every column, in the Result, the CSV and the MCAP."""
    runs = [simulate(wide_chain, kernel=k, master=master, rates={"c": 2}, out_dir=tmp_path / k, keep=True)
            for k in ("python", "compiled")]
    assert [r.meta["kernel"] for r in runs] == ["python", "compiled"]  # no fallback
    assert runs[0].names == runs[1].names and np.array_equal(runs[0].data, runs[1].data)
    wide = [n for n in runs[0].names if n.endswith(("i64_out", "u64_out"))]
    assert len(wide) == 6 and all(runs[0][n] == runs[1][n] for n in wide)
    py, comp = runs
    assert comp["c.i64_out"][-1] == -9007199254740995 and comp["c.u64_out"][-1] == 2**64 - 1
    assert comp["b.u64_out"][0] == 2**64 - 1 and all(type(v) is int for v in comp["c.u64_out"])
    # recorded alike: CSV exact integers, MCAP JSON integers / decimal text beyond 2**53
    assert (tmp_path / "python" / "results.csv").read_bytes() == (tmp_path / "compiled" / "results.csv").read_bytes()
    msgs = []
    for k in ("python", "compiled"):
        with open(tmp_path / k / "results.mcap", "rb") as f:
            msgs.append([(c.topic, m.log_time, json.loads(m.data)) for _, c, m in make_reader(f).iter_messages()
                         if c.topic in ("/a", "/b", "/c")])
    assert len(msgs[0]) == 18 and msgs[0] == msgs[1] and msgs[1][-1][2]["u64_out"] == "18446744073709551615"
    rows = list(csv.reader(open(tmp_path / "compiled" / "results.csv")))
    assert dict(zip(rows[0], rows[-1]))["c.u64_out"] == "18446744073709551615"


def test_an_int64_output_into_another_type_keeps_the_python_loop(c_fmus3, tmp_path):
    fmu = c_fmus3["Numbers3"]
    path = make_ssp(tmp_path / "mixed.ssp", {"a": fmu, "b": fmu}, [("a.i64_out", "b.f64_in")],
                    {"a.i64_in": 7}, version="2.0", stop=0.2, step=0.1)
    res = simulate(path, kernel="compiled", keep=True)
    assert res.meta["kernel"] == "python" and np.all(res["b.f64_out"] == 7.0)
    assert any("'b': FMI 3.0 Float64 input f64_in fed by another type" in n for n in res.meta["notes"])


# --- FMI 3.0 structural parameters (Integrators3: n sizes u, k and x) ------------------------
@pytest.mark.parametrize("kernel", ["python", "compiled"])
def test_a_structural_parameter_resizes_the_arrays(c_fmus3, kernel):
    """FMI 3.0 2.4.7.4: n, set before initialization, is the size of every array declared with
    <Dimension valueReference="n">: x[i](t) = k[i] u[i] t exactly for u, k held."""
    res = simulate(str(c_fmus3["Integrators3"]), parameters={"Integrators3.n": 4, "Integrators3.k[4]": 3.0},
                   kernel=kernel, stop=1.0, step=0.125, keep=True)
    assert res.meta["kernel"] == kernel
    assert [n for n in res.names] == [f"Integrators3.x[{i}]" for i in (1, 2, 3, 4)] + ["Integrators3.total"]
    assert res.data[-1].tolist() == [1.0, 1.0, 1.0, 3.0, 6.0]
    plain = simulate(str(c_fmus3["Integrators3"]), stop=1.0, step=0.125, keep=True)  # n's start: 2
    assert plain.names == ["Integrators3.x[1]", "Integrators3.x[2]", "Integrators3.total"]


def test_structural_parameters_in_a_system_rewire_and_refuse_by_name(c_fmus3, tmp_path):
    fmu = c_fmus3["Integrators3"]
    path = make_ssp(tmp_path / "int.ssp", {"a": fmu, "b": fmu}, [("a.total", "b.u[2]")], version="2.0",
                    stop=1.0, step=0.1)
    res = simulate(path, parameters={"a.n": 3}, keep=True)
    assert res["a.total"][-1] == pytest.approx(3.0) and "a.x[3]" in res and "b.x[3]" not in res
    with pytest.raises(SSPError, match=r"with b.n = 1 the element b.u\[2\] of connection a.total -> b.u\[2\]"):
        simulate(path, parameters={"b.n": 1})
    with pytest.raises(SSPError, match=r'"a.n": a float value 2.5 for an Integer variable'):
        simulate(path, parameters={"a.n": 2.5})
    with pytest.raises(SSPError, match=r'"a.n": 9 is above its max 8'):  # from the XML: fmpy reads no UInt max
        simulate(path, parameters={"a.n": 9})
    with pytest.raises(SSPError, match=r'has no variable "k\[3\]"'):
        simulate(path, parameters={"a.k[3]": 1.0})  # n is 2


def test_read_results_gives_back_binary_and_exact_64_bit_integers(chain, tmp_path):
    """results.csv (hex, decimal) and results.mcap (base64, JSON integer or decimal text) read back
    as the run's own Result: bytes and Python ints, equal element for element."""
    from dobsim import read_results
    path, _ = chain
    res = simulate(path, out_dir=tmp_path / "r", keep=True)
    for name in ("results.csv", "results.mcap"):
        back = read_results(tmp_path / "r" / name)
        assert back.types == res.types and back.names == res.names, name
        for col in ("b.i64_out", "b.u64_out", "b.bin_out", "b.str_out"):
            assert back[col] == res[col], (name, col)
        assert np.array_equal(back.data, res.data), name
