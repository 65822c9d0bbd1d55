"""Every FMU that `dobsim build` writes is complete and valid; every SSP archive is laid out for
third-party tools."""
import zipfile

import fmpy
import pytest
from fmpy.validation import validate_fmu

from fmus.build import component_classes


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


def test_fmus_bundle_their_code_and_requirements(built):
    names = zipfile.ZipFile(built / "fmus" / "MassSpringDamper.fmu").namelist()
    assert "resources/plants/mass_spring_damper.py" in names
    assert "resources/fmus/_component.py" in names
    assert "resources/requirements.txt" in names


@pytest.mark.parametrize("ssp", ["example/msd_pd.ssp"])
def test_ssp_archive_layout(built, ssp):
    names = zipfile.ZipFile(built / "ssp" / ssp).namelist()
    assert names[0] == "SystemStructure.ssd"
    assert all(n == "SystemStructure.ssd" or n.startswith("resources/") for n in names)
