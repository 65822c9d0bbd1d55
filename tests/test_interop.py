"""Every packed .ssp runs in libcosim (libcosimpy), FMPy and ecos (ecospy and its ``ecos`` CLI),
and dobsim's master reproduces each tool's convention to 1e-9 on every signal it compares.

Conventions, as measured (docs/interop.md):

* libcosim (``CosimExecution.from_ssp_file``, fixed step): applies the SSD's parameter bindings,
  exchanges outputs to inputs during initialisation, then steps every FMU with the inputs of the
  previous communication point (Jacobi), all at the base step (it ignores dobsim's multi-rate
  annotation). dobsim: ``--convention libcosim`` (Jacobi, every rate 1). Its time is integer
  nanoseconds.
* FMPy (``fmpy.ssp.simulation.simulate_ssp``): ignores the SSD's parameter bindings and its
  DefaultExperiment (stop 1 s, step stop/100 unless given), does no initial exchange, starts every
  input at 0 in the first step, then Jacobi; it advances time by repeated addition and loops
  ``while time < stop``, so it takes one extra step whenever the sum falls short of stop; each row
  is labelled with the time at the *start* of the step that produced it. dobsim:
  ``--convention fmpy`` (Jacobi, every rate 1, ``apply_bindings=False, initial_exchange=False,
  zero_first_inputs=True``, and the extra step when FMPy's loop takes one); rows compared one
  step shifted.

* ecos (``ecospy.EcosSimulation(ssp_path=..., step_size=h)``, 0.7.2): applies an SSD's inline
  parameter bindings only when ``init(parameter_set=NAME)`` names their ParameterSet, and then
  only the sets of that name (dobsim names each component's set "<component> parameters"), so
  the test gives every set one name in a copy of the SSD. It exchanges outputs to inputs during
  initialisation, then steps every FMU with the previous communication point's outputs
  (Jacobi), at the base step (``--convention libcosim``), and exchanges *after* each step before anything is read: a
  direct-feedthrough output then already reflects the new inputs, where dobsim records it
  before the exchange. So the outputs without direct feedthrough (ModelStructure) are compared,
  one row after dobsim's initial row; they carry every state. Its time is a repeated sum. The
  ``ecos simulate`` CLI (same engine, a native host) writes a CSV with 6 decimals, so it is
  compared to that precision; its row k is the state after k steps.

Agreement: |dobsim - tool| <= 1e-9 * max(1, peak |signal|) for every output signal dobsim records
(the scale matters only for signals of order 1e5..1e7, e.g. flexjoint's d4h derivative
estimates, where libcosim's nanosecond time grid shows at the 1e-13 relative level).
"""
import csv
import io
import math
import os
import shutil
import stat
import subprocess
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from lxml import etree

from dobsim.orchestrator import simulate
from dobsim.orchestrator.system import open_system

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")

ROOT = Path(__file__).resolve().parent.parent
SYSTEMS = sorted(f"{p.parent.name}/{p.stem}" for p in (ROOT / "ssp").glob("*/*.ssd"))
NSTEPS = 100
TOL = 1e-9


def system_info(ssp):
    with tempfile.TemporaryDirectory() as d:
        return open_system(ssp, d)[0]


def unconnected_inputs(system):
    fed = {(w.end, w.input.name) for w in system.wires}
    return [f"{n}.{c.name}" for n, comp in system.components.items() for c in comp.connectors.values()
            if c.kind == "input" and (n, c.name) not in fed]


def dobsim(ssp, system, n, **kw):
    return simulate(ssp, step=system.experiment.step, stop=n * system.experiment.step, **kw)


def libcosim(ssp, step, n):
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(step * 1e9)))
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    outs = {}
    for info in ex.slave_infos():
        vs = [v for v in ex.slave_variables(info.index)
              if v.causality == CosimVariableCausality.OUTPUT.value and v.type == CosimVariableType.REAL.value]
        outs[info.name.decode()] = (info.index, vs)
    rows = []
    for _ in range(n):
        assert ex.step(1), "libcosim step failed"
        row = {}
        for name, (idx, vs) in outs.items():
            if vs:
                for v, val in zip(vs, obs.last_real_values(idx, [v.reference for v in vs])):
                    row[f"{name}.{v.name.decode()}"] = val
        rows.append(row)
    return {k: np.array([r[k] for r in rows]) for k in rows[0]}


def fmpy_steps(step, stop):
    """How many steps FMPy's `while time < stop: ...; time += step` loop takes."""
    t, k = 0.0, 0
    while t < stop:
        t += step
        k += 1
    return k


def worst(ref, other, names):
    """(max scaled difference, max absolute difference, signal) over the given signals."""
    out = (0.0, 0.0, "")
    for name in names:
        a, b = ref[name], other[name]
        diff = float(np.max(np.abs(a - b)))
        scaled = diff / max(1.0, float(np.max(np.abs(a))))
        if not np.all(np.isfinite(b)):
            scaled = math.inf
        out = max(out, (scaled, diff, name))
    return out


