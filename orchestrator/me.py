"""Model Exchange: FMI 2.0 and 3.0 ME instances integrated by dobsim between communication points.

:class:`InstanceME2` (and :class:`InstanceME3`) has the methods of a co-simulation instance
(:class:`~dobsim.orchestrator.fmu.Instance2`), so the masters step it like any other
component: :meth:`InstanceME2.do_step` integrates the continuous states from t to t + h with the
inputs held (the values the master set before the step), running the FMI 2.0 event loop on the
way (FMI 2.0 section 3.1):

- time events: the integrator stops at ``nextEventTime``;
- state events: a sign change of an event indicator, located by CVODE's root finding (the fixed
  step solvers: at the end of the step where the sign changed, as FMPy's Euler does);
- step events: ``fmi2CompletedIntegratorStep`` asking for Event Mode (after each integration
  to a communication point or an event, unless ``completedIntegratorStepNotNeeded``);

at an event: fmi2EnterEventMode, fmi2NewDiscreteStates until ``newDiscreteStatesNeeded`` is
false, fmi2EnterContinuousTimeMode, then the integrator restarts from the FMU's (possibly
re-initialised) states and nominals. ``terminateSimulation`` from either call ends the run
where the FMU asked (:attr:`ended_at`, as for a co-simulation FMU that ends itself).

Solvers (:data:`SOLVERS`): ``"cvode"`` (SUNDIALS CVODE, BDF with a dense Newton solver, from
the libraries fmpy ships; FMPy's defaults: rtol 1e-5, atol rtol times each state's nominal,
maximum step (stop - start) / 50), ``"euler"`` (explicit Euler, FMPy's) and ``"rk4"`` (the
classical Runge-Kutta method), the fixed-step ones at ``solver_step`` (default: the communication
step, which must be a whole multiple of it).

The step with its event loop runs in compiled code (orchestrator/_me.c, state in :class:`_MeStep`)
when the extension is built and the solver class's ``compiled`` is true: one call per macro step
from the Python loop, none from the compiled kernel (which steps ME components through it). The
Python code here is the reference it is held to, bit for bit.
"""
from __future__ import annotations

import ctypes
import math
import struct
from dataclasses import dataclass, replace

import numpy as np
import sys

from fmpy.fmi2 import FMU2Model, fmi2EventInfo, fmi2False, fmi2Warning
from fmpy.fmi3 import FMU3Model

from dobsim.errors import FMUError
from dobsim.orchestrator import fmu as _fmu
from dobsim.orchestrator.fmu import Instance, Instance2, Instance3
from dobsim.orchestrator.problems import SSPError

SOLVERS = ("cvode", "euler", "rk4")
INTERFACES = ("me", "cs")
_DBL = ctypes.POINTER(ctypes.c_double)
CV_TSTOP_RETURN = 1  # cvode.h (fmpy binds CV_ROOT_RETURN only)


@dataclass(frozen=True)
class SolverOptions:
    """How an ME component is integrated.

    Parameters
    ----------
    solver : {'cvode', 'euler', 'rk4'}
    rtol : float
        CVODE relative tolerance (FMPy's default 1e-5).
    atol : float, optional
        CVODE absolute tolerance; None: rtol times each state's nominal (as FMPy).
    step : float, optional
        The fixed step of Euler and RK4 [s]; None: the communication step.
    max_step : float
        CVODE's largest step [s] (FMPy: (stop - start) / 50).
    """
    solver: str = "cvode"
    rtol: float = 1e-5
    atol: float | None = None
    step: float | None = None
    max_step: float = math.inf


def solver_options(solver=None, rtol=None, atol=None, step=None, span=None, h=None):
    """Checked :class:`SolverOptions` (SSPError naming the bad value).

    Parameters
    ----------
    solver : str, optional
        One of :data:`SOLVERS` (default 'cvode').
    rtol, atol : float, optional
        CVODE tolerances (> 0).
    step : float, optional
        Euler / RK4 step [s] (> 0).
    span : float, optional
        Length of the run [s]: CVODE's maximum step is a fiftieth of it.
    h : float, optional
        The communication step [s], a whole multiple of ``step``.

    Returns
    -------
    SolverOptions
    """
    solver = solver or "cvode"
    if solver not in SOLVERS:
        raise SSPError(f"solver must be one of {', '.join(SOLVERS)}, got {solver!r}")
    for name, value in (("rtol", rtol), ("atol", atol), ("solver step", step)):
        if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise SSPError(f"{name} must be a positive, finite number, got {value!r}")
    if step is not None and h is not None and abs(round(h / step) * step - h) > 1e-9 * h:
        raise SSPError(f"the communication step {h:g} s is not a whole multiple of the solver step {step:g} s")
    return SolverOptions(solver, float(rtol) if rtol is not None else 1e-5,
                         float(atol) if atol is not None else None, float(step) if step is not None else None,
                         span / 50 if span else math.inf)


def interfaces(components, chosen=None):
    """The interface each component runs with: {name: 'cs' | 'me'}.

    Parameters
    ----------
    components : dict
        {name: FmuModel}.
    chosen : str or dict, optional
        None: co-simulation when the FMU offers it, else Model Exchange. 'me' / 'cs': that
        interface for every component that offers it (the others keep theirs; at least one must
        offer it). {component: 'me' | 'cs'}: for those components, which must offer it.

    Returns
    -------
    dict

    Raises
    ------
    SSPError
        An unknown interface or component, or an interface not offered.
    """
    def offers(fmu, want):
        return fmu.model_exchange if want == "me" else fmu.co_simulation

    def name_of(want):
        return "Model Exchange" if want == "me" else "Co-Simulation"
    per = chosen if isinstance(chosen, dict) else {}
    for name, want in [(None, chosen)] if isinstance(chosen, str) or chosen is None else per.items():
        if want is not None and want not in INTERFACES:
            raise SSPError(f"{'component ' + repr(name) + ': ' if name else ''}interface must be 'me' or 'cs', "
                           f"got {want!r}")
        if name is not None and name not in components:
            raise SSPError(f"interface given for unknown component {name!r} (components: {', '.join(components)})")
        if name is not None and not offers(components[name], want):
            raise SSPError(f"component {name!r}: {components[name].label} offers no {name_of(want)} interface")
    if isinstance(chosen, str) and not any(offers(f, chosen) for f in components.values()):
        raise SSPError(f"interface {chosen!r}: no component offers {name_of(chosen)} ("
                       + ", ".join(f"{n}: {f.label}" for n, f in components.items()) + ")")
    result = {}
    for name, fmu in components.items():
        want = per.get(name, chosen if isinstance(chosen, str) else None)
        if want is None or not offers(fmu, want):
            want = "cs" if fmu.co_simulation else "me"
        result[name] = want
    return result


