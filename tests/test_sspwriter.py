"""dobsim.orchestrator.sspwriter: the one SSD/SSV writer (its users' files are checked byte for
byte in test_ssp_sources.py and test_fmi3_build.py)."""
from pathlib import Path

import pytest
from lxml import etree

from dobsim.errors import DescriptionError
from dobsim.orchestrator._xml import NS, schema_problems
from dobsim.orchestrator.sspwriter import (Component, Connection, Connector, Experiment, Parameter, ParameterSet,
                                           SystemStructure, Unit, parse, required_version, to_bytes, write)

SSP = Path(__file__).resolve().parent.parent / "ssp"


@pytest.mark.parametrize("path", sorted(SSP.glob("*/*.ss[dv]")), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_committed_source_reads_back_into_the_model_and_writes_again_byte_for_byte(path):
    data = path.read_bytes()
    assert to_bytes(parse(data, str(path)), "1.0") == data


def _gain(**kw):
    return Component("g", "resources/Gain3.fmu", [
        Connector("u", "input", "Float64", dimensions=(3,)), Connector("y", "output", "Float64", "m", (2,)),
        Connector("k", "parameter", description="gain")],
        ParameterSet("g parameters", [Parameter("k", 2), Parameter("M", [[1, 2], [3, 4]], "Float64", (2, 2))]), **kw)


def _system(connections=None, components=None):
    lag = Component("lag", "resources/Lag.fmu", [Connector("u", "input", unit="m"), Connector("y", "output")])
    return SystemStructure("demo", components or [_gain(), lag], connections if connections is not None else [
        Connection("g", "y", "lag", "u", start_indices=(2,)), Connection("lag", "y", "g", "u", end_indices=(1,), factor=-1)],
        Experiment(start=0.0, stop=1.0, step=0.01, algorithm="jacobi"), units=[Unit("m", {"m": 1})])


def test_arrays_make_ssp2_valid_against_its_schema_and_parse_gives_the_model_back():
    system = _system()
    assert required_version(system) == "2.0"
    data = to_bytes(system)
    root = etree.fromstring(data)
    assert root.get("version") == "2.0" and schema_problems(root, "ssp2/SystemStructureDescription.xsd") == []
    (m,) = [p for p in root.iter(f"{{{NS['ssv']}}}Parameter") if p.get("name") == "M"]
    assert m[0].get("value") == "1.0 2.0 3.0 4.0" and [d.get("size") for d in m[1:]] == ["2", "2"]
    cons = root.findall("ssd:System/ssd:Connections/ssd:Connection", NS)
    assert [(c.get("startIndices"), c.get("endIndices")) for c in cons] == [("2", None), (None, "1")]
    assert cons[1][0].attrib == {"factor": "-1.0", "offset": "0.0"}
    assert to_bytes(parse(data), "2.0") == data
    assert required_version(ParameterSet("s", [Parameter("d.seed", 3, "Integer")])) == "1.0"


@pytest.mark.parametrize("system, version, message", [
    (_system(components=[_gain(), _gain()]), None, "system 'demo': components: two named 'g'"),
    (_system([Connection("g", "y", "lag", "v")]), None, "connection g.y -> lag.v: lag.v is not a connector"),
    (_system([Connection("g", "y", "lag", "u")]), None, "'g.y' -> 'lag.u': shapes (2,) and () differ"),
    (_system([Connection("g", "y", "lag", "u", start_indices=(3,))]), None, "g.y has shape (2,); indices name"),
    (_system(), "1.0", "g.u: 'Float64' is not an SSP 1.0 type"),
    (_system(components=[Component("c", "c.fmu", [], ParameterSet("p", [Parameter("A", [1, 2], dimensions=(3,))]))],
             connections=[]), None, "c.A: 2 values for an array of shape (3,)"),
    (_system(components=[Component("c", "c.fmu", [Connector("a", "sideways")])], connections=[]), None,
     "demo: the SSP 1.0 file written does not validate against SystemStructureDescription.xsd"),
])
def test_what_ssp_cannot_say_is_a_description_error_and_nothing_is_written(tmp_path, system, version, message):
    with pytest.raises(DescriptionError, match=message.replace("(", r"\(").replace(")", r"\)")) as err:
        write(system, tmp_path / "x.ssd", version)
    assert isinstance(err.value, ValueError) and not (tmp_path / "x.ssd").exists()


def test_parse_refuses_what_the_model_does_not_hold():
    data = to_bytes(_system())
    with pytest.raises(DescriptionError, match="line 3: System has Connectors"):
        parse(data.replace(b"<ssd:Elements>", b"<ssd:Connectors/><ssd:Elements>"))
    with pytest.raises(DescriptionError, match="Component has href"):
        parse(data.replace(b'<ssd:Component name="g"', b'<ssd:Component href="x" name="g"'))
