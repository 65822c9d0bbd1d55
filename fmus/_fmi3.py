"""FMI 3.0 co-simulation face of dobsim's wrappers (pythonfmu3).

A wrapper declares its ports once, as a :class:`fmus._component.Component`;
:func:`fmi3_class` makes the FMI 3.0 slave of it. The slave runs the wrapper's own
``setup``/``output``/``step`` on the same value buffer with Component's own methods for
refreshing, stepping, error reporting and FMU state, so both standards compute the same
numbers. Only the FMI face differs:

* value reference 0 is the independent variable ``time`` (FMI 3.0 requires one); the FMU's
  entry library sets it to fmi3EnterInitializationMode's startTime, which pythonfmu3 does
  not pass on;
* every port or parameter is one variable, value references 1.. in declaration order
  (parameters, inputs, outputs); a vector or matrix is an FMI 3.0 array (one value
  reference, one ``<Dimension>`` per axis, values row-major as numpy stores them);
* integer parameters are ``Int32`` (FMI 2.0 ``Integer``), all else ``Float64``;
* a failed step returns ``fmi3Discard`` with ``terminateSimulation = true`` (the FMI 2.0
  FMUs return ``fmi2Discard``), after logging the reason with status error.

This file is bundled into every FMI 3.0 FMU as ``fmus/_fmi3.py`` of its private package.
"""
from __future__ import annotations

from array import array

from pythonfmu3 import (
    Dimension,
    Float64,
    Fmi3Causality,
    Fmi3Slave,
    Fmi3Variability,
    Int32,
)
from pythonfmu3.enums import Fmi3Status
from pythonfmu3.fmi3slave import Fmi3StepResult

from dobsim.fmus._component import (_FAST_METHODS, Component, _default_experiment, _fast_register, _FastPath,
                                    _FmuState)

TIME_VR = 0
_CAUSALITY = dict(p=Fmi3Causality.parameter, u=Fmi3Causality.input, y=Fmi3Causality.output)
_STEP_OK = Fmi3StepResult()
_STEP_FAILED = Fmi3StepResult(status=Fmi3Status.discard, terminateSimulation=True)

# Component's members that belong to its FMI 2.0 face; every other one (buffer layout,
# refresh, get/set on buffer indices, stepping, error reporting) is used unchanged, and the
# fast path and FMU state are the bases both faces share
_FMI2_ONLY = {"__init__", "__dict__", "__weakref__", "__module__", "__qualname__", "__doc__",
              "_getter", "_setter", "_index_of", "do_step"}


class Component3(_FastPath, _FmuState, Fmi3Slave):
    """FMI 3.0 slave running a Component's algorithm (see the module docstring)."""

    locals().update({k: v for k, v in vars(Component).items() if k not in _FMI2_ONLY})
    _NOT_STATE = Component._NOT_STATE + ("_index_cache", "_slices")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.author = "dobsim"
        self.default_experiment = _default_experiment(self.experiment)
        self.register_variable(Float64("time", causality=Fmi3Causality.independent,
                                       variability=Fmi3Variability.continuous,
                                       description="simulation time", unit="s",
                                       getter=lambda: self.time, setter=lambda v: None))
        self._slices = [None]  # value reference -> buffer indices (None: time)
        self._float_vrs = {TIME_VR}
        first = 0
        for group, item, view in self._allocate():  # views are consecutive in the buffer
            integer = group == "p" and item.integer
            if group == "p":
                variability = Fmi3Variability.tunable if item.tunable else Fmi3Variability.fixed
            else:
                variability = Fmi3Variability.continuous
            dims = [Dimension(start=str(n)) for n in view.shape]
            idx = list(range(first, first + view.size))
            first += view.size
            var = (Int32 if integer else Float64)(
                item.name, causality=_CAUSALITY[group], variability=variability,
                description=item.description, dimensions=dims,
                getter=lambda idx=idx: self._buf[idx].tolist(), setter=lambda v: None)
            self.register_variable(var)
            if not integer:
                self._float_vrs.add(var.value_reference)
            self._slices.append(idx)
        self._index_cache = {}
        _fast_register(self)

    def _indices(self, vrs, floats):
        """Buffer indices (a list) of the values of vrs (a tuple), checked for the variables' type."""
        idx = self._index_cache.get((vrs, floats))
        if idx is None:
            for vr in vrs:
                if not 0 <= vr < len(self._slices) or (vr in self._float_vrs) != floats:
                    kind = "Float64" if floats else "Int32"
                    raise TypeError(f"{self.instance_name}: value reference {vr} is not a {kind} variable")
            # a list, as pythonfmu hands Component's get/set methods their value references
            idx = [i for vr in vrs for i in self._slices[vr]]
            self._index_cache[(vrs, floats)] = idx
        return idx

    # --- FMI 3.0 get/set: whole arrays per value reference, row-major --------------------
    def get_float64(self, vrs):
        vrs = tuple(vrs)
        if TIME_VR in vrs:
            return [v for vr in vrs for v in ([self.time] if vr == TIME_VR else self.get_float64([vr]))]
        return self.get_real(self._indices(vrs, True))

    def set_float64(self, vrs, values):
        vrs = tuple(vrs)
        if TIME_VR in vrs:
            if vrs != (TIME_VR,) or self._initialized:
                raise TypeError(f"{self.instance_name}: time (value reference 0) cannot be set")
            # the entry library's way of passing fmi3EnterInitializationMode's startTime on
            self.setup_experiment(values[0])
            return
        self.set_real(self._indices(vrs, True), values)

    def get_int32(self, vrs):
        return self.get_integer(self._indices(tuple(vrs), False))

    def set_int32(self, vrs, values):
        self.set_integer(self._indices(tuple(vrs), False), values)

    def do_step(self, current_time, step_size):
        return _STEP_OK if Component.do_step(self, current_time, step_size) else _STEP_FAILED

    def _fast_connect(self):
        """Component's layout for the entry library's fast path, and per value reference the first
        buffer index and count of its values (count -1: time and Int32 ones, pythonfmu3's path)."""
        layout = self._fast_layout(Component3, _FAST_METHODS + ("get_float64", "set_float64", "_indices"))
        if layout is None:
            return None
        runs = array("q")
        for vr, idx in enumerate(self._slices):
            fast = idx is not None and vr in self._float_vrs
            runs.extend((idx[0] if fast and idx else 0, len(idx) if fast else -1))
        return (*layout, runs.tobytes())


def fmi3_class(wrapper):
    """The FMI 3.0 slave class of a Component subclass ``wrapper`` (same name and ports).

    The wrapper's own class attributes and methods (those of every class between it and
    Component) are carried over onto :class:`Component3`."""
    mro = wrapper.__mro__
    attrs = {}
    for klass in reversed(mro[:mro.index(Component)]):
        attrs.update({k: v for k, v in vars(klass).items() if k not in ("__dict__", "__weakref__")})
    return type(wrapper.__name__, (Component3,), attrs)
