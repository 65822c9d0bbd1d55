"""The orchestrator hosts FMI 3.0 co-simulation FMUs: the FMI 3.0 build of every paper system
(build/ssp3: SSP 1.0 where every port is a scalar, SSP 2.0 with array connectors elsewhere)
gives the FMI 2.0 build's results bit for bit, and so do systems that mix FMI 2.0 and FMI 3.0
components, wired array element to scalar.
"""
import copy
import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree

from dobsim.orchestrator import SSPError, simulate
from dobsim.orchestrator.execution import Execution

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS = {"ssd": SSD, "ssc": SSC, "ssv": SSV}
STEPS = 1000


def _systems(built):
    return sorted(p.relative_to(built / "ssp") for p in (built / "ssp").glob("*/*.ssp"))


def _run(path, steps=STEPS, start=None, **options):
    ex = Execution(path)
    h, start = ex.settings.step, ex.settings.start if start is None else start
    ex.close()
    return simulate(path, start=start, stop=start + steps * h, **options)


def _assert_identical(a, b):
    assert a.names == b.names
    assert np.array_equal(a.time, b.time)
    differ = [n for n in a.names if not np.array_equal(a[n], b[n], equal_nan=True)]
    assert not differ, f"{len(differ)} signals differ, e.g. {differ[:3]}"


def test_every_system_has_an_fmi3_build(built3, built):
    assert _systems(built3) == _systems(built) and len(_systems(built)) >= 21


def test_every_fmi3_system_gives_the_fmi2_results_bit_for_bit(built, built3):
    """Acceptance 2 of issue 14: the system's own master and step, every recorded signal, 1000 steps."""
    for rel in _systems(built):
        r2, r3 = _run(built / "ssp" / rel), _run(built3 / "ssp3" / rel)
        assert len(r3.time) == STEPS + 1, rel
        _assert_identical(r2, r3)


@pytest.mark.parametrize("system", ["example/msd_pd.ssp", "flexjoint/c1.ssp", "liu2024/motor_liu.ssp",
                                    "oadp/oadp.ssp", "qcm/s2_dob.ssp"])
def test_an_fmi3_system_under_the_other_master_gives_the_fmi2_results(build_for, system):
    built = built3 = build_for(system)
    r2 = _run(built / "ssp" / system, master="jacobi")
    assert r2.meta["master"] == "jacobi"
    _assert_identical(r2, _run(built3 / "ssp3" / system, master="jacobi"))


@pytest.mark.parametrize("start", [-1.0, 2.5])
@pytest.mark.parametrize("system", ["example/msd_pd.ssp", "liu2024/s2.ssp"])
def test_a_run_from_another_start_time_gives_the_fmi2_results(build_for, system, start):
    """pythonfmu3 does not pass fmi3EnterInitializationMode's startTime to the slave; the
    entry library does. The sources' first row is that of t = start (the noise's first sample
    is the one holding at the start; the step reference is on from its time on)."""
    built = built3 = build_for(system)
    from dobsim.plants.signals import BandLimitedWhiteNoise
    r2 = _run(built / "ssp" / system, steps=300, start=start)
    r3 = _run(built3 / "ssp3" / system, steps=300, start=start)
    assert r2.time[0] == start
    _assert_identical(r2, r3)
    if system.startswith("example"):
        p = r2.meta["parameters"]
        noise = BandLimitedWhiteNoise(p.get("noise.power", 0.0), p["noise.Ts"], p["noise.seed"], t0=start)
        assert r2["noise.y"][0] == noise(start)[0] != 0.0


def test_an_fmi3_system_reads_as_ssp2_with_array_connectors(built3):
    root = etree.fromstring(zipfile.ZipFile(built3 / "ssp3" / "qcm" / "s1_dob.ssp").read("SystemStructure.ssd"))
    assert root.get("version") == "2.0"
    assert root.find(".//ssd:Connector/ssc:Dimension", NS) is not None
    ex = Execution(built3 / "ssp3" / "qcm" / "s1_dob.ssp")
    try:
        plant = ex.system.components["plant"].fmu
        assert plant.fmi_version == "3.0" and plant.by_name["q[4]"].shape == (4,)
        assert {str(w) for w in ex.system.wires} >= {f"plant.q[{i}] -> sum.u1[{i}]" for i in range(1, 5)}
    finally:
        ex.close()


