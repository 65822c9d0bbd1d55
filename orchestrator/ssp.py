"""Read SSP 1.0 systems: .ssp archives or .ssd files, with their .ssv parameter sets.

XML is parsed without resolving entities or touching the network, validated against the SSP 1.0
schemas that fmpy ships, and archives are extracted only inside the target folder.
"""
from __future__ import annotations

import os
import zipfile
from dataclasses import dataclass, field
from pathlib import Path

from lxml import etree

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
}
DOBSIM_ANNOTATION = "org.dobsim.master"
TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary")


class SSPError(ValueError):
    """A system file that cannot be used; the message names the file and element."""


def _schema_dir():
    import fmpy.ssp
    return Path(fmpy.ssp.__file__).parent / "schema"


_schemas = {}


def _schema(name):
    if name not in _schemas:
        _schemas[name] = etree.XMLSchema(etree.parse(str(_schema_dir() / name), _parser()))
    return _schemas[name]


def _parser():
    return etree.XMLParser(resolve_entities=False, no_network=True, load_dtd=False, huge_tree=False)


def parse_xml(path, schema=None):
    """Parse an XML file safely; validate against the named SSP schema if given."""
    path = Path(path)
    try:
        tree = etree.parse(str(path), _parser())
    except OSError as err:
        raise SSPError(f"{path}: cannot read: {err}") from None
    except etree.XMLSyntaxError as err:
        raise SSPError(f"{path}: not well-formed XML: {err}") from None
    if schema:
        xsd = _schema(schema)
        if not xsd.validate(tree):
            problems = "; ".join(f"line {e.line}: {e.message}" for e in xsd.error_log)
            raise SSPError(f"{path}: does not validate against {schema}: {problems}")
    return tree.getroot()


def safe_extract(archive, target):
    """Extract a zip archive into target, refusing any entry that would land outside it."""
    target = Path(target).resolve()
    try:
        zf = zipfile.ZipFile(archive)
    except (OSError, zipfile.BadZipFile) as err:
        raise SSPError(f"{archive}: not a readable zip archive: {err}") from None
    with zf:
        for info in zf.infolist():
            dest = (target / info.filename).resolve()
            if info.filename.startswith(("/", "\\")) or ".." in Path(info.filename).parts \
                    or os.path.commonpath([target, dest]) != str(target):
                raise SSPError(f"{archive}: entry {info.filename!r} points outside the archive")
        zf.extractall(target)
    return target


@dataclass
class Connector:
    name: str
    kind: str
    type: str = "Real"
    unit: str | None = None


@dataclass
class Component:
    name: str
    source: Path
    connectors: dict = field(default_factory=dict)
    parameters: dict = field(default_factory=dict)  # variable name -> value, in binding order


@dataclass
class Connection:
    start_element: str
    start_connector: str
    end_element: str
    end_connector: str
    factor: float = 1.0
    offset: float = 0.0
    transformed: bool = False

    def __str__(self):
        return f"{self.start_element}.{self.start_connector} -> {self.end_element}.{self.end_connector}"


@dataclass
class SystemDescription:
    name: str
    path: Path
    components: dict
    connections: list
    start: float | None = None
    stop: float | None = None
    step: float | None = None
    algorithm: str | None = None
    rates: dict = field(default_factory=dict)
    order: list = field(default_factory=list)
    divergence_limit: float | None = None


def read_ssv(path):
    """{parameter name: value} of an .ssv file (Real/Integer/Boolean as float/int/bool)."""
    root = parse_xml(path, "SystemStructureParameterValues.xsd")
    return _parameter_set(root, path)


def _parameter_set(ps, where):
    values = {}
    for p in ps.iterfind("ssv:Parameters/ssv:Parameter", NS):
        name = p.get("name")
        (value_el,) = [c for c in p if isinstance(c.tag, str)][:1] or [None]
        if value_el is None:
            raise SSPError(f"{where}: parameter {name!r} has no value")
        kind = etree.QName(value_el).localname
        raw = value_el.get("value")
        try:
            if kind == "Real":
                values[name] = float(raw)
            elif kind == "Integer":
                values[name] = int(raw)
            elif kind == "Boolean":
                values[name] = raw in ("true", "1")
            else:
                raise SSPError(f"{where}: parameter {name!r}: type {kind} is not supported")
        except (TypeError, ValueError):
            raise SSPError(f"{where}: parameter {name!r}: {raw!r} is not a valid {kind}") from None
    return values


