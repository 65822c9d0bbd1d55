"""Flexible-joint finite-time SMC with a higher-order disturbance observer (paper 001): every scenario
of our spec reading (docs/papers/flexjoint.md) through the packed systems of ssp/flexjoint/.

The spec's tables become checks (measured vs spec value, against the stated tolerance), the paper's
qualitative claims become claim checks, and Figs. 1-8 analogues (plus Fig. 9: SMC without observer vs
SMC+DO) are embedded next to them. Tolerances (TOL, same as tests/test_flexjoint_fmu.py): relative
unless noted. ``--quick`` runs every point, the c3/c5 ones at 1e-3 or 5e-4 s where h lambda <= 1.05
(lambda: the fastest sampled-loop rate, see ssp/flexjoint/make.py) instead of the systems' 1e-4 s; the
1e-6-level and smaller residuals then move by more than their full-study tolerance, so QUICK_TOL widens
exactly those (measured at 1e-3 s).
"""
from __future__ import annotations

import sys

import numpy as np

from dobsim.studies._harness import Case, Tol, main as _main, signals

TITLE = "Flexible-joint finite-time sliding-mode control with a higher-order disturbance observer"
PAPER = "flexjoint"

# tolerance kinds of the spec tables: relative unless noted
TOL = dict(rel=Tol("rel", 0.10), settle=Tol("abs", 0.03), do=Tol("rel", 0.15), d4max=Tol("factor", 2.0),
           tiny=Tol("rel", 0.30))
# under --quick (1e-3 s steps): "scenario:metric" -> tolerance, for the values the larger step moves
# at 1e-3 s the 1e-10-level residuals of the fast surface poles are set by the step, not the controller
# (measured 7.5e-10 and 9.5e-11 against 5.9e-10 and 1.8e-11 at 1e-4 s): quick checks their order only
QUICK_TOL = {"poles = 10:max|x1|": Tol("factor", 10.0), "poles = 20:max|x1|": Tol("factor", 10.0)}
QUICK_STEPS = (1e-3, 5e-4)



# --- the runs ------------------------------------------------------------------------------------
def _runs():
    """[(key, system, ssv stems, lambda of the sampled loop)] of every scenario."""
    out = [("c1", "c1", (), 150), ("c1_delta_minus", "c1", ("c1_delta_minus",), 150),
           ("c1_delta_zero", "c1", ("c1_delta_zero",), 150), ("c1_full_cancel", "c1", ("c1_full_cancel",), 150),
           ("baseline_smc", "baseline_smc", (), 150), ("c2", "c2", (), 150)]
    for s in ("r3_p50", "r2_p25_75", "r3_p25_75", "r2_p100", "r3_p100", "paper_100_20", "paper_100_1875"):
        out.append((f"c2_{s}", "c2", (f"c2_{s}",), 150))
    out.append(("c3", "c3", (), 150))
    for v in (10, 200, 1000):
        out.append((f"c3_kl_{v}", "c3", (f"c3_kl_{v}",), v + 100))
    for v in (0, 50, 500):
        out.append((f"c3_ks_{v}", "c3", (f"c3_ks_{v}",), 50 + v / 0.05))
    for v in (2, 10, 20):
        out.append((f"c3_poles_{v}", "c3", (f"c3_poles_{v}",), 150))
    for v in (1, 20, 100):
        out.append((f"c3_alpha_{v}", "c3", (f"c3_alpha_{v}",), max(150, v)))
    for v in ("0.005", "0.5"):
        out.append((f"c3_eps_{v}", "c3", (f"c3_eps_{v}",), 50 + 5 / float(v)))
    # case 2: lambda = k2 + k1/eps + c1 (the boundary layer and the surface pole -c1)
    out += [("c4", "c4", (), 150), ("c4_kl_500", "c4", ("c4_kl_500",), 600), ("c5", "c5", (), 1010)]
    for s, lam in (("no_adaptation", 1010), ("cos_known", 1010), ("k1_100", 10010), ("c1_100", 1100),
                   ("c1_1000", 2000), ("alpha_10", 1010), ("alpha_100", 1010)):
        out.append((f"c5_{s}", "c5", (f"c5_{s}",), lam))
    return out