# --- mixed systems: some components FMI 2.0, the others FMI 3.0 ---------------------------------
def _local(el):
    return etree.QName(el).localname


def _index(ix):
    return ",".join(map(str, ix))


def _scalars(element, shape_of):
    """Turn element's array connectors/parameters into FMI 2.0 scalars q[1] .. q[n]."""
    for con in list(element.iterfind("ssd:Connectors/ssd:Connector", NS)):
        typ = next(e for e in con if _local(e) != "Dimension")
        typ.tag = f"{{{SSC}}}{ {'Float64': 'Real', 'Int32': 'Integer'}.get(_local(typ), _local(typ))}"
        dims = con.findall("ssc:Dimension", NS)
        if not dims:
            continue
        shape = shape_of[con.get("name")] = tuple(int(d.get("size")) for d in dims)
        for d in dims:
            con.remove(d)
        for ix in np.ndindex(*shape):
            new = copy.deepcopy(con)
            new.set("name", f"{con.get('name')}[{_index(np.add(ix, 1))}]")
            con.addprevious(new)
        con.getparent().remove(con)
    for par in list(element.iter(f"{{{SSV}}}Parameter")):
        value = par[0]
        value.tag = f"{{{SSV}}}{ {'Float64': 'Real', 'Int32': 'Integer'}.get(_local(value), _local(value))}"
        dims = par.findall("ssc:Dimension", NS)
        if not dims:
            continue
        shape = tuple(int(d.get("size")) for d in dims)
        for d in dims:
            par.remove(d)
        for ix, text in zip(np.ndindex(*shape), value.get("value").split()):
            new = copy.deepcopy(par)
            new.set("name", f"{par.get('name')}[{_index(np.add(ix, 1))}]")
            new[0].set("value", text)
            par.addprevious(new)
        par.getparent().remove(par)


def mixed(ssp3, fmus2, fmi2_components, out):
    """A copy of the FMI 3.0 system ssp3 whose fmi2_components use their FMI 2.0 FMUs (from
    fmus2, under resources/fmi2/): their connectors become scalars, every connection to one of
    their array connectors one connection per element (startIndices/endIndices on the FMI 3.0
    side)."""
    with zipfile.ZipFile(ssp3) as zf:
        files = {n: zf.read(n) for n in zf.namelist()}
    root = etree.fromstring(files["SystemStructure.ssd"])
    root.set("version", "2.0")
    shapes = {}
    for comp in root.iter(f"{{{SSD}}}Component"):
        if comp.get("name") in fmi2_components:
            name = Path(comp.get("source")).name
            comp.set("source", f"resources/fmi2/{name}")
            files[f"resources/fmi2/{name}"] = (Path(fmus2) / name).read_bytes()
            _scalars(comp, shapes.setdefault(comp.get("name"), {}))
    for con in list(root.iter(f"{{{SSD}}}Connection")):
        ends = [(con.get(f"{e}Element"), con.get(f"{e}Connector"), e) for e in ("start", "end")]
        arrays = [(el, c, e) for el, c, e in ends if c in shapes.get(el, {})]
        if not arrays:
            continue
        for el, c, e in arrays:
            if con.get(f"{e}Indices"):  # one element already: name it
                con.set(f"{e}Connector", f"{c}[{con.get(f'{e}Indices').replace(' ', ',')}]")
                del con.attrib[f"{e}Indices"]
        if all(con.get(f"{e}Indices") is None and "[" not in con.get(f"{e}Connector") for _, _, e in arrays):
            el, c, _ = arrays[0]
            for ix in np.ndindex(*shapes[el][c]):
                new = copy.deepcopy(con)
                for el_, c_, e in ends:
                    if (el_, c_, e) in arrays:
                        new.set(f"{e}Connector", f"{c_}[{_index(np.add(ix, 1))}]")
                    else:
                        new.set(f"{e}Indices", " ".join(str(i + 1) for i in ix))
                con.addprevious(new)
            con.getparent().remove(con)
    files["SystemStructure.ssd"] = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
    with zipfile.ZipFile(out, "w") as zf:
        for n, data in files.items():
            zf.writestr(n, data)
    return out


