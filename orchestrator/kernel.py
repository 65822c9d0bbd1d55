"""Builds the compiled stepping kernel (``orchestrator._kernel``) from plain arrays.

The kernel runs whole chunks of fixed-step macro steps in C, calling the FMUs' FMI 2.0 function
pointers directly, and returns to Python per chunk or on a fault or an FMU-requested end. The
Python master is the reference implementation of the same contract; both give bit-identical
results (the C file is compiled with ``-ffp-contract=off``).

Contract
--------
``sig`` is one float64 buffer holding every output of every component (Integer / Enumeration /
Boolean stored as doubles, Boolean as 0/1), shared with Python and updated in place. Macro step
k runs from t_k = start + k*h (never accumulated) to t_{k+1}; component c with rate N_c is
*active* when k % N_c == 0 (it steps N_c*h from t_k) and *completes* when (k+1) % N_c == 0 (its
pending outputs reach ``sig``).

Inputs: Real ``value = sig[src]*factor + offset``; Integer ``(fmi2Integer) sig[src]`` (C
truncation toward zero); Boolean ``sig[src] != 0``. With ``zero_first_inputs`` the inputs of
the run's first step (k == 0) are 0 / false instead.

* Jacobi: for c in order, if active: set its inputs. Then for c in order, if active:
  fmi2DoStep(t_k, N_c*h, fmi2True), get its outputs into its pending buffer. Then for c in
  order, if completes: check and publish pending_c into sig.
* Gauss-Seidel: for c in order: if active: set inputs, doStep, get outputs into pending_c; if
  completes: check and publish pending_c into sig.

Check on publish: every Real output v must satisfy ``fabs(v) <= limit`` (NaN fails), else the
run stops with DIVERGED. Any FMI status > fmi2Warning stops it with FMI_ERROR. fmi2Discard from
fmi2DoStep followed by fmi2GetBooleanStatus(fmi2Terminated) returning fmi2OK and true stops it
with TERMINATED (unless the FMU logged an error during that doStep, see
``Component.error_count``): the run ends at t_k. On every stop, ``sig`` is put back to its values at t_k
(nothing of the stopped macro step is published, also in Gauss-Seidel) and the components after
the stopping one do not step. After each completed macro step k -> k+1 a row (t_{k+1},
sig[record]) is written when (k+1) % record_every == 0 or k+1 == k_stop.

API
---
``K = build(sig, components, order, master, start, h, limit, zero_first_inputs, record)``
``K.run(k0, k_end, k_stop, record_every, times_out, rows_out)`` steps k = k0 .. k_end-1 and
returns ``(code, k_reached, n_rows, comp, detail)``:

* ``times_out`` float64 (n,), ``rows_out`` float64 (n, len(record)), C-contiguous, written from
  row 0; ``n`` must hold every row of the call (ValueError otherwise);
* ``code``: OK (k_reached == k_end), TERMINATED, DIVERGED or FMI_ERROR; on a stop
  ``k_reached`` is the macro step that stopped (sig holds t_{k_reached}; its row is not
  written: on TERMINATED the caller appends it, as the run's last row, when it is not there);
* ``comp``: index into ``components`` (-1 when OK); ``detail``: None (OK); t_k (TERMINATED);
  ``(output_index, value, t_{k+1})`` (DIVERGED; output_index among the component's Real
  outputs); ``(function_name, status, t_k)`` (FMI_ERROR, e.g. ``("fmi2DoStep", 3, 0.25)``).

Multi-rate pending values live in the kernel object between calls (a component active at k
with N_c > 1 publishes at k + N_c - 1, possibly in a later call), so a snapshot taken between
those steps does not hold them. The kernel keeps ``sig`` alive but not the FMUs: their
instances must outlive it. It releases the GIL while stepping (a Python FMU takes it back for
each call; another thread, e.g. a campaign's timeout watchdog, can run while a native FMU
computes or hangs); one kernel object is not to be run from two threads at once.
"""
from __future__ import annotations

import ctypes
from dataclasses import dataclass

import numpy as np

try:
    from orchestrator import _kernel
    UNAVAILABLE = None
