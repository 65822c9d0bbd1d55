"""Long sessions: memory maps and RSS of one Python process against the number of ``simulate()``
calls (issue 26: a notebook, an optimiser or a parameter estimation calls it in a loop).

Each run is ``dobsim.simulate(SYSTEM, stop=STOP, keep=False)`` in this process; after every
``--every`` runs the line count of /proc/self/maps and the resident set size (VmRSS of
/proc/self/status) are sampled. An FMU is loaded once per process per file content, so both
must stay flat after the first run: the table gives them at a few run counts and the growth per
run (least squares over the second half of the runs), and ``--plot`` draws both against the run
count.

    python benchmarks/bench_session.py [--ssp build/ssp/example/msd_pd.ssp] [--runs 2000]
                                       [--stop 0.01] [--every 10] [--plot session.png] [--json F]
"""
import argparse
import json
import os
import sys
import time
import warnings
from pathlib import Path


def maps():
    """Memory maps of this process (lines of /proc/self/maps)."""
    with open("/proc/self/maps", "rb") as f:
        return sum(1 for _ in f)


def rss_mib():
    """Resident set size of this process [MiB] (VmRSS)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    raise RuntimeError("no VmRSS in /proc/self/status")


def session(ssp, runs, stop, every):
    """[(runs done, maps, RSS [MiB])] sampled every ``every`` runs (and before the first)."""
    import dobsim
    samples = [(0, maps(), rss_mib())]
    for i in range(1, runs + 1):
        dobsim.simulate(ssp, stop=stop, keep=False)
        if i % every == 0 or i == runs:
            samples.append((i, maps(), rss_mib()))
    return samples


def slope(samples, col):
    """Growth per run of column ``col`` over the second half of the samples (least squares)."""
    half = [s for s in samples if s[0] >= samples[-1][0] / 2]
    if len(half) < 2:
        return 0.0
    n = len(half)
    mx = sum(s[0] for s in half) / n
    my = sum(s[col] for s in half) / n
    sxx = sum((s[0] - mx) ** 2 for s in half)
    return sum((s[0] - mx) * (s[col] - my) for s in half) / sxx if sxx else 0.0


def plot(samples, path, title):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(2, 1, sharex=True, figsize=(7, 5))
    n = [s[0] for s in samples]
    a.plot(n, [s[1] for s in samples], ".-")
    a.set_ylabel("memory maps")
    b.plot(n, [s[2] for s in samples], ".-", color="C1")
    b.set_ylabel("RSS [MiB]")
    b.set_xlabel("simulate() calls in this process")
    a.set_title(title)
    for ax in (a, b):
        ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ssp", default="build/ssp/example/msd_pd.ssp")
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--stop", type=float, default=0.01)
    ap.add_argument("--every", type=int, default=10, help="sample every N runs")
    ap.add_argument("--plot", metavar="PNG", help="draw maps and RSS against the run count")
    ap.add_argument("--json", metavar="FILE", help="write the samples [[runs, maps, RSS MiB], ...] there")
    args = ap.parse_args(argv)
    warnings.simplefilter("ignore")
    t0 = time.perf_counter()
    samples = session(Path(args.ssp), args.runs, args.stop, max(1, args.every))
    wall = time.perf_counter() - t0
    print(f"{args.ssp}: {args.runs} simulate(stop={args.stop:g}) calls in {wall:.1f} s "
          f"({1e3 * wall / args.runs:.1f} ms each)")
    print("| runs | maps | RSS [MiB] |")
    print("|---:|---:|---:|")
    shown = {0, 1, args.runs} | {args.runs * k // 4 for k in (1, 2, 3)}
    for n, m, r in samples:
        if n in shown or n == samples[1][0]:
            print(f"| {n} | {m} | {r:.1f} |")
    print(f"growth per run (second half): {slope(samples, 1):.4f} maps, {1024 * slope(samples, 2):.2f} KiB RSS")
    print(f"growth after the first sample: {samples[-1][1] - samples[1][1]} maps, "
          f"{samples[-1][2] - samples[1][2]:.1f} MiB RSS")
    if args.json:
        Path(args.json).write_text(json.dumps(samples))
    if args.plot:
        plot(samples, args.plot, f"{Path(args.ssp).name}: {args.runs} simulate() calls in one process")
        print(f"plot: {args.plot}")
    return 0


if __name__ == "__main__":
    os.environ.setdefault("PYTHONWARNINGS", "ignore")
    sys.exit(main())
