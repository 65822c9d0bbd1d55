"""Model Exchange FMUs (FMI 2.0) hosted by dobsim's own integrators (orchestrator/me.py), alone
and inside a co-simulation system: C test FMUs of tests/cfmu against analytic solutions, FMPy's
ME path and scipy."""
import subprocess
import sys
import zipfile

import fmpy
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dobsim.orchestrator import simulate
from dobsim.orchestrator.problems import SSPError

DOBSIM = [sys.executable, "-m", "dobsim"]

# expected: the example's sensor input u3 is open; StairME's 4.8 s is not on the 0.25 s grid
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning",
                                        "ignore:stop time .* is not a multiple of the step:UserWarning")


def _fmpy(path, **kw):
    return fmpy.simulate_fmu(str(path), fmi_type="ModelExchange", record_events=False, **kw)


def _ball(t, h0=1.0, g=9.81, e=0.7):
    """Height of the bouncing ball, analytic: (h(t), impact times, apex heights)."""
    v = np.sqrt(2 * g * h0)
    impacts, apexes, tb = [np.sqrt(2 * h0 / g)], [], np.sqrt(2 * h0 / g)
    while tb < t[-1]:
        v *= e
        apexes.append(v * v / (2 * g))
        tb += 2 * v / g
        impacts.append(tb)
    h = np.where(t < impacts[0], h0 - g * t * t / 2, 0.0)
    v = np.sqrt(2 * g * h0)
    for a, b in zip(impacts, impacts[1:]):
        v *= e
        s = t - a
        h = np.where((t >= a) & (t < b), v * s - g * s * s / 2, h)
    return h, impacts, apexes


def test_bouncing_ball_analytic_and_fmpy(c_fmus):
    fmu = c_fmus["BouncingBall"]
    r = simulate(fmu, step=1e-3, rtol=1e-8)
    t, h, n = r.time, r["BouncingBall.h"], r["BouncingBall.bounces"]
    exact, impacts, apexes = _ball(t)
    assert np.max(np.abs(h - exact)) < 1e-6
    # each bounce is seen at the first grid point after the analytic impact
    seen = t[np.flatnonzero(np.diff(n)) + 1]
    assert len(seen) == 4 and np.all(seen >= np.array(impacts[:4]) - 1e-9) and np.all(seen - impacts[:4] < 1e-3)
    # apex heights e^(2n) h0 (the grid misses the apex by at most g/2 (h/2)^2)
    for k, (a, b) in enumerate(zip(impacts[:3], impacts[1:4])):
        assert abs(h[(t > a) & (t < b)].max() - apexes[k]) < 2e-6
    ref = _fmpy(fmu, solver="CVode", relative_tolerance=1e-8, output_interval=1e-3, stop_time=2)
    assert np.array_equal(ref["time"], t)
    assert np.max(np.abs(ref["h"] - h)) < 1e-7


