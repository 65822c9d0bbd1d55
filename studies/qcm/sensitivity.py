"""The measured sensitivity of the QCM study's checks (issue 26): --quick runs the same four runs as the full
study (S1, S2: bench DOB and PID-like), so QUICK and FULL hold the same checks. Under one ulp of the plants'
start states, another libm and (on S1) numpy without its X86_V3 loops (np.tanh in the friction), every checked
quantity moves by 6e-14 relative or less; the measurement-noise seed (the spec's 'our choice', 1; seed 2 run
on S1, QUICK_SEEDS) moves E by about 0.2 %. Every verdict holds on every run measured; no check is sensitive.

Each record: the study's check (scenario, quantity, tolerance) with its value from this release's run and from
one run per perturbation: ``initial states +1 ulp`` moves every plant start state (x0, q0, qd0) one ulp up (a
zero one to 2^-52); ``GLIBC_TUNABLES``, ``OPENBLAS_CORETYPE`` and ``NPY_DISABLE_CPU_FEATURES`` run the process
with glibc's libm without FMA, OpenBLAS's Sandybridge kernels, numpy's AVX2/FMA3 (X86_V3) loops off; ``seed
N`` sets every noise source's seed. FULL holds the full study's checks made from the runs it shares with
--quick (same system, parameter sets, step and stop); its other runs were not measured (time).
"""
from dobsim.studies._harness import measured_ensembles

WHERE = ('issue 26: a 2-core AMD EPYC (x86_64, AVX2, no AVX-512), numpy 2.4.6, scipy 1.17.1, OpenBLAS 0.3.31, '
    "glibc 2.36, Python 3.11.7, this release's packed systems; each variant one process running the "
    "study's own cases (Case, reduce) through simulate() and scoring them with its evaluate()")
PERTURBATIONS = ("every plant start state one ulp up, glibc's libm without FMA, numpy without X86_V3 (S1); the "
    'measurement noise seed 1-2 (S1; the spec leaves it open)')
TEXT = ("How far each checked quantity moves under perturbations that leave the run's meaning unchanged "
    "(every plant start state one ulp up, glibc's libm without FMA, numpy without X86_V3 (S1); the "
    'measurement noise seed 1-2 (S1; the spec leaves it open)), measured in issue 26 and stored in '
    "studies/qcm/sensitivity.py; the table gives each check's ensemble and how many of its values the "
    "check's tolerance holds. Largest relative change, --quick (16 checks): one ulp of the start states "
    '5.7e-14, libm without FMA 3.5e-15, numpy without X86_V3 2.1e-15; full study (16 checks, from the '
    'runs it shares with --quick): one ulp of the start states 5.7e-14, libm without FMA 3.5e-15, numpy '
    "without X86_V3 2.1e-15. Every verdict holds on every run measured; the noise seed (the spec's 'our "
    "choice') moves E by more than the last bit does (see the seeds ensembles of S1). The S3 tuning "
    "variants, the authors' tunings and the lag runs (full study only) were not measured (time).")
# the runs, in the order of each record's values (None: not run)
VARIANTS = ('this release', 'initial states +1 ulp', 'GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4', 'OPENBLAS_CORETYPE=Sandybridge', 'NPY_DISABLE_CPU_FEATURES=X86_V3')
SEED_VARIANTS = ("seed 1 (the study's)", 'seed 2', 'seed 3')
# checks whose verdict the measured spread can flip (reported as sensitive, with the ensemble's verdict)
SENSITIVE = ()

