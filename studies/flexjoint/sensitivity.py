"""The measured sensitivity of the flexible-joint study's checks (issue 26): every numeric check of --quick and
of the full study's runs shared with it, under one ulp of the plant's start state, another libm and OpenBLAS's
Sandybridge kernels (numpy's X86_V3 loops differ from libm only in np.tanh, which these systems do not call:
tests/test_reference.py). These systems have no learning loop and no noise source: each checked quantity moves
by 5e-10 relative or less (the largest: small residuals and total variations of u next to their inputs), far
inside every tolerance, so every verdict is the same on every run measured; no check is sensitive.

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
PERTURBATIONS = ("every plant start state one ulp up, glibc's libm without FMA, OpenBLAS Sandybridge kernels")
TEXT = ("How far each checked quantity moves under perturbations that leave the run's meaning unchanged "
    "(every plant start state one ulp up, glibc's libm without FMA, OpenBLAS Sandybridge kernels), "
    "measured in issue 26 and stored in studies/flexjoint/sensitivity.py; the table gives each check's "
    "ensemble and how many of its values the check's tolerance holds. Largest relative change, --quick "
    '(128 checks): one ulp of the start states 1.1e-10, libm without FMA 3.4e-12, OpenBLAS Sandybridge '
    '4.4e-10; full study (43 checks, from the runs it shares with --quick): one ulp of the start states '
    '9.9e-11, libm without FMA 3.4e-12, OpenBLAS Sandybridge 1.8e-10. No learning loop and no noise '
    'source (nothing to seed): each quantity moves by 5e-10 relative or less, far inside its tolerance, '
    "and every verdict holds on every run measured. The c3/c5 runs at the full study's 1e-4 s step were "
    "not measured (time); their systems are the same as --quick's at a smaller step.")
# the runs, in the order of each record's values (None: not run)
VARIANTS = ('this release', 'initial states +1 ulp', 'GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4', 'OPENBLAS_CORETYPE=Sandybridge', 'NPY_DISABLE_CPU_FEATURES=X86_V3')
SEED_VARIANTS = ("seed 1 (the study's)", 'seed 2', 'seed 3')
# checks whose verdict the measured spread can flip (reported as sensitive, with the ensemble's verdict)
SENSITIVE = ()

# (scenario, quantity, tolerance) -> the check's reference and its measured value per VARIANTS;
# QUICK: the --quick study's checks, FULL: the full study's from the runs it shares with --quick
QUICK = {
    ('Delta = +0.1', 'sigma(0)', '±10 %'):
        dict(reference=62.5, values=(62.5, 62.50000000000003, 62.5, 62.5, None)),
    ('Delta = +0.1', 'max|x1|', '±10 %'):
        dict(reference=0.00014, values=(0.0001358670948981698, 0.00013586709489816514, 0.0001358670948981698, 0.00013586709489815448, None)),
    ('Delta = +0.1', 'settle [s]', '±0.03'):
        dict(reference=2.84, values=(2.842, 2.842, 2.842, 2.842, None)),
    ('Delta = +0.1', 'max|sigma*|', '±10 %'):
        dict(reference=0.0028, values=(0.0027863534310113456, 0.0027863534310119563, 0.0027863534310113456, 0.0027863534310100966, None)),
    ('Delta = +0.1', 'max|u|', '±10 %'):
        dict(reference=0.6, values=(0.5711911273351565, 0.5711911273349971, 0.5711911273351565, 0.5711911273355241, None)),
    ('Delta = +0.1', 'DO max err d2', '±15 %'):
        dict(reference=1.4e-06, values=(1.4192077894704253e-06, 1.4192077894704253e-06, 1.4192077894704253e-06, 1.4192077894565475e-06, None)),
    ('Delta = +0.1', 'DO max err d4', '×÷2'):
        dict(reference=1.9e-06, values=(1.0346889664641923e-06, 1.0346889664607228e-06, 1.0346889664676617e-06, 1.0346889664607228e-06, None)),
    ('Delta = +0.1', 'peak|sigma*|', '±30 %'):
        dict(reference=2000.0, values=(2060.743622807335, 2060.7436228073366, 2060.743622807335, 2060.7436228073348, None)),
    ('Delta = -0.1', 'sigma(0)', '±10 %'):
        dict(reference=62.5, values=(62.5, 62.50000000000003, 62.5, 62.5, None)),
    ('Delta = -0.1', 'max|x1|', '±10 %'):
        dict(reference=0.00029, values=(0.00028551852151786574, 0.00028551852151785295, 0.00028551852151784737, 0.00028551852151783945, None)),
    ('Delta = -0.1', 'settle [s]', '±0.03'):
        dict(reference=3.03, values=(3.028, 3.028, 3.028, 3.028, None)),
    ('Delta = -0.1', 'max|sigma*|', '±10 %'):
        dict(reference=0.0068, values=(0.006794321402793807, 0.006794321402792919, 0.0067943214027920305, 0.006794321402792808, None)),
    ('Delta = 0', 'sigma(0)', '±10 %'):
        dict(reference=62.5, values=(62.5, 62.50000000000003, 62.5, 62.5, None)),
    ('Delta = 0', 'max|x1|', '±10 %'):
        dict(reference=0.0002, values=(0.00019997537397878497, 0.00019997537397877137, 0.00019997537397878497, 0.0001999753739787631, None)),
    ('full cancel, Delta=+0.1', 'max|x1|', '±30 %'):
        dict(reference=5.6e-07, values=(5.512078248697721e-07, 5.512078248694474e-07, 5.512078248697721e-07, 5.512078248691384e-07, None)),
    ('full cancel, Delta=+0.1', 'settle [s]', '±0.03'):
        dict(reference=1.8, values=(1.802, 1.802, 1.802, 1.802, None)),
    ('full cancel, Delta=+0.1', 'max|sigma*|', '±30 %'):
        dict(reference=1.1e-06, values=(1.3540974825726096e-06, 1.3540974825684896e-06, 1.3540974825726096e-06, 1.3540974825610086e-06, None)),
    ('2nd, poles 50 50', 'RMS err d2', '±15 %'):
        dict(reference=0.0029, values=(0.0028534561561673224, 0.0028534561561677774, 0.0028534561561673224, 0.0028534561561673866, None)),
    ('2nd, poles 50 50', 'RMS err d4', '±15 %'):
        dict(reference=0.0019, values=(0.0018775022253015318, 0.0018775022252895083, 0.0018775022253015318, 0.0018775022252944945, None)),
    ('3rd, poles 50 50 50', 'RMS err d2', '±15 %'):
        dict(reference=5.6e-05, values=(5.568054810196947e-05, 5.568054810198588e-05, 5.568054810196947e-05, 5.568054810218942e-05, None)),
    ('3rd, poles 50 50 50', 'RMS err d4', '±15 %'):
        dict(reference=0.0002, values=(0.00020456415828944418, 0.00020456415830965322, 0.00020456415828944418, 0.00020456415825180263, None)),
    ('2nd, poles 100 100', 'RMS err d2', '±15 %'):
        dict(reference=0.00069, values=(0.0006940966193570842, 0.000694096619356983, 0.0006940966193570842, 0.0006940966193574871, None)),
    ('2nd, poles 100 100', 'RMS err d4', '±15 %'):
        dict(reference=0.00039, values=(0.0003889136874152601, 0.0003889136874253176, 0.0003889136874152601, 0.0003889136873531983, None)),
    ('3rd, poles 100x3', 'RMS err d2', '±15 %'):
        dict(reference=6.9e-06, values=(6.633791538198559e-06, 6.6337915385505235e-06, 6.633791538198559e-06, 6.633791538560782e-06, None)),
    ('3rd, poles 100x3', 'RMS err d4', '±15 %'):
        dict(reference=9.9e-05, values=(0.00010081647033309401, 0.00010081647032601334, 0.000100816470333094, 0.00010081647033321217, None)),
    ('paper (100, 20)', 'RMS err d2', '±15 %'):
        dict(reference=0.029, values=(0.029498627472693936, 0.02949862747269387, 0.029498627472693936, 0.02949862747269357, None)),
    ('paper (100, 20)', 'RMS err d4', '±15 %'):
        dict(reference=0.018, values=(0.017632159364290887, 0.01763215936428779, 0.017632159364290887, 0.017632159364261314, None)),
    ('paper (100, 20)', 'max|x1|', '±10 %'):
        dict(reference=0.013, values=(0.013391223520737463, 0.013391223520737306, 0.013391223520737463, 0.0133912235207368, None)),
    ('paper (100, 1875)', 'RMS err d2', '±15 %'):
        dict(reference=0.0037, values=(0.003738630368304865, 0.003738630368304837, 0.003738630368304865, 0.003738630368303882, None)),
    ('paper (100, 1875)', 'RMS err d4', '±15 %'):
        dict(reference=0.0028, values=(0.0027602079682736524, 0.00276020796830026, 0.0027602079682736524, 0.0027602079681713783, None)),
    ('paper (100, 1875)', 'max|x1|', '±10 %'):
        dict(reference=6.6e-05, values=(6.587222441409365e-05, 6.587222441409483e-05, 6.587222441409365e-05, 6.587222441409597e-05, None)),
    ('k_l = 10', 'max|x1|', '±10 %'):
        dict(reference=0.011, values=(0.010553905021505147, 0.010553905021505307, 0.010553905021505147, 0.010553905021505208, None)),
    ('k_l = 10', 'settle [s]', '±0.03'):
        dict(reference=5.07, values=(5.072, 5.072, 5.072, 5.072, None)),
    ('k_l = 10', 'max|sigma*|', '±10 %'):
        dict(reference=0.79, values=(0.7925697001821587, 0.7925697001821622, 0.7925697001821587, 0.7925697001821764, None)),
    ('k_l = 10', 'TV(u)/s', '±10 %'):
        dict(reference=0.63, values=(0.6297851780710952, 0.6297851780709172, 0.6297851780710952, 0.6297851780713963, None)),
    ('k_l = 50', 'max|x1|', '±10 %'):
        dict(reference=0.00014, values=(0.0001358670948981698, 0.00013586709489816514, 0.0001358670948981698, 0.00013586709489815448, None)),
    ('k_l = 50', 'settle [s]', '±0.03'):
        dict(reference=2.84, values=(2.842, 2.842, 2.842, 2.842, None)),
    ('k_l = 50', 'max|sigma*|', '±10 %'):
        dict(reference=0.0028, values=(0.0027863534310113456, 0.0027863534310119563, 0.0027863534310113456, 0.0027863534310100966, None)),
    ('k_l = 50', 'TV(u)/s', '±10 %'):
        dict(reference=0.35, values=(0.3454093208209619, 0.34540932082092995, 0.3454093208209619, 0.3454093208210356, None)),
    ('k_l = 200', 'max|x1|', '±10 %'):
        dict(reference=6.8e-06, values=(6.770352186631521e-06, 6.7703521866327925e-06, 6.770352186631521e-06, 6.7703521866316075e-06, None)),
    ('k_l = 200', 'settle [s]', '±0.03'):
        dict(reference=2.13, values=(2.133, 2.133, 2.133, 2.133, None)),
    ('k_l = 200', 'max|sigma*|', '±10 %'):
        dict(reference=7.9e-05, values=(7.879294974128411e-05, 7.879294974130493e-05, 7.879294974128411e-05, 7.87929497413535e-05, None)),
    ('k_l = 200', 'TV(u)/s', '±10 %'):
        dict(reference=0.32, values=(0.3203251389131615, 0.3203251389131605, 0.3203251389131615, 0.3203251389131533, None)),
    ('k_l = 1000', 'max|x1|', '±10 %'):
        dict(reference=9.1e-07, values=(9.111778553355778e-07, 9.111778553356106e-07, 9.111778553355778e-07, 9.11177855333712e-07, None)),
    ('k_l = 1000', 'settle [s]', '±0.03'):
        dict(reference=1.89, values=(1.8860000000000001, 1.8860000000000001, 1.8860000000000001, 1.8860000000000001, None)),
    ('k_l = 1000', 'max|sigma*|', '±10 %'):
        dict(reference=3.2e-06, values=(3.2524581135219355e-06, 3.2524581135303923e-06, 3.2524581135219355e-06, 3.2524581135182493e-06, None)),
    ('k_l = 1000', 'TV(u)/s', '±10 %'):
        dict(reference=0.32, values=(0.3187997209271004, 0.3187997209270968, 0.3187997209271004, 0.3187997209270991, None)),
    ('k_s = 0', 'max|x1|', '±10 %'):
        dict(reference=0.00046, values=(0.0004634951664943221, 0.0004634951664943392, 0.0004634951664943221, 0.0004634951664943152, None)),
    ('k_s = 0', 'settle [s]', '±0.03'):
        dict(reference=2.89, values=(2.8930000000000002, 2.8930000000000002, 2.8930000000000002, 2.8930000000000002, None)),
    ('k_s = 0', 'max|sigma*|', '±10 %'):
        dict(reference=0.02, values=(0.020373343516740323, 0.020373343516740656, 0.020373343516740323, 0.02037334351673666, None)),
    ('k_s = 0', 'TV(u)/s (0.32-0.36)', '±10 %'):
        dict(reference=0.34, values=(0.35760418415519124, 0.357604184155213, 0.3576041841551912, 0.35760418415526746, None)),
    ('k_s = 5', 'max|x1|', '±10 %'):
        dict(reference=0.00014, values=(0.0001358670948981698, 0.00013586709489816514, 0.0001358670948981698, 0.00013586709489815448, None)),
    ('k_s = 5', 'settle [s]', '±0.03'):
        dict(reference=2.84, values=(2.842, 2.842, 2.842, 2.842, None)),
    ('k_s = 5', 'max|sigma*|', '±10 %'):
        dict(reference=0.0028, values=(0.0027863534310113456, 0.0027863534310119563, 0.0027863534310113456, 0.0027863534310100966, None)),
    ('k_s = 5', 'TV(u)/s (0.32-0.36)', '±10 %'):
        dict(reference=0.34, values=(0.3454093208209619, 0.34540932082092995, 0.3454093208209619, 0.3454093208210356, None)),
    ('k_s = 50', 'max|x1|', '±10 %'):
        dict(reference=5.9e-06, values=(5.8810256856038845e-06, 5.881025685603165e-06, 5.8810256856038845e-06, 5.881025685601369e-06, None)),
    ('k_s = 50', 'settle [s]', '±0.03'):
        dict(reference=2.51, values=(2.507, 2.507, 2.507, 2.507, None)),
    ('k_s = 50', 'max|sigma*|', '±10 %'):
        dict(reference=2.2e-05, values=(2.1911538677922002e-05, 2.1911538677894246e-05, 2.1911538677922002e-05, 2.1911538677904655e-05, None)),
    ('k_s = 50', 'TV(u)/s (0.32-0.36)', '±10 %'):
        dict(reference=0.34, values=(0.3206955126055694, 0.3206955126055805, 0.3206955126055694, 0.32069551260557294, None)),
    ('k_s = 500', 'max|x1|', '±10 %'):
        dict(reference=3.8e-07, values=(3.840011428537853e-07, 3.8400114285428017e-07, 3.840011428537853e-07, 3.840011428544877e-07, None)),
    ('k_s = 500', 'settle [s]', '±0.03'):
        dict(reference=1.81, values=(1.8129000000000002, 1.8129000000000002, 1.8129000000000002, 1.8129000000000002, None)),
    ('k_s = 500', 'max|sigma*|', '±10 %'):
        dict(reference=1.6e-07, values=(1.5650080479859784e-07, 1.5650080479686312e-07, 1.5650080479859784e-07, 1.565008048010915e-07, None)),
    ('k_s = 500', 'TV(u)/s (0.32-0.36)', '±10 %'):
        dict(reference=0.34, values=(0.3186185365511554, 0.31861853655116334, 0.31861853655115535, 0.318618536551147, None)),
    ('poles = 2', 'max|x1|', '±10 %'):
        dict(reference=0.039, values=(0.03928417036044876, 0.039284170360448754, 0.03928417036044876, 0.039284170360439255, None)),
    ('poles = 2', 'settle [s]', '±0.03'):
        dict(reference=7.4, values=(7.4030000000000005, 7.4030000000000005, 7.4030000000000005, 7.4030000000000005, None)),
    ('poles = 2', 'peak|sigma*|', '±10 %'):
        dict(reference=1700.0, values=(1717.0508588963733, 1717.0508588963728, 1717.0508588963733, 1717.0508588963733, None)),
    ('poles = 5', 'max|x1|', '±10 %'):
        dict(reference=0.00014, values=(0.0001358670948981698, 0.00013586709489816514, 0.0001358670948981698, 0.00013586709489815448, None)),
    ('poles = 5', 'settle [s]', '±0.03'):
        dict(reference=2.84, values=(2.842, 2.842, 2.842, 2.842, None)),
    ('poles = 5', 'peak|sigma*|', '±10 %'):
        dict(reference=2000.0, values=(2060.743622807335, 2060.7436228073366, 2060.743622807335, 2060.7436228073348, None)),
    ('poles = 10', 'max|x1|', '×÷10'):
        dict(reference=5.9e-10, values=(7.488849829605126e-10, 7.488849829605124e-10, 7.488849829605125e-10, 7.488849829605106e-10, None)),
    ('poles = 10', 'settle [s]', '±0.03'):
        dict(reference=1.44, values=(1.445, 1.445, 1.445, 1.445, None)),
    ('poles = 10', 'peak|sigma*|', '±10 %'):
        dict(reference=2600.0, values=(2658.538549451264, 2658.5385494512634, 2658.538549451264, 2658.538549451264, None)),
    ('poles = 20', 'max|x1|', '×÷10'):
        dict(reference=1.8e-11, values=(9.513399663468662e-11, 9.513399663468651e-11, 9.51339966346866e-11, 9.513399663468643e-11, None)),
    ('poles = 20', 'settle [s]', '±0.03'):
        dict(reference=1.0, values=(0.997, 0.997, 0.997, 0.997, None)),
    ('poles = 20', 'peak|sigma*|', '±10 %'):
        dict(reference=3900.0, values=(3936.2414206507992, 3936.241420650801, 3936.2414206507992, 3936.2414206507992, None)),
    ('alpha = 1', 'max|x1|', '±10 %'):
        dict(reference=0.011, values=(0.010847842589139192, 0.010847842589139126, 0.010847842589139086, 0.010847842589138937, None)),
    ('alpha = 1', 'settle [s]', '±0.03'):
        dict(reference=5.08, values=(5.078, 5.078, 5.078, 5.078, None)),
    ('alpha = 1', 'max|sigma*|', '±10 %'):
        dict(reference=0.25, values=(0.24484189775910886, 0.2448418977589914, 0.2448418977590982, 0.24484189775904136, None)),
    ('alpha = 1', 'TV(u)/s', '±10 %'):
        dict(reference=0.76, values=(0.758512852113107, 0.7585128521124146, 0.7585128521114488, 0.7585128521122673, None)),
    ('alpha = 5', 'max|x1|', '±10 %'):
        dict(reference=0.00014, values=(0.0001358670948981698, 0.00013586709489816514, 0.0001358670948981698, 0.00013586709489815448, None)),
    ('alpha = 5', 'settle [s]', '±0.03'):
        dict(reference=2.84, values=(2.842, 2.842, 2.842, 2.842, None)),
    ('alpha = 5', 'max|sigma*|', '±10 %'):
        dict(reference=0.0028, values=(0.0027863534310113456, 0.0027863534310119563, 0.0027863534310113456, 0.0027863534310100966, None)),
    ('alpha = 5', 'TV(u)/s', '±10 %'):
        dict(reference=0.35, values=(0.3454093208209619, 0.34540932082092995, 0.3454093208209619, 0.3454093208210356, None)),
    ('alpha = 20', 'max|x1|', '±10 %'):
        dict(reference=7.7e-05, values=(7.705087988605389e-05, 7.705087988605229e-05, 7.705087988605389e-05, 7.705087988605008e-05, None)),
    ('alpha = 20', 'settle [s]', '±0.03'):
        dict(reference=2.58, values=(2.582, 2.582, 2.582, 2.582, None)),
    ('alpha = 20', 'max|sigma*|', '±10 %'):
        dict(reference=0.0016, values=(0.0015810452978627793, 0.0015810452978622797, 0.0015810452978627793, 0.0015810452978628348, None)),
    ('alpha = 20', 'TV(u)/s', '±10 %'):
        dict(reference=0.33, values=(0.33367889158222147, 0.33367889158224606, 0.33367889158222147, 0.3336788915822063, None)),
    ('alpha = 100', 'max|x1|', '±10 %'):
        dict(reference=0.0001, values=(9.997000805425101e-05, 9.997000805425111e-05, 9.997000805425101e-05, 9.997000805425067e-05, None)),
    ('alpha = 100', 'settle [s]', '±0.03'):
        dict(reference=0.24, values=(0.241, 0.241, 0.241, 0.241, None)),
    ('alpha = 100', 'max|sigma*|', '±10 %'):
        dict(reference=0.0014, values=(0.0013733237010016691, 0.0013733237010012944, 0.0013733237010016691, 0.0013733237010009613, None)),
    ('alpha = 100', 'TV(u)/s', '±10 %'):
        dict(reference=0.33, values=(0.3316771342715185, 0.331677134271539, 0.3316771342715185, 0.331677134271544, None)),
    ('eps = 0.005', 'max|x1|', '±10 %'):
        dict(reference=6.3e-05, values=(6.301699504431495e-05, 6.301699504430217e-05, 6.301699504431495e-05, 6.30169950443053e-05, None)),
    ('eps = 0.05', 'max|x1|', '±10 %'):
        dict(reference=0.00014, values=(0.0001358670948981698, 0.00013586709489816514, 0.0001358670948981698, 0.00013586709489815448, None)),
    ('eps = 0.5', 'max|x1|', '±10 %'):
        dict(reference=0.00033, values=(0.00032869100569008283, 0.00032869100569006895, 0.00032869100569008283, 0.0003286910056900594, None)),
    ('exact, k_l = 50', 'max|x1|', '±10 %'):
        dict(reference=0.00014, values=(0.00013583188491404666, 0.0001358318849140606, 0.00013583188491404666, 0.00013583188491404576, None)),
    ('exact, k_l = 50', 'settle [s]', '±0.03'):
        dict(reference=2.84, values=(2.842, 2.842, 2.842, 2.842, None)),
    ('exact, k_l = 500', 'max|x1|', '±10 %'):
        dict(reference=1.8e-06, values=(1.7785782556635612e-06, 1.778578255663656e-06, 1.7785782556635612e-06, 1.7785782556637992e-06, None)),
    ('exact, k_l = 500', 'settle [s]', '±0.03'):
        dict(reference=1.95, values=(1.952, 1.952, 1.952, 1.952, None)),
    ('base', 'max|x1|', '±10 %'):
        dict(reference=0.0056, values=(0.0056376917049421015, 0.005637691704942103, 0.0056376917049421015, 0.005637691704942107, None)),
    ('base', 'settle [s]', '±0.03'):
        dict(reference=2.42, values=(2.418, 2.418, 2.418, 2.418, None)),
    ('base', 'max|sigma*|', '±10 %'):
        dict(reference=0.0013, values=(0.0013089570227258016, 0.001308957022725826, 0.0013089570227258016, 0.0013089570227258155, None)),
    ('base', 'peak|u|', '±10 %'):
        dict(reference=2.97, values=(3.262794065820819, 3.2627940658208217, 3.262794065820819, 3.262794065820819, None)),
    ('base', 'TV(u)/s', '±10 %'):
        dict(reference=0.4, values=(0.39610001927234034, 0.39610001927235594, 0.39610001927234034, 0.3961000192723595, None)),
    ('base', 'DO max err d1', '±15 %'):
        dict(reference=0.008, values=(0.00805234461094833, 0.008052344610948385, 0.00805234461094833, 0.008052344610948316, None)),
    ('without adaptation', 'max|x1|', '±10 %'):
        dict(reference=0.0056376917049421015, values=(0.005637692739537488, 0.005637692739537493, 0.005637692739537488, 0.005637692739537489, None)),
    ('without adaptation', 'settle [s]', '±0.03'):
        dict(reference=2.418, values=(2.418, 2.418, 2.418, 2.418, None)),
    ('without adaptation', 'max|sigma*|', '±10 %'):
        dict(reference=0.0013089570227258016, values=(0.0013090533980432643, 0.0013090533980433024, 0.0013090533980432643, 0.001309053398043306, None)),
    ('without adaptation', 'peak|u|', '±10 %'):
        dict(reference=3.262794065820819, values=(3.2627939522194778, 3.2627939522194804, 3.2627939522194778, 3.2627939522194778, None)),
    ('without adaptation', 'TV(u)/s', '±10 %'):
        dict(reference=0.39610001927234034, values=(0.3960877645165062, 0.3960877645164751, 0.3960877645165062, 0.3960877645164697, None)),
    ('cos x2 known', 'max|x1|', '±10 %'):
        dict(reference=0.0055, values=(0.005537673938785874, 0.005537673938785875, 0.005537673938785874, 0.00553767393878587, None)),
    ('cos x2 known', 'max|sigma*|', '±10 %'):
        dict(reference=0.00093, values=(0.0009338054961597958, 0.0009338054961597845, 0.0009338054961597958, 0.0009338054961597958, None)),
    ('k1 = 100', 'max|x1|', '±10 %'):
        dict(reference=0.0056, values=(0.005546512224957556, 0.0055465122249575395, 0.005546512224957556, 0.0055465122249575526, None)),
    ('k1 = 100', 'max|sigma*|', '±10 %'):
        dict(reference=0.00013, values=(0.00013284456135110277, 0.0001328445613510993, 0.00013284456135110277, 0.0001328445613510889, None)),
    ('k1 = 100', 'peak|u|', '±10 %'):
        dict(reference=3.19, values=(3.296191901264649, 3.2961919012646517, 3.296191901264649, 3.296191901264649, None)),
    ('k1 = 100', 'TV(u)/s', '±10 %'):
        dict(reference=0.41, values=(0.4102879745015492, 0.41028797450144294, 0.41028797450140037, 0.4102879745016096, None)),
    ('c1 = 100', 'max|x1|', '±10 %'):
        dict(reference=0.005, values=(0.005039519297123448, 0.005039519297123449, 0.005039519297123448, 0.0050395192971234475, None)),
    ('c1 = 100', 'settle [s]', '±0.03'):
        dict(reference=2.31, values=(2.3135, 2.3135, 2.3135, 2.3135, None)),
    ('c1 = 100', 'peak|u|', '±10 %'):
        dict(reference=11.1, values=(11.301061856598833, 11.301061856598855, 11.301061856598833, 11.301061856598833, None)),
    ('c1 = 100', 'TV(u)/s', '±10 %'):
        dict(reference=3.2, values=(3.153666217672754, 3.1536662176727477, 3.1536662176727637, 3.1536662176727086, None)),
    ('c1 = 1000', 'max|x1|', '±10 %'):
        dict(reference=0.005, values=(0.004984775943669277, 0.004984775943669278, 0.004984775943669277, 0.004984775943669276, None)),
    ('c1 = 1000', 'settle [s]', '±0.03'):
        dict(reference=2.3, values=(2.3035, 2.3035, 2.3035, 2.3035, None)),
    ('c1 = 1000', 'peak|u|', '±10 %'):
        dict(reference=100, values=(100.0, 100.00000000000024, 100.0, 100.0, None)),
    ('c1 = 1000', 'TV(u)/s', '±10 %'):
        dict(reference=3.6, values=(3.686839871609423, 3.6868398716093376, 3.6868398716094193, 3.6868398716091106, None)),
    ('alpha = 10', 'max|x1|', '±10 %'):
        dict(reference=0.0001, values=(9.993530327386564e-05, 9.993530327386511e-05, 9.993530327386564e-05, 9.993530327386481e-05, None)),
    ('alpha = 10', 'settle [s]', '±0.03'):
        dict(reference=0.39, values=(0.391, 0.391, 0.391, 0.391, None)),
    ('alpha = 10', 'TV(u)/s', '±30 %'):
        dict(reference=1.5e-05, values=(1.4461394390113164e-05, 1.4461394388558852e-05, 1.4461394390113164e-05, 1.4461394390937901e-05, None)),
    ('alpha = 100', 'peak|u|', '±10 %'):
        dict(reference=100, values=(100.0, 100.00000000000004, 100.0, 100.0, None)),
    ('alpha = 100', 'TV(u)/s', '±30 %'):
        dict(reference=7e-06, values=(7.055134548858025e-06, 7.055134549365556e-06, 7.055134548858025e-06, 7.055134551934929e-06, None)),
}

FULL = {
    ('Delta = +0.1', 'sigma(0)', '±10 %'):
        dict(reference=62.5, values=(62.5, 62.50000000000003, 62.5, 62.5, None)),
    ('Delta = +0.1', 'max|x1|', '±10 %'):
        dict(reference=0.00014, values=(0.0001358670948981698, 0.00013586709489816514, 0.0001358670948981698, 0.00013586709489815448, None)),
    ('Delta = +0.1', 'settle [s]', '±0.03'):
        dict(reference=2.84, values=(2.842, 2.842, 2.842, 2.842, None)),
    ('Delta = +0.1', 'max|sigma*|', '±10 %'):
        dict(reference=0.0028, values=(0.0027863534310113456, 0.0027863534310119563, 0.0027863534310113456, 0.0027863534310100966, None)),
    ('Delta = +0.1', 'max|u|', '±10 %'):
        dict(reference=0.6, values=(0.5711911273351565, 0.5711911273349971, 0.5711911273351565, 0.5711911273355241, None)),
    ('Delta = +0.1', 'DO max err d2', '±15 %'):
        dict(reference=1.4e-06, values=(1.4192077894704253e-06, 1.4192077894704253e-06, 1.4192077894704253e-06, 1.4192077894565475e-06, None)),
    ('Delta = +0.1', 'DO max err d4', '×÷2'):
        dict(reference=1.9e-06, values=(1.0346889664641923e-06, 1.0346889664607228e-06, 1.0346889664676617e-06, 1.0346889664607228e-06, None)),
    ('Delta = +0.1', 'peak|sigma*|', '±30 %'):
        dict(reference=2000.0, values=(2060.743622807335, 2060.7436228073366, 2060.743622807335, 2060.7436228073348, None)),
    ('Delta = -0.1', 'sigma(0)', '±10 %'):
        dict(reference=62.5, values=(62.5, 62.50000000000003, 62.5, 62.5, None)),
    ('Delta = -0.1', 'max|x1|', '±10 %'):
        dict(reference=0.00029, values=(0.00028551852151786574, 0.00028551852151785295, 0.00028551852151784737, 0.00028551852151783945, None)),
    ('Delta = -0.1', 'settle [s]', '±0.03'):
        dict(reference=3.03, values=(3.028, 3.028, 3.028, 3.028, None)),
    ('Delta = -0.1', 'max|sigma*|', '±10 %'):
        dict(reference=0.0068, values=(0.006794321402793807, 0.006794321402792919, 0.0067943214027920305, 0.006794321402792808, None)),
    ('Delta = 0', 'sigma(0)', '±10 %'):
        dict(reference=62.5, values=(62.5, 62.50000000000003, 62.5, 62.5, None)),
    ('Delta = 0', 'max|x1|', '±10 %'):
        dict(reference=0.0002, values=(0.00019997537397878497, 0.00019997537397877137, 0.00019997537397878497, 0.0001999753739787631, None)),
    ('full cancel, Delta=+0.1', 'max|x1|', '±30 %'):
        dict(reference=5.6e-07, values=(5.512078248697721e-07, 5.512078248694474e-07, 5.512078248697721e-07, 5.512078248691384e-07, None)),
    ('full cancel, Delta=+0.1', 'settle [s]', '±0.03'):
        dict(reference=1.8, values=(1.802, 1.802, 1.802, 1.802, None)),
    ('full cancel, Delta=+0.1', 'max|sigma*|', '±30 %'):
        dict(reference=1.1e-06, values=(1.3540974825726096e-06, 1.3540974825684896e-06, 1.3540974825726096e-06, 1.3540974825610086e-06, None)),
    ('2nd, poles 50 50', 'RMS err d2', '±15 %'):
        dict(reference=0.0029, values=(0.0028534561561673224, 0.0028534561561677774, 0.0028534561561673224, 0.0028534561561673866, None)),
    ('2nd, poles 50 50', 'RMS err d4', '±15 %'):
        dict(reference=0.0019, values=(0.0018775022253015318, 0.0018775022252895083, 0.0018775022253015318, 0.0018775022252944945, None)),
    ('3rd, poles 50 50 50', 'RMS err d2', '±15 %'):
        dict(reference=5.6e-05, values=(5.568054810196947e-05, 5.568054810198588e-05, 5.568054810196947e-05, 5.568054810218942e-05, None)),
    ('3rd, poles 50 50 50', 'RMS err d4', '±15 %'):
        dict(reference=0.0002, values=(0.00020456415828944418, 0.00020456415830965322, 0.00020456415828944418, 0.00020456415825180263, None)),
    ('2nd, poles 100 100', 'RMS err d2', '±15 %'):
        dict(reference=0.00069, values=(0.0006940966193570842, 0.000694096619356983, 0.0006940966193570842, 0.0006940966193574871, None)),
    ('2nd, poles 100 100', 'RMS err d4', '±15 %'):
        dict(reference=0.00039, values=(0.0003889136874152601, 0.0003889136874253176, 0.0003889136874152601, 0.0003889136873531983, None)),
    ('3rd, poles 100x3', 'RMS err d2', '±15 %'):
        dict(reference=6.9e-06, values=(6.633791538198559e-06, 6.6337915385505235e-06, 6.633791538198559e-06, 6.633791538560782e-06, None)),
    ('3rd, poles 100x3', 'RMS err d4', '±15 %'):
        dict(reference=9.9e-05, values=(0.00010081647033309401, 0.00010081647032601334, 0.000100816470333094, 0.00010081647033321217, None)),
    ('paper (100, 20)', 'RMS err d2', '±15 %'):
        dict(reference=0.029, values=(0.029498627472693936, 0.02949862747269387, 0.029498627472693936, 0.02949862747269357, None)),
    ('paper (100, 20)', 'RMS err d4', '±15 %'):
        dict(reference=0.018, values=(0.017632159364290887, 0.01763215936428779, 0.017632159364290887, 0.017632159364261314, None)),
    ('paper (100, 20)', 'max|x1|', '±10 %'):
        dict(reference=0.013, values=(0.013391223520737463, 0.013391223520737306, 0.013391223520737463, 0.0133912235207368, None)),
    ('paper (100, 1875)', 'RMS err d2', '±15 %'):
        dict(reference=0.0037, values=(0.003738630368304865, 0.003738630368304837, 0.003738630368304865, 0.003738630368303882, None)),
    ('paper (100, 1875)', 'RMS err d4', '±15 %'):
        dict(reference=0.0028, values=(0.0027602079682736524, 0.00276020796830026, 0.0027602079682736524, 0.0027602079681713783, None)),
    ('paper (100, 1875)', 'max|x1|', '±10 %'):
        dict(reference=6.6e-05, values=(6.587222441409365e-05, 6.587222441409483e-05, 6.587222441409365e-05, 6.587222441409597e-05, None)),
    ('k_s = 500', 'max|x1|', '±10 %'):
        dict(reference=3.8e-07, values=(3.840011428537853e-07, 3.8400114285428017e-07, 3.840011428537853e-07, 3.840011428544877e-07, None)),
    ('k_s = 500', 'settle [s]', '±0.03'):
        dict(reference=1.81, values=(1.8129000000000002, 1.8129000000000002, 1.8129000000000002, 1.8129000000000002, None)),
    ('k_s = 500', 'max|sigma*|', '±10 %'):
        dict(reference=1.6e-07, values=(1.5650080479859784e-07, 1.5650080479686312e-07, 1.5650080479859784e-07, 1.565008048010915e-07, None)),
    ('k_s = 500', 'TV(u)/s (0.32-0.36)', '±10 %'):
        dict(reference=0.34, values=(0.3186185365511554, 0.31861853655116334, 0.31861853655115535, 0.318618536551147, None)),
    ('exact, k_l = 50', 'max|x1|', '±10 %'):
        dict(reference=0.00014, values=(0.00013583188491404666, 0.0001358318849140606, 0.00013583188491404666, 0.00013583188491404576, None)),
    ('exact, k_l = 50', 'settle [s]', '±0.03'):
        dict(reference=2.84, values=(2.842, 2.842, 2.842, 2.842, None)),
    ('exact, k_l = 500', 'max|x1|', '±10 %'):
        dict(reference=1.8e-06, values=(1.7785782556635612e-06, 1.778578255663656e-06, 1.7785782556635612e-06, 1.7785782556637992e-06, None)),
    ('exact, k_l = 500', 'settle [s]', '±0.03'):
        dict(reference=1.95, values=(1.952, 1.952, 1.952, 1.952, None)),
    ('k1 = 100', 'max|x1|', '±10 %'):
        dict(reference=0.0056, values=(0.005546512224957556, 0.0055465122249575395, 0.005546512224957556, 0.0055465122249575526, None)),
    ('k1 = 100', 'max|sigma*|', '±10 %'):
        dict(reference=0.00013, values=(0.00013284456135110277, 0.0001328445613510993, 0.00013284456135110277, 0.0001328445613510889, None)),
    ('k1 = 100', 'peak|u|', '±10 %'):
        dict(reference=3.19, values=(3.296191901264649, 3.2961919012646517, 3.296191901264649, 3.296191901264649, None)),
    ('k1 = 100', 'TV(u)/s', '±10 %'):
        dict(reference=0.41, values=(0.4102879745015492, 0.41028797450144294, 0.41028797450140037, 0.4102879745016096, None)),
}

QUICK_SEEDS = {
}

FULL_SEEDS = {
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
