"""The FMU entry library's one-crossing path (fmus/tooling/c/loader.c, Component._fast_*): a host
that steps a dobsim FMI 2.0 or 3.0 FMU sees what pythonfmu's path (DOBSIM_FMU_FAST=0) gives it,
bit for bit, for every call order -- gets before the first step, a get after a set without a step (direct
feedthrough), parameters, FMU state restored and deserialised, lastSuccessfulTime, reset, a
discarded step, a component that raises, messages -- while the loop of set, doStep, get enters
Python once per step. Real FMUs in FMPy's ctypes host; the Python calls are counted with a
profile hook (the FMU runs in this interpreter)."""
import ctypes
import importlib.util
import sys

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, defaultCallbacks, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE,
                       fmi2LastSuccessfulTime, fmi2Terminated)
from fmpy.fmi3 import FMU3Slave

# FMPy's names of the calls the scenario makes, per FMI version
CALLS = {2: dict(set="setReal", get="getReal", set_int="setInteger", get_state="getFMUstate",
                 set_state="setFMUstate", serialize="serializeFMUstate", deserialize="deSerializeFMUstate"),
         3: dict(set="setFloat64", get="getFloat64", set_int="setInt32", get_state="getFMUState",
                 set_state="setFMUState", serialize="serializeFMUState", deserialize="deserializeFMUState")}

PROBE = '''
from dobsim.fmus._component import Component, Input, Output, Parameter, StepFailed


class FastProbe(Component):
    """test component: y = g u (direct feedthrough) + s, s += h u; a message at t_say, a discarded
    step (mode 1) or an exception (mode 2) at t_fail; mode 3: output() refuses u > 5"""
    parameters = (Parameter("g", 2.0), Parameter("t_say", 0.003), Parameter("t_fail", 1.0),
                  Parameter("mode", 0, integer=True))
    inputs = (Input("u", start=0.25),)
    outputs = (Output("y", depends=("u",)),)

    def setup(self):
        self.s = 0.0

    def output(self):
        if int(self.p["mode"]) == 3 and float(self.u["u"]) > 5.0:
            raise StepFailed(f"probe refuses u={float(self.u['u']):g}")
        self.y["y"][...] = float(self.p["g"]) * float(self.u["u"]) + self.s

    def step(self, t, h):
        if abs(t - float(self.p["t_say"])) < 1e-9:
            self.message(f"probe says t={t:g}", "warning")
        if t + h > float(self.p["t_fail"]) + 1e-12:
            if int(self.p["mode"]) == 1:
                raise StepFailed(f"probe discards at t={t:g}")
            if int(self.p["mode"]) == 2:
                raise RuntimeError(f"probe bug at t={t:g}")
        self.s += h * float(self.u["u"])
'''


@pytest.fixture(scope="module")
def probe_fmus(tmp_path_factory):
    """probe_fmus(version) -> the FMU of PROBE for FMI ``version`` (2 or 3), built on first use."""
    from dobsim.fmus.tooling.fmi2 import build_fmu
    from dobsim.fmus.tooling.fmi3 import build_fmu3
    from dobsim.fmus.tooling.pipeline import component_classes
    tmp = tmp_path_factory.mktemp("fastprobe")
    src = tmp / "fast_probe.py"
    src.write_text(PROBE)
    spec = importlib.util.spec_from_file_location("fast_probe", src)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    classes, built = component_classes([mod]), {}

    def get(version):
        if version not in built:
            build = build_fmu if version == 2 else build_fmu3
            built[version] = build("FastProbe", tmp / f"fmi{version}", classes)
        return built[version]
    return get


