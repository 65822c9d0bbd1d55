"""`dobsim check`: every built FMU and SSP passes; broken copies of real ones are named precisely.

Broken inputs are made by editing real built FMUs/SSPs in a temp dir (modelDescription.xml, the
SSD, the zip layout, the binary), or by building tiny pythonfmu FMUs that misbehave at run time.
"""
import json
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from lxml import etree

from dobsim.orchestrator import check

from dobsim.orchestrator._xml import NS  # noqa: E402


def rewrite(src, dst, member, edit, extra=()):
    """Copy the zip src to dst with member's bytes replaced by edit(bytes); add extra entries."""
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            zout.writestr(item, edit(data) if item.filename == member else data)
        for name, data in extra:
            zout.writestr(name, data)
    return dst


def edit_xml(fn):
    def edit(data):
        root = etree.fromstring(data)
        fn(root)
        return etree.tostring(root, xml_declaration=True, encoding="UTF-8")
    return edit


def sv(root, name):
    (el,) = root.xpath(f'ModelVariables/ScalarVariable[@name="{name}"]')
    return el


def index_of(root, name):
    return root.findall("ModelVariables/ScalarVariable").index(sv(root, name)) + 1


def messages(problems):
    return [str(p) for p in problems]


def has(problems, rule, *words):
    """True if one problem has this rule and contains every word; the failure shows them all."""
    hit = [p for p in problems if p.rule == rule and all(w in str(p) for w in words)]
    assert hit, f"no [{rule}] problem mentioning {words} in:\n" + "\n".join(messages(problems))
    return hit


@pytest.fixture(scope="module")
def msd(example_built):
    return example_built / "fmus" / "MassSpringDamper.fmu"


def test_everything_built_for_fmi2_passes(built):  # FMI 3.0: tests/test_check_fmi3.py (also --strict)
    problems = check.check_paths([built / "fmus", built / "ssp"])
    assert problems == [], "\n".join(messages(problems))


def test_cli_exit_status_and_json(msd, tmp_path, capsys):
    assert check.main([str(msd)]) == 0
    bad = rewrite(msd, tmp_path / "MassSpringDamper.fmu", "modelDescription.xml",
                  edit_xml(lambda r: r.set("description", "")))
    capsys.readouterr()
    assert check.main([str(bad), "--json", "--static"]) == 0  # optional in FMI 2.0
    assert json.loads(capsys.readouterr().out) == []
    assert check.main([str(bad), "--json", "--static", "--strict"]) == 1  # dobsim's house rule
    out = json.loads(capsys.readouterr().out)
    assert {"file", "element", "rule", "message"} <= out[0].keys()
    assert any(p["rule"] == "description" and p["file"] == str(bad) for p in out)


def test_missing_initial_unknown(msd, tmp_path):
    def drop(root):
        i = index_of(root, "x")
        (u,) = root.xpath(f'ModelStructure/InitialUnknowns/Unknown[@index="{i}"]')
        u.getparent().remove(u)
    bad = rewrite(msd, tmp_path / "m.fmu", "modelDescription.xml", edit_xml(drop))
    problems = check.check_paths([bad], dynamic=False)
    has(problems, "model-structure-initial-unknowns", str(bad), 'variable "x"', "missing from ModelStructure/InitialUnknowns")
    has(problems, "fmpy-validate", "InitialUnknowns")  # fmpy sees it too


def test_parameter_with_continuous_variability(msd, tmp_path):
    bad = rewrite(msd, tmp_path / "m.fmu", "modelDescription.xml",
                  edit_xml(lambda r: sv(r, "k").set("variability", "continuous")))
    problems = check.check_paths([bad], dynamic=False)
    has(problems, "causality-variability", 'variable "k"', 'causality="parameter"', 'variability="continuous"')


def test_illegal_initial_for_a_parameter(msd, tmp_path):
    bad = rewrite(msd, tmp_path / "m.fmu", "modelDescription.xml",
                  edit_xml(lambda r: sv(r, "c").set("initial", "calculated")))
    problems = check.check_paths([bad], dynamic=False)
    has(problems, "causality-variability-initial", 'variable "c"', 'initial="calculated"')


def test_output_missing_from_model_structure(msd, tmp_path):
    def drop(root):
        i = index_of(root, "v")
        (u,) = root.xpath(f'ModelStructure/Outputs/Unknown[@index="{i}"]')
        u.getparent().remove(u)
    bad = rewrite(msd, tmp_path / "m.fmu", "modelDescription.xml", edit_xml(drop))
    problems = check.check_paths([bad], dynamic=False)
    has(problems, "model-structure-outputs", 'variable "v"', "listed 0 times in ModelStructure/Outputs")


