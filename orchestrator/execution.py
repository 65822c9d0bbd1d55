"""Running a System: options, instances, signals, initialisation, the stepping loop.

An :class:`Execution` turns a :class:`~orchestrator.system.System` into running FMU instances
(:class:`~dobsim.orchestrator.fmu.Instance2` for FMI 2.0, :class:`~dobsim.orchestrator.fmu.Instance3` for
FMI 3.0, in any mix) wired through one signal vector, and steps it with a
master :mod:`algorithm <orchestrator.algorithms>` while :mod:`observers <orchestrator.observers>`
record. :func:`simulate` is the public entry point.

Signals: every numeric output (Real, Integer, Enumeration, Boolean as 0/1) has one slot in the
float64 vector ``sig``; values a float64 cannot carry exactly (String, Binary, FMI 3.0 Int64 and
UInt64: :data:`~orchestrator.fmumodel.OBJECT_KINDS`) have slots in the list ``strings``, as
Python str, bytes and int. An input fed by a wire gets ``sig[slot] * factor + offset`` (Real),
the integer or boolean value (Integer, Enumeration, Boolean) or the object. An FMI 3.0 array is one slot per element (``q[1]`` ..), as the FMI 2.0
build of the same component has one scalar per element.

Initialisation: parameters (SSD bindings, then .ssv files, then explicit values) are set after
instantiation; in initialization mode, outputs are propagated to inputs in dependency order
until nothing changes (at most n+1 sweeps); after exiting initialization mode every output is read.
"""
from __future__ import annotations

import math
import os
import re
import select
import shutil
import signal
import sys
import tempfile
import threading
import time as _time
import warnings
from dataclasses import dataclass, field, fields, replace
from dataclasses import replace as replace_fields
from pathlib import Path

import numpy as np

from dobsim.orchestrator import inputs
from dobsim.orchestrator.algorithms import ALGORITHMS, GaussSeidel, dependency_order
from dobsim.orchestrator import me
from dobsim.orchestrator.fmu import FMUError, remove_unpacked
from dobsim.orchestrator.fmumodel import OBJECT_KINDS, column_kind
from dobsim.orchestrator.observers import Columns, CsvWriter, McapWriter, Observer, Progress, Recorder, Summary
from dobsim.orchestrator.problems import SSPError, raise_errors
from dobsim.orchestrator.results import Result
from dobsim.orchestrator.system import open_system, read_ssv, with_parameters
from dobsim.errors import Interrupted, OutputError, SimulationError  # noqa: F401 (raised here)

# Each convention is the option group with which dobsim reproduces that tool's run bit for bit
# (README, "Use dobsim's FMUs elsewhere"); explicit options override it.
CONVENTIONS = {
    "dobsim": dict(),
    "libcosim": dict(master="jacobi", unit_rates=True),
    "fmpy": dict(master="jacobi", unit_rates=True, apply_bindings=False, initial_exchange=False,
                 zero_first_inputs=True, extra_step="auto", event_mode=False, early_return=False),
}
# no limit unless the system (dobsim's SSD annotation) or the user asks for one: only a
# non-finite value is a fault, as in FMPy, libcosim and OMSimulator (a pressure in Pa exceeds 1e8)
DEFAULT_DIVERGENCE_LIMIT = math.inf
NUMERIC = ("Real", "Integer", "Enumeration", "Boolean")
_ZERO = {"String": "", "Binary": b"", "Int64": 0, "Integer": 0, "Enumeration": 0, "Boolean": 0, "Real": 0.0}


# signal: the stop requested; wakeup: the socket pair of stop_on_signals, through which a
# watchdog thread hears a signal while the main thread waits in an FMU call that does not return
# (Python runs its signal handlers in the main thread only, between bytecodes)
_STOP = {"signal": None, "wakeup": None}
HUNG_GRACE = 0.5  # [s] a doStep still not returned this long after a stop signal is taken as hung
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def request_stop(signum):
    """Ask the running (or the next) run to stop after the current macro step (safe in a signal
    handler); simulate() forgets the request when it returns.

    Parameters
    ----------
    signum : int
        The signal received (recorded; the run then ends as ``"interrupted"``).
    """
    _STOP["signal"] = signum


def stop_on_signals():
    """Make SIGINT and SIGTERM stop runs of this process (call from the main thread).

    The first signal stops the run after the current macro step (:func:`request_stop`), with
    every row kept and the files finalised; a second acts at once (the default action). While an
    FMU's doStep does not return, a watchdog thread of :meth:`Execution.run` hears the signal
    through a wakeup socket (:func:`signal.set_wakeup_fd`): when the call has still not returned
    :data:`HUNG_GRACE` seconds later (at once on a second signal), it writes the rows computed so
    far, finalises the files, prints ``component X did not return from fmi2DoStep at t=...`` and
    ends the process with status 128 + the signal number (the call cannot be abandoned).
    """
    import socket

    def stop(signum, frame):  # finish the step, keep every row, finalise the files
        request_stop(signum)
        signal.signal(signum, signal.SIG_DFL)  # a second signal acts at once
    for sig in STOP_SIGNALS:
        signal.signal(sig, stop)
    if _STOP["wakeup"] is None:
        r, w = socket.socketpair()
        r.setblocking(False)
        w.setblocking(False)
        signal.set_wakeup_fd(w.fileno(), warn_on_full_buffer=False)
        _STOP["wakeup"] = (r, w)


class _Watchdog(threading.Thread):
    """Watches the doStep calls of a run (``Execution.progress``: calls, component, t; calls odd
    while a doStep has not returned) from another thread; calls ``take_over(signum)`` (None: the
    step timeout) when one exceeds ``limit`` seconds, or has not returned :data:`HUNG_GRACE`
    seconds after a stop signal. ``take_over`` does not return (it ends the process)."""

    def __init__(self, progress, limit, take_over):
        super().__init__(daemon=True, name="dobsim-watchdog")
        self.progress, self.limit, self.take_over = progress, limit, take_over
        self.done = threading.Event()
        self.sock = _STOP["wakeup"][0] if _STOP["wakeup"] is not None else None
        self._signals()  # drop what arrived before this run

    def _signals(self):
        try:
            return [b for b in self.sock.recv(256) if b in STOP_SIGNALS] if self.sock is not None else []
        except (BlockingIOError, InterruptedError):
            return []

    def run(self):
        p, seen, since = self.progress, -1.0, 0.0
        signum = signalled = None
        while not self.done.is_set():
            if self.sock is not None:
                select.select([self.sock], [], [], 0.05)
            else:
                self.done.wait(0.05)
            now, calls = _time.monotonic(), float(p[0])
            if calls != seen:
                seen, since = calls, now
            for b in self._signals():
                if signum is not None:
                    signalled = -math.inf  # a second signal: at once
                else:
                    signalled = now
                signum = b
            if signalled == -math.inf and calls % 2 != 1 and not self.done.is_set():
                # the first one's handler has not run (the main thread is held in native code
                # outside a doStep): the default action, as a second signal has otherwise
                os._exit(128 + signum)
            if self.done.is_set() or calls % 2 != 1:
                continue  # no doStep under way: the loop itself stops at the requested stop
            if signum is not None and now - max(since, signalled) >= HUNG_GRACE:
                self.take_over(signum)  # this doStep began before, or soon after, the signal
            if self.limit is not None and now - since > self.limit:
                self.take_over(None)


