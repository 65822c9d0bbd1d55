"""The compiled stepping kernel (orchestrator/_kernel.c) against the Python master and against a
small Python oracle of the kernel contract (orchestrator/kernel.py's docstring).

Every comparison is bit for bit: rows, times, the signal buffer after a stop, and the stop's
details. The FMUs are the real packed systems of the build (and, for third-party FMUs, the C
FMUs compiled by tests/cfmu).
"""
import ctypes
import tempfile

import numpy as np
import pytest

from dobsim.orchestrator import kernel
from dobsim.orchestrator.kernel import components_of
from dobsim.orchestrator import SimulationError, simulate
from dobsim.orchestrator.execution import Execution, RunOptions
from dobsim.orchestrator.fmu import FMUError
from dobsim.orchestrator.system import open_system

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = [pytest.mark.skipif(kernel.UNAVAILABLE is not None, reason=str(kernel.UNAVAILABLE)),
              pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")]

STEPS = 200
MASTERS = ("jacobi", "gauss-seidel")


# --- building the kernel from the current Python master -------------------------------------
def build(ex, comps, order, limit=None, record=None):
    """The kernel over ``comps`` with the Execution's settings (limit overrides its divergence
    limit; record: the sig indices of a row, default all)."""
    s = ex.settings
    return kernel.build(ex.sig, comps, order, s.master, s.start, s.step,
                        s.divergence_limit if limit is None else limit, s.zero_first_inputs,
                        np.arange(len(ex.sig)) if record is None else record)


def load(path, master, steps=STEPS, parameters=None, **options):
    """An initialised Execution set to run `steps` macro steps (of the SSD's step by default)."""
    with tempfile.TemporaryDirectory() as tmp:
        exp = open_system(path, tmp)[0].experiment
    start, h = exp.start or 0.0, options.get("step") or exp.step
    ex = Execution(path, RunOptions(master=master, stop=start + steps * h, **options), parameters)
    ex.initialize()
    return ex


def run_chunks(K, n_rec, k_end, every=1, chunk=None, k0=0):
    """Step K from k0 to k_end in chunks; (code, k_reached, times, rows, comp, detail)."""
    chunk = chunk or k_end
    times, rows = [], []
    k = k0
    while k < k_end:
        k1 = min(k + chunk, k_end)
        t_out, r_out = np.empty(k1 - k + 1), np.empty((k1 - k + 1, n_rec))
        code, k, n, comp, detail = K.run(k, k1, k_end, every, t_out, r_out)
        times += list(t_out[:n])
        rows += list(r_out[:n])
        if code != kernel.OK:
            break
    else:
        code, comp, detail = kernel.OK, -1, None
    return code, k, np.array(times), np.array(rows).reshape(len(times), n_rec), comp, detail


def same(a, b):
    return np.array_equal(np.asarray(a).view(np.uint64), np.asarray(b).view(np.uint64))


# --- a Python oracle of the kernel contract -------------------------------------------------

_VR, _D, _I = ctypes.POINTER(ctypes.c_uint), ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int)
_PROTO = {"set_real": (_VR, ctypes.c_size_t, _D), "set_integer": (_VR, ctypes.c_size_t, _I),
          "set_boolean": (_VR, ctypes.c_size_t, _I), "get_real": (_VR, ctypes.c_size_t, _D),
          "get_integer": (_VR, ctypes.c_size_t, _I), "get_boolean": (_VR, ctypes.c_size_t, _I),
          "do_step": (ctypes.c_double, ctypes.c_double, ctypes.c_int),
          "get_boolean_status": (ctypes.c_int, _I)}


class Stopped(Exception):
    def __init__(self, code, comp, detail):
        self.code, self.comp, self.detail = code, comp, detail


