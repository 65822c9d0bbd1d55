"""Paper 001 (flexible joint, DO-based finite-time SMC) through the real FMUs and SSP archives.

Acceptance numbers from docs/papers/flexjoint.md (our reading of the paper; continuous loop,
RK4 dt = 1e-4). Here the loop is co-simulated (Gauss-Seidel, u held over each step, the controller's
observers stepped exactly on a first-order hold of the samples). Tolerances:
  * max|x1|, max|sigma*|, max|u| on [5, 10]: 10 % (the spec gives 2 digits);
  * settle time (last |x1| > 0.01): 0.03 s;
  * DO errors: RMS on [1, 10] and max|d2 - d2h| on [5, 10]: 15 %; max|d4 - d4h| on [5, 10] (a 1e-6
    quantity that depends on how the jump of d4 at each sample -- u and v are held -- is counted):
    within a factor 2;
  * the full-cancel residuals (1e-6 .. 1e-7): 30 %.
The c1, c4, baseline systems run at their own step (1e-3 s). The c2 points tested here (DO poles
<= 75 and the paper's (100, 20) with poles 0.2, 99.8) run at 1e-3 s instead of c2's 5e-4 s, which only
the 3rd-order DO with poles -100 needs. The sweep points are run on the c3 system at 1e-3 s instead
of its 1e-4 s where the boundary-layer rate lambda = k_l + k_s/eps keeps h lambda <= 1.05 (all points
used here); `dobsim reproduce flexjoint` runs every point at its system's step.
Case 2 runs at 1e-3 s (k1/eps h = 1); its t = 0 peak of u needs 1e-4 s and is left to reproduce.
"""

import numpy as np
import pytest

from dobsim.orchestrator import SimulationError, simulate
from dobsim.studies.flexjoint import direct, metrics

_runs = {}


def run(built, system, *ssv, step=None, **params):
    key = (system, ssv, step, tuple(sorted(params.items())))
    if key not in _runs:
        _runs[key] = simulate(built / "ssp" / "flexjoint" / f"{system}.ssp", step=step,
                              ssv=[f"resources/{s}.ssv" for s in ssv], parameters=params)
    return _runs[key]


def case1(built, system="c1", *ssv, Delta=0.1, model="printed", step=None):
    return metrics.case1(run(built, system, *ssv, step=step), Delta=Delta, model=model)


def close(value, want, rel):
    return abs(value / want - 1.0) <= rel


# --- (1) case 1, base parameters, literal law (4) ------------------------------------------------
ROWS = {  # Delta: (ssv, max|x1|, settle, max|sigma*|)
    0.1: ((), 1.4e-4, 2.84, 2.8e-3),
    -0.1: (("c1_delta_minus",), 2.9e-4, 3.03, 6.8e-3),
    0.0: (("c1_delta_zero",), 2.0e-4, None, None),
}


@pytest.mark.parametrize("Delta", sorted(ROWS), ids=lambda d: f"Delta={d:+g}")
def test_case1_table_row(built, Delta):
    ssv, x1, settle, ss = ROWS[Delta]
    m = case1(built, "c1", *ssv, Delta=Delta)
    assert m["sigma0"] == pytest.approx(62.5)
    assert close(m["x1"], x1, 0.10), m
    if settle is not None:
        assert m["settle"] == pytest.approx(settle, abs=0.03), m
    if ss is not None:
        assert close(m["sigma_star"], ss, 0.10), m
    if Delta == 0.1:
        assert 0.54 <= m["u"] <= 0.66, m                       # "0.6"
        assert close(m["d2_max"], 1.4e-6, 0.15), m
        assert 1.9e-6 / 2 <= m["d4_max"] <= 1.9e-6 * 2, m
        assert 1e3 < m["sigma_star_peak"] < 3e3, m             # "about 2e3", DO transient
        assert close(m["d2_rms"], 5.6e-5, 0.15) and close(m["d4_rms"], 2.0e-4, 0.15), m


def test_fmu_loop_equals_the_direct_loop(built):
    """The SSP run is the same computation as the plain-Python loop with the same classes."""
    res = run(built, "c1")
    ref = direct.run_case1(step=1e-3, stop=10.0)
    for name in ("plant.x[1]", "plant.x[4]", "controller.u", "controller.sigma_star", "controller.d4h[3]"):
        assert np.allclose(res[name], ref[name], rtol=1e-9, atol=1e-9 * np.abs(ref[name]).max()), name


def test_full_cancel_law(built):
    m = case1(built, "c1", "c1_full_cancel")
    assert close(m["x1"], 5.6e-7, 0.30) and close(m["sigma_star"], 1.1e-6, 0.30), m
    assert m["settle"] == pytest.approx(1.80, abs=0.03)
    assert m["x1"] < case1(built, "c1")["x1"] / 100          # far smaller residual than the literal law


# --- (2) DO order and gains ----------------------------------------------------------------------
def test_third_order_do_beats_second_order(built):
    r2, r3 = case1(built, "c2", step=1e-3), case1(built, "c1")
    assert close(r2["d2_rms"], 2.9e-3, 0.15) and close(r2["d4_rms"], 1.9e-3, 0.15), r2
    assert close(r3["d2_rms"], 5.6e-5, 0.15) and close(r3["d4_rms"], 2.0e-4, 0.15), r3
    # the spec's margin: 1.5 orders of magnitude on d2; its table gives ~10x on d4
    assert r2["d2_rms"] / r3["d2_rms"] > 10 ** 1.5
    assert r2["d4_rms"] / r3["d4_rms"] > 5


