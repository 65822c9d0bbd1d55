"""The compiled stepping kernel (orchestrator/_kernel.c) against the Python loop, the reference
master (``Execution.step``: orchestrator/algorithms.py over Execution.set_inputs, do_step,
fetch and publish).

Every scenario runs in both and they must agree bit for bit (the float64 bits of every column,
so NaN and -0.0 too), at two levels:

* the kernel's own API (:func:`kernel_and_python`): ``K.run`` in chunks on one Execution against
  ``Execution.step()`` on a twin: times, rows under record_every, the macro step reached, the
  signals where the run stopped, and how it stopped (the kernel's code read as the compiled
  loop reads it, ``loop.kernel_stopped``, against ``ended_by`` or the error's text);
* whole runs through :func:`dobsim.orchestrator.simulate` (:func:`both_kernels`),
  ``kernel="python"`` against ``kernel="compiled"``.

The FMUs are the real packed systems of the build and the C FMUs compiled by tests/cfmu.
"""
import ctypes
import dataclasses
import tempfile
from pathlib import Path

import numpy as np
import pytest

from dobsim.orchestrator import kernel
from dobsim.orchestrator import loop, plan
from dobsim.orchestrator.plan import components_of
from dobsim.orchestrator import SimulationError, simulate
from dobsim.orchestrator.execution import Execution, RunOptions
from dobsim.orchestrator.fmu import FMUError
from dobsim.orchestrator.system import open_system

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = [pytest.mark.skipif(kernel.UNAVAILABLE is not None, reason=str(kernel.UNAVAILABLE)),
              pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")]

STEPS = 200
MASTERS = ("jacobi", "gauss-seidel")


# --- the kernel over an Execution, and the Python loop over its twin -----------------------
def build(ex, comps, order):
    """The kernel over ``comps`` with the Execution's settings, a row holding every signal."""
    s = ex.settings
    return kernel.build(ex.sig, comps, order, s.master, s.start, s.step, s.divergence_limit,
                        s.zero_first_inputs, np.arange(len(ex.sig)))


def load(path, master, steps=STEPS, parameters=None, setup=None, **options):
    """An initialised Execution set to run `steps` macro steps (of the SSD's step by default);
    setup(ex), when given, runs before the initialisation."""
    with tempfile.TemporaryDirectory() as tmp:
        exp = open_system(path, tmp)[0].experiment
    start, h = exp.start or 0.0, options.get("step") or exp.step
    ex = Execution(path, RunOptions(master=master, stop=start + steps * h, **options), parameters)
    if setup is not None:
        setup(ex)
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


def step_python(ex, k_end, every=1):
    """The Python loop from ex.k to k_end, rows kept as K.run writes them (after the macro step
    reaching k when k % every == 0 or k == k_end), stopping where the kernel stops: at an end
    (ex.ended_by) or a fault. Returns (times, rows, the FMUError or None)."""
    times, rows, error = [], [], None
    try:
        while ex.k < k_end and ex.ended_by is None and ex.step():
            if ex.k % every == 0 or ex.k == k_end:
                times.append(ex.t)
                rows.append(ex.sig.copy())
    except FMUError as err:
        error = err
    return np.array(times), np.array(rows).reshape(len(rows), len(ex.sig)), error


def same(a, b):
    """Bit for bit: the same shape and the same float64 bits (NaN equals itself, -0.0 is not 0.0)."""
    return np.array_equal(np.asarray(a, dtype=float).view(np.uint64), np.asarray(b, dtype=float).view(np.uint64))


@dataclasses.dataclass
class Stepped:
    """A run of :func:`kernel_and_python`: what the kernel returned (the Python loop did the same)."""
    code: int
    k: int
    times: np.ndarray
    rows: np.ndarray
    component: str | None  # the stopping component
    detail: object
    names: list            # the columns of rows
    sig: np.ndarray        # the signals where the run stopped
    error: str | None      # the fault's text

    def __getitem__(self, name):
        return self.rows[:, self.names.index(name)]


def kernel_and_python(path, master, steps=STEPS, chunk=64, every=1, setup=None, patch=None, parameters=None,
                      **options):
    """Run `path` over `steps` macro steps in the Python loop and in the kernel (`chunk` steps a
    call), each on its own Execution (setup(ex) before and patch(ex) after the initialisation of
    both), assert that the two agree bit for bit, and return the kernel's run.

    Compared: times, rows, the macro step reached, the signals where they stopped (with
    every == 1 also: those of the last row, as nothing of a stopped macro step stays
    published), and the stop: the compiled loop's reading of the kernel's code (ended_by, or
    the error's text) against what the Python loop did.
    """
    where = f"{Path(path).parent.name}/{Path(path).stem}"
    ref = load(path, master, steps, parameters, setup, **options)
    try:
        if patch is not None:
            patch(ref)
        sig0 = ref.sig.copy()
        want_t, want, error = step_python(ref, steps, every)
        want_stop = ref.k, ref.sig.copy(), ref.ended_by, error and str(error)
    finally:
        ref.close()
    ex = load(path, master, steps, parameters, setup, **options)
    try:
        if patch is not None:
            patch(ex)
        code, k, times, rows, comp, detail = run_chunks(build(ex, *components_of(ex)), len(ex.sig), steps,
                                                        every, chunk)
        error = None
        if code != kernel.OK:
            try:
                loop.kernel_stopped(ex, code, comp, detail)
            except FMUError as err:
                error = str(err)
        run = Stepped(code, k, times, rows, list(ex.instances)[comp] if comp >= 0 else None, detail,
                      list(ex.names), ex.sig.copy(), error)
        ended_by = ex.ended_by
    finally:
        ex.close()
    k_p, sig_p, ended_by_p, error_p = want_stop
    assert same(times, want_t) and same(rows, want), f"{where}: rows differ"
    assert k == k_p and same(run.sig, sig_p), f"{where}: stopped at k={k} vs {k_p}, or sig differs"
    if every == 1:
        assert same(sig_p, want[-1] if len(want) else sig0), f"{where}: sig is not the last row's"
    assert (ended_by, error) == (ended_by_p, error_p), where
    return run


def bad_output_vr(component, kind, vr):
    """A patch: the first `kind` output of `component` gets a value reference its FMU does not
    have, so its get fails in the first step (both loops read the port: the Python loop its
    ``vr``, components_of its variables')."""
    def patch(ex):
        port = next(p for p, _ in ex.wired[component].out if p.type == kind)
        port.vr[0] = vr
        port.variables[0] = dataclasses.replace(port.variables[0], vr=vr)
    return patch


# --- the packed systems --------------------------------------------------------------------

@pytest.mark.parametrize("master", MASTERS)
def test_kernel_equals_the_python_master_on_every_packed_system(built, master):
    paths = sorted(built.glob("ssp/*/*.ssp"))
    assert len(paths) >= 5
    for path in paths:
        run = kernel_and_python(path, master)
        assert (run.code, run.k) == (kernel.OK, STEPS), path


@pytest.mark.parametrize("master", MASTERS)
def test_kernel_equals_the_python_master_with_multirate(example_ssp, master):
    run = kernel_and_python(example_ssp, master, 60, chunk=7, rates={"controller": 3, "plant": 2, "noise": 5})
    assert (run.code, run.k) == (kernel.OK, 60)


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
    run = kernel_and_python(counter_ssp, master, 20, chunk=4, step=0.1, order=["counter", "gain"])
    assert (run.code, run.k, run.component) == (kernel.TERMINATED, 6, "counter")


@pytest.mark.parametrize("master", MASTERS)
@pytest.mark.parametrize("zero_first", (False, True))
def test_multirate_with_chunks_and_sparse_rows_is_the_same_in_both(example_ssp, master, zero_first):
    run = kernel_and_python(example_ssp, master, 59, chunk=7, every=4, zero_first_inputs=zero_first,
                            rates={"controller": 3, "plant": 2, "noise": 5})
    assert (run.code, run.k) == (kernel.OK, 59) and len(run.rows) == 59 // 4 + 1
    assert run.times[-1] == 59 * 1e-3  # k_stop's row, off the record_every grid (msd_pd: h = 1 ms)


def test_a_slow_component_publishes_only_when_its_step_completes(example_ssp):
    x = kernel_and_python(example_ssp, "jacobi", 12, rates={"plant": 4})["plant.x"]
    assert len(set(x[0:3])) == 1 and x[3] != x[2]   # held over k = 1, 2, 3; new at k = 4
    assert len(set(x[3:7])) == 1 and x[7] != x[6]


@pytest.mark.parametrize("master", MASTERS)
def test_divergence_stops_both_alike_and_keeps_sig_at_t_k(example_ssp, master):
    unstable = {"controller.kd": -200.0}  # negative damping: the loop grows like e^(196 t)
    probe = load(example_ssp, master, 60, unstable)
    first = float(np.max(np.abs(probe.sig)))
    probe.close()
    limit = 20 * first
    run = kernel_and_python(example_ssp, master, 60, chunk=9, parameters=unstable, divergence_limit=limit)
    assert run.code == kernel.DIVERGED and 0 < run.k < 40
    assert run.error.startswith(f"diverged at t={(run.k + 1) * 1e-3:.9g}: ")
    assert run.error.endswith(f"exceeds the divergence limit {limit:g}")


@pytest.mark.parametrize("master", MASTERS)
def test_an_fmu_error_stops_both_alike(example_ssp, master):
    # a value reference the controller does not have: its fmi2GetReal fails (pythonfmu: fmi2Fatal)
    run = kernel_and_python(example_ssp, master, 10, patch=bad_output_vr("controller", "Real", 987654))
    assert (run.code, run.k, run.component) == (kernel.FMI_ERROR, 0, "controller")
    assert run.detail[0] == "fmi2GetReal" and run.detail[1] in (3, 4)
    assert run.error.startswith("component 'controller': fmi2GetReal returned fmi2")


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
def typed_ssp(tmp_path_factory):
    """Counter.count (Integer) into Feedthrough feed's real_in (x 0.5 + 0.25) and int_in;
    feed.bool_out (its bool_in bound true) into the Feedthrough echo's bool_in. Counter ends the
    run at counter.t_end (bound 0.55 s). Step H."""
    from cfmu import build as build_cfmu
    from cfmu.system import make_ssp
    out = tmp_path_factory.mktemp("typed_ssp")
    counter, feed = build_cfmu("Counter", out), build_cfmu("Feedthrough", out)
    return make_ssp(out / "typed.ssp", {"counter": counter, "feed": feed, "echo": feed},
                    [("counter.count", "feed.real_in", 0.5, 0.25), ("counter.count", "feed.int_in"),
                     ("feed.bool_out", "echo.bool_in")],
                    {"counter.t_end": 0.55, "feed.bool_in": True}, stop=2.0, step=H)


def numbers_only(ex):
    """Leave out the Feedthroughs' String outputs (wired to nothing), which the kernel does not
    carry: both loops step the numbers alone."""
    for w in ex.wired.values():
        w.out = [o for o in w.out if o.port.type != "String"]


def typed(typed_ssp, master, order, steps, t_end=0.55, setup=None, **kw):
    """kernel_and_python over typed_ssp (Counter's t_end given) without its String outputs."""
    def set_up(ex):
        numbers_only(ex)
        if setup is not None:
            setup(ex)
    return kernel_and_python(typed_ssp, master, steps, setup=set_up, order=order,
                             parameters={"counter.t_end": t_end}, **kw)


@pytest.mark.parametrize("master", MASTERS)
def test_integer_and_boolean_signals_cross_connections(typed_ssp, master):
    run = typed(typed_ssp, master, ["counter", "feed", "echo"], 8, t_end=100.0, chunk=3)
    assert (run.code, run.k) == (kernel.OK, 8)
    count = np.arange(1, 9)
    assert same(run["counter.count"], count)
    seen = count if master == "gauss-seidel" else count - 1  # Jacobi: the count of t_k
    assert same(run["feed.real_out"], seen * 0.5 + 0.25) and same(run["feed.int_out"], seen)
    assert same(run["feed.bool_out"], np.ones(8)) and same(run["echo.bool_out"], np.ones(8))


def test_zero_first_inputs_zero_every_type_at_the_first_step_only(typed_ssp):
    run = typed(typed_ssp, "gauss-seidel", ["counter", "feed", "echo"], 3, t_end=100.0,
                zero_first_inputs=True)
    # step 0 sees 0 / false, step k > 0 the count k+1 just published: 0.5 count + 0.25
    got = np.column_stack([run["feed.real_out"], run["feed.int_out"], run["echo.bool_out"]])
    assert same(got, [[0.0, 0.0, 0.0], [1.25, 2.0, 1.0], [1.75, 3.0, 1.0]])


@pytest.mark.parametrize("master, order", [("jacobi", ["counter", "feed", "echo"]),
                                           ("gauss-seidel", ["counter", "feed", "echo"]),
                                           ("gauss-seidel", ["feed", "echo", "counter"])],
                         ids=("jacobi", "gauss-seidel", "gauss-seidel-counter-last"))
def test_an_fmu_requested_end_stops_at_t_k_with_nothing_of_that_step_published(typed_ssp, master, order):
    # feed and echo first: they have published in the step from t_6 when counter ends the run
    run = typed(typed_ssp, master, order, 20, chunk=4)
    assert (run.code, run.k, run.component) == (kernel.TERMINATED, 6, "counter")
    assert same(run.detail, 6 * H) and len(run.rows) == 6  # first t_k >= 0.55
    assert same(run.sig, run.rows[-1])  # the signals of t_6, feed's and echo's too


def counting_discard_as_errors(component):
    """A setup: the host's logger of `component` counts fmi2Discard messages as errors (as a
    host counting from that level would), so the end the Counter logs at fmi2Discard is one
    explained by an error."""
    from fmpy.fmi2 import fmi2CallbackLoggerTYPE, fmi2Discard

    def setup(ex):
        inst = ex.instances[component]

        def logger(env, instance, status, category, message):
            inst.log.append(message.decode(errors="replace") if message else "")
            inst.errors_logged.value += status >= fmi2Discard
        inst._callbacks.logger = fmi2CallbackLoggerTYPE(logger)  # the struct keeps it alive
    return setup


def test_an_end_the_fmu_explains_with_a_logged_error_is_a_fault(typed_ssp):
    run = typed(typed_ssp, "gauss-seidel", ["counter", "feed", "echo"], 20,
                setup=counting_discard_as_errors("counter"))
    assert (run.code, run.k, run.component) == (kernel.FMI_ERROR, 6, "counter")
    assert run.detail[:2] == ("fmi2DoStep", 2)
    assert run.error.startswith("component 'counter': fmi2DoStep(t=0.6, h=0.1) returned fmi2Discard: ")
    assert run.error.endswith("t_end = 0.55 reached at t = 0.6: the simulation ends")


def test_a_c_fmu_error_names_the_call_and_status(typed_ssp):
    run = typed(typed_ssp, "gauss-seidel", ["counter", "feed", "echo"], 5, t_end=100.0,
                patch=bad_output_vr("feed", "Integer", 99))
    assert (run.code, run.k, run.component) == (kernel.FMI_ERROR, 0, "feed")
    assert run.detail == ("fmi2GetInteger", 3, 0.0)
    assert run.error.startswith("component 'feed': fmi2GetInteger returned fmi2Error: ")


# --- through simulate(): the kernel option, bit for bit ------------------------------------------
def both_kernels(path, **kw):
    """simulate(path, **kw) with kernel="python" and with kernel="compiled": the same rows (bit for
    bit), error text and meta (ended_by, rows, last_time). Returns the Python run's (Result, error)."""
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
    assert a.names == b.names and same(a.time, b.time) and same(a.data, b.data)
    for key in ("ended_by", "rows", "last_time"):  # rows and last_time: a run with keep=False
        assert a.meta.get(key) == b.meta.get(key), key
    return a, ea


def test_an_end_after_a_published_component_is_undone_alike_in_both_kernels(counter_ssp):
    """Gauss-Seidel with gain before counter: in the macro step from t_6 = 0.6 gain publishes
    y = -count = -6, then counter ends the run at t_6. Nothing of that step may stay published
    (_kernel.c's undo): the last row, t_6 (off the record_every grid), holds y of t_6, -5."""
    options = dict(master="gauss-seidel", order=["gain", "counter"], record_every=4)
    res, err = both_kernels(counter_ssp, **options)
    assert err is None and res.meta["ended_by"] == ["counter", 6 * 0.1]
    assert same(res.time, np.array([0, 4, 6]) * 0.1)
    assert same(res["counter.count"], [0.0, 4.0, 6.0]) and same(res["gain.y"], [-0.0, -3.0, -5.0])
    summary, _ = both_kernels(counter_ssp, keep=False, **options)
    assert (summary.meta["rows"], summary.meta["last_time"]) == (3, 6 * 0.1)
    final = {}
    for k in ("python", "compiled"):  # the Execution's own state where the run ended
        ex = Execution(counter_ssp, RunOptions(kernel=k, **options))
        try:
            assert ex.run() == "ended"
            final[k] = ex.k, ex.t, ex.ended_by, ex.sig.copy()
        finally:
            ex.close()
    (k_p, t_p, end_p, sig_p), (k_c, t_c, end_c, sig_c) = final["python"], final["compiled"]
    assert (k_p, t_p, end_p) == (k_c, t_c, end_c) == (6, 6 * 0.1, ("counter", 6 * 0.1))
    assert same(sig_p, sig_c) and same(sig_c, [6.0, -5.0])
    run = kernel_and_python(counter_ssp, "gauss-seidel", 20, chunk=4, every=4, step=0.1, order=["gain", "counter"])
    assert (run.code, run.k, run.component) == (kernel.TERMINATED, 6, "counter") and same(run.sig, [6.0, -5.0])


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
    for path in paths:
        run = kernel_and_python(path, master, 300)
        assert (run.code, run.k) == (kernel.OK, 300), path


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
        assert ex.kernel == "compiled" and plan.unsupported(ex) is None
        port = ex.wired["plant"].out[0][0]
        port.type = "Binary"  # as _Wired lays out a Binary output: carried by the Python loop
        why = plan.unsupported(ex)
        assert why.startswith("component 'plant': Binary signals (") and "\n" not in why
        with pytest.raises(ValueError, match="Binary"):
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
    run = kernel_and_python(mixed_ssp, master, 300)
    assert (run.code, run.k) == (kernel.OK, 300)
    fmi2 = kernel_and_python(example_built / "ssp" / "example" / "msd_pd.ssp", master, 300)
    assert same(run.rows, fmi2.rows)  # the FMI 3.0 components give the FMI 2.0 build's bits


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


@pytest.fixture(scope="module")
def stops_ssp(tmp_path_factory):
    """Two C Stop3 FMUs (tests/cfmu/models3): `end` completes the step reaching 0.5 s and asks to
    end there; `fail` fails that same step (fmi3Error)."""
    from cfmu import build3
    from cfmu.system import make_ssp
    out = tmp_path_factory.mktemp("stops")
    fmu = build3("Stop3", out)
    return make_ssp(out / "stops.ssp", {"end": fmu, "fail": fmu}, (),
                    {"end.t_end": 0.5, "fail.t_end": 0.5, "fail.fail": True}, stop=2.0, step=0.1, version="2.0")


@pytest.mark.parametrize("master", MASTERS)
def test_a_fault_after_an_fmi3_end_in_the_same_step_is_the_fault_alone_in_both_kernels(stops_ssp, master):
    res, err = both_kernels(stops_ssp, master=master)  # order: end, then fail
    assert err.startswith("stops: component 'fail': fmi3DoStep(t=0.4, h=0.1) returned fmi3Error")
    assert "ended_by" not in res.meta and res.rows == 5  # t = 0 .. 0.4
    run = kernel_and_python(stops_ssp, master, 20)
    assert (run.code, run.k, run.component) == (kernel.FMI_ERROR, 4, "fail") and same(run.sig, run.rows[-1])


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
            loop.kernel_stopped(ex, code, comp, (t, last))  # as the compiled loop reads the stop
        assert str(err.value) == str(want.value) and "earlyReturn at t=0.45" in str(err.value)
    finally:
        ref.close()
        ex.close()
    del shim, keep


@pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")
@pytest.mark.parametrize("master", MASTERS)
def test_a_stopped_macro_step_puts_the_int64_signals_back(c_fmus3, tmp_path, master):
    """a -> b (Numbers3, Int64 and UInt64 wired): a publishes its 64-bit outputs, then b's Float32
    output (1e30) diverges in the same macro step; the kernel's undo restores the int64 vector as it
    restores sig (a sentinel set before the run is back, not a's values)."""
    from cfmu.system import make_ssp
    fmu = c_fmus3["Numbers3"]
    path = make_ssp(tmp_path / "undo.ssp", {"a": fmu, "b": fmu}, [("a.i64_out", "b.i64_in"), ("a.u64_out", "b.u64_in")],
                    {"b.f32_in": 1e30}, version="2.0", stop=0.3, step=0.1)
    ex = load(path, master, 3)
    try:
        wide = plan.Wide(ex)
        wide.load(ex.strings)
        assert sorted(ex.strings) == sorted([9007199254740993, 18000000000000000000] * 2)  # the FMUs' starts
        wide.isig[:] = -12345
        sig = ex.sig.copy()
        p = plan.plan_of(ex, ex.record, wide.record)
        p.limit = 1e20  # below b.f32_out: its publish stops the macro step (the start values passed 1e300)
        K = p.build(ex.sig, wide.isig)
        t_buf, r_buf, i_buf = np.empty(4), np.empty((4, len(ex.sig))), np.empty((4, len(wide.record)), dtype=np.int64)
        code, k, n, c, detail = K.run(0, 3, 3, 1, t_buf, r_buf, None, i_buf)
        assert (code, k, n, list(ex.instances)[c]) == (kernel.DIVERGED, 0, 0, "b")
        assert wide.isig.tolist() == [-12345] * len(ex.strings) and np.array_equal(ex.sig, sig)
    finally:
        ex.close()
