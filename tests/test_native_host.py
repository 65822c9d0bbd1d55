"""Every FMU `dobsim build` makes runs in a native (non-Python) FMI host, with no environment.

tests/native_host.c (FMI 2.0) and tests/native_host3.c (FMI 3.0), compiled once per session
(tests/conftest.py), are run under
`env -i` (no PATH, no PYTHONHOME, no LD_PRELOAD) over every built FMU in one process, the way
a co-simulation tool loads several. Its outputs must equal, bit for bit, the same call
sequence run in-process through fmpy (a Python host): same code, same interpreter.
"""
import ctypes
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave

from dobsim.fmus.tooling import loader, native
from dobsim.orchestrator.check.checker import elf_dynamic
from dobsim.orchestrator.check.fmi3 import FMI3_CS_FUNCTIONS

STEP, NSTEPS = 1e-3, 5

pytestmark = pytest.mark.skipif(bool(native.supported()), reason=native.supported() or "")


def _unpack(fmu_dir, root, real_type):
    """[(dir, model description, output VRs of real_type)] for every FMU in fmu_dir, unzipped."""
    out = []
    for fmu in sorted(fmu_dir.glob("*.fmu")):
        d = root / fmu.stem
        with zipfile.ZipFile(fmu) as z:
            z.extractall(d)
        md = read_model_description(str(fmu))
        vrs = [v.valueReference for v in md.modelVariables if v.causality == "output" and v.type == real_type]
        out.append((d, md, vrs))
    assert out, f"no FMUs built in {fmu_dir}"
    return out


@pytest.fixture(scope="session")
def unpacked(built, tmp_path_factory):
    """[(dir, model description, Real output VRs)] for every built FMU, unzipped once."""
    return _unpack(built / "fmus", tmp_path_factory.mktemp("unpacked"), "Real")


@pytest.fixture(scope="session")
def unpacked3(built3, tmp_path_factory):
    """The same for every FMI 3.0 FMU (Float64 output VRs; an array is one VR)."""
    return _unpack(built3 / "fmus3", tmp_path_factory.mktemp("unpacked3"), "Float64")


def run_native(exe, fmus, steps=NSTEPS, options=(), env=()):
    """Run the native host under `env -i` (plus env); with "-u" each FMU is (dir, md, vrs, inputs)."""
    args = [str(exe), *options, repr(STEP), str(steps)]
    for d, md, vrs, *inputs in fmus:
        args += [str(d), md.coSimulation.modelIdentifier, md.guid, str(len(vrs)), *map(str, vrs)]
        if "-u" in options:
            args += [str(len(inputs[0])), *map(str, inputs[0])]
    return subprocess.run(["env", "-i", *env, *args], capture_output=True, text=True, timeout=300)


def parse(stdout):
    rows = {}
    for line in stdout.splitlines():
        model, *values = line.split()
        rows.setdefault(model, []).append([float(v) for v in values])
    return {m: np.array(r) for m, r in rows.items()}


def run_fmpy(d, md, vrs, steps=NSTEPS, inputs=()):
    """The native host's call sequence through fmpy; inputs are fed 1 - (first output) as with -u."""
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(d), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="fmpy")
    fmu.instantiate()
    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        rows, t = [], 0.0
        for k in range(steps + 1):
            rows.append([t, *(fmu.getReal(vrs) if vrs else [])])
            if k < steps:
                if inputs:
                    fmu.setReal(list(inputs), [1.0 - rows[-1][1]] * len(inputs))
                fmu.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
                t = (k + 1) * STEP
        fmu.terminate()
    finally:
        fmu.freeInstance()
    return np.array(rows)


def n_values(md, vrs):
    """Number of values behind vrs (an FMI 3.0 array contributes all its elements)."""
    by_vr = {v.valueReference: v for v in md.modelVariables}
    return sum(int(np.prod([int(d.start) for d in by_vr[vr].dimensions])) for vr in vrs)


