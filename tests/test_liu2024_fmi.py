"""Liu et al. 2024 through the real FMUs and SSP archives (orchestrator.simulate).

Spec: docs/papers/liu2024.md (our reading of the paper). The SSDs' own
communication steps are used where affordable (S0, S1, S4 at mu = 0.01, motor). To stay within the
test budget the stiff c0 = 10 cases run here at 4e-4 s (S1b, S3; h (c0+k)/mu = 0.84) or 5e-4 s (S2,
1.05 < 2, the explicit-coupling stability limit), S4 at mu = 0.001 at 1e-3 s (0.5);
test_step_convergence_stiff shows what that costs (S3's max|y| is the step-sensitive one: 0.042 at
1e-4 s, 0.055 at 5e-4 s in the direct loop). `dobsim reproduce liu2024` runs every scenario at the
SSDs' steps (1.25e-4 / 1e-4 / 5e-5 s) and over three seeds.
"""
import math

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from dobsim.orchestrator import SimulationError, simulate
from dobsim.studies.liu2024 import direct

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")

K = 2 / 4.04


def run(built, system, **kw):
    return simulate(built / "ssp" / "liu2024" / f"{system}.ssp", **kw)


def max_y(res, t0=4.0, t1=np.inf):
    t, y = res.time, res.vector("plant.y")
    m = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
    return float(np.linalg.norm(y[m], axis=1).max()), np.abs(y[m]).max(axis=0)


@pytest.fixture(scope="module")
def s1(built):
    return run(built, "s1")


def test_s1_deterministic(s1):
    """Spec 6: max|y| = 0.0272 (y1 0.0272, y2 0.0113), |u(0)| = 99, max|u| after 4 s = 0.30."""
    assert s1.meta["step"] == 2e-3 and s1.meta["master"] == "gauss-seidel"
    m, comp = max_y(s1)
    assert m == pytest.approx(0.0272, rel=0.02)
    assert comp == pytest.approx([0.0272, 0.0113], rel=0.03)
    assert abs(s1["ctrl.u"][0]) == pytest.approx(99.0, rel=0.01)
    assert np.abs(s1["ctrl.u"][s1.time >= 4]).max() == pytest.approx(0.30, rel=0.03)
    assert m <= 0.3   # the paper's claim


def test_s1_fmus_equal_direct_loop(s1):
    """Same classes without FMI, same Gauss-Seidel order: identical to rounding."""
    t, y, u = direct.arm(c0=0.0, mu=0.005, h=2e-3)
    assert np.allclose(s1.vector("plant.y"), y, rtol=0, atol=1e-10)
    assert np.allclose(s1["ctrl.u"], u, rtol=1e-9, atol=1e-8)


def test_s0_diverges(built):
    """u = 0: |y| > 1e3 at t = 1.84 s (spec 6); the run stops at the divergence limit 1e8."""
    with pytest.raises(SimulationError, match=r"diverged at t=.*plant\.(y|x)\[\d\].*divergence limit") as err:
        run(built, "s0")
    res = err.value.result
    ny = np.linalg.norm(res.vector("plant.y"), axis=1)
    assert res.time[np.argmax(ny > 1e3)] == pytest.approx(1.84, abs=0.02)
    assert res.time[-1] < 20


def test_s1b(built):
    res = run(built, "s1b", step=4e-4)
    assert max_y(res)[0] == pytest.approx(0.0143, rel=0.02)


def test_s2_random(built):
    """Spec 6: median 0.089 (0.068-0.116 over 3 seeds; our seeds differ), paper <= 0.3. Seed 1."""
    res = run(built, "s2", step=5e-4)
    assert res.meta["seeds"]["d1.seed"] == 1
    m = max_y(res)[0]
    assert 0.05 < m < 0.15 and m <= 0.3


def test_s3_quantized(built):
    """Spec 6: median 0.048 (0.043-0.049), paper <= 0.3. Seed 1 at 4e-4 s."""
    m = max_y(run(built, "s3", step=4e-4))[0]
    assert 0.03 < m < 0.07 and m <= 0.3


def test_s4_shrinks_with_mu(built):
    """Spec 6: max|y| flat 0.0282/0.0283 (set by y1); y2 alone 0.0054 / 0.0005, proportional to mu."""
    a = run(built, "s4", ssv=["resources/s4_mu0.01.ssv"], step=2e-3)
    b = run(built, "s4", ssv=["resources/s4_mu0.001.ssv"], step=1e-3)
    (ma, ca), (mb, cb) = max_y(a), max_y(b)
    assert ma == pytest.approx(0.0282, rel=0.03) and mb == pytest.approx(0.0283, rel=0.03)
    assert ca[1] == pytest.approx(0.0054, rel=0.05)
    assert cb[1] == pytest.approx(0.0005, rel=0.2)
    assert cb[1] < 0.2 * ca[1]


