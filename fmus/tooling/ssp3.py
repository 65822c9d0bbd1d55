"""The SSP sources of a system, rewritten for the FMI 3.0 builds of its components.

The sources (``<folder>/<system>.ssd`` and its ``.ssv`` files) describe the FMI 2.0 FMUs, whose
vector ports are flat scalars ``q[1]``, ``q[2]``; the FMI 3.0 FMU of the same component has one
array variable ``q`` (fmus/_fmi3.py). :func:`fmi3_sources` returns the files for the FMI 3.0
components:

* a system whose every connector and parameter is an FMI 3.0 scalar is already a valid SSP 1.0
  description of them: its files are returned unchanged (version 1.0);
* otherwise SSP 2.0 (``version="2.0"``, same namespaces), which has array connectors: one
  connector per array variable (``ssc:Float64``/``ssc:Int32`` with an ``ssc:Dimension`` per axis),
  one whole-array connection where element i of an array feeds element i of an array of the same
  shape for every i, else one connection per element with ``startIndices``/``endIndices``
  (1-based, as FMI 3.0 structured names count), and array parameters as one row-major value
  list with ``ssc:Dimension`` elements. Elements a source does not set keep the FMU's start
  value (in a ``.ssv``: the value the system binds).

Every file written is validated against its version's schema: SSP 1.0 from fmpy, SSP 2.0 from
``dobsim/orchestrator/schema/ssp2`` (the Modelica Association's 2.0 XSDs, which fmpy does not ship).
"""
from __future__ import annotations

import re
import zipfile
from pathlib import Path

import numpy as np

from lxml import etree

from dobsim.errors import SourceError
from dobsim.orchestrator.problems import SSPError, raise_errors
from dobsim.orchestrator.system import read_ssd

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
NS = {"ssd": SSD, "ssc": SSC, "ssv": SSV}
_ELEMENT = re.compile(r"^(?P<base>[^\[\]]+)(\[(?P<index>\d+(,\d+)*)\])?$")
_TYPES = {"Real": "Float64", "Integer": "Int32"}  # SSP 1.0 type element -> FMI 3.0 type


def _parser():
    return etree.XMLParser(resolve_entities=False, no_network=True, remove_blank_text=True)


def _split(name):
    """'q[2]' -> ('q', (2,)), 'A[1,2]' -> ('A', (1, 2)), 'x' -> ('x', ())."""
    m = _ELEMENT.match(name)
    if m is None:
        raise SourceError(f"{name!r} is not a variable name with optional [i,j] index")
    return m["base"], tuple(int(i) for i in m["index"].split(",")) if m["index"] else ()


class _Fmu:
    """Shapes and start values of an FMI 3.0 FMU's variables (read by orchestrator.fmumodel)."""

    def __init__(self, path):
        from dobsim.orchestrator.fmumodel import read_fmu
        model, problems = read_fmu(path)
        if model is None:
            raise SourceError(f"{path}: {'; '.join(map(str, problems))}")
        self.path = path
        self.variables = {}  # name -> its Variables (an array: its elements, row-major)
        for v in model.variables:
            self.variables.setdefault(v.array or v.name, []).append(v)

    def shape(self, name):
        if name not in self.variables:
            raise SourceError(f"{self.path.name} has no variable {name!r}")
        return self.variables[name][0].shape

    def start(self, name):
        return np.array([float(v.start) for v in self.variables[name]]).reshape(self.shape(name))


def _value_text(values, integer):
    return " ".join(str(int(v)) if integer else repr(float(v)) for v in np.ravel(values))


