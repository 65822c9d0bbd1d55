"""How to run a system: :class:`RunOptions` (what the user gives), :class:`Settings` (the options
resolved against a system by :func:`resolve_options`) and the tool conventions."""
from __future__ import annotations

import math
import sys
import warnings
from dataclasses import dataclass, field
from pathlib import Path

from dobsim.orchestrator.algorithms import ALGORITHMS
from dobsim.orchestrator.problems import SSPError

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
    couple : sequence of sequence of str, optional
        Groups of Model Exchange components integrated together as one ODE system, the Real
        connections between them evaluated inside the right-hand side (Jacobi master;
        :func:`orchestrator.me.couple`); over the SSD's ``<dobsim:Couple>a b</dobsim:Couple>``.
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
    couple: tuple = ()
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
    step, source = _step(system, o)
    start, stop = _times(system, o, step)
    n_steps = _n_steps(start, stop, step, pick("extra_step", False))
    rates = _rates(system, o, conv)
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
                    rates=rates, order=list(o.order or (exp.order if master == "gauss-seidel" else ())),
                    divergence_limit=limit, record_every=o.record_every, convention=o.convention,
                    apply_bindings=bool(pick("apply_bindings", True)),
                    initial_exchange=bool(pick("initial_exchange", True)),
                    zero_first_inputs=bool(pick("zero_first_inputs", False)), kernel=o.kernel,
                    step_source=source, event_mode=bool(pick("event_mode", True)),
                    early_return=bool(pick("early_return", True)), step_timeout=step_timeout)


def _n_steps(start, stop, step, extra):
    """Macro steps from start to stop (a warning when stop is off the grid), plus the extra step
    (True, or "auto": the one FMPy's ``time += h; while time < stop`` takes)."""
    n_steps = int(math.floor((stop - start) / step + 1e-9))
    if n_steps * step < (stop - start) * (1 - 1e-12):
        warn(f"stop time {stop} is not a multiple of the step {step}; stopping at {start + n_steps * step}")
    if extra == "auto":  # FMPy: time += h; while time < stop
        t, count = start, 0
        while t < stop:
            t, count = t + step, count + 1
        extra = count > n_steps
    return n_steps + bool(extra)


def _step(system, o):
    """The communication step [s] and where it comes from: given, the SSD's annotation, else the
    FMUs' DefaultExperiment (the smallest, with a warning, when they differ)."""
    exp = system.experiment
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
    return _positive("communication step", step), source


def _times(system, o, step):
    """Start and stop time [s]: given, the SSD's DefaultExperiment, else the FMUs' (the longest
    stop time, with a warning, when they differ)."""
    exp = system.experiment
    start = o.start if o.start is not None else (exp.start or 0.0)
    stop = o.stop if o.stop is not None else exp.stop
    if stop is None:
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
    return start, stop


def _rates(system, o, conv):
    """{component: N} over every component: the SSD's rates (unless the convention steps every
    component each step), then the given ones."""
    rates = {} if conv.get("unit_rates") else dict(system.experiment.rates)
    rates.update(o.rates)
    for name, every in rates.items():
        if name not in system.components:
            raise SSPError(f"rate given for unknown component {name!r} (components: {', '.join(system.components)})")
        if not isinstance(every, int) or every < 1:
            raise SSPError(f"rate of {name!r} must be an integer >= 1, got {every!r}")
    return {n: int(rates.get(n, 1)) for n in system.components}


def warn(message):
    """warnings.warn pointing at the first caller outside dobsim (the user's line, not ours)."""
    frame, level = sys._getframe(1), 2
    while frame is not None and frame.f_globals.get("__name__", "").split(".")[0] == "dobsim":
        frame, level = frame.f_back, level + 1
    warnings.warn(message, UserWarning, stacklevel=level)