SIGNALS = ("plant.x[1]", "plant.x[2]", "plant.x[3]", "plant.x[4]", "disturbance.y", "controller.u",
           "controller.sigma", "controller.sigma_star", "controller.d2h[1]", "controller.d4h[1]",
           "controller.d1h[1]", "controller.theta_hat[1]", "controller.theta_hat[2]")



class _Absent(float):
    """A metric of a scenario that did not run (``--only``): its checks are left out."""


class _Metrics(dict):
    def __missing__(self, key):
        self.incomplete = True
        return {k: _Absent("nan") for k in ("sigma0", "x1", "settle", "sigma_star", "sigma_star_peak", "u", "tv",
                                             "d2_max", "d4_max", "d2_rms", "d4_rms", "u_peak", "d1_max")}

    incomplete = False


class _Rows:
    """The spec tables' rows and the claims, as checks of the harness report."""

    def __init__(self, rep, quick):
        self.rep, self.quick = rep, quick
        self.m = _Metrics()

    def section(self, title):
        self.rep.section(title)

    def measure(self, *args):
        self.rep.measure(*args)

    def row(self, what, metric, spec, got, kind="rel"):
        """One spec value vs the measured one; kind: rel | settle | do | d4max | tiny | info."""
        if isinstance(got, _Absent):
            return
        if spec is None or kind == "info":
            self.rep.measure(what, metric, got)
            return
        tol = TOL[kind]
        if self.quick:
            tol = QUICK_TOL.get(f"{what}:{metric}", tol)
        self.rep.check(what, metric, got, spec, tol)

    def claim(self, text, ok, evidence, spec_says="", not_reproduced=""):
        self.rep.claim("claims (spec section 5)", text, ok, evidence,
                       spec_says or "paper", source="spec" if spec_says else "paper", not_reproduced=not_reproduced)


def _reduce(res, error=None):
    return signals(res, SIGNALS)


def cases(quick):
    """The study's runs: every scenario; under ``quick`` the c3/c5 points at 1e-3 or 5e-4 s where
    h lambda <= 1.05 (else at their system's 1e-4 s).

    Parameters
    ----------
    quick : bool

    Returns
    -------
    list of Case
    """
    out = []
    for key, system, ssv, lam in _runs():
        step = None
        if quick and system in ("c3", "c5"):
            step = next((h for h in QUICK_STEPS if h * lam <= 1.05), None)
        out.append(Case(key, system, _reduce, ssv=tuple(f"{s}.ssv" for s in ssv), step=step))
    return out


def evaluate(results, rep, quick, out):
    """Checks, tables and figures of the flexible-joint study.

    Parameters
    ----------
    results : dict
        ``run_cases`` output.
    rep : studies._harness.Report
    quick : bool
    out : pathlib.Path
        Folder for the figures.
    """
    res = {k: v["data"] for k, v in results.items()}
    rows = _Rows(rep, quick)
    m, th = _tables(res, rows)
    rep.section("The paper's qualitative claims",
                "Each claim as stated by the paper, judged from the runs above; where the spec already found "
                "it not to hold, the verdict is *not reproduced* with the spec's reason.")
    if m.incomplete:
        rep.note("Not evaluated, and no figures: the claims compare scenarios that did not run (--only).")
        _sensitivity(rep, quick)
        return
    _claims(m, th, rows)
    files = _figures(res, out)
    placement = {"fig1_change_l.png": "2nd- vs 3rd-order DO", "fig5_do_order.png": "2nd- vs 3rd-order DO",
                 "fig2_change_c.png": "Sweeps", "fig3_change_alpha.png": "Sweeps", "fig4_change_kl_ks.png": "Sweeps",
                 "fig9_baseline.png": "Plain SMC", "fig6_case2_k1.png": "Case 2", "fig7_case2_c1.png": "Case 2",
                 "fig8_case2_alpha.png": "Case 2"}
    captions = {"fig1_change_l.png": "Fig. 1 analogue: change of l_ij (2nd-order DO)",
                "fig2_change_c.png": "Fig. 2 analogue: change of c_i (surface poles)",
                "fig3_change_alpha.png": "Fig. 3 analogue: change of alpha",
                "fig4_change_kl_ks.png": "Fig. 4 analogue: change of k_l and k_s",
                "fig5_do_order.png": "Fig. 5 analogue: 2nd- vs 3rd-order DO",
                "fig6_case2_k1.png": "Fig. 6 analogue (case 2): sigma* for k1 = 10, 100",
                "fig7_case2_c1.png": "Fig. 7 analogue (case 2): output for c1 = 10, 100, 1000",
                "fig8_case2_alpha.png": "Fig. 8 analogue (case 2): control for alpha = 1, 10, 100",
                "fig9_baseline.png": "Fig. 9 (ours): plain SMC vs SMC+DO, Delta = 0.1, v = 0.5 sin t"}
    for sec in rep.sections:
        for name, path in files.items():
            if sec["title"].startswith(placement[name]):
                sec["figures"].append((path.name, captions[name]))
    _sensitivity(rep, quick)