def open_instance(name, fmu, folder, interface="cs", solver=None):
    """The instance of ``fmu`` for its FMI version and the interface chosen, loaded.

    Parameters
    ----------
    name : str
        The component (instance) name.
    fmu : FmuModel
    folder : Path, optional
        Unused (the FMU is unpacked once per process).
    interface : {'cs', 'me'}
        Co-Simulation (:func:`orchestrator.fmu.open_instance`) or Model Exchange integrated by
        dobsim (:class:`InstanceME2`).
    solver : SolverOptions, optional
        Model Exchange: the integrator.

    Returns
    -------
    Instance2, Instance3 or InstanceME2
    """
    if interface == "me":
        return (InstanceME3 if fmu.fmi_version.startswith("3.") else InstanceME2)(name, fmu, folder, solver)
    return _fmu.open_instance(name, fmu, folder)


class _MeCvode(ctypes.Structure):
    """orchestrator/_me.c's MeCvode: what its CVODE callbacks call, and the first failure."""
    _fields_ = [("c", ctypes.c_void_p), ("set_time", ctypes.c_void_p), ("set_x", ctypes.c_void_p),
                ("get_dx", ctypes.c_void_p), ("get_z", ctypes.c_void_p), ("data", ctypes.c_void_p),
                ("nx", ctypes.c_size_t), ("nz", ctypes.c_size_t), ("status", ctypes.c_int), ("failed", ctypes.c_int)]


_P, _I, _D = ctypes.c_void_p, ctypes.c_int64, ctypes.c_double


class _MeStep(ctypes.Structure):
    """orchestrator/_me.c's MeStep: an ME instance's compiled step (functions, integrator,
    state, the last step's outcome); ``size`` of ``me_addresses()`` checks the layout."""
    _fields_ = [("cb", _MeCvode), ("fmi3", _I), ("solver", _I), ("step_events", _I), ("reset_every_step", _I),
                ("get_x", _P), ("nominals", _P), ("enter_event", _P), ("update", _P), ("enter_ct", _P),
                ("completed", _P), ("mem", _P), ("y", _P), ("abstol", _P), ("py", _P), ("patol", _P),
                ("cvode", _P), ("reinit", _P), ("set_stop", _P), ("svtol", _P), ("rtol", _D), ("atol", _D),
                ("hs", _D), ("x", _P), ("z", _P), ("work", _P), ("next_defined", _I), ("next_event", _D),
                ("events", _I), ("time", _D), ("inputs_changed", _I), ("code", _I), ("kind", _I), ("call", _I),
                ("status", _I), ("t1", _D), ("t2", _D), ("ended_at", _D)]


# the calls _me.c names a failure by (the keys of the instances' F), and its kinds of failure
CALLS = ("set_time", "set_x", "get_dx", "get_z", "get_x", "nominals", "enter_event", "update", "enter_ct", "completed")
MF_CALL, MF_CALL_RANGE, MF_CVODE, MF_ITERATIONS, MF_PAST, MF_STEP = range(1, 7)


def _native():
    """orchestrator/_me.c's functions and addresses, or None (extension not built, or another layout)."""
    try:
        from dobsim.orchestrator import _kernel
    except ImportError:
        return None
    if not hasattr(_kernel, "me_addresses"):
        return None
    addresses = _kernel.me_addresses()
    if addresses["size"] != ctypes.sizeof(_MeStep):
        return None
    return _kernel, addresses


def _address(f):
    return ctypes.cast(f, ctypes.c_void_p).value or 0


