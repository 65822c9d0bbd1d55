"""Declarative base for dobsim's pythonfmu wrappers: the component SDK (``dobsim.Component``).

A wrapper lists its ports and parameters as class attributes; this base registers
them as FMI scalar variables (vectors become ``name[1]``, ``name[2]``, matrices
``name[1,2]``), keeps their values in numpy arrays, and exposes the metadata the
build needs for units, descriptions and ModelStructure (``Output.depends``).

A subclass implements ``setup()`` (build the algorithm from parameter values,
called when initialisation ends) and ``step(t, h)`` (advance from t to t + h
with the inputs held, then write the outputs). Both read ``self.p[name]``,
``self.u[name]`` and write ``self.y[name]`` (numpy arrays of the declared shape).

This file is bundled into every FMU as ``fmus/_component.py``. The user's guide is
docs/components.md ("Write your own component").
"""
from __future__ import annotations

import copy
import pickle
import re
import sys
import threading
import traceback
import weakref
from dataclasses import dataclass

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.default_experiment import DefaultExperiment
from pythonfmu.enums import Fmi2Status


@dataclass(frozen=True)
class Input:
    """An input port: a Real (FMI 3.0 Float64) scalar, vector or matrix, continuous.

    Parameters
    ----------
    name : str
        The variable name (a Python identifier); a vector ``q`` becomes ``q[1]``, ``q[2]`` in
        FMI 2.0 and one array ``q`` in FMI 3.0.
    shape : tuple, optional
        ``()`` for a scalar (default), ``(n,)`` for a vector, ``(n, m)`` for a matrix. Fixed at build
        time (no structural parameters).
    start : float or array_like, optional
        The start value, broadcast to ``shape``.
    unit : str, optional
        The unit (a key of ``BASE_UNITS`` in fmus/tooling/fmi2.py gets SI exponents; any other
        string is declared without them).
    description : str, optional
        One line for the model description.
    """
    name: str
    shape: tuple = ()
    start: object = 0.0
    unit: str = ""
    description: str = ""


@dataclass(frozen=True)
class Output:
    """An output port: a Real (FMI 3.0 Float64) scalar, vector or matrix, continuous.

    Parameters
    ----------
    name : str
        The variable name.
    shape : tuple, optional
        As :class:`Input`.
    unit : str, optional
        The unit.
    description : str, optional
        One line for the model description.
    depends : tuple of str, optional
        The inputs with direct feedthrough to this output (those ``output()`` reads to write it):
        the model description's ModelStructure, which Gauss-Seidel ordering and algebraic-loop
        detection use. Empty (default) for a state output.
    """
    name: str
    shape: tuple = ()
    unit: str = ""
    description: str = ""
    depends: tuple = ()  # names of inputs with direct feedthrough to this output


@dataclass(frozen=True)
class Parameter:
    """A parameter: Real (FMI 3.0 Float64) or, with ``integer=True``, Integer (Int32).

    Parameters
    ----------
    name : str
        The variable name.
    start : float, int or array_like, optional
        The default value; its shape is the parameter's (a list gives a vector, a nested list a
        matrix).
    unit : str, optional
        The unit.
    description : str, optional
        One line for the model description.
    tunable : bool, optional
        False (default): ``fixed``, set before initialisation only, read in ``setup()``. True:
        ``tunable``, may change between steps; read it from ``self.p`` in ``output()``/``step()``.
    integer : bool, optional
        An Integer / Int32 (seeds, counts); scalars and arrays alike.
    """
    name: str
    start: object = 0.0
    unit: str = ""
    description: str = ""
    tunable: bool = False  # fixed unless it may change between steps
    integer: bool = False


def shape_of(start, shape=None):
    return np.shape(start) if shape is None else tuple(shape)


def indices(shape):
    """Structured-name suffixes, 1-based: () -> [''], (2,) -> ['[1]', '[2]']."""
    if shape == ():
        return [((), "")]
    return [(ix, "[" + ",".join(str(i + 1) for i in ix) + "]") for ix in np.ndindex(*shape)]


class StepFailed(Exception):
    """Raised by ``step`` when the component cannot continue: the step ends with fmi2Discard
    (FMI 3.0: fmi3Discard and terminateSimulation) and the message is logged with status error."""


