"""Fixed-step co-simulation masters (Jacobi, Gauss-Seidel) over an SSP system of FMI 2.0 FMUs.

One macro step of size h from t_k:

* Jacobi: every component gets its inputs from the outputs at t_k, then all step.
* Gauss-Seidel: components step one after the other in dependency order; each gets the outputs
  its predecessors produced in this step. The order comes from ModelStructure/Outputs: an edge
  A -> B exists when an input of B fed by A has direct feedthrough to an output of B. A loop of
  such edges is an algebraic loop and is reported by name. A user order overrides.

Multi-rate: a component with rate N steps only at macro steps k = 0, N, 2N, ... with step N h;
its outputs then hold (sample and hold) until its next step.

Initialisation: parameters are set, then in initialization mode outputs are propagated to inputs
in dependency order until nothing changes (at most n+1 sweeps).
"""
from __future__ import annotations

import math
import shutil
import tempfile
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from orchestrator.fmu import FMUError, Instance
from orchestrator.results import CsvWriter, McapWriter, Result
from orchestrator.ssp import SSPError, open_system, read_ssv

MASTERS = ("jacobi", "gauss-seidel")


class SimulationError(RuntimeError):
    """A run stopped by a failing FMU or a non-finite or diverging signal.

    ``result`` holds every row computed before the fault; files written so far stay readable.
    """

    def __init__(self, message, result=None):
        super().__init__(message)
        self.result = result


@dataclass
class Options:
    master: str = "gauss-seidel"
    step: float = None
    start: float = 0.0
    stop: float = None
    rates: dict = field(default_factory=dict)
    order: list = field(default_factory=list)
    divergence_limit: float = None  # None: the SSD's, else 1e8
    initial_exchange: bool = True   # propagate outputs to inputs in initialization mode
    apply_bindings: bool = True     # apply the SSD's parameter bindings
    extra_step: bool = False        # take one more step past stop (FMPy's SSP runner does)
    zero_first_inputs: bool = False  # the first step's inputs are 0, not the outputs at start (FMPy)


def _check_connections(system):
    comps = system.components
    for con in system.connections:
        for el, cn in ((con.start_element, con.start_connector), (con.end_element, con.end_connector)):
            if el not in comps:
                raise SSPError(f"{system.path}: connection {con}: no component {el!r}")
            if cn not in comps[el].connectors:
                raise SSPError(f"{system.path}: connection {con}: component {el!r} has no connector {cn!r}")
        a = comps[con.start_element].connectors[con.start_connector]
        b = comps[con.end_element].connectors[con.end_connector]
        if a.kind not in ("output", "parameter", "calculatedParameter") or b.kind not in ("input", "parameter"):
            raise SSPError(f"{system.path}: connection {con}: must go from an output to an input "
                           f"(got {a.kind} -> {b.kind})")
        if a.unit and b.unit and a.unit != b.unit and not con.transformed:  # no unit: unspecified
            raise SSPError(f"{system.path}: connection {con}: unit mismatch {a.unit!r} -> {b.unit!r} "
                           "without a LinearTransformation")


