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

from dataclasses import dataclass, field, replace
from pathlib import Path, PurePosixPath

import numpy as np

from dobsim.orchestrator import _xml, archive
from dobsim.orchestrator._xml import NS, local
from dobsim.orchestrator.fmumodel import KINDS, read_fmu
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
    step_timeout: float | None = None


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
    """One SSV value of kind Real/Integer/Boolean/String/Enumeration from its text."""
    if kind == "Real":
        return float(raw)
    if kind == "Integer":
        return int(raw)
    if kind == "Boolean":
        if raw not in ("true", "false", "1", "0"):
            raise ValueError
        return raw in ("true", "1")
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
        if kind not in ("Real", "Integer", "Boolean", "String", "Enumeration"):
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
    fields = dict(rates={}, order=())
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
    components = {}
    for comp in system.iterfind("ssd:Elements/*", NS):
        name, tag = comp.get("name"), local(comp)
        el = f'component "{name}" (line {comp.sourceline})'
        if tag != "Component":
            P.append(Problem(label, el, "dobsim-unsupported",
                             f"{tag} elements are not supported (flat systems of FMU components only)"))
            continue
        ctype = comp.get("type", "application/x-fmu-sharedlibrary")
        if ctype != "application/x-fmu-sharedlibrary":
            P.append(Problem(label, el, "dobsim-unsupported", f'type "{ctype}" is not an FMU'))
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
    for key, value in _bindings(system, base, label, P).items():
        cname, _, var = key.partition(".")
        if cname not in components or not var:
            P.append(Problem(label, f'parameter "{key}"', "ssp-parameter-binding",
                             "does not name component.variable of this system"))
            continue
        components[cname].parameters[var] = value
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
    fields = {}
    exp = root.find("ssd:DefaultExperiment", NS)
    if exp is not None:
        for attr, key in (("startTime", "start"), ("stopTime", "stop")):
            if exp.get(attr):
                fields[key] = float(exp.get(attr))
        fields.update(_annotation(exp, label, P))
    units = {u.get("name"): _base(u.find("ssc:BaseUnit", NS)) for u in root.iterfind("ssd:Units/ssc:Unit", NS)}
    return Ssd(system.get("name"), path, label, components, tuple(connections), Experiment(**fields), units), P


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
        el = f'component "{name}" (line {c.line})'
        if c.source not in fmus:
            flabel = label_of(c) if label_of else str(c.source)
            if not c.source.is_file():
                where = "is not in the archive" if label_of else f"not found ({c.source})"
                P.append(Problem(ssd.label, el, "ssp-component", f'source "{c.href}" {where}'))
                fmus[c.source] = None
            else:
                fmus[c.source], found = read_fmu(c.source, flabel)
                P += found
        fmu = fmus[c.source]
        if fmu is None:
            continue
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
        comps[name] = Component(name, fmu, c.connectors, params)

    units = dict(ssd.units)
    for f in fmus.values():
        if f is not None:
            units = {**f.units, **units}
    wires, fed = [], {}
    elements = {n: _elements(c.fmu) for n, c in comps.items()}
    for con in ssd.connections:
        el = f"connection {con} (line {con.line})"
        if con.start_element is None or con.end_element is None:
            P.append(Problem(ssd.label, el, "dobsim-unsupported",
                             "connections to the system's own connectors are not supported"))
            continue
        ends = []
        for e, cn, ix in ((con.start_element, con.start_connector, con.start_indices),
                          (con.end_element, con.end_connector, con.end_indices)):
            if e not in ssd.components:
                P.append(Problem(ssd.label, el, "ssp-connection", f'no component "{e}"'))
            elif cn not in ssd.components[e].connectors:
                P.append(Problem(ssd.label, el, "ssp-connection", f'component "{e}" has no connector "{cn}"'))
            elif e in comps and cn in elements[e]:
                found, why = _select(elements[e][cn], ix)
                if why:
                    P.append(Problem(ssd.label, el, "ssp-connection", f"{e}.{cn}: {why}"))
                else:
                    ends.append(found)
        if len(ends) != 2:
            continue
        a, b = ends
        if len(a) != len(b) or (len(a) > 1 and a[0].shape != b[0].shape and not (con.start_indices or con.end_indices)):
            shape = [x[0].shape if len(x) > 1 else () for x in (a, b)]
            P.append(Problem(ssd.label, el, "ssp-connection",
                             f"connects an array of shape {shape[0]} to one of shape {shape[1]} (same shapes, or "
                             "one element per connection with startIndices/endIndices)"))
            continue
        kinds = (ssd.components[con.start_element].connectors[con.start_connector],
                 ssd.components[con.end_element].connectors[con.end_connector])
        for va, vb in zip(a, b):
            wire = _wire(ssd, con, kinds, va, vb, f"{el}, {va.name} -> {vb.name}" if len(a) > 1 else el,
                         units, fed, P)
            if wire is not None:
                wires.append(wire)
    exp = ssd.experiment
    for cname, every in exp.rates.items():
        if cname not in ssd.components or every < 1:
            P.append(Problem(ssd.label, f"Rate {cname}", "ssp-annotation",
                             f"rate {every} for {cname!r}: needs a component of this system and an integer >= 1"))
    if len(comps) != len(ssd.components):
        return None, P
    return System(ssd.name, ssd.path, ssd.label, comps, tuple(wires), exp, ssd.path.parent), P