def test_paper_gains_100_20_worse_than_100_1875(built):
    bad = case1(built, "c2", "c2_paper_100_20", step=1e-3)
    good = case1(built, "c2", "c2_paper_100_1875", step=1e-3)
    assert close(bad["d2_rms"], 2.9e-2, 0.15) and close(bad["d4_rms"], 1.8e-2, 0.15), bad
    assert close(bad["x1"], 1.3e-2, 0.10), bad
    assert close(good["d2_rms"], 3.7e-3, 0.15) and close(good["d4_rms"], 2.8e-3, 0.15), good
    assert close(good["x1"], 6.6e-5, 0.10), good
    assert bad["d2_rms"] > 5 * good["d2_rms"] and bad["x1"] > 100 * good["x1"]


# --- (3) sweeps: one point per sweep besides the base, measured as the spec does -----------------
def sweep(built, name):
    return case1(built, "c3", name, step=1e-3)


def test_sweep_k_l(built):
    base, hi = case1(built, "c1"), sweep(built, "c3_kl_200")
    assert close(hi["x1"], 6.8e-6, 0.10) and hi["settle"] == pytest.approx(2.13, abs=0.03), hi
    assert close(hi["sigma_star"], 7.9e-5, 0.10), hi
    assert hi["x1"] < base["x1"] / 10 and hi["sigma_star"] < base["sigma_star"] / 10
    assert hi["settle"] < base["settle"]
    assert hi["tv"] <= base["tv"] * 1.05      # the paper's "more chatter" is not seen (spec)


def test_sweep_k_s(built):
    base, hi = case1(built, "c1"), sweep(built, "c3_ks_50")
    assert close(hi["x1"], 5.9e-6, 0.10) and hi["settle"] == pytest.approx(2.51, abs=0.03), hi
    assert close(hi["sigma_star"], 2.2e-5, 0.10), hi
    assert hi["x1"] < base["x1"] / 10 and hi["settle"] < base["settle"]
    assert 0.30 <= hi["tv"] <= 0.37           # chatter about 0.32-0.36 in all


def test_sweep_surface_poles(built):
    base, slow = case1(built, "c1"), sweep(built, "c3_poles_2")
    assert close(slow["x1"], 3.9e-2, 0.10) and slow["settle"] == pytest.approx(7.40, abs=0.03), slow
    assert close(slow["sigma_star_peak"], 1.7e3, 0.10), slow
    assert slow["x1"] > 100 * base["x1"] and slow["settle"] > base["settle"]
    assert slow["sigma_star_peak"] < base["sigma_star_peak"]   # faster poles: larger sigma* peak


def test_sweep_alpha(built):
    base, slow = case1(built, "c1"), sweep(built, "c3_alpha_1")
    assert close(slow["x1"], 1.1e-2, 0.10) and slow["settle"] == pytest.approx(5.08, abs=0.03), slow
    assert close(slow["sigma_star"], 0.25, 0.10) and close(slow["tv"], 0.76, 0.10), slow
    assert slow["settle"] > base["settle"] and slow["tv"] > base["tv"]   # larger alpha: smoother u


def test_sweep_eps(built):
    base, wide = case1(built, "c1"), sweep(built, "c3_eps_0.5")
    assert close(wide["x1"], 3.3e-4, 0.10), wide
    assert wide["x1"] > base["x1"]


# --- (4) the plain SMC baseline is worse on the same plant and disturbance ----------------------
def test_plain_smc_baseline_is_worse(built):
    base = metrics.case1(run(built, "baseline_smc"))
    do = case1(built, "c1")
    assert "controller.d2h[1]" not in run(built, "baseline_smc").names
    assert base["x1"] > 3 * do["x1"] and base["sigma_star"] > 10 * do["sigma_star"]
    # without d2h the surface's zero dynamics are not those of the c polynomial: the link mode
    # (~11 rad/s) stays lightly damped and u oscillates
    assert base["tv"] > 10 * do["tv"] and base["u"] > 10 * do["u"]


def test_exact_transform_variant(built):
    m = case1(built, "c4", model="exact")
    assert close(m["x1"], 1.4e-4, 0.10) and m["settle"] == pytest.approx(2.84, abs=0.03), m


# --- (5) case 2 with and without adaptation -------------------------------------------------------
def test_case2_rows(built):
    res = run(built, "c5", step=1e-3)
    m = metrics.case2(res)
    assert close(m["x1"], 5.6e-3, 0.10) and m["settle"] == pytest.approx(2.42, abs=0.03), m
    assert close(m["sigma_star"], 1.3e-3, 0.10) and close(m["tv"], 0.40, 0.10), m
    assert close(m["d1_max"], 8.0e-3, 0.15), m
    assert np.abs(np.column_stack([res["controller.theta_hat[1]"], res["controller.theta_hat[2]"]])).max() < 0.01
    fixed = metrics.case2(run(built, "c5", "c5_no_adaptation", step=1e-3))
    for k in ("x1", "settle", "sigma_star", "tv"):   # "identical" without adaptation
        assert fixed[k] == pytest.approx(m[k], rel=0.01), k


def test_bad_controller_parameter_is_named(built):
    with pytest.raises(SimulationError, match=r"order must be in 1\.\.4, got 7"):
        run(built, "c1", **{"controller.order": 7})
    with pytest.raises(SimulationError, match=r"l2: the first order=2 gains must be > 0"):
        run(built, "c2", step=1e-3, **{"controller.l2[1]": 100.0})
