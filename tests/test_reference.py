"""Every packed system gives the first 200 steps of its readable reference within a tolerance
derived from measurement: tests/data/reference/<paper>/<system>__<master>.csv (FMI 2.0 build, both
masters; written by tests/make_reference.py, whose docstring gives the format).

The rule, per column c of the reference (every column must be there, with as many rows)::

    max_k |got_c[k] - ref_c[k]|  <=  ATOL + RTOL * max_k |ref_c[k]|      RTOL = 1e-9, ATOL = 1e-15

and NaN only against NaN. A miss names each failing column in one line: the largest deviation, the
allowance and the time at which it occurs.

Where the references come from. The committed files were written on a 2-core AMD EPYC (x86_64,
AVX2 and FMA, no AVX-512: numpy's SIMD dispatch X86_V3, OpenBLAS's Haswell kernels) with numpy 2.4.6,
scipy 1.17.1 (OpenBLAS 0.3.31), FMPy 0.3.32, Python 3.11.7 and glibc 2.36. On that machine they equal,
bit for bit, the runs of 3a4854f, a run with numpy 2.1.3 / scipy 1.15.3, and those of 74f6850 (the release
the earlier hash references came from) except example/msd_pd, whose numbers changed on purpose in
140f240 (by 1.5e-5 of the allowance below).

Why a tolerance, not bit identity. The hash references of that release failed on the machine above for
34 of 42 (system, master) pairs, with the same code and the same package versions: the last bits
depend on the CPU. numpy's float64 ``np.tanh`` has a SIMD loop (X86_V3) that differs from glibc's
libm by up to 2 ulp on 28 % of inputs in [-4, 4]; on AVX-512 machines numpy uses SVML for sin, cos,
exp, log, tanh and more (up to 4 ulp, numpy/numpy#23523); OpenBLAS picks its kernels per CPU (numpy
``@``, inv, solve, pinv, scipy's expm); glibc's libm picks FMA or SSE2 variants of sin, cos, exp, pow,
... per CPU (1 ulp on up to 0.08 % of inputs). Bit identity is a property of one machine and one run:
those checks stay where they hold -- the compiled kernel against the Python loop (test_kernel.py), the
FMI 3.0 build against the FMI 2.0 build (test_fmi3_run.py), a campaign against single runs
(test_campaign.py), the native C host against FMPy (test_native_host.py).

The spread measured (issue 26, on the machine above, every system and both masters, as the normwise
deviation max_k |a - b| / max_k |ref| of each column against the unperturbed run), over 26
rounding-level variants: numpy's dispatch without X86_V3 (``NPY_DISABLE_CPU_FEATURES``), OpenBLAS's
Sandybridge, Nehalem and Prescott kernels (``OPENBLAS_CORETYPE``), glibc's libm without FMA
(``GLIBC_TUNABLES``), those three together, numpy 2.1.3 / scipy 1.15.3 with and without AVX2, every
start value one ulp up and down, the output of one of 14 library functions one ulp up (math.sin /
cos / exp / sqrt / tanh, np.sin / cos / exp / sqrt / tanh, np.linalg.inv / pinv / solve,
scipy.linalg.expm), the 74f6850 release and a repeat run:

* largest: **2.3e-11**, flexjoint/c5 with scipy's expm one ulp up (cancellation: sigma*, d1h and
  theta_hat are small, down to 4e-6, next to their inputs); every other system **<= 1.2e-12**
  (qcm/s2_dob; the qcm systems are the ones where numpy's dispatch itself matters: ``np.tanh`` in the
  Coulomb friction, ``np.linalg``);
* deviations relative to each value reach 3e-9 (zero crossings) and absolute ones 7e-7 (flexjoint's
  d4h columns reach 9e6), so neither a pointwise relative tolerance nor one absolute one works: the
  rule scales by the column's magnitude;
* the columns that are identically zero (196 of 1222) stayed exactly zero in every variant.

Why RTOL = 1e-9 and ATOL = 1e-15. RTOL leaves a margin of 43x over the largest measured spread (800x
over every other system); the worst variant used 2.3 % of the allowance. A real change is caught: one
plant parameter times (1 + 1e-6) moves every system by >= 2.9e-8 of its column scale (liu2024/s4; most
by 1e-7 to 3e-4) and fails 42 of 42 pairs (the weakest at 29x RTOL); times (1 + 1e-8) still fails 34 of
42. ATOL is below RTOL times the smallest non-zero column magnitude (4.2e-6 -> 4.2e-15): it lets only
denormal noise pass a column that is zero in the reference. The bound holds for these 200 steps only;
over long runs a learning or chaotic loop amplifies last-bit differences without limit (the OADP
critic weights at 200 s, docs/papers/oadp.md), so it is no tolerance for long-horizon numbers.

The tests below show it holding here: the comparison in a process whose numpy dispatch is restricted
to its baseline (X86_V3 and up disabled), and with every start value one ulp off; and a 1e-6 change
failing. Rewrite the references (``python tests/make_reference.py BUILD``) only for an intended change
of the numbers, and say in the commit why and on which machine.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from make_reference import (MASTERS, REFERENCE, csv_path, digest, one_ulp_start_values, parameter_values,
                            read_csv, run, systems)

RTOL = 1e-9
ATOL = 1e-15
SYSTEMS = sorted(f"{p.parent.name}/{p.name.split('__')[0]}" for p in REFERENCE.glob("*/*__jacobi.csv"))
HERE = Path(__file__).parent


def compare(got, ref, rtol=RTOL, atol=ATOL):
    """Where a run misses a reference.

    Parameters
    ----------
    got, ref : dict
        {name: array} of the run and of the reference (``read_csv``), "time" among them.
    rtol, atol : float
        The rule: per column, max |got - ref| <= atol + rtol * max |ref|.

    Returns
    -------
    (list of str, float)
        One line per failing column (empty: it matches), and the largest fraction of its allowance
        any column uses (inf where a column fails for NaN, rows or absence).
    """
    problems, used = [], 0.0
    missing = [n for n in ref if n not in got]
    if missing:
        problems.append(f"{len(missing)} column(s) missing from the run: {', '.join(missing[:5])}")
        used = np.inf
    for name, r in ref.items():
        if name not in got:
            continue
        g = np.asarray(got[name], dtype=float)
        if g.shape != r.shape:
            problems.append(f"{name}: {g.shape[0]} rows, the reference {r.shape[0]}")
            used = np.inf
            continue
        nan_r, nan_g = np.isnan(r), np.isnan(g)
        if (nan_r != nan_g).any():
            k = int(np.argmax(nan_r != nan_g))
            problems.append(f"{name}: NaN in only one of run and reference at t = {ref['time'][k]:.9g} "
                            f"(got {float(g[k])!r}, ref {float(r[k])!r})")
            used = np.inf
            continue
        scale = float(np.max(np.abs(r[~nan_r]), initial=0.0))
        allowed = atol + rtol * scale
        dev = np.where(nan_r, 0.0, np.abs(g - r))
        dev = np.where(np.isnan(dev), np.inf, dev)    # inf against a finite value (or -inf against inf)
        k = int(np.argmax(dev))
        used = max(used, float(dev[k]) / allowed)
        if dev[k] > allowed:
            problems.append(f"{name}: max |got - ref| = {dev[k]:.3g} at t = {ref['time'][k]:.9g} > allowance "
                            f"{allowed:.3g} (= {atol:g} + {rtol:g} * max|ref| {scale:.3g}); "
                            f"got {float(g[k])!r}, ref {float(r[k])!r}")
    return problems, used


def _assert_matches(got, system, master, what=""):
    problems, used = compare(got, read_csv(csv_path(system, master)))
    assert not problems, (f"{system} ({master}{what}): {len(problems)} column(s) off the reference "
                          f"(rule: {ATOL:g} + {RTOL:g} * max|ref|):\n" + "\n".join(problems))
    return used


def test_every_packed_system_has_a_reference(built):
    assert SYSTEMS == systems(built) and len(SYSTEMS) >= 21
    assert all(csv_path(s, m).is_file() for s in SYSTEMS for m in MASTERS)


@pytest.mark.parametrize("system", SYSTEMS)
@pytest.mark.parametrize("master", MASTERS)
def test_first_steps_match_the_reference(built, system, master):
    _assert_matches(run(built / "ssp" / f"{system}.ssp", master), system, master)


def test_a_miss_names_each_column_with_its_numbers():
    ref = read_csv(csv_path("example/msd_pd", "jacobi"))
    got = {k: v.copy() for k, v in ref.items()}
    got["plant.x"][150] *= 1 + 1e-6
    got["controller.F"][:] = np.nan
    problems, used = compare(got, ref)
    assert len(problems) == 2 and used == np.inf
    x = next(p for p in problems if p.startswith("plant.x: "))
    assert "max |got - ref| = " in x and " at t = 0.15 > allowance " in x and "* max|ref| " in x
    assert problems[1].startswith("controller.F: NaN in only one of run and reference at t = 0 ")
    assert compare(ref, ref) == ([], 0.0)


# a 1e-6 relative change of one plant parameter: liu2024/s4 answers least of all systems, flexjoint/c5
# has the largest rounding spread, qcm/s2_dob the most columns
@pytest.mark.parametrize("system, parameter", [("liu2024/s4", "plant.A[1,1]"), ("flexjoint/c5", "plant.theta[1]"),
                                               ("qcm/s2_dob", "plant.l[1]")])
def test_a_real_change_of_one_part_in_a_million_fails(built, system, parameter):
    path = built / "ssp" / f"{system}.ssp"
    value = float(parameter_values(path)[parameter][0])
    got = run(path, "gauss-seidel", {parameter: value * (1 + 1e-6)})
    problems, used = compare(got, read_csv(csv_path(system, "gauss-seidel")))
    assert problems and used > 10, (system, used)


def _dispatch():
    """numpy's SIMD dispatch targets that this CPU has (numpy 2.4: X86_V3, X86_V4, AVX512_ICL,
    AVX512_SPR; numpy 2.1: AVX2, FMA3, AVX512F, ...); disabling them all leaves numpy's baseline."""
    from numpy._core import _multiarray_umath as mu
    return [f for f in mu.__cpu_dispatch__ if mu.__cpu_features__.get(f)]


