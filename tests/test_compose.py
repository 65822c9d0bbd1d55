"""dobsim.System (orchestrator/compose/) and ``dobsim compose`` / ``dobsim info``: systems of
third-party-style C FMUs composed without XML, checked at the call with the reader's rules,
run, and compared with FMPy's own run of each FMU."""
import json
import re
import zipfile

import fmpy
import numpy as np
import pytest

from dobsim import System
from dobsim.cli import main
from dobsim.errors import CompositionError
from dobsim.orchestrator import sspwriter as W
from dobsim.orchestrator.problems import errors
from dobsim.orchestrator.system import open_system

pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")
H, STOP = 0.01, 1.0


def chain(c_fmus):
    """lag1 (open input: decays from 1) -> gain (k = -2) -> lag2, Jacobi (FMPy's timing)."""
    s = System("chain")
    s.add("lag1", c_fmus["Lag"], parameters={"T": 0.5})
    s.add("gain", c_fmus["Gain"], parameters={"k": -2.0})
    s.add("lag2", c_fmus["Lag"], parameters={"T": 0.2})
    s.connect("lag1.y", "gain.u")
    s.connect("gain.y", "lag2.u")
    s.experiment(step=H, stop=STOP, master="jacobi")
    return s


def fmpy_chain(c_fmus):
    """Each FMU run by fmpy.simulate_fmu, driven by the upstream FMU's FMPy result."""
    kw = dict(stop_time=STOP, step_size=H, output_interval=H, output=["y"])

    def fed(r):
        a = np.zeros(len(r), dtype=[("time", float), ("u", float)])
        a["time"], a["u"] = r["time"], r["y"]
        return a
    lag1 = fmpy.simulate_fmu(str(c_fmus["Lag"]), start_values={"T": 0.5}, **kw)
    gain = fmpy.simulate_fmu(str(c_fmus["Gain"]), start_values={"k": -2.0}, input=fed(lag1), **kw)
    lag2 = fmpy.simulate_fmu(str(c_fmus["Lag"]), start_values={"T": 0.2}, input=fed(gain), **kw)
    return {"lag1.y": lag1["y"], "gain.y": gain["y"], "lag2.y": lag2["y"]}


def assert_matches_fmpy(res, ref):
    assert res.rows == len(ref["lag1.y"]) == 101
    for name, y in ref.items():
        np.testing.assert_allclose(np.asarray(res[name]), y, rtol=0, atol=1e-12, err_msg=name)
    assert abs(ref["lag2.y"][-1]) > 0.1  # the chain moved: not a trivial comparison


def test_api_chain_of_three_fmus_runs_as_fmpy_runs_each_fmu(c_fmus):
    s = chain(c_fmus)
    assert s.version == "1.0"
    assert_matches_fmpy(s.simulate(), fmpy_chain(c_fmus))


def test_written_ssp_passes_check_and_runs_unmodified_in_fmpy_simulate_ssp(c_fmus, tmp_path):
    from fmpy.ssp.simulation import simulate_ssp

    from dobsim import check
    ssp = chain(c_fmus).write(tmp_path / "chain.ssp")
    assert errors(check([ssp], dynamic=False)) == []
    assert sorted(zipfile.ZipFile(ssp).namelist()) == ["SystemStructure.ssd", "resources/Gain.fmu",
                                                       "resources/Lag.fmu"]
    theirs = simulate_ssp(str(ssp), stop_time=STOP, step_size=H)
    # FMPy 0.3's SSP runner ignores inline bindings (lag1 decays with Lag's own T = 1, exactly)
    # and records each row after the step from it
    np.testing.assert_allclose(theirs["lag1.y"], np.exp(-(theirs["time"] + H)), rtol=0, atol=1e-12)
    assert theirs["lag2.y"][-1] != theirs["lag2.y"][0]


def test_ssd_output_beside_the_fmus_runs_the_same(c_fmus, tmp_path):
    from dobsim import simulate
    ssd = chain(c_fmus).write(tmp_path / "sys" / "chain.ssd")
    assert 'source="../' in ssd.read_text()
    assert_matches_fmpy(simulate(ssd), fmpy_chain(c_fmus))


