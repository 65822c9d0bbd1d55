"""The bundled example loop three ways, side by side in one run (run on demand):

1. dobsim's master (Gauss-Seidel and Jacobi) on build/ssp/example/msd_pd.ssp,
2. the same five algorithms (the reference's plants.signals.sine_sum, the measurement noise
   plants.signals.BandLimitedWhiteNoise, the sensor's sum, controllers.PD,
   plants.MassSpringDamper) called directly in Python; and the plant and PD law alone (what the
   direct loop was until 2026-12-18: two of the five components' work),
3. fmpy.ssp.simulation.simulate_ssp on the same .ssp.

    python benchmarks/bench_example.py [--build build] [--stop 10] [--step 1e-3]

Prints wall times and the ratios to the direct loop (best of --repeat runs each).
"""
import argparse
import warnings
from pathlib import Path

import numpy as np

from dobsim.controllers.pd import PD
from dobsim.plants.mass_spring_damper import MassSpringDamper
from dobsim.plants.signals import BandLimitedWhiteNoise, sine_sum


from timing import best


def direct(stop, h):
    """The example's five components' algorithms, with its parameters (ssp/example/make.py), in
    the order the master steps them: reference r = 1 (a sine sum of offset 1 and no terms), noise
    n (power 1e-7, Ts 0.01 s, seed 42), sensor x + n, the PD law, the plant."""
    plant, law = MassSpringDamper(1.0, 0.4, 4.0), PD(16.0, 4.0)
    noise, none = BandLimitedWhiteNoise(1e-7, 0.01, 42), np.zeros(6)
    x, v = plant.s
    for k in range(int(round(stop / h))):
        t = k * h
        r = sine_sum(t, 1.0, none, none, none)
        measured = 1.0 * x + 1.0 * float(noise(t)[0]) + 0.0
        force = law.force(r, measured, v)
        x, v = plant.step(force, h)
    return x


def direct_plant_and_law(stop, h):
    """The plant and the PD law alone (r = 1, no noise): two of the example's five components."""
    plant, law = MassSpringDamper(1.0, 0.4, 4.0), PD(16.0, 4.0)
    x, v = plant.s
    for _ in range(int(round(stop / h))):
        force = law.force(1.0, x, v)
        x, v = plant.step(force, h)
    return x


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--stop", type=float, default=10.0)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    ssp = Path(a.build) / "ssp" / "example" / "msd_pd.ssp"
    if not ssp.exists():
        raise SystemExit(f"{ssp} not found: run `dobsim build --out {a.build}` first")
    warnings.simplefilter("ignore")
    from fmpy.ssp.simulation import simulate_ssp
    from dobsim.orchestrator import simulate
    n = int(round(a.stop / a.step))
    rows = [
        ("direct Python (no FMI)", best(lambda: direct(a.stop, a.step), a.repeat)[0]),
        ("direct, plant + PD only", best(lambda: direct_plant_and_law(a.stop, a.step), a.repeat)[0]),
        ("dobsim gauss-seidel", best(lambda: simulate(ssp, master="gauss-seidel", step=a.step, stop=a.stop), a.repeat)[0]),
        ("dobsim jacobi", best(lambda: simulate(ssp, master="jacobi", step=a.step, stop=a.stop), a.repeat)[0]),
        ("fmpy simulate_ssp", best(lambda: simulate_ssp(str(ssp), stop_time=a.stop, step_size=a.step), a.repeat)[0]),
    ]
    base = rows[0][1]
    print(f"{n} macro steps, 5 FMUs, best of {a.repeat}")
    print(f"{'loop':28s} {'wall [s]':>9s} {'us/step':>9s} {'x direct':>9s}")
    for name, t in rows:
        print(f"{name:28s} {t:9.3f} {t / n * 1e6:9.1f} {t / base:9.1f}")


if __name__ == "__main__":
    main()