class Oracle:
    """The contract in plain Python over the same Component list (ctypes calls, same FMUs)."""

    def __init__(self, sig, comps, order, master, start, h, limit, zero_first_inputs, record):
        self.sig, self.comps, self.order, self.master = sig, comps, list(order), master
        self.start, self.h, self.limit, self.zero_first = start, h, limit, zero_first_inputs
        self.record = np.asarray(record)
        self.fn = []
        for c in comps:
            fns = {}
            for (name, args), addr in zip(_PROTO.items(), c.functions):
                fns[name] = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, *args)(addr) if addr else None
            self.fn.append(fns)
        self.pending = [None] * len(comps)

    def _call(self, i, name, fname, t, *args):
        status = self.fn[i][name](self.comps[i].component, *args)
        if status > 1:
            raise Stopped(kernel.FMI_ERROR, i, (fname, status, t))

    def _set_inputs(self, i, k, t):
        c, zero = self.comps[i], self.zero_first and k == 0
        for port, name, fname, conv, ct in (
                (c.real_in, "set_real", "fmi2SetReal", None, ctypes.c_double),
                (c.integer_in, "set_integer", "fmi2SetInteger", int, ctypes.c_int),
                (c.boolean_in, "set_boolean", "fmi2SetBoolean", lambda v: int(v != 0), ctypes.c_int)):
            vr, src = port[0], np.asarray(port[1], dtype=int)
            if not len(vr):
                continue
            if zero:
                vals = [0] * len(vr)
            elif conv is None:
                vals = list(self.sig[src] * np.asarray(port[2]) + np.asarray(port[3]))
            else:
                vals = [conv(v) for v in self.sig[src]]
            self._call(i, name, fname, t, (ctypes.c_uint * len(vr))(*vr), len(vr), (ct * len(vr))(*vals))

    def _step(self, i, t):
        c = self.comps[i]
        errors = ctypes.c_int64.from_address(c.error_count) if c.error_count else None
        before = errors.value if errors is not None else 0
        status = self.fn[i]["do_step"](c.component, t, c.rate * self.h, 1)
        if status > 1:
            done = ctypes.c_int(0)
            if (status == 2 and (errors is None or errors.value == before)
                    and self.fn[i]["get_boolean_status"] is not None
                    and self.fn[i]["get_boolean_status"](c.component, 3, ctypes.byref(done)) == 0
                    and done.value):
                raise Stopped(kernel.TERMINATED, i, t)
            raise Stopped(kernel.FMI_ERROR, i, ("fmi2DoStep", status, t))
        pending = []
        for port, name, fname, ct in ((c.real_out, "get_real", "fmi2GetReal", ctypes.c_double),
                                      (c.integer_out, "get_integer", "fmi2GetInteger", ctypes.c_int),
                                      (c.boolean_out, "get_boolean", "fmi2GetBoolean", ctypes.c_int)):
            vr = port[0]
            buf = (ct * len(vr))()
            if len(vr):
                self._call(i, name, fname, t, (ctypes.c_uint * len(vr))(*vr), len(vr), buf)
            vals = [float(v) for v in buf]
            pending.append(vals if fname != "fmi2GetBoolean" else [1.0 if v else 0.0 for v in vals])
        self.pending[i] = pending

    def _publish(self, i, t):
        c, (real, integer, boolean) = self.comps[i], self.pending[i]
        for j, v in enumerate(real):
            if not abs(v) <= self.limit or abs(v) == float("inf"):  # NaN fails the first test
                raise Stopped(kernel.DIVERGED, i, (j, v, t))
        for port, vals in ((c.real_out, real), (c.integer_out, integer), (c.boolean_out, boolean)):
            self.sig[np.asarray(port[1], dtype=int)] = vals

    def macro_step(self, k):
        t, t_next = self.start + k * self.h, self.start + (k + 1) * self.h
        active = [i for i in self.order if k % self.comps[i].rate == 0]
        completes = [i for i in self.order if (k + 1) % self.comps[i].rate == 0]
        before = self.sig.copy()
        try:
            if self.master == "jacobi":
                for i in active:
                    self._set_inputs(i, k, t)
                for i in active:
                    self._step(i, t)
                for i in completes:
                    self._publish(i, t_next)
            else:
                for i in self.order:
                    if i in active:
                        self._set_inputs(i, k, t)
                        self._step(i, t)
                    if i in completes:
                        self._publish(i, t_next)
        except Stopped:
            self.sig[:] = before
            raise

    def run(self, k0, k_end, k_stop, every):
        times, rows = [], []
        for k in range(k0, k_end):
            try:
                self.macro_step(k)
            except Stopped as stop:
                return stop.code, k, np.array(times), self._rows(rows), stop.comp, stop.detail
            if (k + 1) % every == 0 or k + 1 == k_stop:
                times.append(self.start + (k + 1) * self.h)
                rows.append(self.sig[self.record].copy())
        return kernel.OK, k_end, np.array(times), self._rows(rows), -1, None

    def _rows(self, rows):
        return np.array(rows).reshape(len(rows), len(self.record))


def oracle_of(ex, comps, order, limit=None):
    s = ex.settings
    return Oracle(ex.sig, comps, order, s.master, s.start, s.step,
                  s.divergence_limit if limit is None else limit, s.zero_first_inputs,
                  np.arange(len(ex.sig)))


def assert_same_run(a, b):
    code_a, k_a, t_a, r_a, comp_a, det_a = a
    code_b, k_b, t_b, r_b, comp_b, det_b = b
    assert (code_a, k_a, comp_a) == (code_b, k_b, comp_b)
    assert same(t_a, t_b) and same(r_a, r_b)
    det_a, det_b = np.atleast_1d(np.array(det_a, dtype=object)), np.atleast_1d(np.array(det_b, dtype=object))
    assert len(det_a) == len(det_b)
    for x, y in zip(det_a, det_b):
        assert same(x, y) if isinstance(x, float) else x == y


