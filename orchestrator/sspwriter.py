"""The one SSP writer: a small model of a system and its SSP 1.0 / SSP 2.0 .ssd and .ssv files.

The model is plain data; nothing in it is read from an FMU (callers type the connectors from
wherever they know them: a wrapper class, a modelDescription.xml, an existing source):

* :class:`SystemStructure` -- the system: its :class:`Component` elements, the
  :class:`Connection` elements between their connectors, the default experiment
  (:class:`~dobsim.orchestrator.system.Experiment`, which the reader returns too: startTime,
  stopTime and dobsim's ``org.dobsim.master`` annotation), :class:`Unit` and
  :class:`Enumeration` definitions;
* :class:`Component` -- one FMU (``source``), its :class:`Connector` list and the
  :class:`ParameterSet` bound to it inline;
* :class:`ParameterSet` of :class:`Parameter` -- a component's inline binding, or an .ssv file.

:func:`to_bytes` serialises a system (.ssd) or a parameter set (.ssv); :func:`write` writes
that to a file. SSP 2.0 (``version="2.0"``, the SSP 1.0 namespaces) is what arrays need: a
connector or parameter with ``dimensions`` gets one ``ssc:Dimension`` per axis, an array value
is one row-major list, a connection's ``start_indices`` / ``end_indices`` (1-based, one per
axis) name one element; it also has the FMI 3.0 types (``Float64``, ``Int32`` ...). Without an
explicit ``version`` the file is SSP 1.0 unless the model needs 2.0 (:func:`required_version`).
The model is checked first (names unique, connections between declared connectors of the same
shape, value counts, what the version can say), then the file against its version's schema
(fmpy's SSP 1.0 XSDs, ``orchestrator/schema/ssp2``); every failure is a
:class:`~dobsim.errors.DescriptionError` naming the component, connector or parameter.

:func:`parse` reads such a file back into the model, refusing what the model cannot hold (so
nothing is dropped unsaid): ``to_bytes(parse(data), version)`` is ``data`` for a file written
here. Runs read systems with :func:`dobsim.orchestrator.system.read_ssd`, which checks them
against their FMUs; :func:`parse` is for rewriting a source (the FMI 3.0 sources of
:mod:`dobsim.fmus.tooling.ssp3`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from lxml import etree

from dobsim.errors import DescriptionError
from dobsim.orchestrator import _xml
from dobsim.orchestrator._xml import DOBSIM_ANNOTATION, DOBSIM_NS, NS, SSC, SSD, SSV, local
from dobsim.orchestrator.system import Experiment

__all__ = ["SystemStructure", "Component", "Connector", "Connection", "Parameter", "ParameterSet", "Unit",
           "Enumeration", "Experiment", "required_version", "to_bytes", "write", "parse", "FLOATS", "INTEGERS",
           "TYPES", "BASE_UNITS", "FMU"]

FLOATS = ("Real", "Float64", "Float32")
INTEGERS = ("Integer", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64")
TYPES = {"1.0": ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary"),
         "2.0": (*FLOATS, *INTEGERS, "Boolean", "String", "Enumeration", "Binary", "Clock")}
"""The ssc / ssv type elements of each SSP version."""
BASE_UNITS = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
"""The SI base-unit exponents of an ssc:BaseUnit, in the order they are written."""
FMU = "application/x-fmu-sharedlibrary"
_ARRAY_TYPES = (*FLOATS, *INTEGERS, "Boolean")  # a value list of these is one space-separated list


@dataclass
class Connector:
    """A component's connector.

    ``kind`` as SSP names it (``"input"``, ``"output"``, ``"parameter"`` ...); ``type`` the
    ssc type element (:data:`TYPES`); ``unit`` the name of a :class:`Unit` (real types);
    ``dimensions`` the sizes of an array's axes (SSP 2.0; ``()`` for a scalar);
    ``enumeration`` the :class:`Enumeration` an Enumeration connector names.
    """
    name: str
    kind: str
    type: str = "Real"
    unit: str | None = None
    dimensions: tuple = ()
    description: str | None = None
    enumeration: str | None = None


@dataclass
class Parameter:
    """One value of a parameter set: a scalar, or an array (any nesting, row-major) of
    ``dimensions`` (SSP 2.0); ``type`` as for :class:`Connector`. An Enumeration value is the
    item's name."""
    name: str
    value: object
    type: str = "Real"
    dimensions: tuple = ()
    enumeration: str | None = None


