"""The System model: an SSP 1.0 or 2.0 system and the FMUs it names, read once, wired and checked.

:func:`read_ssd` reads a SystemStructureDescription (components, connectors, parameter bindings,
connections, DefaultExperiment and dobsim's ``org.dobsim.master`` annotation) into an
:class:`Ssd`; :func:`open_system` reads an .ssp archive or an .ssd file and its FMUs (FMI 2.0
and FMI 3.0, :func:`orchestrator.fmumodel.read_fmu`) into a :class:`System` whose connections
are resolved into :class:`Wire` objects (source output -> sink input, factor/offset, types and
units checked). Every reader returns its problems instead of raising at the first one.

SSP 2.0 (``version="2.0"``, the SSP 1.0 namespaces; validated against the 2.0 schemas) adds
FMI 3.0 types (``ssc:Float64``, ``ssc:Int32`` ...) and arrays: a connector with
``ssc:Dimension`` elements names an FMI 3.0 array variable; a connection between two arrays of
the same shape connects element i to element i, and ``startIndices``/``endIndices`` restrict a
connection to one element (one 1-based index per dimension, as FMI 3.0's structured names
count); an array parameter value is a row-major list with ``ssc:Dimension`` elements. Arrays
are resolved into their elements (``q[1]`` .. ``q[n]``, see :mod:`orchestrator.fmumodel`), so
every wire joins two scalars.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path, PurePosixPath

import numpy as np

from dobsim.orchestrator import _xml, archive
from dobsim.orchestrator._xml import NS, local
from dobsim.orchestrator.fmumodel import KINDS, read_fmu, resized
from dobsim.orchestrator.problems import Problem, SSPError, raise_errors

CONNECTOR_TYPES = ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary", "Clock", *KINDS)
SOURCE_KINDS = ("output",)        # what dobsim's masters can read from
SINK_KINDS = ("input",)           # and write to, every step
NUMERIC = ("Real", "Integer", "Enumeration")


@dataclass(frozen=True)
class EnumItem:
    """An SSV Enumeration value: the item's name, resolved against the FMU's declared type."""
    name: str


@dataclass(frozen=True)
class Connector:
    """``shape``: the sizes of its ssc:Dimension elements (None: a size the SSD leaves open)."""
    name: str
    kind: str
    type: str | None
    unit: str | None
    line: int = 0
    shape: tuple = ()


@dataclass(frozen=True)
class SsdComponent:
    name: str
    source: Path
    href: str                 # the source attribute as written
    connectors: dict
    parameters: dict          # variable name -> value, in binding order
    line: int = 0


@dataclass(frozen=True)
class SsdConnection:
    start_element: str | None
    start_connector: str
    end_element: str | None
    end_connector: str
    factor: float = 1.0
    offset: float = 0.0
    transformed: bool = False
    line: int = 0
    start_indices: tuple = ()  # SSP 2.0: one element of an array connector (1-based)
    end_indices: tuple = ()

    def __str__(self):
        def end(e, c, ix):
            return f"{e}.{c}" + (f"[{','.join(map(str, ix))}]" if ix else "")
        return (f"{end(self.start_element, self.start_connector, self.start_indices)} -> "
                f"{end(self.end_element, self.end_connector, self.end_indices)}")


@dataclass(frozen=True)
class Experiment:
    """DefaultExperiment and dobsim's annotation (absent values are None / empty)."""
    start: float | None = None
    stop: float | None = None
    step: float | None = None
    algorithm: str | None = None
    divergence_limit: float | None = None
    rates: dict = field(default_factory=dict)
    order: tuple = ()
    interfaces: dict = field(default_factory=dict)  # component -> 'me' | 'cs' (FMUs that offer both)
    step_timeout: float | None = None
    couple: tuple = ()  # groups of Model Exchange components integrated together (tuples of names)


@dataclass(frozen=True)
class Ssd:
    name: str
    path: Path
    label: str
    components: dict
    connections: tuple
    experiment: Experiment
    units: dict               # SSD unit name -> SI base-unit exponents


@dataclass(frozen=True)
class Component:
    """A component with its FMU: ``parameters`` are the SSD's bindings (variable -> value)."""
    name: str
    fmu: object               # FmuModel
    connectors: dict
    parameters: dict


@dataclass(frozen=True)
class Wire:
    """A resolved connection: ``end`` input := ``start`` output * factor + offset."""
    start: str                # component name
    output: object            # Variable
    end: str
    input: object             # Variable
    factor: float = 1.0
    offset: float = 0.0

    def __str__(self):
        return f"{self.start}.{self.output.name} -> {self.end}.{self.input.name}"