def run_native3(exe, fmus, steps=NSTEPS):
    args = [str(exe), repr(STEP), str(steps)]
    for d, md, vrs in fmus:
        args += [str(d), md.coSimulation.modelIdentifier, md.guid, str(n_values(md, vrs)), str(len(vrs)),
                 *map(str, vrs)]
    return subprocess.run(["env", "-i", *args], capture_output=True, text=True, timeout=300)


def run_fmpy3(d, md, vrs, steps=NSTEPS):
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=str(d), modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="fmpy")
    fmu.instantiate()
    try:
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
        rows, t = [], 0.0
        for k in range(steps + 1):
            rows.append([t, *(fmu.getFloat64(vrs, nValues=n_values(md, vrs)) if vrs else [])])
            if k < steps:
                fmu.doStep(currentCommunicationPoint=t, communicationStepSize=STEP)
                t = (k + 1) * STEP
        fmu.terminate()
    finally:
        fmu.freeInstance()
    return np.array(rows)


def assert_loader_and_shim(unpacked, folder):
    """<model>.so is the entry library (no libpython in DT_NEEDED: it finds one at run time);
    pythonfmu's binary beside it needs the shim first, then libpython by soname, found through
    the run path $ORIGIN only (no path of the building machine)."""
    patchelf = native.patchelf_executable()
    for d, md, _ in unpacked:
        model = md.coSimulation.modelIdentifier
        lib = d / "binaries" / folder
        entry = subprocess.run([patchelf, "--print-needed", str(lib / f"{model}.so")],
                               capture_output=True, text=True, check=True).stdout.split()
        assert not [n for n in entry if n.startswith("libpython")], (model, entry)
        real = lib / loader.real_name(model)
        needed = subprocess.run([patchelf, "--print-needed", str(real)],
                                capture_output=True, text=True, check=True).stdout.split()
        assert needed[:2] == [native.shim_name(model), native.python_library()[1]], (model, needed)
        rpath = subprocess.run([patchelf, "--print-rpath", str(real)],
                               capture_output=True, text=True, check=True).stdout.strip()
        assert rpath == "$ORIGIN", (model, rpath)
        assert (lib / native.shim_name(model)).exists(), model


def test_every_fmu_carries_the_loader_and_the_shim(unpacked):
    assert_loader_and_shim(unpacked, "linux64")


def test_every_fmu_runs_in_a_native_host_with_a_clean_environment(native_host, unpacked):
    proc = run_native(native_host, unpacked)
    assert proc.returncode == 0, f"native host failed (rc={proc.returncode}):\n{proc.stderr[-3000:]}"
    got = parse(proc.stdout)
    for d, md, vrs in unpacked:
        model = md.coSimulation.modelIdentifier
        assert model in got, f"{model}: no output from the native host\n{proc.stderr[-2000:]}"
        assert got[model].shape == (NSTEPS + 1, 1 + len(vrs)), model
        expected = run_fmpy(d, md, vrs)
        # identical code in the identical interpreter: bit-for-bit equality
        np.testing.assert_array_equal(got[model], expected, err_msg=model)


def test_every_fmi3_fmu_carries_the_loader_and_the_shim(unpacked3):
    """The same for FMI 3.0: the entry library speaks FMI 3.0, pythonfmu3's binary is beside it."""
    assert_loader_and_shim(unpacked3, "x86_64-linux")


def test_the_fmi3_entry_library_exports_what_pythonfmu3s_binary_exports(unpacked3):
    """Every fmi3 function of pythonfmu3's binary (fmpy resolves them all on opening an FMU),
    the co-simulation ones `dobsim check` requires among them."""
    for d, md, _ in unpacked3:
        model = md.coSimulation.modelIdentifier
        lib = d / "binaries" / "x86_64-linux"
        entry, real = ({n for n in elf_dynamic(so)[0] if n.startswith("fmi")}
                       for so in (lib / f"{model}.so", lib / loader.real_name(model)))
        assert entry == real, (model, sorted(entry ^ real))
        assert set(FMI3_CS_FUNCTIONS) <= entry, (model, sorted(set(FMI3_CS_FUNCTIONS) - entry))