def test_gamma_theta_change_only_the_transient(built, s1):
    """On [4, 10] s (the transient is over by 4 s) max|y| is unchanged; y(t < 1) and u(0) change."""
    base = max_y(s1, 4.0, 10.0)[0]
    for ssv in ("s1_gamma_theta_matched.ssv", "s1_gamma_theta_other.ssv"):
        res = run(built, "s1", ssv=[f"resources/{ssv}"], stop=10.0)
        assert max_y(res)[0] == pytest.approx(base, rel=0.01)
        assert not np.allclose(res.vector("plant.y")[res.time < 1], s1.vector("plant.y")[s1.time < 1], atol=1e-3)
    matched = run(built, "s1", ssv=["resources/s1_gamma_theta_matched.ssv"], stop=0.01)
    assert abs(matched["ctrl.u"][0]) < 1e-9    # theta matched to y_hat(0): no initial kick


def test_step_convergence_and_jacobi(built):
    """S1 on [0, 6] s: Jacobi and Gauss-Seidel agree within 0.5 % of max|y| on [4, 6] at the SSD step
    (2e-3 s), and both converge as h halves (differences shrink, all within 1e-3 relative of h/2)."""
    vals = {}
    for master in ("gauss-seidel", "jacobi"):
        for h in (4e-3, 2e-3, 1e-3):
            vals[master, h] = max_y(run(built, "s1", master=master, step=h, stop=6.0))[0]
    gs, ja = [vals["gauss-seidel", h] for h in (4e-3, 2e-3, 1e-3)], [vals["jacobi", h] for h in (4e-3, 2e-3, 1e-3)]
    assert abs(gs[1] - ja[1]) / gs[1] < 5e-3
    assert abs(gs[2] - ja[2]) < abs(gs[0] - ja[0])
    for series in (gs, ja):
        assert abs(series[2] - series[1]) <= abs(series[1] - series[0]) + 1e-7
        assert abs(series[2] - gs[2]) / gs[2] < 1e-2


def test_step_convergence_stiff(built):
    """S1b (fast pole -2100 1/s) on [0, 1] s, through the initial kick: the test step 4e-4 s and
    2e-4 s give the same |y| as 1e-4 s to 1e-3 (absolute; |y| ~ 1), the error shrinking with h."""
    ref = run(built, "s1b", step=1e-4, stop=1.0)
    r_ref = np.linalg.norm(ref.vector("plant.y")[::40], axis=1)
    errs = []
    for h in (4e-4, 2e-4):
        res = run(built, "s1b", step=h, stop=1.0)
        every = int(round(4e-3 / h))
        r = np.linalg.norm(res.vector("plant.y")[::every], axis=1)
        errs.append(np.abs(r - r_ref).max())
    assert errs[1] < errs[0] < 1e-3


def windows(res):
    t, e = res.time, res["plant.e"]

    def w(a, b):
        m = (t >= a - 1e-9) & (t < b - 1e-9)
        return float(np.abs(e[m]).max()) if m.any() else math.nan
    return w(6, 10), w(10, 20), w(20, 30.0 + 1e-6), w(24, 30.0 + 1e-6)


def test_motor_proposed_vs_ref22(built):
    """Spec 8: proposed 0.017 / 0.025 / 0.023 / 0.014, ref. [22] 0.036 / 0.24 / 0.12 / 0.046."""
    liu = windows(run(built, "motor_liu"))
    ref = windows(run(built, "motor_ref22", stop=20.0))[:2]   # up to the end of the clamp: budget
    assert liu == pytest.approx([0.017, 0.025, 0.023, 0.014], rel=0.15)
    assert max(liu) <= 0.05                   # paper: accuracy 0.05 after 6 s, also in the clamp
    assert ref == pytest.approx([0.036, 0.24], rel=0.15)
    assert ref[1] > 5 * liu[1] and ref[1] > 0.05   # [22] does not compensate the clamp


def test_controller_fmu_ignores_z1_and_has_feedthrough(built, tmp_path):
    fmu = built / "fmus" / "Liu2024Controller.fmu"
    md = read_model_description(fmu)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    (u_out,) = [o for o in md.outputs if o.variable.name == "u"]
    assert {d.name for d in u_out.dependencies} == {"z[1]", "z[2]"}
    inst = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu, tmp_path), modelIdentifier="Liu2024Controller",
                     instanceName="c")
    inst.instantiate()
    inst.setupExperiment(startTime=0.0)
    inst.enterInitializationMode()
    inst.exitInitializationMode()
    outs = []
    for z1 in (0.0, 5.0, -300.0):
        inst.setReal([vr["z[1]"], vr["z[2]"]], [z1, 0.7])
        outs.append(inst.getReal([vr["u"]])[0])
    assert outs[0] == pytest.approx(-0.495 * 0.7 / 0.005, rel=1e-3)
    assert outs == pytest.approx([outs[0]] * 3, abs=1e-9)
    inst.terminate()
    inst.freeInstance()


@pytest.mark.parametrize("params, word", [
    ({"ctrl.i": 1}, "At = It L A L^+ Et is Hurwitz"),
    ({"ctrl.D[1]": 0.0, "ctrl.D[2]": 0.0}, "(LD)^+ L D = I_l"),
    ({"ctrl.mu": -1.0}, "mu must be > 0"),
])
def test_controller_fmu_refuses_broken_assumptions(built, params, word):
    with pytest.raises(SimulationError) as err:
        run(built, "s1", stop=0.01, parameters=params)
    assert word in str(err.value)