def _sensitivity(rep, quick):
    """The measured spread of the checked quantities (studies/flexjoint/sensitivity.py), in a section of its own."""
    from dobsim.studies.flexjoint import sensitivity as sens
    rep.section("Sensitivity of the checked quantities to the last bit", sens.TEXT)
    rep.stored_sensitivity(sens.table(quick), sens.PERTURBATIONS, sens.WHERE)


def _tables(res, rep):
    from dobsim.studies.flexjoint import metrics
    m = rep.m
    for key, data in res.items():
        if key.startswith("c5"):
            m[key] = metrics.case2(data)
        else:
            delta = {"c1_delta_minus": -0.1, "c1_delta_zero": 0.0}.get(key, 0.1)
            m[key] = metrics.case1(data, Delta=delta, model="exact" if key.startswith("c4") else "printed")

    rep.section("Case 1, base parameters, literal law (4)  [C1; max on [5,10] s, DO max error on [5,10] s]")
    for key, D, x1, st, ss in (("c1", "+0.1", 1.4e-4, 2.84, 2.8e-3), ("c1_delta_minus", "-0.1", 2.9e-4, 3.03, 6.8e-3),
                               ("c1_delta_zero", "0", 2.0e-4, None, None)):
        r = m[key]
        w = f"Delta = {D}"
        rep.row(w, "sigma(0)", 62.5, r["sigma0"])
        rep.row(w, "max|x1|", x1, r["x1"])
        rep.row(w, "settle [s]", st, r["settle"], "settle" if st else "info")
        rep.row(w, "max|sigma*|", ss, r["sigma_star"])
        if key == "c1":
            rep.row(w, "max|u|", 0.6, r["u"])
            rep.row(w, "DO max err d2", 1.4e-6, r["d2_max"], "do")
            rep.row(w, "DO max err d4", 1.9e-6, r["d4_max"], "d4max")
            rep.row(w, "peak|sigma*|", 2e3, r["sigma_star_peak"], "tiny")
    r = m["c1_full_cancel"]
    rep.row("full cancel, Delta=+0.1", "max|x1|", 5.6e-7, r["x1"], "tiny")
    rep.row("full cancel, Delta=+0.1", "settle [s]", 1.80, r["settle"], "settle")
    rep.row("full cancel, Delta=+0.1", "max|sigma*|", 1.1e-6, r["sigma_star"], "tiny")

    rep.section("2nd- vs 3rd-order DO  [C2; RMS of the DO error on [1,10] s]")
    for key, name, d2, d4, x1 in (("c2", "2nd, poles 50 50", 2.9e-3, 1.9e-3, None),
                                  ("c2_r3_p50", "3rd, poles 50 50 50", 5.6e-5, 2.0e-4, None),
                                  ("c2_r2_p25_75", "2nd, poles 25 75", None, None, None),
                                  ("c2_r3_p25_75", "3rd, poles 25 75 75", None, None, None),
                                  ("c2_r2_p100", "2nd, poles 100 100", 6.9e-4, 3.9e-4, None),
                                  ("c2_r3_p100", "3rd, poles 100x3", 6.9e-6, 9.9e-5, None),
                                  ("c2_paper_100_20", "paper (100, 20)", 2.9e-2, 1.8e-2, 1.3e-2),
                                  ("c2_paper_100_1875", "paper (100, 1875)", 3.7e-3, 2.8e-3, 6.6e-5)):
        r = m[key]
        rep.row(name, "RMS err d2", d2, r["d2_rms"], "do")
        rep.row(name, "RMS err d4", d4, r["d4_rms"], "do")
        rep.row(name, "max|x1|", x1, r["x1"])

    rep.section("Sweeps from the base, literal law, Delta = +0.1  [C3; max on [5,10] s, TV = total variation of u per s]")
    sweeps = (("k_l", [("c3_kl_10", 10, 1.1e-2, 5.07, 0.79, 0.63), ("c3", 50, 1.4e-4, 2.84, 2.8e-3, 0.35),
                       ("c3_kl_200", 200, 6.8e-6, 2.13, 7.9e-5, 0.32), ("c3_kl_1000", 1000, 9.1e-7, 1.89, 3.2e-6, 0.32)]),
              ("k_s", [("c3_ks_0", 0, 4.6e-4, 2.89, 2.0e-2, None), ("c3", 5, 1.4e-4, 2.84, 2.8e-3, None),
                       ("c3_ks_50", 50, 5.9e-6, 2.51, 2.2e-5, None), ("c3_ks_500", 500, 3.8e-7, 1.81, 1.6e-7, None)]),
              ("poles", [("c3_poles_2", 2, 3.9e-2, 7.40, None, None), ("c3", 5, 1.4e-4, 2.84, None, None),
                         ("c3_poles_10", 10, 5.9e-10, 1.44, None, None), ("c3_poles_20", 20, 1.8e-11, 1.00, None, None)]),
              ("alpha", [("c3_alpha_1", 1, 1.1e-2, 5.08, 0.25, 0.76), ("c3", 5, 1.4e-4, 2.84, 2.8e-3, 0.35),
                         ("c3_alpha_20", 20, 7.7e-5, 2.58, 1.6e-3, 0.33), ("c3_alpha_100", 100, 6.7e-5, 2.52, 1.4e-3, 0.33)]),
              ("eps", [("c3_eps_0.005", 0.005, 6.3e-5, None, None, None), ("c3", 0.05, 1.4e-4, None, None, None),
                       ("c3_eps_0.5", 0.5, 3.3e-4, None, None, None)]))
    peaks = {2: 1.7e3, 5: 2.0e3, 10: 2.6e3, 20: 3.9e3}
    for name, pts in sweeps:
        for key, v, x1, st, ss, tv in pts:
            r, w = m[key], f"{name} = {v:g}"
            rep.row(w, "max|x1|", x1, r["x1"])
            rep.row(w, "settle [s]", st, r["settle"], "settle" if st else "info")
            rep.row(w, "max|sigma*|", ss, r["sigma_star"])
            if name == "k_s":
                rep.row(w, "TV(u)/s (0.32-0.36)", 0.34, r["tv"], "rel")
            else:
                rep.row(w, "TV(u)/s", tv, r["tv"])
            if name == "poles":
                rep.row(w, "peak|sigma*|", peaks[v], r["sigma_star_peak"])

    rep.section("Exact transform of (12)  [C4; controller nominal model of the same transform]")
    for key, kl, x1, st in (("c4", 50, 1.4e-4, 2.84), ("c4_kl_500", 500, 1.8e-6, 1.95)):
        rep.row(f"exact, k_l = {kl}", "max|x1|", x1, m[key]["x1"])
        rep.row(f"exact, k_l = {kl}", "settle [s]", st, m[key]["settle"], "settle")

    rep.section("Plain SMC without observer vs SMC+DO, same plant (Delta = +0.1) and v = 0.5 sin t  [ours]")
    for k, label in (("x1", "max|x1| [5,10]"), ("sigma_star", "max|sigma*| [5,10]"), ("u", "max|u| [5,10]"),
                     ("tv", "TV(u)/s [5,10]"), ("settle", "settle [s]")):
        a, b = m["c1"][k], m["baseline_smc"][k]
        rep.measure("c1 vs baseline_smc", label, f"{a:.3g} vs {b:.3g} (ratio {b / a:.3g})", "SMC+DO vs plain SMC")

    rep.section("Case 2, theta = (2, 1), rho = 10, k1 = 10, k2 = 0, c1 = 10, alpha = 1, eps = 0.01  [C5; windows [3,10] s]")
    c5 = (("c5", "base", dict(x1=5.6e-3, settle=2.42, sigma_star=1.3e-3, u_peak=2.97, tv=0.40, d1_max=8.0e-3)),
          ("c5_no_adaptation", "without adaptation", {}),
          ("c5_cos_known", "cos x2 known", dict(x1=5.5e-3, sigma_star=9.3e-4)),
          ("c5_k1_100", "k1 = 100", dict(x1=5.6e-3, sigma_star=1.3e-4, u_peak=3.19, tv=0.41)),
          ("c5_c1_100", "c1 = 100", dict(x1=5.0e-3, settle=2.31, u_peak=11.1, tv=3.2)),
          ("c5_c1_1000", "c1 = 1000", dict(x1=5.0e-3, settle=2.30, u_peak=100, tv=3.6)),
          ("c5_alpha_10", "alpha = 10", dict(x1=1.0e-4, settle=0.39, tv=1.5e-5)),
          ("c5_alpha_100", "alpha = 100", dict(x1=1.0e-4, settle=0.24, u_peak=100, tv=7e-6)))
    for key, name, spec in c5:
        r = m[key]
        if key == "c5_no_adaptation":   # "identical" to the base
            spec = {k: m["c5"][k] for k in ("x1", "settle", "sigma_star", "u_peak", "tv")}
        for k, label in (("x1", "max|x1|"), ("settle", "settle [s]"), ("sigma_star", "max|sigma*|"),
                         ("u_peak", "peak|u|"), ("tv", "TV(u)/s"), ("d1_max", "DO max err d1")):
            kind = "settle" if k == "settle" else ("do" if k == "d1_max" else "rel")
            if k == "tv" and key in ("c5_alpha_10", "c5_alpha_100"):
                kind = "tiny"
            rep.row(name, label, spec.get(k), r[k], kind if k in spec else "info")
    th = (max(np.abs(res["c5"]["controller.theta_hat[1]"]).max(), np.abs(res["c5"]["controller.theta_hat[2]"]).max())
          if "c5" in res else _Absent("nan"))
    rep.row("base", "max|theta_hat|", None, th, "info")
    return m, th