@dataclass
class ParameterSet:
    """An ssv:ParameterSet: a component's inline binding, or the content of an .ssv file
    (there, names are ``"component.variable"``)."""
    name: str
    parameters: list = field(default_factory=list)


@dataclass
class Component:
    """An FMU component: ``source`` as the SSD names it (``"resources/Gain.fmu"``),
    ``parameters`` bound inline (None: no binding)."""
    name: str
    source: str
    connectors: list = field(default_factory=list)
    parameters: ParameterSet | None = None
    description: str | None = None
    type: str | None = FMU


@dataclass
class Connection:
    """``end_element.end_connector := start_element.start_connector`` (times ``factor`` plus
    ``offset``: an ssc:LinearTransformation where either is given). The indices name one element
    of an array connector (SSP 2.0, 1-based, one per axis); without them an array connects to
    an array of the same shape, element by element."""
    start_element: str
    start_connector: str
    end_element: str
    end_connector: str
    start_indices: tuple = ()
    end_indices: tuple = ()
    factor: float | None = None
    offset: float | None = None

    def __str__(self):
        def end(element, connector, indices):
            return f"{element}.{connector}" + (f"[{','.join(map(str, indices))}]" if indices else "")
        return (f"{end(self.start_element, self.start_connector, self.start_indices)} -> "
                f"{end(self.end_element, self.end_connector, self.end_indices)}")


@dataclass
class Unit:
    """An ssc:Unit: SI base-unit exponents (:data:`BASE_UNITS`; absent ones are 0), factor, offset."""
    name: str
    exponents: dict = field(default_factory=dict)
    factor: float = 1.0
    offset: float = 0.0


@dataclass
class Enumeration:
    """An ssc:Enumeration: ``items`` as (name, value) pairs."""
    name: str
    items: tuple = ()


@dataclass
class SystemStructure:
    """A system: the SSD's name and description are the system's. ``experiment`` None writes no
    DefaultExperiment; an :class:`Experiment` writes the times it has, and dobsim's annotation
    where it has an algorithm, step, divergence limit, rates or order."""
    name: str
    components: list = field(default_factory=list)
    connections: list = field(default_factory=list)
    experiment: Experiment | None = None
    description: str | None = None
    generation_tool: str | None = None
    units: list = field(default_factory=list)
    enumerations: list = field(default_factory=list)


# --- the model's checks ----------------------------------------------------------------------------
def _parameter_sets(item):
    if isinstance(item, ParameterSet):
        return [item]
    return [c.parameters for c in item.components if c.parameters is not None]


def required_version(item) -> str:
    """The SSP version a system or parameter set needs: "2.0" where it has an array, an indexed
    connection or a type SSP 1.0 does not have, else "1.0".

    Parameters
    ----------
    item : SystemStructure or ParameterSet
        What is to be written.

    Returns
    -------
    str
        ``"1.0"`` or ``"2.0"``.
    """
    typed = [p for s in _parameter_sets(item) for p in s.parameters]
    indexed = []
    if isinstance(item, SystemStructure):
        typed += [c for comp in item.components for c in comp.connectors]
        indexed = [c for c in item.connections if c.start_indices or c.end_indices]
    needs2 = indexed or any(t.dimensions or t.type not in TYPES["1.0"] for t in typed)
    return "2.0" if needs2 else "1.0"


def _version(item, version):
    if version is None:
        return required_version(item)
    if version not in TYPES:
        raise DescriptionError(f"SSP version {version!r}: expected one of {', '.join(TYPES)}")
    return version


