"""Every component as an FMI 3.0 co-simulation FMU (build/fmus3): valid, runnable in fmpy,
with the FMI 2.0 FMU's ports, numbers and whole saved state.

The FMI 2.0 FMU flattens a vector q into scalars q[1], q[2]; the FMI 3.0 FMU has one array
variable q with a <Dimension>. Both are driven here by fmpy alone, with the same inputs.
"""
import ctypes
import io
import math
import zipfile
from pathlib import Path

import fmpy
import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu
from lxml import etree

from dobsim.fmus.tooling.pipeline import component_classes

STEP = 1e-3


def fmus3(built3):
    paths = sorted((built3 / "fmus3").glob("*.fmu"))
    assert paths, "no FMI 3.0 FMUs built"
    return paths


def test_every_component_is_built_as_fmi3(built3):
    assert {p.stem for p in fmus3(built3)} == set(component_classes())


def test_every_fmi3_fmu_validates_with_no_message(built3):
    problems = {p.name: validate_fmu(str(p)) for p in fmus3(built3)}
    assert all(v == [] for v in problems.values()), {k: v for k, v in problems.items() if v}
    for p in fmus3(built3):
        assert read_model_description(str(p), validate=True).fmiVersion == "3.0"


def test_every_fmi3_fmu_runs_in_fmpy_simulate_fmu_with_default_start_values(built3):
    for p in fmus3(built3):
        res = fmpy.simulate_fmu(str(p), stop_time=100 * STEP, step_size=STEP, output_interval=STEP)
        assert len(res) == 101, p.name
        outputs = [n for n in res.dtype.names if n != "time"]
        assert outputs, f"{p.name}: no outputs recorded"
        for name in outputs:
            assert np.all(np.isfinite(res[name])), f"{p.name}: {name} not finite"


def _flat(md):
    """{FMI 2.0-style scalar name: (variable, flat index)} of an FMI 3.0 model description."""
    out = {}
    for v in md.modelVariables:
        if v.causality == "independent":
            continue
        shape = tuple(int(d.start) for d in v.dimensions)
        if not shape:
            out[v.name] = (v, 0)
        for k, ix in enumerate(np.ndindex(*shape) if shape else ()):
            out[v.name + "[" + ",".join(str(i + 1) for i in ix) + "]"] = (v, k)
    return out


def _start(v, k):
    if v.start is None:
        return None
    values = v.start.split() if isinstance(v.start, str) else np.ravel(v.start)
    return float(values[k])


def test_fmi3_ports_mirror_the_fmi2_ports(built, built3):
    """Same names (arrays for vectors), causality, variability, units, descriptions, start values
    and ModelStructure dependencies as the FMI 2.0 FMU."""
    types = {"Real": "Float64", "Integer": "Int32"}
    for p in fmus3(built3):
        md2 = read_model_description(str(built / "fmus" / p.name))
        md3 = read_model_description(str(p))
        flat = _flat(md3)
        assert sorted(flat) == sorted(v.name for v in md2.modelVariables), p.name
        for v2 in md2.modelVariables:
            v3, k = flat[v2.name]
            assert (v3.type, v3.causality, v3.variability, v3.unit, v3.description) == \
                (types[v2.type], v2.causality, v2.variability, v2.unit, v2.description), (p.name, v2.name)
            assert _start(v3, k) == (None if v2.start is None else float(v2.start)), (p.name, v2.name)
        for kind in ("outputs", "initialUnknowns"):
            deps2 = {u.variable.name.split("[")[0]: {d.name.split("[")[0] for d in u.dependencies}
                     for u in getattr(md2, kind)}
            deps3 = {u.variable.name: {d.name for d in u.dependencies} for u in getattr(md3, kind)}
            assert deps3 == deps2, (p.name, kind)
        assert md3.coSimulation.canGetAndSetFMUstate and md3.coSimulation.canSerializeFMUstate
        assert md3.coSimulation.canHandleVariableCommunicationStepSize


def _inputs(names, k):
    """Deterministic test inputs at step k: a distinct slow sinusoid per scalar input."""
    return [math.sin(2 * math.pi * (0.5 + 0.3 * j) * k * STEP + j) for j in range(len(names))]