class _ModelExchange:
    """What the FMI 2.0 and FMI 3.0 Model Exchange instances share: the stepping with the event
    loop (see the module), over the version's functions named in ``F``.

    Parameters
    ----------
    name : str
        The component (instance) name, passed to fmi2Instantiate.
    fmu : FmuModel
    folder : Path, optional
        Unused (the FMU is unpacked once per process).
    options : SolverOptions, optional
        The integrator (default: CVODE with FMPy's tolerances).
    """
    interface = "me"

    # the instance's state lives in its _MeStep (shared with the compiled step)
    next_event = property(lambda self: self._st.next_event if self._st.next_defined else None,
                          lambda self, v: setattr(self._st, "next_defined", v is not None) or setattr(
                              self._st, "next_event", 0.0 if v is None else float(v)),
                          doc="nextEventTime [s] when defined, else None")
    events = property(lambda self: self._st.events, lambda self, v: setattr(self._st, "events", v),
                      doc="events handled after initialization")
    time = property(lambda self: self._st.time, lambda self, v: setattr(self._st, "time", float(v)),
                    doc="the FMU's time [s]")
    _inputs_changed = property(lambda self: bool(self._st.inputs_changed),
                               lambda self, v: setattr(self._st, "inputs_changed", bool(v)))

    def __init__(self, name, fmu, folder, options=None):
        self._st = _MeStep()
        self._native = None  # (extension, addresses) once the compiled step is set up
        me = fmu.md.modelExchange
        self._open(name, replace(fmu, model_identifier=me.modelIdentifier), folder)
        self.options = options or SolverOptions()
        self.nx = int(fmu.md.numberOfContinuousStates or 0)
        self.nz = int(fmu.md.numberOfEventIndicators or 0)
        self.step_events = bool(me.needsCompletedIntegratorStep)  # fmpy reads both versions' attribute into it
        self.next_event = None  # nextEventTime [s] when defined
        self.events = 0         # events handled after initialization
        self.solver = None
        self._inputs_changed = False
        self.time = 0.0

    def exit_initialization(self):
        """fmiXExitInitializationMode, the event iteration at the start time, Continuous-Time
        Mode, and the integrator set up on the initial states.

        Raises
        ------
        FMUError
            A call failed, or the FMU asked to end during its initial event iteration.
        """
        self.call(self.F["exit_init"])
        if self._event_iteration(self.time):
            self.fault(f"{self.F['update']}(t={self.time:.9g}) after initialization", "terminateSimulation")
        self.call(self.F["enter_ct"])
        self.solver = (CVode if self.options.solver == "cvode" else FixedStep)(self)
        self._inputs_changed = False
        self._native = self.solver.native

    def write(self, port):
        """Set a port's variables (an input change restarts the integrator at the next step).

        Parameters
        ----------
        port : Port
            The variables and their values.
        """
        super().write(port)
        self._inputs_changed = True

    def do_step(self, t, h):
        """Integrate from t to t + h with the inputs held, handling every event on the way.

        Parameters
        ----------
        t : float
            Current communication point [s].
        h : float
            Communication step size [s].

        Returns
        -------
        bool
            True (the FMU's outputs are those of t + h, or of :attr:`ended_at` when it asked
            to end inside the step).

        Raises
        ------
        FMUError
            An FMU call or the integrator failed.
        """
        if getattr(self, "_coupled", None):  # integrated with other components (couple)
            return coupled_step(self, t, h)
        if self._native is not None:  # the same step in compiled code (orchestrator/_me.c)
            code = self._native[0].me_step(ctypes.addressof(self._st), t, h)
            if code < 0:
                self._raise_fault()
            if code == 1:
                self.ended_at = self._st.ended_at
            return True
        return _python_step(self, t, h)

    def _raise_fault(self):
        """Raise the error of the compiled step's fault, as the Python code raises it."""
        st, F = self._st, self.F
        kind, name, t1, t2 = st.kind, F[CALLS[st.call]], st.t1, st.t2
        if kind == MF_CALL:
            self.fault(f"{name}(t={t1:.9g})", st.status)
        if kind == MF_CALL_RANGE:
            self.fault(f"{name}(t={t1:.9g} .. {t2:.9g})", st.status)
        if kind == MF_CVODE:
            what = (f"CVode(t={t1:.9g}, tout={t2:.9g})", "CVodeReInit", "CVodeSetStopTime", "CVodeSVtolerances")
            self.solver._ok(st.status, what[st.call])
        if kind == MF_ITERATIONS:
            flag = "discreteStatesNeedUpdate" if self.fmi3 else "newDiscreteStatesNeeded"
            self.fault(f"{name}(t={t1:.9g})", f"{flag} after 10000 iterations")
        if kind == MF_PAST:
            self.fault(f"{name}(t={t1:.9g})", f"nextEventTime {t2:.9g} in the past")
        if kind == MF_STEP:
            raise SSPError(f"component {self.name!r}: the communication step {t1:g} s is not a "
                           f"multiple of the solver step {t2:g} s")
        self.fault("the compiled Model Exchange step", f"unknown failure {kind}")

    def kernel_unsupported(self):
        """Why the compiled kernel cannot step this instance (None when it can: the compiled
        step is available for its solver).

        Returns
        -------
        str or None
        """
        if getattr(self, "_coupled", None):
            return "coupled with other components (--couple): integrated by the Python kernel"
        cls = CVode if self.options.solver == "cvode" else FixedStep
        if not cls.compiled or _native() is None:
            return "its Model Exchange step is not compiled (the Python kernel integrates it)"
        return None

    def kernel_functions(self, functions, has_inputs):
        """The function addresses the compiled kernel calls for this instance: the FMU's, with
        its doStep (and FMI 2.0 status queries) replaced by the compiled ME step, which is
        registered under the instance's pointer.

        Parameters
        ----------
        functions : tuple of int
            ``kernel.function_addresses`` of the FMU's library.
        has_inputs : bool
            The kernel sets inputs before every step (the integrator restarts each step, as
            :meth:`write` makes it in the Python loop).

        Returns
        -------
        tuple of int
        """
        lib, a = self._native or _native()
        self._st.reset_every_step = bool(has_inputs)
        lib.me_register(ctypes.cast(self.c, ctypes.c_void_p).value, ctypes.addressof(self._st))
        f = list(functions)
        if self.fmi3:
            f[6] = a["do_step3"]
        else:
            f[6], f[7], f[8] = a["do_step2"], a["boolean_status2"], a["real_status2"]
        return tuple(f)

    def kernel_stopped(self, code, detail):
        """The compiled kernel stopped at this instance: raise its fault as the Python loop
        does, or give the time it ended at.

        Parameters
        ----------
        code : int
            The kernel's stop code.
        detail : object
            The kernel's detail (for TERMINATED: the macro step's end).

        Returns
        -------
        object
            ``detail``, or the time the FMU ended at (TERMINATED).
        """
        if self._st.code < 0:
            self._raise_fault()
        if self._st.code == 1:
            self.ended_at = self._st.ended_at
            return self._st.ended_at
        return detail

    def free(self):
        """Forget the compiled kernel's registration, then free the instance (see the base class)."""
        native = _native()
        if native is not None and getattr(self, "c", None):
            native[0].me_register(ctypes.cast(self.c, ctypes.c_void_p).value, 0)
        super().free()

    def restart(self, t):
        """Start the integrator again at t from the FMU's states (after an FMU state was set).

        Parameters
        ----------
        t : float
            The time of the restored state [s].
        """
        self.time = float(t)
        if self.solver is not None:
            self.solver.reset(self.time)

    def get_state(self):
        """The serialized FMU state, preceded by the next time event the FMU announced (which is
        the host's to keep in Model Exchange): 1 byte defined, 8 bytes float64.

        Returns
        -------
        bytes
        """
        head = struct.pack("<?d", self.next_event is not None, self.next_event or 0.0)
        return head + super().get_state()

    def set_state(self, data):
        """Restore a state of :meth:`get_state`; the integrator restarts from it at the time given
        to :meth:`restart` (the master's, which knows the snapshot's time).

        Parameters
        ----------
        data : bytes
            As :meth:`get_state` returns it.
        """
        n = struct.calcsize("<?d")
        defined, next_event = struct.unpack("<?d", data[:n])
        self.next_event = next_event if defined else None
        super().set_state(data[n:])


def _python_step(inst, t, h):
    """:meth:`_ModelExchange.do_step` in Python, the reference the compiled step is held to:
    integrate ``inst`` (an ME instance or a :class:`Coupled` group) from t to t + h [s] with the
    inputs held, every event on the way handled; True."""
    end = t + h
    if inst._inputs_changed:  # the right-hand side may jump with the inputs: restart there
        inst.solver.reset(t)
        inst._inputs_changed = False
    now = t
    while True:
        target, time_event = end, False
        if inst.next_event is not None and inst.next_event <= end + 1e-12 * max(1.0, abs(end)):
            # within rounding of the step's end: the event's own time (t + h may round below it)
            target, time_event = inst.next_event, True
        state_event, now = inst.solver.advance(now, target, time_event)
        inst.time = now
        time_event = time_event and now >= target
        step_event = False
        if inst.step_events:
            step_event, terminate = inst._completed_step(now)
            if terminate:
                inst.ended_at = now
                return True
        if state_event or time_event or step_event:
            inst.events += 1
            inst.call(inst.F["enter_event"], what=f"{inst.F['enter_event']}(t={now:.9g})")
            if inst._event_iteration(now):
                inst.ended_at = now
                return True
            inst.call(inst.F["enter_ct"], what=f"{inst.F['enter_ct']}(t={now:.9g})")
            inst.solver.reset(now)
        if now >= end:
            return True