@dataclass(frozen=True)
class System:
    name: str
    path: Path                # the .ssp or .ssd given
    label: str
    components: dict          # name -> Component, in SSD order
    wires: tuple
    experiment: Experiment
    base: Path = None         # relative paths (e.g. .ssv files) resolve here: the SSD's folder

    def wire_into(self, component, variable):
        """The wire that feeds an input.

        Parameters
        ----------
        component : str
            Name of the component.
        variable : str
            Name of its input variable.

        Returns
        -------
        Wire or None
            The connection ending at that input; None when it is not connected.
        """
        return next((w for w in self.wires if w.end == component and w.input.name == variable), None)

    def unconnected_inputs(self):
        """The inputs no wire feeds (they keep their start values).

        Returns
        -------
        list of (str, Variable)
            Component name and input variable, in SSD and modelDescription order.
        """
        fed = {(w.end, w.input.name) for w in self.wires}
        return [(n, v) for n, c in self.components.items() for v in c.fmu.inputs if (n, v.name) not in fed]


# --- SSV / parameter sets ------------------------------------------------------------------------
def _value(kind, raw):
    """One SSV value of kind Real/Integer/Boolean/String/Enumeration/Binary from its text."""
    if kind == "Real":
        return float(raw)
    if kind == "Integer":
        return int(raw)
    if kind == "Boolean":
        if raw not in ("true", "false", "1", "0"):
            raise ValueError
        return raw in ("true", "1")
    if kind == "Binary":  # xs:hexBinary
        return bytes.fromhex(raw or "")
    return EnumItem(raw or "") if kind == "Enumeration" else (raw if raw is not None else "")


def _parameter_set(ps, label, P):
    """{name: value} of a ParameterSet; an SSP 2.0 array value gives one entry per element
    ('A[1,1]', 'A[1,2]' ..., row-major)."""
    values = {}
    for p in ps.iterfind("ssv:Parameters/ssv:Parameter", NS):
        name = p.get("name")
        value_el = next((c for c in p if isinstance(c.tag, str)), None)
        el = f'parameter "{name}" (line {p.sourceline})'
        if value_el is None:
            P.append(Problem(label, el, "ssp-parameter-binding", "has no value"))
            continue
        typ, raw = local(value_el), value_el.get("value")
        kind = KINDS.get(typ, typ)
        if kind not in ("Real", "Integer", "Boolean", "String", "Enumeration", "Binary"):
            P.append(Problem(label, el, "ssp-parameter-binding", f"{typ} values are not supported"))
            continue
        try:
            shape = tuple(int(d.get("size")) for d in p.iterfind("ssc:Dimension", NS))
        except TypeError:
            P.append(Problem(label, el, "ssp-parameter-binding", "an ssc:Dimension of a value needs a size"))
            continue
        try:
            if not shape:
                values[name] = _value(kind, raw)
                continue
            items = (raw or "").split()
            if len(items) != int(np.prod(shape)):
                P.append(Problem(label, el, "ssp-parameter-binding",
                                 f"{len(items)} values for an array of shape {shape} ({int(np.prod(shape))} elements)"))
                continue
            for ix, item in zip(np.ndindex(*shape), items):
                values[f"{name}[{','.join(str(i + 1) for i in ix)}]"] = _value(kind, item)
        except (TypeError, ValueError):
            P.append(Problem(label, el, "ssp-parameter-binding", f"{raw!r} is not a valid {typ}"))
    return values


def _read_xml(path, label, schema, P):
    """The validated root of an SSD or SSV file (None after a problem); ``schema`` is the SSP
    1.0 file name, the SSP 2.0 one is used for a root with version="2.0"."""
    try:
        data = Path(path).read_bytes()
    except OSError as err:
        P.append(Problem(label, "", "path", f"cannot read: {err.strerror or err}"))
        return None
    try:
        root = _xml.parse(data, label)
    except _xml.XMLProblem as err:
        P.append(Problem(label, "", "ssp-xml", str(err).split(": ", 1)[-1]))
        return None
    if root.get("version") == "2.0":
        schema = "ssp2/" + schema
    bad = _xml.schema_problems(root, schema)
    P += [Problem(label, m.split(":")[0], "ssp-xsd", f"does not validate against {schema}: {m.split(': ', 1)[-1]}")
          for m in bad]
    return None if bad else root


def read_ssv(path, label=None):
    """{parameter name: value} of an .ssv file.

    Parameters
    ----------
    path : str or pathlib.Path
        The .ssv file.
    label : str, optional
        Name of the file in messages (default: path).

    Returns
    -------
    dict
        ``{parameter name: value}``, values typed as the .ssv declares them.

    Raises
    ------
    SSPError
        The file is unreadable, not valid SSP 1.0, or holds a value that is not of its type.
    """
    P = []
    label = label or str(path)
    root = _read_xml(path, label, "SystemStructureParameterValues.xsd", P)
    values = _parameter_set(root, label, P) if root is not None else {}
    raise_errors(P)
    return values


def _bindings(element, base, label, P):
    values = {}
    for pb in element.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS):
        prefix, source = pb.get("prefix", ""), pb.get("source")
        if source:
            ssv = base / PurePosixPath(source)
            if not ssv.is_file():
                P.append(Problem(label, f"ParameterBinding (line {pb.sourceline})", "ssp-parameter-binding",
                                 f'source "{source}" not found'))
                continue
            sub = f"{label.rsplit(':', 1)[0]}:{source}" if ":" in label else str(ssv)
            root = _read_xml(ssv, sub, "SystemStructureParameterValues.xsd", P)
            found = _parameter_set(root, sub, P) if root is not None else {}
        else:
            ps = pb.find("ssd:ParameterValues/ssv:ParameterSet", NS)
            found = _parameter_set(ps, label, P) if ps is not None else {}
        for name, value in found.items():
            values[name[len(prefix):] if prefix and name.startswith(prefix) else name] = value
    return values