def test_output_dependency_on_a_parameter(msd, tmp_path):
    def dep(root):
        i = index_of(root, "x")
        (u,) = root.xpath(f'ModelStructure/Outputs/Unknown[@index="{i}"]')
        u.set("dependencies", str(index_of(root, "m")))
        u.set("dependenciesKind", "dependent")
    bad = rewrite(msd, tmp_path / "m.fmu", "modelDescription.xml", edit_xml(dep))
    problems = check.check_paths([bad], dynamic=False)
    has(problems, "model-structure-outputs", '"x"', "(m) is not an input")


def test_undefined_unit_and_missing_description(msd, tmp_path):
    def edit(root):
        sv(root, "x").find("Real").set("unit", "furlong")
        del sv(root, "v").attrib["description"]
    bad = rewrite(msd, tmp_path / "m.fmu", "modelDescription.xml", edit_xml(edit))
    problems = check.check_paths([bad], dynamic=False)
    has(problems, "units", 'variable "x"', 'unit "furlong" is not defined')
    assert not [p for p in problems if p.rule == "description"]
    has(check.check_paths([bad], dynamic=False, strict=True), "description", 'variable "v"', "has no description")


def test_xsd_violation(msd, tmp_path):
    bad = rewrite(msd, tmp_path / "m.fmu", "modelDescription.xml",
                  edit_xml(lambda r: sv(r, "x").set("causality", "sideways")))
    problems = check.check_paths([bad], dynamic=False)
    has(problems, "xsd", "fmi2ModelDescription.xsd", "causality")


TINY_SO = r"""
/* exports every FMI 2.0 co-simulation function except fmi2DoStep */
#define F(name) int name(void) { return 0; }
F(fmi2GetTypesPlatform) F(fmi2GetVersion) F(fmi2SetDebugLogging) F(fmi2Instantiate)
F(fmi2FreeInstance) F(fmi2SetupExperiment) F(fmi2EnterInitializationMode)
F(fmi2ExitInitializationMode) F(fmi2Terminate) F(fmi2Reset) F(fmi2GetReal) F(fmi2GetInteger)
F(fmi2GetBoolean) F(fmi2GetString) F(fmi2SetReal) F(fmi2SetInteger) F(fmi2SetBoolean)
F(fmi2SetString) F(fmi2GetFMUstate) F(fmi2SetFMUstate) F(fmi2FreeFMUstate)
F(fmi2SerializedFMUstateSize) F(fmi2SerializeFMUstate) F(fmi2DeSerializeFMUstate)
F(fmi2GetDirectionalDerivative) F(fmi2SetRealInputDerivatives) F(fmi2GetRealOutputDerivatives)
F(fmi2CancelStep) F(fmi2GetStatus) F(fmi2GetRealStatus) F(fmi2GetIntegerStatus)
F(fmi2GetBooleanStatus) F(fmi2GetStringStatus)
"""


def test_binary_missing_a_function(msd, tmp_path):
    cc = shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler to build the stand-in binary")
    src = tmp_path / "tiny.c"
    src.write_text(TINY_SO)
    so = tmp_path / "tiny.so"
    subprocess.run([cc, "-shared", "-fPIC", "-o", str(so), str(src)], check=True)
    bad = rewrite(msd, tmp_path / "m.fmu", "binaries/linux64/MassSpringDamper.so", lambda _: so.read_bytes())
    problems = check.check_paths([bad])  # dynamic part is skipped for a binary that cannot work
    (p,) = has(problems, "binary-functions", "binaries/linux64/MassSpringDamper.so", "fmi2DoStep")
    assert "fmi2DoStep" in p.message and "1 FMI 2.0" in p.message
    assert not any(q.rule.startswith("dynamic") for q in problems)


def test_binary_for_another_model_name(msd, tmp_path):
    bad = rewrite(msd, tmp_path / "m.fmu", "modelDescription.xml",
                  edit_xml(lambda r: r.find("CoSimulation").set("modelIdentifier", "Nope")))
    problems = check.check_paths([bad], dynamic=False)
    has(problems, "binary", "binaries/linux64/Nope.so", 'modelIdentifier "Nope"')


def test_pythonfmu_binary_without_libpython_is_flagged(msd, tmp_path):
    from dobsim.fmus.tooling import native
    if native.supported():
        pytest.skip(native.supported())
    work = tmp_path / "so"
    work.mkdir()
    with zipfile.ZipFile(msd) as z:  # pythonfmu's binary (behind dobsim's entry library) as the entry
        so = work / "MassSpringDamper.so"
        so.write_bytes(z.read("binaries/linux64/MassSpringDamper_pythonfmu.so"))
    subprocess.run([native.patchelf_executable(), "--remove-needed", native.python_library()[1], str(so)], check=True)
    bad = rewrite(msd, tmp_path / "m.fmu", "binaries/linux64/MassSpringDamper.so", lambda _: so.read_bytes())
    assert check.check_paths([bad], dynamic=False) == []  # a valid FMU: only the house rule objects
    has(check.check_paths([bad], dynamic=False, strict=True), "binary-native-host", "does not list libpython")