class Simulation:
    """A loaded system: instantiate, initialise, step, save/restore, free."""

    def __init__(self, path, options: Options = None, parameters=None, ssv=(), workdir=None):
        self.options = options or Options()
        self._own_workdir = workdir is None
        self.workdir = Path(tempfile.mkdtemp(prefix="dobsim_run_")) if workdir is None else Path(workdir)
        self.instances = {}
        try:
            self._load(path, parameters or {}, ssv)
        except BaseException:
            self.close()
            raise

    # --- set-up -------------------------------------------------------------------------
    def _load(self, path, parameters, ssv):
        o = self.options
        system = self.system = open_system(path, self.workdir)
        if o.master not in MASTERS:
            raise ValueError(f"master must be one of {MASTERS}, got {o.master!r}")
        o.step = o.step if o.step is not None else system.step
        if o.divergence_limit is None:
            o.divergence_limit = system.divergence_limit if system.divergence_limit is not None else 1e8
        o.stop = o.stop if o.stop is not None else system.stop
        if o.start is None:
            o.start = system.start or 0.0
        if o.step is None:
            raise ValueError(f"{system.path}: no communication step given (--step) and none in the SSD")
        if o.stop is None:
            raise ValueError(f"{system.path}: no stop time given (--stop) and no DefaultExperiment")
        if not o.step > 0:
            raise ValueError(f"communication step must be > 0, got {o.step}")
        if not o.stop > o.start:
            raise ValueError(f"stop time {o.stop} must be greater than start time {o.start}")
        rates = {**system.rates, **o.rates}
        for name, every in rates.items():
            if name not in system.components:
                raise ValueError(f"rate given for unknown component {name!r}")
            if int(every) < 1:
                raise ValueError(f"rate of {name!r} must be an integer >= 1, got {every}")
        self.rates = {name: int(rates.get(name, 1)) for name in system.components}
        _check_connections(system)

        # parameter values: SSD bindings, then .ssv files, then explicit overrides
        values = {name: dict(c.parameters) if o.apply_bindings else {}
                  for name, c in system.components.items()}
        base = system.path.parent
        for f in ssv:
            f = Path(f)
            if not f.is_file() and (base / f).is_file():
                f = base / f
            for key, v in read_ssv(f).items():
                self._put(values, key, v, f"{f}")
        for key, v in parameters.items():
            self._put(values, key, v, "--param")
        self.parameter_values = values

        for name, comp in system.components.items():
            self.instances[name] = Instance(name, comp.source, self.workdir / "fmus")
        self._check_connectors()
        self._wire()

    def _put(self, values, key, v, where):
        comp, _, var = key.partition(".")
        if comp not in values or not var:
            raise SSPError(f"{where}: parameter {key!r} does not name a component.variable "
                           f"(components: {', '.join(values)})")
        values[comp][var] = v

    def _check_connectors(self):
        for name, comp in self.system.components.items():
            inst = self.instances[name]
            for cn, con in comp.connectors.items():
                var = inst.variables.get(cn)
                if var is None:
                    raise SSPError(f"{self.system.path}: component {name!r}: connector {cn!r} "
                                   f"is not a variable of {comp.source.name}")
                if con.kind in ("input", "output") and var.causality != con.kind:
                    raise SSPError(f"{self.system.path}: component {name!r}: connector {cn!r} is "
                                   f"{con.kind} but the FMU variable is {var.causality}")
            for pname in self.parameter_values[name]:
                var = inst.variables.get(pname)
                if var is None:
                    raise SSPError(f"component {name!r}: parameter {pname!r} does not exist in "
                                   f"{comp.source.name}")
                if var.causality not in ("parameter", "input"):
                    raise SSPError(f"component {name!r}: {pname!r} is not a parameter "
                                   f"(causality {var.causality!r})")

    def _wire(self):
        """Index every output into one signal vector; map inputs to it; derive the order."""
        sys_, names = self.system, list(self.system.components)
        self.out_slices, self.sig_names, self.sig_units, offset = {}, [], [], 0
        for name in names:
            inst = self.instances[name]
            real_out = [v for v in inst.outputs if v.type == "Real"]
            self.out_slices[name] = slice(offset, offset + len(real_out))
            offset += len(real_out)
            self.sig_names += [f"{name}.{v.name}" for v in real_out]
            self.sig_units += [v.unit or (v.declaredType.unit if v.declaredType else "") or "" for v in real_out]
            inst._real_out = real_out
        self.sig = np.zeros(offset)
        index = {n: i for i, n in enumerate(self.sig_names)}

        feeding = {}
        for con in sys_.connections:
            key = (con.end_element, con.end_connector)
            if key in feeding:
                raise SSPError(f"{sys_.path}: input {con.end_element}.{con.end_connector} has two "
                               f"connections ({feeding[key]} and {con})")
            feeding[key] = con
        self.in_maps = {}
        for name in names:
            inst = self.instances[name]
            in_vars, src, fac, off = [], [], [], []
            for v in inst.inputs:
                con = feeding.get((name, v.name))
                if con is None:
                    warnings.warn(f"input {name}.{v.name} is not connected; it keeps its start value "
                                  f"{v.start}", stacklevel=3)
                    continue
                if v.type != "Real":
                    raise SSPError(f"{sys_.path}: connection {con}: only Real signals are supported")
                src_name = f"{con.start_element}.{con.start_connector}"
                if src_name not in index:
                    raise SSPError(f"{sys_.path}: connection {con}: {src_name} is not a Real output")
                in_vars.append(v)
                src.append(index[src_name])
                fac.append(con.factor)
                off.append(con.offset)
            self.in_maps[name] = (np.array(src, dtype=int), np.array(fac), np.array(off))
            inst.vector_io(inst._real_out, in_vars)
            inst._in_vars = in_vars
        self.order = self._order(feeding)

    def _order(self, feeding):
        names = list(self.system.components)
        if self.options.order or self.system.order:
            order = list(self.options.order or self.system.order)
            if sorted(order) != sorted(names):
                raise ValueError(f"the given order {order} must name every component exactly once: {names}")
            return order
        # edges A -> B: an input of B fed by A with direct feedthrough to some output of B
        deps, why = {n: set() for n in names}, {}
        for name in names:
            inst = self.instances[name]
            ft = set()
            for unknown in inst.md.outputs:
                ft.update(v.name for v in (unknown.dependencies if unknown.dependencies is not None
                                           else inst.inputs))
            for v in inst.inputs:
                con = feeding.get((name, v.name))
                if con is not None and v.name in ft and con.start_element != name:
                    deps[name].add(con.start_element)
                    why[(con.start_element, name)] = str(con)
                elif con is not None and v.name in ft:
                    raise SSPError(f"algebraic loop: {con} feeds a component's output back to itself "
                                   "through direct feedthrough")
        order, done = [], set()
        while len(order) < len(names):
            ready = [n for n in names if n not in done and deps[n] <= done]
            if not ready:
                loop = [n for n in names if n not in done]
                edges = [why[(a, b)] for b in loop for a in deps[b] if a in loop]
                raise SSPError("algebraic loop between components " + ", ".join(loop)
                               + ": direct feedthrough along " + "; ".join(edges)
                               + ". Gauss-Seidel cannot order it; give --order or use Jacobi")
            order.append(ready[0])
            done.add(ready[0])
        return order

    # --- running ------------------------------------------------------------------------
    def _set_inputs(self, name):
        src, fac, off = self.in_maps[name]
        inst = self.instances[name]
        if len(src):
            if self.options.zero_first_inputs and getattr(self, "k", None) == 0:
                inst.inp[:] = 0.0
            else:
                inst.inp[:] = self.sig[src] * fac + off
            inst.set_inputs()

    def _get_outputs(self, name, t):
        out = self.instances[name].get_outputs()
        if len(out) and not np.abs(out).max() <= self.options.divergence_limit:  # also catches NaN
            bad = ~np.isfinite(out) | (np.abs(out) > self.options.divergence_limit)
            i = int(np.argmax(bad))
            var = self.instances[name]._real_out[i].name
            what = "is not finite" if not np.isfinite(out[i]) else \
                f"exceeds the divergence limit {self.options.divergence_limit:g}"
            raise FMUError(f"diverged at t={t:.9g}: {name}.{var} = {out[i]:g} {what}")
        self.sig[self.out_slices[name]] = out

    def initialize(self):
        o = self.options
        order = self.order  # dependency order also serves the initial propagation
        for name, inst in self.instances.items():
            inst.instantiate(o.start, o.stop)
            for pname, value in self.parameter_values[name].items():
                inst.set_parameter(pname, value)
        for inst in self.instances.values():
            inst.call("fmi2EnterInitializationMode", inst.fmu.enterInitializationMode)
        if o.initial_exchange:
            for _ in range(len(order) + 1):
                before = self.sig.copy()
                for name in order:
                    self._set_inputs(name)
                    self._get_outputs(name, o.start)
                if np.array_equal(before, self.sig):
                    break
        for inst in self.instances.values():
            inst.call("fmi2ExitInitializationMode", inst.fmu.exitInitializationMode)
        for name in order:
            self._get_outputs(name, o.start)
        self.k = 0
        self.t = o.start

    def step(self):
        """One macro step t_k -> t_k + h."""
        o, h, k = self.options, self.options.step, self.k
        active = [n for n in self.order if k % self.rates[n] == 0]
        if o.master == "jacobi":
            for name in active:
                self._set_inputs(name)
            for name in active:
                self.instances[name].do_step(self.t, h * self.rates[name])
            self.k += 1
            self.t = o.start + self.k * h
            for name in active:
                self._get_outputs(name, self.t)
        else:
            t_next = o.start + (k + 1) * h
            for name in active:
                self._set_inputs(name)
                self.instances[name].do_step(self.t, h * self.rates[name])
                self._get_outputs(name, t_next)
            self.k += 1
            self.t = t_next

    def save_state(self):
        """Snapshot of the running system: every FMU's serialized state plus the master's."""
        states = {}
        for name, inst in self.instances.items():
            if not inst.md.coSimulation.canGetAndSetFMUstate or not inst.md.coSimulation.canSerializeFMUstate:
                raise FMUError(f"component {name!r} cannot save its state (canGetAndSetFMUstate / "
                               "canSerializeFMUstate is false)")
            s = inst.call("fmi2GetFMUstate", inst.fmu.getFMUstate)
            states[name] = bytes(inst.call("fmi2SerializeFMUstate", inst.fmu.serializeFMUstate, s))
            inst.fmu.freeFMUstate(s)
        return {"k": self.k, "t": self.t, "sig": self.sig.copy(), "fmus": states}

    def restore_state(self, snapshot):
        """Continue from a snapshot of the same system (after initialize())."""
        for name, inst in self.instances.items():
            s = inst.call("fmi2DeSerializeFMUstate", inst.fmu.deSerializeFMUstate, snapshot["fmus"][name])
            inst.call("fmi2SetFMUstate", inst.fmu.setFMUstate, s)
            inst.fmu.freeFMUstate(s)
        self.k, self.t, self.sig[:] = snapshot["k"], snapshot["t"], snapshot["sig"]

    def close(self):
        for inst in self.instances.values():
            inst.free()
        if self._own_workdir:
            shutil.rmtree(self.workdir, ignore_errors=True)

    def metadata(self):
        o = self.options
        params = {f"{c}.{k}": v for c, vals in self.parameter_values.items() for k, v in vals.items()}
        seeds = {k: v for k, v in params.items() if k.rsplit(".", 1)[-1].lower().startswith("seed")}
        for name, inst in self.instances.items():  # seeds left at their FMU defaults
            for v in inst.md.modelVariables:
                key = f"{name}.{v.name}"
                if v.causality == "parameter" and v.name.lower().startswith("seed") and key not in seeds:
                    seeds[key] = int(v.start) if v.type == "Integer" else v.start
        return {"system": self.system.name, "source": str(self.system.path.name), "master": o.master,
                "step": o.step, "start": o.start, "stop": o.stop, "order": self.order,
                "rates": {n: r for n, r in self.rates.items() if r != 1},
                "parameters": params, "seeds": seeds}