def _base(b):
    if b is None:
        return {}
    return {k: float(v) for k, v in b.attrib.items() if k not in ("factor", "offset") and float(v) != 0}


def _annotation(exp, label, P):
    """Experiment fields from dobsim's annotation inside DefaultExperiment."""
    fields = dict(rates={}, order=(), interfaces={}, couple=())
    for ann in exp.iterfind("ssd:Annotations/ssc:Annotation", NS):
        master = next((e for e in ann if isinstance(e.tag, str)), None)
        if ann.get("type") != _xml.DOBSIM_ANNOTATION or master is None:
            continue
        el = f"Annotation {_xml.DOBSIM_ANNOTATION} (line {ann.sourceline})"
        try:
            if master.get("step"):
                fields["step"] = float(master.get("step"))
            if master.get("divergenceLimit"):
                fields["divergence_limit"] = float(master.get("divergenceLimit"))
            if master.get("stepTimeout"):
                fields["step_timeout"] = float(master.get("stepTimeout"))
            fields["algorithm"] = master.get("algorithm")
            for e in master:
                if local(e) == "Rate":
                    fields["rates"][e.get("component")] = int(e.get("every"))
                elif local(e) == "Order":
                    fields["order"] = tuple((e.text or "").split())
                elif local(e) == "Interface":  # Model Exchange or Co-Simulation for an FMU with both
                    fields["interfaces"][e.get("component")] = e.get("use")
                elif local(e) == "Couple":  # Model Exchange components integrated together
                    fields["couple"] += (tuple((e.text or "").split()),)
        except (TypeError, ValueError) as err:
            P.append(Problem(label, el, "ssp-annotation", f"not a number: {err}"))
    return fields


def read_ssd(path, label=None):
    """Read a SystemStructureDescription file.

    Parameters
    ----------
    path : str or Path
        The .ssd file; component sources resolve against its folder.
    label : str, optional
        How problems name the file (default: the path).

    Returns
    -------
    (Ssd or None, list of Problem)
    """
    path = Path(path)
    label = label or str(path)
    P = []
    root = _read_xml(path, label, "SystemStructureDescription.xsd", P)
    if root is None:
        return None, P
    base = path.parent
    system = root.find("ssd:System", NS)
    components = _ssd_components(system, base, label, P)
    for key, value in _bindings(system, base, label, P).items():
        cname, _, var = key.partition(".")
        if cname not in components or not var:
            P.append(Problem(label, f'parameter "{key}"', "ssp-parameter-binding",
                             "does not name component.variable of this system"))
            continue
        components[cname].parameters[var] = value
    units = {u.get("name"): _base(u.find("ssc:BaseUnit", NS)) for u in root.iterfind("ssd:Units/ssc:Unit", NS)}
    return Ssd(system.get("name"), path, label, components, _ssd_connections(system),
               Experiment(**_default_experiment(root, label, P)), units), P


def _ssd_components(system, base, label, P):
    """{name: SsdComponent} of the system's Elements (FMU components only; others are problems)."""
    components = {}
    for comp in system.iterfind("ssd:Elements/*", NS):
        name, tag = comp.get("name"), local(comp)
        el = f'component "{name}" (line {comp.sourceline})'
        if tag != "Component":
            P.append(Problem(label, el, "unsupported-feature",
                             f"{tag} elements are not supported (flat systems of FMU components only)"))
            continue
        ctype = comp.get("type", "application/x-fmu-sharedlibrary")
        if ctype != "application/x-fmu-sharedlibrary":
            P.append(Problem(label, el, "unsupported-feature", f'type "{ctype}" is not an FMU'))
            continue
        connectors = {}
        for con in comp.iterfind("ssd:Connectors/ssd:Connector", NS):
            typ_el = next((e for e in con if local(e) in CONNECTOR_TYPES), None)
            shape = tuple(int(d.get("size")) if d.get("size") else None for d in con.iterfind("ssc:Dimension", NS))
            connectors[con.get("name")] = Connector(
                con.get("name"), con.get("kind"), local(typ_el) if typ_el is not None else None,
                typ_el.get("unit") if typ_el is not None else None, con.sourceline, shape)
        source = comp.get("source") or ""
        components[name] = SsdComponent(name, base / PurePosixPath(source), source, connectors,
                                        _bindings(comp, base, label, P), comp.sourceline)
    return components


def _ssd_connections(system):
    """The system's Connections, as SsdConnection (checked later, against the FMUs)."""
    connections = []
    for con in system.iterfind("ssd:Connections/ssd:Connection", NS):
        lt = con.find("ssc:LinearTransformation", NS)
        kw = {}
        if lt is not None:
            kw = dict(factor=float(lt.get("factor", 1)), offset=float(lt.get("offset", 0)), transformed=True)
        for end in ("start", "end"):
            if con.get(f"{end}Indices"):
                kw[f"{end}_indices"] = tuple(int(i) for i in con.get(f"{end}Indices").split())
        connections.append(SsdConnection(con.get("startElement"), con.get("startConnector"),
                                         con.get("endElement"), con.get("endConnector"),
                                         line=con.sourceline, **kw))
    return tuple(connections)