TINY_FMU = '''
import math
import os
from pythonfmu import Fmi2Causality, Fmi2Slave, Real


class {name}(Fmi2Slave):
    author = "dobsim tests"
    description = "misbehaves at its third step: {mode}"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.y = 0.0
        self.n = 0
        self.register_variable(Real("y", causality=Fmi2Causality.output, description="output"))

    def do_step(self, current_time, step_size):
        self.n += 1
        if self.n == 3:
            if "{mode}" == "error":
                raise ValueError("the step failed on purpose")
            if "{mode}" == "nan":
                self.y = math.nan
            if "{mode}" == "crash":
                os.abort()
        return True
'''


@pytest.fixture(scope="module")
def tiny_fmus(tmp_path_factory):
    from pythonfmu.builder import FmuBuilder
    from dobsim.fmus.tooling import native
    out = tmp_path_factory.mktemp("tiny")
    fmus = {}
    for name, mode in (("StepError", "error"), ("TurnsNaN", "nan"), ("Crashes", "crash")):
        script = out / f"{name}.py"
        script.write_text(TINY_FMU.format(name=name, mode=mode))
        fmus[mode] = Path(FmuBuilder.build_FMU(script, dest=out))
        native.add_shim(fmus[mode])
    return fmus


def test_dostep_error_is_reported(tiny_fmus):
    problems = check.check_paths([tiny_fmus["error"]])
    (p,) = has(problems, "dynamic-status", "fmi2DoStep", "StepError.fmu")
    assert "fmi2Error" in p.message or "fmi2Fatal" in p.message or "fmi2Discard" in p.message, p


def test_output_turning_nan_is_reported(tiny_fmus):
    problems = check.check_paths([tiny_fmus["nan"]])
    has(problems, "dynamic-finite", 'output "y"', "not finite", "t=0.003")


def test_crashing_fmu_does_not_take_the_checker_down(tiny_fmus, msd):
    problems = check.check_paths([tiny_fmus["crash"], msd])
    has(problems, "dynamic-crash", "Crashes.fmu", "crashed")
    assert not [p for p in problems if "MassSpringDamper" in p.file], messages(problems)


# --- SSP -------------------------------------------------------------------------------------
def edit_ssd(fn):
    def edit(data):
        root = etree.fromstring(data)
        fn(root)
        return etree.tostring(root, xml_declaration=True, encoding="UTF-8")
    return edit


def connector(root, comp, name):
    (el,) = root.xpath(f'//ssd:Component[@name="{comp}"]/ssd:Connectors/ssd:Connector[@name="{name}"]',
                       namespaces=NS)
    return el


def test_connector_name_and_causality_disagree(example_ssp, tmp_path):
    def edit(root):
        connector(root, "reference", "offset").set("name", "ofset")
        connector(root, "plant", "x").set("kind", "input")
    bad = rewrite(example_ssp, tmp_path / "s.ssp", "SystemStructure.ssd", edit_ssd(edit))
    problems = check.check_paths([bad], dynamic=False)
    has(problems, "ssp-connector", 'component "reference" connector "ofset"', 'no variable named "ofset"',
        "SineSum.fmu")
    has(problems, "ssp-connector", 'component "plant" connector "x"', 'kind="input"', 'causality="output"')
    has(problems, "ssp-connection", "plant.x -> sensor.u1", "must go from an output to an input")


def test_connector_type_disagrees(example_ssp, tmp_path):
    def edit(root):
        c = connector(root, "noise", "seed")
        c.find("ssc:Integer", NS).tag = f"{{{NS['ssc']}}}Real"
    bad = rewrite(example_ssp, tmp_path / "s.ssp", "SystemStructure.ssd", edit_ssd(edit))
    has(check.check_paths([bad], dynamic=False), "ssp-connector", 'connector "seed"', "type Real", "Integer")


def test_connection_with_incompatible_units(example_ssp, tmp_path):
    def edit(root):
        connector(root, "plant", "v").find("ssc:Real", NS).set("unit", "m")
    bad = rewrite(example_ssp, tmp_path / "s.ssp", "SystemStructure.ssd", edit_ssd(edit))
    problems = check.check_paths([bad], dynamic=False)
    has(problems, "ssp-connection-units", "plant.v -> controller.v", '"m" and "m/s" are not compatible')
    has(problems, "ssp-connector", 'connector "v"', 'unit "m" but the FMU variable has unit "m/s"')