def test_every_fmi3_call_on_a_null_instance_is_an_error(unpacked3):
    """As for FMI 2.0: a host that ignores a NULL from fmi3InstantiateCoSimulation gets
    fmi3Error from every call, not a crash (the entry library loads nothing for that)."""
    d, md, _ = unpacked3[0]
    entry = ctypes.CDLL(str(d / "binaries" / "x86_64-linux" / f"{md.coSimulation.modelIdentifier}.so"))
    forwarded = loader.fmi3_functions()[1]
    assert {"fmi3DoStep", "fmi3GetFloat64", "fmi3SetFMUState"} <= {n for n, _, _ in forwarded}
    for name, params, _ in forwarded:
        function = getattr(entry, name)
        function.restype = ctypes.c_int
        function.argtypes = [ctypes.c_void_p] * (1 + (params.count(",") + 1 if params else 0))
        assert function(*[None] * len(function.argtypes)) == 3, name  # fmi3Error


def test_every_fmi3_fmu_runs_in_a_native_host_with_a_clean_environment(native_host3, unpacked3):
    proc = run_native3(native_host3, unpacked3)
    assert proc.returncode == 0, f"native FMI 3.0 host failed (rc={proc.returncode}):\n{proc.stderr[-3000:]}"
    got = parse(proc.stdout)
    for d, md, vrs in unpacked3:
        model = md.coSimulation.modelIdentifier
        assert model in got, f"{model}: no output from the native host\n{proc.stderr[-2000:]}"
        assert got[model].shape == (NSTEPS + 1, 1 + n_values(md, vrs)), model
        np.testing.assert_array_equal(got[model], run_fmpy3(d, md, vrs), err_msg=model)


def test_unpatched_binary_fails_cleanly_in_a_native_host(native_host, unpacked, tmp_path):
    """The control: without the shim and libpython entries pythonfmu's binary cannot load; the
    entry library reports that through the FMI logger and fmi2Instantiate returns NULL."""
    d, md, vrs = unpacked[0]
    model = md.coSimulation.modelIdentifier
    copy = tmp_path / model
    shutil.copytree(d, copy)
    so = copy / "binaries" / "linux64" / loader.real_name(model)
    subprocess.run([native.patchelf_executable(), "--remove-needed", native.shim_name(model),
                    "--remove-needed", native.python_library()[1], str(so)], check=True)
    proc = run_native(native_host, [(copy, md, vrs)], steps=1)
    assert proc.returncode == 6, proc.stderr  # the host's code for fmi2Instantiate == NULL
    assert f"[{model}] logStatusError status=3" in proc.stderr, proc.stderr
    assert "undefined symbol" in proc.stderr and "Py" in proc.stderr, proc.stderr


def test_drop_unload_hook_leaves_other_libraries_alone(tmp_path, native_host):
    """drop_unload_hook only edits a library with pythonfmu's hook as the last fini entry."""
    assert native.drop_unload_hook(native_host) is False  # an executable without the hook
    text = tmp_path / "x.txt"
    text.write_text("not an ELF file")
    assert native.drop_unload_hook(text) is False
    assert text.read_text() == "not an ELF file"


def by_model(unpacked, model):
    (found,) = [u for u in unpacked if u[1].coSimulation.modelIdentifier == model]
    return found


def real_inputs(md):
    return [v.valueReference for v in md.modelVariables if v.causality == "input" and v.type == "Real"]