class Host:
    """One FMPy instance that records every result, status and message, and the Python methods
    of the component the calls entered (``calls``)."""

    def __init__(self, fmu, fast, monkeypatch, version=2):
        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.version, self.names = version, CALLS[version]
        self.log, self.calls = [], []
        monkeypatch.setenv("DOBSIM_FMU_FAST", "1" if fast else "0")  # read at instantiation
        kind = FMU2Slave if version == 2 else FMU3Slave
        self.fmu = kind(guid=self.md.guid, unzipDirectory=extract(str(fmu)),
                        modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="probe")
        if version == 3:
            self.fmu.instantiate(loggingOn=True, logMessage=lambda env, status, category, message:
                                 self.log.append((status, message.decode())))
            return
        self._logger = fmi2CallbackLoggerTYPE(
            lambda env, name, status, category, message: self.log.append((status, message.decode())))
        self._callbacks = fmi2CallbackFunctions(logger=self._logger, allocateMemory=defaultCallbacks.allocateMemory,
                                                freeMemory=defaultCallbacks.freeMemory)
        self.fmu.instantiate(callbacks=self._callbacks, loggingOn=True)

    def init(self):
        """Setup (FMI 2.0), enter and exit initialisation mode at t = 0."""
        if self.version == 2:
            return [self("setupExperiment", None, 0.0), self("enterInitializationMode"),
                    self("exitInitializationMode")]
        return [self("enterInitializationMode", None, 0.0), self("exitInitializationMode")]

    def step(self, t, h):
        """doStep: FMI 2.0 its status and lastSuccessfulTime, FMI 3.0 its results."""
        if self.version == 3:
            return self("doStep", t, h)
        status = self("doStep", t, h)
        if isinstance(status, tuple):  # failed: and what FMPy asks then
            return status + (self("getBooleanStatus", fmi2Terminated), self("getRealStatus", fmi2LastSuccessfulTime))
        return [status, self("getRealStatus", fmi2LastSuccessfulTime)]

    def __call__(self, name, *args):
        """Call FMU2Slave.name(*args): its result, or ("status", n) when it failed."""
        def profile(frame, event, arg):
            if event == "call" and "_component" in frame.f_code.co_filename:
                self.calls.append(frame.f_code.co_name)
        sys.setprofile(profile)
        try:
            result = getattr(self.fmu, name)(*args)
        except FMICallException as err:
            return ("status", err.status)
        finally:
            sys.setprofile(None)
        return list(result) if isinstance(result, (list, tuple)) else result

    def real(self, *names):
        return [self.vr[n] for n in names]


def scenario(host, mode=0):
    """The calls, in an order that exercises every fallback; returns every result."""
    out, vr, n = [], host.real, host.names
    out.append(host(n["set"], vr("t_fail"), [0.0055]))
    out.append(host(n["set_int"], [host.vr["mode"]], [mode]))
    out += host.init()
    out.append(host(n["get"], vr("y", "u", "g", "t_fail")))      # before the first step, parameters
    t, h = 0.0, 1e-3
    for i in range(8):
        out.append(host(n["set"], vr("u"), [0.5 + i]))
        out.append(host(n["get"], vr("y")))                       # set without step: sees the new u
        out.append(host.step(t, h))
        if isinstance(out[-1], tuple):  # discarded or failed ("status", n): no more steps
            break
        out.append(host(n["get"], vr("y", "u")))
        if i == 2:
            state = host(n["get_state"])
            blob = host(n["serialize"], state)
        t += h
    if mode == 0:
        out.append(host(n["set_state"], state))                   # back to t = 3 ms
        out.append(host(n["get"], vr("y")))
        out.append(host(n["set"], vr("g"), [3.0]))                # a parameter set between steps
        out.append(host.step(0.003, h))
        out.append(host(n["get"], vr("y")))
        out.append(host(n["set_state"], host(n["deserialize"], blob)))
        out.append(host(n["get"], vr("y")))
        out.append(host("reset"))
        out += host.init()
        for i in range(3):
            out.append(host.step(i * h, h))
            out.append(host(n["get"], vr("y")))
    out.append(host.log)
    return out


# FMI 3.0 in the full lane: its build would add seconds to the fast one
@pytest.mark.parametrize("version", [2, pytest.param(3, marks=pytest.mark.slow)], ids=["fmi2", "fmi3"])
@pytest.mark.parametrize("mode", [0, 1, 2], ids=["run", "discard", "raise"])
def test_fast_path_is_pythonfmus_path_bit_for_bit(probe_fmus, monkeypatch, mode, version):
    slow = Host(probe_fmus(version), False, monkeypatch, version)
    fast = Host(probe_fmus(version), True, monkeypatch, version)
    expected, got = scenario(slow, mode), scenario(fast, mode)
    assert got == expected
    assert any("probe says t=0.003" in message for _, message in got[-1])
    if mode:  # the failure is the component's, as pythonfmu reports it: discard, or error/fatal
        statuses = [r[:2] for r in got if isinstance(r, tuple)]
        assert statuses == [("status", 2)] if mode == 1 else statuses in ([("status", 3)], [("status", 4)])
        if mode == 1 and version == 2:  # terminated (FMPy asks), lastSuccessfulTime the step's start
            assert [r[2:] for r in got if isinstance(r, tuple)] == [(1, 0.005)]
        assert any(f"probe {'discards' if mode == 1 else 'bug'} at t=0.005" in m for _, m in got[-1])
    # pythonfmu's path enters Python in every set, get and doStep (do_step, whose body is
    # _fast_step); the fast one only in doStep (_fast_step alone, do_step for a fallback) and in
    # a get after an input was set (the output depends on it)
    set_, get = "set_real", "get_real"  # FMI 3.0: under set_float64, get_float64
    assert slow.calls.count("do_step") == slow.calls.count("_fast_step") >= 5 and slow.calls.count(set_) >= 6
    assert fast.calls.count("_fast_step") >= 5 and fast.calls.count("do_step") == (mode == 2)
    assert fast.calls.count(set_) < slow.calls.count(set_)
    assert fast.calls.count(get) < slow.calls.count(get)
    for host in (slow, fast):
        if mode == 0:
            host.fmu.terminate()
        if mode != 2:  # after an exception pythonfmu's destructor would release its Python objects
            host.fmu.freeInstance()  # a second time (cleanPyObject): the instance is left as it is