def _source_parameters(md):
    """For a source (no inputs) that puts out zeros with its default parameters: 0.5 for its
    Float64 parameters that start at 0 (amplitudes, noise powers): {name: values}."""
    if any(v.causality == "input" for v in md.modelVariables):
        return {}
    zero = [v for v in md.modelVariables if v.causality == "parameter" and v.type in ("Real", "Float64")
            and v.start is not None and all(float(x) == 0 for x in str(v.start).split())]
    return {v.name: [0.5] * len(str(v.start).split()) for v in zero}


def _open(path, version, parameters=None):
    md = read_model_description(str(path))
    unzipped = fmpy.extract(str(path))
    cls = FMU2Slave if version == 2 else FMU3Slave
    fmu = cls(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName=f"fmi{version}")
    fmu.instantiate()
    if version == 2:
        fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    for name, values in (parameters or {}).items():
        if version == 2:
            fmu.setReal([vr[f"{name}[{i + 1}]" if len(values) > 1 else name] for i in range(len(values))], values)
        else:
            fmu.setFloat64([vr[name]], values)
    return md, fmu


def _run2(path, steps, parameters=None):
    md, fmu = _open(path, 2, parameters)
    ins = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    rows = []
    try:
        fmu.exitInitializationMode()
        for k in range(steps + 1):
            if ins:
                fmu.setReal(ins, _inputs(ins, k))
            rows.append(fmu.getReal(outs))
            if k < steps:
                fmu.doStep(k * STEP, STEP)
        fmu.terminate()
    finally:
        fmu.freeInstance()
    return np.array(rows)


def _sizes(variables):
    return [int(np.prod([int(d.start) for d in v.dimensions])) for v in variables]


def _run3(path, steps, parameters=None):
    md, fmu = _open(path, 3, parameters)
    ins = [v for v in md.modelVariables if v.causality == "input"]
    outs = [v for v in md.modelVariables if v.causality == "output"]
    n_in, n_out = sum(_sizes(ins)), sum(_sizes(outs))
    rows = []
    try:
        fmu.exitInitializationMode()
        for k in range(steps + 1):
            if ins:
                fmu.setFloat64([v.valueReference for v in ins], _inputs(range(n_in), k))
            rows.append(fmu.getFloat64([v.valueReference for v in outs], nValues=n_out))
            if k < steps:
                _, terminate, _, _ = fmu.doStep(k * STEP, STEP)
                assert not terminate, f"{path.name}: terminateSimulation at step {k}"
        fmu.terminate()
    finally:
        fmu.freeInstance()
    return np.array(rows)


def test_every_fmi3_fmu_gives_the_fmi2_fmus_outputs_bit_for_bit(built, built3):
    """1,000 steps of each component alone, same inputs (element order = FMI 2.0 scalar order)."""
    trivial = []
    for p in fmus3(built3):
        expected = _run2(built / "fmus" / p.name, 1000)
        got = _run3(p, 1000)
        if not np.any(got):
            nonzero = _source_parameters(read_model_description(str(p)))
            expected = _run2(built / "fmus" / p.name, 1000, nonzero)
            got = _run3(p, 1000, nonzero)
        assert got.shape == expected.shape, p.name
        np.testing.assert_array_equal(got, expected, err_msg=p.name)
        if not np.any(got):
            trivial.append(p.stem)
    assert len(trivial) <= 2, f"outputs all zero, the comparison shows little: {trivial}"


def _oadp_rows(fmu, ins, outs, k0, k1):
    rows = []
    for k in range(k0, k1):
        fmu.setFloat64(ins, _inputs(range(12), k))
        fmu.doStep(k * STEP, STEP)
        rows.append(fmu.getFloat64(outs, nValues=11))
    return np.array(rows)


@pytest.fixture
def oadp3(built3):
    md, fmu = _open(built3 / "fmus3" / "OadpController.fmu", 3)
    fmu.exitInitializationMode()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ins = [vr[n] for n in ("q", "qdot", "qd", "qd_dot", "d_hat", "n")]
    outs = [vr[n] for n in ("tau", "W", "e_H")]
    yield md, fmu, ins, outs
    fmu.freeInstance()


