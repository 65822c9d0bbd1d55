"""Running a System: the Execution, the divergence watch and :func:`simulate`.

An :class:`Execution` turns a :class:`~orchestrator.system.System` into running FMU instances
(:class:`~dobsim.orchestrator.fmu.Instance2` for FMI 2.0, :class:`~dobsim.orchestrator.fmu.Instance3` for
FMI 3.0, in any mix) wired through one signal vector, and steps it with a
master :mod:`algorithm <orchestrator.algorithms>` while :mod:`observers <orchestrator.observers>`
record. :func:`simulate` is the public entry point. The parts, as libcosim splits execution,
algorithm and observer:

* :mod:`orchestrator.options`: :class:`RunOptions` and their resolution against a system;
* :mod:`orchestrator.wiring`: the signal slots, the recorded columns, each component's ports;
* :mod:`orchestrator.lifecycle`: instances opened, instantiated, initialised, saved, freed, and
  the run's snapshot (save_state, restore_state: a base of the Execution);
* the Execution itself: the four operations the algorithms use (set_inputs, do_step, fetch,
  publish) and the macro step that undoes itself when it does not finish;
* :mod:`orchestrator.loop`: the Python and compiled loops (:mod:`orchestrator.plan` makes the
  compiled kernel's plain arrays), :mod:`orchestrator.delivery`: rows to the observers;
* :mod:`orchestrator.stopping`: stop requests, signals and the watchdog of hung doStep calls.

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
from dataclasses import fields, replace
from dataclasses import replace as replace_fields
from pathlib import Path

import numpy as np

from dobsim.orchestrator import inputs, loop, me, stopping
from dobsim.orchestrator.algorithms import ALGORITHMS, GaussSeidel, dependency_order
from dobsim.orchestrator.clocks import ClockHost
from dobsim.orchestrator.fmu import FMUError
from dobsim.orchestrator.lifecycle import LifeCycle, Snapshot
from dobsim.orchestrator.observers import BlockText, CsvWriter, McapWriter, Observer, Progress, Recorder, Summary
from dobsim.orchestrator.options import (CONVENTIONS, DEFAULT_DIVERGENCE_LIMIT, RunOptions, Settings,  # noqa: F401
                                         resolve_options, warn)
from dobsim.orchestrator.problems import SSPError, raise_errors
from dobsim.orchestrator.results import Result
from dobsim.orchestrator.stopping import (_STOP, HUNG_GRACE, STOP_SIGNALS, Watchdog, request_stop,  # noqa: F401
                                          stop_on_signals)
from dobsim.orchestrator.system import open_system, read_ssv, with_parameters
from dobsim.orchestrator.wiring import NUMERIC, Driven, Wired, Wiring  # noqa: F401
from dobsim.orchestrator.wiring import ZERO as _ZERO  # noqa: F401 (earlier releases import these from here)
from dobsim.errors import Diverged, Interrupted, OutputError, SimulationError  # noqa: F401 (raised here)

_Watchdog, _Wired = Watchdog, Wired  # the names of earlier releases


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
        Diverged
            The error (an FMUError), to raise.
        """
        what = "is not finite" if not math.isfinite(value) else f"exceeds the divergence limit {self.limit:g}"
        return Diverged(f"diverged at t={t:.9g}: {component}.{variable} = {value:g} {what}",
                        component, variable, value, t)