# (scenario, quantity, tolerance) -> the check's reference and its measured value per VARIANTS;
# QUICK: the --quick study's checks, FULL: the full study's from the runs it shares with --quick
QUICK = {
    ('S1 DOB bench', 'E_CA [1/m]', '±15 %'):
        dict(reference=0.0548, values=(0.054781488675577826, 0.05478148867557788, 0.05478148867557785, None, 0.05478148867557775)),
    ('S1 DOB bench', 'E_CA scored with q^ [1/m]', '±15 %'):
        dict(reference=0.0569, values=(0.056871020741498864, 0.05687102074149891, 0.056871020741498864, None, 0.05687102074149877)),
    ('S1 PID', 'E_CA [1/m]', '±15 %'):
        dict(reference=0.3771, values=(0.37711999192998497, 0.37711999192998436, 0.37711999192998363, None, 0.3771199919299842)),
    ('S2 DOB bench', 'E_SD [rad]', '±15 %'):
        dict(reference=0.0008, values=(0.0008416608214291144, 0.0008416608214291626, None, None, None)),
    ('S2 DOB bench', 'E_CA [1/m]', '±15 %'):
        dict(reference=0.0087, values=(0.008679724335421742, 0.008679724335421935, None, None, None)),
    ('S2 PID', 'E_SD [rad]', '±15 %'):
        dict(reference=0.1559, values=(0.155861898758687, 0.15586189875868703, None, None, None)),
    ('S2 PID', 'E_CA [1/m]', '±15 %'):
        dict(reference=1.597, values=(1.5970696763931276, 1.5970696763931278, None, None, None)),
    ('S1 DOB bench vs S1 PID', 'improvement E_CA [%]', '±3'):
        dict(reference=85.5, values=(85.47372458425689, 85.47372458425684, 85.47372458425683, None, 85.47372458425687)),
    ('S2 DOB bench vs S2 PID', 'improvement E_SD [%]', '±3'):
        dict(reference=99.5, values=(99.45999578592829, 99.45999578592824, None, None, None)),
    ('S2 DOB bench vs S2 PID', 'improvement E_SD [%] (paper: at least)', '≥ 55'):
        dict(reference=55.0, values=(99.45999578592829, 99.45999578592824, None, None, None)),
    ('S2 DOB bench vs S2 PID', 'improvement E_CA [%]', '±3'):
        dict(reference=99.5, values=(99.45652187479858, 99.45652187479857, None, None, None)),
    ('S2 DOB bench vs S2 PID', 'improvement E_CA [%] (paper: at least)', '≥ 55'):
        dict(reference=57.0, values=(99.45652187479858, 99.45652187479857, None, None, None)),
    ('S2 DOB bench', "E_SD [rad] vs the paper's real arm", '±15 %'):
        dict(reference=0.0205, values=(0.0008416608214291144, 0.0008416608214291626, None, None, None)),
    ('S2 DOB bench', "E_CA [1/m] vs the paper's real arm", '±15 %'):
        dict(reference=0.2716, values=(0.008679724335421742, 0.008679724335421935, None, None, None)),
    ('S2 PID', "E_SD [rad] vs the paper's real arm", '±15 %'):
        dict(reference=0.0458, values=(0.155861898758687, 0.15586189875868703, None, None, None)),
    ('S2 PID', "E_CA [1/m] vs the paper's real arm", '±15 %'):
        dict(reference=0.6388, values=(1.5970696763931276, 1.5970696763931278, None, None, None)),
}