# --- the packed systems: kernel == Execution.step(), bit for bit ---------------------------

def kernel_and_master_rows(path, master, steps=STEPS, chunk=64, **options):
    """(rows and k of Execution.step(), the kernel's rows, times, the kernel's stop) over
    `steps` (or until a component ends the run)."""
    ref = load(path, master, steps, **options)
    try:
        rows = []
        for _ in range(steps):
            if not ref.step():
                break
            rows.append(ref.sig.copy())
        ref_t = ref.settings.start + np.arange(1, len(rows) + 1) * ref.settings.step
        ref_k = ref.k
    finally:
        ref.close()
    ex = load(path, master, steps, **options)
    try:
        comps, order = components_of(ex)
        code, k, times, out, comp, detail = run_chunks(build(ex, comps, order), len(ex.sig),
                                                       steps, chunk=chunk)
    finally:
        ex.close()
    return np.array(rows).reshape(len(rows), -1), ref_k, out, (ref_t, times), (code, k, comp, detail)


@pytest.mark.parametrize("master", MASTERS)
def test_kernel_equals_the_python_master_on_every_packed_system(built, master):
    paths = sorted(built.glob("ssp/*/*.ssp"))
    assert len(paths) >= 5
    differ = []
    for path in paths:
        want, _, got, (ref_t, times), stop = kernel_and_master_rows(path, master)
        if stop[:2] != (kernel.OK, STEPS) or not (same(times, ref_t) and same(got, want)):
            differ.append(f"{path.parent.name}/{path.stem}: {stop}")
    assert not differ, differ


@pytest.mark.parametrize("master", MASTERS)
def test_kernel_equals_the_python_master_with_multirate(example_ssp, master):
    rates = {"controller": 3, "plant": 2, "noise": 5}
    want, ref_k, got, (ref_t, times), stop = kernel_and_master_rows(example_ssp, master, 60, chunk=7,
                                                                    rates=rates)
    assert stop[:2] == (kernel.OK, 60) == (kernel.OK, ref_k)
    assert same(times, ref_t) and same(got, want)


@pytest.fixture(scope="module")
def counter_ssp(tmp_path_factory):
    """Counter.count (Integer) into Gain's Real input; Counter ends the run at 0.55 s.
    (Feedthrough has String outputs, which the kernel does not carry.)"""
    from cfmu import build as build_cfmu
    from cfmu.system import make_ssp
    out = tmp_path_factory.mktemp("counter_ssp")
    fmus = {n: build_cfmu(n, out) for n in ("Counter", "Gain")}
    return make_ssp(out / "counter.ssp", {"counter": fmus["Counter"], "gain": fmus["Gain"]},
                    [("counter.count", "gain.u")], {"counter.t_end": 0.55}, stop=2.0, step=0.1)


@pytest.mark.parametrize("master", MASTERS)
def test_kernel_equals_the_python_master_on_typed_signals_and_an_fmu_requested_end(counter_ssp, master):
    want, ref_k, got, (ref_t, times), stop = kernel_and_master_rows(counter_ssp, master, 20, chunk=4,
                                                                    step=0.1, order=["counter", "gain"])
    assert stop[0] == kernel.TERMINATED and stop[1] == ref_k == 6
    assert same(times, ref_t) and same(got, want)


# --- multi-rate, record_every, chunking and faults against the oracle -----------------------

def twin(example_ssp, master, rates=None, out_vr=None, steps=60, limit=None, **options):
    """The kernel and the oracle, each on its own freshly initialised instance of the example
    (limit: the divergence limit of the stepping, not of the initialisation)."""
    sims = [load(example_ssp, master, steps, **options) for _ in range(2)]
    built_k = components_of(sims[0], rates, out_vr)
    built_o = components_of(sims[1], rates, out_vr)
    return sims, build(sims[0], *built_k, limit=limit), oracle_of(sims[1], *built_o, limit=limit)


@pytest.mark.parametrize("master", MASTERS)
@pytest.mark.parametrize("zero_first", (False, True))
def test_multirate_with_chunks_and_sparse_rows_matches_the_oracle(example_ssp, master, zero_first):
    rates = {"controller": 3, "plant": 2, "noise": 5}
    sims, K, oracle = twin(example_ssp, master, rates, zero_first_inputs=zero_first)
    try:
        got = run_chunks(K, len(sims[0].sig), 59, every=4, chunk=7)
        want = oracle.run(0, 59, 59, 4)
        assert_same_run(got, want)
        assert got[2][-1] == sims[0].settings.start + 59 * sims[0].settings.step  # k_stop's row
        assert same(sims[0].sig, sims[1].sig)
    finally:
        for s in sims:
            s.close()


