"""What an FMU declares, read once: variables of every type, ModelStructure, capabilities.

:func:`read_fmu` opens the archive (layout and size limits checked), parses modelDescription.xml
with the safe parser, validates it against the FMI 2.0 or FMI 3.0 schema and reads it with fmpy;
every problem found on the way is returned, none raised. The result is an immutable
:class:`FmuModel` that the runner (:mod:`orchestrator.system`, :mod:`orchestrator.execution`) and
the checker (:mod:`orchestrator.check`) share.

FMI 3.0 arrays are read as their elements: an array variable ``q`` with ``<Dimension start="4"/>``
becomes the Variables ``q[1]`` .. ``q[4]`` (``A[1,1]``, ``A[1,2]`` .. for a matrix: 1-based,
row-major, the names FMI 3.0's structured naming convention gives them), all with ``q``'s value
reference and each with its ``index`` in the array. The masters, signals and results therefore
see the same names for an FMI 3.0 FMU as for an FMI 2.0 FMU that flattens its vectors into
scalars ``q[1]`` .. ``q[4]``.
"""
from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from dobsim.orchestrator import _xml, archive, clocks
from dobsim.orchestrator.problems import Problem, SSPError

TYPES = ("Real", "Integer", "Enumeration", "Boolean", "String", "Binary")
VERSIONS = {"2.0": "fmi2", "3.0": "fmi3"}  # fmiVersion -> schema
# FMI 3.0 type -> the kind of value it carries (an FMI 2.0 type is its own kind)
KINDS = {"Float64": "Real", "Float32": "Real", "Boolean": "Boolean", "String": "String",
         "Enumeration": "Enumeration", "Binary": "Binary", "Clock": "Clock",
         **{f"{s}Int{n}": "Integer" for s in ("", "U") for n in (8, 16, 32, 64)}}
# Values that a float64 cannot carry exactly travel as Python objects, not in the signal vector:
# String, Binary (bytes) and FMI 3.0's 64-bit integers (beyond 2**53 a double rounds them).
OBJECT_KINDS = ("String", "Binary", "Int64")


def column_kind(v):
    """How the values of Variable v are carried and recorded: its kind (:data:`TYPES`), or
    ``"Int64"`` for an FMI 3.0 Int64 / UInt64 (carried as exact Python ints).

    Parameters
    ----------
    v : Variable

    Returns
    -------
    str
    """
    return "Int64" if v.fmi_type in ("Int64", "UInt64") else v.type


@dataclass(frozen=True)
class Variable:
    """One scalar variable, or one element of an FMI 3.0 array.

    ``type`` is the kind of value, one of :data:`TYPES` (or Binary, Clock); ``fmi_type`` the
    declared type (FMI 2.0: the same, FMI 3.0: Float64, Int32, ...). An array element has the
    array's value reference, ``index`` its row-major offset in the array, ``size`` the array's
    number of elements and ``shape`` its dimensions (a scalar: 0, 1, ()). ``unit`` is the unit
    of the variable or of its declared type ('' when none).
    """
    name: str
    vr: int
    type: str
    causality: str
    variability: str
    initial: str | None
    start: object
    unit: str = ""
    description: str = ""
    sourceline: int = 0
    items: tuple = ()         # Enumeration: ((name, value), ...) of its declared type
    fmi_type: str = ""
    index: int = 0
    size: int = 1
    shape: tuple = ()
    array: str = ""           # an element: the array variable's name
    min: float | None = None  # Real/Integer bounds, the variable's or its declared type's
    max: float | None = None