@pytest.mark.parametrize("system, fmi2", [("oadp/oadp.ssp", ["plant"]), ("qcm/s1_dob.ssp", ["plant", "sum"]),
                                          ("example/msd_pd.ssp", ["plant"])])
def test_a_mixed_fmi2_fmi3_system_gives_the_fmi2_results_bit_for_bit(build_for, tmp_path, system, fmi2):
    built = built3 = build_for(system)
    path = mixed(built3 / "ssp3" / system, built / "fmus", fmi2, tmp_path / "mixed.ssp")
    ex = Execution(path)
    try:
        versions = {n: c.fmu.fmi_version for n, c in ex.system.components.items()}
    finally:
        ex.close()
    assert {n for n, v in versions.items() if v == "2.0"} == set(fmi2) and "3.0" in versions.values()
    for master in ("gauss-seidel", "jacobi"):
        _assert_identical(_run(built / "ssp" / system, master=master), _run(path, master=master))


def test_an_array_connection_between_different_shapes_is_refused_by_name(built3, tmp_path):
    with zipfile.ZipFile(built3 / "ssp3" / "qcm" / "s1_dob.ssp") as zf:
        files = {n: zf.read(n) for n in zf.namelist()}
    text = files["SystemStructure.ssd"].decode()
    # the tip position (shape 2) into the measurement sum (shape 4)
    old = 'startElement="plant" startConnector="q" endElement="sum" endConnector="u1"'
    assert old in text
    files["SystemStructure.ssd"] = text.replace(old, old.replace('"q"', '"tip"')).encode()
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(bad, "w") as zf:
        for n, data in files.items():
            zf.writestr(n, data)
    with pytest.raises(SSPError, match=r"connection plant\.tip -> sum\.u1 .*shape \(2,\) to one of shape \(4,\)"):
        Execution(bad)


def test_an_array_parameter_set_gives_the_fmi2_results(built, built3):
    """An SSP 2.0 .ssv with array values (ssc:Dimension) sets the FMI 3.0 arrays as the SSP 1.0
    one sets the FMI 2.0 scalars."""
    ssv = ["resources/s3_qxi_10.ssv"]
    r2 = _run(built / "ssp" / "qcm" / "s1_dob.ssp", steps=200, ssv=ssv)
    r3 = _run(built3 / "ssp3" / "qcm" / "s1_dob.ssp", steps=200, ssv=ssv)
    assert r3.meta["parameters"]["ekf.Q[12]"] == r2.meta["parameters"]["ekf.Q[12]"]
    _assert_identical(r2, r3)
    plain = _run(built3 / "ssp3" / "qcm" / "s1_dob.ssp", steps=200)
    assert not np.array_equal(plain["ekf.xi_hat[1]"], r3["ekf.xi_hat[1]"])


def test_an_fmi3_system_saves_and_restores_its_state(built3):
    path = built3 / "ssp3" / "oadp" / "oadp.ssp"
    whole = _run(path, steps=400)
    h = whole.time[1] - whole.time[0]
    first = _run(path, steps=400, save_state_at=whole.time[200])
    second = simulate(path, stop=whole.time[-1], resume_from=first.snapshot)
    assert np.isclose(second.time[0], whole.time[200], rtol=0, atol=h / 10)
    assert np.array_equal(second.data, whole.data[200:])


def test_an_array_element_is_a_parameter_by_its_name(built3):
    """One element of an FMI 3.0 array parameter is set by its structured name; the array's
    other elements keep their values."""
    qcm = built3 / "ssp3" / "qcm" / "s1_dob.ssp"
    r = _run(qcm, steps=20, parameters={"plant.q0[2]": 0.05})
    assert r["plant.q[2]"][0] == 0.05 and r["plant.q[1]"][0] == 0.0
    with pytest.raises(SSPError, match=r"plant.*no variable \"q0\[5\]\""):
        _run(qcm, steps=20, parameters={"plant.q0[5]": 0.05})
    with pytest.raises(SSPError, match=r'"q0" is an array of shape \(4,\): bind its elements \(q0\[1\] \.\. q0\[4\]\)'):
        _run(qcm, steps=20, parameters={"plant.q0": 0.05})