def simulate(path, master=None, step=None, stop=None, start=None, parameters=None, ssv=(),
             out_dir=None, rates=None, order=None, progress=False, record_every=1,
             divergence_limit=None, initial_exchange=True, apply_bindings=True, extra_step=False,
             zero_first_inputs=False,
             save_state_at=None, resume_from=None):
    """Run an SSP system (.ssp or .ssd) and return a :class:`Result`.

    parameters: {'component.variable': value} applied after the SSD's bindings and the ``ssv``
    files. out_dir: write results.csv, results.units.csv and results.mcap there while running.
    save_state_at: stop at that time and put a snapshot in ``result.snapshot``;
    resume_from: a snapshot to continue from (same system). Raises SimulationError on a fault,
    with the partial result attached.
    """
    opts = Options(master=master or "gauss-seidel", step=step, stop=stop, start=start,
                   rates=dict(rates or {}), order=list(order or []), divergence_limit=divergence_limit,
                   initial_exchange=initial_exchange, apply_bindings=apply_bindings, extra_step=extra_step,
                   zero_first_inputs=zero_first_inputs)
    sim = None
    try:
        sim = Simulation(path, opts, parameters, ssv)
        if master is None and sim.system.algorithm in MASTERS:
            opts.master = sim.system.algorithm  # the SSD's master applies unless one is given
        return _run(sim, out_dir, progress, record_every, save_state_at, resume_from)
    finally:
        if sim is not None:
            sim.close()