_MODEL_ERRORS = (StepFailed, ValueError, ArithmeticError, np.linalg.LinAlgError)
# a traceback frame of the base classes themselves (not worth showing) and the private package
# an FMU's bundled dobsim modules travel under (shown as dobsim/...)
_MACHINERY = re.compile(r"[/\\]fmus[/\\]_(component|fmi3)\.py$")
_PRIVATE = re.compile(r"^.*[/\\]_dobsim_\w+?_[0-9a-f]{8}[/\\]")
_FRAMES = 3  # the traceback's last frames the log shows
# what setting a value reference invalidates
_NOTHING, _PARAMETER, _INPUT = "nothing", "parameter", "input"
_FAST_KIND = {_NOTHING: b"n", _PARAMETER: b"p", _INPUT: b"u"}
# the methods the entry library's fast path stands in for (a class overriding one keeps pythonfmu's)
_FAST_METHODS = ("get_real", "set_real", "do_step", "_mark", "_refresh")
# _fast_step's result bits, as fmus/tooling/c/loader.c reads them
_FAST_DISCARD, _FAST_MESSAGES, _FAST_RAISED, _FAST_INITIALIZED, _FAST_CLEAN = 1, 2, 4, 8, 16


class _FastPath:
    """The entry library's fast path (fmus/tooling/c/loader.c), a base of :class:`Component`
    and of the FMI 3.0 face's class. Once initialised, the FMU's C entry library serves
    fmi2SetReal/fmi2GetReal from ``_buf`` and marks what :meth:`Component._mark` would; it
    enters Python once a step, through :meth:`_fast_step`, and once for a get of outputs that
    inputs set since made stale, through :meth:`_fast_refresh`."""

    _fast_error = None

    def _fast_connect(self):
        """(address of the value buffer, its length, one byte per buffer index: b"p" parameter,
        b"u" input that stales the outputs, b"n" other), or None: pythonfmu's path for every call."""
        return self._fast_layout(Component, _FAST_METHODS)

    def _fast_layout(self, base, methods):
        """:meth:`_fast_connect`'s result when the class has ``base``'s own ``methods``, else None."""
        cls = type(self)
        if any(getattr(cls, name) is not getattr(base, name) for name in methods):
            return None
        if self._buf.dtype != np.float64 or not self._buf.flags.c_contiguous:
            return None
        return self._buf.__array_interface__["data"][0], len(self._buf), b"".join(_FAST_KIND[k] for k in self._kind)

    def _fast_sync(self, marks):
        """Take the marks the entry library set (1: an input, 2: a parameter was set)."""
        if marks & 1:
            self._stale_output = True
        if marks & 2:
            self._stale_setup = True

    def _fast_status(self):
        """Initialised (_FAST_INITIALIZED) and outputs current (_FAST_CLEAN), as result bits."""
        return ((_FAST_INITIALIZED if self._initialized else 0)
                | (0 if self._stale_setup or self._stale_output else _FAST_CLEAN))

    def _fast_refresh(self, marks):
        """fmi2GetReal / fmi3GetFloat64 of stale outputs for the entry library: the marks taken,
        the outputs refreshed in the buffer (:meth:`Component._refresh`, as :meth:`get_real`
        does); the result bits of :meth:`_fast_step` (raised: the entry library takes pythonfmu's
        get, which refreshes again and reports the error)."""
        if marks & 1:
            self._stale_output = True
        if marks & 2:
            self._stale_setup = True
        try:
            self._refresh()
        except BaseException:
            return _FAST_RAISED
        return ((_FAST_MESSAGES if self.log_queue else 0) | (_FAST_INITIALIZED if self._initialized else 0)
                | (0 if self._stale_setup or self._stale_output else _FAST_CLEAN))

    def _fast_step(self, current_time, step_size, marks):
        """fmi2DoStep for the entry library, and the body of :meth:`Component.do_step` (one
        Python frame a step): the marks taken, the inputs evaluated when the step needs them,
        ``step()``, the time advanced, ``output()``. The result bits say discarded (a model
        error, logged), messages queued for the host's logger, raised (another error, logged and
        kept in ``_fast_error`` for pythonfmu's own fmi2DoStep to raise), and the status bits of
        :meth:`_fast_status`."""
        if marks & 1:  # as _fast_sync, inline: this runs every step
            self._stale_output = True
        if marks & 2:
            self._stale_setup = True
        ok = True
        try:
            if self._initialized and not (self.output_before_step and self.evaluate_inputs_before_step):
                self._stale_output = False  # step() uses no output() of the inputs set since
            if self._stale_setup or self._stale_output:
                self._refresh()
            self.step(current_time, step_size)
            self.time = current_time + step_size
            self.output()
            self._stale_output = False
        except _MODEL_ERRORS as err:
            self._report(err)
            ok = False
        except BaseException as err:
            if isinstance(err, Exception):  # a bug: logged where it is, then pythonfmu's own error status
                self._report(err)
            self._fast_error = err
            return _FAST_RAISED
        return ((0 if ok else _FAST_DISCARD) | (_FAST_MESSAGES if self.log_queue else 0)
                | (_FAST_INITIALIZED if self._initialized else 0)
                | (0 if self._stale_setup or self._stale_output else _FAST_CLEAN))


