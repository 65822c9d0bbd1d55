"""Liu 2024 S1 and motor loops two ways (run on demand):

1. dobsim's Gauss-Seidel master on build/ssp/liu2024/{s1,motor_liu}.ssp (6 and 17 FMUs),
2. the same classes (plants.continuum_arm, plants.stepper_motor, controllers.liu2024) in a direct
   Python loop with the same ordering (studies/liu2024/direct.py).

    python benchmarks/bench_liu2024.py [--build build] [--stop 20] [--repeat 3]

Prints wall times per run, per macro step and per FMU step, and the max|y| of both (they agree).
"""
import argparse
import warnings
from pathlib import Path

import numpy as np

from dobsim.studies.liu2024 import direct


from timing import best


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