class InstanceME2(_ModelExchange, Instance2):
    """An FMI 2.0 Model Exchange instance stepped like a co-simulation one (see the module).

    Parameters
    ----------
    name : str
        The component (instance) name, passed to fmi2Instantiate.
    fmu : FmuModel
    folder : Path, optional
        Unused (the FMU is unpacked once per process).
    options : SolverOptions, optional
        The integrator (default: CVODE with FMPy's tolerances).
    """
    SLAVE = _fmu.loaded_once(FMU2Model)
    F = dict(set_time="fmi2SetTime", set_x="fmi2SetContinuousStates", get_x="fmi2GetContinuousStates",
             get_dx="fmi2GetDerivatives", get_z="fmi2GetEventIndicators", nominals="fmi2GetNominalsOfContinuousStates",
             exit_init="fmi2ExitInitializationMode", update="fmi2NewDiscreteStates",
             enter_event="fmi2EnterEventMode", enter_ct="fmi2EnterContinuousTimeMode",
             completed="fmi2CompletedIntegratorStep")

    def _open(self, name, fmu, folder):
        Instance2.__init__(self, name, fmu, folder)

    def instantiate(self, start, stop=None):
        """fmi2Instantiate (Model Exchange) and fmi2SetupExperiment.

        Parameters
        ----------
        start : float
            Start time [s].
        stop : float, optional
            Stop time [s]; None leaves it undefined.

        Raises
        ------
        FMUError
            fmi2Instantiate returned NULL, or fmi2SetupExperiment failed.
        """
        super().instantiate(start, stop)
        self.time = float(start)

    def _event_iteration(self, t):
        """fmi2NewDiscreteStates until no new discrete states are needed (Event Mode at t);
        True when the FMU asked to end."""
        info = fmi2EventInfo()
        for _ in range(10000):  # a bound: an FMU that never settles is a fault, not a hang
            info.newDiscreteStatesNeeded = fmi2False
            self.call("fmi2NewDiscreteStates", ctypes.byref(info), what=f"fmi2NewDiscreteStates(t={t:.9g})")
            if info.terminateSimulation:
                return True
            if not info.newDiscreteStatesNeeded:
                break
        else:
            self.fault(f"fmi2NewDiscreteStates(t={t:.9g})", "newDiscreteStatesNeeded after 10000 iterations")
        self.next_event = float(info.nextEventTime) if info.nextEventTimeDefined else None
        if self.next_event is not None and self.next_event < t:
            self.fault(f"fmi2NewDiscreteStates(t={t:.9g})", f"nextEventTime {self.next_event:.9g} in the past")
        return False

    def _completed_step(self, t):
        """fmi2CompletedIntegratorStep: (enter Event Mode, terminate)."""
        enter, terminate = ctypes.c_int(0), ctypes.c_int(0)
        self.call("fmi2CompletedIntegratorStep", 1, ctypes.byref(enter), ctypes.byref(terminate),
                  what=f"fmi2CompletedIntegratorStep(t={t:.9g})")
        return bool(enter.value), bool(terminate.value)


class InstanceME3(_ModelExchange, Instance3):
    """An FMI 3.0 Model Exchange instance (fmi3InstantiateModelExchange) stepped like a
    co-simulation one (see the module); values and arrays as :class:`~dobsim.orchestrator.fmu.Instance3`.

    Parameters
    ----------
    name : str
        The component (instance) name, passed to fmi3InstantiateModelExchange.
    fmu : FmuModel
    folder : Path, optional
        Unused (the FMU is unpacked once per process).
    options : SolverOptions, optional
        The integrator (default: CVODE with FMPy's tolerances).
    """
    SLAVE = _fmu.loaded_once(FMU3Model)
    F = dict(set_time="fmi3SetTime", set_x="fmi3SetContinuousStates", get_x="fmi3GetContinuousStates",
             get_dx="fmi3GetContinuousStateDerivatives", get_z="fmi3GetEventIndicators",
             nominals="fmi3GetNominalsOfContinuousStates", exit_init="fmi3ExitInitializationMode",
             update="fmi3UpdateDiscreteStates", enter_event="fmi3EnterEventMode",
             enter_ct="fmi3EnterContinuousTimeMode", completed="fmi3CompletedIntegratorStep")

    def _open(self, name, fmu, folder):
        Instance.__init__(self, name, fmu, folder)
        self._arrays = {}
        self.event_mode = self.early_return_allowed = False  # co-simulation capabilities: none here
        self.events = 0

    def instantiate(self, start, stop=None):
        """fmi3InstantiateModelExchange (no visible UI, logging on).

        Parameters
        ----------
        start : float
            Start time [s], given at fmi3EnterInitializationMode.
        stop : float, optional
            Stop time [s]; None leaves it undefined.

        Raises
        ------
        FMUError
            fmi3InstantiateModelExchange returned NULL.
        """
        saved_path = list(sys.path)
        try:
            self.slave.instantiate(loggingOn=True, logMessage=self._logger3)
        except Exception:
            tail = " | ".join(m for m in self.log[-3:] if m)
            raise FMUError(f"component {self.name!r}: fmi3InstantiateModelExchange returned NULL (instantiationToken "
                           f"{self.fmu_model.guid}, modelIdentifier {self.fmu_model.model_identifier})"
                           + (f": {tail}" if tail else "")) from None
        finally:
            sys.path[:] = saved_path
        self.c, self.alive = self.slave.component, True
        self._start, self._stop = float(start), stop
        self.time = float(start)

    def _event_iteration(self, t):
        """fmi3UpdateDiscreteStates until discreteStatesNeedUpdate is false; True when the FMU asked to end."""
        flags = [ctypes.c_bool() for _ in range(5)]  # again, terminate, nominals, values, next defined
        next_time = ctypes.c_double()
        for _ in range(10000):
            self.call("fmi3UpdateDiscreteStates", *map(ctypes.byref, flags), ctypes.byref(next_time),
                      what=f"fmi3UpdateDiscreteStates(t={t:.9g})")
            if flags[1].value:
                return True
            if not flags[0].value:
                break
        else:
            self.fault(f"fmi3UpdateDiscreteStates(t={t:.9g})", "discreteStatesNeedUpdate after 10000 iterations")
        self.next_event = float(next_time.value) if flags[4].value else None
        if self.next_event is not None and self.next_event < t:
            self.fault(f"fmi3UpdateDiscreteStates(t={t:.9g})", f"nextEventTime {self.next_event:.9g} in the past")
        return False

    def _completed_step(self, t):
        """fmi3CompletedIntegratorStep: (enter Event Mode, terminate)."""
        enter, terminate = ctypes.c_bool(False), ctypes.c_bool(False)
        self.call("fmi3CompletedIntegratorStep", True, ctypes.byref(enter), ctypes.byref(terminate),
                  what=f"fmi3CompletedIntegratorStep(t={t:.9g})")
        return enter.value, terminate.value