def _claims(m, th, rep):
    c = rep.claim
    kl = [m[k] for k in ("c3_kl_10", "c3", "c3_kl_200", "c3_kl_1000")]
    ks = [m[k] for k in ("c3_ks_0", "c3", "c3_ks_50", "c3_ks_500")]
    dec = lambda xs: all(b < a for a, b in zip(xs, xs[1:]))
    c("larger k_l: smaller attraction region and faster convergence",
      dec([r["sigma_star"] for r in kl]) and dec([r["x1"] for r in kl]) and dec([r["settle"] for r in kl]),
      "max|sigma*| " + ", ".join(f"{r['sigma_star']:.2g}" for r in kl) + "; settle "
      + ", ".join(f"{r['settle']:.2f}" for r in kl))
    c("larger k_s: smaller attraction region and faster convergence",
      dec([r["sigma_star"] for r in ks]) and dec([r["x1"] for r in ks]) and dec([r["settle"] for r in ks]),
      "max|sigma*| " + ", ".join(f"{r['sigma_star']:.2g}" for r in ks))
    tvs = [r["tv"] for r in kl + ks]
    c("larger k_l / k_s: more chatter (paper)", kl[-1]["tv"] > kl[1]["tv"] * 1.1 and ks[-1]["tv"] > ks[1]["tv"] * 1.1,
      f"TV(u)/s over both sweeps {min(tvs):.2f}..{max(tvs):.2f} (k_l = 10: {kl[0]['tv']:.2f}); sigma* stays in the "
      "boundary layer eps = 0.05, sat is linear (the spec: not seen in case 1)",
      not_reproduced="with the boundary layer eps = 0.05 sigma* stays inside it, sat is linear and the total "
                     "variation of u does not grow (spec)")
    c2 = [(m[a]["d2_rms"], m[b]["d2_rms"], m[a]["d4_rms"], m[b]["d4_rms"]) for a, b in
          (("c2", "c2_r3_p50"), ("c2_r2_p100", "c2_r3_p100"))]
    c("3rd-order DO beats 2nd-order (spec: by 1.5-2 orders of magnitude in RMS DO error)",
      all(a / b > 10 ** 1.5 for a, b, _, _ in c2) and all(a4 > b4 for _, _, a4, b4 in c2),
      "RMS ratio 2nd/3rd: d2 " + ", ".join(f"{a / b:.0f}x" for a, b, _, _ in c2) + "; d4 "
      + ", ".join(f"{a / b:.1f}x" for _, _, a, b in c2) + " (poles 50, 100): the 1.5-2 orders hold for d2 only")
    c("3rd-order DO gives a smaller x1 residual (literal law)", m["c2_r3_p50"]["x1"] < m["c2"]["x1"],
      f"max|x1| 2nd {m['c2']['x1']:.2g} vs 3rd {m['c2_r3_p50']['x1']:.2g}: the uncancelled c3 d2h' + d2h'' dominate "
      "(spec: not smaller with the literal law)",
      not_reproduced="with the literal law (4) the uncancelled c3 h22 + h23 terms set the residual (spec)")
    c("DO poles further from the imaginary axis: smaller DO error",
      m["c2_r2_p100"]["d2_rms"] < m["c2"]["d2_rms"] and m["c2_r3_p100"]["d2_rms"] < m["c2_r3_p50"]["d2_rms"]
      and m["c2_paper_100_20"]["d2_rms"] > 5 * m["c2_paper_100_1875"]["d2_rms"],
      f"RMS d2: (100, 20) {m['c2_paper_100_20']['d2_rms']:.2g} vs (100, 1875) {m['c2_paper_100_1875']['d2_rms']:.2g}; "
      f"2nd order poles 50 / 100: {m['c2']['d2_rms']:.2g} / {m['c2_r2_p100']['d2_rms']:.2g}")
    pl = [m[k] for k in ("c3_poles_2", "c3", "c3_poles_10", "c3_poles_20")]
    c("larger c_i: faster convergence and a smaller residual", dec([r["settle"] for r in pl]) and dec([r["x1"] for r in pl]),
      "settle " + ", ".join(f"{r['settle']:.2f}" for r in pl) + " s")
    c("larger c_i: larger transient chatter of sigma* (seen as a larger peak)",
      all(b > a for a, b in zip([r["sigma_star_peak"] for r in pl], [r["sigma_star_peak"] for r in pl][1:])),
      "peak|sigma*| " + ", ".join(f"{r['sigma_star_peak']:.2g}" for r in pl))
    al = [m[k] for k in ("c3_alpha_1", "c3", "c3_alpha_20", "c3_alpha_100")]
    c("larger alpha: faster arrival (up to ~20, then saturates) and a smoother u",
      dec([r["settle"] for r in al[:3]]) and abs(al[3]["settle"] - al[2]["settle"]) < 0.2 and al[0]["tv"] > al[1]["tv"],
      "settle " + ", ".join(f"{r['settle']:.2f}" for r in al) + " s; TV " + ", ".join(f"{r['tv']:.2f}" for r in al))
    c("arbitrarily small attraction region with suitable parameters (k_l, k_s, c_i)",
      min(r["sigma_star"] for r in kl + ks) < 1e-6,
      f"max|sigma*| down to {min(r['sigma_star'] for r in kl + ks):.2g} (k_s = 500)")
    b, d = m["baseline_smc"], m["c1"]
    c("the DO improves on plain SMC (ours: same plant and v)", b["x1"] > 3 * d["x1"] and b["tv"] > 10 * d["tv"],
      f"max|x1| {b['x1']:.2g} vs {d['x1']:.2g}; TV(u)/s {b['tv']:.2g} vs {d['tv']:.2g} (without d2h the link "
      "mode, ~11 rad/s, stays lightly damped)")
    c("case 2: k1 10 -> 100 shrinks the attraction region of sigma*, chatter goes up",
      m["c5_k1_100"]["sigma_star"] < m["c5"]["sigma_star"] / 5 and m["c5_k1_100"]["tv"] > m["c5"]["tv"],
      f"max|sigma*| {m['c5']['sigma_star']:.2g} -> {m['c5_k1_100']['sigma_star']:.2g}; "
      f"TV {m['c5']['tv']:.3f} -> {m['c5_k1_100']['tv']:.3f} (slightly)")
    c("case 2: c1 10 -> 1000 converges faster", m["c5_c1_1000"]["settle"] < m["c5"]["settle"],
      f"settle {m['c5']['settle']:.2f} -> {m['c5_c1_100']['settle']:.2f} -> {m['c5_c1_1000']['settle']:.2f} s "
      f"(somewhat), at the price of peak|u| {m['c5_c1_1000']['u_peak']:.3g} and TV {m['c5_c1_1000']['tv']:.2g}")
    c("case 2: alpha 1 -> 100 reduces the chatter of u", m["c5_alpha_100"]["tv"] < m["c5"]["tv"] / 1000,
      f"TV(u)/s {m['c5']['tv']:.2g} -> {m['c5_alpha_10']['tv']:.2g} -> {m['c5_alpha_100']['tv']:.2g}; "
      f"peak|u| {m['c5']['u_peak']:.3g} -> {m['c5_alpha_100']['u_peak']:.3g} at t = 0")
    c("case 2: the adaptive law (8) matters", abs(m["c5_no_adaptation"]["x1"] / m["c5"]["x1"] - 1) > 0.01,
      f"max|theta_hat| {th:.2g}; without adaptation max|x1| {m['c5_no_adaptation']['x1']:.3g} vs "
      f"{m['c5']['x1']:.3g}: identical (k1 dominates |theta.x|, as the spec says)",
      not_reproduced="with theta = (2, 1) the switching gain k1 dominates |theta . x|; theta_hat stays near 0 and "
                     "the run without adaptation is identical (spec)")


