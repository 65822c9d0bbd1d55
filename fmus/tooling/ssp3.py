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

The source is read into the model of :mod:`dobsim.orchestrator.sspwriter`, rewritten there and
written by it, so every file is validated against its version's schema (SSP 2.0:
``dobsim/orchestrator/schema/ssp2``, the Modelica Association's 2.0 XSDs, which fmpy does not ship).
"""
from __future__ import annotations

import re
import zipfile
from dataclasses import replace
from pathlib import Path

import numpy as np

from dobsim.errors import DescriptionError, SourceError
from dobsim.orchestrator.problems import SSPError, raise_errors
from dobsim.orchestrator.sspwriter import Parameter, parse, to_bytes
from dobsim.orchestrator.system import read_ssd

_ELEMENT = re.compile(r"^(?P<base>[^\[\]]+)(\[(?P<index>\d+(,\d+)*)\])?$")
_TYPES = {"Real": "Float64", "Integer": "Int32"}  # SSP 1.0 type element -> FMI 3.0 type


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
        return tuple(self.variables[name][0].shape)

    def start(self, name):
        return np.array([float(v.start) for v in self.variables[name]]).reshape(self.shape(name))


def _arrays(parameters, fmu_of, values_of):
    """The parameters with one per variable: an array's elements 'A[i,j]' merged into one array
    value, FMI 3.0 types.

    fmu_of(name) -> (_Fmu, variable name); values_of(name) -> the array the elements not
    given keep. Returns (parameters, {name: array} of the written values)."""
    groups = {}
    for par in parameters:
        base, index = _split(par.name)
        groups.setdefault(base, []).append((index, par))
    merged, written = [], {}
    for base, items in groups.items():
        fmu, var = fmu_of(base)
        shape = fmu.shape(var)
        values = np.array(values_of(base), dtype=float).reshape(shape)
        for index, par in items:
            if (len(index) != len(shape) or any(not 1 <= i <= n for i, n in zip(index, shape))):
                raise SourceError(f"parameter {par.name!r}: {fmu.path.name} has {var!r} of shape {shape}")
            values[tuple(i - 1 for i in index)] = float(par.value)
        typ = items[0][1].type
        merged.append(Parameter(base, values, _TYPES.get(typ, typ), shape))
        written[base] = values
    return merged, written


def _connectors(connectors, fmu):
    """One connector per variable (an array's first element's), FMI 3.0 type and shape."""
    kept = {}
    for con in connectors:
        base, _ = _split(con.name)
        if base not in kept:
            kept[base] = replace(con, name=base, type=_TYPES.get(con.type, con.type), dimensions=fmu.shape(base))
    return list(kept.values())


def _connections(connections, fmus):
    """One connection per array pair joined element i to element i, else one per element with
    its indices; in the sources' order."""
    groups = {}
    for k, con in enumerate(connections):
        start, end = _split(con.start_connector), _split(con.end_connector)
        key = (con.start_element, start[0], con.end_element, end[0])
        groups.setdefault(key, []).append((start[1], end[1], k))
    kept = {}
    for (s_el, s_var, e_el, e_var), items in groups.items():
        shape = fmus[s_el].shape(s_var)
        every = sorted(tuple(i + 1 for i in ix) for ix in np.ndindex(*shape)) if shape else None
        whole = (shape and fmus[e_el].shape(e_var) == shape and all(s == e for s, e, _ in items)
                 and sorted(s for s, _, _ in items) == every)
        for n, (s_ix, e_ix, k) in enumerate(items):
            if not (whole and n > 0):
                kept[k] = replace(connections[k], start_connector=s_var, end_connector=e_var,
                                  start_indices=() if whole else s_ix, end_indices=() if whole else e_ix)
    return [kept[k] for k in sorted(kept)]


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
    structure = parse(ssd_path.read_bytes(), str(ssd_path))
    sets = {p.name: parse(p.read_bytes(), str(p)) for p in sorted(ssd_path.parent.glob("*.ssv"))}
    fmus = {c.name: _Fmu(fmu3_dir / Path(c.source).name) for c in structure.components}
    bindings = [c.parameters for c in structure.components if c.parameters is not None]
    names = [con.name for c in structure.components for con in c.connectors]
    names += [p.name for pset in [*bindings, *sets.values()] for p in pset.parameters]
    if not any("[" in n for n in names):
        return ssd_path.read_bytes(), "1.0", {n: (ssd_path.parent / n).read_bytes() for n in sets}

    bound = {}
    for comp in structure.components:
        fmu = fmus[comp.name]
        comp.connectors = _connectors(comp.connectors, fmu)
        if comp.parameters is not None:
            comp.parameters.parameters, bound[comp.name] = _arrays(comp.parameters.parameters,
                                                                   lambda b, f=fmu: (f, b), fmu.start)
    structure.connections = _connections(structure.connections, fmus)

    def fmu_of(full):
        comp, _, var = full.partition(".")
        return fmus[comp], var

    def values_of(full):
        comp, _, var = full.partition(".")
        return bound.get(comp, {}).get(var, fmus[comp].start(var))

    ssvs = {}
    for file, pset in sets.items():
        if not all(_fits(p.name, fmus) for p in pset.parameters):
            continue  # a parameter set of another system of the folder
        pset.parameters, _ = _arrays(pset.parameters, fmu_of, values_of)
        ssvs[file] = to_bytes(pset, "2.0")
    return to_bytes(structure, "2.0"), "2.0", ssvs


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
    except (SourceError, DescriptionError, OSError) as err:
        raise SSPError(f"{ssd_path}: FMI 3.0 system: {err}") from None
    out_path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(out_path, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("SystemStructure.ssd", ssd)
        for rel in sorted({comp.source.relative_to(ssd_path.parent) for comp in system.components.values()}):
            zf.write(fmu3_dir / rel.name, rel.as_posix())
        for name, data in ssvs.items():
            zf.writestr(f"resources/{name}", data)
    return out_path