def test_read_replace_add_remove_and_write_again(c_fmus, tmp_path):
    first = chain(c_fmus).write(tmp_path / "chain.ssp")
    s = System.read(first)
    assert s.describe() == chain(c_fmus).describe()
    s.replace("lag2", c_fmus["NoDeps"])  # same ports u -> y, one more output z = k u
    s.add("tail", c_fmus["Gain"], parameters={"k": 3.0})
    s.connect("lag2.z", "tail.u")
    second = s.write(tmp_path / "changed.ssp")
    again = System.read(second)
    d = again.describe()
    assert [c["fmu"] for c in d["components"]] == ["Lag.fmu", "Gain.fmu", "NoDeps.fmu", "Gain.fmu"]
    assert [c["text"] for c in d["connections"]] == ["lag1.y -> gain.u", "gain.y -> lag2.u", "lag2.z -> tail.u"]
    assert d["components"][1]["parameters"] == {"k": -2.0} and d["experiment"]["master"] == "jacobi"
    res = again.simulate()
    # Jacobi: what tail reads at t is lag2's output of t, recorded after tail's step
    np.testing.assert_allclose(res["tail.y"][1:], 3 * np.asarray(res["lag2.z"][:-1]), rtol=0, atol=1e-12)
    again.remove("gain")
    assert [c["text"] for c in again.describe()["connections"]] == ["lag2.z -> tail.u"]
    with pytest.raises(CompositionError, match='component "lag2" has no connector "z"'):
        again.replace("lag2", c_fmus["Lag"])  # Lag has no z: refused, nothing changed
    assert again.components["lag2"].path.name == "NoDeps.fmu"


def reader_problems(s, start, end, tmp_path):
    """The errors `dobsim run` reports for s with the connection start -> end added by hand
    to its SSD (its ports declared), i.e. the reader's own messages."""
    st = s.structure("1.0")
    (a, va), (b, vb) = start.split("."), end.split(".")
    for comp in st.components:
        for cname, port in ((a, va), (b, vb)):
            part = s.components.get(cname)
            if comp.name == cname and port in part.ports() and port not in {c.name for c in comp.connectors}:
                comp.connectors.append(s._connector(part, port, "1.0", set(), {}))
    xml = W.to_bytes(st, "1.0").decode()
    extra = f'<ssd:Connection startElement="{a}" startConnector="{va}" endElement="{b}" endConnector="{vb}"/>'
    xml = xml.replace("</ssd:Connections>", extra + "</ssd:Connections>") if "</ssd:Connections>" in xml else \
        xml.replace("</ssd:Elements>", f"</ssd:Elements><ssd:Connections>{extra}</ssd:Connections>")
    ssp = tmp_path / "bad.ssp"
    with zipfile.ZipFile(ssp, "w") as z:
        z.writestr("SystemStructure.ssd", xml)
        for cname, part in s.components.items():
            if f"resources/{part.path.name}" not in z.namelist():
                z.write(part.path, f"resources/{part.path.name}")
    _, P = open_system(ssp, tmp_path / "x")
    return errors(P)


@pytest.mark.parametrize("start, end, rule, message", [
    ("a.real_out", "b.bool_in", "ssp-connection-type", "a Real output cannot drive a Boolean input"),
    ("a.string_out", "b.int_in", "ssp-connection-type", "a String output cannot drive an Integer input"),
    ("a.real_in", "b.real_in", "ssp-connection", "must go from an output to an input (is input -> input)"),
    ("osc.x", "osc2.F", "ssp-connection-units", 'units "m" and "N" are not compatible'),
    ("a.real_out", "b.nope", "ssp-connection", 'component "b" has no connector "nope"'),
])
def test_connect_refuses_with_the_readers_message(c_fmus, tmp_path, start, end, rule, message):
    s = System("bad")
    for name, fmu in (("a", "Feedthrough"), ("b", "Feedthrough"), ("osc", "Oscillator"), ("osc2", "Oscillator")):
        s.add(name, c_fmus[fmu])
    s.connect("a.bool_out", "b.bool_in")
    with pytest.raises(CompositionError) as err:
        s.connect(start, end)
    assert err.value.problems[0].rule == rule and message in str(err.value)
    assert len(s.connections) == 1  # nothing added
    found = reader_problems(s, start, end, tmp_path)
    assert [(p.rule, p.message) for p in found] == [(p.rule, p.message) for p in err.value.problems]