class _Solver:
    """What the ME solvers share: the FMU's ME functions and the event indicators."""

    def __init__(self, inst):
        self.inst, self.nx, self.nz = inst, inst.nx, inst.nz
        fn, c = inst._fn, inst.c
        self.F = F = inst.F
        self._set_time, self._set_x, self._get_x = fn[F["set_time"]], fn[F["set_x"]], fn[F["get_x"]]
        self._get_dx, self._get_z, self._get_nominal = fn[F["get_dx"]], fn[F["get_z"]], fn[F["nominals"]]
        self.c = c
        self.z = np.zeros(self.nz)
        self._pz = self.z.ctypes.data_as(_DBL)
        self.native = None  # (extension, addresses) when the compiled step runs this solver

    def _native_step(self, solver):
        """Fill the instance's _MeStep with the FMU's functions (the compiled step's part shared
        by the solvers); the extension and its addresses, or None when it is not built."""
        native = _native() if self.compiled else None
        if native is None:
            return None
        st, inst, fn, F = self.inst._st, self.inst, self.inst._fn, self.F
        st.cb.c = ctypes.cast(self.c, ctypes.c_void_p).value
        st.cb.set_time, st.cb.set_x = _address(self._set_time), _address(self._set_x)
        st.cb.get_dx, st.cb.get_z = _address(self._get_dx), _address(self._get_z)
        st.cb.nx, st.cb.nz, st.cb.status, st.cb.failed = self.nx, self.nz, 0, -1
        st.fmi3, st.solver, st.step_events = bool(inst.fmi3), SOLVERS.index(solver), inst.step_events
        st.get_x, st.nominals = _address(self._get_x), _address(self._get_nominal)
        st.enter_event, st.update = _address(fn[F["enter_event"]]), _address(fn[F["update"]])
        st.enter_ct = _address(fn[F["enter_ct"]])
        st.completed = _address(fn[F["completed"]]) if inst.step_events else 0
        return native

    def check(self, status, what, t):
        if status > fmi2Warning:
            self.inst.fault(f"{what}(t={t:.9g})", status)

    def set_time(self, t):
        self.check(self._set_time(self.c, t), self.F["set_time"], t)

    def set_x(self, p, t):
        if self.nx:
            self.check(self._set_x(self.c, p, self.nx), self.F["set_x"], t)

    def get_x(self, p, t):
        if self.nx:
            self.check(self._get_x(self.c, p, self.nx), self.F["get_x"], t)

    def get_dx(self, p, t):
        if self.nx:
            self.check(self._get_dx(self.c, p, self.nx), self.F["get_dx"], t)

    def get_z(self, p, t):
        if self.nz:
            self.check(self._get_z(self.c, p, self.nz), self.F["get_z"], t)


class FixedStep(_Solver):
    """Explicit Euler (FMPy's: x += dt f(t, x)) or classical RK4 at a fixed step; a state event
    is a sign change of an event indicator over a step, handled at that step's end. The steps
    (and the instance's whole macro step) run in compiled code (orchestrator/_me.c,
    bit-identical) unless ``compiled`` is False or the extension is not built."""
    compiled = True

    def __init__(self, inst):
        super().__init__(inst)
        self.rk4 = inst.options.solver == "rk4"
        self.hs = inst.options.step
        self.x, self.dx = np.zeros(self.nx), np.zeros(self.nx)
        self.px, self.pdx = self.x.ctypes.data_as(_DBL), self.dx.ctypes.data_as(_DBL)
        self._work = np.zeros(5 * self.nx + self.nz)
        self.native = self._native_step(inst.options.solver)
        if self.native is not None:  # the compiled step's Euler / RK4 (orchestrator/_me.c)
            st = inst._st
            st.hs = self.hs or 0.0
            st.x, st.z, st.work = self.x.ctypes.data, self.z.ctypes.data, self._work.ctypes.data
        self.reset(inst.time)

    def reset(self, t):
        """Restart at t (after an event or an input change): the event indicators there.

        Parameters
        ----------
        t : float
            [s]
        """
        self.get_z(self._pz, t)

    def f(self, t, x):
        """The derivatives at (t, x) (sets the FMU's time and states)."""
        self.set_time(t)
        self.x[:] = x
        self.set_x(self.px, t)
        self.get_dx(self.pdx, t)
        return self.dx.copy()

    def advance(self, t, target, time_event):
        """Integrate from t towards target; stop early at a state event.

        Parameters
        ----------
        t, target : float
            From, to [s]; the FMU is at t.
        time_event : bool
            Target is a time event (the last step may be shorter than the solver step).

        Returns
        -------
        (bool, float)
            A state event happened, and the time reached (the FMU is there).
        """
        hs = self.hs or (target - t)
        n = max(1, round((target - t) / hs))
        if self.hs and not time_event and abs(n * hs - (target - t)) > 1e-9 * max(hs, target - t):
            raise SSPError(f"component {self.inst.name!r}: the communication step {target - t:g} s is not a "
                           f"multiple of the solver step {hs:g} s")
        now = t
        for j in range(n):
            nxt = target if j == n - 1 else t + (j + 1) * hs
            dt = nxt - now
            self.get_x(self.px, now)
            if self.rk4:
                x = self.x.copy()
                k1 = self.f(now, x)
                k2 = self.f(now + dt / 2, x + dt / 2 * k1)
                k3 = self.f(now + dt / 2, x + dt / 2 * k2)
                k4 = self.f(now + dt, x + dt * k3)
                self.x[:] = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            else:
                self.get_dx(self.pdx, now)
                self.x += dt * self.dx
            now = nxt
            self.set_time(now)
            self.set_x(self.px, now)
            if self.nz:
                before = self.z.copy()
                self.get_z(self._pz, now)
                if np.any(((before < 0) & (self.z >= 0)) | ((before > 0) & (self.z <= 0))):
                    return True, now
        return False, now


