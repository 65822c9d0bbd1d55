"""Liu 2024 S1 and motor loops two ways (run on demand):

1. dobsim's Gauss-Seidel master on build/ssp/liu2024/{s1,motor_liu}.ssp (6 and 17 FMUs),
2. the same classes (plants.continuum_arm, plants.stepper_motor, controllers.liu2024) in a direct
   Python loop with the same ordering (studies/liu2024/direct.py).

:func:`direct_s2` is S2's loop without FMI for bench_engines.py's (d) row: the ten components'
own algorithms called as their FMUs call them.

    python benchmarks/bench_liu2024.py [--build build] [--stop 20] [--repeat 3]

Prints wall times per run, per macro step and per FMU step, and the max|y| of both (they agree).
"""
import argparse
import warnings
from pathlib import Path

import numpy as np

from dobsim.controllers.liu2024 import AntiInterferenceController
from dobsim.plants.continuum_arm import A_EXAMPLE, B_EXAMPLE, D_EXAMPLE, L_EXAMPLE, UncertainLinearPlant
from dobsim.plants.signals import BandLimitedWhiteNoise, sine_sum
from dobsim.ssp.liu2024.make import D1, D2, D3, PHI, SEEDS, XI1, XI2
from dobsim.studies.liu2024 import direct


from timing import best


def _sines(p):
    """A SineSum's parameters (ssp/liu2024/make.py) as the FMU holds them: offset, a_k, w_k, phi_k."""
    six = [0.0] * 6
    return (float(p.get("offset", 0.0)), *(np.array(p.get(k, six), dtype=float) for k in ("amplitude", "omega", "phase")))


def direct_s2(stop, h, seed=SEEDS[0]):
    """S2 (ssp/liu2024/s2.ssd) without FMI: the ten components' algorithms with their parameters,
    stepped in the order the master steps them (plant, phi, d1, f, xi1, xi2, d2, d3, z, ctrl), each
    source and sum evaluated at the end of the step as its FMU's doStep does, u held over the step.

    Returns
    -------
    numpy.ndarray, shape (3,)
        The plant state x at ``stop``.
    """
    plant = UncertainLinearPlant(A_EXAMPLE, B_EXAMPLE[:, 0], D_EXAMPLE[:, 0], L_EXAMPLE, 10.0,
                                 np.ones(3), 1.0, 1e-3)
    law = AntiInterferenceController(A_EXAMPLE, B_EXAMPLE[:, 0], D_EXAMPLE[:, 0], L_EXAMPLE, 2, 0.005,
                                     np.zeros(1), np.zeros(2))
    phi, xi1, xi2 = _sines(PHI), _sines(XI1), _sines(XI2)
    d1, d2, d3 = (BandLimitedWhiteNoise(d["power"], d["Ts"], seed) for d in (D1, D2, D3))
    zero = np.zeros(2)

    def sources(t):  # f = phi + d1 (Sum, floats), z = y + xi + d (Sum2, arrays)
        f = 1.0 * sine_sum(t, *phi) + 1.0 * float(d1(t)[0]) + 1.0 * 0.0 + 0.0
        xi = np.array([sine_sum(t, *xi1), sine_sum(t, *xi2)])
        d = np.array([d2(t)[0], d3(t)[0]])
        return f, 1.0 * plant.y + 1.0 * xi + 1.0 * d + zero

    f, z = sources(0.0)
    u = law.output(z - zero)[0]
    for k in range(int(round(stop / h))):
        t = k * h
        plant.step(float(u), float(f), h)
        f, z = sources(t + h)
        law.step(z - zero, h)
        u = law.output(z - zero)[0]
    return plant.x


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--stop", type=float, default=20.0)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    from dobsim.orchestrator import simulate
    ssp = Path(args.build) / "ssp" / "liu2024"
    cases = [("s1", 2e-3, 6, lambda h: direct.arm(h=h, stop=args.stop)),
             ("motor_liu", 2e-3, 17, lambda h: direct.motor(h=h, stop=min(args.stop, 30.0)))]
    for system, h, n_fmus, fn in cases:
        stop = args.stop if system == "s1" else min(args.stop, 30.0)
        steps = int(round(stop / h))

        def fmi():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return simulate(ssp / f"{system}.ssp", step=h, stop=stop)
        t_fmi, res = best(fmi, args.repeat)
        t_dir, (t, y, u) = best(lambda: fn(h), args.repeat)
        yf = res.vector("plant.y") if system == "s1" else res["plant.e"]
        print(f"{system}: {steps} steps of {h:g} s, {n_fmus} FMUs")
        print(f"  FMI (dobsim GS): {t_fmi:7.2f} s  {t_fmi / steps * 1e6:7.1f} us/step  "
              f"{t_fmi / steps / n_fmus * 1e6:6.1f} us/FMU-step")
        print(f"  direct loop    : {t_dir:7.2f} s  {t_dir / steps * 1e6:7.1f} us/step   ratio {t_fmi / t_dir:.1f}")
        print(f"  max |difference| FMI - direct: {np.abs(np.asarray(yf).reshape(np.shape(y)) - y).max():.2e}")


if __name__ == "__main__":
    main()