class Execution(Snapshot):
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
    load_binaries : bool, optional
        False: read, resolve and wire the system (columns, settings, metadata) without loading
        any FMU binary; nothing can be run (a campaign's probe).

    Raises
    ------
    SSPError
        The system, its FMUs, the options or the parameters cannot be used (every problem of the
        system is in ``err.problems``).
    """

    def __init__(self, path, options=None, parameters=None, ssv=(), workdir=None, where=None, load_binaries=True):
        self.options = options or RunOptions()
        self.life = LifeCycle(workdir)
        self.workdir, self.instances, self.ended_by = self.life.workdir, self.life.instances, None
        # [doStep calls begun + returned, component index, t, kernel rows]: read by the watchdog
        self.progress = np.zeros(4)
        try:
            self._load(path, parameters or {}, ssv, where or "--param", load_binaries)
        except BaseException:
            self.close()
            raise

    def _load(self, path, parameters, ssv, where, load_binaries=True):
        system, problems = open_system(path, self.workdir)
        raise_errors(problems)
        self.notes = [p.message if not p.element else f"{p.element}: {p.message}" for p in problems
                      if p.severity == "note"]
        s = self.settings = resolve_options(system, self.options)
        self.system = system = _parameterised(system, s, parameters, ssv, where)
        o = self.options
        times, driven = inputs.drive(system, o.input) if o.input is not None else (None, {})
        wiring = self.wiring = Wiring(system, o.record)
        self.h, self.start = s.step, s.start
        self.algorithm = _algorithm(system, s)
        self.order = self.algorithm.order
        self.init_order = dependency_order(system)[0] or list(system.components)
        self.sig, self.strings = np.zeros(wiring.n_signals), list(wiring.zero_strings)
        for a in ("names", "units", "types", "string_names", "string_units", "string_kinds", "record",
                  "record_strings", "columns"):  # the recorded columns, as earlier releases named them
            setattr(self, a, getattr(wiring, a))
        solver = me.solver_options(o.solver, o.rtol, o.atol, o.solver_step, s.stop - s.start, s.step)
        interface = _interfaces(system, o)
        self.kernel = s.kernel
        if not load_binaries:  # a probe: no dlopen in this process
            return
        self.life.open(system, interface, solver, s)
        self.clocks = ClockHost(system, self.instances, s.step, s.rates)  # FMI 3.0 clocks (none: falsy)
        me.couple(self.instances, system, o.couple or system.experiment.couple, s.master, s.rates,
                  o.save_state_at is not None or o.resume_from is not None)
        self.wired = wiring.wire(self.instances, driven)
        self.driven = Driven(system, self.instances, driven, times)
        self.input_times = times
        self.watch = Watch(s.divergence_limit)
        self.watchers = [self.watch]
        why = _not_compiled(self) if s.kernel == "compiled" else None
        if why:
            self.kernel = "python"
            self.notes.append(why)

    # --- the four operations the algorithms use ------------------------------------------
    def time(self, k):
        """t_k = start + k h [s] (never accumulated)."""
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
        self.wired[name].set_inputs(self.sig, self.strings, k == 0 and self.settings.zero_first_inputs)
        self._drive(name, k)

    def _drive(self, name, k):
        """Set a component's table-driven inputs at t_k (initialisation, k None: at the start)."""
        self.driven.set(name, self.start if k is None else self.time(k), after_event=k is not None)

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
        self.wired[name].fetch()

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
        w.publish(self.sig, self.strings)

    # --- life cycle (orchestrator.lifecycle) --------------------------------------------
    def initialize(self):
        """Instantiate every FMU, set the parameters, initialise (with the initial exchange)."""
        s = self.settings
        self.life.instantiate(self.system, s.start, s.stop)
        self.life.enter_initialization(self._drive)
        if s.initial_exchange:
            for _ in range(len(self.init_order) + 1):
                before, before_s = self.sig.copy(), list(self.strings)
                for name in self.init_order:
                    self.set_inputs(name)
                    self.fetch(name)
                    self.publish(name, s.start)
                if np.array_equal(before, self.sig) and before_s == self.strings:
                    break
        self.life.exit_initialization()
        if self.clocks:  # periodic clocks that tick at the start time
            self.clocks.tick(self, 0)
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

    def close(self):
        """Free every instance; remove the work folder if this execution made it."""
        self.life.close()

    def metadata(self):
        """System, master, step, times, order, rates, convention, every parameter and every seed.

        Returns
        -------
        dict
            What a Result's ``.meta`` holds (``"parameters"`` and ``"seeds"`` keyed ``component.variable``).
        """
        return run_metadata(self.system, self.settings, self.order, self.kernel)

    # --- the loop (orchestrator.loop) -----------------------------------------------------
    def run(self, observers=(), flush_seconds=1.0, chunk_rows=4096):
        """Initialise and step to the end, handing rows to the observers; how the run ended
        (``"done"``, ``"snapshot"``, ``"ended"``: see :attr:`ended_by`, or ``"interrupted"``).
        The loop, its parameters and what it raises: :func:`orchestrator.loop.run`."""
        return loop.run(self, observers, flush_seconds, chunk_rows)


def _algorithm(system, settings):
    """The master algorithm the settings name, on the system."""
    algo = ALGORITHMS[settings.master]
    return algo(system, settings.rates, settings.order) if algo is GaussSeidel else algo(system, settings.rates)


def _interfaces(system, options):
    """{component: 'cs' | 'me'}: the ``interface`` option over the SSD's annotation (per
    component), coupled components as Model Exchange (:func:`orchestrator.me.interfaces`)."""
    chosen = options.interface
    if chosen is None or isinstance(chosen, dict):
        chosen = {**system.experiment.interfaces, **(chosen or {})} or None
        # coupled components run as Model Exchange (me.couple names those that cannot)
        coupled = {n: "me" for g in options.couple or system.experiment.couple for n in g if n in system.components
                   and system.components[n].fmu.model_exchange}
        chosen = {**(chosen or {}), **coupled} or None
    return me.interfaces({n: c.fmu for n, c in system.components.items()}, chosen)


def _not_compiled(ex):
    """Why the compiled kernel cannot run the loaded execution ``ex`` (falsy: it can)."""
    from dobsim.orchestrator import kernel, plan
    return kernel.UNAVAILABLE or plan.unsupported(ex) or (
        ex.driven and "inputs driven from a table are set by the Python kernel")


def run_metadata(system, settings, order, kernel):
    """What a Result's ``.meta`` holds: system, master, step, times, order, rates, convention,
    the kernel, every parameter and every seed (``component.variable`` keys).

    Parameters
    ----------
    system : orchestrator.system.System
    settings : orchestrator.options.Settings
    order : list of str
        The master order.
    kernel : str
        The loop that runs ('compiled' or 'python').

    Returns
    -------
    dict
    """
    s = settings
    params = {f"{c}.{k}": v for c, comp in system.components.items() for k, v in comp.parameters.items()}
    seeds = {k: v for k, v in params.items() if k.rsplit(".", 1)[-1].lower().startswith("seed")}
    for name, comp in system.components.items():  # seeds left at their FMU defaults
        for v in comp.fmu.variables:
            key = f"{name}.{v.name}"
            if v.causality == "parameter" and v.name.lower().startswith("seed") and key not in seeds:
                seeds[key] = int(v.start) if v.type == "Integer" else v.start
    return {"system": system.name, "source": Path(system.path).name, "master": s.master,
            "step": s.step, "start": s.start, "stop": s.stop, "order": order,
            "rates": {n: r for n, r in s.rates.items() if r != 1}, "convention": s.convention,
            "kernel": kernel, "parameters": params, "seeds": seeds}


def _parameterised(system, settings, parameters, ssv, where):
    """The system with the SSD's bindings (unless the convention drops them), the .ssv files
    and the explicit parameters applied."""
    if not settings.apply_bindings:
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
    return with_parameters(system, parameters, where)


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
    opts = _run_options(options, option_fields)
    ex = lock = None
    recorder, summary = Recorder(), Summary()
    try:
        ex = Execution(path, opts, parameters, ssv)
        if out_dir is not None:
            out_dir = Path(out_dir)
            lock = _claim(out_dir, replace)
        return _ran(ex, _observers(ex, recorder if keep else summary, out_dir, progress), recorder, summary, keep)
    finally:
        stopping.forget()  # answered: the next run is not stopped by it
        if ex is not None:
            ex.close()
        if lock is not None:
            lock.close()


def _observers(ex, rows, out_dir, progress):
    """Who sees the rows of ``ex``: ``rows`` (a Recorder or a Summary), the result files in
    ``out_dir`` (None: none) and, with ``progress``, a progress bar."""
    observers = [rows]
    if out_dir is not None:
        text = BlockText(users=2)  # the numbers formatted once for both files
        observers += [CsvWriter(out_dir, text), McapWriter(out_dir, text)]
    if progress:
        observers.append(Progress(ex.settings.n_steps, desc=ex.system.name))
    return observers


def _run_options(options, option_fields):
    """options with simulate()'s keyword fields applied (TypeError naming an unknown one)."""
    known = {f.name for f in fields(RunOptions)}
    unknown = set(option_fields) - known
    if unknown:
        raise TypeError(f"simulate() got unknown option(s) {', '.join(sorted(unknown))}; "
                        f"RunOptions has {', '.join(sorted(known))}")
    opts = replace_fields(options or RunOptions(), **option_fields)
    opts.rates, opts.order = dict(opts.rates or {}), list(opts.order or [])
    return opts


def _ran(ex, observers, recorder, summary, keep):
    """Run ex to its end; its Result, or the SimulationError / Interrupted that carries it."""
    try:
        ex.run(observers)
    except (FMUError, OutputError) as err:
        raise SimulationError(f"{ex.system.name}: {err}", _result(recorder, summary, ex, keep)) from None
    res = _result(recorder, summary, ex, keep)
    if stopping.requested() is not None:
        raise Interrupted(f"{ex.system.name}: interrupted at t={ex.t:.9g}", res, stopping.requested())
    res.snapshot = getattr(ex, "snapshot", None)
    return res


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
