"""Bad input gets a clear error naming the file, component and variable; run-time faults stop
the run with time, component and variable, and keep every result written so far."""
import zipfile

import numpy as np
import pytest
from lxml import etree

from dobsim.orchestrator import SimulationError, SSPError, read_csv, simulate
from dobsim.orchestrator._xml import NS
from dobsim.orchestrator.archive import safe_extract

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")

SSD = "SystemStructure.ssd"


def unpack(ssp, tmp_path):
    d = tmp_path / "sys"
    with zipfile.ZipFile(ssp) as zf:
        zf.extractall(d)
    return d


def edit(d, fn):
    tree = etree.parse(str(d / SSD))
    fn(tree.getroot())
    tree.write(str(d / SSD))
    return d / SSD


def connection(root, end_element, end_connector):
    for c in root.iterfind(".//ssd:Connection", NS):
        if c.get("endElement") == end_element and c.get("endConnector") == end_connector:
            return c
    raise AssertionError("no such connection")


def test_missing_fmu(example_ssp, tmp_path):
    d = unpack(example_ssp, tmp_path)
    (d / "resources" / "PdController.fmu").unlink()
    with pytest.raises(SSPError, match=r'component "controller".*source "resources/PdController.fmu" not found \(.*\) \[ssp-component\]'):
        simulate(d / SSD, stop=0.01)


def test_unreadable_fmu(example_ssp, tmp_path):
    d = unpack(example_ssp, tmp_path)
    (d / "resources" / "PdController.fmu").write_text("not a zip")
    with pytest.raises(SSPError, match=r"PdController.fmu: not a readable zip archive"):
        simulate(d / SSD, stop=0.01)


def test_ssd_failing_the_schema(example_ssp, tmp_path):
    d = unpack(example_ssp, tmp_path)
    path = edit(d, lambda r: r.find("ssd:System", NS).set("bogus", "1"))
    with pytest.raises(SSPError, match=r"SystemStructure.ssd.*SystemStructureDescription.xsd.*bogus"):
        simulate(path, stop=0.01)


def test_connection_to_unknown_connector(example_ssp, tmp_path):
    d = unpack(example_ssp, tmp_path)
    path = edit(d, lambda r: connection(r, "plant", "F").set("endConnector", "G"))
    with pytest.raises(SSPError, match=r'connection controller.F -> plant.G \(line \d+\): component "plant" has no connector "G"'):
        simulate(path, stop=0.01)


def test_output_to_output_connection(example_ssp, tmp_path):
    d = unpack(example_ssp, tmp_path)
    def f(r):
        c = connection(r, "plant", "F")
        c.set("endElement", "sensor"), c.set("endConnector", "y")
    with pytest.raises(SSPError, match=r"controller.F -> sensor.y \(line \d+\): must go from an output to an input \(is output -> output\)"):
        simulate(edit(d, f), stop=0.01)


def test_input_to_input_connection(example_ssp, tmp_path):
    d = unpack(example_ssp, tmp_path)
    def f(r):
        c = connection(r, "plant", "F")
        c.set("startElement", "controller"), c.set("startConnector", "x")
    with pytest.raises(SSPError, match=r"controller.x -> plant.F \(line \d+\): must go from an output to an input \(is input -> input\)"):
        simulate(edit(d, f), stop=0.01)


def test_two_connections_into_one_input(example_ssp, tmp_path):
    d = unpack(example_ssp, tmp_path)
    def f(r):
        c = connection(r, "controller", "r")
        c.set("endConnector", "x")
    with pytest.raises(SSPError, match=r"input controller.x is already driven by reference.y -> controller.x"):
        simulate(edit(d, f), stop=0.01)


def test_unknown_parameter_and_non_parameter(example_ssp):
    with pytest.raises(SSPError, match=r'--param: parameter "plant.mass": component "plant" has no variable "mass" to bind'):
        simulate(example_ssp, stop=0.01, parameters={"plant.mass": 2.0})
    with pytest.raises(SSPError, match=r'parameter "plant.x": is not a settable parameter \(causality="output"'):
        simulate(example_ssp, stop=0.01, parameters={"plant.x": 2.0})
    with pytest.raises(SSPError, match=r"parameter 'nothing.m' does not name a component"):
        simulate(example_ssp, stop=0.01, parameters={"nothing.m": 2.0})


def test_unit_mismatch_without_transformation(example_ssp, tmp_path):
    d = unpack(example_ssp, tmp_path)
    def f(r):
        for comp in r.iterfind(".//ssd:Component", NS):
            if comp.get("name") == "plant":
                for con in comp.iterfind(".//ssd:Connector", NS):
                    if con.get("name") == "v":
                        con.find("ssc:Real", NS).set("unit", "rad/s")
    with pytest.raises(SSPError, match=r'connector "v" \(line \d+\): unit "rad/s" but the FMU variable has unit "m/s"'):
        simulate(edit(d, f), stop=0.01)