def test_a_slow_component_publishes_only_when_its_step_completes(example_ssp):
    sims, K, oracle = twin(example_ssp, "jacobi", {"plant": 4})
    try:
        _, _, _, rows, _, _ = run_chunks(K, len(sims[0].sig), 12)
        x = rows[:, sims[0].names.index("plant.x")]
        assert len(set(x[0:3])) == 1 and x[3] != x[2]   # held over k = 1, 2, 3; new at k = 4
        assert len(set(x[3:7])) == 1 and x[7] != x[6]
    finally:
        for s in sims:
            s.close()


@pytest.mark.parametrize("master", MASTERS)
def test_divergence_stops_both_alike_and_keeps_sig_at_t_k(example_ssp, master):
    unstable = {"controller.kd": -200.0}  # negative damping: the loop grows like e^(196 t)
    probe = load(example_ssp, master, 60, unstable)
    first = float(np.max(np.abs(probe.sig)))
    probe.close()
    sims, K, oracle = twin(example_ssp, master, limit=20 * first, parameters=unstable)
    try:
        got = run_chunks(K, len(sims[0].sig), 60, chunk=9)
        want = oracle.run(0, 60, 60, 1)
        assert got[0] == kernel.DIVERGED and 0 < got[1] < 40
        assert_same_run(got, want)
        assert same(sims[0].sig, got[3][-1]) and same(sims[0].sig, sims[1].sig)
    finally:
        for s in sims:
            s.close()


@pytest.mark.parametrize("master", MASTERS)
def test_an_fmu_error_stops_both_alike(example_ssp, master):
    bad = {"controller": [987654]}  # a value reference the FMU does not have: fmi2GetReal fails
    sims, K, oracle = twin(example_ssp, master, out_vr=bad)
    try:
        got = run_chunks(K, len(sims[0].sig), 10)
        want = oracle.run(0, 10, 10, 1)
        i = list(sims[0].instances).index("controller")
        assert got[0] == kernel.FMI_ERROR and got[1] == 0 and got[4] == i
        assert got[5][0] == "fmi2GetReal" and got[5][1] in (3, 4)  # pythonfmu: fmi2Fatal
        assert_same_run(got, want)
    finally:
        for s in sims:
            s.instances["controller"].fatal = True  # no call after an fmi2Fatal
        for s in sims:
            s.close()


def test_a_too_small_row_buffer_is_refused(example_ssp):
    ex = load(example_ssp, "jacobi", 10)
    try:
        K = build(ex, *components_of(ex))
        with pytest.raises(ValueError, match="buffers hold"):
            K.run(0, 10, 10, 1, np.empty(3), np.empty((3, len(ex.sig))))
    finally:
        ex.close()


# --- third-party C FMUs: Integer / Boolean signals, FMU-requested end, a C FMU's error ------

H = 0.1


@pytest.fixture(scope="module")
def cfmus(tmp_path_factory):
    from cfmu import build as build_cfmu
    out = tmp_path_factory.mktemp("cfmu")
    return {name: build_cfmu(name, out) for name in ("Counter", "Feedthrough")}


class CSystem:
    """Counter.count (Integer, sig[0]) feeding every typed input of Feedthrough, whose outputs
    real_out, int_out, bool_out take sig[1:4]; instantiated with fmpy, initialised, ready.

    int_vr: Feedthrough's integer output value references (to provoke an FMU error);
    count_from: the host's logger counts the messages of at least this status in
    ``self.logged`` (a ctypes int64 the kernel may watch), None: no counting."""

    def __init__(self, fmus, workdir, t_end, int_vr=(12,), count_from=None):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import (FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE,
                               fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                               fmi2CallbackLoggerTYPE, free)
        self.logged = ctypes.c_int64(0)

        def logger(env, instance, status, category, message):
            if count_from is not None and status >= count_from:
                self.logged.value += 1
        self.callbacks = fmi2CallbackFunctions(
            logger=fmi2CallbackLoggerTYPE(logger), allocateMemory=fmi2CallbackAllocateMemoryTYPE(calloc),
            freeMemory=fmi2CallbackFreeMemoryTYPE(free))
        self.slaves = []
        for name in ("Counter", "Feedthrough"):
            md = read_model_description(str(fmus[name]))
            s = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmus[name]), str(workdir / name)),
                          modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
            s.instantiate(callbacks=self.callbacks)
            s.setupExperiment(startTime=0.0)
            if name == "Counter":
                s.setReal([2], [t_end])
            s.enterInitializationMode()
            s.exitInitializationMode()
            self.slaves.append(s)
        counter, feed = self.slaves
        self.sig = np.array([counter.getInteger([1])[0], *feed.getReal([11]), *feed.getInteger([12]),
                             *feed.getBoolean([13])], dtype=float)
        self.comps = [
            kernel.Component(counter.component, kernel.function_addresses(counter.dll),
                             integer_out=([1], [0]),
                             error_count=ctypes.addressof(self.logged) if count_from is not None else 0),
            kernel.Component(feed.component, kernel.function_addresses(feed.dll),
                             real_in=([1], [0], [0.5], [0.25]), integer_in=([2], [0]),
                             boolean_in=([3], [0]), real_out=([11], [1]),
                             integer_out=(list(int_vr), [2] * len(int_vr)), boolean_out=([13], [3]))]

    def args(self, master, order, zero_first_inputs=False):
        return (self.sig, self.comps, order, master, 0.0, H, 1e8, zero_first_inputs, np.arange(4))

    def close(self):
        for s in self.slaves:
            s.terminate()
            s.freeInstance()