def _arrays(parameters, fmu_of, values_of):
    """Replace the ssv:Parameter elements of an ssv:Parameters element by one per variable.

    fmu_of(name) -> (_Fmu, variable name); values_of(name) -> the array the elements not
    given keep. Returns {name: array} of the written values."""
    written = {}
    groups = {}
    for par in list(parameters):
        base, index = _split(par.get("name"))
        groups.setdefault(base, []).append((index, par))
    for base, items in groups.items():
        fmu, var = fmu_of(base)
        shape = fmu.shape(var)
        first = items[0][1]
        typ = first[0]
        kind = etree.QName(typ).localname
        integer = kind == "Integer"
        values = np.array(values_of(base), dtype=float).reshape(shape)
        for index, par in items:
            if (len(index) != len(shape) or any(not 1 <= i <= n for i, n in zip(index, shape))):
                raise SourceError(f"parameter {par.get('name')!r}: {fmu.path.name} has {var!r} of shape {shape}")
            values[tuple(i - 1 for i in index)] = float(par[0].get("value"))
            if par is not first:
                parameters.remove(par)
        first.set("name", base)
        typ.tag = f"{{{SSV}}}{_TYPES.get(kind, kind)}"
        typ.set("value", _value_text(values, integer))
        for n in reversed(shape):
            typ.addnext(etree.Element(f"{{{SSC}}}Dimension", size=str(n)))
        written[base] = values
    return written


def _connectors(comp, fmu):
    connectors = comp.find("ssd:Connectors", NS)
    kept = {}
    for con in list(connectors if connectors is not None else ()):
        base, _ = _split(con.get("name"))
        if base in kept:
            connectors.remove(con)
            continue
        kept[base] = con
        con.set("name", base)
        typ = con.find("ssc:*", NS)
        if typ is not None:
            kind = etree.QName(typ).localname
            typ.tag = f"{{{SSC}}}{_TYPES.get(kind, kind)}"
            for n in reversed(fmu.shape(base)):
                typ.addnext(etree.Element(f"{{{SSC}}}Dimension", size=str(n)))


def _connections(system, fmus):
    connections = system.find("ssd:Connections", NS)
    groups = {}
    for con in list(connections if connections is not None else ()):
        start, end = _split(con.get("startConnector")), _split(con.get("endConnector"))
        key = (con.get("startElement"), start[0], con.get("endElement"), end[0])
        groups.setdefault(key, []).append((start[1], end[1], con))
    for (s_el, s_var, e_el, e_var), items in groups.items():
        shape = fmus[s_el].shape(s_var) if s_el else None
        every = sorted(tuple(i + 1 for i in ix) for ix in np.ndindex(*shape)) if shape else None
        whole = (shape and e_el and fmus[e_el].shape(e_var) == shape and all(s == e for s, e, _ in items)
                 and sorted(s for s, _, _ in items) == every)
        for k, (s_ix, e_ix, con) in enumerate(items):
            if whole and k > 0:
                connections.remove(con)
                continue
            con.set("startConnector", s_var)
            con.set("endConnector", e_var)
            if not whole:
                for attr, ix in (("startIndices", s_ix), ("endIndices", e_ix)):
                    if ix:
                        con.set(attr, " ".join(map(str, ix)))


def _validate(root, schema, what):
    """Raise SourceError unless root validates against the SSP 2.0 schema file ``schema``."""
    from dobsim.orchestrator._xml import schema_problems
    problems = schema_problems(root, "ssp2/" + schema)
    if problems:
        raise SourceError(f"{what}: the SSP 2.0 file written does not validate against {schema}: {'; '.join(problems)}")


def _serialize(root):
    # declare ssc on the root (an .ssv's Dimension elements would otherwise get "ns0:")
    etree.cleanup_namespaces(root, top_nsmap=NS if root.tag.startswith(f"{{{SSD}}}") else {"ssv": SSV, "ssc": SSC})
    etree.indent(root, space="  ")
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


def _fits(full_name, fmus):
    """Whether 'component.variable[index]' names an element of one of these FMUs."""
    comp, _, var = full_name.partition(".")
    base, index = _split(var)
    if comp not in fmus or base not in fmus[comp].variables:
        return False
    shape = fmus[comp].shape(base)
    return len(index) == len(shape) and all(1 <= i <= n for i, n in zip(index, shape))