class _FmuState:
    """fmi2GetFMUstate/SetFMUstate of a :class:`Component` (and of the FMI 3.0 face's class),
    before the pythonfmu slave in its bases: the port arrays are restored in place (the FMI
    getters/setters hold references to them), every other attribute is deep-copied."""

    _NOT_STATE = ("vars", "log_queue", "p", "u", "y", "_buf", "_mv", "_kind")

    def _get_fmu_state(self):
        state = {k: v for k, v in vars(self).items() if k not in self._NOT_STATE}
        state = copy.deepcopy(state)
        state["_buf"] = self._buf.copy()
        return state

    # serialized state (fmi2SerializeFMUstate): pickle, since the state holds numpy arrays
    @staticmethod
    def _fmu_state_to_bytes(state):
        return pickle.dumps(state, protocol=pickle.HIGHEST_PROTOCOL)

    @staticmethod
    def _fmu_state_from_bytes(data):
        return pickle.loads(data)

    def _set_fmu_state(self, state):
        state = copy.deepcopy(state)
        self._buf[...] = state.pop("_buf")
        vars(self).update(state)


class Component(_FastPath, _FmuState, Fmi2Slave):
    """Base of a co-simulation component that dobsim builds into FMI 2.0 and FMI 3.0 FMUs.

    A subclass declares its ports as class attributes and implements three methods; ``dobsim
    build FILE.py`` makes an FMU of each standard from it (docs/components.md).

    Class attributes:

    * ``parameters``, ``inputs``, ``outputs``: tuples of :class:`Parameter`, :class:`Input`,
      :class:`Output` (value references in that order);
    * ``description``: one line, the model description's;
    * ``output_reads_inputs`` (True): set False when ``output()`` reads no input (a plant whose
      outputs are its state): setting an input then does not re-run ``output()``;
    * ``evaluate_inputs_before_step`` (True): set False for a sampled component whose ``step()``
      uses the sample its last ``output()`` took, not the inputs set just before the step;
    * ``output_before_step`` (True): set False when ``step()`` does not use what ``output()``
      computes (it reads ``self.u``, ``self.p`` and its own state, or does nothing): a step then
      runs ``output()`` once, after it, not also before it (the outputs are the same).

    In the methods, ``self.p[name]``, ``self.u[name]`` and ``self.y[name]`` are numpy arrays of the
    declared shape (0-d for scalars) over the FMU's value buffer: read with ``float(...)``, write
    in place (``self.y["u"][...] = value``). ``self.time`` is the current time [s]. Every other
    attribute the methods set is the component's state: FMU state get/set/serialize (rollback)
    deep-copies them, so keep them picklable (numbers, numpy arrays, plain objects).

    Errors: raise :class:`StepFailed` (or ``ValueError``, ``ArithmeticError``,
    ``numpy.linalg.LinAlgError``) when the component cannot go on: the step ends with fmi2Discard
    / fmi3Discard and the FMU logs, with status error, the message, the file, line and function of
    the code that raised it and the traceback's last frames. Any other exception is logged the
    same way and ends the call with pythonfmu's own error status.
    """
    inputs: tuple = ()
    outputs: tuple = ()
    parameters: tuple = ()
    description = ""
    #: a sampled component whose step() uses the sample its last output() took sets this False:
    #: do_step then skips evaluating the inputs set just before it
    evaluate_inputs_before_step = True
    #: a component whose output() does not read self.u (a plant whose outputs are its state)
    #: sets this False: setting an input then leaves the outputs valid (no output() re-run)
    output_reads_inputs = True
    #: a component whose step() does not use what output() computes (it reads self.u, self.p and
    #: its own state, or does nothing: a static law) sets this False: a step then runs output()
    #: once, after it, not also before it with the inputs just set
    output_before_step = True
    #: the model description's DefaultExperiment, a hint to hosts: dict(start=, stop=, step=)
    #: (any of them; seconds), e.g. the sample time of a discrete controller as ``step``
    experiment = None

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.author = "dobsim"
        self.default_experiment = _default_experiment(self.experiment)
        causalities = dict(p=Fmi2Causality.parameter, u=Fmi2Causality.input, y=Fmi2Causality.output)
        for group, item, view in self._allocate():
            integer = group == "p" and item.integer
            for ix, suffix in indices(view.shape):
                if group == "p":
                    variability = Fmi2Variability.tunable if item.tunable else Fmi2Variability.fixed
                else:
                    variability = Fmi2Variability.continuous
                var = (Integer if integer else Real)(
                    item.name + suffix, causality=causalities[group], variability=variability,
                    description=item.description, getter=self._getter(view, ix, integer),
                    setter=None if group == "y" else self._setter(view, ix))
                self.register_variable(var)
        _fast_register(self)

    def _allocate(self):
        """Lay out the value buffer and the state flags (shared by the FMI 2.0 and 3.0 faces).

        Returns [(group, item, view)] in value-reference order: group "p", "u" or "y", the
        declared Parameter/Input/Output, and its view into the buffer (declared shape)."""
        self._stale_setup = True   # parameters changed since setup()
        self._stale_output = True  # inputs changed since output()
        self._initialized = False  # after initialisation, parameters no longer re-run setup()
        # Every variable's value lives in one float buffer, indexed by value reference (the
        # registration order); p/u/y hold reshaped views of it, so get/set are array operations.
        groups = [("p", self.parameters), ("u", self.inputs), ("y", self.outputs)]
        shapes = [(g, item, tuple(np.shape(item.start)) if g == "p" else tuple(item.shape))
                  for g, items in groups for item in items]
        self._buf = np.zeros(sum(int(np.prod(shape)) for *_, shape in shapes))
        self.p, self.u, self.y = {}, {}, {}
        layout, off = [], 0
        for group, item, shape in shapes:
            n = int(np.prod(shape))
            view = self._buf[off:off + n].reshape(shape)
            if group != "y":
                view[...] = np.broadcast_to(np.asarray(item.start, dtype=float), shape)
            getattr(self, group)[item.name] = view
            layout.append((group, item, view))
            off += n
        # the per-call FMI paths index the buffer through a memoryview (Python floats in and
        # out, no array conversion) and look up what a set value reference invalidates
        self._mv = memoryview(self._buf)
        kind = {"p": _PARAMETER, "u": _INPUT if self.output_reads_inputs else _NOTHING, "y": _NOTHING}
        self._kind = [kind[g] for g, *_, sh in shapes for _ in range(int(np.prod(sh)))]
        self.time = 0.0
        return layout

    @staticmethod
    def _getter(arr, ix, integer=False):
        if integer:
            return lambda: int(arr[ix])
        return lambda: float(arr[ix])

    def _setter(self, arr, ix):
        def set_(value):
            self.set_real([self._index_of(arr, ix)], [value])
        return set_

    def _index_of(self, arr, ix):
        return int((arr.__array_interface__["data"][0] - self._buf.__array_interface__["data"][0]) // 8
                   + (np.ravel_multi_index(ix, arr.shape) if arr.shape else 0))

    # --- implemented by wrappers ------------------------------------------------------
    def setup(self):
        """Build the algorithm and set the initial state from ``self.p`` (and ``self.time``, the
        start time).

        Called when initialisation ends (and on a get before it, after parameters changed);
        raise ``ValueError`` naming a bad parameter to refuse it.
        """

    def output(self):
        """Write ``self.y`` from the current state (and ``self.u`` for direct feedthrough).

        Must not advance the state: hosts call it again whenever inputs change. Read only the
        inputs that the outputs' ``depends`` declare (a plant whose outputs are its state reads
        none and sets ``output_reads_inputs = False``).
        """

    def step(self, t, h):
        """Advance the state from t to t + h with ``self.u`` held.

        Parameters
        ----------
        t : float
            The communication point the step starts at [s].
        h : float
            The step size [s] (the host may vary it; a discrete component runs one sample per
            call and its rate is set in the system).
        """
        raise NotImplementedError

    def message(self, text, level="info"):
        """Log ``text`` through the FMI logger (both standards).

        Parameters
        ----------
        text : str
            The message.
        level : {"info", "warning", "error"}, optional
            Its status: ok, warning or error.
        """
        self.log(text, dict(info=Fmi2Status.ok, warning=Fmi2Status.warning,
                            error=Fmi2Status.error)[level])

    # --- FMI ---------------------------------------------------------------------------
    def _refresh(self):
        if self._stale_setup and not self._initialized:
            self.setup()
            self._stale_output = True
        self._stale_setup = False
        if self._stale_output:
            self.output()
            self._stale_output = False

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self.time = float(start_time)
        self._stale_setup = True  # setup() may depend on the start time

    def _mark(self, vrs):
        kind = self._kind
        for vr in vrs:
            k = kind[vr]
            if k is _PARAMETER:
                self._stale_setup = True
            elif k is _INPUT:
                self._stale_output = True

    def get_real(self, vrs):
        if self._stale_setup or self._stale_output:
            self._guard(self._refresh)
        return list(map(self._mv.__getitem__, vrs))

    def set_real(self, vrs, values):
        mv = self._mv
        for vr, value in zip(vrs, values):
            mv[vr] = value
        self._mark(vrs)

    def get_integer(self, vrs):
        return [int(self._mv[vr]) for vr in vrs]

    set_integer = set_real

    def exit_initialization_mode(self):
        self._guard(self._refresh)
        self._initialized = True

    def do_step(self, current_time, step_size):
        if self._fast_error is None:
            status = self._fast_step(current_time, step_size, 0)
            if not status & _FAST_RAISED:
                return not status & _FAST_DISCARD
        err = self._fast_error  # raised in _fast_step (now, or on the entry library's fast path)
        del self._fast_error
        raise err

    def _guard(self, fn):
        """Run fn; report a model error through the FMI logger and as StepFailed."""
        try:
            fn()
        except _MODEL_ERRORS as err:
            self._report(err)
            raise StepFailed(str(err)) from err
        except Exception as err:
            self._report(err)
            raise

    def _report(self, err):
        self.log(_describe(err, type(self), f"{self.instance_name} at t={self.time:g}"), Fmi2Status.error)


