"""The wiring of a system: where every signal lives, what is recorded, and each component's ports.

:class:`Wiring` is built from a :class:`~orchestrator.system.System`: every numeric output
(Real, Integer, Enumeration, Boolean as 0/1) has one slot in the float64 vector ``sig``; values a
float64 cannot carry exactly (String, Binary, FMI 3.0 Int64 and UInt64:
:data:`~orchestrator.fmumodel.OBJECT_KINDS`) have slots in the list ``strings``. Its
:meth:`~Wiring.wire` gives each instance its :class:`Wired` ports: the outputs with their
destination slots and the inputs with their source slots, factor and offset.
"""
from __future__ import annotations

import re
from fnmatch import fnmatchcase
from typing import NamedTuple

import numpy as np

from dobsim.orchestrator import inputs
from dobsim.orchestrator.fmumodel import OBJECT_KINDS, column_kind
from dobsim.orchestrator.observers import Columns
from dobsim.orchestrator.options import warn
from dobsim.orchestrator.problems import SSPError

NUMERIC = ("Real", "Integer", "Enumeration", "Boolean")
ZERO = {"String": "", "Binary": b"", "Int64": 0, "Integer": 0, "Enumeration": 0, "Boolean": 0, "Real": 0.0}

_ELEMENT = re.compile(r"^(.+)\[\d+(,\d+)*\]$")


def array_name(v):
    """The array a variable is an element of: an FMI 3.0 array, or the vector an FMI 2.0 FMU
    flattens into scalars q[1], q[2] ...; a scalar's own name."""
    if v.array:
        return v.array
    m = _ELEMENT.match(v.name)
    return m.group(1) if m else v.name


class Output(NamedTuple):
    """An output port and the signal slots it writes (``strings`` slots for object kinds)."""
    port: object
    dst: np.ndarray


class Input(NamedTuple):
    """An input port fed by wires: source slots, factor and offset (Real), where the wired values
    go in the port's buffer (``pos``; None: all of it, in order) and whether the sources are
    slots of ``strings`` (``objects``)."""
    port: object
    src: np.ndarray
    factor: np.ndarray
    offset: np.ndarray
    pos: object
    objects: bool


class Wired:
    """One component's ports and where they read and write the signals.

    ``out``: an :class:`Output` per declared type; ``inp``: an :class:`Input` per type of the
    wired inputs (an FMI 3.0 array input wired element by element keeps its other elements'
    bound or start values); ``real_outs``: the Real output ports in the divergence watch's order.
    """

    def __init__(self, inst, system, name, slots, str_slots, observed=(), driven=()):
        fmu = inst.fmu_model
        self.inst = inst
        self.out = []      # (Port, destination slots): the outputs, and the other variables recorded
        read = [v for v in fmu.variables if v.causality == "output" or v.name in observed]
        for typ in ("Real", "Integer", "Enumeration", "Boolean", "String", "Binary"):
            for ftype in dict.fromkeys(v.fmi_type for v in read if v.type == typ):
                variables = [v for v in read if v.type == typ and v.fmi_type == ftype]
                table = str_slots if column_kind(variables[0]) in OBJECT_KINDS else slots
                self.out.append(Output(inst.port(typ, variables),
                                       np.array([table[name, v.name] for v in variables], dtype=int)))
        # Real outputs as the divergence watch (and the compiled kernel) checks them: Float64 first
        self.real_outs = sorted((p for p, _ in self.out if p.type == "Real"), key=lambda p: p.fmi_type == "Float32")
        self.inp = []      # (Port, source slots, factor, offset, pos, objects)
        bound = system.components[name].parameters
        by_type, loose = {}, {}
        for v in fmu.inputs:
            w = system.wire_into(name, v.name)
            if v.name in driven:
                continue
            if w is None:
                if v.name not in bound:
                    loose.setdefault(array_name(v), []).append(v)
                continue
            objects = column_kind(w.output) in OBJECT_KINDS
            table = str_slots if objects else slots
            by_type.setdefault((v.type, v.fmi_type, objects), []).append(
                (v, table[w.start, w.output.name], w.factor, w.offset))
        sizes = {}
        for v in fmu.inputs:
            sizes[array_name(v)] = sizes.get(array_name(v), 0) + 1
        for var, elements in loose.items():  # one warning per input (an array: per array)
            starts = " ".join(str(v.start) for v in elements)
            whole = len(elements) == sizes[var] and (elements[0].array or len(elements) > 1)
            if whole or len(elements) == 1:
                what = f"input {name}.{var if whole else elements[0].name}"
                what += f" ({len(elements)} element{'s' * (len(elements) > 1)})" if whole else ""
                what += f" is not connected; it keeps its start value{'s' * (len(elements) > 1)}"
            else:  # some elements of an array are wired, these are not
                what = "inputs " + ", ".join(f"{name}.{v.name}" for v in elements)
                what += " are not connected; they keep their start values"
            warn(f"{what} {starts}")
        for (typ, _, objects), items in by_type.items():
            wired = {i[0].name for i in items}
            arrays = {i[0].vr for i in items if i[0].shape}
            fill = [(v, inst.typed_value(v, bound.get(v.name, v.start if v.start is not None else 0)))
                    for v in fmu.inputs if v.vr in arrays and v.name not in wired]
            port = inst.port(typ, [i[0] for i in items], fill)
            self.inp.append(Input(port, np.array([i[1] for i in items], dtype=int), np.array([i[2] for i in items]),
                                  np.array([i[3] for i in items]), port.pos, objects))


    def set_inputs(self, sig, strings, zero=False):
        """Set the wired inputs from the signals and write them to the instance.

        Parameters
        ----------
        sig : numpy.ndarray
            The numeric signals.
        strings : list
            The object signals.
        zero : bool, optional
            Set 0 / false / empty instead (the first step under zero_first_inputs).
        """
        for port, src, fac, off, pos, objects in self.inp:
            at = slice(None) if pos is None else pos
            if objects:
                if zero:
                    new = [ZERO[port.type]] * len(src)
                else:
                    new = [strings[i] for i in src]
                    if port.type == "Real":  # a 64-bit integer into a Real input
                        new = [float(v) * f + o for v, f, o in zip(new, fac, off)]
                if pos is None:
                    port.values[:] = new
                else:
                    for i, value in zip(pos, new):
                        port.values[i] = value
            elif zero:
                port.values[at] = 0
            elif port.type == "Real":
                port.values[at] = sig[src] * fac + off
            else:
                port.values[at] = sig[src]
            self.inst.write(port)

    def fetch(self):
        """Read the outputs from the instance into their ports (not yet visible to the others)."""
        for port, _ in self.out:
            self.inst.read(port)

    def publish(self, sig, strings):
        """Make the ports' values the signals.

        Parameters
        ----------
        sig : numpy.ndarray
            The numeric signals, written in place.
        strings : list
            The object signals, written in place.
        """
        for port, dst in self.out:
            values = port.values if port.pos is None else [port.values[i] for i in port.pos]
            if isinstance(port.values, list):  # String, Binary
                for i, s in zip(dst, values):
                    strings[i] = s
            elif port.fmi_type in ("Int64", "UInt64"):
                for i, value in zip(dst, np.asarray(values).tolist()):
                    strings[i] = value
            else:
                sig[dst] = values


