"""``dobsim synth liu2024 [--beta B] [--mu-grid ...] [--alpha A] [--c0 MIN MAX] [--write-ssv FILE]``:
the LMI conditions of Theorems 1-2 (controllers/liu2024_synth.py) over a grid of mu, the feasible
range and the ultimate bound delta; optionally the largest feasible mu as an SSP parameter set."""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from dobsim.controllers.liu2024_synth import ALPHA_PAPER, C0_PAPER, MU_GRID, check_lmi, delta_bound, feasible_range


def main(argv=None):
    """Run the synthesis from the command line.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after ``dobsim synth liu2024``.

    Returns
    -------
    int
        0, or 1 when ``--write-ssv`` was asked but no mu is feasible.
    """
    ap = argparse.ArgumentParser(prog="dobsim synth liu2024",
                                 description="LMI (24)-(26) of Liu et al. 2024: feasible mu range and delta bound")
    ap.add_argument("--beta", type=float, default=0.1, help="decay rate beta > 0 (default 0.1)")
    ap.add_argument("--alpha", type=float, default=ALPHA_PAPER,
                    help="sector bounds alpha1 = alpha2 (default the paper's 2*sqrt(3))")
    ap.add_argument("--c0", type=float, nargs=2, metavar=("MIN", "MAX"), default=C0_PAPER,
                    help="interval of the unknown gain c0 (default 0 4.25)")
    ap.add_argument("--mu-grid", type=float, nargs="+", default=None,
                    help="mu values to test (default 25 points logspace(-6, 0))")
    ap.add_argument("--write-ssv", metavar="FILE",
                    help="write ctrl.mu = largest feasible mu as an SSP parameter set")
    args = ap.parse_args(argv)
    grid = np.array(args.mu_grid if args.mu_grid else MU_GRID, dtype=float)
    c0_set = tuple(sorted(set(args.c0)))
    print("LMI of Theorems 1-2 (Liu et al. 2024), margin form + congruence, Clarabel via cvxpy")
    print(f"alpha1 = alpha2 = {args.alpha:.6g}, beta = {args.beta:g}, c0 vertices = {list(c0_set)}, "
          f"{len(grid)} mu values")
    print(f"{'mu':>10} {'feasible':>8} {'margin s*':>11} {'max eig Psi':>12} {'status':>18} {'time [s]':>9}")
    results = []
    for mu in grid:
        r = check_lmi(float(mu), beta=args.beta, alpha1=args.alpha, c0_set=c0_set)
        results.append(r)
        print(f"{r.mu:10.3g} {'yes' if r.feasible else 'no':>8} {r.margin:11.3g} {r.max_eig_psi:12.3g} "
              f"{r.status:>18} {r.seconds:9.3f}", flush=True)
    rng = feasible_range(results)
    total = sum(r.seconds for r in results)
    print(f"total solve time {total:.2f} s")
    if rng is None:
        print(f"INFEASIBLE for every mu tested in [{grid.min():.3g}, {grid.max():.3g}].")
        if abs(args.alpha - ALPHA_PAPER) < 1e-9:
            print("With the paper's alpha = 2*sqrt(3) the LMI cannot hold: as mu -> 0 the slow loop's "
                  "H-infinity gain from psi to x is 1.70 at c0 = 0 (certifiable alpha <= 0.589), so the "
                  "paper's claimed range mu in [2e-5, 0.0057] does NOT reproduce (spec section 6).")
        if args.write_ssv:
            print(f"not writing {args.write_ssv}: no feasible mu", file=sys.stderr)
            return 1
        return 0
    lo, hi = rng
    feas = [r.mu for r in results if r.feasible]
    gaps = [r.mu for r in results if not r.feasible and lo < r.mu < hi]
    print(f"feasible mu range on the grid: [{lo:.3g}, {hi:.3g}] ({len(feas)} points"
          + (f"; isolated numerical failures at {', '.join(f'{g:.2g}' for g in gaps)}" if gaps else "") + ")")
    print("(the lower end is a solver artefact: the mu -> 0 limit is feasible when the upper points are)")
    print(f"{'mu':>10} {'delta bound':>12} {'time [s]':>9}")
    for mu in sorted({lo, hi, *[m for m in feas if 1e-4 <= m <= 2e-2]}):
        t0 = time.perf_counter()
        dl = delta_bound(mu, beta=args.beta, alpha1=args.alpha, c0_set=c0_set)
        print(f"{mu:10.3g} {dl:12.4g} {time.perf_counter() - t0:9.3f}   "
              + ("" if math.isfinite(dl) else "(min-rho form: solver failure)"), flush=True)
    if args.write_ssv:
        from dobsim.ssp._writer import write_ssv
        write_ssv(args.write_ssv, f"liu2024 synth: largest feasible mu (alpha={args.alpha:g}, beta={args.beta:g})",
                  {"ctrl.mu": hi})
        print(f"wrote {args.write_ssv}: ctrl.mu = {hi:.6g}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