def test_one_crossing_per_step(probe_fmus, monkeypatch):
    """set u, doStep, get y (after the step: nothing set since) enters Python once, in doStep."""
    host = Host(probe_fmus(2), True, monkeypatch)
    host("setReal", host.real("t_say"), [1.0])  # no message (handing one to the logger is a call)
    host.init()
    host.calls.clear()
    for i in range(20):
        host("setReal", host.real("u"), [1.0 + i])
        host("doStep", i * 1e-3, 1e-3)
        host("getReal", host.real("y"))
    assert host.calls.count("_fast_step") == 20
    assert not {"set_real", "get_real", "_fast_status", "_fast_sync"} & set(host.calls)
    host.fmu.terminate()
    host.fmu.freeInstance()


def test_a_get_after_a_set_enters_python_once(probe_fmus, monkeypatch):
    """set u, then get y (a direct-feedthrough output: stale) enters Python once, through
    _fast_refresh, not pythonfmu's get with its marks and status calls."""
    host = Host(probe_fmus(2), True, monkeypatch)
    host("setReal", host.real("t_say"), [1.0])
    host.init()
    host.calls.clear()
    for i in range(5):
        host("setReal", host.real("u"), [1.0 + i])
        assert host("getReal", host.real("y")) == [2.0 * (1.0 + i) + 1e-3 * sum(1.0 + k for k in range(i))]
        host("doStep", i * 1e-3, 1e-3)
    assert host.calls.count("_fast_refresh") == 5 and host.calls.count("_fast_step") == 5
    assert not {"set_real", "get_real", "_fast_status", "_fast_sync"} & set(host.calls)
    host.fmu.terminate()
    host.fmu.freeInstance()


def test_output_before_step_false_runs_output_once_a_step_with_the_same_outputs():
    """Sum declares output_before_step = False (its step() does nothing): each step runs output()
    once, after it, against twice with the flag True, and the outputs are the same bit for bit."""
    from dobsim.fmus.sum import Sum

    def run(before):
        cls = type("SumProbe", (Sum,), {"output_before_step": before, "calls": 0,
                                        "output": lambda self: (setattr(self, "calls", self.calls + 1),
                                                                Sum.output(self))})
        c = cls(instance_name="s")
        c.setup_experiment(0.0)
        c.exit_initialization_mode()
        ys = []
        for k in range(50):
            c.set_real([4, 5], [np.sin(k), np.cos(3 * k)])  # u1, u2 (value references after k1-k3, offset)
            c._fast_step(k * 1e-3, 1e-3, 1)
            ys.append(c.get_real([7])[0])
        return ys, c.calls

    (fast, once), (slow, twice) = run(False), run(True)
    assert fast == slow and once == 1 + 50 and twice == 1 + 2 * 50


def test_an_output_refused_in_a_get_after_a_set_is_reported_as_pythonfmus_path_does(probe_fmus, monkeypatch):
    """output() raising StepFailed in a get of stale outputs: the fast get falls back to
    pythonfmu's, which reports it; results and messages equal pythonfmu's path throughout."""
    runs = []
    for fast in (False, True):
        host = Host(probe_fmus(2), fast, monkeypatch)
        host("setInteger", [host.vr["mode"]], [3])
        host.init()
        out = []
        for i in range(3):
            out.append(host("setReal", host.real("u"), [4.0 + i]))
            out.append(host("getReal", host.real("y")))
        out.append(host("setReal", host.real("u"), [1.0]))
        out.append(host("getReal", host.real("y")))
        runs.append(out + [host.log])
    assert runs[1] == runs[0]
    assert runs[1][1] == [8.0] and runs[1][3] == [10.0] and runs[1][5][0] == "status" and runs[1][7] == [2.0]
    assert any("probe refuses u=6" in message for _, message in runs[1][-1])