def _default_experiment(root, label, P):
    """Experiment fields of the DefaultExperiment (times and dobsim's annotation)."""
    fields = {}
    exp = root.find("ssd:DefaultExperiment", NS)
    if exp is not None:
        for attr, key in (("startTime", "start"), ("stopTime", "stop")):
            if exp.get(attr):
                fields[key] = float(exp.get(attr))
        fields.update(_annotation(exp, label, P))
    return fields


# --- the System: SSD + FMUs, wired ---------------------------------------------------------------
def _unit_compatible(ua, ub, units):
    if not ua or not ub or ua == ub:
        return True
    da, db = units.get(ua), units.get(ub)
    return da is not None and db is not None and da == db


def _type_problem(src, dst):
    """None when a value of type src may drive an input of type dst; else why not."""
    if src == dst or (src in ("Integer", "Enumeration") and dst in ("Integer", "Enumeration")):
        return None
    if src in ("Integer", "Enumeration") and dst == "Real":
        return None
    return f"{_a(src)} output cannot drive {_a(dst)} input"


def _a(word):
    return ("an " if word[:1].upper() in "AEIOU" else "a ") + word


def resolve(ssd, label_of=None):
    """Join an :class:`Ssd` with its FMUs into a :class:`System`; returns (System or None, problems).

    label_of(component) names the component's FMU in problems (default: its path).

    Parameters
    ----------
    ssd : Ssd
        The read SSD.
    label_of : callable, optional
        ``label_of(component) -> str``.

    Returns
    -------
    (System or None, list of Problem)
        The system (connection problems are reported, the wire left out); None when a
        component's FMU is missing or unreadable.
    """
    P, fmus, comps = [], {}, {}
    for name, c in ssd.components.items():
        if c.source not in fmus:
            fmus[c.source] = _source_fmu(ssd, name, c, label_of, P)
        comp = None if fmus[c.source] is None else _resolved_component(ssd, name, c, fmus[c.source], P)
        if comp is not None:
            comps[name] = comp

    units = dict(ssd.units)
    for f in fmus.values():
        if f is not None:
            units = {**f.units, **units}
    wires, fed = [], {}
    elements = {n: _elements(c.fmu) for n, c in comps.items()}
    connectors = {n: c.connectors for n, c in ssd.components.items()}
    for con in ssd.connections:
        wires += connection_wires(ssd.label, connectors, elements, con, units, fed, P)
    exp = ssd.experiment
    for cname, every in exp.rates.items():
        if cname not in ssd.components or every < 1:
            P.append(Problem(ssd.label, f"Rate {cname}", "ssp-annotation",
                             f"rate {every} for {cname!r}: needs a component of this system and an integer >= 1"))
    if len(comps) != len(ssd.components):
        return None, P
    return System(ssd.name, ssd.path, ssd.label, comps, tuple(wires), exp, ssd.path.parent), P


def _source_fmu(ssd, name, c, label_of, P):
    """The FmuModel of a component's source (None when it is missing or unreadable: problems in P)."""
    if not c.source.is_file():
        where = "is not in the archive" if label_of else f"not found ({c.source})"
        P.append(Problem(ssd.label, f'component "{name}" (line {c.line})', "ssp-component",
                         f'source "{c.href}" {where}'))
        return None
    fmu, found = read_fmu(c.source, label_of(c) if label_of else str(c.source))
    P += found
    return fmu


def _resolved_component(ssd, name, c, fmu, P):
    """The Component of an SsdComponent over its FMU, connectors and values checked (None when a
    bound structural parameter is refused)."""
    sizes = _structural(fmu, c.parameters)
    if sizes:  # bound structural parameters size the arrays its connectors are checked against
        found = []
        for k, v in sizes.items():
            problems, sizes[k] = _bind(ssd.label, name, fmu, k, v)
            found += problems
        P += found
        if found:
            return None
        fmu = resized(fmu, sizes)
    elements = _elements(fmu)
    for cn in c.connectors.values():
        cel = f'component "{name}" connector "{cn.name}" (line {cn.line})'
        found = elements.get(cn.name)
        if found is None:
            P.append(Problem(ssd.label, cel, "ssp-connector", f'no variable named "{cn.name}" in {fmu.path.name}'))
            continue
        P += [Problem(ssd.label, cel, "ssp-connector", why) for why in _connector_problems(cn, found)]
    params = {}
    for pname, value in c.parameters.items():
        found, params[pname] = _bind(ssd.label, name, fmu, pname, value)
        P += found
    return Component(name, fmu, c.connectors, params)