# --- figures ---------------------------------------------------------------------------------------
def _figures(res, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from dobsim.plants.flexible_joint import FlexibleJoint
    from dobsim.studies.flexjoint.metrics import d4_at_samples
    out.mkdir(parents=True, exist_ok=True)
    files = {}

    def sig(key, name, every=None):
        d = res[key]
        t = d["time"]
        n = every or max(1, len(t) // 5000)
        return t[::n], np.asarray(d[name])[::n]

    def x_of(key):
        return np.column_stack([res[key][f"plant.x[{i}]"] for i in range(1, 5)])

    def do_err(key, ch):
        d = res[key]
        p = FlexibleJoint(Delta=0.1)
        x = x_of(key)
        true = p.d2(x) if ch == 2 else d4_at_samples(p, x, d["controller.u"], d["disturbance.y"])
        n = max(1, len(d["time"]) // 5000)
        return d["time"][::n], np.abs(true - d[f"controller.d{ch}h[1]"])[::n]

    def save(fig, name):
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=110)
        plt.close(fig)
        files[name] = path

    def logplot(ax, series, ylabel, title=None):
        for label, (t, y) in series:
            ax.semilogy(t, np.maximum(np.abs(y), 1e-14), label=label, lw=0.9)
        ax.set_ylabel(ylabel)
        ax.set_xlabel("t [s]")
        ax.legend(fontsize=7)
        if title:
            ax.set_title(title, fontsize=9)

    fig, ax = plt.subplots(1, 3, figsize=(13, 3.6))
    for key, lab in (("c2_paper_100_20", "l = (100, 20)"), ("c2_paper_100_1875", "l = (100, 1875)")):
        ax[0].semilogy(*do_err(key, 2), label=lab, lw=0.8)
        ax[1].semilogy(*do_err(key, 4), label=lab, lw=0.8)
        t, y = sig(key, "plant.x[1]")
        ax[2].semilogy(t, np.abs(y), label=lab, lw=0.8)
    for a, yl in zip(ax, ("|d2 - d2h|", "|d4 - d4h|", "|x1| [rad]")):
        a.set_ylabel(yl), a.set_xlabel("t [s]"), a.legend(fontsize=7)
    fig.suptitle("Fig. 1 analogue: change of l_ij (2nd-order DO)", fontsize=10)
    save(fig, "fig1_change_l.png")

    fig, ax = plt.subplots(1, 2, figsize=(11, 3.6))
    keys = (("c3_poles_2", "poles 2 (c1 = 8)"), ("c3", "poles 5 (c1 = 125)"), ("c3_poles_10", "poles 10 (c1 = 1000)"),
            ("c3_poles_20", "poles 20 (c1 = 8000)"))
    logplot(ax[0], [(lab, sig(k, "plant.x[1]")) for k, lab in keys], "|x1| [rad]")
    logplot(ax[1], [(lab, sig(k, "controller.sigma_star")) for k, lab in keys], "|sigma*|")
    fig.suptitle("Fig. 2 analogue: change of c_i (surface poles)", fontsize=10)
    save(fig, "fig2_change_c.png")

    fig, ax = plt.subplots(1, 2, figsize=(11, 3.6))
    keys = (("c3_alpha_1", "alpha = 1"), ("c3", "alpha = 5"), ("c3_alpha_20", "alpha = 20"), ("c3_alpha_100", "alpha = 100"))
    logplot(ax[0], [(lab, sig(k, "plant.x[1]")) for k, lab in keys], "|x1| [rad]")
    logplot(ax[1], [(lab, sig(k, "controller.sigma_star")) for k, lab in keys], "|sigma*|")
    fig.suptitle("Fig. 3 analogue: change of alpha", fontsize=10)
    save(fig, "fig3_change_alpha.png")

    fig, ax = plt.subplots(1, 2, figsize=(11, 3.6))
    keys = (("c3_kl_10", "k_l = 10"), ("c3", "k_l = 50, k_s = 5"), ("c3_kl_1000", "k_l = 1000"),
            ("c3_ks_0", "k_s = 0"), ("c3_ks_500", "k_s = 500"))
    logplot(ax[0], [(lab, sig(k, "plant.x[1]")) for k, lab in keys], "|x1| [rad]")
    logplot(ax[1], [(lab, sig(k, "controller.sigma_star")) for k, lab in keys], "|sigma*|")
    fig.suptitle("Fig. 4 analogue: change of k_l and k_s", fontsize=10)
    save(fig, "fig4_change_kl_ks.png")

    fig, ax = plt.subplots(1, 2, figsize=(11, 3.6))
    for key, lab in (("c2", "2nd order, poles 50"), ("c2_r3_p50", "3rd order, poles 50"),
                     ("c2_r2_p100", "2nd order, poles 100"), ("c2_r3_p100", "3rd order, poles 100")):
        ax[0].semilogy(*do_err(key, 2), label=lab, lw=0.8)
        ax[1].semilogy(*do_err(key, 4), label=lab, lw=0.8)
    for a, yl in zip(ax, ("|d2 - d2h|", "|d4 - d4h|")):
        a.set_ylabel(yl), a.set_xlabel("t [s]"), a.legend(fontsize=7)
    fig.suptitle("Fig. 5 analogue: 2nd- vs 3rd-order DO", fontsize=10)
    save(fig, "fig5_do_order.png")

    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    for key, lab in (("c5", "k1 = 10"), ("c5_k1_100", "k1 = 100")):
        ax.plot(*sig(key, "controller.sigma_star"), label=lab, lw=0.8)
    ax.set_ylim(-0.01, 0.01), ax.set_xlabel("t [s]"), ax.set_ylabel("sigma*"), ax.legend(fontsize=7)
    ax.set_title("Fig. 6 analogue (case 2): sigma* for k1 = 10, 100", fontsize=10)
    save(fig, "fig6_case2_k1.png")

    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    for key, lab in (("c5", "c1 = 10"), ("c5_c1_100", "c1 = 100"), ("c5_c1_1000", "c1 = 1000")):
        ax.plot(*sig(key, "plant.x[1]"), label=lab, lw=0.8)
    ax.set_xlabel("t [s]"), ax.set_ylabel("y = x1"), ax.legend(fontsize=7)
    ax.set_title("Fig. 7 analogue (case 2): output for c1 = 10, 100, 1000", fontsize=10)
    save(fig, "fig7_case2_c1.png")

    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    for key, lab in (("c5", "alpha = 1"), ("c5_alpha_10", "alpha = 10"), ("c5_alpha_100", "alpha = 100")):
        ax.plot(*sig(key, "controller.u"), label=lab, lw=0.8)
    ax.set_ylim(-5, 5), ax.set_xlabel("t [s]"), ax.set_ylabel("u"), ax.legend(fontsize=7)
    ax.set_title("Fig. 8 analogue (case 2): control for alpha = 1, 10, 100", fontsize=10)
    save(fig, "fig8_case2_alpha.png")

    fig, ax = plt.subplots(1, 2, figsize=(11, 3.6))
    keys = (("c1", "SMC + 3rd-order DO"), ("baseline_smc", "plain SMC (no observer)"))
    logplot(ax[0], [(lab, sig(k, "plant.x[1]")) for k, lab in keys], "|x1| [rad]")
    for k, lab in keys:
        ax[1].plot(*sig(k, "controller.u"), label=lab, lw=0.6)
    ax[1].set_ylim(-20, 20), ax[1].set_xlabel("t [s]"), ax[1].set_ylabel("u [N m]"), ax[1].legend(fontsize=7)
    fig.suptitle("Fig. 9 (ours): plain SMC vs SMC+DO, Delta = 0.1, v = 0.5 sin t", fontsize=10)
    save(fig, "fig9_baseline.png")
    return files


if __name__ == "__main__":  # pragma: no cover
    sys.exit(_main([PAPER] + sys.argv[1:]))
