"""Declarative base for dobsim's pythonfmu wrappers.

A wrapper lists its ports and parameters as class attributes; this base registers
them as FMI scalar variables (vectors become ``name[1]``, ``name[2]``, matrices
``name[1,2]``), keeps their values in numpy arrays, and exposes the metadata the
build needs for units, descriptions and ModelStructure (``Output.depends``).

A subclass implements ``setup()`` (build the algorithm from parameter values,
called when initialisation ends) and ``step(t, h)`` (advance from t to t + h
with the inputs held, then write the outputs). Both read ``self.p[name]``,
``self.u[name]`` and write ``self.y[name]`` (numpy arrays of the declared shape).

This file is bundled into every FMU as ``fmus/_component.py``.
"""
from __future__ import annotations

import copy
import pickle
from dataclasses import dataclass

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status


@dataclass(frozen=True)
class Input:
    name: str
    shape: tuple = ()
    start: object = 0.0
    unit: str = ""
    description: str = ""


@dataclass(frozen=True)
class Output:
    name: str
    shape: tuple = ()
    unit: str = ""
    description: str = ""
    depends: tuple = ()  # names of inputs with direct feedthrough to this output


@dataclass(frozen=True)
class Parameter:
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
    """Raised by ``step`` when the component cannot continue (maps to fmi2Error)."""


_MODEL_ERRORS = (StepFailed, ValueError, ArithmeticError, np.linalg.LinAlgError)
# what setting a value reference invalidates
_NOTHING, _PARAMETER, _INPUT = "nothing", "parameter", "input"


class Component(Fmi2Slave):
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

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.author = "dobsim"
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
        """Build the algorithm and its initial state from ``self.p``."""

    def output(self):
        """Write ``self.y`` from the current state and ``self.u``; must not advance state."""

    def step(self, t, h):
        """Advance the state from t to t + h [s] with ``self.u`` held."""
        raise NotImplementedError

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
        try:
            if not self.evaluate_inputs_before_step and self._initialized:
                self._stale_output = False
            if self._stale_setup or self._stale_output:
                self._refresh()
            self.step(current_time, step_size)
            self.time = current_time + step_size
            self.output()
            self._stale_output = False
        except _MODEL_ERRORS as err:
            self._report(err)
            return False
        return True

    def _guard(self, fn):
        """Run fn; report a model error through the FMI logger and as StepFailed."""
        try:
            fn()
        except _MODEL_ERRORS as err:
            self._report(err)
            raise StepFailed(str(err)) from err

    def _report(self, err):
        self.log(f"{self.instance_name} at t={self.time:g}: {err}", Fmi2Status.error)

    # fmi2GetFMUstate/SetFMUstate: the port arrays are restored in place (the FMI
    # getters/setters hold references to them), every other attribute is deep-copied.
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
