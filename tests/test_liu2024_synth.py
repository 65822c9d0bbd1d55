"""LMI of Theorems 1-2 (Liu et al. 2024), spec sections 5, 6, 6a. Coarse grids keep this fast."""
import math

import numpy as np
import pytest
from scipy.linalg import block_diag

from dobsim.controllers import liu2024_synth as syn
from dobsim.studies.liu2024.synth import main as synth_main
from dobsim.controllers.liu2024 import AntiInterferenceController
from dobsim.plants.continuum_arm import A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE

GRID = syn.MU_GRID   # logspace(-6, 0, 25), the spec's grid


def _idx(mu):
    return int(np.argmin(abs(np.log10(GRID) - math.log10(mu))))


def test_closed_loop_matrix_matches_the_real_loop():
    """eig(Ae) = eig(plant + estimator + controller, linearised with psi = 0) + 3 modes at -(c0+k)/mu."""
    c0, mu = 2.0, 0.01
    cl = syn.closed_loop(A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE, 2, c0, mu)
    c = AntiInterferenceController(A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE, 2, mu)
    # real loop in [x; w; s]: u = -(1/mu)[(LD)^+ y_hat - s], y_hat = (I - Et It) L x - Et w (noise-free)
    d = c.design
    Yx, Yw = (np.eye(2) - d.Et @ d.It) @ L_EXAMPLE, -d.Et
    Ux, Uw, Us = -(d.LDp @ Yx) / mu, -(d.LDp @ Yw) / mu, np.eye(1) / mu
    Bc = B_EXAMPLE + c0 * D_EXAMPLE
    top = np.hstack([A_EXAMPLE + Bc @ Ux, Bc @ Uw, Bc @ Us])
    zx = L_EXAMPLE   # z = L x
    wrow = np.hstack([(d.At @ d.It - d.At1) @ zx, d.At, np.zeros((1, 1))])
    N = d.LDp @ d.M
    srow = np.hstack([N @ Yx, N @ Yw, np.zeros((1, 1))])
    real = np.sort_complex(np.linalg.eigvals(np.vstack([top, wrow, srow])))
    ae = np.linalg.eigvals(cl.Ae)
    fast = -(c0 + d.k) / mu
    extra = np.isclose(ae, fast, rtol=1e-5)
    assert extra.sum() == 3
    assert np.allclose(np.sort_complex(ae[~extra]), real, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("mu", [1e-5, 5e-3, 0.1])
def test_paper_alpha_is_infeasible(mu):
    r = syn.check_lmi(mu, beta=0.1, alpha1=syn.ALPHA_PAPER, c0_set=(0.0, 4.25))
    assert not r.feasible and not r.margin > 0


def test_paper_alpha_feasible_only_at_large_c0():
    """Spec 6: feasible at the single vertex c0 = 25, infeasible at c0 = 0 (the slow-loop bound)."""
    assert syn.check_lmi(5e-3, beta=0.1, c0_set=(25.0,)).feasible
    assert not syn.check_lmi(5e-3, beta=0.01, c0_set=(0.0,)).feasible


@pytest.mark.parametrize("alpha, beta, c0_set, lo, hi, probe", [
    (0.5, 0.01, (0.0,), 1e-6, 0.056, [1e-5, 1e-3]),
    (0.3, 0.1, (0.0, 4.25), 1.8e-6, 0.1, [1e-5, 1e-3]),
])
def test_reduced_alpha_ranges(alpha, beta, c0_set, lo, hi, probe):
    """Spec 6 table rows: feasible one grid point below the upper end and at probes inside the
    range, infeasible two grid points above it (one point of tolerance either side of the edge)."""
    ih = _idx(hi)
    kw = dict(beta=beta, alpha1=alpha, c0_set=c0_set)
    inside = [GRID[ih - 1]] + probe
    outside = [GRID[ih + 2]] if ih + 2 < len(GRID) else []
    for mu in inside:
        r = syn.check_lmi(mu, **kw)
        assert r.feasible, (mu, r)
        assert r.max_eig_psi < 0 and r.min_eig_P > 0
    for mu in outside:
        assert not syn.check_lmi(mu, **kw).feasible, mu


def test_confirmed_by_eigenvalues():
    r = syn.check_lmi(5e-3, beta=0.1, alpha1=0.3, c0_set=(0.0, 4.25))
    assert r.feasible
    # P maps back to x_e coordinates and Psi < 0 there too (congruence invariance)
    for c0 in (0.0, 4.25):
        cl = syn.closed_loop(A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE, 2, c0, 5e-3)
        psi = syn.psi_matrix(cl, r.P, r.tau1, r.tau2, r.rho, 0.3, 0.3, 0.1)
        T = block_diag(syn.congruence(A_EXAMPLE, np.array([[-3.0]]), 5e-3), np.eye(6))
        assert np.max(np.linalg.eigvalsh(T.T @ psi @ T)) < 0


def test_delta_bound_spec_6a():
    """alpha 0.3, beta 0.1, c0 in {0, 4.25}: delta(5e-3) = 326, delta(2e-2) = 173 (spec 6a)."""
    assert syn.delta_bound(5e-3, beta=0.1, alpha1=0.3, c0_set=(0.0, 4.25)) == pytest.approx(326, rel=0.05)
    assert syn.delta_bound(2e-2, beta=0.1, alpha1=0.3, c0_set=(0.0, 4.25)) == pytest.approx(173, rel=0.05)


def test_cli_reports_infeasible(capsys, tmp_path):
    assert synth_main(["--mu-grid", "1e-3", "5e-3"]) == 0
    out = capsys.readouterr().out
    assert "INFEASIBLE for every mu" in out and "does NOT reproduce" in out
    assert synth_main(["--mu-grid", "1e-3", "--write-ssv", str(tmp_path / "x.ssv")]) == 1


def test_cli_feasible_range_and_ssv(capsys, tmp_path):
    f = tmp_path / "mu.ssv"
    assert synth_main(["--alpha", "0.3", "--mu-grid", "1e-3", "0.01", "--write-ssv", str(f)]) == 0
    out = capsys.readouterr().out
    assert "feasible mu range on the grid: [0.001, 0.01]" in out and "delta bound" in out
    assert 'name="ctrl.mu"' in f.read_text()


def test_refuses_c0_below_minus_k():
    with pytest.raises(ValueError, match="c_min \\+ k > 0"):
        syn.check_lmi(1e-3, c0_set=(-1.0, 4.25))