def test_values_are_checked_at_the_call_and_typed_in_the_ssd(c_fmus, tmp_path):
    s = System("ft")
    s.add("ft", c_fmus["Feedthrough"], parameters={"enum_in": "blue", "bool_in": True, "string_in": "hi",
                                                   "int_in": 4, "real_in": 0.5})
    with pytest.raises(CompositionError, match=r"'purple' is not an item of its enumeration \(red=1, green=2, blue=3\)"):
        s.parameters({"ft.enum_in": "purple"})
    with pytest.raises(CompositionError, match='is not a settable parameter'):
        s.parameters({"ft.real_out": 1.0})
    res = s.simulate(stop=0.2, step=0.1)
    assert res["ft.real_out"][-1] == 0.5 and res["ft.int_out"][-1] == 4 and res["ft.enum_out"][-1] == 3
    text = zipfile.ZipFile(s.write(tmp_path / "ft.ssp")).read("SystemStructure.ssd").decode()
    for snippet in ('<ssv:Enumeration value="blue" name="Colour"/>', '<ssv:Boolean value="true"/>',
                    '<ssv:String value="hi"/>', '<ssv:Integer value="4"/>'):
        assert snippet in text


def test_fmi3_arrays_are_ssp2_connectors_and_auto_connect_joins_equal_names(c_fmus, c_fmus3, tmp_path):
    s = System("arrays")
    s.add("g", c_fmus3["Gain3"], parameters={"M": [[1.0, 0.0], [0.0, 2.0]]})
    s.add("g2", c_fmus3["Gain3"])
    s.add("lag", c_fmus3["Lag3"])
    s.connect("g.y[2]", "lag.u")
    assert s.version == "2.0"
    with pytest.raises(CompositionError, match=re.escape("connects an array of shape (2,) to one of shape (3,)")):
        s.connect("g.My", "g2.u")
    s.connect("g.y", "g2.u")
    assert s.auto_connect() == []  # Gain3 inputs u, outputs y ...: no equal names
    f = System("names")
    f.add("lag", c_fmus["Lag"])
    f.add("nd", c_fmus["NoDeps"])  # inputs u, outputs y and z
    f.add("g", c_fmus["Gain"])
    made = f.auto_connect()  # no output is named u: nothing to join
    assert made == []
    root = zipfile.ZipFile(s.write(tmp_path / "a.ssp")).read("SystemStructure.ssd").decode()
    assert 'version="2.0"' in root and '<ssc:Dimension size="3"/>' in root and 'startIndices="2"' in root
    res = s.simulate(stop=0.3, step=0.1)
    np.testing.assert_allclose(res["g2.y[3]"], 4 * 3.0, atol=0)  # k u with u = k (1, -2, 3), k = 2


def test_auto_connect_lists_equal_names_output_to_input(stock_fmus, tmp_path):
    s = System("loop")
    s.add("plant", stock_fmus["FirstOrderPlant"])
    s.add("ctrl", stock_fmus["PController"])
    made = [str(c) for c in s.auto_connect()]
    assert made == ["ctrl.u -> plant.u", "plant.y -> ctrl.y"]  # in component order of the inputs
    assert s.auto_connect() == []  # those inputs are driven now


def structural(gain3, tmp_path):
    """Gain3 whose u and y take their size from a structural parameter n (start 3): the same
    binary, its modelDescription rewritten."""
    xml = zipfile.ZipFile(gain3).read("modelDescription.xml").decode()
    n = '<UInt64 name="n" valueReference="8" causality="structuralParameter" variability="fixed" start="3"/>'
    u = '<Float64 name="u" valueReference="1"'
    xml = xml.replace(u, f"{n}\n    {u}", 1)
    xml = re.sub(r'(name="(u|y)" valueReference="[12]".*?)<Dimension start="3"/>', r'\1<Dimension valueReference="8"/>',
                 xml, flags=re.S)
    assert xml.count('<Dimension valueReference="8"/>') == 2
    out = tmp_path / "GainN.fmu"
    with zipfile.ZipFile(gain3) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            dst.writestr(item, xml if item.filename == "modelDescription.xml" else src.read(item))
    return out


def test_fmi3_dimensions_from_a_structural_parameter(c_fmus3, tmp_path):
    fmu = structural(c_fmus3["Gain3"], tmp_path)
    s = System("n")
    s.add("g", fmu)
    s.add("h", c_fmus3["Gain3"])
    s.connect("g.y", "h.u")  # shape (3,) from n's start value = Gain3's (3,)
    root = zipfile.ZipFile(s.write(tmp_path / "n.ssp")).read("SystemStructure.ssd").decode()
    assert root.count('<ssc:Dimension size="3"/>') >= 2
    u = next(v for v in json.loads(json.dumps(__import__("dobsim.orchestrator.info", fromlist=["x"]).fmu_info(fmu)))
             ["variables"] if v["name"] == "u")
    assert u["dimensions"] == [{"valueReference": "8"}] and u["shape"] == [3]