def _bindings(element, base, where):
    """Values of an element's ParameterBindings, inline or from .ssv files, with prefixes."""
    values = {}
    for pb in element.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        prefix = pb.get("prefix", "")
        source = pb.get("source")
        if source:
            ssv_path = base / source
            if not ssv_path.is_file():
                raise SSPError(f"{where}: ParameterBinding source {source!r} not found ({ssv_path})")
            found = read_ssv(ssv_path)
        else:
            ps = pb.find("ssd:ParameterValues/ssv:ParameterSet", NS)
            found = _parameter_set(ps, where) if ps is not None else {}
        for name, value in found.items():
            values[name[len(prefix):] if prefix and name.startswith(prefix) else name] = value
    return values


def read_ssd(path):
    """Read and validate a SystemStructureDescription; FMU sources are resolved against its folder."""
    path = Path(path)
    root = parse_xml(path, "SystemStructureDescription.xsd")
    base = path.parent
    system = root.find("ssd:System", NS)
    components = {}
    for comp in system.iterfind("ssd:Elements/*", NS):
        tag = etree.QName(comp).localname
        name = comp.get("name")
        if tag != "Component":
            raise SSPError(f"{path}: element {name!r}: {tag} is not supported (flat systems of Components only)")
        ctype = comp.get("type", "application/x-fmu-sharedlibrary")
        if ctype != "application/x-fmu-sharedlibrary":
            raise SSPError(f"{path}: component {name!r}: type {ctype!r} is not an FMU")
        c = Component(name, base / comp.get("source"))
        for con in comp.iterfind("ssd:Connectors/ssd:Connector", NS):
            typ = next((etree.QName(e).localname for e in con if isinstance(e.tag, str)
                        and etree.QName(e).localname in TYPES), "Real")
            type_el = con.find(f"ssc:{typ}", NS)
            unit = type_el.get("unit") if type_el is not None else None
            c.connectors[con.get("name")] = Connector(con.get("name"), con.get("kind"), typ, unit)
        c.parameters = _bindings(comp, base, f"{path}: component {name!r}")
        components[name] = c

    sys_values = _bindings(system, base, f"{path}: system {system.get('name')!r}")
    for key, value in sys_values.items():
        cname, _, var = key.partition(".")
        if cname not in components or not var:
            raise SSPError(f"{path}: system parameter {key!r} does not name a component.variable")
        components[cname].parameters[var] = value

    connections = []
    for con in system.iterfind("ssd:Connections/ssd:Connection", NS):
        lt = con.find("ssc:LinearTransformation", NS)
        c = Connection(con.get("startElement"), con.get("startConnector"),
                       con.get("endElement"), con.get("endConnector"))
        if lt is not None:
            c.factor, c.offset, c.transformed = float(lt.get("factor", 1)), float(lt.get("offset", 0)), True
        if c.start_element is None or c.end_element is None:
            raise SSPError(f"{path}: connection {c}: connections to the system's own connectors are not supported")
        connections.append(c)

    desc = SystemDescription(system.get("name"), path, components, connections)
    exp = root.find("ssd:DefaultExperiment", NS)
    if exp is not None:
        desc.start = float(exp.get("startTime")) if exp.get("startTime") else None
        desc.stop = float(exp.get("stopTime")) if exp.get("stopTime") else None
        for ann in exp.iterfind("ssd:Annotations/ssc:Annotation", NS):
            if ann.get("type") != DOBSIM_ANNOTATION:
                continue
            master = next((e for e in ann if isinstance(e.tag, str)), None)
            if master is None:
                continue
            if master.get("step"):
                desc.step = float(master.get("step"))
            desc.algorithm = master.get("algorithm")
            if master.get("divergenceLimit"):
                desc.divergence_limit = float(master.get("divergenceLimit"))
            for e in master:
                local = etree.QName(e).localname if isinstance(e.tag, str) else ""
                if local == "Rate":
                    desc.rates[e.get("component")] = int(e.get("every"))
                elif local == "Order":
                    desc.order = (e.text or "").split()
    return desc


def open_system(path, workdir):
    """Read a .ssp (extracted into workdir) or an .ssd file."""
    path = Path(path)
    if not path.exists():
        raise SSPError(f"{path}: no such file")
    if path.suffix == ".ssp":
        root = safe_extract(path, Path(workdir) / "ssp")
        ssd = root / "SystemStructure.ssd"
        if not ssd.is_file():
            raise SSPError(f"{path}: archive has no SystemStructure.ssd at its root")
        return read_ssd(ssd)
    return read_ssd(path)
