"""QCM study through real FMUs and SSP files (spec qcm-ekf-dob.md sections 6-8): acceptance
numbers of S1 and S2 (full 40 s), S3 (shortened horizon), the 50 ms actuator-lag divergence, the
xi^ saturation under a hold-back load, FMU = direct loop, bad parameters through FMI."""

import numpy as np
import pytest

from dobsim.orchestrator import SimulationError, simulate
from dobsim.studies.qcm import direct
from dobsim.studies.metrics import errors, group_errors, improvement
from dobsim.studies.qcm.reproduce import DIVERGENCE_LIMIT

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")

KIND_A = np.ones(4)
KIND_B = np.array([0, 0, 0, 1, 1, 1, 1])
TOL = 0.15    # spec section 8: +-15 % on E values


def run(built, system, stop, ssv=(), **kw):
    return simulate(built / "ssp" / "qcm" / f"{system}.ssp", stop=stop,
                    ssv=[f"resources/{f}" for f in ssv], divergence_limit=DIVERGENCE_LIMIT, **kw)


def E(res, kind, t_end=None, signal="plant.q"):
    """(E_SD, E_CA) over samples k with t_k < t_end (default: all but the final row)."""
    K = len(res.time) - 1 if t_end is None else int(round(t_end / 1e-3))
    return errors(res.vector("reference.q_des")[:K], res.vector(signal)[:K], kind)


@pytest.fixture(scope="module")
def s1_dob(built):
    return run(built, "s1_dob", 40.0)


@pytest.fixture(scope="module")
def s1_pid20(built):
    return run(built, "s1_pid", 20.0)


@pytest.fixture(scope="module")
def s2_10(built):
    return run(built, "s2_dob", 6.0), run(built, "s2_pid", 6.0)


def test_s1_full_length_matches_spec(s1_dob):
    """S1, bench tuning, 40 s: E_CA 0.0548 (true q), 0.0569 (q^); first 20 s 0.0714 (spec 8, S3 'none')."""
    assert s1_dob.time[-1] == pytest.approx(40.0)
    assert s1_dob.meta["seeds"]["noise.seed"] == 1
    assert E(s1_dob, KIND_A)[1] == pytest.approx(0.0548, rel=TOL)
    assert E(s1_dob, KIND_A, signal="ekf.q_hat")[1] == pytest.approx(0.0569, rel=TOL)
    assert E(s1_dob, KIND_A, t_end=20.0)[1] == pytest.approx(0.0714, rel=TOL)
    # qualitative: the tip push (20-28 s) is rejected within a few hundred ms
    t = s1_dob.time
    _, e_ca = group_errors(s1_dob.vector("reference.q_des"), s1_dob.vector("plant.q"), KIND_A)
    assert e_ca[(t > 20.5) & (t < 24.9)].max() < 0.05


def test_s1_dob_beats_pid_like_with_identical_pd_gains(s1_dob, s1_pid20):
    from dobsim.fmus.pid_like import PidLike4
    from dobsim.fmus.qcm_controller import QcmController4
    gains = lambda cls: {p.name: p.start for p in cls.parameters if p.name in ("KP", "KD")}
    assert gains(QcmController4) == gains(PidLike4) == {"KP": [400.0] * 4, "KD": [40.0] * 4}
    assert not any(k.startswith("controller.K") for k in s1_dob.meta["parameters"])
    E_pid = E(s1_pid20, KIND_A)[1]
    assert E_pid == pytest.approx(0.3625, rel=TOL)     # spec S3: PID-like over the first 20 s
    assert improvement(E(s1_dob, KIND_A, t_end=20.0)[1], E_pid) >= 0.5


def test_s2_dob_beats_pid_like_on_both_groups(s2_10):
    """S2 first 6 s (one move and a hold): the DOB beats the PID-like controller by >= 50 % on E_SD and E_CA."""
    dob, pid = s2_10
    Ed, Ep = E(dob, KIND_B), E(pid, KIND_B)
    assert improvement(Ed[0], Ep[0]) >= 0.5 and improvement(Ed[1], Ep[1]) >= 0.5
    assert Ed[0] < 0.005 and Ed[1] < 0.05      # spec full-run values 0.0008 / 0.0087: small, not a pass-through


@pytest.fixture(scope="module")
def s2_full(built):
    return run(built, "s2_dob", 40.0), run(built, "s2_pid", 40.0)


def test_s2_full_length_matches_spec(s2_full):
    """S2, robot B, 40 s (spec section 8): DOB bench E_SD / E_CA 0.0008 / 0.0087, PID-like
    0.1559 / 1.597, each within +-15 %; the DOB beats the PID-like controller by >= 50 % on both."""
    dob, pid = s2_full
    assert dob.time[-1] == pytest.approx(40.0) and pid.time[-1] == pytest.approx(40.0)
    Ed, Ep = E(dob, KIND_B), E(pid, KIND_B)
    assert Ed[0] == pytest.approx(0.0008, rel=TOL) and Ed[1] == pytest.approx(0.0087, rel=TOL)
    assert Ep[0] == pytest.approx(0.1559, rel=TOL) and Ep[1] == pytest.approx(1.597, rel=TOL)
    assert improvement(Ed[0], Ep[0]) >= 0.5 and improvement(Ed[1], Ep[1]) >= 0.5