@dataclass(frozen=True)
class FmuModel:
    """An FMI 2.0 or FMI 3.0 FMU (co-simulation, or FMI 2.0 Model Exchange) as declared by its modelDescription.xml.

    ``feedthrough[output]`` names the inputs the output depends on directly (an Unknown without a
    ``dependencies`` attribute depends on every input; an element of an FMI 3.0 array output
    depends on every element of the arrays it names). ``root`` is the parsed XML,
    kept for the checker's line-level rules; ``md`` is fmpy's reading of it.
    """
    path: Path
    label: str
    fmi_version: str
    guid: str
    model_identifier: str
    description: str
    variables: tuple
    feedthrough: dict
    default_step: float | None
    can_get_set_state: bool
    can_serialize_state: bool
    model_exchange: bool
    units: dict = field(repr=False)  # unit name -> SI base-unit exponents {'m': 1, 's': -2}
    md: object = field(repr=False, default=None)
    root: object = field(repr=False, default=None)
    aliases: dict = field(default_factory=dict)  # FMI 3.0 <Alias> name -> the aliased variable's name
    co_simulation: bool = True  # offers Co-Simulation (else Model Exchange only)

    @property
    def by_name(self):
        """{name: Variable}, an FMI 3.0 alias naming the variable it aliases."""
        names = {v.name: v for v in self.variables}
        names.update((a, names[b]) for a, b in self.aliases.items() if b in names)
        return names

    @property
    def inputs(self):
        """The input variables that carry values (an FMI 3.0 input Clock is an event: orchestrator/clocks.py)."""
        return [v for v in self.variables if v.causality == "input" and v.type != "Clock"]

    @property
    def outputs(self):
        """The output variables that carry values (not the output Clocks)."""
        return [v for v in self.variables if v.causality == "output" and v.type != "Clock"]


def _variables(v, shape=None):
    """The Variables of an fmpy ModelVariable: itself, or the elements of an FMI 3.0 array (of
    ``shape``, default its declared one)."""
    dt = v.declaredType
    unit = v.unit or (dt.unit if dt is not None else None) or ""
    items = tuple((i.name, int(i.value)) for i in dt.items) if v.type == "Enumeration" and dt is not None else ()
    kind = KINDS.get(v.type, v.type)

    def bound(attr):
        raw = getattr(v, attr, None)
        raw = raw if raw not in (None, "") else getattr(dt, attr, None)
        try:
            return float(raw) if raw not in (None, "") and kind in ("Real", "Integer") else None
        except (TypeError, ValueError):
            return None
    common = dict(vr=int(v.valueReference), type=kind, causality=v.causality, variability=v.variability,
                  initial=v.initial, unit=unit, description=v.description or "", sourceline=v.sourceline or 0,
                  items=items, fmi_type=v.type, min=bound("min"), max=bound("max"))
    shape = tuple(shape if shape is not None else getattr(v, "shape", None) or ())
    if not shape:
        return [Variable(v.name, start=v.start, **common)]
    size = int(np.prod(shape))
    starts = v.start.split() if isinstance(v.start, str) else None
    if starts is not None and len(starts) == 1:  # FMI 3.0: one start value for every element
        starts = starts * size
    return [Variable(f"{v.name}[{','.join(str(i + 1) for i in ix)}]",
                     start=starts[k] if starts and k < len(starts) else None,
                     index=k, size=size, shape=shape, array=v.name, **common)
            for k, ix in enumerate(np.ndindex(*shape))]


def _feedthrough(md, variables):
    """{output element: the input elements it depends on directly} (FMI 2.0 / 3.0 ModelStructure)."""
    inputs = tuple(v.name for v in variables if v.causality == "input")
    elements = {}  # variable name -> its names in `variables` (an array: its elements)
    for v in variables:
        elements.setdefault(v.array or v.name, []).append(v.name)
    feedthrough = {}
    for u in md.outputs:
        deps = u.dependencies
        fed = inputs if deps is None else tuple(e for d in deps if d.causality == "input"
                                                for e in elements.get(d.name, ()))
        for e in elements.get(u.variable.name, ()):
            feedthrough[e] = fed
    for v in variables:  # an output missing from ModelStructure: assume the worst
        if v.causality == "output" and v.name not in feedthrough:
            feedthrough[v.name] = inputs
    return feedthrough