def _check_typed(where, item, version):
    """What SSP ``version`` cannot say about a connector or parameter."""
    if item.type not in TYPES[version]:
        raise DescriptionError(f"{where}: {item.type!r} is not an SSP {version} type ({', '.join(TYPES[version])})")
    if item.dimensions and version == "1.0":
        raise DescriptionError(f"{where}: an array of shape {tuple(item.dimensions)}; SSP 1.0 has no arrays "
                               "(write SSP 2.0)")
    if item.dimensions and item.type not in _ARRAY_TYPES:
        raise DescriptionError(f"{where}: arrays of {item.type} are not supported")
    if any(not isinstance(n, (int, np.integer)) or n < 1 for n in item.dimensions):
        raise DescriptionError(f"{where}: dimensions {tuple(item.dimensions)} are not positive whole numbers")


def _unique(where, names):
    seen = set()
    for name in names:
        if name in seen:
            raise DescriptionError(f"{where}: two named {name!r}")
        seen.add(name)


def _check_set(pset, version, where):
    _unique(f"parameter set {pset.name!r}", [p.name for p in pset.parameters])
    for p in pset.parameters:
        _check_typed(f"{where}{p.name}", p, version)


def _check(structure, version):
    _unique(f"system {structure.name!r}: components", [c.name for c in structure.components])
    connectors = {}
    for comp in structure.components:
        _unique(f"component {comp.name!r}: connectors", [c.name for c in comp.connectors])
        for c in comp.connectors:
            _check_typed(f"{comp.name}.{c.name}", c, version)
        connectors[comp.name] = {c.name: c for c in comp.connectors}
        if comp.parameters is not None:
            _check_set(comp.parameters, version, f"{comp.name}.")
    for con in structure.connections:
        shapes = []
        for element, name, indices in ((con.start_element, con.start_connector, con.start_indices),
                                       (con.end_element, con.end_connector, con.end_indices)):
            c = connectors.get(element, {}).get(name)
            if c is None:
                raise DescriptionError(f"connection {con}: {element}.{name} is not a connector of the system")
            dims = tuple(c.dimensions)
            if indices and (version == "1.0" or len(indices) != len(dims)
                            or not all(1 <= i <= n for i, n in zip(indices, dims))):
                raise DescriptionError(f"connection {con}: {element}.{name} has shape {dims}; indices name one "
                                       "element (1-based, one per axis, SSP 2.0)")
            shapes.append(() if indices else dims)
        if shapes[0] != shapes[1]:
            ends = str(con).split(" -> ")
            raise DescriptionError(f"'{ends[0]}' -> '{ends[1]}': shapes {shapes[0]} and {shapes[1]} differ "
                                   "(name one element with start_indices / end_indices)")


# --- serialisation ---------------------------------------------------------------------------------
def _num(value):
    return repr(float(value))


def _text(value, typ):
    if typ in FLOATS:
        return repr(float(value))
    if typ in INTEGERS:
        return str(int(value))
    if typ == "Boolean":
        return "true" if value else "false"
    if typ == "Binary":  # xs:hexBinary
        return bytes(value).hex() if isinstance(value, (bytes, bytearray)) else str(value)
    return str(value)


def _value_text(where, p):
    if not p.dimensions:
        if np.ndim(p.value) != 0:
            raise DescriptionError(f"{where}: an array value for a scalar (give its dimensions)")
        return _text(p.value, p.type)
    values = np.ravel(np.asarray(p.value))
    if values.size != int(np.prod(p.dimensions)):
        raise DescriptionError(f"{where}: {values.size} values for an array of shape {tuple(p.dimensions)}")
    return " ".join(_text(v, p.type) for v in values)


def _sub(parent, ns, tag, **attrs):
    """A child element; attributes in the order given, those that are None left out."""
    el = etree.SubElement(parent, f"{{{ns}}}{tag}")
    for key, value in attrs.items():
        if value is not None:
            el.set(key, value)
    return el