def _single(tmp_path, fmu, name):
    """An SSP 1.0 .ssd beside fmu with one component and no connections."""
    ssd = tmp_path / "one.ssd"
    ssd.write_text(f'''<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="{SSD}" xmlns:ssc="{SSC}" version="1.0" name="one">
  <ssd:System name="one"><ssd:Elements>
    <ssd:Component name="{name}" source="{fmu.name}"/>
  </ssd:Elements></ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.01"/>
</ssd:SystemStructureDescription>''')
    return ssd


def test_a_failing_fmi3_step_stops_the_run_naming_component_call_and_reason(tmp_path):
    """pythonfmu3 reports a failed step as fmi3Discard with terminateSimulation true and an
    error-level log message: a fault, not an FMU-requested end; the rows before it are kept."""
    import importlib.util

    from dobsim.fmus.tooling.pipeline import component_classes
    from dobsim.fmus.tooling.fmi3 import build_fmu3
    from dobsim.orchestrator import SimulationError
    from test_fmi3_build import FAILING
    src = tmp_path / "failing_step.py"
    src.write_text(FAILING)
    spec = importlib.util.spec_from_file_location("failing_step", src)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    fmu = build_fmu3("FailingStep", tmp_path, component_classes([mod]))
    for kernel in ("python", "compiled"):
        with pytest.raises(SimulationError, match=r"component 'bad': fmi3DoStep\(t=0\.005, h=0\.001\) returned "
                           r"fmi3Discard: .*injected failure at t=0\.005") as err:
            simulate(_single(tmp_path, fmu, "bad"), step=1e-3, kernel=kernel)
        res = err.value.result
        assert res.time[-1] == pytest.approx(0.005) and res["bad.y"][-1] == pytest.approx(0.005)


def _edited(archive, old, new, out):
    """A copy of archive whose SystemStructure.ssd has old replaced by new (old must be there)."""
    with zipfile.ZipFile(archive) as zf:
        files = {n: zf.read(n) for n in zf.namelist()}
    text = files["SystemStructure.ssd"].decode()
    assert old in text
    files["SystemStructure.ssd"] = text.replace(old, new).encode()
    with zipfile.ZipFile(out, "w") as zf:
        for n, data in files.items():
            zf.writestr(n, data)
    return out


@pytest.mark.parametrize("old, new, message", [
    ('endConnector="u2" endIndices="2"', 'endConnector="u2" endIndices="3"',
     r'connection xi2\.y -> z\.u2\[3\] \(line \d+\): z\.u2: indices 3 do not name an element of shape \(2,\)'),
    ('endConnector="u2" endIndices="2"', 'endConnector="u2" endIndices="1 1"',
     r'z\.u2: indices 1 1 do not name an element of shape \(2,\)'),
    ('endConnector="u2" endIndices="2"', 'endConnector="u2"',
     r"connection xi2\.y -> z\.u2 .*connects an array of shape \(\) to one of shape \(2,\)"),
])
def test_a_bad_element_connection_is_one_line_naming_it(built3, tmp_path, old, new, message):
    bad = _edited(built3 / "ssp3" / "liu2024" / "s1.ssp", old, new, tmp_path / "bad.ssp")
    with pytest.raises(SSPError, match=message):
        Execution(bad)


def test_a_connector_of_the_wrong_shape_is_refused_by_name(built3, tmp_path):
    old = '''<ssd:Connector name="q" kind="output" description="true coordinates q (rad swivel / 1/m curvature)">
            <ssc:Float64/>
            <ssc:Dimension size="4"/>'''
    bad = _edited(built3 / "ssp3" / "qcm" / "s1_dob.ssp", old, old.replace('size="4"', 'size="3"'), tmp_path / "bad.ssp")
    with pytest.raises(SSPError, match=r'component "plant" connector "q" \(line \d+\): has shape \(3,\) \(ssc:Dimension '
                       r'sizes\) but the FMU variable has shape \(4,\)'):
        Execution(bad)


# --- third-party-style FMI 3.0 C FMUs (tests/cfmu/models3) --------------------------------------
KERNELS = ("python", "compiled")


