"""The measured sensitivity of the Liu 2024 study's checks (issue 26): every numeric check of --quick and of the
full study's runs shared with it, under one ulp of the plants' start states, another libm, OpenBLAS's
Sandybridge kernels, and the motor's noise seed (the study runs seed 1 only; S2 and S3 already run the spec's
seeds 1-3). All quantities move by about 1e-15 relative except two: the quantized case S3, where one ulp of
the arm's start state or another BLAS moves max|y| by 1.3-1.8 % (0.0500 -> 0.0506, 0.0509): the quantizer
turns a last-bit difference into another quantization sequence; and the motor, whose windows move by up to 9 %
between seeds 1-3 (the law of [22] on [20, 30] s: 0.118-0.129). Both stay inside their tolerances (S3: 17 %
from the band's edge, about ten times the spread), so every verdict holds on every run measured.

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
PERTURBATIONS = ("every plant start state one ulp up, glibc's libm without FMA, OpenBLAS Sandybridge kernels; the "
    "motor's noise seed 1-3 (the study fixes 1)")
TEXT = ("How far each checked quantity moves under perturbations that leave the run's meaning unchanged "
    "(every plant start state one ulp up, glibc's libm without FMA, OpenBLAS Sandybridge kernels; the "
    "motor's noise seed 1-3 (the study fixes 1)), measured in issue 26 and stored in "
    "studies/liu2024/sensitivity.py; the table gives each check's ensemble and how many of its values the"
    " check's tolerance holds. Largest relative change, --quick (26 checks): one ulp of the start states "
    '0.013, libm without FMA 2.4e-16, OpenBLAS Sandybridge 0.018; full study (18 checks, from the runs it'
    ' shares with --quick): one ulp of the start states 1e-15, libm without FMA 0, OpenBLAS Sandybridge '
    '5.9e-15. S3 (quantized z) moves by 1.3-1.8 % under one ulp of the start state or another BLAS (its '
    "band is about ten times that away), the motor's windows by up to 9 % between noise seeds 1-3; every "
    "other quantity by about 1e-15. Every verdict holds on every run measured. The full study's finer-"
    "step runs (S1b, S2, S3 at the SSDs' steps, S4 mu = 0.001/0.0001, c0 variants) were not measured "
    "(time); S3's there will spread like --quick's.")
# the runs, in the order of each record's values (None: not run)
VARIANTS = ('this release', 'initial states +1 ulp', 'GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4', 'OPENBLAS_CORETYPE=Sandybridge', 'NPY_DISABLE_CPU_FEATURES=X86_V3')
SEED_VARIANTS = ("seed 1 (the study's)", 'seed 2', 'seed 3')
# checks whose verdict the measured spread can flip (reported as sensitive, with the ensemble's verdict)
SENSITIVE = ()

# (scenario, quantity, tolerance) -> the check's reference and its measured value per VARIANTS;
# QUICK: the --quick study's checks, FULL: the full study's from the runs it shares with --quick
QUICK = {
    ('S0 u=0', 'first t with |y| > 1e3 [s]', '±0.05'):
        dict(reference=1.84, values=(1.836, 1.836, 1.836, 1.836, None)),
    ('S1 c0=0 mu=0.005', 'max|y| on [4, 20] s', '±3 %'):
        dict(reference=0.0272, values=(0.027242435947112384, 0.027242435947112384, 0.027242435947112384, 0.027242435947112384, None)),
    ('S1 c0=0 mu=0.005', 'max|y| on [4, 20] s', '≤ 0.3'):
        dict(reference=0.3, values=(0.027242435947112384, 0.027242435947112384, 0.027242435947112384, 0.027242435947112384, None)),
    ('S1 |u(0)|, max|u| t>=4', '|u(0)|', '±1 %'):
        dict(reference=99.0, values=(99.00990099009903, 99.00990099009906, 99.00990099009903, 99.00990099009903, None)),
    ('S1 |u(0)|, max|u| t>=4', 'max|u| for t >= 4 s', '±5 %'):
        dict(reference=0.3, values=(0.2997076734044026, 0.2997076734044026, 0.2997076734044026, 0.2997076734044026, None)),
    ('S1b c0=10', 'max|y| on [4, 20] s', '±3 %'):
        dict(reference=0.0143, values=(0.014276106846451322, 0.014276106846451322, 0.014276106846451326, 0.014276106846451326, None)),
    ('S1b c0=10', 'max|y| on [4, 20] s', '≤ 0.3'):
        dict(reference=0.3, values=(0.014276106846451322, 0.014276106846451322, 0.014276106846451326, 0.014276106846451326, None)),
    ('S2 (1 seed)', 'median max|y| (spec median 0.089, 0.068-0.116)', 'in [0.0544, 0.1392]'):
        dict(reference=0.089, values=(0.07689148564726568, 0.07689148564726568, 0.07689148564726568, 0.07689148564726568, None)),
    ('S2 (1 seed)', 'largest max|y| over the seeds', '≤ 0.3'):
        dict(reference=0.3, values=(0.07689148564726568, 0.07689148564726568, 0.07689148564726568, 0.07689148564726568, None)),
    ('S3 (1 seed)', 'median max|y| (spec median 0.048, 0.043-0.049)', 'in [0.0344, 0.0588]'):
        dict(reference=0.048, values=(0.049951985797413716, 0.05061049831813977, 0.049951985797413716, 0.050859994995172214, None)),
    ('S3 (1 seed)', 'largest max|y| over the seeds', '≤ 0.3'):
        dict(reference=0.3, values=(0.049951985797413716, 0.05061049831813977, 0.049951985797413716, 0.050859994995172214, None)),
    ('S4 xi2=0 mu=0.01', 'max|y| on [4, 20] s', '±3 %'):
        dict(reference=0.0282, values=(0.0282142390240843, 0.0282142390240843, 0.0282142390240843, 0.0282142390240843, None)),
    ('S4 y2 alone mu=0.01', 'max|y2| on [4, 20] s', '±0.00027'):
        dict(reference=0.0054, values=(0.005429663356692219, 0.005429663356692219, 0.005429663356692219, 0.005429663356692218, None)),
    ('S4 xi2=0 mu=0.001', 'max|y| on [4, 20] s', '±3 %'):
        dict(reference=0.0283, values=(0.02832231432335483, 0.02832231432335483, 0.02832231432335483, 0.028322314323354834, None)),
    ('S4 y2 alone mu=0.001', 'max|y2| on [4, 20] s', '±5e-05'):
        dict(reference=0.0005, values=(0.000544058980479488, 0.000544058980479488, 0.000544058980479488, 0.000544058980479488, None)),
    ('gamma,theta matched', 'max|y| on [4, 20] s (reference: S1)', '±1 %'):
        dict(reference=0.027242435947112384, values=(0.027242435947109123, 0.027242435947109123, 0.027242435947109123, 0.027242435947108963, None)),
    ('gamma,theta other', 'max|y| on [4, 20] s (reference: S1)', '±1 %'):
        dict(reference=0.027242435947112384, values=(0.027242435946787498, 0.027242435946787498, 0.027242435946787498, 0.027242435946787612, None)),
    ('motor proposed', 'max|theta - pi/3| on [6, 10) s', '±15 %'):
        dict(reference=0.017, values=(0.017410588078299476, 0.017410588078299493, 0.017410588078299476, 0.017410588078299476, None)),
    ('motor proposed', 'max|theta - pi/3| on [10, 20) s', '±15 %'):
        dict(reference=0.025, values=(0.02389384704473769, 0.02389384704473769, 0.02389384704473769, 0.02389384704473769, None)),
    ('motor proposed', 'max|theta - pi/3| on [20, 30] s', '±15 %'):
        dict(reference=0.023, values=(0.02267834393112461, 0.02267834393112461, 0.02267834393112461, 0.02267834393112461, None)),
    ('motor proposed', 'max|theta - pi/3| on [24, 30] s', '±15 %'):
        dict(reference=0.014, values=(0.014360466519155759, 0.014360466519155759, 0.014360466519155759, 0.014360466519155759, None)),
    ('motor proposed', 'max|theta - pi/3| after 6 s', '≤ 0.05'):
        dict(reference=0.05, values=(0.02389384704473769, 0.02389384704473769, 0.02389384704473769, 0.02389384704473769, None)),
    ('motor [22]', 'max|theta - pi/3| on [6, 10) s', '±15 %'):
        dict(reference=0.036, values=(0.034229933438031365, 0.034229933438031365, 0.034229933438031365, 0.034229933438031365, None)),
    ('motor [22]', 'max|theta - pi/3| on [10, 20) s', '±15 %'):
        dict(reference=0.24, values=(0.23761895631723118, 0.23761895631723118, 0.23761895631723118, 0.23761895631723118, None)),
    ('motor [22]', 'max|theta - pi/3| on [20, 30] s', '±15 %'):
        dict(reference=0.12, values=(0.11820841328876845, 0.11820841328876845, 0.11820841328876845, 0.11820841328876845, None)),
    ('motor [22]', 'max|theta - pi/3| on [24, 30] s', '±15 %'):
        dict(reference=0.046, values=(0.04566836604574681, 0.04566836604574681, 0.04566836604574681, 0.04566836604574681, None)),
}

FULL = {
    ('S0 u=0', 'first t with |y| > 1e3 [s]', '±0.05'):
        dict(reference=1.84, values=(1.836, 1.836, 1.836, 1.836, None)),
    ('S1 c0=0 mu=0.005', 'max|y| on [4, 20] s', '±3 %'):
        dict(reference=0.0272, values=(0.027242435947112384, 0.027242435947112384, 0.027242435947112384, 0.027242435947112384, None)),
    ('S1 c0=0 mu=0.005', 'max|y| on [4, 20] s', '≤ 0.3'):
        dict(reference=0.3, values=(0.027242435947112384, 0.027242435947112384, 0.027242435947112384, 0.027242435947112384, None)),
    ('S1 |u(0)|, max|u| t>=4', '|u(0)|', '±1 %'):
        dict(reference=99.0, values=(99.00990099009903, 99.00990099009906, 99.00990099009903, 99.00990099009903, None)),
    ('S1 |u(0)|, max|u| t>=4', 'max|u| for t >= 4 s', '±5 %'):
        dict(reference=0.3, values=(0.2997076734044026, 0.2997076734044026, 0.2997076734044026, 0.2997076734044026, None)),
    ('S4 xi2=0 mu=0.01', 'max|y| on [4, 20] s', '±3 %'):
        dict(reference=0.0282, values=(0.0282142390240843, 0.0282142390240843, 0.0282142390240843, 0.0282142390240843, None)),
    ('S4 y2 alone mu=0.01', 'max|y2| on [4, 20] s', '±0.00027'):
        dict(reference=0.0054, values=(0.005429663356692219, 0.005429663356692219, 0.005429663356692219, 0.005429663356692218, None)),
    ('gamma,theta matched', 'max|y| on [4, 20] s (reference: S1)', '±1 %'):
        dict(reference=0.027242435947112384, values=(0.027242435947109123, 0.027242435947109123, 0.027242435947109123, 0.027242435947108963, None)),
    ('gamma,theta other', 'max|y| on [4, 20] s (reference: S1)', '±1 %'):
        dict(reference=0.027242435947112384, values=(0.027242435946787498, 0.027242435946787498, 0.027242435946787498, 0.027242435946787612, None)),
    ('motor proposed', 'max|theta - pi/3| on [6, 10) s', '±15 %'):
        dict(reference=0.017, values=(0.017410588078299476, 0.017410588078299493, 0.017410588078299476, 0.017410588078299476, None)),
    ('motor proposed', 'max|theta - pi/3| on [10, 20) s', '±15 %'):
        dict(reference=0.025, values=(0.02389384704473769, 0.02389384704473769, 0.02389384704473769, 0.02389384704473769, None)),
    ('motor proposed', 'max|theta - pi/3| on [20, 30] s', '±15 %'):
        dict(reference=0.023, values=(0.02267834393112461, 0.02267834393112461, 0.02267834393112461, 0.02267834393112461, None)),
    ('motor proposed', 'max|theta - pi/3| on [24, 30] s', '±15 %'):
        dict(reference=0.014, values=(0.014360466519155759, 0.014360466519155759, 0.014360466519155759, 0.014360466519155759, None)),
    ('motor proposed', 'max|theta - pi/3| after 6 s', '≤ 0.05'):
        dict(reference=0.05, values=(0.02389384704473769, 0.02389384704473769, 0.02389384704473769, 0.02389384704473769, None)),
    ('motor [22]', 'max|theta - pi/3| on [6, 10) s', '±15 %'):
        dict(reference=0.036, values=(0.034229933438031365, 0.034229933438031365, 0.034229933438031365, 0.034229933438031365, None)),
    ('motor [22]', 'max|theta - pi/3| on [10, 20) s', '±15 %'):
        dict(reference=0.24, values=(0.23761895631723118, 0.23761895631723118, 0.23761895631723118, 0.23761895631723118, None)),
    ('motor [22]', 'max|theta - pi/3| on [20, 30] s', '±15 %'):
        dict(reference=0.12, values=(0.11820841328876845, 0.11820841328876845, 0.11820841328876845, 0.11820841328876845, None)),
    ('motor [22]', 'max|theta - pi/3| on [24, 30] s', '±15 %'):
        dict(reference=0.046, values=(0.04566836604574681, 0.04566836604574681, 0.04566836604574681, 0.04566836604574681, None)),
}

QUICK_SEEDS = {
    ('motor proposed', 'max|theta - pi/3| on [6, 10) s', '±15 %'):
        (0.017410588078299476, 0.016863265704730884, 0.017297619759385326),
    ('motor proposed', 'max|theta - pi/3| on [10, 20) s', '±15 %'):
        (0.02389384704473769, 0.024197218373400532, 0.02438512289126664),
    ('motor proposed', 'max|theta - pi/3| on [20, 30] s', '±15 %'):
        (0.02267834393112461, 0.023195683013328333, 0.022824622324928004),
    ('motor proposed', 'max|theta - pi/3| on [24, 30] s', '±15 %'):
        (0.014360466519155759, 0.013844366837937827, 0.014460078410989105),
    ('motor proposed', 'max|theta - pi/3| after 6 s', '≤ 0.05'):
        (0.02389384704473769, 0.024197218373400532, 0.02438512289126664),
    ('motor [22]', 'max|theta - pi/3| on [6, 10) s', '±15 %'):
        (0.034229933438031365, 0.03480560483849793, 0.035071292502835257),
    ('motor [22]', 'max|theta - pi/3| on [10, 20) s', '±15 %'):
        (0.23761895631723118, 0.24883484182292304, 0.24554239858243343),
    ('motor [22]', 'max|theta - pi/3| on [20, 30] s', '±15 %'):
        (0.11820841328876845, 0.1285281720379655, 0.1257306329743666),
    ('motor [22]', 'max|theta - pi/3| on [24, 30] s', '±15 %'):
        (0.04566836604574681, 0.04785850080604061, 0.04822498525300263),
}

FULL_SEEDS = {
    ('motor proposed', 'max|theta - pi/3| on [6, 10) s', '±15 %'):
        (0.017410588078299476, 0.016863265704730884, 0.017297619759385326),
    ('motor proposed', 'max|theta - pi/3| on [10, 20) s', '±15 %'):
        (0.02389384704473769, 0.024197218373400532, 0.02438512289126664),
    ('motor proposed', 'max|theta - pi/3| on [20, 30] s', '±15 %'):
        (0.02267834393112461, 0.023195683013328333, 0.022824622324928004),
    ('motor proposed', 'max|theta - pi/3| on [24, 30] s', '±15 %'):
        (0.014360466519155759, 0.013844366837937827, 0.014460078410989105),
    ('motor proposed', 'max|theta - pi/3| after 6 s', '≤ 0.05'):
        (0.02389384704473769, 0.024197218373400532, 0.02438512289126664),
    ('motor [22]', 'max|theta - pi/3| on [6, 10) s', '±15 %'):
        (0.034229933438031365, 0.03480560483849793, 0.035071292502835257),
    ('motor [22]', 'max|theta - pi/3| on [10, 20) s', '±15 %'):
        (0.23761895631723118, 0.24883484182292304, 0.24554239858243343),
    ('motor [22]', 'max|theta - pi/3| on [20, 30] s', '±15 %'):
        (0.11820841328876845, 0.1285281720379655, 0.1257306329743666),
    ('motor [22]', 'max|theta - pi/3| on [24, 30] s', '±15 %'):
        (0.04566836604574681, 0.04785850080604061, 0.04822498525300263),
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
