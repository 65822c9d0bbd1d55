"""Each FMU is read once: a run parses each FMU file once (dobsim's reader, then fmpy's
ModelDescription from the same file), ``dobsim check`` parses an FMU inside an SSP once and
extracts nothing but the SSP, and a sweep's probe loads no FMU binary in the driver.

The calls are counted with :func:`sys.setprofile` (every Python-level call of the functions
named), not by replacing them.
"""
from __future__ import annotations

import collections
import ctypes
import sys
import warnings

import fmpy.model_description
import fmpy.validation
import pytest

from dobsim.orchestrator import archive, fmu, fmumodel

# what reading, extracting and loading an FMU goes through
WATCHED = {
    fmumodel.read_model_description.__code__: "dobsim parse",
    fmpy.model_description.read_model_description.__code__: "fmpy parse",
    fmpy.validation.validate_fmu.__code__: "fmpy validate_fmu",
    archive.safe_extract.__code__: "extract",
    fmu.unpacked.__code__: "unpack",
    ctypes.CDLL.__init__.__code__: "dlopen",
}


def calls(fn):
    """(fn's result, Counter of the WATCHED calls made while it ran; extractions keyed by the
    archive's suffix)."""
    seen = collections.Counter()

    def profile(frame, event, arg):
        if event == "call" and frame.f_code in WATCHED:
            what = WATCHED[frame.f_code]
            if what == "extract":
                what += " " + str(frame.f_locals["archive"]).rsplit(".", 1)[-1]
            seen[what] += 1
    sys.setprofile(profile)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)  # the loop's unconnected inputs
            out = fn()
    finally:
        sys.setprofile(None)
    return out, seen


@pytest.fixture(scope="module")
def two_files_three_components(tmp_path_factory):
    """Counter -> gain -> gain2: three components over two FMU files (Gain used twice)."""
    from cfmu import build
    from cfmu.system import make_ssp
    out = tmp_path_factory.mktemp("read_once")
    fmus = {n: build(n, out) for n in ("Counter", "Gain")}
    return make_ssp(out / "chain.ssp", {"counter": fmus["Counter"], "gain": fmus["Gain"], "gain2": fmus["Gain"]},
                    [("counter.count", "gain.u"), ("gain.y", "gain2.u")], stop=1.0, step=0.1)


def test_a_run_parses_each_fmu_file_once(two_files_three_components):
    from dobsim.orchestrator.execution import simulate
    res, seen = calls(lambda: simulate(two_files_three_components, stop=0.3))
    assert list(res["gain2.y"]) == [0.0, 1.0, 2.0, 3.0]  # Counter's count through k = -1 twice
    assert seen["dobsim parse"] == 2 and seen["fmpy parse"] == 2 and seen["fmpy validate_fmu"] == 0
    # each instance asks for its unpacked copy; a file is extracted at most once per process
    assert seen["extract ssp"] == 1 and seen["unpack"] == 3 and seen["extract fmu"] <= 2


def test_check_parses_an_fmu_inside_an_ssp_once_and_extracts_only_the_ssp(two_files_three_components):
    from dobsim.orchestrator.check.checker import check_paths
    problems, seen = calls(lambda: check_paths([two_files_three_components], dynamic=False))
    assert [p for p in problems if p.severity == "error"] == []
    assert seen["dobsim parse"] == 2 and seen["fmpy parse"] == 2 and seen["fmpy validate_fmu"] == 0
    assert seen["extract ssp"] == 1 and seen["extract fmu"] == 0 and seen["dlopen"] == 0


def test_the_sweep_probe_loads_no_fmu_binary(two_files_three_components):
    from dobsim.orchestrator.campaign.engine import _probe
    from dobsim.orchestrator.execution import Execution
    (names, seeds), seen = calls(lambda: _probe(two_files_three_components, {}, {}, []))
    assert seen["dlopen"] == 0 and seen["unpack"] == 0 and seen["extract fmu"] == 0
    assert seen["dobsim parse"] == 2 and seen["fmpy parse"] == 2
    ex = Execution(two_files_three_components)  # the same columns as a loaded system's
    try:
        assert names == ex.names + ex.string_names and seeds == ex.metadata()["seeds"]
    finally:
        ex.close()


@pytest.mark.parametrize("fmi3", [False, True], ids=["fmi2", "fmi3"])
def test_the_function_table_read_from_annotations_is_fmpys(tmp_path, fmi3):
    """fmu.function_table (once per library, without inspect.signature) gives every FMI
    function the argument names, argument types and result type fmpy's own builder gives it,
    for the co-simulation and the Model Exchange classes, on a C FMU exporting both."""
    from fmpy.fmi2 import FMU2Model, FMU2Slave
    from fmpy.fmi3 import FMU3Model, FMU3Slave
    from cfmu import build, build3
    path = (build3 if fmi3 else build)("VanDerPol3" if fmi3 else "VanDerPol", tmp_path)
    folder = archive.safe_extract(path, tmp_path / "unpacked")
    model, _ = fmumodel.read_fmu(path)
    for cls in ((FMU3Slave, FMU3Model) if fmi3 else (FMU2Slave, FMU2Model)):
        slave = cls(guid=model.guid, unzipDirectory=str(folder), modelIdentifier=model.model_identifier)
        theirs = {k: (f.argnames, list(f.argtypes), f.restype) for k, f in slave._functions.items()}
        ours = fmu.function_table(cls, slave.dll)
        assert {k: (f.argnames, list(f.argtypes), f.restype) for k, f in ours.items()} == theirs
        assert list(ours) == list(theirs) and len(ours) > 30