# --- the command line --------------------------------------------------------------------------
def run_cli(*argv):
    return main(list(map(str, argv)))


def test_cli_compose_chain_runs_as_fmpy_runs_each_fmu(c_fmus, tmp_path, capsys):
    ssp = tmp_path / "chain.ssp"
    assert run_cli("compose", ssp, f"lag1={c_fmus['Lag']}", f"gain={c_fmus['Gain']}", f"lag2={c_fmus['Lag']}",
                   "--connect", "lag1.y:gain.u", "--connect", "gain.y:lag2.u", "--param", "lag1.T=0.5",
                   "--param", "gain.k=-2", "--param", "lag2.T=0.2", "--step", H, "--stop", STOP,
                   "--master", "jacobi") == 0
    out = capsys.readouterr().out
    assert f"{ssp}: SSP 1.0, 3 component(s), 2 connection(s); open inputs (keep their start values): lag1.u" in out
    assert run_cli("run", ssp, "--out", tmp_path / "r", "-q") == 0
    from dobsim.orchestrator.results import read_csv
    assert_matches_fmpy(read_csv(tmp_path / "r" / "results.csv"), fmpy_chain(c_fmus))
    capsys.readouterr()
    assert run_cli("info", ssp, "--json") == 0
    d = json.loads(capsys.readouterr().out)
    assert d["kind"] == "system" and [c["text"] for c in d["connections"]] == ["lag1.y -> gain.u", "gain.y -> lag2.u"]
    assert d["experiment"]["step"] == H and d["components"][1]["parameters"] == {"k": -2}


def test_cli_compose_auto_connect_lists_what_it_joins(stock_fmus, tmp_path, capsys):
    assert run_cli("compose", tmp_path / "loop.ssp", f"plant={stock_fmus['FirstOrderPlant']}",
                   f"ctrl={stock_fmus['PController']}", "--auto-connect", "--stop", 0.1) == 0
    out = capsys.readouterr().out
    assert "auto-connect: 2 connection(s)\n  ctrl.u -> plant.u\n  plant.y -> ctrl.y\n" in out
    assert run_cli("compose", tmp_path / "x.ssp", f"p={stock_fmus['FirstOrderPlant']}", "--connect", "p.u:p.y") == 2
    assert "must go from an output to an input (is input -> output)" in capsys.readouterr().err


def _attributes_round_trip(fmu, data):
    from lxml import etree
    root = etree.fromstring(zipfile.ZipFile(fmu).read("modelDescription.xml"))
    assert data["attributes"] == dict(root.attrib)
    for el in root:
        if isinstance(el.tag, str) and el.tag in ("CoSimulation", "ModelExchange"):
            assert data["interfaces"][el.tag] == dict(el.attrib)
    assert data["default_experiment"] == dict(root.find("DefaultExperiment").attrib)
    variables = list(root.iterfind("ModelVariables/*"))
    assert len(variables) == len(data["variables"])
    for el, var in zip(variables, data["variables"]):
        typed = [c for c in el if isinstance(c.tag, str) and c.tag != "Dimension"] if root.get("fmiVersion") == "2.0" \
            else [el]
        for item in [el, *typed]:
            for key, value in item.attrib.items():
                assert var[key] == value, (el.get("name"), key)
        assert var["type"] == (typed[0].tag if typed else None)
        dims = [dict(d.attrib) for d in el.iterfind("Dimension")]
        assert var.get("dimensions", []) == dims
    return root


def test_info_json_round_trips_every_attribute_of_feedthrough_fmus(c_fmus, c_fmus3, capsys):
    for fmu in (c_fmus["Feedthrough"], c_fmus3["Feedthrough3"], c_fmus3["Gain3"]):
        assert run_cli("info", fmu, "--json") == 0
        data = json.loads(capsys.readouterr().out)
        _attributes_round_trip(fmu, data)
    ft = {v["name"]: v for v in json.loads((run_cli("info", c_fmus["Feedthrough"], "--json"),
                                            capsys.readouterr().out)[1])["variables"]}
    assert {v["type"] for v in ft.values()} == {"Real", "Integer", "Boolean", "String", "Enumeration"}
    assert ft["enum_in"]["items"][2] == {"name": "blue", "value": "3"} or ft["enum_in"]["items"][2]["name"] == "blue"
    assert run_cli("info", c_fmus3["Gain3"]) == 0
    text = capsys.readouterr().out
    assert "Gain3 (FMI 3.0)" in text and "Float64[2,2]" in text and "canGetAndSetFMUState=true" in text