class CVode(_Solver):
    """SUNDIALS CVODE (BDF, dense Newton) over the FMU, with root finding on the event
    indicators; the libraries and ctypes bindings that fmpy ships. The right-hand side and root
    functions are compiled ones (orchestrator/_me.c: no Python frame per evaluation), and so are
    the CVode calls and the instance's whole macro step, unless ``compiled`` is False or the
    extension is not built; the results are the same."""
    compiled = True
    CALLS = CALLS

    def __init__(self, inst):
        super().__init__(inst)
        from fmpy import sundials as S
        from fmpy.sundials.libraries import sundials_cvode, sundials_nvecserial
        self.S = S
        o = inst.options
        self.n = max(self.nx, 1)  # no states: one dummy state (as FMPy), so that time and roots advance
        self.ctx = S.SUNContext()
        self._ok(S.SUNContext_Create(S.SUN_COMM_NULL, ctypes.byref(self.ctx)), "SUNContext_Create")
        self.y = S.N_VNew_Serial(self.n, self.ctx)
        self.abstol = S.N_VNew_Serial(self.n, self.ctx)
        data = sundials_nvecserial.N_VGetArrayPointer_Serial
        data.argtypes, data.restype = [ctypes.c_void_p], _DBL
        self._data = data
        self.py, self.patol = data(self.y), data(self.abstol)
        self.yv = np.ctypeslib.as_array(self.py, (self.n,))
        self.atolv = np.ctypeslib.as_array(self.patol, (self.n,))
        self.error = None  # an FMUError raised in a callback, re-raised after CVode returns
        self.cvode_msg = ""
        self._f, self._g = S.CVRhsFn(self._rhs), S.CVRootFn(self._roots)
        self._user = None
        self.native = self._native_step("cvode")
        if self.native is not None:  # the compiled callbacks read the instance's _MeStep
            self._user = inst._st.cb
            self._user.data = _address(data)
            self._f, self._g = S.CVRhsFn(self.native[1]["rhs"]), S.CVRootFn(self.native[1]["roots"])
        self._eh = S.SUNErrHandlerFn(self._error_handler)
        self.mem = S.CVodeCreate(S.CV_BDF, self.ctx)
        self._load(inst.time)
        self._ok(S.CVodeInit(self.mem, self._f, inst.time, self.y), "CVodeInit")
        self._ok(S.CVodeSVtolerances(self.mem, o.rtol, self.abstol), "CVodeSVtolerances")
        self._ok(S.CVodeRootInit(self.mem, self.nz, self._g), "CVodeRootInit")
        if self._user is not None:
            set_user = sundials_cvode.CVodeSetUserData
            set_user.argtypes, set_user.restype = [ctypes.c_void_p, ctypes.c_void_p], ctypes.c_int
            self._ok(set_user(self.mem, ctypes.addressof(inst._st)), "CVodeSetUserData")
        self.A = S.SUNDenseMatrix(self.n, self.n, self.ctx)
        self.LS = S.SUNLinSol_Dense(self.y, self.A, self.ctx)
        self._ok(S.CVodeSetLinearSolver(self.mem, self.LS, self.A), "CVodeSetLinearSolver")
        if math.isfinite(o.max_step):
            self._ok(S.CVodeSetMaxStep(self.mem, o.max_step), "CVodeSetMaxStep")
        self._ok(S.CVodeSetMaxNumSteps(self.mem, 100000), "CVodeSetMaxNumSteps")
        self._ok(S.CVodeSetNoInactiveRootWarn(self.mem), "CVodeSetNoInactiveRootWarn")
        self._ok(S.SUNContext_PushErrHandler(self.ctx, self._eh, None), "SUNContext_PushErrHandler")
        self._stop_time = sundials_cvode.CVodeSetStopTime
        self._stop_time.argtypes, self._stop_time.restype = [ctypes.c_void_p, ctypes.c_double], ctypes.c_int
        self.tret = ctypes.c_double()
        self._ptret, self._cvode = ctypes.byref(self.tret), S.CVode
        if self.native is not None:  # what the compiled step calls
            st = inst._st
            def ptr(p):
                return ctypes.cast(p, ctypes.c_void_p).value
            st.mem, st.y, st.abstol = ptr(self.mem), ptr(self.y), ptr(self.abstol)
            st.py, st.patol = ptr(self.py), ptr(self.patol)
            st.cvode, st.reinit = _address(S.CVode), _address(S.CVodeReInit)
            st.set_stop, st.svtol = _address(self._stop_time), _address(S.CVodeSVtolerances)
            st.rtol, st.atol = o.rtol, math.nan if o.atol is None else o.atol
        self._next_stop()

    def _next_stop(self):
        """Stop CVODE at the next time event (set whenever it is learnt: after an event, at a
        restart): the model changes there, and CVODE's internal steps must not pass it."""
        if self.inst.next_event is not None:
            self._ok(self._stop_time(self.mem, self.inst.next_event), "CVodeSetStopTime")

    def _ok(self, flag, what):
        if flag < 0:
            self.inst.fault(what, f"CVODE flag {flag}" + (f": {self.cvode_msg}" if self.cvode_msg else ""))

    def _error_handler(self, line, func, file, msg, code, user_data, ctx):
        self.cvode_msg = msg.decode(errors="replace") if msg else ""

    def _load(self, t):
        """y and abstol from the FMU's states and nominals."""
        o = self.inst.options
        if self.nx:
            self.get_x(self.py, t)
            if o.atol is None:
                self._nominals(t)
                self.atolv *= o.rtol
            else:
                self.atolv[:] = o.atol
        else:
            self.yv[:] = 1.0
            self.atolv[:] = o.atol if o.atol is not None else o.rtol

    def _nominals(self, t):
        self.check(self._get_nominal(self.c, self.patol, self.nx), self.F["nominals"], t)

    def _rhs(self, t, y, ydot, user_data):
        try:
            self.set_time(t)
            if self.nx:
                self.set_x(self._data(y), t)
                self.get_dx(self._data(ydot), t)
            else:
                self._data(ydot)[0] = 0.0
            return 0
        except FMUError as err:
            self.error = err
            return -1

    def _roots(self, t, y, gout, user_data):
        try:
            self.set_time(t)
            if self.nx:
                self.set_x(self._data(y), t)
            self.get_z(gout, t)
            return 0
        except FMUError as err:
            self.error = err
            return -1

    def reset(self, t):
        """Restart CVODE at t from the FMU's states and nominals (after an event or an input change).

        Parameters
        ----------
        t : float
            [s]
        """
        self._load(t)
        self._ok(self.S.CVodeReInit(self.mem, t, self.y), "CVodeReInit")
        # CVODE copies abstol: given again so that changed nominals take effect
        self._ok(self.S.CVodeSVtolerances(self.mem, self.inst.options.rtol, self.abstol), "CVodeSVtolerances")
        self._next_stop()

    def advance(self, t, target, time_event):
        """CVODE from t to target (normal mode: interpolated at target), stopping at a root of
        the event indicators.

        Parameters
        ----------
        t, target : float
            From, to [s].
        time_event : bool
            Target is a time event (CVODE's stop time is already set there).

        Returns
        -------
        (bool, float)
            A state event happened, and the time reached (the FMU's time and states are there).
        """
        flag = self._cvode(self.mem, target, self.y, self._ptret, self.S.CV_NORMAL)
        if self._user is not None and self._user.failed >= 0:  # an FMU call in the compiled callbacks
            failed, self._user.failed = self._user.failed, -1
            self.inst.fault(f"{self.F[self.CALLS[failed]]}(t={t:.9g} .. {target:.9g})", self._user.status)
        if self.error is not None:
            err, self.error = self.error, None
            raise err
        if flag < 0:
            self._ok(flag, f"CVode(t={t:.9g}, tout={target:.9g})")
        now = self.tret.value
        if flag == CV_TSTOP_RETURN or abs(now - target) <= 1e-14 * max(1.0, abs(target)):
            now = target
        # the FMU at the point reached (the last right-hand side was evaluated elsewhere)
        self.check(self._set_time(self.c, now), self.F["set_time"], now)
        if self.nx:
            self.check(self._set_x(self.c, self.py, self.nx), self.F["set_x"], now)
        return flag == self.S.CV_ROOT_RETURN, now

    def __del__(self):
        try:
            self.S.CVodeFree(ctypes.byref(ctypes.c_void_p(self.mem)))
        except Exception:  # interpreter shutdown
            pass


