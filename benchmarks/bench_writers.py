"""What writing results.csv and results.mcap adds to a run, and dobsim's MCAP writer against the
mcap package's own Writer (run on demand):

    python benchmarks/bench_writers.py [--build build] [--other DIR] [--stop 10] [--repeat 3]

1. For three systems, each run in a fresh process pinned to one core (best of --repeat,
   interleaved): seconds in memory only (no rows kept) and writing both files, for this
   checkout, for this checkout with the plain-Python row text (what a machine without a C
   compiler gets), and for --other, another dobsim checkout (e.g. an earlier commit, its
   compiled extensions built or copied in place; imported through a tree of links that maps its
   folders to dobsim's packages as pyproject.toml does, so the installed dobsim is not used).
   Pinned to one core the writer thread cannot overlap the stepping (--cores 0,1 lets it).
2. One block of rows (7 channels of 10 fields) as JSON messages in MCAP: json.dumps per message
   into ``mcap.writer.Writer`` against dobsim's row text into ``McapFile``; µs per message.
"""
import argparse
import io
import json
import os
import subprocess
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

from dobsim.orchestrator import rowtext
from dobsim.orchestrator.mcapfile import McapFile
from dobsim.orchestrator.rowtext import MessageLayout

SYSTEMS = ("example/msd_pd.ssp", "oadp/oadp.ssp", "liu2024/s2.ssp")
CHILD = """
import sys, tempfile, time, warnings
warnings.simplefilter("ignore")
from dobsim.orchestrator import simulate
path, stop, files, plain = sys.argv[1], float(sys.argv[2]), sys.argv[3] == "1", sys.argv[4] == "1"
if plain:
    from dobsim.orchestrator import rowtext
    rowtext._rowtext = None
with tempfile.TemporaryDirectory() as out:
    t0 = time.perf_counter()
    simulate(path, stop=stop, out_dir=out + "/r" if files else None, keep=False)
    print(time.perf_counter() - t0)
"""


def package_tree(checkout, into):
    """A folder that imports ``dobsim`` from ``checkout``: links mapping its folders to the
    packages as its pyproject.toml's package-dir does (PYTHONPATH comes before the installed
    editable dobsim)."""
    dirs = tomllib.loads((checkout / "pyproject.toml").read_text())["tool"]["setuptools"]["package-dir"]
    root = into / "dobsim"
    root.mkdir(parents=True)
    for entry in (checkout / dirs["dobsim"]).iterdir():
        (root / entry.name).symlink_to(entry)
    for package, folder in dirs.items():
        if package != "dobsim":
            (root / package.split(".", 1)[1]).symlink_to(checkout / folder)
    return into


def run(tree, ssp, stop, files, plain=False, cores="0"):
    """Seconds of one run in a fresh process on ``cores``."""
    out = subprocess.run(["taskset", "-c", cores, sys.executable, "-c", CHILD, str(ssp), str(stop), str(int(files)),
                          str(int(plain))], capture_output=True, text=True, cwd=tree,
                         env={**os.environ, "PYTHONPATH": str(tree)})
    if out.returncode != 0:
        raise SystemExit(f"{ssp.name} ({tree.name}, files={files}, plain={plain}) failed ({out.returncode}):\n"
                         f"{out.stderr[-3000:]}")
    return float(out.stdout.split()[-1])


def messages_block(n=5000, channels=7, fields=10):
    rng = np.random.default_rng(0)
    times = np.arange(n) * 1e-3
    data = rng.standard_normal((n, channels * fields))
    layouts = [MessageLayout.of([(f"v{j}", "Real", c * fields + j) for j in range(fields)]) for c in range(channels)]
    return times, data, layouts


def per_message_mcap_writer(times, data, layouts):
    from mcap.writer import Writer
    t0 = time.perf_counter()
    w = Writer(io.BytesIO())
    w.start(profile="", library="bench")
    ids = [w.register_channel(f"/c{c}", "json", w.register_schema(f"c{c}", "jsonschema", b"{}"))
           for c in range(len(layouts))]
    for i, t in enumerate(times.tolist()):
        ns = int(round(t * 1e9))
        for cid, layout in zip(ids, layouts):
            msg = {"time": t, **{v: float(data[i, k]) for v, k in zip(layout.names, layout.keys)}}
            w.add_message(channel_id=cid, log_time=ns, publish_time=ns, data=json.dumps(msg).encode(), sequence=i)
    w.finish()
    return (time.perf_counter() - t0) / (len(times) * len(layouts)) * 1e6


def per_message_mcapfile(times, data, layouts):
    t0 = time.perf_counter()
    f = McapFile(io.BytesIO(), library="bench")
    ids = [f.channel(f"/c{c}", "json", f.schema(f"c{c}", "jsonschema", b"{}")) for c in range(len(layouts))]
    text = rowtext.row_text(times, data, b"R" * data.shape[1])
    f.rows(np.rint(times * 1e9).astype(np.uint64), np.arange(len(times)),
           [(cid, rowtext.json_messages(text, {}, layout)) for cid, layout in zip(ids, layouts)])
    f.finish()
    return (time.perf_counter() - t0) / (len(times) * len(layouts)) * 1e6


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--other", help="another dobsim checkout to compare with")
    ap.add_argument("--stop", type=float, default=10.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--systems", nargs="+", default=SYSTEMS, help="systems under --build/ssp (default: %(default)s)")
    ap.add_argument("--cores", default="0", help="taskset's core list for each run (default: %(default)s)")
    args = ap.parse_args()
    here = Path(__file__).resolve().parents[1]
    with tempfile.TemporaryDirectory() as tmp:
        variants = [("this", package_tree(here, Path(tmp) / "this"), False)]
        variants.append(("this, plain text", variants[0][1], True))
        if args.other:
            variants.append(("other", package_tree(Path(args.other).resolve(), Path(tmp) / "other"), False))
        table(args, variants)
    block = messages_block()
    old = min(per_message_mcap_writer(*block) for _ in range(args.repeat))
    new = min(per_message_mcapfile(*block) for _ in range(args.repeat))
    print(f"\nJSON message into MCAP (10 fields): mcap Writer + json.dumps {old:.2f} µs, "
          f"McapFile + row text {new:.2f} µs ({old / new:.1f}× faster)")


def table(args, variants):
    print(f"seconds for {args.stop:g} s simulated, in memory / writing both files (best of {args.repeat}, "
          f"cores {args.cores})")
    for name in args.systems:
        ssp = Path(args.build).resolve() / "ssp" / name
        best = {}
        for _ in range(args.repeat):
            for label, checkout, plain in variants:
                for files in (False, True):
                    if plain and not files:
                        continue
                    key = (label, files)
                    best[key] = min(best.get(key, np.inf), run(checkout, ssp, args.stop, files, plain, args.cores))
        memory = {label: best.get((label, False), best[("this", False)]) for label, _, _ in variants}
        print(f"{name:20} " + "  ".join(f"{label}: {memory[label]:.2f} / {best[label, True]:.2f} "
                                        f"({best[label, True] / memory[label] - 1:+.0%})" for label, _, _ in variants))


if __name__ == "__main__":
    main()