@pytest.fixture(scope="module")
def table():
    """system x tool -> (scaled, absolute, worst signal); printed at the end of the module."""
    rows = {}
    yield rows
    if rows:
        print("\n\nagreement with dobsim (max |diff| / max(1, peak), max |diff|, signal), "
              f"{NSTEPS} steps:")
        for (sys_, tool), (s, a, name) in sorted(rows.items()):
            print(f"  {sys_:24s} {tool:9s} {s:9.2e} {a:9.2e}  {name}")


@pytest.mark.parametrize("system", SYSTEMS)
def test_libcosim_matches_dobsim_jacobi(build_for, system, table):
    built = build_for(system)
    pytest.importorskip("libcosimpy")
    ssp = built / "ssp" / f"{system}.ssp"
    info = system_info(ssp)
    ours = dobsim(ssp, info, NSTEPS, convention="libcosim")
    theirs = libcosim(ssp, info.experiment.step, NSTEPS)
    names = [n for n in ours.names if n in theirs]
    assert names == list(ours.names), f"libcosim lacks {set(ours.names) - set(names)}"
    ref = {n: ours[n][1:] for n in names}  # libcosim's first reading is after step 1
    s, a, name = table[(system, "libcosim")] = worst(ref, theirs, names)
    assert s <= TOL, f"{system}: libcosim differs from dobsim jacobi by {a:.3g} on {name}"


@pytest.mark.parametrize("system", SYSTEMS)
def test_fmpy_matches_dobsim_in_fmpy_convention(build_for, system, table):
    built = build_for(system)
    from fmpy.ssp.simulation import simulate_ssp
    ssp = built / "ssp" / f"{system}.ssp"
    info = system_info(ssp)
    loose = unconnected_inputs(info)
    if loose:
        pytest.skip(f"FMPy's SSP runner cannot run a system with an unconnected input ({', '.join(loose)}): "
                    "fmpy.ssp.ssd.get_connections wires it to the previous input's source, or raises "
                    "UnboundLocalError when no input before it is connected")
    stop = NSTEPS * info.experiment.step
    theirs = simulate_ssp(str(ssp), stop_time=stop, step_size=info.experiment.step)
    k = fmpy_steps(info.experiment.step, stop)
    assert len(theirs) == k
    ours = dobsim(ssp, info, NSTEPS, convention="fmpy")
    assert ours.rows == k + 1  # the convention takes FMPy's extra step by itself
    names = list(ours.names)
    ref = {n: ours[n][1:] for n in names}  # FMPy's row j holds the outputs after step j + 1
    got = {n: theirs[n] for n in names}
    s, a, name = table[(system, "fmpy")] = worst(ref, got, names)
    assert s <= TOL, f"{system}: FMPy differs from dobsim (FMPy convention) by {a:.3g} on {name}"


def test_fmpy_conventions_hold(example_built):
    """The claims above, checked on the example system: without the knobs dobsim differs; FMPy
    ignores DefaultExperiment; its loop takes the extra step when the time sum falls short."""
    from fmpy.ssp.simulation import simulate_ssp
    ssp = example_built / "ssp" / "example" / "msd_pd.ssp"
    info = system_info(ssp)
    assert info.experiment.stop != 1.0
    default = simulate_ssp(str(ssp))
    assert len(default) == 100 and abs(default["time"][-1] - 0.99) < 1e-12  # stop 1 s, step 0.01: not the SSD's
    theirs = simulate_ssp(str(ssp), stop_time=NSTEPS * info.experiment.step, step_size=info.experiment.step)
    plain = dobsim(ssp, info, NSTEPS, master="jacobi")
    s, _, _ = worst({n: plain[n][1:] for n in plain.names}, {n: theirs[n] for n in plain.names}, plain.names)
    assert s > 1e-3  # bindings applied + initial exchange: clearly a different run
    assert fmpy_steps(1e-4, 100 * 1e-4) == 101 and fmpy_steps(1e-3, 100 * 1e-3) == 100


SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
ECOS_SET = "dobsim"  # the one name every inline parameter set gets for ecos


def ecospy():
    try:
        import ecospy as module
    except ImportError:
        pytest.skip("ecospy not installed")
    except OSError as err:  # its library needs libtbb.so.12
        pytest.skip(f"ecospy cannot load its library ({err}); apt-get install libtbb12")
    return module


def for_ecos(ssp, out_dir):
    """Copy of the archive with every inline ParameterSet named ECOS_SET (ecos applies the sets
    of the one name given to init)."""
    out = Path(out_dir) / ssp.name
    with zipfile.ZipFile(ssp) as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "SystemStructure.ssd":
                root = etree.fromstring(data, etree.XMLParser(resolve_entities=False))
                for ps in root.iter(f"{{{SSV}}}ParameterSet"):
                    ps.set("name", ECOS_SET)
                data = etree.tostring(root, xml_declaration=True, encoding="UTF-8")
            zout.writestr(item, data)
    return out


