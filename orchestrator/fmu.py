"""One FMI 2.0 co-simulation FMU instance, loaded with fmpy, with fast vector get/set.

Every instance is extracted afresh into the run's work folder (pythonfmu FMUs have been seen to
fail when one unpacked folder serves several instantiate/free cycles).
"""
from __future__ import annotations

import ctypes
import sys
from pathlib import Path

import numpy as np
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, \
    fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE, calloc, free

from orchestrator.ssp import SSPError, safe_extract


class FMUError(RuntimeError):
    """An FMU call failed; the message names the component, the call and the FMU's own log."""


class Instance:
    def __init__(self, name, fmu_path, workdir):
        fmu_path = Path(fmu_path)
        if not fmu_path.is_file():
            raise SSPError(f"component {name!r}: FMU {fmu_path} not found")
        self.name = name
        try:
            self.md = read_model_description(str(fmu_path), validate=False)
        except Exception as err:  # fmpy raises several kinds for unreadable archives
            raise SSPError(f"component {name!r}: cannot read {fmu_path}: {err}") from None
        if self.md.fmiVersion != "2.0" or self.md.coSimulation is None:
            raise SSPError(f"component {name!r}: {fmu_path.name} is not an FMI 2.0 co-simulation FMU")
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.dir = safe_extract(fmu_path, Path(workdir) / name)
        self.log = []
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(self.dir),
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = fmi2CallbackLoggerTYPE(self._logger)
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self.outputs = [v for v in self.md.modelVariables if v.causality == "output"]
        self.inputs = [v for v in self.md.modelVariables if v.causality == "input"]
        self.alive = False
        self.fatal = False  # after fmi2Fatal the FMI standard allows no further call

    def _logger(self, env, instance, status, category, message):
        self.log.append(message.decode(errors="replace") if message else "")

    def call(self, what, fn, *args):
        try:
            return fn(*args)
        except Exception as err:
            self.fatal = self.fatal or getattr(err, "status", None) == 4
            tail = " | ".join(m for m in self.log[-3:] if m)
            raise FMUError(f"component {self.name!r}: {what} failed ({err})"
                           + (f": {tail}" if tail else "")) from None

    def instantiate(self, start, stop):
        # Python-based FMUs (pythonfmu) prepend their resources folder to sys.path; undo that so
        # the host's own imports are not shadowed by what an FMU bundles.
        saved_path = list(sys.path)
        try:
            self.call("fmi2Instantiate", self.fmu.instantiate, False, self._callbacks, True)
        finally:
            sys.path[:] = saved_path
        self.alive = True
        self.call("fmi2SetupExperiment", self.fmu.setupExperiment, None, start, stop)

    def vector_io(self, out_vars, in_vars):
        """Pre-build ctypes arrays for repeated get of outputs and set of inputs (Real only)."""
        n_out, n_in = len(out_vars), len(in_vars)
        self._out_vr = (ctypes.c_uint * n_out)(*[v.valueReference for v in out_vars])
        self._out_val = (ctypes.c_double * n_out)()
        self.out = np.ctypeslib.as_array(self._out_val) if n_out else np.zeros(0)
        self._in_vr = (ctypes.c_uint * n_in)(*[v.valueReference for v in in_vars])
        self._in_val = (ctypes.c_double * n_in)()
        self.inp = np.ctypeslib.as_array(self._in_val) if n_in else np.zeros(0)
        self._n_out, self._n_in = n_out, n_in
        dll = self.fmu.dll
        self._get_real, self._set_real, self._do_step = dll.fmi2GetReal, dll.fmi2SetReal, dll.fmi2DoStep

    # The stepping calls go to the library directly (fmpy's call wrapper costs more than a
    # pythonfmu doStep); the status is checked here.
    def _check(self, status, what):
        if status > 1:  # fmi2OK = 0, fmi2Warning = 1
            self.fatal = self.fatal or status == 4
            name = {2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal", 5: "fmi2Pending"}.get(status, status)
            tail = " | ".join(m for m in self.log[-3:] if m)
            raise FMUError(f"component {self.name!r}: {what} returned {name}" + (f": {tail}" if tail else ""))

    def get_outputs(self):
        if self._n_out:
            self._check(self._get_real(self.fmu.component, self._out_vr, self._n_out, self._out_val),
                        "fmi2GetReal")
        return self.out

    def set_inputs(self):
        if self._n_in:
            self._check(self._set_real(self.fmu.component, self._in_vr, self._n_in, self._in_val),
                        "fmi2SetReal")

    def do_step(self, t, h):
        self._check(self._do_step(self.fmu.component, t, h, 1), f"fmi2DoStep(t={t:.9g}, h={h:g})")

    def set_parameter(self, name, value):
        var = self.variables.get(name)
        if var is None:
            raise SSPError(f"component {self.name!r}: no variable {name!r} to set")
        if var.causality not in ("parameter", "input") and not (
                var.causality == "local" and var.initial in ("exact", "approx")):
            raise SSPError(f"component {self.name!r}: {name!r} has causality {var.causality!r}; "
                           "only parameters (and inputs) can be set")
        if var.variability == "constant":
            raise SSPError(f"component {self.name!r}: {name!r} is a constant")
        vr = [var.valueReference]
        if var.type == "Real":
            self.call(f"setting {name}", self.fmu.setReal, vr, [float(value)])
        elif var.type in ("Integer", "Enumeration"):
            if float(value) != int(value):
                raise SSPError(f"component {self.name!r}: {name!r} is an Integer, got {value!r}")
            self.call(f"setting {name}", self.fmu.setInteger, vr, [int(value)])
        elif var.type == "Boolean":
            self.call(f"setting {name}", self.fmu.setBoolean, vr, [bool(value)])
        else:
            raise SSPError(f"component {self.name!r}: {name!r} of type {var.type} cannot be set")

    def get_value(self, name):
        var = self.variables[name]
        getter = {"Real": self.fmu.getReal, "Integer": self.fmu.getInteger,
                  "Enumeration": self.fmu.getInteger, "Boolean": self.fmu.getBoolean}[var.type]
        return getter([var.valueReference])[0]

    def free(self):
        if self.alive and not self.fatal:
            self.alive = False
            try:
                self.fmu.terminate()
            except Exception:
                pass  # a failed FMU may refuse to terminate; it is freed all the same
            try:
                # fmi2FreeInstance only: the library stays loaded. Unloading a Python-based FMU's
                # library while objects of its types survive crashes the host at the next
                # garbage collection.
                self.fmu.fmi2FreeInstance(self.fmu.component)
            except Exception:
                pass
