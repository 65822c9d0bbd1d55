"""Every FMU that `dobsim build` writes is complete and valid; every SSP archive is laid out for
third-party tools."""
import zipfile
from importlib import metadata

import fmpy
import pytest
from fmpy.validation import validate_fmu

from dobsim.fmus.tooling.fmi2 import component_classes


def test_every_component_is_built(built):
    assert {p.stem for p in (built / "fmus").glob("*.fmu")} == set(component_classes())


def test_every_fmu_validates_with_no_message(built):
    problems = {p.name: validate_fmu(str(p)) for p in sorted((built / "fmus").glob("*.fmu"))}
    assert problems and all(v == [] for v in problems.values()), {k: v for k, v in problems.items() if v}
    for p in (built / "fmus").glob("*.fmu"):
        fmpy.read_model_description(str(p), validate=True)


def test_model_structure_lists_true_dependencies(built):
    plant = fmpy.read_model_description(str(built / "fmus" / "MassSpringDamper.fmu"))
    assert {u.variable.name: u.dependencies for u in plant.outputs} == {"x": [], "v": []}
    ctrl = fmpy.read_model_description(str(built / "fmus" / "PdController.fmu"))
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


def test_fmus_bundle_only_the_code_they_import_and_its_requirements(built):
    with zipfile.ZipFile(built / "fmus" / "MassSpringDamper.fmu") as z:
        names = z.namelist()
        reqs = z.read("resources/requirements.txt").decode().split()
    assert "resources/plants/mass_spring_damper.py" in names
    assert "resources/fmus/_component.py" in names
    assert not [n for n in names if n.startswith("resources/controllers/")]
    assert "resources/plants/qcm.py" not in names and "resources/fmus/pd_controller.py" not in names
    assert reqs == [f"numpy=={metadata.version('numpy')}"]
    with zipfile.ZipFile(built / "fmus" / "Ac2nnController.fmu") as z:  # imports another wrapper
        names = z.namelist()
    assert {"resources/fmus/oadp_controller.py", "resources/controllers/oadp.py",
            "resources/controllers/ac2nn.py", "resources/plants/planar_arm2.py"} <= set(names)


def test_requirements_follow_imports_in_functions_too(tmp_path, monkeypatch):
    """An import inside a function counts (the code may run); a project module is followed."""
    from dobsim.fmus.tooling import deps
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "helper.py").write_text("import json\n\ndef f():\n    import scipy.linalg\n")
    wrapper = tmp_path / "pkg" / "wrapper.py"
    wrapper.write_text("import numpy as np\nfrom pkg import helper\n")
    monkeypatch.setattr(deps, "ROOT", tmp_path)
    needed = deps.needs(wrapper)
    assert needed.modules == ("pkg/__init__.py", "pkg/helper.py")
    assert needed.requirements == (f"numpy=={metadata.version('numpy')}", f"scipy=={metadata.version('scipy')}")


@pytest.mark.parametrize("ssp", ["example/msd_pd.ssp"])
def test_ssp_archive_layout(built, ssp):
    names = zipfile.ZipFile(built / "ssp" / ssp).namelist()
    assert names[0] == "SystemStructure.ssd"
    assert all(n == "SystemStructure.ssd" or n.startswith("resources/") for n in names)
