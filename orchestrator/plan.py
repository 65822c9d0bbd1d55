"""The compiled kernel's plan: an Execution's wiring and instances as the plain arrays
``_kernel.c`` consumes (:class:`~orchestrator.kernel.Component` per instance, the master order,
the settings), and whether the kernel can step the Execution at all (:func:`unsupported`).

Only public surfaces are read: the :class:`~orchestrator.wiring.Wired` ports (named
``Input``/``Output`` fields), each instance's :attr:`~orchestrator.fmu.Instance.handle`,
:meth:`~orchestrator.fmu.Instance.addresses` and :attr:`~orchestrator.fmu.Instance.error_counter`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dobsim.orchestrator.kernel import FMI3_TYPES, FUNCTIONS, FUNCTIONS3, TYPED3, WIDE, Component, build

FIELD = {"Real": "real", "Integer": "integer", "Enumeration": "integer", "Boolean": "boolean"}


@dataclass
class Plan:
    """What the kernel is built from: plain ints, floats and arrays.

    Parameters
    ----------
    components : list of orchestrator.kernel.Component
        One per instance, in the Execution's instance order.
    order : list of int
        The master order, as indices into ``components``.
    master : str
    start, h, limit : float
        Start time [s], macro step [s], divergence limit.
    zero_first_inputs : bool
    record : numpy.ndarray of intp
        The signals written to each row.
    irecord : numpy.ndarray of intp, optional
        The Int64 / UInt64 signals (slots of ``Execution.strings``) written to each int64 row.
    """
    components: list
    order: list
    master: str
    start: float
    h: float
    limit: float
    zero_first_inputs: bool
    record: np.ndarray
    irecord: np.ndarray = ()

    def build(self, sig, isig=None):
        """The kernel over ``sig`` (:func:`orchestrator.kernel.build`).

        Parameters
        ----------
        sig : numpy.ndarray
            The Execution's signal vector.
        isig : numpy.ndarray, optional
            Its int64 signals (:attr:`Wide.isig`).

        Returns
        -------
        Kernel
        """
        return build(sig, self.components, self.order, self.master, self.start, self.h, self.limit,
                     self.zero_first_inputs, self.record, isig, self.irecord)


class Wide:
    """The compiled kernel's int64 signal vector: the Int64 / UInt64 slots of
    ``Execution.strings`` (exact Python ints there), a UInt64 stored bit for bit.

    Parameters
    ----------
    ex : orchestrator.execution.Execution
        The execution (wired); in a compiled run every slot of its ``strings`` is an Int64 /
        UInt64 one (String and Binary keep the Python loop).
    """

    def __init__(self, ex):
        n = len(ex.strings)
        self.isig = np.zeros(n, dtype=np.int64)
        self.unsigned = np.zeros(n, dtype=bool)  # the slots a UInt64 output writes
        for w in ex.wired.values():
            for o in w.out:
                if o.port.fmi_type == "UInt64":
                    self.unsigned[o.dst] = True
        self.record = np.arange(n) if ex.record_strings is None else np.asarray(ex.record_strings, dtype=np.intp)
        self.ucols = np.flatnonzero(self.unsigned[self.record])

    def load(self, strings):
        """Set ``isig`` from the Python ints of ``strings``.

        Parameters
        ----------
        strings : list of int
        """
        self.isig[:] = [v - (1 << 64) if v >= 1 << 63 else v for v in strings]

    def store(self, strings):
        """Write ``isig`` back into ``strings`` as Python ints (in place).

        Parameters
        ----------
        strings : list of int
        """
        signed, unsigned = self.isig.tolist(), self.isig.view(np.uint64).tolist()
        strings[:] = [u if f else s for s, u, f in zip(signed, unsigned, self.unsigned.tolist())]

    def rows(self, irows):
        """The recorded object columns of int64 rows, as ``Delivery.keep`` keeps them.

        Parameters
        ----------
        irows : numpy.ndarray of int64, shape (n, len(record))

        Returns
        -------
        list of list of int
            One list per row.
        """
        out = irows.tolist()
        if len(self.ucols) and len(out):
            for row, urow in zip(out, irows.view(np.uint64)[:, self.ucols].tolist()):
                for j, u in zip(self.ucols.tolist(), urow):
                    row[j] = u
        return out


def _port3(port, src, fac=None, off=None):
    """An FMI 3.0 port as a Component field: one value reference per array, and for an input
    whose buffer is not its variables in order, (pos, the buffer's current values)."""
    vr = list(port.vr)
    if fac is None:
        return vr, list(src)
    layout = () if port.pos is None else (list(port.pos), np.asarray(port.values, dtype=np.float64))
    return (vr, list(src), list(fac), list(off), *layout) if port.type == "Real" else (vr, list(src), *layout)


def _typed(inst, port, input_, fields):
    """A Component ``typed`` entry: an FMI 3.0 port of a :data:`~orchestrator.kernel.TYPED3` type."""
    name = f"fmi3{'Set' if input_ else 'Get'}{'Int64' if port.fmi_type == 'Enumeration' else port.fmi_type}"
    address = inst.addresses((name,))[0]
    if not address:
        raise ValueError(f"component {inst.name!r}: its library does not export {name}")
    kind = {"Real": 0, "Integer": 1, "Enumeration": 1, "Boolean": 2}[port.type]
    return input_, kind, TYPED3[port.fmi_type], address, name, fields


def component(inst, wired, rate):
    """One instance as the kernel sees it.

    Parameters
    ----------
    inst : orchestrator.fmu.Instance
        The instance, instantiated.
    wired : orchestrator.wiring.Wired
        Its ports.
    rate : int
        It steps every ``rate``-th macro step.

    Returns
    -------
    orchestrator.kernel.Component
    """
    ports, typed = {}, []
    for i in wired.inp:
        kind = FIELD[i.port.type] + "_in"
        if inst.fmi3 and i.port.fmi_type in TYPED3:
            typed.append(_typed(inst, i.port, True, _port3(i.port, i.src, i.factor, i.offset)))
        elif inst.fmi3:
            ports[kind] = _port3(i.port, i.src, i.factor, i.offset)
        else:
            vr, s, f, o = ports.setdefault(kind, ([], [], [], []))
            vr += [v.vr for v in i.port.variables]
            s += list(i.src)
            f += list(i.factor)
            o += list(i.offset)
    # typed Real outputs in the divergence watch's order (after the Float64 port)
    for out in sorted(wired.out, key=lambda o: o.port.type != "Real"):
        kind = FIELD[out.port.type] + "_out"
        if inst.fmi3 and out.port.fmi_type in TYPED3:
            typed.append(_typed(inst, out.port, False, _port3(out.port, out.dst)))
        elif inst.fmi3:
            ports[kind] = _port3(out.port, out.dst)
        else:
            vr, d = ports.setdefault(kind, ([], []))
            vr += [v.vr for v in out.port.variables]
            d += list(out.dst)
    functions = inst.addresses(FUNCTIONS3 if inst.fmi3 else FUNCTIONS)
    if getattr(inst, "interface", "cs") == "me":  # Model Exchange: its doStep is the compiled ME step
        functions = inst.kernel_functions(functions, bool(wired.inp))
    return Component(inst.handle, functions, rate,
                     error_count=inst.error_counter, fmi3=inst.fmi3, typed=tuple(typed),
                     **{k: v if k == "real_in" or inst.fmi3 else v[:2] for k, v in ports.items()})


def components_of(ex):
    """The kernel's :class:`~orchestrator.kernel.Component` list and order for an
    :class:`~orchestrator.execution.Execution` whose instances are instantiated.

    Parameters
    ----------
    ex : orchestrator.execution.Execution
        The execution, its instances instantiated (and initialised: an FMI 3.0 input buffer's
        elements not wired are taken as they are now).

    Returns
    -------
    (list of Component, list of int)
        The components in the execution's instance order, and the master order as their indices.

    Raises
    ------
    ValueError
        A port the kernel does not carry (see :func:`unsupported`).
    """
    why = unsupported(ex)
    if why:
        raise ValueError(why)
    names = list(ex.instances)
    comps = [component(ex.instances[n], ex.wired[n], ex.algorithm.rates.get(n, 1)) for n in names]
    return comps, [names.index(n) for n in ex.order]


def unsupported(ex):
    """Why the kernel cannot step this Execution (None when it can): a signal of a type it
    does not carry (String, Binary; an FMI 3.0 Int64 / UInt64 input fed by another type, or
    wired in part of an array), an FMI 3.0 FMU that uses Event Mode or may return early, or a Model Exchange component whose
    step is not compiled.

    Parameters
    ----------
    ex : orchestrator.execution.Execution

    Returns
    -------
    str or None
        A one-line note naming the component, the type and a variable.
    """
    unsigned = {}  # the strings slots of the Int64 / UInt64 outputs: their type
    for w in ex.wired.values():
        for o in w.out:
            unsigned.update((int(d), o.port.fmi_type) for d in o.dst)
    for name, w in ex.wired.items():
        inst = ex.instances[name]
        for i in w.inp:  # the kernel sets an Int64 / UInt64 input from isig slots of its own type only
            wide = inst.fmi3 and i.port.fmi_type in WIDE
            if (wide or i.objects) and i.port.type not in ("String", "Binary") and (i.pos is not None or not i.objects or not wide
                                        or any(unsigned.get(int(s)) != i.port.fmi_type for s in i.src)):
                return (f"component {name!r}: FMI 3.0 {i.port.fmi_type} input {i.port.variables[0].name} "
                        "fed by another type or wired in part of its array is set by the Python kernel only")
        if getattr(inst, "interface", "cs") == "me":  # its compiled step (orchestrator/me.py)
            why = inst.kernel_unsupported()
            if why:
                return f"component {name!r}: {why}"
        for flag, what in (("event_mode", "Event Mode (hasEventMode)"), ("early_return_allowed", "early return from fmi3DoStep")):
            if getattr(inst, flag, False):
                return f"component {name!r}: {what} is hosted by the Python kernel only"
        for port in [i.port for i in w.inp] + [o.port for o in w.out]:
            if port.type in ("String", "Binary"):
                return (f"component {name!r}: {port.type} signals ({port.variables[0].name}) are carried by the "
                        "Python kernel only")
            if inst.fmi3 and FMI3_TYPES.get(port.type) != port.fmi_type and port.fmi_type not in TYPED3:
                return (f"component {name!r}: FMI 3.0 {port.fmi_type} signals ({port.variables[0].name}) "
                        "are carried by the Python kernel only")
        if inst.fmi3 and any(o.port.pos is not None for o in w.out):  # the kernel gets outputs as whole arrays
            return f"component {name!r}: outputs that are not whole arrays in order are stepped by the Python kernel"
    return None


def plan_of(ex, record=None, irecord=()):
    """The :class:`Plan` of an Execution with its settings.

    Parameters
    ----------
    ex : orchestrator.execution.Execution
        The execution, its instances instantiated.
    record : sequence of int, optional
        The signals recorded, as indices into ``ex.sig`` (default: all).
    irecord : sequence of int, optional
        The Int64 / UInt64 signals recorded, as indices into ``ex.strings`` (default: none).

    Returns
    -------
    Plan
    """
    s = ex.settings
    comps, order = components_of(ex)
    return Plan(comps, order, s.master, s.start, s.step, s.divergence_limit, s.zero_first_inputs,
                np.arange(len(ex.sig)) if record is None else record, irecord)


def for_execution(ex, record=None, wide=None):
    """The kernel over an Execution with its settings, recording every numeric signal (or those
    named by ``record``).

    Parameters
    ----------
    ex : orchestrator.execution.Execution
        The execution, its instances instantiated.
    record : sequence of int, optional
        The signals recorded, as indices into ``ex.sig`` (default: all).
    wide : Wide, optional
        The int64 signals (Int64 / UInt64) and the recorded ones; default: none recorded, over a
        :class:`Wide` of ``ex`` loaded from ``ex.strings``.

    Returns
    -------
    Kernel
        As :func:`orchestrator.kernel.build` returns it, over ``ex.sig``.
    """
    p = plan_of(ex, record, () if wide is None else wide.record)  # raises first on what the kernel cannot carry
    if wide is None:
        wide = Wide(ex)
        wide.load(ex.strings)
    return p.build(ex.sig, wide.isig)