README_LOOP = ["info Gain.fmu", "compose loop.ssp gain=Gain.fmu lag=Lag.fmu --connect gain.y:lag.u "
               "--connect lag.y:gain.u --param gain.k=-2 --stop 5", "run loop.ssp --plot"]


def test_readme_three_commands_give_a_plotted_closed_loop_run(c_fmus, tmp_path, monkeypatch, capsys):
    """The README's "Run your own FMUs": info, compose, run --plot, as written there."""
    import shlex
    import shutil
    from pathlib import Path
    readme = (Path(__file__).parents[1] / "README.md").read_text()
    for command in README_LOOP:
        assert f"dobsim {command}" in readme, command
    for name in ("Gain", "Lag"):
        shutil.copy(c_fmus[name], tmp_path / f"{name}.fmu")
    monkeypatch.chdir(tmp_path)
    for command in README_LOOP:
        assert run_cli(*shlex.split(command)) == 0, command
    out = capsys.readouterr().out
    assert "loop: gauss-seidel, step 0.001 s, t = 0 .. 5 s, 5001 rows" in out
    assert (tmp_path / "results" / "loop" / "results.png").stat().st_size > 0
    from dobsim.orchestrator.results import read_csv
    res = read_csv(tmp_path / "results" / "loop" / "results.csv")
    assert 0 < abs(res["lag.y"][-1]) < 0.01 < abs(res["lag.y"][0])  # closed loop with k = -2: decays


def test_layout_has_one_panel_per_component_of_recorded_outputs(c_fmus, tmp_path, capsys):
    from dobsim.orchestrator.results import read_csv
    ssp = chain(c_fmus).write(tmp_path / "chain.ssp")
    assert run_cli("run", ssp, "--out", tmp_path / "r", "--layout", "-q") == 0
    assert run_cli("layout", ssp, "-o", tmp_path / "l.json") == 0
    doc = json.loads((tmp_path / "l.json").read_text())
    assert doc == json.loads((tmp_path / "r" / "layout.foxglove.json").read_text())
    names = read_csv(tmp_path / "r" / "results.csv").names
    panels = list(doc["configById"].values())
    assert [p["title"] for p in panels] == ["lag1 (Lag.fmu)", "gain (Gain.fmu)", "lag2 (Lag.fmu)"]
    for p in panels:
        for item in p["paths"]:
            comp, var = re.match(r'^/(\w+)\."([^"]+)"$', item["value"]).groups()
            assert f"{comp}.{var}" in names
    assert run_cli("layout", c_fmus["Lag"], "-o", tmp_path / "one.json") == 0  # one FMU: one panel
    one = json.loads((tmp_path / "one.json").read_text())["configById"]
    assert [(p["title"], [i["value"] for i in p["paths"]]) for p in one.values()] == [("Lag (Lag.fmu)", ['/Lag."y"'])]
    out = tmp_path / "api"
    chain(c_fmus).simulate(out_dir=out, layout=True)
    assert json.loads((out / "layout.foxglove.json").read_text()) == doc


@pytest.mark.parametrize("folder", ["ssp", "ssp3"])
def test_a_paper_archive_read_and_written_again_runs_bit_identically(example_built, folder, tmp_path):
    """System.read keeps what a run uses: bindings, connections, dobsim's annotation, .ssv files
    (every packed paper system does, FMI 2.0 and 3.0; the example here, the fast lane's build)."""
    from dobsim import simulate
    original = example_built / folder / "example" / "msd_pd.ssp"
    s = System.read(original)
    assert f'version="{s.version}"' in zipfile.ZipFile(original).read("SystemStructure.ssd").decode()
    copy = s.write(tmp_path / "msd_pd.ssp")
    a, b = simulate(original, stop=0.2), simulate(copy, stop=0.2)
    assert a.names == b.names and a.rows == b.rows == 201
    for name in a.names:
        assert np.array_equal(np.asarray(a[name]), np.asarray(b[name])), name
    assert System.read(copy).describe() == s.describe()


