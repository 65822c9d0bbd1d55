"""Builds the compiled stepping kernel (``orchestrator._kernel``) from plain arrays.

The kernel runs whole chunks of fixed-step macro steps in C, calling the FMUs' FMI 2.0 or FMI 3.0
function pointers directly, and returns to Python per chunk or on a fault or an FMU-requested end. The
Python master (orchestrator/algorithms.py through ``Execution.step``) is the reference
implementation of the same contract, and tests/test_kernel.py holds the kernel to it: both give
bit-identical results (the C file is compiled with ``-ffp-contract=off``).

Contract
--------
``sig`` is one float64 buffer holding every output of every component (Integer / Enumeration /
Boolean stored as doubles, Boolean as 0/1), shared with Python and updated in place. Macro step
k runs from t_k = start + k*h (never accumulated) to t_{k+1}; component c with rate N_c is
*active* when k % N_c == 0 (it steps N_c*h from t_k) and *completes* when (k+1) % N_c == 0 (its
pending outputs reach ``sig``).

Inputs: Real ``value = sig[src]*factor + offset``; Integer ``(fmi2Integer) sig[src]`` (C
truncation toward zero; FMI 3.0 Int32 alike); Boolean ``sig[src] != 0``. With
``zero_first_inputs`` the inputs of the run's first step (k == 0) are 0 / false instead.
Outputs reach sig as doubles: Integer exactly, Boolean as 1.0 (nonzero) / 0.0.

FMI versions: each component is FMI 2.0 (fmi2SetReal/Integer/Boolean, fmi2GetReal/Integer/
Boolean, fmi2DoStep) or FMI 3.0 (fmi3SetFloat64/Int32/Boolean, fmi3GetFloat64/Int32/Boolean,
fmi3DoStep; fmi3Boolean is a C bool). FMI 3.0 gets and sets whole arrays under one value
reference each: an input port's value buffer holds every element of its arrays, input i goes
to buffer position ``pos[i]``, and the positions no input writes keep their initial values
(the bound or start values of elements not wired) for the whole run; outputs are whole arrays
in order. The other FMI 3.0 numeric types (Float32, Int8, UInt8, Int16, UInt16, UInt32, and
Enumeration through fmi3Get/SetInt64) travel in typed ports, converted to and from the doubles
of sig as numpy converts them (a Float32 output is watched for divergence after the Float64
ones). Int64 and UInt64 (a double cannot hold them exactly) are carried exactly in a second,
int64 signal vector ``isig`` (a UInt64 stored bit for bit), through fmi3Get/SetInt64 and
fmi3Get/SetUInt64 typed ports: an output publishes its values into ``isig``, an input is set from
``isig`` slots of the same type (as the Python loop's exact ints of ``Execution.strings``; other
pairings, and Int64 arrays an input wires only in part, keep the Python loop), and the rows
record ``isig[irecord]`` into ``irows_out``. String and Binary are not carried:
:func:`orchestrator.plan.unsupported` names them and the Python loop runs the system.

* Jacobi: for c in order, if active: set its inputs. Then for c in order, if active:
  doStep(t_k, N_c*h) (noSetFMUStatePriorToCurrentPoint true), get its outputs into its pending
  buffer. Then for c in order, if completes: check and publish pending_c into sig.
* Gauss-Seidel: for c in order: if active: set inputs, doStep, get outputs into pending_c; if
  completes: check and publish pending_c into sig.

Check on publish: every Real output v must satisfy ``fabs(v) <= limit`` (NaN fails), else the
run stops with DIVERGED. Any FMI status > Warning stops it with FMI_ERROR. An FMU-requested end
is TERMINATED unless the FMU logged an error during that doStep (see ``Component.error_count``;
then it is FMI_ERROR), in two kinds:

* the step not done, the run ends at t_k: FMI 2.0 fmi2Discard from fmi2DoStep followed by
  fmi2GetBooleanStatus(fmi2Terminated) returning fmi2OK and true; FMI 3.0 fmi3Discard with
  terminateSimulation true;
* the step done, the run ends at t_{k+1}: FMI 3.0 fmi3OK / fmi3Warning with terminateSimulation
  true. The macro step is finished by every component and published, its row written as any
  other (when due), then the run stops (``k_reached`` = k + 1, detail: t_k + N_c h).

An FMI 3.0 earlyReturn with a status <= fmi3Warning stops it with EARLY_RETURN (dobsim steps a
fixed grid; its instances do not allow early return). On every other stop, ``sig`` is put
back to its values at t_k (nothing of the stopped macro step is published, also in
Gauss-Seidel) and the components after the stopping one do not step (``isig`` alike). After each completed
macro step k -> k+1 a row (t_{k+1}, sig[record]) is written when (k+1) % record_every == 0 or
k+1 == k_stop.

API
---
``K = build(sig, components, order, master, start, h, limit, zero_first_inputs, record[, isig, irecord])``
``K.run(k0, k_end, k_stop, record_every, times_out, rows_out[, progress[, irows_out]])`` steps k = k0 .. k_end-1 and
returns ``(code, k_reached, n_rows, comp, detail)``:

* ``progress`` (optional) float64 (4,): written while stepping for a watchdog thread:
  ``[calls, comp, t, rows]``, ``calls`` incremented before and after each doStep (odd: a doStep
  of component ``comp`` at ``t`` has not returned), ``rows`` the rows written so far;

* ``times_out`` float64 (n,), ``rows_out`` float64 (n, len(record)), C-contiguous, written from
  row 0; ``n`` must hold every row of the call (ValueError otherwise); ``irows_out`` int64
  (n, len(irecord)), needed when ``irecord`` is not empty, gets the rows' ``isig[irecord]``;
* ``code``: OK (k_reached == k_end), TERMINATED, DIVERGED, FMI_ERROR or EARLY_RETURN; on a stop
  ``k_reached`` is the macro step that stopped (sig holds t_{k_reached}; its row is not
  written: on TERMINATED the caller appends it, as the run's last row, when it is not there);
* ``comp``: index into ``components`` (-1 when OK); ``detail``: None (OK); the end time (TERMINATED);
  ``(output_index, value, t_{k+1})`` (DIVERGED; output_index among the component's Real
  outputs); ``(function_name, status, t_k)`` (FMI_ERROR, e.g. ``("fmi2DoStep", 3, 0.25)``,
  ``("fmi3GetFloat64", 4, 0.0)``); ``(t_k, lastSuccessfulTime)`` (EARLY_RETURN).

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
    from dobsim.orchestrator import _kernel
    UNAVAILABLE = None
except ImportError as err:  # built without a C compiler: dobsim uses its Python kernel
    _kernel = None
    UNAVAILABLE = (f"the compiled kernel is not built ({err}); using the Python kernel "
                   "(reinstall dobsim on a machine with a C compiler for the faster one)")

OK, TERMINATED, DIVERGED, FMI_ERROR, EARLY_RETURN = 0, 1, 2, 3, 4
CODES = {OK: "ok", TERMINATED: "terminated", DIVERGED: "diverged", FMI_ERROR: "fmi error",
         EARLY_RETURN: "early return"}
FUNCTIONS = ("fmi2SetReal", "fmi2SetInteger", "fmi2SetBoolean", "fmi2GetReal", "fmi2GetInteger",
             "fmi2GetBoolean", "fmi2DoStep", "fmi2GetBooleanStatus", "fmi2GetRealStatus")
FUNCTIONS3 = ("fmi3SetFloat64", "fmi3SetInt32", "fmi3SetBoolean", "fmi3GetFloat64", "fmi3GetInt32",
              "fmi3GetBoolean", "fmi3DoStep")
FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}  # kind -> its port's FMI 3.0 type
# the other FMI 3.0 numeric types, carried in typed ports (their C type code in _kernel.c); an
# Enumeration's values go through fmi3Get/SetInt64
TYPED3 = {"Float32": 0, "Int8": 1, "UInt8": 2, "Int16": 3, "UInt16": 4, "UInt32": 5, "Enumeration": 6,
          "Int64": 7, "UInt64": 8}
WIDE = ("Int64", "UInt64")  # the typed ports whose signals are slots of isig, not of sig
MASTERS = ("jacobi", "gauss-seidel")


def function_addresses(dll, fmi3=False):
    """Addresses of the FMI functions the kernel calls, from a ctypes library.

    FMI 2.0: the nine of ``FUNCTIONS``; fmi2GetBooleanStatus may be missing (address 0):
    fmi2Discard from its doStep is a fault; so may fmi2GetRealStatus (an FMU-requested end is
    then at the step's start). FMI 3.0: the seven of ``FUNCTIONS3``.

    Parameters
    ----------
    dll : ctypes.CDLL
        The FMU's loaded shared library.
    fmi3 : bool, optional
        The FMU is an FMI 3.0 FMU.

    Returns
    -------
    tuple of int
        One address per name of ``FUNCTIONS`` (``FUNCTIONS3``), in that order (0: not exported).
    """
    out = []
    for name in FUNCTIONS3 if fmi3 else FUNCTIONS:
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

    component: the fmi2Component / fmi3Instance handle (int); functions:
    ``function_addresses(dll, fmi3)``; rate: N >= 1; fmi3: an FMI 3.0 instance.
    ``real_in = (vr, src, factor, offset)``; ``integer_in``, ``boolean_in`` = ``(vr, src)``;
    ``*_out = (vr, dst)``; vr: value references, src/dst: indices into sig (one per signal).
    FMI 3.0: vr has one value reference per array (an array's elements are consecutive signals),
    and an input may end with ``(pos, values)``: ``pos[i]`` is where input i sits in the value
    buffer, ``values`` the buffer's initial contents (every element of its arrays; those no
    input writes keep them). error_count: address of an int64 that the host's FMI logger
    increments on every message of status >= Error (``ctypes.addressof(c_int64)``), or 0: a
    doStep end during which it grew is a fault, not an FMU-requested end. typed: FMI 3.0 ports
    of the other numeric types (:data:`TYPED3`), each ``(input, kind, ctype, function address,
    function name, port)`` with kind 0 Real, 1 Integer, 2 Boolean and port as the fields above
    (Int64 / UInt64 ports: src/dst index ``isig``).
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
    fmi3: bool = False
    typed: tuple = ()

    def as_tuple(self):
        """The component in the form the extension takes: plain ints and contiguous arrays.

        Returns
        -------
        tuple
            component, functions, rate, fmi3, error_count, then per port (real, integer, boolean
            inputs; real, integer, boolean outputs) ``(vr, index, factor, offset, pos, values)``
            as uint32, int64, float64, float64, int64, float64 arrays (empty where unused).
        """
        def port(p, real=False):
            vr, idx = p[0], p[1]
            fac, off = (p[2], p[3]) if real else ((), ())
            pos, values = p[4 if real else 2:] or ((), ())
            return _vr(vr), _idx(idx), _real(fac), _real(off), _idx(pos), _real(values)
        return (int(self.component), tuple(int(a or 0) for a in self.functions), int(self.rate),
                bool(self.fmi3), int(self.error_count), port(self.real_in, True), port(self.integer_in),
                port(self.boolean_in), port(self.real_out), port(self.integer_out), port(self.boolean_out),
                tuple((bool(i), int(k), int(c), int(a), str(n), port(p, k == 0 and i)) for i, k, c, a, n, p in self.typed))


def build(sig, components, order, master, start, h, limit, zero_first_inputs, record, isig=None, irecord=()):
    """The compiled kernel over ``components`` (list of :class:`Component`).

    Parameters
    ----------
    sig : numpy.ndarray, float64, shape (n_signals,)
        The signal buffer, kept and updated in place (must stay alive and unresized).
    components : list of Component
        The FMU instances, as :func:`orchestrator.plan.components_of` makes them.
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
    isig : numpy.ndarray, int64, optional
        The Int64 / UInt64 signals (UInt64 bit for bit), kept and updated in place like ``sig``.
    irecord : sequence of int, optional
        Indices of isig written to each int64 row (``irows_out`` of ``run``).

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
    if isig is not None and (not isinstance(isig, np.ndarray) or isig.dtype != np.int64 or not isig.flags.c_contiguous):
        raise TypeError("isig must be a C-contiguous int64 numpy array")
    if len(set(order)) != len(order):
        raise ValueError(f"order names a component twice: {list(order)}")
    return _kernel.Kernel(sig, [c.as_tuple() for c in components], _idx(order), master == "jacobi",
                          float(start), float(h), float(limit), bool(zero_first_inputs), _idx(record),
                          isig, _idx(irecord))