def _elements(fmu):
    """{connector name: the Variables it stands for}: a scalar, an FMI 3.0 array's elements,
    or one element named as such ('q[2]')."""
    out = {}
    for v in fmu.variables:
        out.setdefault(v.array or v.name, []).append(v)
        if v.array:
            out[v.name] = [v]
    return out


def _connector_types_match(ctype, var):
    """An SSP connector type for an FMU variable: the FMI type itself, the SSP 1.0 kind (Real
    for Float64 ...), or SSP 2.0's Float64/Int32 for an FMI 2.0 Real/Integer."""
    return ctype in (var.fmi_type, var.type) or (ctype, var.fmi_type) in (("Float64", "Real"), ("Int32", "Integer"))


def _connector_problems(cn, variables):
    """Why connector cn cannot stand for these FMU variables (a scalar or an array's elements)."""
    var, P = variables[0], []
    if cn.kind != var.causality:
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


def _wire(ssd, con, connectors, a, b, el, units, fed, P):
    """The Wire a -> b of connection con (output a, input b), or None with its problems in P."""
    ka, kb = connectors[0].kind, connectors[1].kind
    if ka not in ("output", "calculatedParameter", "parameter") or kb not in ("input", "parameter"):
        P.append(Problem(ssd.label, el, "ssp-connection", f"must go from an output to an input (is {ka} -> {kb})"))
        return None
    if ka not in SOURCE_KINDS or kb not in SINK_KINDS:
        P.append(Problem(ssd.label, el, "dobsim-unsupported",
                         f"{ka} -> {kb} connections are not supported (output -> input only)"))
        return None
    why = _type_problem(a.type, b.type)
    if why:
        P.append(Problem(ssd.label, el, "ssp-connection-type", why))
        return None
    if a.type != b.type and b.type == "Real":
        P.append(Problem(ssd.label, el, "ssp-connection-type", f"{_a(a.type)} output drives a Real input "
                         "(converted exactly)", "note"))
    if con.transformed and (a.type not in NUMERIC or b.type not in NUMERIC):
        P.append(Problem(ssd.label, el, "ssp-connection", f"a LinearTransformation needs numbers, not {a.type}"))
        return None
    if con.transformed and b.type != "Real" and (con.factor != 1 or con.offset != 0):
        P.append(Problem(ssd.label, el, "ssp-connection-type",
                         f"a LinearTransformation into {_a(b.type)} input would round"))
        return None
    ua, ub = connectors[0].unit or a.unit, connectors[1].unit or b.unit
    if a.type == "Real" and not con.transformed and not _unit_compatible(ua, ub, units):
        P.append(Problem(ssd.label, el, "ssp-connection-units",
                         f'units "{ua}" and "{ub}" are not compatible '
                         "(no LinearTransformation, different SI base units)"))
        return None
    key = (con.end_element, b.name)
    if key in fed:
        P.append(Problem(ssd.label, el, "ssp-connection",
                         f"input {con.end_element}.{b.name} is already driven by {fed[key]}"))
        return None
    wire = Wire(con.start_element, a, con.end_element, b, con.factor, con.offset)
    fed[key] = str(wire)
    return wire