def _fast_register(component):
    """Leave the component just made for the FMU's entry library (fmus/tooling/c/loader.c), which
    takes the one this thread's instantiation made; weakly: a component made outside an FMU is
    not kept."""
    sys.__dict__.setdefault("_dobsim_fast", {})[threading.get_ident()] = weakref.ref(component)


def _default_experiment(experiment):
    """pythonfmu's DefaultExperiment of a Component's ``experiment`` dict (None: none)."""
    if experiment is None:
        return None
    unknown = set(experiment) - {"start", "stop", "step"}
    if unknown:
        raise ValueError(f"experiment: unknown key(s) {', '.join(sorted(unknown))}; expected start, stop, step")
    return DefaultExperiment(start_time=experiment.get("start"), stop_time=experiment.get("stop"),
                             step_size=experiment.get("step"))


def _describe(err, cls, head):
    """The log message of ``err`` raised in the code of ``cls``: a first line (``head``, the
    error and the file, line and function that raised it) and the traceback's last frames.

    The FMU's entry module (the component's file behind dobsim's preamble) records its source's
    name and line offset in ``__dobsim_source__``: frames in it name the user's file and line."""
    modules = [sys.modules.get(klass.__module__) for klass in cls.__mro__]  # FMI 3.0: the entry's class
    module = next((m for m in modules if hasattr(m, "__dobsim_source__")), modules[0])  # derives from it
    source = getattr(module, "__dobsim_source__", None)
    entry = getattr(module, "__file__", None)
    frames = []
    for fs in traceback.extract_tb(err.__traceback__):
        if _MACHINERY.search(fs.filename):
            continue
        ours = fs.filename == entry
        if ours and source is not None:
            name, line = source[0], fs.lineno - source[1]
        else:
            name, line = _PRIVATE.sub("dobsim/", fs.filename), fs.lineno
        frames.append((ours, name, line, fs.name, fs.line))
    what = str(err) if isinstance(err, StepFailed) else f"{type(err).__name__}: {err}"
    first = f"{head}: {what}"
    if frames:  # the innermost frame in the component's own file, else the innermost one
        _, name, line, func, _ = next((f for f in reversed(frames) if f[0]), frames[-1])
        first += f" ({name}:{line} in {func})"
    lines = [first]
    if frames:
        lines.append("Traceback (last frames, most recent call last):")
        for _, name, line, func, text in frames[-_FRAMES:]:
            lines.append(f'  File "{name}", line {line}, in {func}')
            if text:
                lines.append(f"    {text}")
    return "\n".join(lines)