@dataclass
class RunOptions:
    """How to run a system. None means: from the convention, else the SSD, else the FMUs.

    Parameters
    ----------
    master : {'jacobi', 'gauss-seidel'}, optional
        Default: the SSD's annotation, else 'gauss-seidel'.
    step : float, optional
        Communication step h [s]. Default: dobsim's SSD annotation, else the FMUs'
        DefaultExperiment stepSize (the smallest, with a warning, when they differ).
    start, stop : float, optional
        [s]. Default: the SSD's DefaultExperiment (start 0).
    rates : dict, optional
        Component -> N: steps every N-th macro step over N h (on top of the SSD's rates).
    order : list of str, optional
        Gauss-Seidel order (default: dependency order).
    divergence_limit : float, optional
        Stop when |output| exceeds it (default: the SSD's annotation, else none). Non-finite
        outputs always stop.
    record_every : int
        Keep every N-th macro step (and the last).
    convention : {'dobsim', 'fmpy', 'libcosim'}
        Option group reproducing another tool (:data:`CONVENTIONS`).
    apply_bindings, initial_exchange, zero_first_inputs, extra_step : bool, optional
        The convention's parts: apply the SSD's parameter bindings; propagate outputs to inputs in
        initialization mode; feed 0 to every input in the first step; take one step past stop
        ('auto': when a loop adding h to the time would, as FMPy's does).
    kernel : {'compiled', 'python'}
        The stepping loop: compiled code calling the FMUs directly (the default; the Python loop
        where the extension is not built or a String signal is wired) or the Python reference
        loop. Results are bit-identical.
    save_state_at : float, optional
        Stop there and put a snapshot of every FMU's state in ``result.snapshot``.
    resume_from : dict, optional
        A snapshot (from ``save_state_at``) of the same system to continue from.
    event_mode, early_return : bool, optional
        FMI 3.0: use Event Mode with FMUs that have it (``hasEventMode``), and let FMUs that may
        return early from fmi3DoStep do so (the step then continues from there); default True,
        False in the fmpy convention (FMPy's defaults).
    input : str, pathlib.Path or numpy structured array, optional
        A table driving unconnected inputs: a CSV file (``time`` then ``component.variable``
        columns; one FMU: ``variable``) or an array as FMPy's ``input=`` takes it. Continuous
        Reals are interpolated linearly, other inputs take the previous sample, as FMPy does
        (:mod:`orchestrator.inputs`).
    record : sequence of str, optional
        What is recorded: glob patterns on ``component.variable`` (one FMU: on ``variable``
        too; an FMI 3.0 array by its name), over outputs, locals, parameters and inputs.
        Default: every output.
    interface : {'me', 'cs'} or dict, optional
        The interface of FMUs that offer both, for every component or as {component: 'me' | 'cs'}
        (over the SSD's ``<dobsim:Interface component="..." use="me"/>`` annotations; default:
        co-simulation when offered, else Model Exchange; :mod:`orchestrator.me`).
    solver : {'cvode', 'euler', 'rk4'}, optional
        The integrator of Model Exchange components (default 'cvode').
    rtol, atol : float, optional
        CVODE's tolerances (default FMPy's: rtol 1e-5, atol rtol times each state's nominal).
    solver_step : float, optional
        The fixed step of Euler and RK4 [s] (default: the communication step).
    step_timeout : float, optional
        Longest wall time of one doStep [s] (default: the SSD's annotation, else no limit). A
        doStep that takes longer is a fault: a watchdog thread writes the rows computed so far,
        finalises the results files, prints ``error: SYSTEM: component X did not return from
        fmi2DoStep at t=... within the step timeout`` and ends the process with status 1 (a call
        that does not return cannot be abandoned; rows kept only in memory are lost).
    """
    master: str | None = None
    step: float | None = None
    start: float | None = None
    stop: float | None = None
    rates: dict = field(default_factory=dict)
    order: list = field(default_factory=list)
    divergence_limit: float | None = None
    record_every: int = 1
    convention: str = "dobsim"
    apply_bindings: bool | None = None
    initial_exchange: bool | None = None
    zero_first_inputs: bool | None = None
    extra_step: object = None
    kernel: str = "compiled"
    save_state_at: float | None = None
    resume_from: dict | None = None
    event_mode: bool | None = None
    early_return: bool | None = None
    input: object = None
    record: tuple = ()
    interface: object = None
    solver: str | None = None
    rtol: float | None = None
    atol: float | None = None
    solver_step: float | None = None
    step_timeout: float | None = None


@dataclass(frozen=True)
class Settings:
    """RunOptions resolved against a system: every value concrete."""
    master: str
    step: float
    start: float
    stop: float
    n_steps: int
    rates: dict
    order: list
    divergence_limit: float
    record_every: int
    convention: str
    apply_bindings: bool
    initial_exchange: bool
    zero_first_inputs: bool
    kernel: str
    step_source: str
    event_mode: bool = True
    early_return: bool = True
    step_timeout: float | None = None


def _positive(name, value, allow_inf=False):
    ok = isinstance(value, (int, float)) and value > 0 and (allow_inf or math.isfinite(value))
    if not ok:
        raise SSPError(f"{name} must be a positive{'' if allow_inf else ', finite'} number, got {value!r}")
    return float(value)


