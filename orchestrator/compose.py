"""Compose a system from FMUs in Python: :class:`System` (``dobsim.System``), no XML written by hand.

    from dobsim import System
    s = System("loop")
    s.add("gain", "Gain.fmu", parameters={"k": -2.0})
    s.add("lag", "Lag.fmu")
    s.connect("gain.y", "lag.u")
    s.connect("lag.y", "gain.u")
    s.experiment(step=1e-3, stop=5.0, master="gauss-seidel")
    s.write("loop.ssp")              # SSD + FMUs (+ .ssv files) packed; or "loop.ssd" beside the FMUs
    res = s.simulate()               # runs it (a temporary archive), returns the Result

    s = System.read("loop.ssp")      # an existing archive, to change and write again
    s.replace("lag", "Lag2.fmu"); s.remove("gain"); s.write("other.ssp")

:meth:`System.add` reads the FMU (FMI 2.0 or 3.0, :func:`~dobsim.orchestrator.fmumodel.read_fmu`,
so an array dimension given by a structural parameter takes its start value) and declares its ports: every
input and output, an FMI 3.0 array as one connector with its dimensions. :meth:`System.connect`
checks a connection with the reader's own rules (:func:`~dobsim.orchestrator.system.connection_wires`:
an output drives an input, types, units, shapes, one driver per input) and raises
:class:`~dobsim.errors.CompositionError` with the message ``dobsim run`` or ``dobsim check``
would give for the written file; parameter values are checked as the reader checks bindings.

What :meth:`System.write` writes (through :mod:`~dobsim.orchestrator.sspwriter`, the one SSD/SSV
writer, validated against the SSP schemas): SSP 1.0 when every declared connector and parameter
is a scalar (FMI 3.0 scalar types as ``ssc:Real`` / ``ssc:Integer``), else SSP 2.0 (FMI 3.0's own
types, ``ssc:Dimension`` per axis, ``startIndices``/``endIndices`` for one element). The SSD
declares every output (an Enumeration output only when connected: libcosim aborts on an
unconnected ``ssc:Enumeration`` connector), every connected input and every bound parameter;
an open input is left undeclared because FMPy's ``simulate_ssp`` feeds a declared open input 0
instead of its start value. Parameters are bound inline (one ``ssv:ParameterSet`` per
component); named sets (:meth:`System.ssv`) become ``resources/<name>.ssv``. The experiment is
the DefaultExperiment (startTime, stopTime) plus dobsim's ``org.dobsim.master`` annotation (step,
master) that other tools ignore.

Why dobsim's own writer and not ``pyssp-standard`` (PyPI 0.9.1, alpha, read for this module):
its model of the SSP files has no ``ssc:Dimension`` (no SSP 2.0 array connectors or
parameters, though it ships the 2.0 schemas); its FMU reader takes FMI 2.0 ScalarVariables
only (no FMI 3.0 variables, no structural-parameter dimensions) and types nothing for you
(connectors and connections are built by hand, unchecked against the FMUs); it works through
file-mode objects (``SSD(path, mode="w")``) rather than plain data, and brings ``xmlschema``
and ``pint``. :mod:`~dobsim.orchestrator.sspwriter` already writes and parses SSP 1.0 and 2.0,
schema-checked, and is the writer of the paper systems: a second writer would only add a way
for two files of one system to disagree.
"""
from __future__ import annotations

import os
import shutil
import tempfile
import weakref
import zipfile
from dataclasses import replace as _replace
from pathlib import Path, PurePosixPath

import numpy as np

from dobsim.errors import CompositionError
from dobsim.orchestrator import sspwriter as W
from dobsim.orchestrator.fmumodel import read_fmu
from dobsim.orchestrator.problems import Problem, errors
from dobsim.orchestrator.system import (EnumItem, Experiment, SsdConnection, _bind, _elements, connection_wires)
from dobsim.orchestrator.system import Connector as _ReaderConnector

__all__ = ["System"]

PORTS = ("input", "output")
_SKIPPED_TYPES = ()  # every port type is declared (Clock connectors: orchestrator/clocks.py)
# FMI 3.0 types whose values SSP 1.0's ssc:Integer (an xs:int) cannot hold: written as SSP 2.0
_WIDE_INTEGERS = ("UInt32", "Int64", "UInt64")