def _typed(parent, ns, item, **attrs):
    """The type element of a connector or parameter, then its ssc:Dimension elements."""
    _sub(parent, ns, item.type, **attrs, name=item.enumeration)
    for n in item.dimensions:
        _sub(parent, SSC, "Dimension", size=str(int(n)))


def _fill_set(el, pset, version, where):
    el.set("version", version)
    el.set("name", pset.name)
    params = _sub(el, SSV, "Parameters")
    for p in pset.parameters:
        _typed(_sub(params, SSV, "Parameter", name=p.name), SSV, p, value=_value_text(f"{where}{p.name}", p))
    return el


def _experiment(root, exp):
    de = _sub(root, SSD, "DefaultExperiment", startTime=None if exp.start is None else _num(exp.start),
              stopTime=None if exp.stop is None else _num(exp.stop))
    if (exp.algorithm is None and exp.step is None and exp.divergence_limit is None and exp.step_timeout is None
            and not exp.rates and not exp.order and not exp.interfaces and not exp.couple):
        return
    ann = _sub(_sub(de, SSD, "Annotations"), SSC, "Annotation", type=DOBSIM_ANNOTATION)
    master = etree.SubElement(ann, f"{{{DOBSIM_NS}}}Master", nsmap={"dobsim": DOBSIM_NS})
    for key, value in (("algorithm", exp.algorithm), ("step", exp.step), ("divergenceLimit", exp.divergence_limit),
                       ("stepTimeout", exp.step_timeout)):
        if value is not None:
            master.set(key, value if key == "algorithm" else _num(value))
    for comp, every in exp.rates.items():
        _sub(master, DOBSIM_NS, "Rate", component=comp, every=str(int(every)))
    if exp.order:
        _sub(master, DOBSIM_NS, "Order").text = " ".join(exp.order)
    for comp, use in exp.interfaces.items():
        _sub(master, DOBSIM_NS, "Interface", component=comp, use=use)
    for group in exp.couple:
        _sub(master, DOBSIM_NS, "Couple").text = " ".join(group)


def _definitions(root, structure):
    if structure.enumerations:
        el = _sub(root, SSD, "Enumerations")
        for e in structure.enumerations:
            ee = _sub(el, SSC, "Enumeration", name=e.name)
            for name, value in e.items:
                _sub(ee, SSC, "Item", name=name, value=str(int(value)))
    if structure.units:
        el = _sub(root, SSD, "Units")
        for u in structure.units:
            base = {k: str(int(u.exponents[k])) for k in BASE_UNITS if u.exponents.get(k, 0)}
            if u.factor != 1.0:
                base["factor"] = _num(u.factor)
            if u.offset != 0.0:
                base["offset"] = _num(u.offset)
            _sub(_sub(el, SSC, "Unit", name=u.name), SSC, "BaseUnit", **base)


def _ssd_root(structure, version):
    root = etree.Element(f"{{{SSD}}}SystemStructureDescription", nsmap=NS)
    for key, value in (("version", version), ("name", structure.name), ("description", structure.description),
                       ("generationTool", structure.generation_tool)):
        if value is not None:
            root.set(key, value)
    system = _sub(root, SSD, "System", name=structure.name, description=structure.description)
    elements = _sub(system, SSD, "Elements")
    for comp in structure.components:
        el = _sub(elements, SSD, "Component", name=comp.name, type=comp.type, source=comp.source,
                  description=comp.description)
        connectors = _sub(el, SSD, "Connectors")
        for c in comp.connectors:
            _typed(_sub(connectors, SSD, "Connector", name=c.name, kind=c.kind, description=c.description), SSC, c,
                   unit=c.unit)
        if comp.parameters is not None:
            values = _sub(_sub(_sub(el, SSD, "ParameterBindings"), SSD, "ParameterBinding"), SSD, "ParameterValues")
            _fill_set(_sub(values, SSV, "ParameterSet"), comp.parameters, version, f"{comp.name}.")
    if structure.connections:
        connections = _sub(system, SSD, "Connections")
        for con in structure.connections:
            el = _sub(connections, SSD, "Connection", startElement=con.start_element,
                      startConnector=con.start_connector, endElement=con.end_element, endConnector=con.end_connector,
                      startIndices=" ".join(map(str, con.start_indices)) or None,
                      endIndices=" ".join(map(str, con.end_indices)) or None)
            if con.factor is not None or con.offset is not None:
                _sub(el, SSC, "LinearTransformation", factor=_num(1.0 if con.factor is None else con.factor),
                     offset=_num(0.0 if con.offset is None else con.offset))
    _definitions(root, structure)
    if structure.experiment is not None:
        _experiment(root, structure.experiment)
    return root