def c_twin(cfmus, tmp_path, master, order, t_end=0.55, zero_first_inputs=False, **kw):
    a, b = CSystem(cfmus, tmp_path / "a", t_end, **kw), CSystem(cfmus, tmp_path / "b", t_end, **kw)
    return ((a, b), kernel.build(*a.args(master, order, zero_first_inputs)),
            Oracle(*b.args(master, order, zero_first_inputs)))


@pytest.mark.parametrize("master", MASTERS)
def test_integer_and_boolean_signals_cross_connections(cfmus, tmp_path, master):
    systems_, K, oracle = c_twin(cfmus, tmp_path, master, [0, 1], t_end=100.0)
    try:
        got, want = run_chunks(K, 4, 8, chunk=3), oracle.run(0, 8, 8, 1)
        assert_same_run(got, want)
        rows = got[3]
        count = np.arange(1, 9)
        assert same(rows[:, 0], count.astype(float))
        seen = count if master == "gauss-seidel" else count - 1  # Jacobi: the count of t_k
        assert same(rows[:, 1], seen * 0.5 + 0.25)
        assert same(rows[:, 2], seen.astype(float))
        assert same(rows[:, 3], (seen != 0).astype(float))
    finally:
        for s in systems_:
            s.close()


def test_zero_first_inputs_zero_every_type_at_the_first_step_only(cfmus, tmp_path):
    systems_, K, oracle = c_twin(cfmus, tmp_path, "gauss-seidel", [0, 1], t_end=100.0,
                                 zero_first_inputs=True)
    try:
        got, want = run_chunks(K, 4, 3), oracle.run(0, 3, 3, 1)
        assert_same_run(got, want)
        # step 0 sees 0 / false, step k > 0 the count k+1 just published: 0.5 count + 0.25
        assert same(got[3][:, 1:], [[0.0, 0.0, 0.0], [1.25, 2.0, 1.0], [1.75, 3.0, 1.0]])
    finally:
        for s in systems_:
            s.close()


@pytest.mark.parametrize("master, order", [("jacobi", [0, 1]), ("gauss-seidel", [0, 1]),
                                           ("gauss-seidel", [1, 0])])
def test_an_fmu_requested_end_stops_at_t_k_with_nothing_of_that_step_published(
        cfmus, tmp_path, master, order):
    systems_, K, oracle = c_twin(cfmus, tmp_path, master, order, t_end=0.55)
    try:
        got, want = run_chunks(K, 4, 20, chunk=4), oracle.run(0, 20, 20, 1)
        assert_same_run(got, want)
        code, k, times, rows, comp, t = got
        assert (code, k, comp) == (kernel.TERMINATED, 6, 0) and same(t, 6 * H)  # first t_k >= 0.55
        assert len(rows) == 6 and same(systems_[0].sig, rows[-1])  # sig: t_6, Feedthrough's too
        assert same(systems_[0].sig, systems_[1].sig)
    finally:
        for s in systems_:
            s.close()


def test_an_end_the_fmu_explains_with_a_logged_error_is_a_fault(cfmus, tmp_path):
    # the Counter logs its end at fmi2Discard level; a host counting those as errors
    systems_, K, oracle = c_twin(cfmus, tmp_path, "gauss-seidel", [0, 1], t_end=0.55, count_from=2)
    try:
        got, want = run_chunks(K, 4, 20), oracle.run(0, 20, 20, 1)
        assert_same_run(got, want)
        assert got[:2] == (kernel.FMI_ERROR, 6) and got[4] == 0
        assert got[5][:2] == ("fmi2DoStep", 2) and systems_[0].logged.value == 1
    finally:
        for s in systems_:
            s.close()