def _run(sim, out_dir, progress, record_every, save_state_at, resume_from):
    o = sim.options
    n_steps = int(math.floor((o.stop - o.start) / o.step + 1e-9))
    if n_steps * o.step < (o.stop - o.start) * (1 - 1e-12):
        warnings.warn(f"stop time {o.stop} is not a multiple of the step {o.step}; "
                      f"stopping at {o.start + n_steps * o.step}", stacklevel=3)
    if o.extra_step:
        n_steps += 1
    meta = sim.metadata()
    result = Result(sim.sig_names, sim.sig_units, meta, n_steps // record_every + 2)
    writers = []
    if out_dir is not None:
        out_dir = Path(out_dir)
        out_dir.mkdir(parents=True, exist_ok=True)
        writers.append(CsvWriter(out_dir, sim.sig_names, sim.sig_units))
        comps = [(name, [(i, sim.sig_names[i].split(".", 1)[1]) for i in range(s.start, s.stop)])
                 for name, s in sim.out_slices.items()]
        writers.append(McapWriter(out_dir, comps, meta))
    flushed = 0

    def flush():
        nonlocal flushed
        if result.rows > flushed:
            for w in writers:
                w.write(result.time[flushed:], result.data[flushed:])
            flushed = result.rows

    bar = None
    try:
        sim.initialize()
        if resume_from is not None:
            sim.restore_state(resume_from)
        result.append(sim.t, sim.sig)
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=n_steps, initial=sim.k, unit="step", desc=sim.system.name, mininterval=0.5)
        chunk = max(1, n_steps // 200)
        stop_k = n_steps
        if save_state_at is not None:
            stop_k = int(round((save_state_at - o.start) / o.step))
        while sim.k < stop_k:
            sim.step()
            if sim.k % record_every == 0 or sim.k == stop_k:
                result.append(sim.t, sim.sig)
            if sim.k % chunk == 0:
                if bar is not None:
                    bar.update(chunk)
                if sim.k % (chunk * 20) == 0:
                    flush()
        if save_state_at is not None:
            result.snapshot = sim.save_state()
        flush()
    except (FMUError, SSPError) as err:
        flush()
        raise SimulationError(f"{sim.system.name}: {err}", result) from None
    finally:
        if bar is not None:
            bar.close()
        for w in writers:
            w.close()
    return result