def connection_wires(label, connectors, elements, con, units, fed, P):
    """The Wires of one connection (one per element for arrays), its problems appended to P.

    The rules of a connection, shared by the reader (:func:`resolve`) and the composer
    (:class:`dobsim.orchestrator.compose.System`, at its ``connect`` call).

    Parameters
    ----------
    label : str
        The file (or system) named in the problems.
    connectors : dict
        ``{component: {connector name: Connector}}``: what the SSD declares.
    elements : dict
        ``{component: {connector name: [Variable, ...]}}`` of the components whose FMU was
        read (:func:`_elements`).
    con : SsdConnection
        The connection.
    units : dict
        ``{unit name: SI base-unit exponents}`` known to the system.
    fed : dict
        ``{(component, input): wire text}`` of the inputs already driven (updated).
    P : list of Problem
        Problems found (appended to).

    Returns
    -------
    list of Wire
        Empty after an error.
    """
    wires = []
    el = f"connection {con}" + (f" (line {con.line})" if con.line else "")
    if con.start_element is None or con.end_element is None:
        P.append(Problem(label, el, "unsupported-feature",
                         "connections to the system's own connectors are not supported"))
        return wires
    ends = _connection_ends(label, el, connectors, elements, con, P)
    if len(ends) != 2:
        return wires
    a, b = ends
    if len(a) != len(b) or (len(a) > 1 and a[0].shape != b[0].shape and not (con.start_indices or con.end_indices)):
        shape = [x[0].shape if len(x) > 1 else () for x in (a, b)]
        P.append(Problem(label, el, "ssp-connection",
                         f"connects an array of shape {shape[0]} to one of shape {shape[1]} (same shapes, or "
                         "one element per connection with startIndices/endIndices)"))
        return wires
    kinds = (connectors[con.start_element][con.start_connector], connectors[con.end_element][con.end_connector])
    for va, vb in zip(a, b):
        wire = _wire(label, con, kinds, va, vb, f"{el}, {va.name} -> {vb.name}" if len(a) > 1 else el,
                     units, fed, P)
        if wire is not None:
            wires.append(wire)
    return wires


def _connection_ends(label, el, connectors, elements, con, P):
    """[start Variables, end Variables] of a connection, each end that does not resolve a problem in P."""
    ends = []
    for e, cn, ix in ((con.start_element, con.start_connector, con.start_indices),
                      (con.end_element, con.end_connector, con.end_indices)):
        if e not in connectors:
            P.append(Problem(label, el, "ssp-connection", f'no component "{e}"'))
        elif cn not in connectors[e]:
            P.append(Problem(label, el, "ssp-connection", f'component "{e}" has no connector "{cn}"'))
        elif e in elements and cn in elements[e]:
            found, why = _select(elements[e][cn], ix)
            if why:
                P.append(Problem(label, el, "ssp-connection", f"{e}.{cn}: {why}"))
            else:
                ends.append(found)
    return ends


def _elements(fmu):
    """{connector name: the Variables it stands for}: a scalar, an FMI 3.0 array's elements,
    or one element named as such ('q[2]')."""
    out = {}
    for v in fmu.variables:
        out.setdefault(v.array or v.name, []).append(v)
        if v.array:
            out[v.name] = [v]
    out.update((alias, out[base]) for alias, base in fmu.aliases.items() if base in out)  # FMI 3.0 <Alias>
    return out


def _connector_types_match(ctype, var):
    """An SSP connector type for an FMU variable: the FMI type itself, the SSP 1.0 kind (Real
    for Float64 ...), or SSP 2.0's Float64/Int32 for an FMI 2.0 Real/Integer."""
    return ctype in (var.fmi_type, var.type) or (ctype, var.fmi_type) in (("Float64", "Real"), ("Int32", "Integer"))


def _connector_problems(cn, variables):
    """Why connector cn cannot stand for these FMU variables (a scalar or an array's elements)."""
    var, P = variables[0], []
    if cn.kind != var.causality and (cn.kind, var.causality) != ("parameter", "structuralParameter"):
        P.append(f'kind="{cn.kind}" but the FMU variable has causality="{var.causality}"')
    if cn.type is not None and not _connector_types_match(cn.type, var):
        P.append(f"type {cn.type} but the FMU variable is {var.fmi_type or var.type}")
    if cn.unit and var.unit and cn.unit != var.unit:
        P.append(f'unit "{cn.unit}" but the FMU variable has unit "{var.unit}"')
    shape = var.shape if var.array and cn.name == var.array else ()
    if len(cn.shape) != len(shape) or any(n is not None and n != m for n, m in zip(cn.shape, shape)):
        P.append(f"has shape {tuple(cn.shape)} (ssc:Dimension sizes) but the FMU variable has shape {shape}")
    return P


def _select(variables, indices):
    """(the elements a connection end names, why not): all of them, or the one at the 1-based
    indices (one per dimension)."""
    if not indices:
        return variables, None
    v = variables[0]
    shape = v.shape if v.array and len(variables) == v.size else ()
    if len(indices) != len(shape) or any(not 1 <= i <= n for i, n in zip(indices, shape)):
        return None, f"indices {' '.join(map(str, indices))} do not name an element of shape {shape} (1-based)"
    return [variables[int(np.ravel_multi_index(tuple(i - 1 for i in indices), shape))]], None