def observed(system, patterns):
    """{component: names of the variables other than outputs that ``patterns`` (globs on
    ``component.variable``) select to be recorded}; SSPError for a pattern that selects nothing."""
    observed = {}
    for pattern in patterns or ():
        found = False
        for name, comp in system.components.items():
            for v in comp.fmu.variables:
                if v.type not in NUMERIC + ("String", "Binary") or v.causality == "independent":
                    continue
                if selects(pattern, name, v, len(system.components) == 1):
                    found = True
                    if v.causality != "output":
                        observed.setdefault(name, {})[v.name] = None
        if not found:
            raise SSPError(f"--record {pattern!r} selects no variable (patterns are globs on component.variable)")
    return {n: list(v) for n, v in observed.items()}


def selects(pattern, component, var, single):
    """Whether a --record pattern selects ``component.var`` (an array element also by its array's name)."""
    names = [f"{component}.{var.name}"] + ([f"{component}.{var.array}"] if var.array else [])
    if single:
        names += [var.name] + ([var.array] if var.array else [])
    return any(pattern == n or fnmatchcase(n, pattern) for n in names)



class Wiring:
    """Where the signals of a system live and which of them are recorded.

    Parameters
    ----------
    system : orchestrator.system.System
        The system (its components' FMU models give the variables).
    patterns : sequence of str, optional
        The ``--record`` patterns (globs on ``component.variable``); default: every output.

    Attributes
    ----------
    slots, str_slots : dict
        ``{(component, variable): index}`` into ``sig`` and into ``strings``.
    n_signals, n_strings : int
        The lengths of ``sig`` and ``strings``.
    names, units, types, string_names, string_units, string_kinds : list
        The recorded columns (numeric, then object kinds).
    record, record_strings : numpy.ndarray of intp, list of int or None
        The slots recorded (None: all of them).
    columns : orchestrator.observers.Columns
        What the observers are told is recorded.
    observed : dict
        {component: variables other than outputs that are recorded}.
    """

    def __init__(self, system, patterns=()):
        self.system = system
        self.observed = observed(system, patterns)
        self.names, self.units, self.types, self.string_names, self.string_units = [], [], [], [], []
        self.string_kinds, self.slots, self.str_slots = [], {}, {}
        groups = [(name, self._slots(name, comp.fmu)) for name, comp in system.components.items()]
        self.n_signals, self.n_strings = len(self.names), len(self.string_names)
        self.zero_strings = [ZERO[k] for k in self.string_kinds]
        self._select(groups, patterns)

    def _slots(self, name, fmu):
        """Give every output (and observed variable) of a component its slot; its column fields."""
        fields_ = []
        for v in fmu.variables:
            if v.causality != "output" and v.name not in self.observed.get(name, ()) or v.type == "Clock":
                continue  # a Clock is an event, hosted by orchestrator/clocks.py, not a signal
            key = f"{name}.{v.name}"
            if column_kind(v) in OBJECT_KINDS:
                self.str_slots[name, v.name] = len(self.string_names)
                fields_.append((v.name, column_kind(v), key))
                self.string_kinds.append(column_kind(v))
                self.string_names.append(key)
                self.string_units.append(v.unit)
            else:
                self.slots[name, v.name] = len(self.names)
                fields_.append((v.name, v.type, len(self.names)))
                self.names.append(key)
                self.units.append(v.unit)
                self.types.append(v.type)
        return fields_

    def _select(self, groups, patterns):
        """Keep only the columns the patterns select (all of them without patterns)."""
        self.record = self.record_strings = None
        if patterns:
            single = len(self.system.components) == 1
            keep_groups, num, strs = [], [], []
            for comp, fields_ in groups:
                fmu = self.system.components[comp].fmu
                kept = []
                for vname, typ, key in fields_:
                    if not any(selects(p, comp, fmu.by_name[vname], single) for p in patterns):
                        continue
                    if typ in OBJECT_KINDS:
                        strs.append(self.string_names.index(key))
                        kept.append((vname, typ, key))
                    else:
                        kept.append((vname, typ, len(num)))
                        num.append(key)
                if kept:
                    keep_groups.append((comp, kept))
            self.record, self.record_strings = np.array(num, dtype=np.intp), strs
            self.names = [self.names[i] for i in num]
            self.units = [self.units[i] for i in num]
            self.types = [self.types[i] for i in num]
            self.string_names = [self.string_names[i] for i in strs]
            self.string_units = [self.string_units[i] for i in strs]
            self.string_kinds = [self.string_kinds[i] for i in strs]
            groups = keep_groups
        self.columns = Columns(self.names, self.units, self.types, self.string_names, self.string_units, groups,
                               self.string_kinds)

    def wire(self, instances, driven=None):
        """Each instance's :class:`Wired` ports (warning once per input left unconnected).

        Parameters
        ----------
        instances : dict
            {component: Instance}, opened.
        driven : dict, optional
            {component: [(variable, values)]}: the inputs a table drives (not wired).

        Returns
        -------
        dict
            {component: Wired}.
        """
        driven = driven or {}
        return {n: Wired(inst, self.system, n, self.slots, self.str_slots, self.observed.get(n, ()),
                         {v.name for v, _ in driven.get(n, ())}) for n, inst in instances.items()}