def _validated(root, schema, version, what):
    name = schema if version == "1.0" else f"ssp2/{schema}"
    problems = [m.split(": ", 1)[-1] for m in _xml.schema_problems(root, name)]  # no lines: not yet a file
    if problems:
        raise DescriptionError(f"{what}: the SSP {version} file written does not validate against {schema}: "
                               + "; ".join(problems))
    return root


def _serialised(root):
    etree.indent(root, space="  ")
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _ssd_bytes(structure, version):
    _check(structure, version)
    root = _validated(_ssd_root(structure, version), "SystemStructureDescription.xsd", version, structure.name)
    for comp, pset in zip([c for c in structure.components if c.parameters is not None],
                          root.iterfind("ssd:System/ssd:Elements/ssd:Component/ssd:ParameterBindings/"
                                        "ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet", NS)):
        _validated(pset, "SystemStructureParameterValues.xsd", version, f"{structure.name}: component {comp.name!r}")
    return _serialised(root)


def _ssv_bytes(parameters, version):
    _check_set(parameters, version, "")
    nsmap = {"ssv": SSV, **({"ssc": SSC} if any(p.dimensions for p in parameters.parameters) else {})}
    root = _fill_set(etree.Element(f"{{{SSV}}}ParameterSet", nsmap=nsmap), parameters, version, "")
    return _serialised(_validated(root, "SystemStructureParameterValues.xsd", version, repr(parameters.name)))


def to_bytes(item: SystemStructure | ParameterSet, version: str | None = None) -> bytes:
    """The .ssd file of a system, or the .ssv file of a parameter set.

    Parameters
    ----------
    item : SystemStructure or ParameterSet
        What to write (an .ssv's names are ``"component.variable"``).
    version : {"1.0", "2.0"}, optional
        The SSP version to write (default: :func:`required_version`).

    Returns
    -------
    bytes
        The document (UTF-8, XML declaration, two-space indent), valid against the version's
        schema; an SSD's inline parameter sets valid against its SSV schema too.

    Raises
    ------
    DescriptionError
        Two components, connectors or parameters of one name, a connection that names no
        declared connector or joins different shapes, a value list of the wrong length, an
        array or type the version does not have, or a schema violation.
    """
    version = _version(item, version)
    return _ssd_bytes(item, version) if isinstance(item, SystemStructure) else _ssv_bytes(item, version)


def write(item: SystemStructure | ParameterSet, path, version: str | None = None) -> Path:
    """Write :func:`to_bytes` to a file: a system's .ssd or a parameter set's .ssv.

    Parameters
    ----------
    item : SystemStructure or ParameterSet
        What to write.
    path : str or pathlib.Path
        The file (its folder must exist).
    version : {"1.0", "2.0"}, optional
        The SSP version (default: :func:`required_version`).

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    DescriptionError
        As for :func:`to_bytes`; nothing is written.
    """
    data = to_bytes(item, version)
    Path(path).write_bytes(data)
    return Path(path)


# --- reading the model back ------------------------------------------------------------------------
def _children(el, label, attributes=(), children=()):
    """The element children of el, refusing attributes and children the model does not hold."""
    kids = [c for c in el if isinstance(c.tag, str)]
    extra = [a for a in el.attrib if a not in attributes] + [local(c) for c in kids if local(c) not in children]
    if extra:
        raise DescriptionError(f"{label}: line {el.sourceline}: {local(el)} has {', '.join(extra)}, which "
                               "dobsim's SSP writer does not write")
    return kids