def _wire(label, con, connectors, a, b, el, units, fed, P):
    """The Wire a -> b of connection con (output a, input b), or None with its problems in P."""
    ka, kb = connectors[0].kind, connectors[1].kind
    if ka not in ("output", "calculatedParameter", "parameter") or kb not in ("input", "parameter"):
        P.append(Problem(label, el, "ssp-connection", f"must go from an output to an input (is {ka} -> {kb})"))
        return None
    if ka not in SOURCE_KINDS or kb not in SINK_KINDS:
        P.append(Problem(label, el, "unsupported-feature",
                         f"{ka} -> {kb} connections are not supported (output -> input only)"))
        return None
    why = _type_problem(a.type, b.type)
    if why:
        P.append(Problem(label, el, "ssp-connection-type", why))
        return None
    if a.type != b.type and b.type == "Real":
        how = ("rounded to the nearest double beyond 2**53" if a.fmi_type in ("Int64", "UInt64")
               else "converted exactly")
        P.append(Problem(label, el, "ssp-connection-type", f"{_a(a.type)} output drives a Real input "
                         f"({how})", "note"))
    if con.transformed and (a.type not in NUMERIC or b.type not in NUMERIC):
        P.append(Problem(label, el, "ssp-connection", f"a LinearTransformation needs numbers, not {a.type}"))
        return None
    if con.transformed and b.type != "Real" and (con.factor != 1 or con.offset != 0):
        P.append(Problem(label, el, "ssp-connection-type",
                         f"a LinearTransformation into {_a(b.type)} input would round"))
        return None
    ua, ub = connectors[0].unit or a.unit, connectors[1].unit or b.unit
    if a.type == "Real" and not con.transformed and not _unit_compatible(ua, ub, units):
        P.append(Problem(label, el, "ssp-connection-units",
                         f'units "{ua}" and "{ub}" are not compatible '
                         "(no LinearTransformation, different SI base units)"))
        return None
    key = (con.end_element, b.name)
    if key in fed:
        P.append(Problem(label, el, "ssp-connection",
                         f"input {con.end_element}.{b.name} is already driven by {fed[key]}"))
        return None
    wire = Wire(con.start_element, a, con.end_element, b, con.factor, con.offset)
    fed[key] = str(wire)
    return wire


def _bind(label, cname, fmu, name, value):
    """(problems, the value to set) for a binding of value to cname.name: the value converted
    to the variable's type (text as ``--param`` gives it: Boolean true/false/1/0, an
    Enumeration item by name or value), then checked against its min and max."""
    problems = _binding_problems(label, cname, fmu, name)
    if problems:
        return problems, value
    var = fmu.by_name[name]
    el = f'parameter "{cname}.{name}"'
    typed, why = typed_value(var, value)
    if why:
        return [Problem(label, el, "ssp-parameter-binding", why)], value
    if var.min is not None and typed < var.min or var.max is not None and typed > var.max:
        side = f"below its min {var.min:g}" if var.min is not None and typed < var.min else f"above its max {var.max:g}"
        return [Problem(label, el, "ssp-parameter-binding", f"{typed!r} is {side}")], value
    return [], typed


def typed_value(var, value):
    """(``value`` as the Python value of ``var``'s type, None) or (None, why it is not one).

    Parameters
    ----------
    var : orchestrator.fmumodel.Variable
        The variable.
    value : float, int, bool, str or EnumItem
        The value; text is read as the variable's type (a Boolean: true, false, 1 or 0; an
        Enumeration: an item's name or value; a String: as given; a Binary: hex).

    Returns
    -------
    (object, str or None)
    """
    t = var.type
    if isinstance(value, EnumItem):
        value = value.name
    if t == "String":
        return (value, None) if isinstance(value, str) else (None, f"{_a(type(value).__name__)} value {value!r} "
                                                                   "for a String variable")
    if t == "Binary":  # bytes, or text as hex (an .ssv's xs:hexBinary, --param bin=deadbeef)
        if isinstance(value, (bytes, bytearray)):
            return bytes(value), None
        try:
            return bytes.fromhex(value), None
        except (TypeError, ValueError):
            return None, f"{value!r} is not Binary (bytes, or hex text such as 00ff10)"
    if t == "Boolean":
        if isinstance(value, (bool, np.bool_)):
            return bool(value), None
        if isinstance(value, str) and value.strip().lower() in ("true", "1", "false", "0"):
            return value.strip().lower() in ("true", "1"), None
        if isinstance(value, (int, float, np.integer, np.floating)) and value in (0, 1):  # a design's 0/1
            return bool(value), None
        return None, f"{value!r} is not a Boolean (true, false, 1 or 0)"
    if t == "Enumeration":
        items = dict(var.items)
        if isinstance(value, str) and value.strip() in items:
            return items[value.strip()], None
        number = _number(value, integer=True)
        if number is None or items and number not in items.values():
            listed = ", ".join(f"{k}={v}" for k, v in items.items())
            return None, f"{value!r} is not an item of its enumeration ({listed})"
        return number, None
    number = _number(value, integer=t == "Integer")
    if number is None:
        return None, f"{_a(type(value).__name__)} value {value!r} for {_a(t)} variable" if not isinstance(value, str) \
            else f"{value!r} is not {'an integer' if t == 'Integer' else 'a number'} ({t})"
    return number, None