def test_a_c_fmu_error_names_the_call_and_status(cfmus, tmp_path):
    systems_, K, oracle = c_twin(cfmus, tmp_path, "gauss-seidel", [0, 1], t_end=100.0, int_vr=(99,))
    try:
        got, want = run_chunks(K, 4, 5), oracle.run(0, 5, 5, 1)
        assert_same_run(got, want)
        assert got[:2] == (kernel.FMI_ERROR, 0) and got[4] == 1
        assert got[5] == ("fmi2GetInteger", 3, 0.0)
    finally:
        for s in systems_:
            s.close()


# --- through simulate(): the kernel option, bit for bit ------------------------------------------
def both_kernels(path, **kw):
    out = []
    for k in ("python", "compiled"):
        try:
            res = simulate(path, kernel=k, **kw)
            out.append((res, None))
        except SimulationError as err:
            out.append((err.result, str(err)))
    (a, ea), (b, eb) = out
    assert b.meta["kernel"] == "compiled" and a.meta["kernel"] == "python"
    assert ea == eb, (ea, eb)
    assert a.names == b.names and np.array_equal(a.time, b.time) and np.array_equal(a.data, b.data)
    assert a.meta.get("ended_by") == b.meta.get("ended_by")
    return a, ea


# through simulate() on one system per paper (every packed system is compared step by step above;
# each run keeps its FMUs' libraries loaded, and the session's process has a memory-map limit)
@pytest.mark.parametrize("system", ["example/msd_pd", "flexjoint/c3", "liu2024/s2", "oadp/oadp", "qcm/s1_dob"])
@pytest.mark.parametrize("master", MASTERS)
def test_simulate_gives_the_same_rows_with_either_kernel(build_for, system, master):
    built = build_for(system)
    path = built / "ssp" / f"{system}.ssp"
    with tempfile.TemporaryDirectory() as tmp:
        exp = open_system(path, tmp)[0].experiment
    both_kernels(path, master=master, stop=(exp.start or 0.0) + STEPS * exp.step, record_every=3)


@pytest.mark.parametrize("master", MASTERS)
def test_faults_and_multirate_are_the_same_with_either_kernel(example_ssp, master):
    _, err = both_kernels(example_ssp, master=master, stop=2.0, divergence_limit=0.5)
    assert "exceeds the divergence limit 0.5" in err
    _, err = both_kernels(example_ssp, master=master, stop=0.5, parameters={"plant.m": -1.0})
    assert "mass m must be > 0" in err
    res, err = both_kernels(example_ssp, master=master, stop=0.5, rates={"reference": 7, "controller": 3})
    assert err is None and res.rows == 501


# --- FMI 3.0 components: whole-array get/set, kernel == Python loop, bit for bit --------------

def fmi3_systems(built3):
    return sorted((built3 / "ssp3").glob("*/*.ssp"))


def stop_after(path, steps):
    with tempfile.TemporaryDirectory() as tmp:
        exp = open_system(path, tmp)[0].experiment
    return (exp.start or 0.0) + steps * exp.step


@pytest.mark.parametrize("master", MASTERS)
def test_kernel_equals_the_python_master_on_every_fmi3_system(built3, master):
    paths = fmi3_systems(built3)
    assert len(paths) >= 5
    differ = []
    for path in paths:
        want, _, got, (ref_t, times), stop = kernel_and_master_rows(path, master, 300)
        if stop[:2] != (kernel.OK, 300) or not (same(times, ref_t) and same(got, want)):
            differ.append(f"{path.parent.name}/{path.stem}: {stop}")
    assert not differ, differ


@pytest.mark.parametrize("master", MASTERS)
def test_simulate_steps_fmi3_systems_in_the_compiled_kernel_like_the_python_loop(built3, master):
    for path in (built3 / "ssp3" / "example" / "msd_pd.ssp", built3 / "ssp3" / "liu2024" / "s4.ssp"):
        res, err = both_kernels(path, master=master, stop=stop_after(path, 300), record_every=3)
        assert err is None and res.rows == 101


@pytest.mark.parametrize("master", MASTERS)
def test_array_elements_not_wired_keep_their_bound_values_in_the_compiled_kernel(built3, master):
    # liu2024/s4: z's inputs u1[1], u1[2], u2[1] are wired, u2[2] and u3 are not; the kernel sets
    # u2 whole every step, so u2[2] must keep its bound value there too
    path = built3 / "ssp3" / "liu2024" / "s4.ssp"
    stop = stop_after(path, 300)
    bound, _ = both_kernels(path, master=master, stop=stop, parameters={"z.u2[2]": 0.25})
    plain, _ = both_kernels(path, master=master, stop=stop)
    assert not np.array_equal(bound.data, plain.data)