def test_step_and_stop_time(example_ssp):
    with pytest.raises(ValueError, match=r"communication step must be a positive, finite number, got 0.0"):
        simulate(example_ssp, step=0.0)
    with pytest.raises(ValueError, match=r"communication step must be a positive, finite number, got -0.1"):
        simulate(example_ssp, step=-0.1)
    with pytest.raises(ValueError, match=r"stop time 0.0 must be finite and greater than the start time 0.0"):
        simulate(example_ssp, stop=0.0)


def test_unconnected_input_is_a_warning_naming_it(example_ssp):
    with pytest.warns(UserWarning, match=r"input sensor.u3 is not connected; it keeps its start value 0"):
        simulate(example_ssp, stop=0.01)


def test_algebraic_loop_is_reported_by_name(example_ssp, tmp_path):
    d = unpack(example_ssp, tmp_path)
    def f(r):  # feed the controller's force back into the sensor instead of the noise
        c = connection(r, "sensor", "u2")
        c.set("startElement", "controller"), c.set("startConnector", "F")
        for comp in r.iterfind(".//ssd:Component", NS):
            if comp.get("name") == "sensor":
                for con in comp.iterfind(".//ssd:Connector", NS):
                    if con.get("name") == "u2":
                        con.find("ssc:Real", NS).attrib.pop("unit", None)
    with pytest.raises(SSPError, match=r"algebraic loop between components sensor, controller.*controller.F -> sensor.u2"):
        simulate(edit(d, f), stop=0.01, master="gauss-seidel")


def test_archive_entries_escaping_the_folder_are_refused(tmp_path):
    bad = tmp_path / "bad.ssp"
    with zipfile.ZipFile(bad, "w") as zf:
        zf.writestr("SystemStructure.ssd", "<x/>")
        zf.writestr("../evil.txt", "gotcha")
    with pytest.raises(SSPError, match=r'entry "../evil.txt": path escapes the archive'):
        safe_extract(bad, tmp_path / "out")
    assert not (tmp_path / "evil.txt").exists()


def test_a_link_already_in_the_target_folder_is_not_followed(tmp_path):
    """The names are checked before extraction; a link the target folder already holds (a folder
    or a file) is caught while extracting, and nothing is written through it."""
    good = tmp_path / "good.ssp"
    with zipfile.ZipFile(good, "w") as zf:
        zf.writestr("resources/a.txt", "a")
        zf.writestr("b.txt", "b")
    outside = tmp_path / "outside"
    outside.mkdir()
    for name, target in (("resources", outside), ("b.txt", outside / "b.txt")):
        out = tmp_path / f"out-{name}"
        out.mkdir()
        (out / name).symlink_to(target)
        with pytest.raises(SSPError, match=rf"entry '{name}[/a-z.]*' points outside the archive"):
            safe_extract(good, out)
    assert not list(outside.iterdir())
    assert (safe_extract(good, tmp_path / "fresh") / "resources" / "a.txt").read_text() == "a"


def test_an_fmu_is_unpacked_without_other_platforms_binaries(tmp_path):
    """safe_extract's keep: the entries left out are checked and their folders made, empty."""
    fmu = tmp_path / "x.fmu"
    with zipfile.ZipFile(fmu, "w") as zf:
        for name in ("modelDescription.xml", "binaries/linux64/x.so", "binaries/win64/x.dll", "binaries/README.txt",
                     "resources/r.txt"):
            zf.writestr(name, name)
    out = safe_extract(fmu, tmp_path / "out", keep=lambda n: not n.startswith("binaries/win64/"))
    files = sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file())
    assert files == ["binaries/README.txt", "binaries/linux64/x.so", "modelDescription.xml", "resources/r.txt"]
    assert (out / "binaries" / "win64").is_dir()


@pytest.mark.parametrize("version, ours, theirs", [("2.0", "linux64", ("win64", "darwin64", "linux32", "x86_64-linux")),
                                                   ("3.0", "x86_64-linux", ("x86_64-windows", "aarch64-darwin"))])
def test_unpacking_leaves_out_other_platforms_folders_only(version, ours, theirs):
    """What dobsim leaves out of an FMU it unpacks: the binaries folders of other platforms (FMI
    2.0 names, FMI 3.0 tuples), nothing else of binaries/ (a library an FMU loads from beside its own)."""
    import fmpy
    from types import SimpleNamespace
    from dobsim.orchestrator import fmu
    if ours != (fmpy.platform if version == "2.0" else fmpy.platform_tuple):
        pytest.skip(f"this machine's platform folder is not {ours}")
    keep = fmu._this_platform(SimpleNamespace(fmi_version=version))
    assert all(keep(n) for n in (f"binaries/{ours}/m.so", "binaries/common/dep.so", "binaries/README.txt",
                                 "resources/r.txt", "modelDescription.xml"))
    assert not any(keep(f"binaries/{t}/m.so") for t in theirs)