def _number(value, integer):
    """value (a number or its text) as a float, or an int when ``integer`` (None: not one)."""
    if isinstance(value, bool):
        return None
    if isinstance(value, str):
        try:
            value = int(value) if integer and value.strip().lstrip("+-").isdigit() else float(value)
        except ValueError:
            return None
    if not isinstance(value, (int, float, np.integer, np.floating)):
        return None
    if integer:  # an int as it is: beyond 2**53 a float round trip would change it
        if isinstance(value, (int, np.integer)):
            return int(value)
        return int(value) if math.isfinite(value) and float(value) == int(value) else None
    return float(value)


def settable_problem(var, fmi_version="2.0"):
    """Why ``var`` cannot be set before initialisation (None: it can).

    FMI 2.0 (section 3.2.3) and FMI 3.0 (section 4.2.2) let an importer set, after
    instantiation, every variable whose variability is not constant and whose initial is
    "exact" or "approx" (parameters, inputs, and states such as a position with a start value);
    FMI 3.0 structural parameters are set first, in Instantiated state (as FMPy sets them).

    Parameters
    ----------
    var : orchestrator.fmumodel.Variable
        The variable.
    fmi_version : str, optional
        The FMU's fmiVersion, named in the message.

    Returns
    -------
    str or None
    """
    what = f'is not a settable parameter (causality="{var.causality}", variability="{var.variability}"'
    what += f', initial="{var.initial}")' if var.initial else ")"
    fmi = f"FMI {fmi_version[:3]}"
    if var.causality == "independent":
        return f"{what}: the independent variable is the time"
    if var.variability == "constant":
        return f"{what}: {fmi} never sets a constant"
    if var.type == "Clock":  # activated in Event Mode by the master (orchestrator/clocks.py), never given a value
        return f"is a Clock: {fmi} activates it in Event Mode, it has no value to bind"
    if var.causality in ("parameter", "input") or var.initial in ("exact", "approx"):
        return None
    return f'{what}: {fmi} sets a variable before initialisation only when its initial is "exact" or "approx"'


def _binding_problems(label, cname, fmu, name):
    var = fmu.by_name.get(name)
    el = f'parameter "{cname}.{name}"'
    if var is None:
        elements = [v.name for v in fmu.variables if v.array == name]
        if elements:  # an FMI 3.0 array named whole where one value was given
            return [Problem(label, el, "ssp-parameter-binding",
                            f'"{name}" is an array of shape {fmu.by_name[elements[0]].shape}: bind its elements '
                            f'({elements[0]} .. {elements[-1]}) or give all its values in an SSP 2.0 .ssv')]
        return [Problem(label, el, "ssp-parameter-binding", f'component "{cname}" has no variable "{name}" to bind')]
    why = settable_problem(var, fmu.fmi_version)
    return [Problem(label, el, "ssp-parameter-binding", why)] if why else []


def with_parameters(system, values, where):
    """A copy of system whose components carry extra parameter values ({'comp.var': value}).

    Parameters
    ----------
    system : System
        The system.
    values : dict
        ``{"component.variable": value}`` (a system of one component: ``{"variable": value}``
        too); a value may be text, read as the variable's type (:func:`typed_value`).
    where : str or dict
        Where the values come from, for messages (a dict: per name, "--param" for the others).

    Returns
    -------
    System
        A copy with the values added to the components' parameters.

    Raises
    ------
    SSPError
        A key that names no component.variable, a variable that cannot be set before
        initialisation (the rule is named), a value the variable cannot take or outside its
        min/max; ``where``
        (e.g. a file name or '--param') is named in the message.
    """
    comps, P = {n: dict(c.parameters) for n, c in system.components.items()}, []
    only = next(iter(comps)) if len(comps) == 1 else None
    labels, default = (where, "--param") if isinstance(where, dict) else ({}, where)
    entries = []  # (label, component, variable, value)
    for key, value in values.items():
        label = labels.get(key, default)
        cname, _, var = key.partition(".")
        if only is not None and (cname != only or not var):  # one FMU: its variables need no prefix
            cname, var = only, key
        if cname not in comps or not var:
            raise SSPError(f"{label}: parameter {key!r} does not name a component.variable "
                           f"(components: {', '.join(comps)})")
        entries.append((label, cname, var, value))
    # structural parameters first: the arrays they size are what the other values are checked against
    for cname, comp in system.components.items():
        sizes = {}
        for label, c, var, value in entries:
            if c == cname and _structural(comp.fmu, {var: value}):
                found, sizes[var] = _bind(label, cname, comp.fmu, var, value)
                P += found
        raise_errors(P)
        if sizes:
            system = _resize(system, cname, {**_structural(comp.fmu, comps[cname]), **sizes}, default)
            comps[cname].update(sizes)
    for label, cname, var, value in entries:
        if _structural(system.components[cname].fmu, {var: value}):
            continue
        found, comps[cname][var] = _bind(label, cname, system.components[cname].fmu, var, value)
        P += found
    raise_errors(P)
    return replace(system, components={n: replace(c, parameters=comps[n]) for n, c in system.components.items()})