def _one(el, label, name, own=(), attributes=(), children=()):
    """The one child ``name`` of el (whose attributes are ``own``), and that child's children."""
    kids = _children(el, label, own, (name,))
    if len(kids) != 1:
        raise DescriptionError(f"{label}: line {el.sourceline}: {local(el)} has {len(kids)} {name} elements; "
                               "dobsim's SSP writer writes one")
    return kids[0], _children(kids[0], label, attributes, children)


def _parsed(raw, typ):
    if typ in FLOATS:
        return float(raw)
    if typ in INTEGERS:
        return int(raw)
    if typ == "Binary":
        return bytes.fromhex(raw or "")
    return raw in ("true", "1") if typ == "Boolean" else raw


def _typed_from(el, label, own, attributes):
    """(type element, dimensions) of a connector or parameter."""
    kids = _children(el, label, own, (*TYPES["2.0"], "Dimension"))
    types = [k for k in kids if local(k) != "Dimension"]
    if len(types) != 1:
        raise DescriptionError(f"{label}: line {el.sourceline}: {el.get('name')!r} needs one type element")
    _children(types[0], label, attributes)
    return types[0], tuple(int(d.get("size")) for d in kids if local(d) == "Dimension")


def _set_from(el, label):
    _, kids = _one(el, label, "Parameters", ("version", "name"), children=("Parameter",))
    parameters = []
    for p in kids:
        typ, dims = _typed_from(p, label, ("name",), ("value", "name"))
        raw, t = typ.get("value"), local(typ)
        if raw is None:
            raise DescriptionError(f"{label}: line {typ.sourceline}: {p.get('name')!r} has no value attribute")
        value = np.array([_parsed(r, t) for r in raw.split()]).reshape(dims) if dims else _parsed(raw, t)
        parameters.append(Parameter(p.get("name"), value, t, dims, typ.get("name")))
    return ParameterSet(el.get("name"), parameters)


def _component_from(el, label):
    kids = _children(el, label, ("name", "type", "source", "description"), ("Connectors", "ParameterBindings"))
    connectors, pset = [], None
    for kid in kids:
        if local(kid) == "Connectors":
            for c in _children(kid, label, children=("Connector",)):
                typ, dims = _typed_from(c, label, ("name", "kind", "description"), ("unit", "name"))
                connectors.append(Connector(c.get("name"), c.get("kind"), local(typ), typ.get("unit"), dims,
                                            c.get("description"), typ.get("name")))
        else:
            binding, _ = _one(kid, label, "ParameterBinding", children=("ParameterValues",))
            values, _ = _one(binding, label, "ParameterValues", children=("ParameterSet",))
            pset = _set_from(_one(values, label, "ParameterSet", attributes=("version", "name"),
                                  children=("Parameters",))[0], label)
    return Component(el.get("name"), el.get("source"), connectors, pset, el.get("description"), el.get("type"))


def _connection_from(el, label):
    kids = _children(el, label, ("startElement", "startConnector", "endElement", "endConnector", "startIndices",
                                 "endIndices"), ("LinearTransformation",))
    lt = {}
    for kid in kids:
        _children(kid, label, ("factor", "offset"))
        lt = dict(factor=float(kid.get("factor", 1)), offset=float(kid.get("offset", 0)))
    indices = {f"{end}_indices": tuple(int(i) for i in el.get(f"{end}Indices", "").split()) for end in ("start", "end")}
    return Connection(el.get("startElement"), el.get("startConnector"), el.get("endElement"), el.get("endConnector"),
                      **indices, **lt)