def test_external_entities_are_not_resolved(example_ssp, tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOPSECRET")
    d = unpack(example_ssp, tmp_path)
    text = (d / SSD).read_text().replace("<?xml version='1.0' encoding='UTF-8'?>",
                                         f'<?xml version="1.0"?><!DOCTYPE x [<!ENTITY e SYSTEM "file://{secret}">]>')
    text = text.replace('name="msd_pd" description="', 'name="msd_pd" description="&e;', 1)
    (d / SSD).write_text(text)
    try:
        res = simulate(d / SSD, stop=0.01)
        assert "TOPSECRET" not in repr(res.meta)
    except SSPError as err:
        assert "TOPSECRET" not in str(err)


def test_non_finite_output_stops_the_run_and_keeps_the_results(example_ssp, tmp_path):
    # a negative damping makes the plant diverge; the master stops at the divergence limit
    out = tmp_path / "res"
    with pytest.raises(SimulationError, match=r"diverged at t=(\d|\.)+: (plant.x|plant.v|controller.F) = .* exceeds the divergence limit 1e\+06") as info:
        simulate(example_ssp, parameters={"plant.c": -30.0}, out_dir=out, divergence_limit=1e6)
    partial = info.value.result
    t_fault = partial.time[-1]
    assert 0 < t_fault < 10
    csv = read_csv(out / "results.csv")
    assert csv.rows == partial.rows and np.array_equal(csv["plant.x"], partial["plant.x"])
    from mcap.reader import make_reader
    with open(out / "results.mcap", "rb") as f:
        reader = make_reader(f)
        times = [m.log_time for _, ch, m in reader.iter_messages(topics=["/plant"])]
        assert len(times) == partial.rows and times[-1] == round(t_fault * 1e9)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}
    assert meta["dobsim"]["system"] == "msd_pd"


@pytest.mark.filterwarnings("ignore:(overflow|invalid value) encountered:RuntimeWarning")  # the plant's state grows to inf
def test_nan_output_stops_the_run_with_component_and_variable(example_ssp):
    with pytest.raises(SimulationError, match=r"diverged at t=.*(plant.x|plant.v|controller.F) = (-?inf|nan) is not finite"):
        simulate(example_ssp, parameters={"plant.c": -300.0}, divergence_limit=np.inf, step=0.01)


def test_fmu_error_during_initialisation_names_the_component(example_ssp):
    with pytest.raises(SimulationError, match=r"component 'plant'.*(fmi2Error|fmi2Fatal).*mass m must be > 0, got -1"):
        simulate(example_ssp, parameters={"plant.m": -1.0}, stop=0.1)


FAILING = '''
from dobsim.fmus._component import Component, Output, Parameter, StepFailed


class FailingStep(Component):
    description = "test component: its output is t; doStep fails once t reaches t_fail"
    parameters = (Parameter("t_fail", 0.5, "s", "time of the failure"),)
    outputs = (Output("y", unit="s", description="time"),)

    def output(self):
        self.y["y"][...] = self.time

    def step(self, t, h):
        if t + h > self.p["t_fail"] + 1e-12:
            raise StepFailed(f"injected failure at t={t:g}")
'''

ONE_COMPONENT_SSD = '''<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon" version="1.0" name="failing">
  <ssd:System name="failing">
    <ssd:Elements>
      <ssd:Component name="bad" source="resources/FailingStep.fmu">
        <ssd:Connectors><ssd:Connector name="y" kind="output"><ssc:Real unit="s"/></ssd:Connector></ssd:Connectors>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="1"/>
</ssd:SystemStructureDescription>
'''


def test_fmu_error_during_the_run_stops_it_and_keeps_the_results(tmp_path):
    import importlib.util
    from dobsim.fmus.tooling.fmi2 import build_fmu
    from dobsim.fmus.tooling.pipeline import component_classes
    src = tmp_path / "failing_step.py"
    src.write_text(FAILING)
    spec = importlib.util.spec_from_file_location("failing_step", src)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    (tmp_path / "resources").mkdir()
    build_fmu("FailingStep", tmp_path / "resources", component_classes([mod]))
    (tmp_path / SSD).write_text(ONE_COMPONENT_SSD)
    out = tmp_path / "res"
    with pytest.raises(SimulationError, match=r"component 'bad': fmi2DoStep\(t=0.5, h=0.01\) returned "
                                              r"fmi2Discard: .*injected failure at t=0.5") as info:
        simulate(tmp_path / SSD, step=0.01, out_dir=out)
    res = read_csv(out / "results.csv")
    assert res.rows == 51 and np.allclose(res["bad.y"], np.arange(51) * 0.01)
    assert info.value.result.rows == 51