def resized(model, sizes):
    """``model`` with its FMI 3.0 arrays sized by structural parameter values (FMI 3.0 2.4.7.4).

    Parameters
    ----------
    model : FmuModel
    sizes : dict
        ``{structural parameter name: value}``; the parameters not given keep their start.

    Returns
    -------
    FmuModel
        The same FMU whose arrays with a ``<Dimension valueReference=...>`` of those parameters
        have the sizes the values give (the parameters' ``start`` is the value given).
    """
    if not sizes:
        return model
    given = {model.by_name[n].vr: int(v) for n, v in sizes.items()}
    md = model.md

    def shape(v):
        return tuple(int(d.start) if d.start is not None else
                     given.get(d.valueReference, int(d.variable.start) if d.variable is not None else 0)
                     for d in v.dimensions)
    variables = []
    for v in md.modelVariables:
        if v.name in model.aliases:
            continue
        elements = _variables(v, shape(v) if v.dimensions else None)
        if int(v.valueReference) in given:
            elements = [replace(e, start=str(given[int(v.valueReference)])) for e in elements]
        variables += elements
    variables = _unsigned_bounds(tuple(variables), model.root)
    return replace(model, variables=variables, feedthrough=_feedthrough(md, variables))


def _unsigned_bounds(variables, root):
    """variables with the min and max of FMI 3.0 UInt variables, which fmpy 0.3 does not read."""
    declared = {e.get("name"): e for e in root.find("ModelVariables")} if root is not None and \
        root.find("ModelVariables") is not None else {}
    out = []
    for v in variables:
        e = declared.get(v.array or v.name)
        if v.fmi_type.startswith("UInt") and e is not None and v.min is None and v.max is None:
            v = replace(v, min=float(e.get("min")) if e.get("min") else None,
                        max=float(e.get("max")) if e.get("max") else None)
        out.append(v)
    return tuple(out)


def base_units(units):
    """{unit name: {base unit: exponent}} of fmpy Unit objects (factor and offset ignored).

    Parameters
    ----------
    units : iterable of fmpy.model_description.Unit
        The modelDescription's unit definitions.

    Returns
    -------
    dict
        ``{unit name: {SI base unit: exponent}}`` (zero exponents left out).
    """
    out = {}
    for u in units:
        b = u.baseUnit
        out[u.name] = {} if b is None else {k: getattr(b, k) for k in ("kg", "m", "s", "A", "K", "mol", "cd", "rad")
                                           if getattr(b, k, 0)}
    return out


def read_model_description(path, label=None):
    """The parsed, schema-checked modelDescription.xml of an FMU file.

    Parameters
    ----------
    path : str or pathlib.Path
        The .fmu file.
    label : str, optional
        Name of the FMU in the problems (default: path).

    Returns
    -------
    (lxml element or None, list of Problem)
    """
    path = Path(path)
    label = label or str(path)
    P = []
    if not path.is_file():
        return None, [Problem(label, "", "path", "no such file")]
    try:
        zf = archive.open_zip(path, label)
    except SSPError as err:
        return None, [Problem(label, "", "archive", str(err).split(": ", 1)[-1])]
    with zf:
        P += archive.layout_problems(zf, label)
        if "modelDescription.xml" not in zf.namelist():
            return None, P + [Problem(label, "", "archive", "no modelDescription.xml at the root")]
        try:
            data = archive.read_entry(zf, "modelDescription.xml", label)
            root = _xml.parse(data, f"{label}:modelDescription.xml")
        except (_xml.XMLProblem, SSPError) as err:
            return None, P + [Problem(label, "modelDescription.xml", "xml", str(err).split(": ", 1)[-1])]
    version = root.get("fmiVersion")
    if version not in VERSIONS:
        return None, P + [Problem(label, "fmiModelDescription", "fmi-version",
                                  f'fmiVersion="{version}": dobsim reads FMI 2.0 and FMI 3.0 FMUs')]
    schema = VERSIONS[version]
    P += [Problem(f"{label}:modelDescription.xml", m.split(":")[0], "xsd",
                  f"does not validate against {schema}ModelDescription.xsd: " + m.split(": ", 1)[-1])
          for m in _xml.schema_problems(root, schema)]
    return root, P


_SESSIONS = []  # the open read_once() blocks: {(resolved path, label): what read_fmu_root read}


