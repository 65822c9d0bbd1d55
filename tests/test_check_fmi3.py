"""`dobsim check` on FMI 3.0 co-simulation FMUs: every built one passes (also under --strict),
and hand-edited copies of a real one (build/fmus3/EkfDob4.fmu: array parameters, inputs and
outputs, InitialUnknowns with dependencies) are reported under exactly the rules they break.

Broken SSP 2.0 systems (build/ssp3/oadp/oadp.ssp: array connectors of FMI 3.0 components) are
reported by the reader the runner uses (orchestrator.system.open_system), as SSP 1.0 ones are.

Where fmpy's own validation sees the fault too, its ``fmpy-validate`` line is part of the
expected set; where it does not (a dependency on a value reference that names no variable, a
Dimension that does not fit its start values), only dobsim's rule is.
"""
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import fmpy
import pytest
from lxml import etree

from dobsim.orchestrator import check

BINARY = "binaries/x86_64-linux/EkfDob4.so"


def rewrite(src, dst, member, edit):
    """Copy the zip src to dst with member's bytes replaced by edit(bytes)."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            zout.writestr(item, edit(data) if item.filename == member else data)
    return dst


def edit_md(src, dst, fn):
    def edit(data):
        root = etree.fromstring(data)
        fn(root)
        return etree.tostring(root, xml_declaration=True, encoding="UTF-8")
    return rewrite(src, dst, "modelDescription.xml", edit)


def var(root, name):
    (el,) = root.xpath(f'ModelVariables/*[@name="{name}"]')
    return el


def unknown(root, tag, name):
    (el,) = root.xpath(f'ModelStructure/{tag}[@valueReference="{var(root, name).get("valueReference")}"]')
    return el


def report(problems):
    return "\n".join(map(str, problems)) or "(no problem)"


@pytest.fixture(scope="module")
def ekf(built):
    path = built / "fmus3" / "EkfDob4.fmu"
    root = etree.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))
    assert root.get("fmiVersion") == "3.0" and var(root, "R").find("Dimension") is not None
    return path


def test_every_built_fmi3_fmu_and_system_passes_also_strict(built):
    """Issue 14, acceptance 1: static rules, fmpy's validation and the smoke run, all silent on
    build/fmus3 and on the systems of build/ssp3 (SSP 1.0 and 2.0)."""
    fmus = sorted((built / "fmus3").glob("*.fmu"))
    systems = sorted((built / "ssp3").rglob("*.ssp"))
    assert len(fmus) > 40 and len(systems) > 20
    assert any(b'version="2.0"' in zipfile.ZipFile(s).read("SystemStructure.ssd")[:1000] for s in systems)
    problems = check.check_paths(fmus + systems, strict=True)
    assert problems == [], report(problems)


def _drop(tag, name):
    def fn(root):
        u = unknown(root, tag, name)
        u.getparent().remove(u)
    return fn


def _depends(tag, name, on):
    """The <tag> of variable name depends on the value reference of variable on (or on vr 999)."""
    def fn(root):
        u = unknown(root, tag, name)
        u.set("dependencies", var(root, on).get("valueReference") if on else "999")
        u.set("dependenciesKind", "dependent")
    return fn


def _int_continuous(root):
    v = var(root, "flag")
    v.tag = "Int32"
    v.set("variability", "continuous")
    v.attrib.pop("unit", None)


def _dimension_by_reference(root):
    d = var(root, "R").find("Dimension")
    del d.attrib["start"]
    d.set("valueReference", var(root, "dt").get("valueReference"))


EDITS = {  # what is edited: (edit, the exact set of rules reported, words of one of dobsim's problems)
    "parameter made continuous": (lambda r: var(r, "dt").set("variability", "continuous"),
                                  {"causality-variability"},
                                  ('variable "dt"', 'causality="parameter"', 'variability="continuous"')),
    "input with initial=calculated": (lambda r: var(r, "y").set("initial", "calculated"),
                                      {"causality-variability-initial", "start", "fmpy-validate"},
                                      ('variable "y"', 'initial="calculated"', "allowed: exact")),
    "Int32 output made continuous": (_int_continuous, {"variability-type", "fmpy-validate"},
                                     ('variable "flag"', "Int32", 'variability="continuous"')),
    "output missing from ModelStructure": (_drop("Output", "qd_hat"), {"model-structure-outputs", "fmpy-validate"},
                                           ('variable "qd_hat"', "listed 0 times as ModelStructure/Output")),
    "dependency on an unknown value reference": (_depends("Output", "q_hat", None), {"model-structure-outputs"},
        ('ModelStructure/Output "q_hat"', "dependency 999 (no such variable)")),
    "output depending on an output": (_depends("Output", "q_hat", "flag"), {"model-structure-outputs"},
                                      ('ModelStructure/Output "q_hat"', "(flag) is not an input, state, parameter")),
    "initial unknown missing": (_drop("InitialUnknown", "xi_hat"),
                                {"model-structure-initial-unknowns", "fmpy-validate"},
                                ('variable "xi_hat"', "missing from ModelStructure/InitialUnknown")),
    "initial unknown depending on an output": (_depends("InitialUnknown", "q_hat", "xi_hat"),
                                               {"model-structure-initial-unknowns"},
                                               ('InitialUnknown "q_hat"', "(xi_hat) is not an input")),
    "no independent variable": (lambda r: var(r, "time").set("causality", "local"), {"independent", "fmpy-validate"},
                                ("ModelVariables", "0 variables have causality=\"independent\"")),
    "Dimension smaller than the start values": (lambda r: var(r, "R").find("Dimension").set("start", "3"),
                                                {"dimensions"}, ('variable "R"', "4 start values for 3 elements")),
    "Dimension referencing a Float64 parameter": (_dimension_by_reference, {"dimensions"},
                                                  ('variable "R"', "(dt) is not a UInt64 structural parameter")),
    "causality not in the schema": (lambda r: var(r, "dt").set("causality", "sideways"),
                                    {"xsd", "causality-variability"},
                                    ("fmi3ModelDescription.xsd", "causality")),
}


@pytest.mark.parametrize("case", EDITS)
def test_broken_model_description_gives_exactly_its_rule(ekf, tmp_path, case):
    edit, rules, words = EDITS[case]
    bad = edit_md(ekf, tmp_path / "EkfDob4.fmu", edit)
    problems = check.check_paths([bad], dynamic=False)
    assert {p.rule for p in problems} == rules, report(problems)
    assert any(p.rule != "fmpy-validate" and all(w in str(p) for w in words) for p in problems), report(problems)


def test_descriptions_are_a_house_rule_for_fmi3_too(ekf, tmp_path):
    def edit(root):
        del var(root, "q_hat").attrib["description"]
        del root.attrib["description"]
    bad = edit_md(ekf, tmp_path / "EkfDob4.fmu", edit)
    assert check.check_paths([bad], dynamic=False) == []  # optional in FMI 3.0
    problems = check.check_paths([bad], dynamic=False, strict=True)
    assert sorted((p.rule, p.element) for p in problems) == [
        ("description", "fmiModelDescription"), ("description", next(
            p.element for p in problems if "q_hat" in p.element))], report(problems)


def _fmi3_functions():
    """Every function fmpy's c-code/fmi3Functions.h exports (FMI3_Export ... fmi3Name;)."""
    header = (Path(fmpy.__file__).parent / "c-code" / "fmi3Functions.h").read_text()
    return re.findall(r"^FMI3_Export\s+\w+TYPE\s+(fmi3\w+);", header, flags=re.MULTILINE)