# ------------------------------------------------------------------ coupled ME components

class _PyCVode(CVode):
    """CVODE over a :class:`Coupled` group's Python functions."""
    compiled = False


class _PyFixedStep(FixedStep):
    """Euler / RK4 over a :class:`Coupled` group's Python functions."""
    compiled = False


def _offset(p, i):
    """The ctypes double pointer p advanced by i elements."""
    return ctypes.cast(ctypes.cast(p, ctypes.c_void_p).value + 8 * i, _DBL)


class Coupled(_ModelExchange):
    """Several ME instances integrated together as one ODE system (OMSimulator's strongly
    coupled system): one integrator over all their states and event indicators, and the Real
    connections between them evaluated inside every right-hand side (not held over the macro
    step). It reuses the event loop and the solvers of one instance over "functions" that call
    every member's (the Python code: no compiled step). The master sees the members as before:
    the first member to step in a macro step integrates the group, the others' doStep do nothing.

    Parameters
    ----------
    members : list of InstanceME2 or InstanceME3
        In master order, initialised.
    links : list of tuple
        ``(source instance, source vr, destination instance, destination vr, factor, offset)``
        in evaluation order (a link's source output does not depend on a later link).
    options : SolverOptions
        The group's integrator.
    """

    def __init__(self, members, links, options):  # no FMU of its own: _ModelExchange.__init__ is not called
        self._st = _MeStep()
        self._native = None
        self.members, self.links, self.options = members, links, options
        self.name = "+".join(m.name for m in members)
        self.nx, self.nz = sum(m.nx for m in members), sum(m.nz for m in members)
        self.step_events = any(m.step_events for m in members)
        self.fmi3, self.c, self.ended_at, self.events = False, None, None, 0
        self.time = members[0].time
        names = ("set_time", "set_x", "get_x", "get_dx", "get_z", "nominals", "enter_event", "enter_ct")
        self.F = {n: n for n in names}
        self._fn = {n: getattr(self, "_" + n) for n in names}
        self._buf = np.zeros(1)
        self.next_event = self._next()
        self.solver = (_PyCVode if options.solver == "cvode" else _PyFixedStep)(self)
        self._inputs_changed = False
        self._stepped = None  # the (t, h) integrated last

    def fault(self, what, status):
        """Raise the FMUError of a failed call (of the group's solver).

        Parameters
        ----------
        what : str
            The call.
        status : int or str
            Its status.
        """
        self.members[0].fault(f"{what} of the coupled components {self.name}", status)

    def _each(self, p, count, fn):
        offset = 0
        for m in self.members:
            n = getattr(m, count)
            if n:
                m.call(m.F[fn], _offset(p, offset), n, what=f"{m.F[fn]}")
            offset += n

    def _set_time(self, c, t):
        for m in self.members:
            m.call(m.F["set_time"], t, what=f"{m.F['set_time']}(t={t:.9g})")
        self._propagate()
        return 0

    def _set_x(self, c, p, n):
        self._each(p, "nx", "set_x")
        self._propagate()
        return 0

    def _propagate(self):
        """The Real connections inside the group, in order: source output into destination input."""
        buf = self._buf
        pb = buf.ctypes.data_as(_DBL)
        for src, svr, dst, dvr, factor, offset in self.links:
            vr = (ctypes.c_uint32 * 1)(svr)
            if src.fmi3:
                src.call("fmi3GetFloat64", vr, 1, pb, 1)
            else:
                src.call("fmi2GetReal", vr, 1, pb)
            buf[0] = buf[0] * factor + offset
            vr = (ctypes.c_uint32 * 1)(dvr)
            if dst.fmi3:
                dst.call("fmi3SetFloat64", vr, 1, pb, 1)
            else:
                dst.call("fmi2SetReal", vr, 1, pb)

    def _get_x(self, c, p, n):
        self._each(p, "nx", "get_x")
        return 0

    def _get_dx(self, c, p, n):
        self._each(p, "nx", "get_dx")
        return 0

    def _get_z(self, c, p, n):
        self._each(p, "nz", "get_z")
        return 0

    def _nominals(self, c, p, n):
        self._each(p, "nx", "nominals")
        return 0

    def _enter_event(self, c):
        for m in self.members:
            m.call(m.F["enter_event"])
        return 0

    def _enter_ct(self, c):
        for m in self.members:
            m.call(m.F["enter_ct"])
        return 0

    def call(self, fname, *args, what=None):
        """Call one of the group's functions on every member (raises FMUError on a failure).

        Parameters
        ----------
        fname : str
            A key of :attr:`F`.
        *args
            Its arguments after the (unused) instance pointer.
        what : str, optional
            Unused (the members name their calls).

        Returns
        -------
        int
            0.
        """
        return self._fn[fname](None, *args)

    def _next(self):
        times = [m.next_event for m in self.members if m.next_event is not None]
        return min(times) if times else None

    def _event_iteration(self, t):
        """Every member's discrete-state iteration at t (the connections again after it); True
        when one asked to end."""
        ended = False
        for m in self.members:
            ended = m._event_iteration(t) or ended
        self._propagate()
        self.next_event = self._next()
        return ended

    def _completed_step(self, t):
        enter = terminate = False
        for m in self.members:
            if m.step_events:
                e, s = m._completed_step(t)
                enter, terminate = enter or e, terminate or s
        return enter, terminate

    def step(self, member, t, h):
        """The doStep of one member: the first to step at t integrates the group over [t, t + h]
        (restarting when any member's inputs were set), the others are done already.

        Parameters
        ----------
        member : InstanceME2 or InstanceME3
        t, h : float
            Communication point and step [s].

        Returns
        -------
        bool
            True.
        """
        if self._stepped == (t, h):  # a member stepping after the first in this macro step
            member.ended_at = self.ended_at
            return True
        self._stepped = (t, h)
        if any(m._inputs_changed for m in self.members):
            self._inputs_changed = True
            for m in self.members:
                m._inputs_changed = False
        _ModelExchange.do_step(self, t, h)
        for m in self.members:
            m.time = self.time
        member.ended_at = self.ended_at
        return True


