"""Paper 001 case-1 loop (flexible joint under SMC + 3rd-order DOs) two ways (run on demand):

1. dobsim's Gauss-Seidel master on build/ssp/flexjoint/c1.ssp (3 FMUs),
2. the same classes (plants.flexible_joint, controllers.smc_do) in a direct Python loop with the same
   sampling (studies/flexjoint/direct.py).

    python benchmarks/bench_flexjoint.py [--build build] [--stop 10] [--step 1e-3] [--repeat 3]

Prints wall times per run and per macro step, and the final state of both (they agree).
"""
import argparse
import warnings
from pathlib import Path

from dobsim.studies.flexjoint import direct


from timing import best


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--stop", type=float, default=10.0)
    ap.add_argument("--step", type=float, default=1e-3)
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    ssp = Path(a.build) / "ssp" / "flexjoint" / "c1.ssp"
    if not ssp.exists():
        raise SystemExit(f"{ssp} not found: run `dobsim build --out {a.build}` first")
    warnings.simplefilter("ignore")
    from dobsim.orchestrator import simulate
    n = int(round(a.stop / a.step))
    rows = [("direct Python (no FMI)", *best(lambda: direct.run_case1(step=a.step, stop=a.stop), a.repeat)),
            ("dobsim gauss-seidel", *best(lambda: simulate(ssp, step=a.step, stop=a.stop), a.repeat))]
    print(f"{n} macro steps, 3 FMUs, best of {a.repeat}")
    print(f"{'loop':26s} {'wall [s]':>9s} {'us/step':>9s} {'x direct':>9s} {'x1(T)':>14s}")
    for name, wall, res in rows:
        print(f"{name:26s} {wall:9.2f} {wall / n * 1e6:9.1f} {wall / rows[0][1]:9.1f} {res['plant.x[1]'][-1]:14.6e}")


if __name__ == "__main__":
    main()
