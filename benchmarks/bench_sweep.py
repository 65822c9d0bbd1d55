"""A 64-case campaign (seeds of the example) on 1 and on 2 LocalCluster workers, side by side
with the same 64 cases as plain `simulate` calls in one process (run on demand):

    python benchmarks/bench_sweep.py [--build build] [--cases 64] [--stop 2]

Prints the cluster start-up time, the wall time of each campaign (cluster already running),
the speed-up of 2 workers over 1 (target >= 1.8 on 2 free cores) and the engine's per-case
overhead: campaign wall time per case on 1 worker minus one plain run.
"""
import argparse
import logging
import tempfile
import time
import warnings
from pathlib import Path

from dobsim.orchestrator import campaign, simulate


def _campaign(ssp, cases, stop, workers):
    from distributed import Client, LocalCluster
    t0 = time.perf_counter()
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        started = time.perf_counter() - t0
        client.run(lambda: __import__("dobsim.orchestrator.campaign.worker"))  # imports, as in any campaign
        with tempfile.TemporaryDirectory() as out:
            t1 = time.perf_counter()
            table = campaign.run(ssp, cases, {"stop": stop}, out, scheduler=client, progress=False,
                                 metrics=["maxabs(plant.x)"], ship="path")
            wall = time.perf_counter() - t1
    assert set(table.frame.status) == {"ok"}, table.summary()
    return started, wall, table.frame.wall_time.mean()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--cases", type=int, default=64)
    ap.add_argument("--stop", type=float, default=2.0)
    a = ap.parse_args()
    ssp = Path(a.build) / "ssp" / "example" / "msd_pd.ssp"
    if not ssp.exists():
        raise SystemExit(f"{ssp} not found: run `dobsim build --out {a.build}` first")
    cases = campaign.seeds(range(1, a.cases + 1), "noise.seed")
    warnings.simplefilter("ignore")
    t0 = time.perf_counter()
    for c in cases:
        simulate(ssp, stop=a.stop, parameters=c)
    single = (time.perf_counter() - t0) / len(cases)
    start1, wall1, inside1 = _campaign(ssp, cases, a.stop, 1)
    start2, wall2, inside2 = _campaign(ssp, cases, a.stop, 2)
    print(f"{len(cases)} cases of {ssp.name}, stop {a.stop:g} s")
    print(f"plain simulate, one process : {single * 1e3:8.1f} ms per case")
    print(f"campaign, 1 worker          : {wall1:8.2f} s  ({wall1 / len(cases) * 1e3:.1f} ms per case; "
          f"in the worker {inside1 * 1e3:.1f} ms; cluster start {start1:.2f} s)")
    print(f"campaign, 2 workers         : {wall2:8.2f} s  ({wall2 / len(cases) * 1e3:.1f} ms per case; "
          f"in the worker {inside2 * 1e3:.1f} ms; cluster start {start2:.2f} s)")
    print(f"speed-up 2 vs 1 workers     : {wall1 / wall2:8.2f}x")
    print(f"engine overhead per case    : {(wall1 / len(cases) - single) * 1e3:8.1f} ms "
          f"({(wall1 / len(cases) / single - 1) * 100:.0f}% of a plain run)")


if __name__ == "__main__":
    main()