def _structural(fmu, values):
    """The structural parameters among values ({variable: value}) of a component of fmu."""
    return {k: v for k, v in values.items()
            if (var := fmu.by_name.get(k)) is not None and var.causality == "structuralParameter"}


def _resize(system, cname, sizes, where):
    """system with component cname's arrays sized by its structural parameters ``sizes``, its
    wires re-bound to the resized elements (SSPError: a wired element that no longer exists)."""
    fmu = resized(system.components[cname].fmu, sizes)
    names = fmu.by_name

    def element(var, wire):
        if var.name not in names:
            raise SSPError(f"{where}: with {', '.join(f'{cname}.{k} = {v}' for k, v in sizes.items())} the element "
                           f"{cname}.{var.name} of connection {wire} does not exist")
        return names[var.name]
    wires = tuple(replace(w, output=element(w.output, w) if w.start == cname else w.output,
                          input=element(w.input, w) if w.end == cname else w.input) for w in system.wires)
    comps = dict(system.components)
    comps[cname] = replace(comps[cname], fmu=fmu)
    return replace(system, components=comps, wires=wires)


def single_fmu(path, label=None):
    """An FMU run on its own: a system of one component, named after the file (``Lag.fmu``:
    component ``Lag``), with the FMU's DefaultExperiment; inputs keep their start values.

    Parameters
    ----------
    path : pathlib.Path
        The .fmu file.
    label : str, optional
        Name of the file in problems (default: path).

    Returns
    -------
    (System or None, list of Problem)
    """
    label = label or str(path)
    comp = SsdComponent(name=path.stem, source=path.resolve(), href=path.name, connectors={}, parameters={})
    ssd = Ssd(name=path.stem, path=path, label=label, components={path.stem: comp}, connections=(),
              experiment=Experiment(), units={})
    system, P = resolve(ssd, lambda c: label)
    if system is None:
        return None, P
    exp = system.components[path.stem].fmu.md.defaultExperiment
    number = lambda v: float(v) if v not in (None, "") else None  # noqa: E731
    if exp is not None:
        system = replace(system, experiment=Experiment(start=number(exp.startTime), stop=number(exp.stopTime),
                                                       step=number(exp.stepSize)))
    return system, P


def _looks_like_xml(path):
    """Whether a file starts like XML (after a BOM and blanks), to tell an SSD named otherwise
    from a file that is no system at all (a campaign's JSON, a CSV)."""
    try:
        with open(path, "rb") as f:
            head = f.read(256)
    except OSError:
        return True  # let the reader name the error
    return head.removeprefix(b"\xef\xbb\xbf").lstrip().startswith(b"<")


def open_system(path, workdir, label=None):
    """Read an .ssp archive (extracted into workdir/ssp) or an .ssd file, with its FMUs, or
    one .fmu as a system of its own (:func:`single_fmu`).

    Parameters
    ----------
    path : str or pathlib.Path
        The .ssp archive, .ssd file or .fmu.
    workdir : str or pathlib.Path
        Folder to extract an archive into.
    label : str, optional
        Name of the file in problems (default: path).

    Returns
    -------
    (System or None, list of Problem)
        Problems name the archive and its entries (``x.ssp:resources/y.fmu``).
    """
    path = Path(path)
    label = label or str(path)
    if not path.exists():
        return None, [Problem(label, "", "path", "no such file")]
    if path.suffix.lower() == ".fmu":
        return single_fmu(path, label)
    if path.suffix.lower() != ".ssp":
        if path.suffix.lower() != ".ssd" and not _looks_like_xml(path):
            return None, [Problem(label, "", "path", "not a system: expected an .ssp archive, an .ssd file "
                                  "(SSP XML) or an .fmu")]
        ssd, P = read_ssd(path, label)
        if ssd is None:
            return None, P
        system, more = resolve(ssd)
        return (replace(system, path=path) if system else None), P + more
    try:
        root = archive.safe_extract(path, Path(workdir) / "ssp", label)
    except SSPError as err:
        return None, [replace(p, rule="ssp-" + p.rule) for p in err.problems] or \
            [Problem(label, "", "ssp-archive", str(err).split(": ", 1)[-1])]
    ssd_path = root / "SystemStructure.ssd"
    if not ssd_path.is_file():
        return None, [Problem(label, "", "ssp-archive", "no SystemStructure.ssd at the archive root")]
    ssd, P = read_ssd(ssd_path, f"{label}:SystemStructure.ssd")
    for ssv in sorted(root.rglob("*.ssv")):  # every parameter set in the archive must be valid
        _read_xml(ssv, f"{label}:{ssv.relative_to(root).as_posix()}", "SystemStructureParameterValues.xsd", P)
    if ssd is None:
        return None, P
    system, more = resolve(ssd, lambda c: f"{label}:{c.source.relative_to(root).as_posix()}"
                           if c.source.is_relative_to(root) else str(c.source))
    return (replace(system, path=path, label=label) if system else None), P + more