@pytest.mark.slow  # libcosim and ecos load their native libraries (a few seconds)
def test_composed_ssp_runs_unmodified_in_libcosim_and_ecos(c_fmus, tmp_path):
    """The chain's archive as dobsim.System writes it, in libcosim and ecos (test_interop's
    drivers): both match dobsim's run in their convention (Jacobi, read after each step)."""
    pytest.importorskip("libcosimpy")
    from test_interop import TOL, ecos_in_process, for_ecos, libcosim, worst
    from dobsim import simulate
    ssp = chain(c_fmus).write(tmp_path / "chain.ssp")
    n = int(round(STOP / H))
    ours = simulate(ssp, stop=STOP, convention="libcosim")
    names = ["lag1.y", "gain.y", "lag2.y"]
    ref = {k: np.asarray(ours[k])[1:] for k in names}
    theirs = libcosim(ssp, H, n)
    assert worst(ref, theirs, names)[0] <= TOL, worst(ref, theirs, names)
    lags = ["lag1.y", "lag2.y"]  # ecos reads a feedthrough output before its inputs are set
    (tmp_path / "ecos").mkdir()
    theirs = ecos_in_process(for_ecos(ssp, tmp_path / "ecos"), H, n, lags)
    assert worst(ref, theirs, lags)[0] <= TOL, worst(ref, theirs, lags)


def test_fmi3_feedthrough_of_every_type_composed_and_run(c_fmus3, tmp_path):
    s = System("ft3")
    s.add("a", c_fmus3["Feedthrough3"], parameters={"f64_in": 1.5, "f32_in": 0.25, "i32_in": -7, "bool_in": True,
                                                    "enum_in": "blue", "i64_in": 2**62 + 1, "bin_in": b"\x01\x02",
                                                    "str_in": "x y"})
    s.add("b", c_fmus3["Feedthrough3"])
    for name in ("f64", "f32", "i32", "bool", "enum", "i64", "str", "bin"):
        s.connect(f"a.{name}_out", f"b.{name}_in")
    assert s.version == "2.0"  # Float32, Int64, Binary: SSP 2.0 types
    with pytest.raises(CompositionError, match="an Integer output cannot drive a Boolean input"):
        s.connect("a.i32_out", "b.bool_in")
    res = s.simulate(stop=0.2)
    assert (res["b.f64_out"][-1], res["b.f32_out"][-1], res["b.i32_out"][-1], res["b.bool_out"][-1],
            res["b.enum_out"][-1], res["b.i64_out"][-1], res["b.str_out"][-1], res["b.bin_out"][-1]) == (
        1.5, 0.25, -7, True, 3, 2**62 + 1, "x y", b"\x01\x02")
    root = zipfile.ZipFile(s.write(tmp_path / "ft3.ssp")).read("SystemStructure.ssd").decode()
    assert '<ssc:Float32/>' in root and '<ssc:Int64/>' in root and '<ssc:Enumeration name="Colour"/>' in root
    assert '<ssc:Binary/>' in root
    assert System.read(tmp_path / "ft3.ssp").simulate(stop=0.2)["b.i64_out"][-1] == 2**62 + 1


def test_cli_compose_param_of_every_type(c_fmus, tmp_path, capsys):
    ssp = tmp_path / "ft.ssp"
    assert run_cli("compose", ssp, f"ft={c_fmus['Feedthrough']}", "--param", "ft.real_in=2.5", "--param", "ft.int_in=3",
                   "--param", "ft.bool_in=true", "--param", "ft.string_in=hello world", "--param", "ft.enum_in=green",
                   "--stop", 0.2) == 0
    d = System.read(ssp).describe()["components"][0]["parameters"]
    assert d == {"real_in": 2.5, "int_in": 3, "bool_in": True, "string_in": "hello world", "enum_in": "green"}
    capsys.readouterr()
    assert run_cli("compose", ssp, f"ft={c_fmus['Feedthrough']}", "--param", "ft.bool_in=yes") == 2
    err = capsys.readouterr().err
    assert "--param ft.bool_in=yes: expected true, false, 1 or 0 for Boolean variable ft.bool_in" in err
    assert run_cli("compose", ssp, f"ft={c_fmus['Feedthrough']}", "--param", "ft.enum_in=purple") == 2
    assert "'purple' is not an item of its enumeration (red=1, green=2, blue=3)" in capsys.readouterr().err