def test_binding_names_a_missing_parameter(example_ssp, tmp_path):
    def edit(root):
        (p,) = root.xpath('//ssd:Component[@name="reference"]//ssv:Parameter[@name="offset"]', namespaces=NS)
        p.set("name", "offfset")
    bad = rewrite(example_ssp, tmp_path / "s.ssp", "SystemStructure.ssd", edit_ssd(edit))
    has(check.check_paths([bad], dynamic=False), "ssp-parameter-binding", 'parameter "reference.offfset"',
        'component "reference" has no variable "offfset"')


def test_zip_entry_escaping_the_archive(example_ssp, tmp_path):
    bad = rewrite(example_ssp, tmp_path / "s.ssp", "", lambda d: d, extra=[("../evil.txt", b"x")])
    has(check.check_paths([bad], dynamic=False), "ssp-archive", 'entry "../evil.txt"', "escapes the archive")


def test_missing_ssd_and_missing_fmu(example_ssp, tmp_path):
    no_ssd = tmp_path / "no_ssd.ssp"
    with zipfile.ZipFile(example_ssp) as zin, zipfile.ZipFile(no_ssd, "w") as zout:
        for item in zin.infolist():
            if item.filename != "SystemStructure.ssd":
                zout.writestr(item, zin.read(item.filename))
    has(check.check_paths([no_ssd], dynamic=False), "ssp-archive", "no SystemStructure.ssd")
    no_fmu = tmp_path / "no_fmu.ssp"
    with zipfile.ZipFile(example_ssp) as zin, zipfile.ZipFile(no_fmu, "w") as zout:
        for item in zin.infolist():
            if item.filename != "resources/PdController.fmu":
                zout.writestr(item, zin.read(item.filename))
    has(check.check_paths([no_fmu], dynamic=False), "ssp-component", 'component "controller"',
        'source "resources/PdController.fmu" is not in the archive')


def test_ssd_schema_violation(example_ssp, tmp_path):
    def edit(root):
        connector(root, "plant", "F").set("kind", "sideways")
    bad = rewrite(example_ssp, tmp_path / "s.ssp", "SystemStructure.ssd", edit_ssd(edit))
    has(check.check_paths([bad], dynamic=False), "ssp-xsd", "SystemStructureDescription.xsd", "kind")


def test_broken_fmu_inside_an_ssp_is_named_by_its_entry(example_ssp, tmp_path):
    def edit_fmu(data):
        src, dst = tmp_path / "in.fmu", tmp_path / "out.fmu"
        src.write_bytes(data)
        rewrite(src, dst, "modelDescription.xml", edit_xml(lambda r: sv(r, "k").set("variability", "continuous")))
        return dst.read_bytes()
    bad = rewrite(example_ssp, tmp_path / "s.ssp", "resources/MassSpringDamper.fmu", edit_fmu)
    has(check.check_paths([bad], dynamic=False), "causality-variability",
        f"{bad}:resources/MassSpringDamper.fmu", 'variable "k"')


def test_xml_entities_are_not_resolved(msd, tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOPSECRET")

    def edit(data):
        text = data.decode()
        head, _, body = text.partition("?>")
        return (head + f'?>\n<!DOCTYPE fmiModelDescription [<!ENTITY x SYSTEM "file://{secret}">]>'
                + body.replace('description="', 'description="&x;', 1)).encode()
    bad = rewrite(msd, tmp_path / "m.fmu", "modelDescription.xml", edit)
    problems = check.check_paths([bad], dynamic=False)
    assert not any("TOPSECRET" in str(p) for p in problems)


def test_hanging_fmu_ends_the_check_with_dynamic_timeout_in_every_format(c_fmus, tmp_path):
    # Hang's doStep never returns from t = 0.5 (DefaultExperiment step 0.1: the 6th step); the
    # FMU after it in the same batch is still checked (in a new child process)
    import time
    from dobsim.orchestrator.check import report
    files = [c_fmus["Hang"], c_fmus["Gain"]]
    t0 = time.monotonic()
    out = tmp_path / "report.json"
    code = check.main([*map(str, files), "--timeout", "1", "--format", "json", "--output", str(out)])
    took = time.monotonic() - t0
    assert code == 1
    (p,) = json.loads(out.read_text())
    assert p["rule"] == "dynamic-timeout" and p["file"] == str(c_fmus["Hang"]), p
    assert "fmi2DoStep at t=0.5 did not return" in p["message"] and "1 s" in p["message"], p
    assert took < 30, took  # a limit of 1 s per FMU; the rest is two child processes' start-up
    problems = [check.Problem(**p)]
    for fmt in report.FORMATS:
        text = report.render(problems, files, fmt)
        assert "dynamic-timeout" in text and "fmi2DoStep at t=0.5" in text, (fmt, text)
