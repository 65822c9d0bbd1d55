"""Every FMU that `dobsim build` writes is complete and valid; every SSP archive is laid out for
third-party tools."""
import importlib.util
import os
import re
import subprocess
import sys
import zipfile
from importlib import metadata

import fmpy
import pytest
from fmpy.validation import validate_fmu

from dobsim.fmus.tooling.pipeline import component_classes


def test_every_component_is_built(built):
    assert {p.stem for p in (built / "fmus").glob("*.fmu")} == set(component_classes())


def test_every_fmu_validates_with_no_message(built):
    problems = {p.name: validate_fmu(str(p)) for p in sorted((built / "fmus").glob("*.fmu"))}
    assert problems and all(v == [] for v in problems.values()), {k: v for k, v in problems.items() if v}
    for p in (built / "fmus").glob("*.fmu"):
        fmpy.read_model_description(str(p), validate=True)


def test_model_structure_lists_true_dependencies(example_built):
    plant = fmpy.read_model_description(str(example_built / "fmus" / "MassSpringDamper.fmu"))
    assert {u.variable.name: u.dependencies for u in plant.outputs} == {"x": [], "v": []}
    ctrl = fmpy.read_model_description(str(example_built / "fmus" / "PdController.fmu"))
    (out,) = ctrl.outputs
    assert sorted(v.name for v in out.dependencies) == ["r", "v", "x"]
    assert {u.variable.name for u in ctrl.initialUnknowns} == {"F"}


def test_variables_have_descriptions_units_and_explicit_variability(built):
    for p in (built / "fmus").glob("*.fmu"):
        md = fmpy.read_model_description(str(p))
        units = {u.name for u in md.unitDefinitions}
        for v in md.modelVariables:
            assert v.description, f"{p.name}: {v.name} has no description"
            assert v.unit is None or v.unit in units
            if v.causality == "parameter":
                assert v.variability in ("fixed", "tunable")


def _bundled(fmu):
    """(private package name, its files relative to it, requirements) of a built FMU."""
    with zipfile.ZipFile(fmu) as z:
        names = z.namelist()
        reqs = z.read("resources/requirements.txt").decode().split()
    (private,) = {n.split("/")[1] for n in names if n.startswith("resources/_dobsim_")}
    files = {n.removeprefix(f"resources/{private}/") for n in names if n.startswith(f"resources/{private}/")}
    return private, files, reqs


def test_fmus_bundle_only_the_code_they_import_and_its_requirements(built):
    private, files, reqs = _bundled(built / "fmus" / "MassSpringDamper.fmu")
    assert private.startswith("_dobsim_MassSpringDamper_")
    assert {"__init__.py", "plants/mass_spring_damper.py", "fmus/_component.py"} <= files
    assert not [n for n in files if n.startswith("controllers/")]
    assert "plants/qcm.py" not in files and "fmus/pd_controller.py" not in files
    assert reqs == [f"numpy=={metadata.version('numpy')}"]
    _, files, _ = _bundled(built / "fmus" / "Ac2nnController.fmu")  # imports another wrapper
    assert {"fmus/oadp_controller.py", "controllers/oadp.py", "controllers/ac2nn.py", "plants/planar_arm2.py"} <= files


def test_bundled_code_imports_only_its_private_package(built):
    """No bundled file or entry script names the installed dobsim: an FMU never clashes with it,
    and two builds of other code never share modules in one process."""
    for fmu in sorted((built / "fmus").glob("*.fmu")) + sorted((built / "fmus3").glob("*.fmu")):
        private, _, _ = _bundled(fmu)
        with zipfile.ZipFile(fmu) as z:
            for name in z.namelist():
                if name.endswith(".py") and "/pythonfmu" not in name:
                    text = z.read(name).decode()
                    assert not re.search(r"^\s*(from|import)\s+dobsim\b", text, re.M), f"{fmu.name}: {name}"
    privates = {_bundled(f)[0] for f in (built / "fmus").glob("*.fmu")} | {_bundled(f)[0] for f in (built / "fmus3").glob("*.fmu")}
    assert len(privates) == len(list((built / "fmus").glob("*.fmu"))) + len(list((built / "fmus3").glob("*.fmu")))


@pytest.mark.parametrize("folder", ["fmus", "fmus3"])
def test_fmus_carry_checked_bytecode_and_import_pythonfmus_builder_lazily(example_built, folder, tmp_path):
    """Each bundled Python file has its bytecode for this interpreter, checked against the
    source's hash (PEP 552), so a host unpacking the FMU for every run does not compile it again;
    the bundled pythonfmu imports its builder on first use only."""
    fmu = example_built / folder / "MassSpringDamper.fmu"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path)
        sources = [n for n in z.namelist() if n.startswith("resources/") and n.endswith(".py")]
    assert sources
    for name in sources:
        folder_, _, file = name.rpartition("/")
        pyc = (tmp_path / folder_ / "__pycache__" / f"{file[:-3]}.{sys.implementation.cache_tag}.pyc").read_bytes()
        source = (tmp_path / name).read_bytes()
        assert pyc[:16] == importlib.util.MAGIC_NUMBER + b"\x03\0\0\0" + importlib.util.source_hash(source), name
    package = "pythonfmu" if folder == "fmus" else "pythonfmu3"
    probe = (f"import sys; import {package}; assert '{package}.builder' not in sys.modules; "
             f"assert {package}.FmuBuilder.__name__ == 'FmuBuilder'")
    proc = subprocess.run([sys.executable, "-v", "-c", probe], cwd=tmp_path / "resources",
                          capture_output=True, text=True, env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"})
    assert proc.returncode == 0, proc.stderr[-2000:]
    slave = f"{package}/__pycache__/fmi{'2' if folder == 'fmus' else '3'}slave.{sys.implementation.cache_tag}.pyc"
    assert f"code object from '{tmp_path / 'resources' / slave}'" in proc.stderr  # not compiled from source


def test_requirements_follow_imports_in_functions_too(tmp_path, monkeypatch):
    """An import inside a function counts (the code may run); a module of the followed package is
    bundled and followed in turn."""
    from dobsim.fmus.tooling import deps
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "helper.py").write_text("import json\n\ndef f():\n    import scipy.linalg\n")
    wrapper = tmp_path / "pkg" / "wrapper.py"
    wrapper.write_text("import numpy as np\nfrom pkg import helper\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    needed = deps.needs(wrapper, package="pkg")
    assert needed.modules == ("pkg/helper.py",)
    assert needed.requirements == (f"numpy=={metadata.version('numpy')}", f"scipy=={metadata.version('scipy')}")


def test_imports_are_rewritten_to_the_private_name():
    from dobsim.fmus.tooling import deps
    src = "from dobsim.plants.qcm import A\n    from dobsim import errors\nimport dobsim.x as y\nx = 'dobsim.plants'\n"
    assert deps.rewrite_imports(src, "_p") == ("from _p.plants.qcm import A\n    from _p import errors\n"
                                               "import _p.x as y\nx = 'dobsim.plants'\n")
    with pytest.raises(ValueError, match="without 'as'"):
        deps.rewrite_imports("import dobsim.plants\n", "_p", label="w.py")


@pytest.mark.parametrize("ssp", ["example/msd_pd.ssp"])
def test_ssp_archive_layout(example_built, ssp):
    names = zipfile.ZipFile(example_built / "ssp" / ssp).namelist()
    assert names[0] == "SystemStructure.ssd"
    assert all(n == "SystemStructure.ssd" or n.startswith("resources/") for n in names)