def driven_ports(system, instances, driven):
    """The ports through which a table drives inputs (:mod:`orchestrator.inputs`).

    Parameters
    ----------
    system : orchestrator.system.System
    instances : dict
        {component: Instance}, opened.
    driven : dict
        {component: [(variable, values over the table's times)]}.

    Returns
    -------
    dict
        {component: [(Port, table (n_vars, n_times), discrete)]}, one port per kind of input.
    """
    out = {}
    for name, pairs in driven.items():
        inst, bound = instances[name], system.components[name].parameters
        for key in dict.fromkeys((v.type, v.fmi_type, inputs.continuous(v)) for v, _ in pairs):
            group = [(v, values) for v, values in pairs if (v.type, v.fmi_type, inputs.continuous(v)) == key]
            names = {v.name for v, _ in group}
            arrays = {v.vr for v, _ in group if v.shape}
            fill = [(v, inst.typed_value(v, bound.get(v.name, v.start if v.start is not None else 0)))
                    for v in inst.fmu_model.inputs if v.vr in arrays and v.name not in names]
            port = inst.port(key[0], [v for v, _ in group], fill)
            out.setdefault(name, []).append((port, np.array([vals for _, vals in group]), not key[2]))
    return out


class Driven:
    """The inputs a table drives (:mod:`orchestrator.inputs`), set as FMPy sets them.

    Parameters
    ----------
    system : orchestrator.system.System
    instances : dict
        {component: Instance}, opened.
    driven : dict
        {component: [(variable, values over the table's times)]}.
    times : numpy.ndarray or None
        The table's times [s].
    """

    def __init__(self, system, instances, driven, times):
        self.instances, self.times = instances, times
        self.ports = driven_ports(system, instances, driven)

    def __bool__(self):
        return bool(self.ports)

    def set(self, name, t, after_event=True):
        """Set a component's driven inputs to their values at ``t`` and write them.

        Parameters
        ----------
        name : str
            The component.
        t : float
            The time [s].
        after_event : bool, optional
            At a sample time, take the value after the event there (False: before it, as at
            the start of initialisation).
        """
        for port, table, discrete in self.ports.get(name, ()):
            value = inputs.value_at(t, self.times, table, discrete, after_event=after_event)
            port.values[slice(None) if port.pos is None else port.pos] = value
            self.instances[name].write(port)