def fmi3_sources(ssd_path, fmu3_dir):
    """The system's SSD and .ssv files for its FMI 3.0 components.

    Parameters
    ----------
    ssd_path : path of the source ``.ssd`` (FMI 2.0 names); its ``.ssv`` files are the
        ``*.ssv`` of the same folder.
    fmu3_dir : folder with the FMI 3.0 FMUs (``<Model>.fmu``) the components name.

    Returns
    -------
    (ssd, version, ssvs): the SSD as bytes, its SSP version ("1.0" or "2.0"), and
    {file name: bytes} of the .ssv files (SSP 2.0: those whose every parameter is one of this
    system's; the folder's other systems have their own).
    """
    ssd_path, fmu3_dir = Path(ssd_path), Path(fmu3_dir)
    root = etree.parse(str(ssd_path), _parser()).getroot()
    ssv_roots = {p.name: etree.parse(str(p), _parser()).getroot() for p in sorted(ssd_path.parent.glob("*.ssv"))}
    system = root.find("ssd:System", NS)
    comps = {c.get("name"): c for c in system.find("ssd:Elements", NS).findall("ssd:Component", NS)}
    fmus = {name: _Fmu(fmu3_dir / Path(c.get("source")).name) for name, c in comps.items()}
    names = [c.get("name") for c in root.iter(f"{{{SSD}}}Connector")]
    names += [p.get("name") for r in [root, *ssv_roots.values()] for p in r.iter(f"{{{SSV}}}Parameter")]
    if not any("[" in n for n in names):
        return ssd_path.read_bytes(), "1.0", {n: (ssd_path.parent / n).read_bytes() for n in ssv_roots}

    root.set("version", "2.0")
    bound = {}
    for name, comp in comps.items():
        fmu = fmus[name]
        _connectors(comp, fmu)
        bound[name] = {}
        for pset in comp.iterfind("ssd:ParameterBindings/ssd:ParameterBinding/ssd:ParameterValues/ssv:ParameterSet", NS):
            pset.set("version", "2.0")
            bound[name].update(_arrays(pset.find("ssv:Parameters", NS), lambda b, f=fmu: (f, b),
                                       lambda b, f=fmu: f.start(b)))
            _validate(pset, "SystemStructureParameterValues.xsd", f"{ssd_path}: component {name!r}")
    _connections(system, fmus)
    _validate(root, "SystemStructureDescription.xsd", str(ssd_path))

    ssvs = {}
    for file, ssv in ssv_roots.items():
        if not all(_fits(p.get("name"), fmus) for p in ssv.iter(f"{{{SSV}}}Parameter")):
            continue  # a parameter set of another system of the folder
        ssv.set("version", "2.0")

        def fmu_of(full):
            comp, _, var = full.partition(".")
            return fmus[comp], var

        def values_of(full):
            comp, _, var = full.partition(".")
            return bound[comp].get(var, fmus[comp].start(var))
        _arrays(ssv.find("ssv:Parameters", NS), fmu_of, values_of)
        _validate(ssv, "SystemStructureParameterValues.xsd", str(ssd_path.parent / file))
        ssvs[file] = _serialize(ssv)
    return _serialize(root), "2.0", ssvs


def pack3(ssd_path, fmu3_dir, out_path):
    """Write out_path (.ssp) from ssd_path with the FMI 3.0 FMUs of fmu3_dir: SSP 1.0 as the
    source is where every port is a scalar, else SSP 2.0 with array connectors (:func:`fmi3_sources`).

    Parameters
    ----------
    ssd_path : str or pathlib.Path
        The SSD source (SSP 1.0, FMI 2.0 components).
    fmu3_dir : str or pathlib.Path
        Folder of the built FMI 3.0 FMUs.
    out_path : str or pathlib.Path
        The .ssp to write (folders made as needed).

    Returns
    -------
    pathlib.Path
        out_path.

    Raises
    ------
    SSPError
        The SSD has errors, or its FMI 3.0 sources cannot be made.
    """
    ssd_path, fmu3_dir, out_path = Path(ssd_path), Path(fmu3_dir), Path(out_path)
    system, problems = read_ssd(ssd_path)  # the source validates against SSP 1.0
    raise_errors(problems)
    try:
        ssd, _, ssvs = fmi3_sources(ssd_path, fmu3_dir)
    except (SourceError, OSError) as err:
        raise SSPError(f"{ssd_path}: FMI 3.0 system: {err}") from None
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out_path, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        for rel in sorted({comp.source.relative_to(ssd_path.parent) for comp in system.components.values()}):
            zf.write(fmu3_dir / rel.name, rel.as_posix())
        for name, data in ssvs.items():
            zf.writestr(f"resources/{name}", data)
    return out_path