@pytest.mark.parametrize("kernel", KERNELS)
def test_c_fmi3_arrays_int32_and_boolean_cross_an_ssp2_system(c_fmus, c_fmus3, tmp_path, kernel):
    """Gain3: y = k u (array, u left at its start 1 -2 3), My = M u[1:2] (2x2 matrix bound
    row-major); y[2] drives the FMI 3.0 Lag3, whose y drives the FMI 2.0 Lag: both exact lags
    of a constant input, T = 0.5 s and 1 s."""
    from cfmu.system import make_ssp
    path = make_ssp(tmp_path / "arrays.ssp", {"g": c_fmus3["Gain3"], "lag": c_fmus3["Lag3"], "old": c_fmus["Lag"]},
                    [("g.y[2]", "lag.u"), ("lag.y", "old.u")], {"g.M": [[1, 0], [0, 3]], "g.k": 2.0},
                    stop=1.0, step=0.01, version="2.0")
    with pytest.warns(UserWarning, match=r"^input g\.u \(3 elements\) is not connected; it keeps its start values 1 -2 3$"):
        r = simulate(path, kernel=kernel)
    t = r.time
    assert len(t) == 101
    assert np.all(r["g.y[1]"] == 2.0) and np.all(r["g.y[2]"] == -4.0) and np.all(r["g.y[3]"] == 6.0)
    assert np.all(r["g.My[1]"] == 1.0) and np.all(r["g.My[2]"] == -6.0)       # M u[1:2], row-major
    assert np.array_equal(r["g.count"], np.arange(101)) and np.all(r["g.positive"] == 1)
    np.testing.assert_allclose(r["lag.y"], -4.0 * (1 - np.exp(-t / 0.5)), rtol=0, atol=1e-12)
    assert r["old.y"][-1] != 0.0


def test_the_unwired_elements_of_a_partly_wired_array_are_named(c_fmus3, tmp_path):
    from cfmu.system import make_ssp
    path = make_ssp(tmp_path / "part.ssp", {"g": c_fmus3["Gain3"], "lag": c_fmus3["Lag3"]}, [("lag.y", "g.u[2]")],
                    {"g.M": [[1, 0], [0, 3]]}, stop=0.1, step=0.01, version="2.0")
    with pytest.warns(UserWarning) as caught:
        r = simulate(path)
    said = [str(w.message) for w in caught]
    assert "inputs g.u[1], g.u[3] are not connected; they keep their start values 1 3" in said
    assert not any(m.startswith("input g.u ") for m in said)
    assert np.all(r["g.y[1]"] == r["g.y[1]"][0]) and np.all(r["g.y[3]"] == 3 * r["g.y[1]"])  # k u at u = 1, 3


@pytest.mark.parametrize("kernel", KERNELS)
def test_an_fmi3_fmu_asking_to_terminate_ends_the_run(c_fmus3, tmp_path, kernel):
    """Stop3 completes the step reaching t_end = 0.5 s and returns fmi3OK with
    terminateSimulation: that macro step is finished and recorded, and the run ends there."""
    from cfmu.system import make_ssp
    path = make_ssp(tmp_path / "stop.ssp", {"s": c_fmus3["Stop3"]}, (), {"s.t_end": 0.5}, stop=2.0, step=0.1,
                    version="2.0")
    r = simulate(path, kernel=kernel)
    assert r.meta["ended_by"][0] == "s" and r.meta["ended_by"][1] == pytest.approx(0.5)
    assert r.time[-1] == pytest.approx(0.5) and list(r["s.count"]) == [0, 1, 2, 3, 4, 5]
    sparse = simulate(path, kernel=kernel, record_every=3)  # the last row is kept off the grid too
    np.testing.assert_allclose(sparse.time, [0.0, 0.3, 0.5])
    assert list(sparse["s.count"]) == [0, 3, 5]


@pytest.mark.parametrize("kernel", KERNELS)
def test_an_fmi3_error_stops_the_run_with_the_fmus_log(c_fmus3, tmp_path, kernel):
    from cfmu.system import make_ssp
    from dobsim.orchestrator import SimulationError
    path = make_ssp(tmp_path / "fail.ssp", {"s": c_fmus3["Stop3"]}, (), {"s.t_end": 0.5, "s.fail": True},
                    stop=2.0, step=0.1, version="2.0")
    with pytest.raises(SimulationError, match=r"component 's': fmi3DoStep\(t=0\.4, h=0\.1\) returned fmi3Error: .+"):
        simulate(path, kernel=kernel)