def resolve_options(system, o):
    """Settings for running ``system`` with options ``o`` (SSPError on a bad value).

    Parameters
    ----------
    system : orchestrator.system.System
        The system (its experiment annotation and FMUs give the defaults).
    o : RunOptions
        The options given.

    Returns
    -------
    Settings
        Master, step [s], start and stop [s], number of steps, rates, order and the rest.

    Raises
    ------
    SSPError
        An unknown convention, master or kernel, no step or stop time, a bad step, time range,
        rate, divergence limit, step timeout or ``record_every``.
    """
    if o.convention not in CONVENTIONS:
        raise SSPError(f"convention must be one of {', '.join(CONVENTIONS)}, got {o.convention!r}")
    conv = CONVENTIONS[o.convention]
    exp = system.experiment

    def pick(name, default):
        value = getattr(o, name)
        return value if value is not None else conv.get(name, default)
    master = o.master or conv.get("master") or (exp.algorithm if exp.algorithm in ALGORITHMS else "gauss-seidel")
    if master not in ALGORITHMS:
        raise SSPError(f"master must be one of {', '.join(ALGORITHMS)}, got {master!r}")
    step, source = o.step, "given"
    if step is None and exp.step is not None:
        step, source = exp.step, "the SSD's annotation"
    if step is None:
        declared = {n: c.fmu.default_step for n, c in system.components.items() if c.fmu.default_step}
        if not declared:
            why = ("the FMU declares no DefaultExperiment stepSize" if Path(system.path).suffix.lower() == ".fmu"
                   else "the SSD has no dobsim annotation and no FMU declares DefaultExperiment stepSize")
            raise SSPError(f"{system.label}: no communication step: give --step ({why})")
        step, source = min(declared.values()), "the FMUs' DefaultExperiment"
        if len(set(declared.values())) > 1:
            warn("the FMUs declare different steps (" + ", ".join(f"{n}: {h:g}" for n, h in declared.items())
                 + f"); using the smallest, {step:g} s")
    step = _positive("communication step", step)
    start = o.start if o.start is not None else (exp.start or 0.0)
    stop = o.stop if o.stop is not None else exp.stop
    if stop is None:  # as the step: from the FMUs' DefaultExperiment (the longest, when they differ)
        declared = {n: float(c.fmu.md.defaultExperiment.stopTime) for n, c in system.components.items()
                    if c.fmu.md is not None and c.fmu.md.defaultExperiment is not None
                    and c.fmu.md.defaultExperiment.stopTime not in (None, "")}
        if declared:
            stop = max(declared.values())
            if len(set(declared.values())) > 1:
                warn("the FMUs declare different stop times (" + ", ".join(f"{n}: {t:g}" for n, t in declared.items())
                     + f"); using the longest, {stop:g} s")
    if stop is None:
        raise SSPError(f"{system.label}: no stop time: give --stop (no DefaultExperiment stopTime in the "
                       f"{'FMU' if Path(system.path).suffix.lower() == '.fmu' else 'SSD or its FMUs'})")
    if not (math.isfinite(start) and math.isfinite(stop) and stop > start):
        raise SSPError(f"stop time {stop!r} must be finite and greater than the start time {start!r}")
    if step > stop - start:
        raise SSPError(f"communication step {step:g} s is longer than the run ({start:g} .. {stop:g} s)")
    n_steps = int(math.floor((stop - start) / step + 1e-9))
    if n_steps * step < (stop - start) * (1 - 1e-12):
        warn(f"stop time {stop} is not a multiple of the step {step}; stopping at {start + n_steps * step}")
    extra = pick("extra_step", False)
    if extra == "auto":  # FMPy: time += h; while time < stop
        t, count = start, 0
        while t < stop:
            t, count = t + step, count + 1
        extra = count > n_steps
    n_steps += bool(extra)
    rates = {} if conv.get("unit_rates") else dict(exp.rates)
    rates.update(o.rates)
    for name, every in rates.items():
        if name not in system.components:
            raise SSPError(f"rate given for unknown component {name!r} (components: {', '.join(system.components)})")
        if not isinstance(every, int) or every < 1:
            raise SSPError(f"rate of {name!r} must be an integer >= 1, got {every!r}")
    limit = o.divergence_limit if o.divergence_limit is not None else (
        exp.divergence_limit if exp.divergence_limit is not None else DEFAULT_DIVERGENCE_LIMIT)
    limit = _positive("divergence limit", limit, allow_inf=True)
    if not isinstance(o.record_every, int) or o.record_every < 1:
        raise SSPError(f"record_every must be an integer >= 1, got {o.record_every!r}")
    step_timeout = o.step_timeout if o.step_timeout is not None else exp.step_timeout
    if step_timeout is not None:
        step_timeout = _positive("step timeout", step_timeout)
    if o.kernel not in ("python", "compiled"):
        raise SSPError(f"kernel must be 'python' or 'compiled', got {o.kernel!r}")
    return Settings(master=master, step=step, start=float(start), stop=float(stop), n_steps=n_steps,
                    rates={n: int(rates.get(n, 1)) for n in system.components},
                    order=list(o.order or (exp.order if master == "gauss-seidel" else ())),
                    divergence_limit=limit, record_every=o.record_every, convention=o.convention,
                    apply_bindings=bool(pick("apply_bindings", True)),
                    initial_exchange=bool(pick("initial_exchange", True)),
                    zero_first_inputs=bool(pick("zero_first_inputs", False)), kernel=o.kernel,
                    step_source=source, event_mode=bool(pick("event_mode", True)),
                    early_return=bool(pick("early_return", True)), step_timeout=step_timeout)


class Watch(Observer):
    """The divergence and finiteness watch: sees every published Real output and stops the run
    (FMUError naming time, component and variable) at the first that is not finite or exceeds
    the limit."""

    def __init__(self, limit):
        self.limit = limit

    def published(self, component, port, t):
        """Stop the run at an output that is not finite or exceeds the limit.

        Parameters
        ----------
        component : str
            Name of the component.
        port : orchestrator.fmu.Port
            Its Real outputs (``values``: float64, shape (n,)).
        t : float
            Time of the outputs [s].

        Raises
        ------
        FMUError
            A value is NaN, infinite or larger than the limit in magnitude.
        """
        v = port.values if port.pos is None else port.values[port.pos]  # pos: some elements of an array
        m = np.abs(v).max()
        if not m <= self.limit or m == math.inf:  # NaN fails the first test
            bad = ~np.isfinite(v) | (np.abs(v) > self.limit)
            i = int(np.argmax(bad))
            raise self.error(component, port.variables[i].name, v[i], t)

    def error(self, component, variable, value, t):
        """The divergence error naming time, component and variable.

        Parameters
        ----------
        component : str
            Name of the component.
        variable : str
            Name of the variable.
        value : float
            Its value.
        t : float
            The time [s].

        Returns
        -------
        FMUError
            The error, to raise.
        """
        what = "is not finite" if not math.isfinite(value) else f"exceeds the divergence limit {self.limit:g}"
        return FMUError(f"diverged at t={t:.9g}: {component}.{variable} = {value:g} {what}")