def test_oadp_fmi3_state_save_and_restore_reproduce_the_unbroken_run(built3, oadp3):
    """The critic's weights and held sample live outside the FMI variables: the saved FMU state
    (in memory and serialized into a fresh instance) must carry them."""
    _, fmu, ins, outs = oadp3
    _oadp_rows(fmu, ins, outs, 0, 300)
    state = fmu.getFMUState()
    blob = fmu.serializeFMUState(state)
    unbroken = _oadp_rows(fmu, ins, outs, 300, 600)
    assert np.ptp(unbroken[:, 2:10], axis=0).max() > 0, "the critic weights did not move"

    fmu.setFMUState(state)
    np.testing.assert_array_equal(_oadp_rows(fmu, ins, outs, 300, 600), unbroken)
    fmu.freeFMUState(state)

    _, fresh = _open(built3 / "fmus3" / "OadpController.fmu", 3)
    try:
        fresh.exitInitializationMode()
        restored = fresh.deserializeFMUState(blob)
        fresh.setFMUState(restored)
        np.testing.assert_array_equal(_oadp_rows(fresh, ins, outs, 300, 600), unbroken)
        fresh.freeFMUState(restored)
    finally:
        fresh.freeInstance()


FAILING = '''
from dobsim.fmus._component import Component, Output, Parameter, StepFailed


class FailingStep(Component):
    description = "test component: its output is t; doStep fails once t reaches t_fail"
    parameters = (Parameter("t_fail", 0.005, "s", "time of the failure"),)
    outputs = (Output("y", unit="s", description="time"),)

    def output(self):
        self.y["y"][...] = self.time

    def step(self, t, h):
        if t + h > self.p["t_fail"] + 1e-12:
            raise StepFailed(f"injected failure at t={t:g}")
'''


def test_a_failing_fmi3_step_discards_asks_to_terminate_and_logs_why(tmp_path):
    """A wrapper outside fmus/ builds too; its StepFailed ends the step with fmi3Discard,
    terminateSimulation = true and lastSuccessfulTime = the step's start, logged with status error."""
    import importlib.util

    from dobsim.fmus.tooling.fmi3 import build_fmu3
    src = tmp_path / "failing_step.py"
    src.write_text(FAILING)
    spec = importlib.util.spec_from_file_location("failing_step", src)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    path = build_fmu3("FailingStep", tmp_path, component_classes([mod]))
    assert validate_fmu(str(path)) == []
    md = read_model_description(str(path))
    messages = []
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=fmpy.extract(str(path)), modelIdentifier="FailingStep",
                    instanceName="bad")
    fmu.instantiate(loggingOn=True, logMessage=lambda env, status, category, message: messages.append(
        (status, message.decode())))
    try:
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        for k in range(5):
            assert fmu.doStep(k * STEP, STEP)[1] is False
        y = md.modelVariables[-1].valueReference
        assert fmu.getFloat64([y]) == [5 * STEP]
        # fmpy raises on fmi3Discard before the flags can be read: call the C function itself
        event, terminate, early, last = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool(), ctypes.c_double()
        status = fmu._functions["fmi3DoStep"](fmu.component, 5 * STEP, STEP, True, ctypes.byref(event),
                                              ctypes.byref(terminate), ctypes.byref(early), ctypes.byref(last))
        assert (status, terminate.value, last.value) == (2, True, 5 * STEP)  # fmi3Discard
        first_lines = [(status, text.splitlines()[0]) for status, text in messages]
        assert (3, "bad at t=0.005: injected failure at t=0.005 (failing_step.py:15 in step)") in first_lines, messages
    finally:
        fmu.freeInstance()


# --- FMI 3.0 systems (build/ssp3) ------------------------------------------------------
ROOT = Path(__file__).resolve().parent.parent
SYSTEMS = sorted(f"{p.parent.name}/{p.stem}" for p in (ROOT / "ssp").glob("*/*.ssd"))
NS = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
      "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
      "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues"}


def _indices(text, shape):
    """1-based element indices named by an SSP 2.0 *Indices attribute (None: every element)."""
    if text is not None:
        return [tuple(int(i) for i in text.split())]
    return [tuple(i + 1 for i in ix) for ix in np.ndindex(*shape)] if shape else [()]


def _name(base, ix):
    return base + ("[" + ",".join(map(str, ix)) + "]" if ix else "")