def _raise(problems):
    bad = errors(problems)
    if bad:
        more = f" (and {len(bad) - 1} more)" if len(bad) > 1 else ""
        raise CompositionError(f"{bad[0]}{more}", bad)


def _ref(text, what="a connection end"):
    """'comp.var' / 'comp.var[i,j]' -> (comp, var, indices)."""
    comp, dot, var = str(text).partition(".")
    if not dot or not comp or not var:
        raise CompositionError(f"{text!r}: {what} is 'component.variable' (or 'component.array[i]')")
    base, bracket, rest = var.partition("[")
    if bracket and rest.endswith("]"):
        try:
            return comp, base, tuple(int(i) for i in rest[:-1].split(","))
        except ValueError:
            pass
    return comp, var, ()


class _Part:
    """A component: its FMU file, the FMU's model and its parameter values {variable: value}."""

    def __init__(self, name, path, fmu):
        self.name, self.path, self.fmu, self.parameters = name, Path(path), fmu, {}
        self.declared = {v.name: v for v in fmu.md.modelVariables}  # fmpy's: declaredType, dimensions

    def ports(self):
        """{connector name: [Variable, ...]}: every input and output, an array as one connector."""
        return {name: vs for name, vs in _elements(self.fmu).items()
                if vs[0].causality in PORTS and vs[0].type not in _SKIPPED_TYPES
                and (not vs[0].array or name == vs[0].array)}

    def connectors(self):
        """The reader's view of the ports and parameters (for the connection rules)."""
        out = {}
        for name, vs in _elements(self.fmu).items():
            v = vs[0]
            if v.array and name != v.array:
                continue  # one element: the rules select it through indices
            out[name] = _ReaderConnector(name, v.causality, v.fmi_type or v.type, None, 0,
                                         v.shape if v.array else ())
        return out