except ImportError as err:  # built without a C compiler: dobsim uses its Python kernel
    _kernel = None
    UNAVAILABLE = (f"the compiled kernel is not built ({err}); using the Python kernel "
                   "(reinstall dobsim on a machine with a C compiler for the faster one)")

OK, TERMINATED, DIVERGED, FMI_ERROR = 0, 1, 2, 3
CODES = {OK: "ok", TERMINATED: "terminated", DIVERGED: "diverged", FMI_ERROR: "fmi error"}
FUNCTIONS = ("fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2GetReal", "fmi2GetInteger",
             "fmi2GetBoolean", "fmi2DoStep", "fmi2GetBooleanStatus")
MASTERS = ("jacobi", "gauss-seidel")


def function_addresses(dll):
    """Addresses of the eight FMI 2.0 functions the kernel calls, from a ctypes library.

    fmi2GetBooleanStatus may be missing (address 0): fmi2Discard from its doStep is a fault.

    Parameters
    ----------
    dll : ctypes.CDLL
        The FMU's loaded shared library.

    Returns
    -------
    tuple of int
        One address per name of ``FUNCTIONS``, in that order (0: not exported).
    """
    out = []
    for name in FUNCTIONS:
        fn = getattr(dll, name, None)
        out.append(0 if fn is None else ctypes.cast(fn, ctypes.c_void_p).value)
    return tuple(out)


def _vr(values):
    return np.ascontiguousarray(values, dtype=np.uint32)


def _idx(values):
    return np.ascontiguousarray(values, dtype=np.int64)


def _real(values):
    return np.ascontiguousarray(values, dtype=np.float64)


@dataclass
class Component:
    """One FMU instance as the kernel sees it.

    component: the fmi2Component handle (int); functions: ``function_addresses(dll)``; rate:
    N >= 1. ``real_in = (vr, src, factor, offset)``; ``integer_in``, ``boolean_in`` =
    ``(vr, src)``; ``*_out = (vr, dst)``; vr: value references, src/dst: indices into sig.
    error_count: address of an int64 that the host's FMI logger increments on every message of
    status >= fmi2Error (``ctypes.addressof(c_int64)``), or 0: an fmi2Discard from doStep during
    which it grew is a fault, not an FMU-requested end.
    """
    component: int
    functions: tuple
    rate: int = 1
    real_in: tuple = ((), (), (), ())
    integer_in: tuple = ((), ())
    boolean_in: tuple = ((), ())
    real_out: tuple = ((), ())
    integer_out: tuple = ((), ())
    boolean_out: tuple = ((), ())
    error_count: int = 0

    def as_tuple(self):
        """The component in the form the extension takes: plain ints and contiguous arrays.

        Returns
        -------
        tuple
            component, functions, rate, then the ``vr`` (uint32), index (int64) and factor/offset
            (float64) arrays of the ports in field order, and error_count.
        """
        vr, src, fac, off = self.real_in
        return (int(self.component), tuple(int(a or 0) for a in self.functions), int(self.rate),
                _vr(vr), _idx(src), _real(fac), _real(off),
                _vr(self.integer_in[0]), _idx(self.integer_in[1]),
                _vr(self.boolean_in[0]), _idx(self.boolean_in[1]),
                _vr(self.real_out[0]), _idx(self.real_out[1]),
                _vr(self.integer_out[0]), _idx(self.integer_out[1]),
                _vr(self.boolean_out[0]), _idx(self.boolean_out[1]), int(self.error_count))