def test_fmu_loop_equals_direct_loop(built):
    """The SSP wiring reproduces the per-sample order of the algorithms called directly (bitwise)."""
    for system, scen, ctrl in (("s2_dob", "S2", "dob"), ("s1_pid", "S1", "pid")):
        res = run(built, system, 0.3)
        o = direct.run(scen, controller=ctrl, stop=0.3)
        assert np.abs(res.vector("plant.q")[:300] - o["q"]).max() < 1e-12


def test_lag50_dob_diverges_and_pid_like_is_unaffected(built, s2_10):
    """T_a = 50 ms: the bench-tuned DOB loop goes unstable; the orchestrator stops with a divergence
    message naming signal and time and keeps the rows so far. The PID-like loop barely changes."""
    with pytest.raises(SimulationError) as info:
        run(built, "s2_dob", 4.0, ssv=["lag50.ssv"])
    msg = str(info.value)
    assert "diverged at t=" in msg and "exceeds the divergence limit" in msg
    assert any(f"{c}." in msg for c in ("plant", "ekf", "controller", "sum"))
    t_fault = float(msg.split("diverged at t=")[1].split(":")[0])
    kept = info.value.result
    assert 0.5 < t_fault < 4.0 and kept.rows >= int(t_fault / 1e-3) - 1
    assert np.isfinite(kept.vector("plant.q")[: int(0.5 / 1e-3)]).all()
    pid_lag = run(built, "s2_pid", 6.0, ssv=["lag50.ssv"])
    for a, b in zip(E(pid_lag, KIND_B), E(s2_10[1], KIND_B)):
        assert a == pytest.approx(b, rel=0.1)


def test_xi_saturates_while_held_back_and_does_not_wind_up(built, s1_dob):
    """Tip load (8, 8) N on [3, 5) s, more than xi^ may compensate (c_max = 0.2): xi^ sits at c_max
    while the arm is held back and leaves it at once after release; tracking recovers."""
    res = run(built, "s1_dob", 7.0, ssv=["clamp.ssv"])
    t, xi = res.time, res.vector("ekf.xi_hat")
    assert np.abs(xi).max() <= 0.2 + 1e-12
    hold = (t >= 3.5) & (t < 5.0)
    pinned = np.isclose(np.abs(xi[hold]), 0.2, rtol=0, atol=1e-12)
    assert pinned.any(axis=1).mean() > 0.95
    _, e_ca = group_errors(res.vector("reference.q_des"), res.vector("plant.q"), KIND_A)
    assert e_ca[hold].mean() > 10 * e_ca[(t >= 2.0) & (t < 3.0)].mean()     # the arm is really held back
    after = (t >= 5.2) & (t < 7.0)
    assert np.abs(xi[after]).max() < 0.9 * 0.2                               # no wind-up: off the bound
    ref = group_errors(s1_dob.vector("reference.q_des"), s1_dob.vector("plant.q"), KIND_A)[1]
    late = (t >= 6.0) & (t < 7.0)
    assert e_ca[late].mean() < 2.0 * ref[:len(t)][late].mean() + 0.005       # back to the unclamped level


def test_s3_degrades_monotonically_as_q_xi_shrinks(built, s1_dob, s1_pid20):
    """S3 in shape (first 6 s): E_CA grows as Q_xi shrinks (x1 -> x0.01 -> x1e-4), all beat the PID-like."""
    e = [E(s1_dob, KIND_A, t_end=6.0)[1]]
    for f in ("0.01", "1e-4"):
        e.append(E(run(built, "s1_dob", 6.0, ssv=[f"s3_qxi_{f}.ssv"]), KIND_A)[1])
    assert e[0] < e[1] < e[2]
    assert e[2] < 0.5 * E(s1_pid20, KIND_A, t_end=6.0)[1]


@pytest.mark.parametrize("param, value, match", [
    ("ekf.R[1]", -1.0, "R must"),
    ("ekf.joint[1]", 5.0, "joint must be a permutation"),
    ("controller.kind[2]", 3.0, "kind must be 0"),
    ("plant.m[1]", 0.0, "m must be > 0"),
])
def test_bad_parameters_are_refused_through_fmi(built, param, value, match):
    with pytest.raises(SimulationError, match=match):
        run(built, "s1_dob", 0.01, parameters={param: value})


def test_ekf_refuses_a_step_other_than_its_sample_time(built):
    with pytest.raises(SimulationError, match="EKF sample time"):
        run(built, "s1_dob", 0.01, step=2e-3)
