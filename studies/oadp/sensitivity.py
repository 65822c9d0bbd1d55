"""The measured sensitivity of the OADP default scenario's checked quantities (issue 26): the critic
weights W(200 s) over 18 runs (SEED7, SEEDS), and the report's other quantities over three full runs
(FULL).

The critic learns for 200 s, so a last-bit difference early on grows: with seed 7, one ulp of W(0),
or another libm, sends the run to one of two branches, A (W4(200 s) = 5.012-5.013, W1..W3 about
6.14, -5.15, 6.99) or B (W4 = 4.957-4.968, W1..W3 about 5.4-5.55, -4.88 to -4.94, 7.48-7.58). Our
reading's 4.96 and the earlier dobsim values are branch B; the machine that measured these lands on
A. In every run the s-block W4..W8 is within 1.9 % of W* (the acceptance item, within 5 %).

Each run is oadp.ssp (Gauss-Seidel, 1 ms, A = 10 N m) through ``simulate(..., stop=200.0)`` with one
change: ``W0[i] +1 ulp`` sets ``random_init = 0`` and W(0) = initial_weights(7) with entry i (from 0)
moved one ulp up (the same weights unmoved give the seeded run bit for bit); ``W0 all +-1 ulp``
moves all eight; ``GLIBC_TUNABLES``/``OPENBLAS_CORETYPE`` run the process with glibc's libm without
FMA or OpenBLAS's Sandybridge kernels; ``seed N`` sets ``controller.seed``. W0[6], W0[7] one ulp up
and one ulp down each were not run (time); ``NPY_DISABLE_CPU_FEATURES=X86_V3`` gives seed 7's run
bit for bit.
"""
WHERE = ("issue 26: a 2-core AMD EPYC (x86_64, AVX2, no AVX-512), numpy 2.4.6, scipy 1.17.1, OpenBLAS 0.3.31, "
         "glibc 2.36, Python 3.11.7, at 3a4854f (whose oadp/ac2nn first 200 steps equal this release's bit for bit); "
         "oadp.ssp to 200 s through simulate() per variant")
PERTURBATIONS = ("seed 7 with one W(0) entry or all eight one ulp off, glibc's libm without FMA, OpenBLAS "
                 "Sandybridge kernels; and the seed (the spec fixes 7, the paper leaves it open)")

# W(200 s) per run, as measured (W1..W8)
SEED7 = {
    "seed 7 (this release's default)": (6.143467632592707, -5.145135101266998, 6.994289003802095, 5.013177013901137,
                                        1.9943376863970363, 0.9983813919168025, 2.019033487600946, 2.0042389562420437),
    "W0[0] +1 ulp": (6.143298675254256, -5.14508440627608, 6.99442297139219, 5.013162727962494,
                     1.9943352099101561, 0.9983820510458028, 2.019035263803435, 2.00423748671131),
    "W0[1] +1 ulp": (6.143467632592707, -5.145135101266998, 6.994289003802095, 5.013177013901137,
                     1.9943376863970363, 0.9983813919168025, 2.019033487600946, 2.0042389562420437),
    "W0[2] +1 ulp": (6.143340858940572, -5.145097103457707, 6.994389395230816, 5.013166306214012,
                     1.9943358410887033, 0.998381895811992, 2.0190348260285877, 2.004237918970339),
    "W0[3] +1 ulp": (5.431178418519283, -4.878070949153181, 7.568445632362764, 4.958360005332968,
                     1.9883251538422482, 1.0031830645938808, 2.0319459368287975, 1.9913980709519685),
    "W0[4] +1 ulp": (5.418034585611024, -4.877734990799775, 7.577629687105049, 4.956929941341092,
                     1.987998306936575, 1.0031164433238289, 2.0317273350819582, 1.9916228324881622),
    "W0[5] +1 ulp": (5.51738408940444, -4.892336975131113, 7.505530508035926, 4.965613831525527,
                     1.9897616880557656, 1.0032294600306844, 2.0316932824279905, 1.994331012739951),
    "W0 all +1 ulp": (6.131131997943716, -5.140206387855186, 7.005465917266932, 5.012021656541817,
                      1.9940859517425522, 0.9983895936177997, 2.0191431324444147, 2.0038680730668696),
    "W0 all -1 ulp": (5.552195734038797, -4.909633077667921, 7.4771526058654, 4.968183118802881,
                      1.9896848703947148, 1.0027735655668715, 2.0307783932900834, 1.993401920652704),
    "GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4": (
        5.508280541440358, -4.939116448892861, 7.501927465226313, 4.962286297227196,
        1.9865304990731307, 1.0011643293236534, 2.027925562030913, 1.9869984161404515),
    "OPENBLAS_CORETYPE=Sandybridge": (6.143467632592707, -5.145135101266998, 6.994289003802095, 5.013177013901137,
                                      1.9943376863970363, 0.9983813919168025, 2.019033487600946, 2.0042389562420437),
}
SEEDS = {
    "seed 1": (5.337995098907123, -4.982962644345592, 7.540774696840051, 4.956802940590685,
               1.9882937592786474, 1.0031844032015025, 2.031221726965093, 1.9903569775683878),
    "seed 2": (4.812622298502222, -5.289110286073132, 7.598313290325872, 4.940544193477256,
               1.9861157376319971, 1.0037190620720333, 2.03292602822738, 1.9644179947577718),
    "seed 3": (4.873463310754526, -5.285128767855741, 7.568799098683677, 4.93906657936069,
               1.986682706927219, 1.0037546169682718, 2.030319911687446, 1.9843589071975405),
    "seed 4": (5.010674086862592, -4.835320145486053, 7.84404759049567, 4.9290613654391064,
               1.9830952224711247, 1.0035705513373925, 2.0351860642174917, 1.9683185343599456),
    "seed 5": (6.232242595052775, -4.940725288825385, 7.096422751743477, 5.010517582880558,
               1.9938906141903479, 0.9989572801585834, 2.0214628453272656, 2.0057193663743527),
    "seed 6": (5.271962714902477, -5.419785113260296, 7.278389614707859, 4.965653171461228,
               1.9869333156216369, 0.9999896274806842, 2.0219500314221954, 1.9861408574131094),
    "seed 7": SEED7["seed 7 (this release's default)"],
    "seed 8": (4.689634710921379, -4.831588766165912, 8.022385214401716, 4.905870969148527,
               1.981178825369396, 1.0044261964178787, 2.035620519301934, 1.971005516278914),
}