def build(sig, components, order, master, start, h, limit, zero_first_inputs, record):
    """The compiled kernel over ``components`` (list of :class:`Component`).

    Parameters
    ----------
    sig : numpy.ndarray, float64, shape (n_signals,)
        The signal buffer, kept and updated in place (must stay alive and unresized).
    components : list of Component
        The FMU instances, as :func:`components_of` makes them.
    order : sequence of int
        Component indices in master order (Gauss-Seidel: dependency order).
    master : {"jacobi", "gauss-seidel"}
    start, h : float
        Start time [s] and macro step [s]; t_k = start + k*h.
    limit : float
        Divergence limit on every Real output (|v| <= limit).
    zero_first_inputs : bool
        Inputs of step k == 0 are 0 / false (FMPy's convention).
    record : sequence of int
        Indices of sig written to each row.

    Returns
    -------
    Kernel
        The extension's kernel object (its ``run`` steps a chunk of macro steps).

    Raises
    ------
    ImportError
        The extension was not built (the message is :data:`UNAVAILABLE`).
    ValueError
        An unknown master, or an order naming a component twice.
    TypeError
        ``sig`` is not a C-contiguous float64 array.
    """
    if _kernel is None:
        raise ImportError(UNAVAILABLE)
    if master not in MASTERS:
        raise ValueError(f"master must be one of {MASTERS}, got {master!r}")
    if not isinstance(sig, np.ndarray) or sig.dtype != np.float64 or not sig.flags.c_contiguous:
        raise TypeError("sig must be a C-contiguous float64 numpy array")
    if len(set(order)) != len(order):
        raise ValueError(f"order names a component twice: {list(order)}")
    return _kernel.Kernel(sig, [c.as_tuple() for c in components], _idx(order), master == "jacobi",
                          float(start), float(h), float(limit), bool(zero_first_inputs), _idx(record))


FIELD = {"Real": "real", "Integer": "integer", "Enumeration": "integer", "Boolean": "boolean"}


def components_of(ex, rates=None, out_vr=None):
    """The kernel's :class:`Component` list and order for an :class:`~orchestrator.execution.Execution`
    whose instances are instantiated.

    rates overrides the Execution's rates; out_vr {name: [vr, ...]} replaces a component's Real
    output value references (tests use it to provoke an FMU error).

    Parameters
    ----------
    ex : orchestrator.execution.Execution
        The execution, its instances instantiated.
    rates : dict, optional
        ``{component: N}`` instead of the algorithm's rates.
    out_vr : dict, optional
        ``{component: [vr, ...]}`` replacing its Real output value references.

    Returns
    -------
    (list of Component, list of int)
        The components in the execution's instance order, and the master order as their indices.

    Raises
    ------
    ValueError
        A String port: the kernel carries numbers only.
    """
    names = list(ex.instances)
    comps = []
    for name in names:
        w, inst = ex.wired[name], ex.instances[name]
        ports = {}
        for port, src, fac, off, _ in w.inp:
            kind = FIELD.get(port.type)
            if kind is None:
                raise ValueError(f"{name}: {port.type} inputs are not carried by the kernel")
            vr, s, f, o = ports.setdefault(kind + "_in", ([], [], [], []))
            vr += [v.vr for v in port.variables]
            s += list(src)
            f += list(fac)
            o += list(off)
        for port, dst in w.out:
            kind = FIELD.get(port.type)
            if kind is None:
                raise ValueError(f"{name}: {port.type} outputs are not carried by the kernel")
            vr, d = ports.setdefault(kind + "_out", ([], []))
            vr += [v.vr for v in port.variables]
            d += list(dst)
        if out_vr and name in out_vr:
            ports["real_out"] = (list(out_vr[name]), ports["real_out"][1])
        comps.append(Component(
            inst.c, function_addresses(inst.slave.dll), (rates or ex.algorithm.rates).get(name, 1),
            error_count=ctypes.addressof(inst.errors_logged),
            **{k: v if k == "real_in" else v[:2] for k, v in ports.items()}))
    return comps, [names.index(n) for n in ex.order]


def unsupported(ex):
    """Why the kernel cannot step this Execution (None when it can).

    Parameters
    ----------
    ex : orchestrator.execution.Execution

    Returns
    -------
    str or None
        A one-line note naming the component.
    """
    fmi3 = [n for n, inst in ex.instances.items() if inst.fmi3]
    if fmi3:
        return f"FMI 3.0 components ({', '.join(fmi3)}) are stepped by the Python kernel"
    return None


def for_execution(ex):
    """The kernel over an Execution with its settings, recording every numeric signal.

    Parameters
    ----------
    ex : orchestrator.execution.Execution
        The execution, its instances instantiated.

    Returns
    -------
    Kernel
        As :func:`build` returns it, over ``ex.sig``.
    """
    s = ex.settings
    comps, order = components_of(ex)
    return build(ex.sig, comps, order, s.master, s.start, s.step, s.divergence_limit,
                 s.zero_first_inputs, np.arange(len(ex.sig)))