def _check_in_subprocess(built, chosen, env=None, *options):
    """tests/make_reference.py --check in a process of its own: {(system, master): record}."""
    proc = subprocess.run([sys.executable, str(HERE / "make_reference.py"), str(built), "--check", *options, *chosen],
                          capture_output=True, text=True, env={**os.environ, **(env or {})}, timeout=600)
    lines = [json.loads(x) for x in proc.stdout.splitlines() if x.startswith("{")]
    assert lines and lines[0].get("numpy"), proc.stdout + proc.stderr
    return proc, lines[0], {(r["system"], r["master"]): r for r in lines[1:]}


QCM = ["qcm/s1_dob", "qcm/s2_dob"]


def test_within_tolerance_with_numpy_simd_dispatch_restricted(built):
    """The qcm systems are those where numpy's dispatch itself changes results here (np.tanh in the
    Coulomb friction, np.cos / np.sin, np.linalg): restricted to numpy's baseline they differ from this
    process's run in their last bits, and stay within the tolerance."""
    targets = _dispatch()
    if not targets:
        pytest.skip("this CPU has none of numpy's dispatched SIMD targets: nothing to restrict")
    proc, head, records = _check_in_subprocess(built, QCM, {"NPY_DISABLE_CPU_FEATURES": " ".join(targets)})
    assert head["dispatch"] == [], f"NPY_DISABLE_CPU_FEATURES={' '.join(targets)} left {head['dispatch']} on"
    assert len(records) == 2 * len(QCM), proc.stdout + proc.stderr
    problems = [f"{s} ({m}): " + "; ".join(r["problems"]) for (s, m), r in records.items() if r["problems"]]
    assert not problems and proc.returncode == 0, "\n".join(problems) or proc.stderr
    here = {k: digest(run(built / "ssp" / f"{k[0]}.ssp", k[1])) for k in records}
    assert any(records[k]["digest"] != here[k] for k in records), "the restriction changed no bit: not tested"