def _experiment_from(el, label):
    fields = {key: float(el.get(attr)) for attr, key in (("startTime", "start"), ("stopTime", "stop"))
              if el.get(attr) is not None}
    for anns in _children(el, label, ("startTime", "stopTime"), ("Annotations",)):
        ann, masters = _one(anns, label, "Annotation", attributes=("type",), children=("Master",))
        if ann.get("type") != DOBSIM_ANNOTATION or len(masters) != 1:
            raise DescriptionError(f"{label}: line {ann.sourceline}: only dobsim's {DOBSIM_ANNOTATION} annotation "
                                   "is written here")
        master = masters[0]
        rates, order, interfaces, couple = {}, (), {}, ()
        for kid in _children(master, label, ("algorithm", "step", "divergenceLimit", "stepTimeout"),
                             ("Rate", "Order", "Interface", "Couple")):
            if local(kid) == "Rate":
                rates[kid.get("component")] = int(kid.get("every"))
            elif local(kid) == "Interface":
                interfaces[kid.get("component")] = kid.get("use")
            elif local(kid) == "Couple":
                couple += (tuple((kid.text or "").split()),)
            else:
                order = tuple((kid.text or "").split())
        fields.update(algorithm=master.get("algorithm"), rates=rates, order=order, interfaces=interfaces, couple=couple,
                      **{key: float(master.get(attr)) for attr, key in (("step", "step"), ("divergenceLimit",
                                                                                           "divergence_limit"),
                                                                        ("stepTimeout", "step_timeout"))
                         if master.get(attr) is not None})
    return Experiment(**fields)


def parse(data: bytes, label: str = "SSP file") -> SystemStructure | ParameterSet:
    """The model of an .ssd or .ssv file, as :func:`to_bytes` would write it.

    Parameters
    ----------
    data : bytes
        The file.
    label : str, optional
        Name of the file in messages.

    Returns
    -------
    SystemStructure or ParameterSet
        An SSD's components (FMUs with inline bindings), connections, units, enumerations and
        default experiment; an SSV's values (arrays as numpy arrays of their dimensions).

    Raises
    ------
    XMLProblem
        Not well-formed, or it declares a DOCTYPE.
    DescriptionError
        Neither an SSD nor an SSV, or it holds what this model does not (nested systems, signal
        dictionaries, parameter files bound by reference, other annotations ...), or the
        System's name or description is not the file's.
    """
    root = _xml.parse(data, label)
    if root.tag == f"{{{SSV}}}ParameterSet":
        return _set_from(root, label)
    if root.tag != f"{{{SSD}}}SystemStructureDescription":
        raise DescriptionError(f"{label}: the root element {local(root)!r} is neither an SSD's nor an SSV's")
    kids = _children(root, label, ("version", "name", "description", "generationTool"),
                     ("System", "Enumerations", "Units", "DefaultExperiment"))
    structure = SystemStructure(root.get("name"), description=root.get("description"),
                                generation_tool=root.get("generationTool"))
    for kid in kids:
        tag = local(kid)
        if tag == "System":
            if (kid.get("name"), kid.get("description")) != (structure.name, structure.description):
                raise DescriptionError(f"{label}: line {kid.sourceline}: the System's name and description are "
                                       "not the file's")
            for part in _children(kid, label, ("name", "description"), ("Elements", "Connections")):
                if local(part) == "Elements":
                    structure.components = [_component_from(c, label)
                                            for c in _children(part, label, children=("Component",))]
                else:
                    structure.connections = [_connection_from(c, label)
                                             for c in _children(part, label, children=("Connection",))]
        elif tag == "Enumerations":
            structure.enumerations = [
                Enumeration(e.get("name"), tuple((i.get("name"), int(i.get("value")))
                                                 for i in _children(e, label, ("name",), ("Item",))))
                for e in _children(kid, label, children=("Enumeration",))]
        elif tag == "Units":
            for u in _children(kid, label, children=("Unit",)):
                base, _ = _one(u, label, "BaseUnit", ("name",), (*BASE_UNITS, "factor", "offset"))
                structure.units.append(Unit(u.get("name"), {k: int(base.get(k)) for k in BASE_UNITS if base.get(k)},
                                            float(base.get("factor", 1)), float(base.get("offset", 0))))
        else:
            structure.experiment = _experiment_from(kid, label)
    return structure