@pytest.mark.parametrize("master", MASTERS)
def test_fmi3_zero_first_inputs_and_multirate_are_the_same_in_both_kernels(built3, master):
    # FMPy's convention zeroes the first step's wired inputs only: z.u2[2] keeps its bound value
    path = built3 / "ssp3" / "liu2024" / "s4.ssp"
    res, err = both_kernels(path, master=master, stop=stop_after(path, 120), convention="fmpy",
                            rates={"ctrl": 3, "z": 2}, parameters={"z.u2[2]": 0.25})
    assert err is None and res.rows > 120


@pytest.mark.parametrize("master", MASTERS)
def test_a_divergence_in_an_fmi3_system_stops_both_kernels_alike(example_built, master):
    path = example_built / "ssp3" / "example" / "msd_pd.ssp"
    res, err = both_kernels(path, master=master, stop=2.0, divergence_limit=1e3,
                            parameters={"controller.kd": -200.0})
    assert "exceeds the divergence limit 1000" in err and 1 < res.rows < 2001


def test_an_fmi3_type_the_kernel_does_not_carry_keeps_the_python_loop(example_built):
    ex = load(example_built / "ssp3" / "example" / "msd_pd.ssp", "jacobi", 1)
    try:
        assert ex.kernel == "compiled" and kernel.unsupported(ex) is None
        port = ex.wired["plant"].out[0][0]
        port.fmi_type = "Float32"  # as _Wired lays out a Float32 output
        why = kernel.unsupported(ex)
        assert why.startswith("component 'plant': FMI 3.0 Float32 signals (") and "\n" not in why
        with pytest.raises(ValueError, match="Float32"):
            components_of(ex)
    finally:
        ex.close()


@pytest.fixture(scope="module")
def mixed_ssp(example_built, tmp_path_factory):
    """ssp3/example/msd_pd.ssp (SSP 1.0, scalars only) with its plant swapped for the FMI 2.0
    build: FMI 3.0 controller, reference, noise and sensor around an FMI 2.0 plant."""
    import zipfile
    src = example_built / "ssp3" / "example" / "msd_pd.ssp"
    out = tmp_path_factory.mktemp("mixed") / "msd_pd_mixed.ssp"
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as m:
        for item in z.infolist():
            data = z.read(item)
            if item.filename == "resources/MassSpringDamper.fmu":
                data = (example_built / "fmus" / "MassSpringDamper.fmu").read_bytes()
            m.writestr(item, data)
    return out


@pytest.mark.parametrize("master", MASTERS)
def test_a_mixed_fmi2_fmi3_system_steps_alike_in_both_kernels_and_as_its_fmi2_build(
        example_built, mixed_ssp, master):
    ex = load(mixed_ssp, master, 1)
    try:
        assert {n: i.fmi3 for n, i in ex.instances.items()}["plant"] is False
        assert sum(i.fmi3 for i in ex.instances.values()) == 4 and ex.kernel == "compiled"
    finally:
        ex.close()
    want, _, got, (ref_t, times), stop = kernel_and_master_rows(mixed_ssp, master, 300)
    assert stop[:2] == (kernel.OK, 300) and same(times, ref_t) and same(got, want)
    fmi2, _, _, _, _ = kernel_and_master_rows(example_built / "ssp" / "example" / "msd_pd.ssp", master, 300)
    assert same(got, fmi2)  # the FMI 3.0 components give the FMI 2.0 build's bits


@pytest.fixture(scope="module")
def tally_ssp(tmp_path_factory):
    """Two stock pythonfmu3 Tally FMUs (tests/stockfmu3): a.count (Int32) into b.n_in (Int32) and
    b.x (Float64), a.odd (Boolean) into b.flag_in; b's outputs back into a."""
    import stockfmu3
    from cfmu.system import make_ssp
    out = tmp_path_factory.mktemp("tally")
    fmu = stockfmu3.build(out)["Tally"]
    return make_ssp(out / "tally.ssp", {"a": fmu, "b": fmu},
                    [("a.count", "b.n_in"), ("a.count", "b.x"), ("a.odd", "b.flag_in"),
                     ("b.n_out", "a.n_in"), ("b.flag_out", "a.flag_in")], stop=2.0, step=0.1)


@pytest.mark.parametrize("master", MASTERS)
def test_fmi3_int32_and_boolean_signals_are_the_same_in_both_kernels(tally_ssp, master):
    res, err = both_kernels(tally_ssp, master=master, order=["a", "b"])
    assert err is None and res.rows == 21
    count = res["a.count"][1:]
    assert np.array_equal(count, np.arange(1, 21))
    seen = count if master == "gauss-seidel" else count - 1  # Jacobi: a's count of t_k
    assert np.array_equal(res["b.n_out"][1:], seen) and np.array_equal(res["b.y"][1:], seen)
    assert np.array_equal(res["b.flag_out"][1:], seen % 2 == 1)