ULP = ["oadp/oadp", "qcm/s2_dob", "flexjoint/c5"]


@pytest.mark.parametrize("system", ULP)
def test_within_tolerance_with_every_start_value_one_ulp_off(built, system):
    """Every state-like start value (x(0), q(0), q'(0), the EKF's P(0), the critic's W(0)) one ulp up,
    through simulate's parameters: the run changes in its last bits and stays within the tolerance."""
    path = built / "ssp" / f"{system}.ssp"
    moved = one_ulp_start_values(path, "up")
    assert len(moved) >= 2
    for master in MASTERS:
        got = run(path, master, moved)
        _assert_matches(got, system, master, ", every start value one ulp up")
        assert digest(got) != digest(run(path, master)), f"{system}: one ulp changed no bit"


@pytest.mark.slow
def test_every_system_within_tolerance_one_ulp_down_and_restricted(built):
    """Every packed system, both masters: start values one ulp down in a process with numpy's dispatch
    restricted to its baseline (the two perturbations together)."""
    env = {"NPY_DISABLE_CPU_FEATURES": " ".join(_dispatch())} if _dispatch() else {}
    proc, head, records = _check_in_subprocess(built, [], env, "--ulp", "down")
    assert len(records) == 2 * len(SYSTEMS) and head["dispatch"] == []
    problems = [f"{s} ({m}): " + "; ".join(r["problems"]) for (s, m), r in records.items() if r["problems"]]
    assert not problems and proc.returncode == 0, "\n".join(problems) or proc.stderr