_ELEMENT = re.compile(r"^(.+)\[\d+(,\d+)*\]$")


def _array_name(v):
    """The array a variable is an element of: an FMI 3.0 array, or the vector an FMI 2.0 FMU
    flattens into scalars q[1], q[2] ...; a scalar's own name."""
    if v.array:
        return v.array
    m = _ELEMENT.match(v.name)
    return m.group(1) if m else v.name


def warn(message):
    """warnings.warn pointing at the first caller outside dobsim (the user's line, not ours)."""
    frame, level = sys._getframe(1), 2
    while frame is not None and frame.f_globals.get("__name__", "").split(".")[0] == "dobsim":
        frame, level = frame.f_back, level + 1
    warnings.warn(message, UserWarning, stacklevel=level)


class _Wired:
    """One component's ports and where they read and write the signals.

    ``out``: (Port, destination slots) per declared type; ``inp``: (Port, source slots, factor,
    offset, pos, objects) where pos says where the wired values go in the port's buffer (None:
    all of it, in order; an FMI 3.0 array input wired element by element keeps its other
    elements' bound or start values) and objects whether the sources are slots of ``strings``.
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
                self.out.append((inst.port(typ, variables), np.array([table[name, v.name] for v in variables], dtype=int)))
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
                    loose.setdefault(_array_name(v), []).append(v)
                continue
            objects = column_kind(w.output) in OBJECT_KINDS
            table = str_slots if objects else slots
            by_type.setdefault((v.type, v.fmi_type, objects), []).append(
                (v, table[w.start, w.output.name], w.factor, w.offset))
        sizes = {}
        for v in fmu.inputs:
            sizes[_array_name(v)] = sizes.get(_array_name(v), 0) + 1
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
            self.inp.append((port, np.array([i[1] for i in items], dtype=int), np.array([i[2] for i in items]),
                             np.array([i[3] for i in items]), port.pos, objects))


def _observed(system, patterns):
    """{component: names of the variables other than outputs that ``patterns`` (globs on
    ``component.variable``) select to be recorded}; SSPError for a pattern that selects nothing."""
    observed = {}
    for pattern in patterns or ():
        found = False
        for name, comp in system.components.items():
            for v in comp.fmu.variables:
                if v.type not in NUMERIC + ("String", "Binary") or v.causality == "independent":
                    continue
                if _selects(pattern, name, v, len(system.components) == 1):
                    found = True
                    if v.causality != "output":
                        observed.setdefault(name, {})[v.name] = None
        if not found:
            raise SSPError(f"--record {pattern!r} selects no variable (patterns are globs on component.variable)")
    return {n: list(v) for n, v in observed.items()}


def _selects(pattern, component, var, single):
    """Whether a --record pattern selects ``component.var`` (an array element also by its array's name)."""
    from fnmatch import fnmatchcase
    names = [f"{component}.{var.name}"] + ([f"{component}.{var.array}"] if var.array else [])
    if single:
        names += [var.name] + ([var.array] if var.array else [])
    return any(pattern == n or fnmatchcase(n, pattern) for n in names)


class Execution:
    """A loaded system: instantiate, initialise, step, save/restore, free.

    Parameters
    ----------
    path : str or Path
        An .ssp archive or an .ssd file.
    options : RunOptions, optional
    parameters : dict, optional
        {'component.variable': value}, applied after the SSD's bindings and the .ssv files.
    ssv : sequence of path
        Parameter sets (.ssv, names 'component.variable'); relative paths also resolve against
        the system's folder.
    workdir : path, optional
        Where FMUs are unpacked (default: a temporary folder removed by :meth:`close`).
    where : str or dict, optional
        Where ``parameters`` come from, named in messages: one label, or ``{name: label}``
        (default: "--param").

    Raises
    ------
    SSPError
        The system, its FMUs, the options or the parameters cannot be used (every problem of the
        system is in ``err.problems``).
    """

    def __init__(self, path, options=None, parameters=None, ssv=(), workdir=None, where=None):
        self.options = options or RunOptions()
        self._own_workdir = workdir is None
        self.workdir = Path(tempfile.mkdtemp(prefix="dobsim_run_")) if workdir is None else Path(workdir)
        self.instances, self.watchers, self.ended_by = {}, [], None
        # [doStep calls begun + returned, component index, t, kernel rows]: read by the watchdog
        self.progress = np.zeros(4)
        self._chunk = None  # the compiled kernel's row buffers while it steps
        try:
            self._load(path, parameters or {}, ssv, where or "--param")
        except BaseException:
            self.close()
            raise

    def _load(self, path, parameters, ssv, where):
        system, problems = open_system(path, self.workdir)
        raise_errors(problems)
        self.notes = [p.message if not p.element else f"{p.element}: {p.message}" for p in problems
                      if p.severity == "note"]
        s = self.settings = resolve_options(system, self.options)
        if not s.apply_bindings:
            system = replace(system, components={n: replace(c, parameters={}) for n, c in system.components.items()})
        base = system.base
        for f in map(Path, ssv):
            f = f if f.is_file() or not (base / f).is_file() else base / f
            if not f.is_file():
                found = base.rglob("*.ssv") if Path(system.path).suffix.lower() == ".ssp" else base.glob("*.ssv")
                have = sorted(p.relative_to(base).as_posix() for p in found)
                raise SSPError(f"--ssv {f}: no such parameter set; the system has "
                               + (", ".join(have) if have else "no .ssv files"))
            system = with_parameters(system, read_ssv(f), str(f))
        self.system = system = with_parameters(system, parameters, where)
        times, driven = inputs.drive(system, self.options.input) if self.options.input is not None else (None, {})
        observed = _observed(system, self.options.record)
        self.h, self.start = s.step, s.start
        algo = ALGORITHMS[s.master]
        self.algorithm = algo(system, s.rates, s.order) if algo is GaussSeidel else algo(system, s.rates)
        self.order = self.algorithm.order
        self.init_order = dependency_order(system)[0] or list(system.components)

        # signal slots: numeric outputs in sig, String, Binary and 64-bit integer outputs in strings
        self.names, self.units, self.types, self.string_names, self.string_units = [], [], [], [], []
        self.string_kinds = []
        slots, str_slots, groups = {}, {}, []
        for name, comp in system.components.items():
            fields_ = []
            for v in comp.fmu.variables:
                if v.causality != "output" and v.name not in observed.get(name, ()):
                    continue
                key = f"{name}.{v.name}"
                if column_kind(v) in OBJECT_KINDS:
                    str_slots[name, v.name] = len(self.string_names)
                    fields_.append((v.name, column_kind(v), key))
                    self.string_kinds.append(column_kind(v))
                    self.string_names.append(key)
                    self.string_units.append(v.unit)
                else:
                    slots[name, v.name] = len(self.names)
                    fields_.append((v.name, v.type, len(self.names)))
                    self.names.append(key)
                    self.units.append(v.unit)
                    self.types.append(v.type)
            groups.append((name, fields_))
        self.sig = np.zeros(len(self.names))
        self.strings = [_ZERO[k] for k in self.string_kinds]
        o = self.options
        solver = me.solver_options(o.solver, o.rtol, o.atol, o.solver_step, s.stop - s.start, s.step)
        chosen = o.interface  # the option over the SSD's annotation (per component)
        if chosen is None or isinstance(chosen, dict):
            chosen = {**system.experiment.interfaces, **(chosen or {})} or None
        interface = me.interfaces({n: c.fmu for n, c in system.components.items()}, chosen)
        self._select_recorded(groups, observed)
        for name, comp in system.components.items():
            inst = me.open_instance(name, comp.fmu, None, interface[name], solver)
            if inst.fmi3:  # FMI 3.0 capabilities the run may decline
                inst.event_mode &= s.event_mode
                inst.early_return_allowed &= s.early_return
            self.instances[name] = inst
        self.wired = {n: _Wired(inst, system, n, slots, str_slots, observed.get(n, ()),
                                {v.name for v, _ in driven.get(n, ())}) for n, inst in self.instances.items()}
        self.driven = {}  # component -> [(Port, table (n_vars, n_times), discrete)]
        for name, pairs in driven.items():
            inst, bound = self.instances[name], system.components[name].parameters
            for key in dict.fromkeys((v.type, v.fmi_type, inputs.continuous(v)) for v, _ in pairs):
                group = [(v, values) for v, values in pairs if (v.type, v.fmi_type, inputs.continuous(v)) == key]
                names = {v.name for v, _ in group}
                arrays = {v.vr for v, _ in group if v.shape}
                fill = [(v, inst.typed_value(v, bound.get(v.name, v.start if v.start is not None else 0)))
                        for v in inst.fmu_model.inputs if v.vr in arrays and v.name not in names]
                port = inst.port(key[0], [v for v, _ in group], fill)
                self.driven.setdefault(name, []).append((port, np.array([vals for _, vals in group]), not key[2]))
        self.input_times = times
        self.watchers.append(Watch(s.divergence_limit))
        self.kernel = s.kernel
        if s.kernel == "compiled":
            from dobsim.orchestrator import kernel
            why = kernel.UNAVAILABLE or kernel.unsupported(self) or (
                self.driven and "inputs driven from a table are set by the Python kernel")
            if why:
                self.kernel = "python"
                self.notes.append(why)

    def _select_recorded(self, groups, observed):
        """Keep only the columns the --record patterns select (all of them without patterns):
        :attr:`record` / :attr:`record_strings` index the signals recorded (None: all)."""
        patterns = self.options.record
        self.record = self.record_strings = None
        if patterns:
            single = len(self.system.components) == 1
            keep_groups, num, strs = [], [], []
            for comp, fields_ in groups:
                fmu = self.system.components[comp].fmu
                kept = []
                for vname, typ, key in fields_:
                    if not any(_selects(p, comp, fmu.by_name[vname], single) for p in patterns):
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

    # --- the four operations the algorithms use ------------------------------------------
    def time(self, k):
        """t_k = start + k h (never accumulated).

        Parameters
        ----------
        k : int
            Index of the macro step.

        Returns
        -------
        float
            t_k [s].
        """
        return self.start + k * self.h

    def set_inputs(self, name, k=None):
        """Set a component's connected inputs from the signals (0 at k == 0 with
        zero_first_inputs).

        Parameters
        ----------
        name : str
            Name of the component.
        k : int, optional
            Index of the macro step (None during initialisation).
        """
        w = self.wired[name]
        zero = k == 0 and self.settings.zero_first_inputs
        for port, src, fac, off, pos, objects in w.inp:
            at = slice(None) if pos is None else pos
            if objects:
                if zero:
                    new = [_ZERO[port.type]] * len(src)
                else:
                    new = [self.strings[i] for i in src]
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
                port.values[at] = self.sig[src] * fac + off
            else:
                port.values[at] = self.sig[src]
            w.inst.write(port)
        self._drive(name, k)

    def _drive(self, name, k):
        """Set a component's table-driven inputs to their values at t_k (initialisation: at
        the start time, before an event there), as FMPy does."""
        for port, table, discrete in self.driven.get(name, ()):
            t = self.start if k is None else self.time(k)
            value = inputs.value_at(t, self.input_times, table, discrete, after_event=k is not None)
            port.values[slice(None) if port.pos is None else port.pos] = value
            self.wired[name].inst.write(port)

    def do_step(self, name, t, h):
        """The doStep of one component; False (and :attr:`ended_by` set) when it ended the run
        at t. A component that completed the step and asked to end after it (FMI 3.0
        terminateSimulation) sets :attr:`ended_by` to ``(name, t + h)`` and returns True: the
        macro step is finished and recorded, then the run ends.

        Parameters
        ----------
        name : str
            Name of the component.
        t : float
            Current communication point [s].
        h : float
            Communication step size [s].

        Returns
        -------
        bool
            True when the step completed.
        """
        inst, p = self.wired[name].inst, self.progress
        p[1], p[2] = list(self.instances).index(name), t
        p[0] += 1  # odd: a doStep under way (the watchdog's view)
        try:
            done = inst.do_step(t, h)
        finally:
            p[0] += 1
        if done:
            if inst.ended_at is not None and self.ended_by is None:
                self.ended_by = (name, inst.ended_at)
            return True
        self.ended_by = (name, t)
        return False

    def fetch(self, name):
        """Read a component's outputs into its ports (not yet visible to the others).

        Parameters
        ----------
        name : str
            Name of the component.
        """
        w = self.wired[name]
        for port, _ in w.out:
            w.inst.read(port)

    def publish(self, name, t):
        """Let the watchers see a component's outputs at time t, then make them the signals.

        Parameters
        ----------
        name : str
            Name of the component.
        t : float
            Time of its outputs [s].
        """
        w = self.wired[name]
        for port in w.real_outs:
            for watch in self.watchers:
                watch.published(name, port, t)
        for port, dst in w.out:
            values = port.values if port.pos is None else [port.values[i] for i in port.pos]
            if isinstance(port.values, list):  # String, Binary
                for i, s in zip(dst, values):
                    self.strings[i] = s
            elif port.fmi_type in ("Int64", "UInt64"):
                for i, value in zip(dst, np.asarray(values).tolist()):
                    self.strings[i] = value
            else:
                self.sig[dst] = values

    # --- life cycle ---------------------------------------------------------------------
    def initialize(self):
        """Instantiate every FMU, set the parameters, initialise (with the initial exchange)."""
        s = self.settings
        for name, inst in self.instances.items():
            inst.instantiate(s.start, s.stop)
            comp = self.system.components[name]
            # FMI 3.0 structural parameters first: they size the arrays set after them
            for pname, value in sorted(comp.parameters.items(),
                                       key=lambda kv: comp.fmu.by_name[kv[0]].causality != "structuralParameter"):
                inst.set_value(comp.fmu.by_name[pname], value)
        for name, inst in self.instances.items():
            inst.enter_initialization()
            self._drive(name, None)
        if s.initial_exchange:
            for _ in range(len(self.init_order) + 1):
                before, before_s = self.sig.copy(), list(self.strings)
                for name in self.init_order:
                    self.set_inputs(name)
                    self.fetch(name)
                    self.publish(name, s.start)
                if np.array_equal(before, self.sig) and before_s == self.strings:
                    break
        for inst in self.instances.values():
            inst.exit_initialization()
        for name in self.init_order:
            self.fetch(name)
            self.publish(name, s.start)
        self.k, self.t = 0, s.start

    def step(self):
        """One macro step t_k -> t_k + h; False when a component ended the simulation.

        A macro step that does not finish (a component ends the run at t_k, an FMU call fails, a
        signal diverges) leaves nothing of it published: the signals are put back to their values
        at t_k, also those that components earlier in the Gauss-Seidel order published already,
        and the components after the stopping one do not step (``macro_step`` and ``undo`` in
        orchestrator/_kernel.c). A component that completes the step and asks to end after it
        (FMI 3.0) does not stop it: the step finishes and the run ends at t_k + h.

        Returns
        -------
        bool
            True when the step completed.

        Raises
        ------
        FMUError
            An FMU call failed or a signal diverged; the signals are those of t_k.
        """
        # the kernel's undo() restores what this step's publish() calls overwrote; they are the
        # only writes to the signals in a macro step, so the copy made before it is the same
        sig, strings, ended_by = self.sig.copy(), list(self.strings), self.ended_by
        try:
            done = self.algorithm.step(self, self.k)
        except BaseException:
            self.sig[:], self.strings[:] = sig, strings
            self.ended_by = ended_by  # a fault ends it, not an FMU that asked to end in this step
            raise
        if not done:
            self.sig[:], self.strings[:] = sig, strings
            return False
        self.k += 1
        self.t = self.time(self.k)
        return True

    def save_state(self):
        """Snapshot of the running system: every FMU's serialized state plus the master's.

        Returns
        -------
        dict
            ``k``, ``t`` [s], ``sig`` (float64, one per signal), ``strings`` and ``fmus`` (``{name: state}``).
        """
        return {"k": self.k, "t": self.t, "sig": self.sig.copy(), "strings": list(self.strings),
                "fmus": {name: inst.get_state() for name, inst in self.instances.items()}}

    def restore_state(self, snapshot):
        """Continue from a snapshot of the same system (after :meth:`initialize`).

        Parameters
        ----------
        snapshot : dict
            As :meth:`save_state` returns it.
        """
        for name, inst in self.instances.items():
            inst.set_state(snapshot["fmus"][name])
            if getattr(inst, "interface", "cs") == "me":  # its integrator starts again there
                inst.restart(snapshot["t"])
        self.k, self.t, self.sig[:] = snapshot["k"], snapshot["t"], snapshot["sig"]
        self.strings[:] = snapshot.get("strings", self.strings)

    def close(self):
        """Free every instance; remove the work folder if this execution made it."""
        for inst in self.instances.values():
            inst.free()
        if self._own_workdir:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def metadata(self):
        """System, master, step, times, order, rates, convention, every parameter and every seed.

        Returns
        -------
        dict
            What a Result's ``.meta`` holds (``"parameters"`` and ``"seeds"`` keyed ``component.variable``).
        """
        s = self.settings
        params = {f"{c}.{k}": v for c, comp in self.system.components.items() for k, v in comp.parameters.items()}
        seeds = {k: v for k, v in params.items() if k.rsplit(".", 1)[-1].lower().startswith("seed")}
        for name, comp in self.system.components.items():  # seeds left at their FMU defaults
            for v in comp.fmu.variables:
                key = f"{name}.{v.name}"
                if v.causality == "parameter" and v.name.lower().startswith("seed") and key not in seeds:
                    seeds[key] = int(v.start) if v.type == "Integer" else v.start
        return {"system": self.system.name, "source": Path(self.system.path).name, "master": s.master,
                "step": s.step, "start": s.start, "stop": s.stop, "order": self.order,
                "rates": {n: r for n, r in s.rates.items() if r != 1}, "convention": s.convention,
                "kernel": self.kernel, "parameters": params, "seeds": seeds}

    # --- the loop -----------------------------------------------------------------------
    def _python_loop(self, stop_k, every, keep, due):
        """The reference loop: one macro step at a time through the algorithm. True when a
        component ended the run."""
        while self.k < stop_k and _STOP["signal"] is None:
            if not self.step():
                return True
            if self.k % every == 0 or self.k == stop_k:
                keep(self.t)
                due()
            if self.ended_by is not None:  # completed, and a component asked to end here
                return True
        return False

    def _compiled_loop(self, stop_k, every, keep_block, due):
        """The same loop in compiled code (:mod:`orchestrator.kernel`), a chunk of steps per call
        (sized to take about 0.1 s, so rows still reach the observers every second)."""
        from dobsim.orchestrator import kernel
        K = kernel.for_execution(self, self.record)
        steps, cap = 64, 0
        while self.k < stop_k and _STOP["signal"] is None:
            k_end = min(stop_k, self.k + steps)
            if (k_end - self.k) // every + 2 > cap:
                cap = 2 * ((k_end - self.k) // every + 2)
                t_buf, r_buf = np.empty(cap), np.empty((cap, len(self.names)))
            t0 = _time.monotonic()
            self._chunk = (t_buf, r_buf)
            code, k, n, c, detail = K.run(self.k, k_end, stop_k, every, t_buf, r_buf, self.progress)
            self._chunk = None
            self.k, self.t = k, self.time(k)
            keep_block(t_buf[:n], r_buf[:n])
            if code == kernel.OK:
                took = _time.monotonic() - t0
                steps = steps * 2 if took < 0.05 else (max(1, steps // 2) if took > 0.2 else steps)
                continue
            self._kernel_stopped(code, c, detail)  # raises on a fault
            return True
        return False

    def _kernel_stopped(self, code, c, detail):
        """What a stop of the compiled kernel is in the Python loop's terms: TERMINATED sets
        :attr:`ended_by`; a fault raises the FMUError that the Python loop raises.

        Parameters
        ----------
        code : int
            The stop's code (:mod:`orchestrator.kernel`: TERMINATED, DIVERGED, FMI_ERROR or
            EARLY_RETURN).
        c : int
            The stopping component's index (order of :attr:`instances`).
        detail : object
            The stop's details, as ``Kernel.run`` returns them.

        Raises
        ------
        FMUError
            On every code but TERMINATED.
        """
        from dobsim.orchestrator import kernel
        name = list(self.instances)[c]
        inst, rate = self.instances[name], self.algorithm.rates[name]
        if code == kernel.TERMINATED:
            self.ended_by = (name, detail)
            return
        if code == kernel.DIVERGED:
            i, value, t = detail
            real = [v for port in self.wired[name].real_outs for v in port.variables]
            raise self.watchers[0].error(name, real[i].name, value, t)
        if code == kernel.EARLY_RETURN:
            t, last = detail
            inst.early_return(t, self.h * rate, last)
        fname, status, t = detail  # an error-explained Discard end comes here too
        inst.fault(f"{fname}(t={t:.9g}, h={self.h * rate:g})" if fname.endswith("DoStep") else fname, status)

    def run(self, observers=(), flush_seconds=1.0, chunk_rows=4096):
        """Initialise and step to the end, handing rows to the observers in chunks (at least
        every ``flush_seconds`` of wall time). Returns how the run ended: 'done', 'snapshot' or
        'ended' (a component ended the simulation; see :attr:`ended_by`).

        Parameters
        ----------
        observers : sequence of Observer, optional
            Who sees the rows.
        flush_seconds : float, optional
            Longest wall time between deliveries [s].
        chunk_rows : int, optional
            Rows buffered per delivery at most.

        Returns
        -------
        str
            ``"done"``, ``"snapshot"``, ``"ended"`` or ``"interrupted"`` (a stop was requested).

        Raises
        ------
        FMUError
            An FMU call failed or a signal diverged; the rows before are delivered first.
        OutputError
            An observer could not write its results (the others keep every row).
        """
        s, o = self.settings, self.options
        meta = self.metadata()
        started = []
        try:
            for ob in observers:
                ob.started(self.columns, meta)
                started.append(ob)
        except BaseException as err:  # close what was opened: no half-written file left open
            for ob in started + [ob]:
                try:
                    ob.finished("fault", str(err))
                except Exception:
                    pass
            raise
        times, rows, strs = [], np.empty((chunk_rows, len(self.names))), []
        rec, rec_s = self.record, self.record_strings
        last, alive, failures, delivered = [_time.monotonic()], list(observers), [], [0]

        def keep(t):
            rows[len(times)] = self.sig if rec is None else self.sig[rec]
            times.append(t)
            strs.append(list(self.strings) if rec_s is None else [self.strings[i] for i in rec_s])

        def deliver():
            if times:
                by_name = {n: [r[j] for r in strs] for j, n in enumerate(self.string_names)}
                for ob in list(alive):
                    try:
                        ob.recorded(np.array(times), rows[:len(times)], by_name, self.k)
                    except OSError as err:  # the others keep every row
                        alive.remove(ob)
                        try:
                            ob.finished("fault", str(err))
                        except OSError:
                            pass  # its file is closed; what it holds stays readable
                        failures.append(f"cannot write {getattr(ob, 'path', type(ob).__name__)}: "
                                        f"{err.strerror or err}")
                delivered[0] += len(times)
                times.clear()
                strs.clear()
            last[0] = _time.monotonic()
            if failures:
                raise OutputError(failures[0])

        def take_over(signum):  # the watchdog's: a doStep does not return (see _Watchdog)
            p = self.progress
            name = list(self.instances)[int(p[1])]
            what = (f"component {name!r} did not return from "
                    f"{'fmi3DoStep' if self.instances[name].fmi3 else 'fmi2DoStep'} at t={p[2]:.9g}")
            if signum is None:
                what += f" within the step timeout of {s.step_timeout:g} s"
            try:
                if self._chunk is not None:
                    keep_block(self._chunk[0][:int(p[3])], self._chunk[1][:int(p[3])])
                deliver()
            except OutputError:
                pass
            for ob in alive:
                try:
                    ob.finished("interrupted" if signum else "fault", what)
                except OSError:
                    pass
            files = [str(ob.path) for ob in alive if isinstance(ob, (CsvWriter, McapWriter))]
            kept = (f"kept in {' and '.join(files)}" if files else
                    "not written (no results folder; rows kept in memory are lost)")
            if signum is None:
                print(f"error: {self.system.name}: {what}\n{delivered[0]} rows up to the fault {kept}",
                      file=sys.stderr, flush=True)
            else:
                print(f"{signal.Signals(signum).name}: {self.system.name}: {what}; {delivered[0]} rows {kept}",
                      file=sys.stderr, flush=True)
            if self._own_workdir:
                shutil.rmtree(self.workdir, ignore_errors=True)
            remove_unpacked()
            os._exit(1 if signum is None else 128 + signum)

        status, message, completed = "fault", "", False  # a stop requested while loading ends the run at once
        watchdog = None
        if s.step_timeout is not None or _STOP["wakeup"] is not None:
            watchdog = _Watchdog(self.progress, s.step_timeout, take_over)
            watchdog.start()
        try:
            self.initialize()
            if o.resume_from is not None:
                self.restore_state(o.resume_from)
            keep(self.t)
            stop_k = s.n_steps if o.save_state_at is None else int(round((o.save_state_at - s.start) / s.step))
            every = s.record_every

            def due():
                if len(times) == chunk_rows or _time.monotonic() - last[0] > flush_seconds:
                    deliver()

            def keep_block(ts, rs):  # rows from the compiled kernel (numbers only)
                i = 0
                while i < len(ts):
                    take = min(chunk_rows - len(times), len(ts) - i)
                    rows[len(times):len(times) + take] = rs[i:i + take]
                    times.extend(ts[i:i + take].tolist())
                    strs.extend([[]] * take)
                    i += take
                    due()
            if self.kernel == "compiled":
                ended = self._compiled_loop(stop_k, every, keep_block, due)
            else:
                ended = self._python_loop(stop_k, every, keep, due)
            if (ended or _STOP["signal"] is not None) and self.k % every and self.k != stop_k:
                keep(self.t)  # the last row computed
            status = "ended" if ended else ("snapshot" if o.save_state_at is not None else "done")
            if _STOP["signal"] is not None:
                status = "interrupted"
            elif o.save_state_at is not None:
                self.snapshot = self.save_state()
            deliver()
            completed = True
            return status
        except (FMUError, OutputError) as err:
            message = str(err)
            raise
        except BaseException:
            status = "interrupted"
            raise
        finally:
            if watchdog is not None:
                watchdog.done.set()
            try:
                deliver()
            except OutputError:
                pass  # already raised, or raised by the loop's own deliver
            for ob in alive:
                try:
                    ob.finished(status, message)
                except OSError as err:  # a writer thread's last rows: a full disk, say
                    failures.append(f"cannot write {getattr(ob, 'path', type(ob).__name__)}: {err.strerror or err}")
            if failures and completed:
                raise OutputError(failures[0])


# what a run writes into its folder (an earlier run's are replaced; anything else stops the run)
RESULT_FILES = (".dobsim.lock", "results.csv", "results.units.csv", "results.mcap", "results.png",
                "layout.foxglove.json")


def _claim(out_dir, replace_finished):
    """Lock the results folder for this run (released when the process ends, however it ends)."""
    import fcntl
    out_dir.mkdir(parents=True, exist_ok=True)
    lock = open(out_dir / ".dobsim.lock", "a+")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock.close()
        raise SSPError(f"{out_dir}: another dobsim run is writing there; wait for it or choose another --out") from None
    if not replace_finished and (out_dir / "results.csv").exists():
        lock.close()
        raise SSPError(f"{out_dir}: holds the results of an earlier run (replace=False)")
    other = sorted(p.name for p in out_dir.iterdir() if p.name not in RESULT_FILES)
    if other:  # an earlier run's results are replaced; anything else is the user's
        lock.close()
        raise SSPError(f"{out_dir}: holds other files than dobsim's results ({', '.join(other[:3])}"
                       f"{' ...' if len(other) > 3 else ''}); choose an empty or new folder")
    return lock


def simulate(path, options=None, *, parameters=None, ssv=(), out_dir=None, progress=False, keep=True,
             replace=True, **option_fields):
    """Run an SSP system (.ssp or .ssd) and return its :class:`~dobsim.orchestrator.results.Result`.

    Parameters
    ----------
    path : str or Path
        The system: an .ssp archive or an .ssd file.
    options : RunOptions, optional
        How to run it; any :class:`RunOptions` field may also be given as a keyword
        (``master="jacobi", step=1e-3, stop=10``), overriding ``options``.
    parameters : dict, optional
        {'component.variable': value}, applied after the SSD's bindings and the ``ssv`` files.
    ssv : sequence of path
        Extra parameter sets.
    out_dir : path, optional
        Write results.csv, results.units.csv and results.mcap there while running (rows reach
        the disk at least once a second); the folder is locked against a second run.
    progress : bool
        Show a progress bar.
    keep : bool
        Keep every row in memory (the returned Result). False: memory stays bounded for any run
        length and the Result has no rows, only ``meta`` and the row count (``meta["rows"]``).
    replace : bool
        Replace the results of an earlier, finished run in ``out_dir`` (the default, as
        ``dobsim run``; False: refuse). A folder holding other files is refused either way.
    **option_fields
        :class:`RunOptions` fields, overriding those of ``options``.

    Returns
    -------
    Result
        ``meta["ended_by"]`` is set when a component ended the simulation (``(name, t)``);
        ``result.snapshot`` holds the state when ``save_state_at`` was given.

    Raises
    ------
    SSPError
        The system, an option or the results folder cannot be used.
    SimulationError
        An FMU failed, a signal diverged or results could not be written; ``err.result`` holds
        every row before it. :class:`Interrupted` when :func:`request_stop` (a signal) ended it.
    """
    known = {f.name for f in fields(RunOptions)}
    unknown = set(option_fields) - known
    if unknown:
        raise TypeError(f"simulate() got unknown option(s) {', '.join(sorted(unknown))}; "
                        f"RunOptions has {', '.join(sorted(known))}")
    opts = replace_fields(options or RunOptions(), **option_fields)
    opts.rates, opts.order = dict(opts.rates or {}), list(opts.order or [])
    ex = lock = None
    recorder, summary = Recorder(), Summary()
    try:
        ex = Execution(path, opts, parameters, ssv)
        observers = [recorder if keep else summary]
        if out_dir is not None:
            out_dir = Path(out_dir)
            lock = _claim(out_dir, replace)
            observers += [CsvWriter(out_dir), McapWriter(out_dir)]
        if progress:
            observers.append(Progress(ex.settings.n_steps, desc=ex.system.name))
        try:
            ex.run(observers)
        except (FMUError, OutputError) as err:
            raise SimulationError(f"{ex.system.name}: {err}", _result(recorder, summary, ex, keep)) from None
        res = _result(recorder, summary, ex, keep)
        if _STOP["signal"] is not None:
            raise Interrupted(f"{ex.system.name}: interrupted at t={ex.t:.9g}", res, _STOP["signal"])
        res.snapshot = getattr(ex, "snapshot", None)
        return res
    finally:
        _STOP["signal"] = None  # answered: the next run is not stopped by it
        if ex is not None:
            ex.close()
        if lock is not None:
            lock.close()


def _result(recorder, summary, ex, keep):
    if keep:
        res = recorder.result
    else:
        res = Result(ex.names, ex.units, ex.metadata(), ex.types, ex.string_names, ex.string_kinds)
        res.meta.update(rows=summary.rows, last_time=summary.last)
    if res is None:
        return None
    res.meta["notes"] = ex.notes
    if ex.ended_by is not None:
        res.meta["ended_by"] = list(ex.ended_by)
    return res


Simulation = Execution  # the name of earlier releases
Options = RunOptions