@pytest.fixture(scope="module")
def tally_arrays_ssp(tally_ssp):
    """Tally a into elements of b's array inputs: a.count -> b.ns[2], a.odd -> b.flags[1]; the
    other elements bound (ns[1] = 7, ns[3] = -4, flags[2] = true)."""
    from cfmu.system import make_ssp
    fmu = tally_ssp.parent / "Tally.fmu"
    return make_ssp(tally_ssp.parent / "tally_arrays.ssp", {"a": fmu, "b": fmu},
                    [("a.count", "b.ns[2]"), ("a.odd", "b.flags[1]")],
                    {"b.ns": [7, 0, -4], "b.flags": [False, True]}, stop=2.0, step=0.1, version="2.0")


@pytest.mark.parametrize("master", MASTERS)
def test_fmi3_int32_and_boolean_array_elements_not_wired_keep_their_bound_values(tally_arrays_ssp, master):
    ex = load(tally_arrays_ssp, master, 1)
    try:
        layouts = {p.fmi_type: (p.nvr, p.total, list(p.pos)) for p, *_ in ex.wired["b"].inp}
        assert layouts == {"Int32": (1, 3, [1]), "Boolean": (1, 2, [0])} and ex.kernel == "compiled"
    finally:
        ex.close()
    res, err = both_kernels(tally_arrays_ssp, master=master, order=["a", "b"])
    assert err is None and res.rows == 21
    count = res["a.count"][1:]
    seen = count if master == "gauss-seidel" else count - 1
    assert np.array_equal(res["b.ns_code"][1:], 7 + 10 * seen - 400)
    assert np.array_equal(res["b.flags_code"][1:], seen % 2 + 2)


@pytest.mark.parametrize("master", MASTERS)
def test_an_fmi3_requested_end_is_the_same_in_both_kernels(tally_ssp, master):
    res, err = both_kernels(tally_ssp, master=master, order=["a", "b"], parameters={"b.t_end": 0.55})
    # b asks to end in the step from t_6 = 0.6, which it completes: the run ends at t_7
    assert err is None and res.rows == 8 and res.time[-1] == pytest.approx(0.7)
    assert res.meta["ended_by"][0] == "b" and res.meta["ended_by"][1] == pytest.approx(0.7)


_DOSTEP3 = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_bool,
                            *[ctypes.POINTER(ctypes.c_bool)] * 3, ctypes.POINTER(ctypes.c_double))


def returning_early(inst, t_early):
    """inst's own fmi3DoStep, reporting earlyReturn (at half the step) from t_early on: pythonfmu3
    0.3.4 drops a slave's earlyReturn, so the host side reports it for the real FMU."""
    real = _DOSTEP3(kernel.function_addresses(inst.slave.dll, fmi3=True)[6])

    def do_step(c, t, h, no_set, event, terminate, early, last):
        status = real(c, t, h, no_set, event, terminate, early, last)
        if t >= t_early:
            early[0], last[0] = True, t + h / 2
        return status
    return _DOSTEP3(do_step)


@pytest.mark.parametrize("master", MASTERS)
def test_an_fmi3_early_return_is_the_same_fault_in_both_kernels(tally_ssp, master):
    ref, ex = (load(tally_ssp, master, 20, order=["a", "b"]) for _ in range(2))
    try:
        ref.instances["a"]._fn["fmi3DoStep"] = shim = returning_early(ref.instances["a"], 0.35)
        rows = []
        with pytest.raises(FMUError) as want:
            while ref.step():
                rows.append(ref.sig.copy())
        comps, order = components_of(ex)
        comps[0].functions = (*comps[0].functions[:6], ctypes.cast(
            keep := returning_early(ex.instances["a"], 0.35), ctypes.c_void_p).value)
        code, k, times, got, comp, (t, last) = run_chunks(build(ex, comps, order), len(ex.sig), 20, chunk=3)
        assert (code, k, comp) == (kernel.EARLY_RETURN, ref.k, 0) == (kernel.EARLY_RETURN, 4, 0)
        assert same(got, rows) and same(ex.sig, ref.sig) and (t, last) == (0.4, 0.45)
        with pytest.raises(FMUError) as err:
            ex.instances["a"].early_return(t, ex.settings.step, last)
        assert str(err.value) == str(want.value) and "earlyReturn at t=0.45" in str(err.value)
    finally:
        ref.close()
        ex.close()
    del shim, keep