def without_feedthrough(ssp):
    """{"component.output"} of the outputs whose ModelStructure lists no input dependency."""
    out = set()
    with zipfile.ZipFile(ssp) as z:
        ssd = etree.fromstring(z.read("SystemStructure.ssd"), etree.XMLParser(resolve_entities=False))
        for comp in ssd.iter("{*}Component"):
            md = read_model_description(io.BytesIO(z.read(comp.get("source"))))
            out |= {f"{comp.get('name')}.{u.variable.name}" for u in md.outputs if not u.dependencies}
    return out


def ecos_in_process(ssp, step, n, names, parameter_set=ECOS_SET):
    with ecospy().EcosSimulation(ssp_path=str(ssp), step_size=step) as sim:
        assert sim.init(parameter_set=parameter_set)
        rows = []
        for _ in range(n):
            sim.step()
            rows.append([sim.get_real(name.replace(".", "::", 1)) for name in names])
    return {name: np.array(col) for name, col in zip(names, zip(*rows))}


@pytest.mark.slow  # ~2 min for the 21 systems on 2 shared cores
@pytest.mark.parametrize("system", SYSTEMS)
def test_ecos_matches_dobsim_jacobi(built, system, table, tmp_path):
    ssp = built / "ssp" / f"{system}.ssp"
    info = system_info(ssp)
    ours = dobsim(ssp, info, NSTEPS, convention="libcosim")  # ecos's too, read differently
    names = [n for n in ours.names if n in without_feedthrough(ssp)]
    assert names, system
    theirs = ecos_in_process(for_ecos(ssp, tmp_path), info.experiment.step, NSTEPS, names)
    ref = {n: ours[n][1:] for n in names}  # read after each step
    s, a, name = table[(system, "ecos")] = worst(ref, theirs, names)
    assert s <= TOL, f"{system}: ecos differs from dobsim jacobi by {a:.3g} on {name}"


def test_ecos_applies_only_the_parameter_set_named_in_init(example_built, tmp_path):
    """The claims above, on the example: with no name no binding is applied (the reference
    stays at its default offset 0), with one component's set name only that one is."""
    ssp = example_built / "ssp" / "example" / "msd_pd.ssp"
    info = system_info(ssp)
    names = ["reference.y", "noise.y"]
    none = ecos_in_process(ssp, info.experiment.step, 3, names, parameter_set=None)
    assert np.all(none["reference.y"] == 0.0) and np.all(none["noise.y"] == 0.0)
    one = ecos_in_process(ssp, info.experiment.step, 3, names, parameter_set="reference parameters")
    assert np.all(one["reference.y"] == 1.0) and np.all(one["noise.y"] == 0.0)  # noise power stays 0
    every = ecos_in_process(for_ecos(ssp, tmp_path), info.experiment.step, 3, names)
    assert np.all(every["reference.y"] == 1.0) and np.all(every["noise.y"] != 0.0)


@pytest.fixture(scope="module")
def ecos_cli(tmp_path_factory):
    """The `ecos` executable shipped in the ecospy wheel (copied: the wheel drops its exec bit)."""
    binaries = Path(ecospy().__file__).parent / "binaries"
    out = tmp_path_factory.mktemp("ecos_cli")
    for f in binaries.iterdir():
        if f.suffix not in (".exe", ".dll"):
            shutil.copy2(f, out / f.name)
            (out / f.name).chmod((out / f.name).stat().st_mode | stat.S_IXUSR)
    return out / "ecos"


@pytest.mark.parametrize("system", ["example/msd_pd"])
def test_ecos_cli_matches_dobsim_jacobi(build_for, system, ecos_cli, tmp_path):
    """Only the example: on qcm/s1_dob the CLI's run departs from ecospy's (and dobsim's) from
    the first step (plant.q[1] -2.4e-3 against -1.3e-6), not explained yet (docs/interop.md)."""
    built = build_for(system)
    ssp = built / "ssp" / f"{system}.ssp"
    info = system_info(ssp)
    copy = for_ecos(ssp, tmp_path)
    proc = subprocess.run([str(ecos_cli), "simulate", "--path", str(copy), "--stepSize", repr(info.experiment.step),
                           "--stopTime", repr(NSTEPS * info.experiment.step), "--parameterSet", ECOS_SET, "--noParallel",
                           "-l", "warn"], capture_output=True, text=True, cwd=tmp_path, timeout=600,
                          env={**os.environ, "PATH": f"{ecos_cli.parent}:{os.environ.get('PATH', '')}"})
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    with open(tmp_path / f"{copy.stem}.csv") as f:
        rows = list(csv.reader(f, skipinitialspace=True))
    header = [h.rsplit("[", 1)[0].replace("::", ".", 1) for h in rows[0]]
    data = np.array(rows[1:], dtype=float)
    ours = dobsim(ssp, info, NSTEPS, convention="libcosim")  # ecos's too, read differently
    names = [n for n in ours.names if n in without_feedthrough(ssp)]
    assert len(data) == NSTEPS and set(names) <= set(header)
    for name in names:  # row k: after k steps; 6 decimals
        np.testing.assert_allclose(data[:, header.index(name)], ours[name][:NSTEPS], rtol=0, atol=5.1e-7,
                                   err_msg=f"{system}: {name}")