def test_fmi3_bouncing_ball_is_the_fmi2_one_and_fmpys(c_fmus, c_fmus3):
    fmu = c_fmus3["BouncingBall3"]
    r = simulate(fmu, step=1e-3, rtol=1e-8)
    r2 = simulate(c_fmus["BouncingBall"], step=1e-3, rtol=1e-8)
    assert np.array_equal(r["BouncingBall3.h"], r2["BouncingBall.h"])
    assert np.array_equal(r["BouncingBall3.bounces"], r2["BouncingBall.bounces"])
    ref = _fmpy(fmu, solver="CVode", relative_tolerance=1e-8, output_interval=1e-3, stop_time=2)
    assert np.max(np.abs(ref["h"] - r["BouncingBall3.h"])) < 1e-7
    euler = simulate(fmu, step=1e-3, solver="euler")
    ref = _fmpy(fmu, solver="Euler", step_size=1e-3, output_interval=1e-3, stop_time=2)
    assert np.max(np.abs(ref["h"] - euler["BouncingBall3.h"])) < 1e-12
    run = subprocess.run(DOBSIM + ["check", str(fmu)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_van_der_pol_fmpy_and_lsoda(c_fmus):
    fmu = c_fmus["VanDerPol"]
    r = simulate(fmu, interface="me", rtol=1e-6)
    assert r.meta["kernel"] == "compiled"  # the compiled kernel steps the compiled ME step
    x = np.c_[r["VanDerPol.x0"], r["VanDerPol.x1"]]
    ref = _fmpy(fmu, solver="CVode", relative_tolerance=1e-6, output_interval=0.01, stop_time=20)
    # the same CVODE settings as FMPy's (BDF, rtol, atol = rtol x nominal, maxStep span / 50)
    assert np.max(np.abs(np.c_[ref["x0"], ref["x1"]] - x)) < 1e-9
    sol = solve_ivp(lambda t, y: [y[1], (1 - y[0] ** 2) * y[1] - y[0]], (0, 20), [2, 0], method="LSODA",
                    rtol=1e-10, atol=1e-12, t_eval=r.time)
    err = np.max(np.abs(sol.y.T - x))
    assert 1e-7 < err < 1e-3  # rtol 1e-6 over ten periods; tighter rtol gets closer:
    tight = simulate(fmu, interface="me", rtol=1e-9)
    assert np.max(np.abs(sol.y[0] - tight["VanDerPol.x0"])) < err / 100


def test_dahlquist_exact_and_fixed_steps(c_fmus):
    fmu = c_fmus["Dahlquist"]
    t_cv = simulate(fmu, interface="me", rtol=1e-9, atol=1e-12)
    assert np.max(np.abs(t_cv["Dahlquist.x"] - np.exp(-t_cv.time))) < 1e-8
    h = 0.1  # Euler and RK4: the stability polynomials, step by step
    euler = simulate(fmu, interface="me", solver="euler", step=h)
    k = np.arange(len(euler.time))
    np.testing.assert_allclose(euler["Dahlquist.x"], (1 - h) ** k, rtol=1e-12)
    rk4 = simulate(fmu, interface="me", solver="rk4", step=h, solver_step=h / 4)
    R = 1 - h / 4 + (h / 4) ** 2 / 2 - (h / 4) ** 3 / 6 + (h / 4) ** 4 / 24
    np.testing.assert_allclose(rk4["Dahlquist.x"], R ** (4 * k), rtol=1e-12)
    assert np.max(np.abs(rk4["Dahlquist.x"] - np.exp(-rk4.time))) < 3e-9  # O(h^4)
    with pytest.raises(SSPError, match="not a whole multiple of the solver step 0.03"):
        simulate(fmu, interface="me", solver="euler", solver_step=0.03)


def test_euler_is_fmpys_and_rk4_is_textbook(c_fmus):
    fmu, h = c_fmus["VanDerPol"], 2.0 ** -7
    r = simulate(fmu, interface="me", solver="euler", step=h, stop=5)
    ref = _fmpy(fmu, solver="Euler", step_size=h, output_interval=h, stop_time=5)
    assert np.array_equal(ref["x0"], r["VanDerPol.x0"]) and np.array_equal(ref["x1"], r["VanDerPol.x1"])
    r = simulate(fmu, interface="me", solver="rk4", step=h, stop=5)

    def f(x):
        return np.array([x[1], 1.0 * ((1.0 - x[0] * x[0]) * x[1]) - x[0]])
    x, rows = np.array([2.0, 0.0]), [np.array([2.0, 0.0])]
    for _ in range(len(r.time) - 1):
        k1 = f(x)
        k2 = f(x + h / 2 * k1)
        k3 = f(x + h / 2 * k2)
        k4 = f(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        rows.append(x)
    assert np.array_equal(np.array(rows), np.c_[r["VanDerPol.x0"], r["VanDerPol.x1"]])


@pytest.mark.parametrize("solver", ["cvode", "euler"])
@pytest.mark.parametrize("step", [0.25, 0.3])
def test_stair_time_events_exact(c_fmus, solver, step):
    r = simulate(c_fmus["StairME"], step=step, stop=4.8, solver=solver)
    t = r.time
    assert np.array_equal(r["StairME.counter"], 1 + np.floor(t + 1e-9))
    # the integrator stopped at the event times themselves (the FMU saw whole seconds)
    assert np.array_equal(r["StairME.last_event"], np.floor(t + 1e-9))


@pytest.mark.parametrize("how, ended, step_events", [(1, 0.55, 0), (2, 0.6, 0), (3, 0.6, 1)])
def test_fmu_ends_itself(c_fmus, how, ended, step_events):
    """1: terminateSimulation from fmi2NewDiscreteStates at its time event; 2: from
    fmi2CompletedIntegratorStep; 3: a step event whose fmi2NewDiscreteStates ends it."""
    r = simulate(c_fmus["Quit"], parameters={"Quit.how": how})
    assert tuple(r.meta["ended_by"]) == ("Quit", pytest.approx(ended, abs=1e-12))
    assert r["Quit.x"][-1] == pytest.approx(ended, abs=1e-9)
    assert r["Quit.step_events"][-1] == step_events
    assert r.time[-1] == pytest.approx(0.6)


def test_interface_choice(c_fmus, tmp_path):
    vdp = c_fmus["VanDerPol"]
    cs = simulate(vdp, stop=2)
    assert cs.meta["kernel"] == "compiled"  # co-simulation by default
    me = simulate(vdp, stop=2, interface="me", rtol=1e-9)
    assert 0 < np.max(np.abs(cs["VanDerPol.x0"] - me["VanDerPol.x0"])) < 1e-7
    run = subprocess.run(DOBSIM + ["run", str(c_fmus["BouncingBall"]), "--interface", "cs", "-q",
                                   "--out", str(tmp_path / "a")], capture_output=True, text=True)
    assert run.returncode == 2
    assert run.stderr.strip().splitlines()[-1].startswith("error: interface 'cs': no component offers Co-Simulation")
    run = subprocess.run(DOBSIM + ["run", str(vdp), "--interface", "me", "--solver", "rk4", "--solver-step", "0.005",
                                   "-q", "--out", str(tmp_path / "b")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    with pytest.raises(SSPError, match="component 'nope'"):
        simulate(vdp, interface={"nope": "me"})


def test_check_passes_model_exchange_fmus(c_fmus):
    names = ["BouncingBall", "StairME", "Quit", "VanDerPol", "Dahlquist", "MassSpringDamper"]
    run = subprocess.run(DOBSIM + ["check", *(str(c_fmus[n]) for n in names)], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr


def test_check_model_exchange_rules(c_fmus, tmp_path):
    from dobsim.orchestrator.check import check_paths
    bad = tmp_path / "Bad.fmu"
    with zipfile.ZipFile(c_fmus["BouncingBall"]) as zi, zipfile.ZipFile(bad, "w") as zo:
        for name in zi.namelist():
            data = zi.read(name)
            if name == "modelDescription.xml":
                data = data.replace(b'<Unknown index="4" dependencies=""/>\n    </Derivatives>', b"</Derivatives>")
            zo.writestr(name, data)
    problems = [p for p in check_paths([bad], dynamic=False) if p.rule == "model-exchange"]
    assert [p.element for p in problems] == ['variable "der(v)" (line 26)'], problems


def test_model_exchange_plant_in_the_example_system(example_built, c_fmus, tmp_path):
    """The example's pythonfmu MassSpringDamper replaced by the C ME FMU of the same equations:
    the closed loop agrees with the all-CS run to the integrator's tolerance, under both masters."""
    from dobsim.orchestrator import sspwriter
    src = example_built / "ssp" / "example" / "msd_pd.ssp"
    ssp, annotated = tmp_path / "msd_me.ssp", tmp_path / "msd_me_annotated.ssp"
    for out, annotate in ((ssp, False), (annotated, True)):
        with zipfile.ZipFile(src) as zi, zipfile.ZipFile(out, "w") as zo:
            for it in zi.infolist():
                data = zi.read(it.filename)
                if it.filename == "resources/MassSpringDamper.fmu":
                    data = c_fmus["MassSpringDamper"].read_bytes()
                if it.filename == "SystemStructure.ssd" and annotate:  # the SSD chooses ME for the plant
                    head, master, tail = data.partition(b"<dobsim:Master ")
                    attrs, end, rest = tail.partition(b"/>")
                    data = head + master + attrs + b'><dobsim:Interface component="plant" use="me"/></dobsim:Master>' + rest
                    assert b"dobsim:Interface" in data
                    exp = sspwriter.parse(sspwriter.to_bytes(sspwriter.parse(data))).experiment
                    assert exp.interfaces == {"plant": "me"}  # written and read back
                zo.writestr(it, data)
    assert simulate(annotated, stop=0.01, interface={"plant": "cs"}).meta["kernel"] == "compiled"
    for master in ("gauss-seidel", "jacobi"):
        ref = simulate(src, master=master, stop=1)
        kw = dict(master=master, stop=1, rtol=1e-10, atol=1e-12, interface=None if master == "jacobi" else {"plant": "me"})
        r = simulate(annotated if master == "jacobi" else ssp, **kw)
        assert r.meta["kernel"] == "compiled", r.meta.get("notes")
        for name in ("plant.x", "plant.v", "controller.F"):
            assert np.max(np.abs(r[name] - ref[name])) < 1e-6, (master, name)
        # the compiled kernel steps the ME plant exactly as the Python loop does
        py = simulate(annotated if master == "jacobi" else ssp, kernel="python", **kw)
        assert py.meta["kernel"] == "python" and np.array_equal(py.data, r.data), master
    # multi-rate: the ME plant integrates two macro steps at once, also in the compiled kernel
    kw = dict(stop=0.5, solver="rk4", solver_step=1e-4, rates={"plant": 2})
    r, py = simulate(annotated, **kw), simulate(annotated, kernel="python", **kw)
    assert r.meta["kernel"] == "compiled" and np.array_equal(py.data, r.data)


@pytest.mark.parametrize("solver", ["euler", "rk4"])
def test_compiled_fixed_steps_are_the_python_ones(c_fmus, c_fmus3, monkeypatch, solver):
    """orchestrator/_me.c's compiled step (Euler / RK4 and the event loop) gives the Python
    code's results bit for bit (FMI 2.0 and 3.0, with and without state events)."""
    from dobsim.orchestrator import me
    cases = [(c_fmus["VanDerPol"], dict(interface="me", stop=2, solver_step=1e-3)),
             (c_fmus["BouncingBall"], dict(solver_step=2e-3)), (c_fmus3["BouncingBall3"], {})]
    for fmu, kw in cases:
        fast = simulate(fmu, solver=solver, **kw)
        monkeypatch.setattr(me.FixedStep, "compiled", False)
        slow = simulate(fmu, solver=solver, **kw)
        monkeypatch.setattr(me.FixedStep, "compiled", True)
        assert np.array_equal(fast.data, slow.data), fmu.name


def test_compiled_cvode_callbacks_are_the_python_ones(c_fmus, c_fmus3, monkeypatch):
    """CVODE driven by orchestrator/_me.c (its right-hand side and root functions, CVode calls
    and event loop) gives the Python code's results bit for bit (state events, time events, a
    stiff Van der Pol)."""
    from dobsim.orchestrator import me
    cases = [(c_fmus["VanDerPol"], dict(interface="me", stop=50, step=0.5, parameters={"VanDerPol.mu": 100.0})),
             (c_fmus["BouncingBall"], {}), (c_fmus3["BouncingBall3"], {}), (c_fmus["StairME"], dict(step=0.3, stop=3))]
    for fmu, kw in cases:
        fast = simulate(fmu, **kw)
        monkeypatch.setattr(me.CVode, "compiled", False)
        slow = simulate(fmu, **kw)
        monkeypatch.setattr(me.CVode, "compiled", True)
        assert np.array_equal(fast.data, slow.data), fmu.name


def test_save_and_resume_a_model_exchange_run(c_fmus):
    """An ME run stopped with a snapshot and resumed from it continues where it stopped (CVODE
    restarts at the snapshot: equal to the integrator's tolerance, not bit for bit)."""
    vdp = c_fmus["VanDerPol"]
    whole = simulate(vdp, interface="me", stop=4, rtol=1e-10, atol=1e-12)
    first = simulate(vdp, interface="me", stop=4, rtol=1e-10, atol=1e-12, save_state_at=2.0)
    rest = simulate(vdp, interface="me", stop=4, rtol=1e-10, atol=1e-12, resume_from=first.snapshot)
    assert first.time[-1] == pytest.approx(2.0) and rest.time[-1] == pytest.approx(4.0)
    assert np.max(np.abs(rest["VanDerPol.x0"][-1] - whole["VanDerPol.x0"][-1])) < 1e-7
    # the time events go on after a resume (the next one is part of the snapshot)
    stair = c_fmus["StairME"]
    first = simulate(stair, step=0.25, stop=4, save_state_at=2.5)
    rest = simulate(stair, step=0.25, stop=4, resume_from=first.snapshot)
    assert np.array_equal(rest["StairME.counter"], 1 + np.floor(rest.time + 1e-9))
    assert np.array_equal(rest["StairME.last_event"], np.floor(rest.time + 1e-9))


def test_fmi3_model_exchange_and_co_simulation_fmu(c_fmus, c_fmus3, tmp_path):
    """VanDerPol3 offers both FMI 3.0 interfaces: `--interface me` integrates it as the FMI 2.0
    VanDerPol (bit for bit) and as FMPy's FMI 3.0 ME path; `--interface cs` runs its own RK4
    steps (as FMPy's co-simulation does); the default is co-simulation."""
    from dobsim.orchestrator.results import read_results
    vdp3 = c_fmus3["VanDerPol3"]
    runs = {}
    for interface in ("me", "cs"):
        out = tmp_path / interface
        run = subprocess.run(DOBSIM + ["run", str(vdp3), "--interface", interface, "--rtol", "1e-6", "--stop", "10",
                                       "-q", "--out", str(out)], capture_output=True, text=True)
        assert run.returncode == 0, run.stderr
        runs[interface] = read_results(out / "results.csv")
    me, cs = runs["me"], runs["cs"]
    assert np.array_equal(me["VanDerPol3.x0"], simulate(c_fmus["VanDerPol"], interface="me", stop=10,
                                                        rtol=1e-6)["VanDerPol.x0"])
    ref = _fmpy(vdp3, solver="CVode", stop_time=10, output_interval=0.01, relative_tolerance=1e-6)
    assert np.array_equal(ref["time"], me.time)
    assert np.max(np.abs(ref["x0"] - me["VanDerPol3.x0"])) < 1e-9
    ref_cs = fmpy.simulate_fmu(str(vdp3), fmi_type="CoSimulation", stop_time=10, output_interval=0.01)
    assert np.max(np.abs(ref_cs["x0"] - cs["VanDerPol3.x0"])) < 1e-12
    assert 0 < np.max(np.abs(cs["VanDerPol3.x0"] - me["VanDerPol3.x0"])) < 1e-4  # two integrators, one ODE
    assert np.array_equal(simulate(vdp3, stop=10).data, cs.data)  # co-simulation by default


def test_coupled_model_exchange_components(c_fmus, tmp_path):
    """`couple`: two ME oscillators driving each other, integrated as one ODE system, follow the
    exact solution of the 4-state linear system (the connections evaluated inside the right-hand
    side); held over the macro step, as one by one, they do not. An algebraic loop through
    direct feedthrough is named; Gauss-Seidel is refused."""
    from scipy.linalg import expm

    from cfmu.system import make_ssp
    osc = c_fmus["Oscillator"]
    pair = make_ssp(tmp_path / "pair.ssp", {"a": osc, "b": osc}, [("a.x", "b.F", 2.0, 0.0), ("b.x", "a.F", -3.0, 0.0)],
                    {"b.k": 9.0}, stop=2.0, step=0.01, master="jacobi")
    kw = dict(rtol=1e-10, atol=1e-12)
    held, both = simulate(pair, interface="me", **kw), simulate(pair, couple=[("a", "b")], **kw)
    A = np.array([[0, 1, 0, 0], [-4, -0.5, -3, 0], [0, 0, 0, 1], [2, 0, -9, -0.5]])  # (xa, va, xb, vb), m 1, c 0.5
    exact = np.array([expm(A * t) @ [1, 0, 1, 0.0] for t in both.time])
    for r, lo, hi in ((both, 0, 1e-7), (held, 1e-3, 1)):
        err = max(np.max(np.abs(r["a.x"] - exact[:, 0])), np.max(np.abs(r["b.x"] - exact[:, 2])))
        assert lo <= err < hi, err
    assert "coupled with other components" in " ".join(both.meta["notes"]) and both.meta["kernel"] == "python"
    from dobsim.cli import main
    from dobsim.orchestrator.results import read_results
    assert main(["run", str(pair), "--couple", "a,b", "--rtol", "1e-10", "--atol", "1e-12", "-q",
                 "--out", str(tmp_path / "cli")]) == 0
    assert np.array_equal(read_results(tmp_path / "cli" / "results.csv")["b.x"], both["b.x"])
    # the SSD asks for it: <dobsim:Couple>a b</dobsim:Couple> in dobsim's master annotation
    from dataclasses import replace

    from dobsim.orchestrator import sspwriter
    annotated = tmp_path / "annotated.ssp"
    with zipfile.ZipFile(pair) as zi, zipfile.ZipFile(annotated, "w") as zo:
        for it in zi.infolist():
            data = zi.read(it.filename)
            if it.filename == "SystemStructure.ssd":
                ssd = sspwriter.parse(data)
                data = sspwriter.to_bytes(replace(ssd, experiment=replace(ssd.experiment, couple=(("a", "b"),))))
                assert b"<dobsim:Couple>a b</dobsim:Couple>" in data
                assert sspwriter.parse(data).experiment.couple == (("a", "b"),)
            zo.writestr(it, data)
    assert np.array_equal(simulate(annotated, **kw).data, both.data)
    with pytest.raises(SSPError, match="--couple a,b: coupled components need the Jacobi master"):
        simulate(pair, couple=[("a", "b")], master="gauss-seidel")
    # x declared to depend on F directly: a.F -> b.x -> b.F -> a.x -> a.F is an algebraic loop
    fed = tmp_path / "Fed.fmu"
    with zipfile.ZipFile(osc) as zi, zipfile.ZipFile(fed, "w") as zo:
        for it in zi.infolist():
            data = zi.read(it.filename)
            if it.filename == "modelDescription.xml":
                data = data.replace(b'<Unknown index="1" dependencies=""/>', b'<Unknown index="1" dependencies="5"/>', 1)
            zo.writestr(it, data)
    loop = make_ssp(tmp_path / "loop.ssp", {"a": fed, "b": fed}, [("a.x", "b.F", 2.0, 0.0), ("b.x", "a.F", -3.0, 0.0)],
                    stop=1.0, step=0.01, master="jacobi", checked=False)
    with pytest.raises(SSPError, match=r"--couple a,b: algebraic loop a\.F -> b\.x -> b\.F -> a\.x -> a\.F"):
        simulate(loop, couple=[("a", "b")])


def test_a_failure_in_the_compiled_step_is_the_python_codes(c_fmus, monkeypatch):
    """A CVODE failure inside the compiled ME step (driven by the compiled kernel) stops the run
    with the Python reference's one line: component, call, times, CVODE flag and message."""
    from dobsim.errors import SimulationError
    from dobsim.orchestrator import me
    messages = []
    for compiled in (True, False):
        monkeypatch.setattr(me.CVode, "compiled", compiled)
        with pytest.raises(SimulationError) as err:
            simulate(c_fmus["BouncingBall"], parameters={"BouncingBall.g": float("nan")}, stop=1)
        messages.append(str(err.value))
        assert err.value.result.meta["kernel"] == ("compiled" if compiled else "python")
    assert messages[0] == messages[1]
    assert "component 'BouncingBall': CVode(t=0, tout=0.01) returned CVODE flag -4: " in messages[0]