def _bind(label, cname, fmu, name, value):
    """(problems, the value to set) for a binding of value to cname.name."""
    var = fmu.by_name.get(name)
    if isinstance(value, EnumItem) and var is not None and var.type == "Enumeration":
        items = dict(var.items)
        if value.name not in items:
            return [Problem(label, f'parameter "{cname}.{name}"', "ssp-parameter-binding",
                            f'"{value.name}" is not an item of its enumeration ({", ".join(items)})')], value
        return [], items[value.name]
    return _binding_problems(label, cname, fmu, name, value), value


def _binding_problems(label, cname, fmu, name, value):
    var = fmu.by_name.get(name)
    el = f'parameter "{cname}.{name}"'
    if var is None:
        elements = [v.name for v in fmu.variables if v.array == name]
        if elements:  # an FMI 3.0 array named whole where one value was given
            return [Problem(label, el, "ssp-parameter-binding",
                            f'"{name}" is an array of shape {fmu.by_name[elements[0]].shape}: bind its elements '
                            f'({elements[0]} .. {elements[-1]}) or give all its values in an SSP 2.0 .ssv')]
        return [Problem(label, el, "ssp-parameter-binding", f'component "{cname}" has no variable "{name}" to bind')]
    settable = var.causality in ("parameter", "input") or (var.causality == "local" and var.initial in ("exact", "approx"))
    if not settable or var.variability == "constant":
        return [Problem(label, el, "ssp-parameter-binding", f'is not a settable parameter (causality="{var.causality}", '
                        f'variability="{var.variability}")')]
    ok = {"Real": (float, int), "Integer": (int,), "Enumeration": (int,), "Boolean": (bool,), "String": (str,)}[var.type]
    if isinstance(value, bool) and var.type != "Boolean" or not isinstance(value, ok):
        if not (var.type in ("Integer", "Enumeration") and isinstance(value, float) and value == int(value)):
            return [Problem(label, el, "ssp-parameter-binding", f"{_a(type(value).__name__)} value {value!r} for {_a(var.type)} "
                            "variable")]
    return []


def with_parameters(system, values, where):
    """A copy of system whose components carry extra parameter values ({'comp.var': value}).

    Parameters
    ----------
    system : System
        The system.
    values : dict
        ``{"component.variable": value}``.
    where : str
        Where the values come from, for messages.

    Returns
    -------
    System
        A copy with the values added to the components' parameters.

    Raises
    ------
    SSPError
        A key that names no component.variable, or a value the variable cannot take; ``where``
        (e.g. a file name or '--param') is named in the message.
    """
    comps, P = {n: dict(c.parameters) for n, c in system.components.items()}, []
    for key, value in values.items():
        cname, _, var = key.partition(".")
        if cname not in comps or not var:
            raise SSPError(f"{where}: parameter {key!r} does not name a component.variable "
                           f"(components: {', '.join(comps)})")
        found, comps[cname][var] = _bind(where, cname, system.components[cname].fmu, var, value)
        P += found
    raise_errors(P)
    return replace(system, components={n: replace(c, parameters=comps[n]) for n, c in system.components.items()})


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