def test_binary_missing_fmi3_dostep(ekf, tmp_path):
    cc = shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler to build the stand-in binary")
    functions = _fmi3_functions()
    assert "fmi3DoStep" in functions and "fmi3InstantiateCoSimulation" in functions
    src = tmp_path / "tiny3.c"
    src.write_text("".join(f"int {f}(void) {{ return 0; }}\n" for f in functions if f != "fmi3DoStep"))
    so = tmp_path / "tiny3.so"
    subprocess.run([cc, "-shared", "-fPIC", "-o", str(so), str(src)], check=True)
    bad = rewrite(ekf, tmp_path / "EkfDob4.fmu", BINARY, lambda _: so.read_bytes())
    problems = check.check_paths([bad])  # no smoke run for a binary that cannot work
    assert [(p.rule, p.element) for p in problems] == [("binary-functions", BINARY)], report(problems)
    assert problems[0].message == "does not export 1 FMI 3.0 co-simulation function(s): fmi3DoStep"


def test_binary_in_the_fmi2_platform_folder_only(ekf, tmp_path):
    moved = tmp_path / "EkfDob4.fmu"
    with zipfile.ZipFile(ekf) as zin, zipfile.ZipFile(moved, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            zout.writestr(item.filename.replace("binaries/x86_64-linux/", "binaries/linux64/"),
                          zin.read(item.filename))
    problems = check.check_paths([moved], dynamic=False)
    assert [p.rule for p in problems] == ["binary"], report(problems)
    assert problems[0].element == BINARY and "(x86_64-linux)" in problems[0].message


def test_fmi3_binary_without_libpython_is_flagged_under_strict(ekf, tmp_path):
    from dobsim.fmus.tooling import native
    if native.supported():
        pytest.skip(native.supported())
    so = tmp_path / "EkfDob4.so"  # pythonfmu3's binary (behind dobsim's entry library) as the entry
    so.write_bytes(zipfile.ZipFile(ekf).read("binaries/x86_64-linux/EkfDob4_pythonfmu.so"))
    subprocess.run([native.patchelf_executable(), "--remove-needed", native.python_library()[1], str(so)], check=True)
    bad = rewrite(ekf, tmp_path / "EkfDob4.fmu", BINARY, lambda _: so.read_bytes())
    assert check.check_paths([bad], dynamic=False) == []  # valid FMI 3.0: only the house rule objects
    problems = check.check_paths([bad], dynamic=False, strict=True)
    assert [(p.rule, p.element) for p in problems] == [("binary-native-host", BINARY)], report(problems)


# --- the smoke run: small pythonfmu3 FMUs that misbehave, built at test time -------------------
TINY_FMU3 = '''
import math
from pythonfmu3 import Fmi3Causality, Fmi3Slave, Fmi3StepResult, Float64, Int32

INSTANCES = []  # module state, shared by every instance in one process


class {name}(Fmi3Slave):
    author = "dobsim tests"
    description = "misbehaves: {mode}"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.time = 0.0
        self.y = 0.0
        self.n = 0  # not a registered variable: pythonfmu3's FMU state does not hold it
        INSTANCES.append(self)
        self.register_variable(Float64("time", causality=Fmi3Causality.independent, description="time"))
        self.register_variable(Float64("y", causality=Fmi3Causality.output, description="output"))
        if "{mode}" == "int":
            self.register_variable(Int32("k", causality=Fmi3Causality.output, description="a count",
                                         getter=self.count))

    def count(self):
        if self.n >= 3:
            raise ValueError("the count failed on purpose")
        return self.n

    def do_step(self, current_time, step_size):
        self.n += 1
        if "{mode}" == "state":
            self.y = float(self.n)
        if "{mode}" == "repeat":
            self.y = float(len(INSTANCES))
        if self.n == 3 and "{mode}" == "nan":
            self.y = math.nan
        if self.n == 3 and "{mode}" == "error":
            raise ValueError("the step failed on purpose")
        if "{mode}" == "ends":  # ends the simulation at its 5th step, as FMI 3.0 allows
            if self.n > 5:
                raise ValueError("stepped after the FMU ended the simulation")
            return Fmi3StepResult(terminateSimulation=self.n == 5)
        return True
'''


@pytest.fixture(scope="module")
def tiny3(tmp_path_factory):
    """{mode: FMU}: FMI 3.0 FMUs whose step fails, whose output turns NaN, whose FMU state
    misses a counter, whose second instance sees the first (module state), one that ends
    the simulation early (terminateSimulation) and fails if stepped again, and one whose Int32
    output cannot be read from the third step on."""
    from pythonfmu3.builder import FmuBuilder
    out = tmp_path_factory.mktemp("tiny3")
    fmus = {}
    for mode in ("error", "nan", "state", "repeat", "ends", "int"):
        script = out / f"Tiny3_{mode}.py"
        script.write_text(TINY_FMU3.format(name=script.stem, mode=mode))
        fmus[mode] = Path(FmuBuilder.build_FMU(script, dest=out, canGetAndSetFMUState=mode in ("state", "ends")))
    return fmus


@pytest.mark.parametrize("mode, rule, words", [
    ("error", "dynamic-status", ("fmi3DoStep(t=0.002", "returned fmi3", "the step failed on purpose")),
    ("nan", "dynamic-finite", ('output "y"', "not finite (nan) at t=0.003")),
    ("state", "dynamic-fmu-state", ('output "y"', "after fmi3SetFMUState gives 12.0", "gave 11.0")),
    ("repeat", "dynamic-repeat", ('output "y"', "second instance", "gives 2.0 at step 1, the first gave 1.0")),
    # the smoke run reads every output as `dobsim run` does, not its Float64 ones only (issue 24)
    ("int", "dynamic-status", ("fmi3GetInt32", "the count failed on purpose")),
])
def test_smoke_run_of_a_misbehaving_fmi3_fmu(tiny3, mode, rule, words):
    problems = check.check_paths([tiny3[mode]])
    assert [p.rule for p in problems] == [rule], report(problems)
    assert all(w in str(problems[0]) for w in words) and "\n" not in str(problems[0]), report(problems)


# --- SSP 2.0: a built system with FMI 3.0 components and array connectors, edited ------------
@pytest.fixture(scope="module")
def oadp3(built):
    path = built / "ssp3" / "oadp" / "oadp.ssp"
    assert b'version="2.0"' in zipfile.ZipFile(path).read("SystemStructure.ssd")[:1000]
    return path


def edit_ssd(src, dst, fn):
    def edit(data):
        root = etree.fromstring(data)
        fn(root)
        return etree.tostring(root, xml_declaration=True, encoding="UTF-8")
    return rewrite(src, dst, "SystemStructure.ssd", edit)


def connector(root, comp, name):
    from dobsim.orchestrator._xml import NS
    (el,) = root.xpath(f'//ssd:Component[@name="{comp}"]/ssd:Connectors/ssd:Connector[@name="{name}"]',
                       namespaces=NS)
    return el


def test_ssp2_connector_shape_disagrees_with_the_fmi3_array(oadp3, tmp_path):
    def edit(root):
        (dim,) = [c for c in connector(root, "plant", "q") if etree.QName(c).localname == "Dimension"]
        dim.set("size", "3")
    bad = edit_ssd(oadp3, tmp_path / "oadp.ssp", edit)
    problems = check.check_paths([bad], dynamic=False)
    assert [p.rule for p in problems] == ["ssp-connector"], report(problems)
    assert all(w in str(problems[0]) for w in (f"{bad}:SystemStructure.ssd", 'connector "q"', "(3,)", "(2,)"))


def test_ssp2_schema_violation_names_the_ssp2_schema(oadp3, tmp_path):
    bad = edit_ssd(oadp3, tmp_path / "oadp.ssp", lambda r: connector(r, "plant", "q").set("kind", "sideways"))
    problems = check.check_paths([bad], dynamic=False)
    assert {p.rule for p in problems} == {"ssp-xsd"}, report(problems)
    assert any("ssp2/SystemStructureDescription.xsd" in str(p) and "kind" in str(p) for p in problems)


def test_ssp2_connector_naming_no_fmi3_variable(oadp3, tmp_path):
    bad = edit_ssd(oadp3, tmp_path / "oadp.ssp", lambda r: connector(r, "plant", "tau").set("name", "tua"))
    problems = check.check_paths([bad], dynamic=False)
    assert sorted(p.rule for p in problems) == ["ssp-connection", "ssp-connector"], report(problems)
    assert any(p.rule == "ssp-connector" and 'no variable named "tua" in PlanarArm2.fmu' in p.message
               for p in problems), report(problems)


def test_fmi3_fmu_ending_the_simulation_early_passes(tiny3):
    """terminateSimulation at the 5th of the 10 smoke-run steps is legal: no further step is
    taken (also not to compare the FMU state, which needs one)."""
    problems = check.check_paths([tiny3["ends"]])
    assert problems == [], report(problems)


def test_third_party_style_c_fmi3_fmus_pass_also_strict(c_fmus3):
    """The C FMI 3.0 FMUs of tests/cfmu (Int32 and Boolean arrays, a matrix, no Python; Stop3
    ends the simulation at t_end and returns fmi3Error on any further step) check clean."""
    problems = check.check_paths(sorted(c_fmus3.values()), strict=True)
    assert problems == [], report(problems)