def ensembles(of):
    """The measured ensembles of a quantity of W(200 s).

    Parameters
    ----------
    of : callable
        W(200 s) (8 numbers) -> the quantity.

    Returns
    -------
    dict
        Ensemble name -> {variant: value}: seed 7 under its perturbations (11 runs), seeds 1-8 (8)
        and all of them (18; seed 7's default run counted once).
    """
    seed7 = {k: of(w) for k, w in SEED7.items()}
    seeds = {k: of(w) for k, w in SEEDS.items()}
    return {"seed 7, one ulp / libm / BLAS": seed7, "seeds 1-8": seeds,
            "all": {**seed7, **{k: v for k, v in seeds.items() if k != "seed 7"}}}


# The report's other checked quantities of the default scenario, from full 300 s runs of this release
# (oadp.ssp, Gauss-Seidel, 1 ms, scored by studies/oadp/reproduce.py's _reduce): the seeded run (branch
# A on the machine above) and two branch-B variants of it
FULL_WHERE = ("issue 26, on the machine above with this release: oadp.ssp to 300 s through simulate() "
              "(the report's own run for seed 7), scored as the report scores it")
FULL_PERTURBATIONS = "seed 7, W0[3] one ulp up, glibc's libm without FMA (branch A, B, B)"
FULL = {
    "seed 7 (branch A)": dict(
        conv_times=(42.295, 80.967, 80.979, 93.714, 106.894, 107.75, 93.79, 110.59),
        max_e1_after=0.002168261901921653, rms_d_tilde=0.017889477291896855, max_d_tilde=0.03410881252438003,
        rms_e1_probing=0.7612897130900713),
    "W0[3] +1 ulp (branch B)": dict(
        conv_times=(45.392, 112.888, 49.933, 160.631, 173.187, 180.181, 161.09, 138.459),
        max_e1_after=0.0021582728907150184, rms_d_tilde=0.017886031807394835, max_d_tilde=0.03409075719844523,
        rms_e1_probing=1.0301472033458345),
    "GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4 (branch B)": dict(
        conv_times=(80.892, 80.913, 80.909, 102.049, 109.161, 180.134, 139.112, 107.746),
        max_e1_after=0.0021639434977585026, rms_d_tilde=0.017887371791448187, max_d_tilde=0.034099316580110894,
        rms_e1_probing=0.7738499021851574),
}


def full_ensemble(of):
    """The 300 s runs' values of a quantity.

    Parameters
    ----------
    of : callable
        A run's record in FULL (conv_times, max_e1_after, rms_d_tilde, max_d_tilde, rms_e1_probing)
        -> the quantity.

    Returns
    -------
    dict
        Ensemble name -> {variant: value}.
    """
    return {"seed 7, one ulp / libm (300 s)": {k: of(r) for k, r in FULL.items()}}