def test_two_threads_step_two_instances_each_as_fmpy_does(native_host, unpacked):
    """Two instances of one FMU, each set, stepped and read from its own host thread (no
    Python thread state in either): every row equals the same calls made through fmpy."""
    d, md, vrs = by_model(unpacked, "MassSpringDamper")
    inputs = real_inputs(md)
    steps = 200
    proc = run_native(native_host, [(d, md, vrs, inputs)] * 2, steps=steps, options=("-t", "-u"))
    assert proc.returncode == 0, f"native host failed (rc={proc.returncode}):\n{proc.stderr[-3000:]}"
    got = parse(proc.stdout)
    assert sorted(got) == ["MassSpringDamper.1", "MassSpringDamper.2"], sorted(got)
    expected = run_fmpy(d, md, vrs, steps=steps, inputs=inputs)
    assert np.ptp(expected[:, 1]) > 0, "the feedback must move the state"
    for name, rows in got.items():
        np.testing.assert_array_equal(rows, expected, err_msg=name)


def test_two_threads_start_two_different_fmus_at_once(native_host, unpacked):
    """Two FMUs (two pythonfmu copies) instantiated at the same time from two host threads:
    only one starts Python, and both step as through fmpy. Repeated: the start is a race."""
    (d1, md1, vrs1), (d2, md2, vrs2) = by_model(unpacked, "MassSpringDamper"), by_model(unpacked, "PdController")
    inputs = real_inputs(md1)
    steps = 50
    expected = {"MassSpringDamper.1": run_fmpy(d1, md1, vrs1, steps=steps, inputs=inputs),
                "PdController.2": run_fmpy(d2, md2, vrs2, steps=steps)}
    for attempt in range(3):
        proc = run_native(native_host, [(d1, md1, vrs1, inputs), (d2, md2, vrs2, [])], steps=steps,
                          options=("-t", "-u"))
        assert proc.returncode == 0, f"attempt {attempt}: rc={proc.returncode}\n{proc.stderr[-3000:]}"
        got = parse(proc.stdout)
        assert sorted(got) == sorted(expected), (attempt, sorted(got))
        for name, rows in got.items():
            np.testing.assert_array_equal(rows, expected[name], err_msg=f"{name}, attempt {attempt}")


def bindings(stderr, model, symbol):
    """The libraries the references of `model`'s pythonfmu binary to `symbol` were bound to
    (LD_DEBUG=bindings)."""
    return {line.split(" to ")[1].split(" [")[0] for line in stderr.splitlines()
            if f"/{loader.real_name(model)} [" in line and line.rstrip().endswith(f"`{symbol}'")}


def test_the_thread_state_shim_serves_native_hosts_and_stays_out_of_python_hosts(native_host, unpacked, tmp_path):
    """The model's PyGILState_Ensure binds to a dobsim shim in a native host (for an FMU loaded
    after Python started too, through the first shim) and to libpython in a Python host."""
    first, second = by_model(unpacked, "MassSpringDamper"), by_model(unpacked, "PdController")
    proc = run_native(native_host, [first, second], steps=1, env=("LD_DEBUG=bindings",))
    assert proc.returncode == 0, proc.stderr[-3000:]
    for d, md, _ in (first, second):
        targets = bindings(proc.stderr, md.coSimulation.modelIdentifier, "PyGILState_Ensure")
        assert len(targets) == 1 and next(iter(targets)).endswith("_pyhome.so"), (md.modelName, targets)

    d, md, vrs = first
    script = tmp_path / "host.py"
    script.write_text(f"from test_native_host import run_fmpy\nfrom fmpy import read_model_description\n"
                      f"run_fmpy({str(d)!r}, read_model_description({str(d / 'modelDescription.xml')!r}), "
                      f"{vrs!r}, steps=1)\n")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "LD_DEBUG": "bindings",
                               "PYTHONPATH": os.pathsep.join([str(Path(__file__).parent), os.environ.get("PYTHONPATH", "")])})
    assert proc.returncode == 0, proc.stderr[-3000:]
    targets = bindings(proc.stderr, md.coSimulation.modelIdentifier, "PyGILState_Ensure")
    assert len(targets) == 1 and not next(iter(targets)).endswith("_pyhome.so"), targets