FULL = {
    ('S1 DOB bench', 'E_CA [1/m]', '±15 %'):
        dict(reference=0.0548, values=(0.054781488675577826, 0.05478148867557788, 0.05478148867557785, None, 0.05478148867557775)),
    ('S1 DOB bench', 'E_CA scored with q^ [1/m]', '±15 %'):
        dict(reference=0.0569, values=(0.056871020741498864, 0.05687102074149891, 0.056871020741498864, None, 0.05687102074149877)),
    ('S1 PID', 'E_CA [1/m]', '±15 %'):
        dict(reference=0.3771, values=(0.37711999192998497, 0.37711999192998436, 0.37711999192998363, None, 0.3771199919299842)),
    ('S2 DOB bench', 'E_SD [rad]', '±15 %'):
        dict(reference=0.0008, values=(0.0008416608214291144, 0.0008416608214291626, None, None, None)),
    ('S2 DOB bench', 'E_CA [1/m]', '±15 %'):
        dict(reference=0.0087, values=(0.008679724335421742, 0.008679724335421935, None, None, None)),
    ('S2 PID', 'E_SD [rad]', '±15 %'):
        dict(reference=0.1559, values=(0.155861898758687, 0.15586189875868703, None, None, None)),
    ('S2 PID', 'E_CA [1/m]', '±15 %'):
        dict(reference=1.597, values=(1.5970696763931276, 1.5970696763931278, None, None, None)),
    ('S1 DOB bench vs S1 PID', 'improvement E_CA [%]', '±3'):
        dict(reference=85.5, values=(85.47372458425689, 85.47372458425684, 85.47372458425683, None, 85.47372458425687)),
    ('S2 DOB bench vs S2 PID', 'improvement E_SD [%]', '±3'):
        dict(reference=99.5, values=(99.45999578592829, 99.45999578592824, None, None, None)),
    ('S2 DOB bench vs S2 PID', 'improvement E_SD [%] (paper: at least)', '≥ 55'):
        dict(reference=55.0, values=(99.45999578592829, 99.45999578592824, None, None, None)),
    ('S2 DOB bench vs S2 PID', 'improvement E_CA [%]', '±3'):
        dict(reference=99.5, values=(99.45652187479858, 99.45652187479857, None, None, None)),
    ('S2 DOB bench vs S2 PID', 'improvement E_CA [%] (paper: at least)', '≥ 55'):
        dict(reference=57.0, values=(99.45652187479858, 99.45652187479857, None, None, None)),
    ('S2 DOB bench', "E_SD [rad] vs the paper's real arm", '±15 %'):
        dict(reference=0.0205, values=(0.0008416608214291144, 0.0008416608214291626, None, None, None)),
    ('S2 DOB bench', "E_CA [1/m] vs the paper's real arm", '±15 %'):
        dict(reference=0.2716, values=(0.008679724335421742, 0.008679724335421935, None, None, None)),
    ('S2 PID', "E_SD [rad] vs the paper's real arm", '±15 %'):
        dict(reference=0.0458, values=(0.155861898758687, 0.15586189875868703, None, None, None)),
    ('S2 PID', "E_CA [1/m] vs the paper's real arm", '±15 %'):
        dict(reference=0.6388, values=(1.5970696763931276, 1.5970696763931278, None, None, None)),
}

QUICK_SEEDS = {
    ('S1 DOB bench', 'E_CA [1/m]', '±15 %'):
        (0.054781488675577826, 0.05485874229641689, None),
    ('S1 DOB bench', 'E_CA scored with q^ [1/m]', '±15 %'):
        (0.056871020741498864, 0.056984052578393604, None),
    ('S1 PID', 'E_CA [1/m]', '±15 %'):
        (0.37711999192998497, 0.3773695106071843, None),
    ('S1 DOB bench vs S1 PID', 'improvement E_CA [%]', '±3'):
        (85.47372458425689, 85.46285782119767, None),
}

FULL_SEEDS = {
    ('S1 DOB bench', 'E_CA [1/m]', '±15 %'):
        (0.054781488675577826, 0.05485874229641689, None),
    ('S1 DOB bench', 'E_CA scored with q^ [1/m]', '±15 %'):
        (0.056871020741498864, 0.056984052578393604, None),
    ('S1 PID', 'E_CA [1/m]', '±15 %'):
        (0.37711999192998497, 0.3773695106071843, None),
    ('S1 DOB bench vs S1 PID', 'improvement E_CA [%]', '±3'):
        (85.47372458425689, 85.46285782119767, None),
}


def table(quick):
    """The stored ensembles of the --quick (``quick``) or the full study's checks.

    Parameters
    ----------
    quick : bool

    Returns
    -------
    dict
        (scenario, quantity, tolerance) -> {ensemble: {variant: value}}.
    """
    return measured_ensembles(QUICK if quick else FULL, VARIANTS, QUICK_SEEDS if quick else FULL_SEEDS,
                              SEED_VARIANTS)