def _element_connections(root):
    """Connections as FMI 2.0-style element pairs {(start el, start name, end el, end name)}."""
    shapes = {(c.get("name"), con.get("name")): tuple(int(d.get("size")) for d in con.findall("ssc:Dimension", NS))
              for c in root.iter(f"{{{NS['ssd']}}}Component") for con in c.iter(f"{{{NS['ssd']}}}Connector")}
    pairs = set()
    for con in root.iter(f"{{{NS['ssd']}}}Connection"):
        s, e = (con.get("startElement"), con.get("startConnector")), (con.get("endElement"), con.get("endConnector"))
        starts = _indices(con.get("startIndices"), shapes[s])
        ends = _indices(con.get("endIndices"), shapes[e])
        assert len(starts) == len(ends), etree.tostring(con)
        pairs |= {(s[0], _name(s[1], a), e[0], _name(e[1], b)) for a, b in zip(starts, ends)}
    return pairs


def _element_parameters(root):
    """{component: {FMI 2.0-style element name: value}} of the SSD's inline bindings."""
    out = {}
    for comp in root.iter(f"{{{NS['ssd']}}}Component"):
        for par in comp.iter(f"{{{NS['ssv']}}}Parameter"):
            value = par[0].get("value").split()
            shape = tuple(int(d.get("size")) for d in par.findall("ssc:Dimension", NS))
            for k, ix in enumerate(_indices(None, shape)):
                out.setdefault(comp.get("name"), {})[_name(par.get("name"), ix)] = float(value[k])
    return out


@pytest.mark.parametrize("system", SYSTEMS)
def test_fmi3_system_describes_the_fmi2_system(build_for, system):
    """Same components (their FMI 3.0 FMUs), the same element-to-element connections and the
    same bound parameter values; SSP 1.0 when every port is a scalar, else SSP 2.0, valid
    against that version's schema."""
    built3 = build_for(system)
    from dobsim.orchestrator._xml import schema_problems
    folder, name = system.split("/")
    source = etree.parse(str(ROOT / "ssp" / folder / f"{name}.ssd")).getroot()
    with zipfile.ZipFile(built3 / "ssp3" / folder / f"{name}.ssp") as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
        for comp in root.iter(f"{{{NS['ssd']}}}Component"):
            md = read_model_description(io.BytesIO(z.read(comp.get("source"))))
            assert md.fmiVersion == "3.0", comp.get("source")
    arrays = any("[" in c.get("name") for c in source.iter(f"{{{NS['ssd']}}}Connector"))
    assert root.get("version") == ("2.0" if arrays else "1.0")
    xsd = "SystemStructureDescription.xsd"
    assert schema_problems(root, xsd if root.get("version") == "1.0" else "ssp2/" + xsd) == []
    assert _element_connections(root) == _element_connections(source)
    fmi3, fmi2 = _element_parameters(root), _element_parameters(source)
    for comp, values in fmi2.items():
        assert {k: fmi3[comp][k] for k in values} == values, comp


def test_ecos_runs_an_fmi3_system_as_it_runs_the_fmi2_one(example_built):
    """ecos (ecospy) reads SSP 1.0 with FMI 3.0 FMUs: the example system, FMI 2.0 vs FMI 3.0
    components, 1,000 steps, bit-identical (ecos applies one named parameter set at init)."""
    try:
        from ecospy import EcosSimulation
    except (ImportError, OSError) as err:  # not installed, or its libtbb12 missing
        pytest.skip(f"ecospy unavailable: {err}")
    probes = ["reference::y", "plant::x", "plant::v", "controller::F"]

    def run(ssp):
        sim = EcosSimulation(step_size=STEP, ssp_path=str(ssp))
        try:
            sim.init(parameter_set="reference parameters")
            rows = []
            for _ in range(10):
                sim.step(100)
                rows.append([sim.get_real(p) for p in probes])
        finally:
            sim.terminate()
            sim.free()
        return np.array(rows)
    fmi2, fmi3 = run(example_built / "ssp" / "example" / "msd_pd.ssp"), run(example_built / "ssp3" / "example" / "msd_pd.ssp")
    assert fmi2[-1, 0] == 1.0 and fmi2[-1, 1] > 0.5  # the step reference applied and followed
    np.testing.assert_array_equal(fmi3, fmi2)