class System:
    """A system of FMU components, built in Python and written as an SSP archive.

    Parameters
    ----------
    name : str
        The system's name (the SSD's ``name``).
    description : str, optional
        The SSD's description.
    """

    def __init__(self, name: str, description: str | None = None):
        self.name, self.description = str(name), description
        self.components = {}          # name -> _Part, in the order added
        self.connections = []         # sspwriter.Connection
        self.parameter_sets = {}      # .ssv name -> {"comp.var": value}
        self.ssv_files = {}           # an archive's .ssv files, kept as they are: path in it -> bytes
        self._experiment = None       # sspwriter Experiment or None
        self._tmp = None              # an archive read: where its FMUs were extracted

    def __repr__(self):
        return (f"System({self.name!r}: {len(self.components)} components, {len(self.connections)} connections, "
                f"SSP {self.version})")

    # --- components -----------------------------------------------------------------------------
    def _read(self, name, fmu):
        model, problems = read_fmu(Path(fmu), str(fmu))
        _raise(problems)
        return _Part(name, fmu, model)

    def add(self, name: str, fmu, parameters: dict | None = None):
        """Add a component: read its FMU and declare its ports.

        Parameters
        ----------
        name : str
            The component's name (unique, without '.').
        fmu : str or pathlib.Path
            The FMU file (FMI 2.0 or 3.0, co-simulation).
        parameters : dict, optional
            ``{variable: value}`` bound to it (see :meth:`parameters`).

        Returns
        -------
        System
            self, to chain calls.

        Raises
        ------
        CompositionError
            A name already used or with a '.', an FMU that cannot be read, a bad parameter.
        """
        name = str(name)
        if not name or "." in name or "[" in name:
            raise CompositionError(f"component name {name!r}: expected a non-empty name without '.' or '['")
        if name in self.components:
            raise CompositionError(f"system {self.name!r}: a component named {name!r} already exists")
        self.components[name] = self._read(name, fmu)
        try:
            self.parameters({f"{name}.{k}": v for k, v in (parameters or {}).items()})
        except CompositionError:
            del self.components[name]
            raise
        return self

    def remove(self, name: str):
        """Remove a component with its connections, parameter values and rates.

        Parameters
        ----------
        name : str
            The component.

        Returns
        -------
        System
            self.

        Raises
        ------
        CompositionError
            No such component.
        """
        self._part(name)
        del self.components[name]
        self.connections = [c for c in self.connections if name not in (c.start_element, c.end_element)]
        for values in self.parameter_sets.values():
            for key in [k for k in values if k.partition(".")[0] == name]:
                del values[key]
        if self._experiment is not None:
            self._experiment = _replace(self._experiment, rates={k: v for k, v in self._experiment.rates.items()
                                                                 if k != name},
                                        order=tuple(c for c in self._experiment.order if c != name))
        return self

    def replace(self, name: str, fmu):
        """Swap a component's FMU, keeping its name, connections and parameter values.

        Parameters
        ----------
        name : str
            The component.
        fmu : str or pathlib.Path
            The new FMU file.

        Returns
        -------
        System
            self.

        Raises
        ------
        CompositionError
            The new FMU lacks a connected port or a bound parameter, or a connection or value no
            longer fits it (nothing is changed then).
        """
        old = self._part(name)
        new = self._read(name, fmu)
        new.parameters = dict(old.parameters)
        self.components[name] = new
        try:
            self._check_all()
        except CompositionError:
            self.components[name] = old
            raise
        return self

    def _part(self, name):
        if name not in self.components:
            raise CompositionError(f"system {self.name!r}: no component {name!r} "
                                   f"(components: {', '.join(self.components) or 'none'})")
        return self.components[name]

    # --- connections ----------------------------------------------------------------------------
    def _rules(self):
        """What the reader's connection rules take: connectors, elements, units."""
        connectors = {n: p.connectors() for n, p in self.components.items()}
        elements = {n: _elements(p.fmu) for n, p in self.components.items()}
        units = {k: v for p in self.components.values() for k, v in p.fmu.units.items()}
        return connectors, elements, units

    def _wires(self, connections, P, fed=None):
        """Check connections in order with the reader's rules; returns the inputs they feed."""
        connectors, elements, units = self._rules()
        fed = {} if fed is None else fed
        for c in connections:
            con = SsdConnection(c.start_element, c.start_connector, c.end_element, c.end_connector,
                                1.0 if c.factor is None else float(c.factor),
                                0.0 if c.offset is None else float(c.offset),
                                c.factor is not None or c.offset is not None, 0, tuple(c.start_indices),
                                tuple(c.end_indices))
            connection_wires(self.name, connectors, elements, con, units, fed, P)
        return fed

    def _check_all(self):
        P = []
        self._wires(self.connections, P)
        for name, part in self.components.items():
            for var, value in part.parameters.items():
                P += self._binding(name, var, value)[0]
        _raise(P)

    def connect(self, start: str, end: str, factor: float | None = None, offset: float | None = None):
        """Connect an output to an input: ``end := start`` (times ``factor`` plus ``offset``).

        Parameters
        ----------
        start : str
            ``"component.output"``; ``"component.array[i]"`` names one element (1-based).
        end : str
            ``"component.input"`` (or one element, as for ``start``).
        factor, offset : float, optional
            A linear transformation (an ``ssc:LinearTransformation``).

        Returns
        -------
        sspwriter.Connection
            The connection added.

        Raises
        ------
        CompositionError
            What the reader would report for it in the written file (same message and rule):
            no such component or connector, not output -> input, types or units that do not
            match, different shapes, an input already driven.
        """
        (a, va, ia), (b, vb, ib) = self._end(start), self._end(end)
        con = W.Connection(a, va, b, vb, ia, ib, factor, offset)
        fed = self._wires(self.connections, [])
        P = []
        self._wires([con], P, fed)
        _raise(P)
        self.connections.append(con)
        return con

    def _end(self, text):
        """(component, connector, indices); an FMI 2.0 port named 'q[1]' is a name of its own."""
        comp, var, ix = _ref(text)
        whole = str(text).partition(".")[2]
        if ix and comp in self.components and whole in self.components[comp].connectors():
            return comp, whole, ()
        return comp, var, ix

    def disconnect(self, end: str):
        """Remove the connections that drive an input.

        Parameters
        ----------
        end : str
            ``"component.input"``.

        Returns
        -------
        list of sspwriter.Connection
            The connections removed.
        """
        comp, var, ix = self._end(end)
        gone = [c for c in self.connections if (c.end_element, c.end_connector) == (comp, var)
                and (not ix or tuple(c.end_indices) == ix)]
        self.connections = [c for c in self.connections if c not in gone]
        return gone

    def auto_connect(self):
        """Connect every output to the inputs of other components that have its name.

        An input already driven, or whose name is an output of two other components, is left
        alone; every connection made passes :meth:`connect`'s checks.

        Returns
        -------
        list of sspwriter.Connection
            The connections made, in component order.

        Raises
        ------
        CompositionError
            Two ports of one name that cannot be connected (the reader's message).
        """
        outputs = {}
        for name, part in self.components.items():
            for port, vs in part.ports().items():
                if vs[0].causality == "output":
                    outputs.setdefault(port, []).append(name)
        fed = {(c.end_element, c.end_connector) for c in self.connections}
        made = []
        for name, part in self.components.items():
            for port, vs in part.ports().items():
                sources = [s for s in outputs.get(port, ()) if s != name]
                if vs[0].causality == "input" and len(sources) == 1 and (name, port) not in fed:
                    made.append(self.connect(f"{sources[0]}.{port}", f"{name}.{port}"))
        return made

    # --- parameters and experiment --------------------------------------------------------------
    def _binding(self, cname, var, value):
        """(problems, value as written) of a value for cname.var, with the reader's rules."""
        part = self.components[cname]
        arrays = {v.array: v for v in part.fmu.variables if v.array}
        if var in arrays:  # a whole FMI 3.0 array: a row-major value list of its shape
            first = arrays[var]
            values = np.asarray(value)
            if values.shape != first.shape and values.size != first.size:
                return [Problem(self.name, f'parameter "{cname}.{var}"', "ssp-parameter-binding",
                                f"{values.size} values for an array of shape {first.shape}")], value
            P = []
            for item in np.ravel(values)[:1]:
                P += _bind(self.name, cname, part.fmu, first.name, item.item() if hasattr(item, "item") else item)[0]
            return P, values.reshape(first.shape)
        v = part.fmu.by_name.get(var)
        if v is not None and v.type == "Enumeration" and isinstance(value, str):
            P, _ = _bind(self.name, cname, part.fmu, var, EnumItem(value))
            return P, value
        if v is not None and v.type == "Enumeration" and not isinstance(value, bool) and isinstance(value, int):
            names = {val: item for item, val in v.items}
            if value not in names:
                return [Problem(self.name, f'parameter "{cname}.{var}"', "ssp-parameter-binding",
                                f"{value} is not a value of its enumeration ({', '.join(map(str, names))})")], value
        P, _ = _bind(self.name, cname, part.fmu, var, value)
        return P, value

    def _checked(self, values):
        out = {}
        for key, value in values.items():
            cname, dot, var = str(key).partition(".")
            if not dot or not var:
                raise CompositionError(f"parameter {key!r}: expected 'component.variable'")
            self._part(cname)
            P, out[(cname, var)] = self._binding(cname, var, value)
            _raise(P)
        return out

    def parameters(self, values: dict | None = None):
        """Bind parameter (or start) values to the components, inline in the SSD.

        Parameters
        ----------
        values : dict, optional
            ``{"component.variable": value}``: a number, bool, str (String; an Enumeration's item
            name), an int for an Enumeration's value, a nested list / array for an FMI 3.0 array.

        Returns
        -------
        dict
            ``{"component.variable": value}`` of every value bound so far.

        Raises
        ------
        CompositionError
            A value the reader would refuse: no such component or variable, not settable, the
            wrong type, an item not in the enumeration.
        """
        merged = dict(values or {})
        for (cname, var), value in self._checked(merged).items():
            self.components[cname].parameters[var] = value
        return {f"{n}.{v}": x for n, p in self.components.items() for v, x in p.parameters.items()}

    def ssv(self, name: str, values: dict):
        """A named parameter set, written as ``resources/<name>.ssv`` (``dobsim run --ssv``).

        Parameters
        ----------
        name : str
            The set's name (file stem).
        values : dict
            ``{"component.variable": value}``, checked as in :meth:`parameters`.

        Returns
        -------
        System
            self.

        Raises
        ------
        CompositionError
            As for :meth:`parameters`.
        """
        self._checked(values)
        self.parameter_sets[str(name)] = dict(values)
        return self

    def experiment(self, step: float | None = None, stop: float | None = None, start: float | None = None,
                   master: str | None = None, rates: dict | None = None, order=None):
        """Set the default experiment (each argument left None keeps its current value).

        Parameters
        ----------
        step : float, optional
            Communication step [s] (dobsim's annotation).
        stop, start : float, optional
            DefaultExperiment stopTime and startTime [s].
        master : {"gauss-seidel", "jacobi"}, optional
            The master algorithm.
        rates : dict, optional
            ``{component: N}``: it steps every N macro steps.
        order : sequence of str, optional
            Gauss-Seidel order of the components.

        Returns
        -------
        Experiment
            The experiment written.

        Raises
        ------
        CompositionError
            An unknown master, a component that is not in the system, a step or rate that is not positive.
        """
        from dobsim.orchestrator.algorithms import ALGORITHMS
        exp = self._experiment or Experiment()
        if master is not None and master not in ALGORITHMS:
            raise CompositionError(f"master {master!r}: expected one of {', '.join(ALGORITHMS)}")
        if step is not None and not float(step) > 0:
            raise CompositionError(f"step {step!r}: expected a positive number of seconds")
        for comp in list(rates or ()) + list(order or ()):
            self._part(comp)
        if any(int(n) < 1 for n in (rates or {}).values()):
            raise CompositionError(f"rates {rates!r}: expected whole numbers >= 1")
        if start is None and exp.start is None and stop is not None:
            start = 0.0
        self._experiment = Experiment(
            start=exp.start if start is None else float(start), stop=exp.stop if stop is None else float(stop),
            step=exp.step if step is None else float(step), algorithm=master or exp.algorithm,
            divergence_limit=exp.divergence_limit,
            rates=exp.rates if rates is None else {k: int(v) for k, v in rates.items()},
            order=exp.order if order is None else tuple(order))
        return self._experiment

    # --- what is written ------------------------------------------------------------------------
    @property
    def version(self) -> str:
        """The SSP version :meth:`write` writes: "2.0" when a declared connector or parameter is
        an array or a 32/64-bit unsigned or 64-bit integer, or a connection names one element;
        else "1.0"."""
        wide = any(self._variable(part, n).fmi_type in _WIDE_INTEGERS for part in self.components.values()
                   for n in [*self._declared(part), *part.parameters])
        return "2.0" if wide else W.required_version(self._structure("1.0", {}))  # else only shapes decide

    def _declared(self, part):
        """The port and parameter names the SSD declares for a component."""
        linked = {(c.start_element, c.start_connector) for c in self.connections}
        linked |= {(c.end_element, c.end_connector) for c in self.connections}
        names = []
        for port, vs in part.ports().items():
            v = vs[0]
            if (part.name, port) in linked or (v.causality == "output" and v.type != "Enumeration"):
                names.append(port)
        return names + [p for p in part.parameters if p not in names]

    def _connector(self, part, name, version, units, enums):
        vs = _elements(part.fmu)[name]
        v = vs[0]
        declared = part.declared.get(v.array or v.name)
        shape = v.shape if v.array and len(vs) > 1 or (v.array and name == v.array) else ()
        typ = self._ssp_type(v, version)
        unit = enumeration = None
        if v.type == "Real" and v.unit:
            unit = v.unit
            units.add(unit)
        elif v.type == "Enumeration" and declared is not None and declared.declaredType is not None:
            enumeration = declared.declaredType.name
            enums[enumeration] = v.items
        return W.Connector(name, v.causality, typ, unit, tuple(shape), enumeration=enumeration)

    @staticmethod
    def _ssp_type(v, version):
        if version == "1.0" or v.fmi_type in ("", None):
            return {"Real": "Real", "Integer": "Integer"}.get(v.type, v.type)
        return v.fmi_type

    def _parameter(self, part, name, value, version):
        v = self._variable(part, name)
        declared = part.declared.get(v.array or v.name)
        enumeration = None
        if v.type == "Enumeration":
            enumeration = declared.declaredType.name if declared is not None and declared.declaredType else None
            if not isinstance(value, str):
                value = {val: item for item, val in v.items}[int(value)]
        return W.Parameter(name, value, self._ssp_type(v, version), tuple(v.shape) if v.array == name else (),
                           enumeration)

    def _sources(self):
        """{component: archive path of its FMU}: resources/<file name>, distinct FMUs distinct names."""
        names, sources = {}, {}
        for cname, part in self.components.items():
            fname = part.path.name
            other = names.get(fname)
            if other is not None and other.resolve() != part.path.resolve() and \
                    other.read_bytes() != part.path.read_bytes():
                stem, k = part.path.stem, 2
                while f"{stem}_{k}.fmu" in names:
                    k += 1
                fname = f"{stem}_{k}.fmu"
            names.setdefault(fname, part.path)
            sources[cname] = f"resources/{fname}"
        return sources

    def _structure(self, version, sources):
        units, enums, comps = set(), {}, []
        for cname, part in self.components.items():
            ports = part.ports()
            connectors = [self._connector(part, n, version, units, enums) for n in self._declared(part) if n in ports]
            values = [self._parameter(part, n, v, version) for n, v in part.parameters.items()]
            for p in values:  # a bound parameter is declared too (kind parameter); an input's value is its start
                if p.name not in ports:
                    connectors.append(W.Connector(p.name, "parameter", p.type, None, p.dimensions,
                                                  enumeration=p.enumeration))
                if p.enumeration:
                    enums[p.enumeration] = self._variable(part, p.name).items
            comps.append(W.Component(cname, sources.get(cname, f"resources/{part.path.name}"), connectors,
                                     W.ParameterSet(f"{cname} parameters", values) if values else None))
        definitions = {u.name: u for p in self.components.values() for u in p.fmu.md.unitDefinitions}
        return W.SystemStructure(self.name, comps, list(self.connections), self._experiment, self.description,
                                 generation_tool="dobsim.System", units=[_unit(u, definitions) for u in sorted(units)],
                                 enumerations=[W.Enumeration(e, tuple(items)) for e, items in enums.items()])

    @staticmethod
    def _variable(part, name):
        """The Variable of a scalar, or the first element of an FMI 3.0 array."""
        return next((v for v in part.fmu.variables if v.array == name), None) or part.fmu.by_name[name]

    def structure(self, version: str | None = None) -> W.SystemStructure:
        """The sspwriter model of what :meth:`write` writes.

        Parameters
        ----------
        version : {"1.0", "2.0"}, optional
            Default: :attr:`version`.

        Returns
        -------
        sspwriter.SystemStructure
            Components (sources ``resources/<FMU file>``), connectors, inline parameter sets,
            connections, units, enumerations, experiment.
        """
        return self._structure(version or self.version, self._sources())

    def _ssv_sets(self, version):
        out = {}
        for name, values in self.parameter_sets.items():
            params = []
            for key, value in values.items():
                cname, _, var = key.partition(".")
                p = self._parameter(self.components[cname], var, value, version)
                params.append(_replace(p, name=key))
            out[name] = W.ParameterSet(name, params)
        return out

    def write(self, path, version: str | None = None) -> Path:
        """Write the system: an .ssp archive (SSD, FMUs and .ssv files packed) or an .ssd file.

        Parameters
        ----------
        path : str or pathlib.Path
            ``*.ssp``: ``SystemStructure.ssd`` at the root, the FMUs and the named parameter sets
            under ``resources/``. ``*.ssd``: the SSD alone, its sources the FMUs' paths relative
            to its folder, the .ssv files beside it.
        version : {"1.0", "2.0"}, optional
            Default: :attr:`version` (1.0 where every port is a scalar).

        Returns
        -------
        pathlib.Path
            ``path``.

        Raises
        ------
        CompositionError
            A system without components, or a file name that is neither .ssp nor .ssd.
        DescriptionError
            What the chosen SSP version cannot say (an array in SSP 1.0 ...).
        """
        path = Path(path)
        if not self.components:
            raise CompositionError(f"system {self.name!r}: no components to write")
        version = version or self.version
        suffix = path.suffix.lower()
        if suffix not in (".ssp", ".ssd"):
            raise CompositionError(f"{path}: expected an .ssp archive or an .ssd file")
        sets = {n: W.to_bytes(s, version) for n, s in self._ssv_sets(version).items()}
        path.parent.mkdir(parents=True, exist_ok=True)
        if suffix == ".ssd":
            sources = {n: PurePosixPath(Path(os.path.relpath(p.path.resolve(), path.parent.resolve())).as_posix())
                       .as_posix() for n, p in self.components.items()}
            path.write_bytes(W.to_bytes(self._structure(version, sources), version))
            for name, data in sets.items():
                (path.parent / f"{name}.ssv").write_bytes(data)
            return path
        sources = self._sources()
        ssd = W.to_bytes(self._structure(version, sources), version)
        fd, part = tempfile.mkstemp(dir=path.parent, suffix=".part")
        os.close(fd)
        try:
            with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
                z.writestr("SystemStructure.ssd", ssd)
                done = set()
                for cname, src in sources.items():
                    if src not in done:
                        z.write(self.components[cname].path, src)
                        done.add(src)
                files = {**self.ssv_files, **{f"resources/{n}.ssv": data for n, data in sets.items()}}
                for name, data in files.items():  # a set made here replaces the archive's of its name
                    z.writestr(name, data)
            os.replace(part, path)
        finally:
            Path(part).unlink(missing_ok=True)
        return path

    def simulate(self, options=None, **kwargs):
        """Run the system without writing it anywhere the user sees (a temporary archive).

        Parameters
        ----------
        options : RunOptions, optional
            As for :func:`dobsim.simulate`.
        **kwargs
            :func:`dobsim.simulate`'s keywords (``parameters``, ``out_dir``, ``step``, ``stop``
            ...); ``ssv`` may name the sets of :meth:`ssv`; ``layout=True`` with ``out_dir``
            also writes ``layout.foxglove.json`` there.

        Returns
        -------
        Result
            As :func:`dobsim.simulate` returns it.

        Raises
        ------
        SSPError, SimulationError
            As for :func:`dobsim.simulate`.
        """
        from dobsim.orchestrator.execution import simulate
        layout = kwargs.pop("layout", False)
        with tempfile.TemporaryDirectory(prefix="dobsim-system-") as tmp:
            ssp = self.write(Path(tmp) / f"{self.name}.ssp")
            ssv = []
            for s in kwargs.pop("ssv", ()) or ():
                if str(s) in self.parameter_sets:
                    target = Path(tmp) / f"{s}.ssv"
                    target.write_bytes(W.to_bytes(self._ssv_sets(self.version)[str(s)]))
                    s = target
                ssv.append(s)
            result = simulate(ssp, options, ssv=ssv, **kwargs)
        if layout and kwargs.get("out_dir") is not None:
            from dobsim.orchestrator.layout import write_layout
            write_layout(self, Path(kwargs["out_dir"]) / "layout.foxglove.json")
        return result

    # --- reading ------------------------------------------------------------------------------
    @classmethod
    def read(cls, path) -> System:
        """Read an .ssp archive (or an .ssd file) into a System that can be changed and written.

        Parameters
        ----------
        path : str or pathlib.Path
            The archive (its FMUs are extracted into a folder that lives as long as the
            System) or an .ssd (its sources resolve against its folder); an .fmu gives a
            system of that one component, named after the file (as ``dobsim run X.fmu``).

        Returns
        -------
        System
            Its components, inline parameter values, connections (checked again), named
            parameter sets (an archive's ``.ssv`` files) and experiment.

        Raises
        ------
        CompositionError
            A component whose FMU is missing, or a connection or value the rules refuse.
        DescriptionError
            What the SSP model cannot hold (nested systems, signal dictionaries, other
            annotations ...), named with its line.
        """
        from dobsim.orchestrator import archive
        path = Path(path)
        label = str(path)
        tmp = None
        if path.suffix.lower() == ".fmu":
            return cls(path.stem).add(path.stem, path)
        if path.suffix.lower() == ".ssp":
            tmp = tempfile.mkdtemp(prefix="dobsim-read-")
            root = archive.safe_extract(path, Path(tmp), label)
            ssd_path = root / "SystemStructure.ssd"
            ssd_label = f"{label}:SystemStructure.ssd"
        else:
            ssd_path, ssd_label, root = path, label, path.parent
        if not ssd_path.is_file():
            raise CompositionError(f"{label}: no SystemStructure.ssd at the archive root")
        model = W.parse(ssd_path.read_bytes(), ssd_label)
        if not isinstance(model, W.SystemStructure):
            raise CompositionError(f"{label}: an .ssv file, not a system")
        s = cls(model.name, model.description)
        if tmp is not None:  # the extracted FMUs live as long as the System
            s._tmp = weakref.finalize(s, shutil.rmtree, tmp, ignore_errors=True)
        for comp in model.components:
            fmu = root / PurePosixPath(comp.source)
            if not fmu.is_file():
                raise CompositionError(f'{ssd_label}: component "{comp.name}": source "{comp.source}" not found')
            s.add(comp.name, fmu)
            if comp.parameters is not None:
                s.parameters({f"{comp.name}.{p.name}": _plain(p.value) for p in comp.parameters.parameters})
        for con in model.connections:
            ends = [f"{e}.{c}" + (f"[{','.join(map(str, ix))}]" if ix else "")
                    for e, c, ix in ((con.start_element, con.start_connector, con.start_indices),
                                     (con.end_element, con.end_connector, con.end_indices))]
            s.connect(*ends, factor=con.factor, offset=con.offset)
        s._experiment = model.experiment
        # an archive's .ssv files may name other systems' components (a paper folder's variants):
        # kept as they are, written back unchanged (``dobsim run --ssv`` checks them when used)
        for ssv in sorted(root.rglob("*.ssv")) if tmp is not None else ():
            s.ssv_files[ssv.relative_to(root).as_posix()] = ssv.read_bytes()
        return s

    # --- a description (``dobsim info``) -------------------------------------------------------
    def describe(self) -> dict:
        """What the system holds, as plain data (``dobsim info SYSTEM --json``).

        Returns
        -------
        dict
            ``name``, ``ssp_version``, ``components`` (name, fmu file, FMI version, ports,
            parameters bound), ``connections`` (text and ends), ``parameter_sets`` and
            ``experiment``.
        """
        exp = self._experiment
        return {
            "name": self.name, "description": self.description, "ssp_version": self.version,
            "components": [{"name": n, "fmu": p.path.name, "fmi_version": p.fmu.fmi_version,
                            "model": p.fmu.md.modelName,
                            "inputs": [k for k, vs in p.ports().items() if vs[0].causality == "input"],
                            "outputs": [k for k, vs in p.ports().items() if vs[0].causality == "output"],
                            "parameters": {k: _jsonable(v) for k, v in p.parameters.items()}}
                           for n, p in self.components.items()],
            "connections": [{"start": f"{c.start_element}.{c.start_connector}",
                             "end": f"{c.end_element}.{c.end_connector}",
                             "start_indices": list(c.start_indices), "end_indices": list(c.end_indices),
                             "factor": c.factor, "offset": c.offset, "text": str(c)} for c in self.connections],
            "parameter_sets": {**{n: {k: _jsonable(v) for k, v in vals.items()}
                                  for n, vals in self.parameter_sets.items()},
                               **{n: _set_values(data, n) for n, data in self.ssv_files.items()}},
            "experiment": None if exp is None else {
                "start": exp.start, "stop": exp.stop, "step": exp.step, "master": exp.algorithm,
                "divergence_limit": exp.divergence_limit, "rates": dict(exp.rates), "order": list(exp.order)},
        }


def _set_values(data, label):
    """{name: value} of an .ssv file (values as JSON takes them)."""
    return {p.name: _jsonable(p.value) for p in W.parse(data, label).parameters}


def _plain(value):
    return value.tolist() if isinstance(value, np.ndarray) else value


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    return value


def _unit(name, definitions):
    u = definitions.get(name)
    base = u.baseUnit if u is not None else None
    if base is None:
        return W.Unit(name)
    return W.Unit(name, {k: int(getattr(base, k, 0) or 0) for k in W.BASE_UNITS},
                  float(getattr(base, "factor", 1.0) or 1.0), float(getattr(base, "offset", 0.0) or 0.0))