@contextmanager
def read_once():
    """Within this block an FMU file is parsed once per label: a second :func:`read_fmu` or
    :func:`read_fmu_root` of the same file under the same label gives what the first read (the
    SSP's reader and ``dobsim check``'s rules share one parse). Nested blocks share the outer one.

    Yields
    ------
    dict
        The reads of the block, ``{(resolved path, label): (FmuModel or None, root, problems)}``.
    """
    _SESSIONS.append(_SESSIONS[-1] if _SESSIONS else {})
    try:
        yield _SESSIONS[-1]
    finally:
        _SESSIONS.pop()


def read_fmu(path, label=None):
    """Read an FMU file.

    Parameters
    ----------
    path : str or Path
        The .fmu archive.
    label : str, optional
        How problems name the file (default: the path), e.g. ``system.ssp:resources/X.fmu``.

    Returns
    -------
    (FmuModel or None, list of Problem)
        None when the FMU cannot be used at all; the problems say why.
    """
    model, _, P = read_fmu_root(path, label)
    return model, P


def read_fmu_root(path, label=None):
    """Read an FMU file, keeping the parsed modelDescription.xml also when the FMU cannot be used
    (what ``dobsim check``'s rules read).

    Parameters
    ----------
    path : str or Path
        The .fmu archive.
    label : str, optional
        How problems name the file (default: the path).

    Returns
    -------
    (FmuModel or None, lxml element or None, list of Problem)
        The model (None when the FMU cannot be used), the parsed document (None when it does not
        parse) and the problems.
    """
    path = Path(path)
    label = label or str(path)
    key = (str(path.resolve()), label)
    if _SESSIONS and key in _SESSIONS[-1]:
        model, root, P = _SESSIONS[-1][key]
        return model, root, list(P)
    model, root, P = _read_fmu_root(path, label)
    if _SESSIONS:
        _SESSIONS[-1][key] = (model, root, list(P))
    return model, root, P


def _read_fmu_root(path, label):
    root, P = read_model_description(path, label)
    if root is None:
        return None, None, P
    me_only = root.find("CoSimulation") is None and root.find("ModelExchange") is not None
    if root.find("CoSimulation") is None and not me_only:
        offers = [n for tag, n in (("ModelExchange", "Model Exchange"), ("ScheduledExecution", "Scheduled Execution"))
                  if root.find(tag) is not None]
        return None, root, P + [Problem(label, "fmiModelDescription", "unsupported-feature",
                                  f"the FMU offers {' and '.join(offers) or 'no interface'} only (no CoSimulation "
                                  "element): dobsim hosts Co-Simulation and Model Exchange FMUs")]
    from fmpy import read_model_description as fmpy_read
    try:
        md = fmpy_read(str(path), validate=False)
    except Exception as err:  # fmpy raises plain Exceptions for illegal declarations
        return None, root, P + [Problem(label, "modelDescription.xml", "fmpy-read", f"fmpy cannot read it: {err}")]
    # FMI 3.0: fmpy lists each <Alias> as a copy of its variable (same value reference); dobsim
    # keeps the variable once and resolves the alias's name to it
    aliases = {v.name: v.alias.name for v in md.modelVariables if getattr(v, "alias", None) is not None}
    variables = _unsigned_bounds(tuple(e for v in md.modelVariables if v.name not in aliases for e in _variables(v)),
                                 root)
    feedthrough = _feedthrough(md, variables)
    exp = md.defaultExperiment
    cs = md.coSimulation or md.modelExchange  # the interface a run uses by default
    model = FmuModel(
        path=path, label=label, fmi_version=root.get("fmiVersion"), guid=md.guid or "",
        model_identifier=cs.modelIdentifier, description=md.description or "",
        variables=variables, feedthrough=feedthrough,
        default_step=float(exp.stepSize) if exp is not None and exp.stepSize else None,
        can_get_set_state=bool(cs.canGetAndSetFMUstate), can_serialize_state=bool(cs.canSerializeFMUstate),
        model_exchange=md.modelExchange is not None, units=base_units(md.unitDefinitions), md=md, root=root,
        aliases=aliases, co_simulation=md.coSimulation is not None)
    why = clocks.unsupported(model)  # the clocks dobsim hosts: orchestrator/clocks.py
    if why:
        P.append(Problem(label, "ModelVariables", "unsupported-feature", why))
    return model, root, P