def couple(instances, system, groups, master, rates, snapshots=False):
    """Mark the groups of ME components to integrate together (``--couple a,b``); the group's
    integrator starts at the first member's first step. Refused by name: an unknown or
    non-ME component, one in two groups, a group of one, the Gauss-Seidel master (the members'
    inputs must all be set before the group steps), unequal rates, snapshots, a connection
    between members that is not Real, and an algebraic loop through the members' direct
    feedthrough (named variable by variable).

    Parameters
    ----------
    instances : dict
        {name: instance}, in master order.
    system : System
        Its connections (:meth:`System.wire_into`).
    groups : sequence of sequence of str
        The component names of each group.
    master : str
        'jacobi' or 'gauss-seidel'.
    rates : dict
        {component: N}.
    snapshots : bool, optional
        The run saves or resumes a snapshot.

    Raises
    ------
    SSPError
        As above.
    """
    seen = set()
    for group in groups or ():
        group = list(group)
        label = ",".join(group)
        _check_group(instances, group, label, seen, master, rates, snapshots)
        members = [inst for name, inst in instances.items() if name in group]  # master order
        links = _group_links(instances, system, group, members, label)
        feeds = {}  # input node -> the output nodes of its member that depend on it
        for inst in members:
            for out, ins in inst.fmu_model.feedthrough.items():
                for i in ins:
                    feeds.setdefault((inst.name, i), []).append((inst.name, out))
        order = _link_order(links, feeds, label)
        box = {}
        for inst in members:
            inst._coupled = (box, members, [lk[:6] for lk in order])


def _check_group(instances, group, label, seen, master, rates, snapshots):
    """SSPError for a group couple() refuses (see there); its members are added to seen."""
    if len(set(group)) < 2:
        raise SSPError(f"--couple {label}: a group needs two or more components")
    for name in group:
        if name not in instances:
            raise SSPError(f"--couple {label}: unknown component {name!r} (components: {', '.join(instances)})")
        if getattr(instances[name], "interface", "cs") != "me":
            raise SSPError(f"--couple {label}: component {name!r} does not run as Model Exchange")
        if name in seen:
            raise SSPError(f"--couple {label}: component {name!r} is in two groups")
        seen.add(name)
    if master != "jacobi":
        raise SSPError(f"--couple {label}: coupled components need the Jacobi master (got {master}): "
                       "every member's inputs must be set before the group steps")
    if len({rates.get(n, 1) for n in group}) > 1:
        raise SSPError(f"--couple {label}: the coupled components must have one rate")
    if snapshots:
        raise SSPError(f"--couple {label}: snapshots of coupled components are not supported")


def _group_links(instances, system, group, members, label):
    """The connections between a group's members: (source instance, output vr, destination,
    input vr, factor, offset, source node, destination node); SSPError for one not Real."""
    links = []
    for dst in members:
        for v in dst.fmu_model.inputs:
            w = system.wire_into(dst.name, v.name)
            if w is None or w.start not in group:
                continue
            if v.type != "Real" or w.output.type != "Real":
                raise SSPError(f"--couple {label}: connection {w.start}.{w.output.name} -> {dst.name}.{v.name} "
                               "is not Real (only Real connections are evaluated inside the group)")
            links.append((instances[w.start], w.output.vr, dst, v.vr, float(w.factor), float(w.offset),
                          (w.start, w.output.name), (dst.name, v.name)))
    return links


def _link_order(links, feeds, label):
    """The links in evaluation order: a link whose source output depends (through feedthrough and
    other links) on a link's destination comes after it; a cycle is an algebraic loop (SSPError)."""
    into = {lk[7]: lk for lk in links}  # destination input node -> its link
    order, state = [], {}

    def visit(lk, path):
        key = lk[7]
        if state.get(key) == 2:
            return
        if state.get(key) == 1:
            loop = path[path.index(key):] + [key]
            raise SSPError(f"--couple {label}: algebraic loop " + " -> ".join(f"{c}.{v}" for c, v in loop))
        state[key] = 1
        src_comp, src_var = lk[6]
        for (comp, var), outs in feeds.items():  # the links feeding the source output directly
            if comp == src_comp and (src_comp, src_var) in outs and (comp, var) in into:
                visit(into[comp, var], path + [key, (src_comp, src_var)])
        state[key] = 2
        order.append(lk)
    for lk in links:
        visit(lk, [])
    return order


def coupled_step(inst, t, h):
    """The doStep of a coupled member (see :func:`couple`): the group is made at the first.

    Parameters
    ----------
    inst : InstanceME2 or InstanceME3
    t, h : float
        Communication point and step [s].

    Returns
    -------
    bool
    """
    box, members, links = inst._coupled
    if "group" not in box:
        box["group"] = Coupled(members, links, members[0].options)
    return box["group"].step(inst, t, h)
