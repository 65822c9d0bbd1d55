"""What writing results.csv and results.mcap adds to a run, and the MCAP writer against the
mcap package's own Writer (run on demand):

    python benchmarks/bench_writers.py [--build build] [--repeat 3]

1. For three systems: µs per recorded row of a run in memory only, of a run writing both files,
   and of one writing them through the plain-Python row text (what a machine without a C
   compiler gets); best of --repeat, interleaved, one process.
2. One block of rows (7 channels of 10 fields) as JSON messages in MCAP: json.dumps per message
   into ``mcap.writer.Writer`` (how dobsim wrote MCAP before) against dobsim's row text into
   ``McapFile``; µs per message.
"""
import argparse
import io
import json
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np

from orchestrator import rowtext, simulate
from orchestrator.mcapfile import McapFile
from orchestrator.rowtext import MessageLayout

SYSTEMS = [("example/msd_pd.ssp", 10.0), ("oadp/oadp.ssp", 10.0), ("liu2024/s2.ssp", 1.0)]


def run(ssp, stop, files, plain):
    saved = rowtext._rowtext
    if plain:
        rowtext._rowtext = None
    try:
        with tempfile.TemporaryDirectory() as out, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            t0 = time.perf_counter()
            r = simulate(ssp, stop=stop, out_dir=Path(out) / "r" if files else None)
            return (time.perf_counter() - t0) / r.rows * 1e6
    finally:
        rowtext._rowtext = saved


def messages_block(n=5000, channels=7, fields=10):
    rng = np.random.default_rng(0)
    times = np.arange(n) * 1e-3
    data = rng.standard_normal((n, channels * fields))
    layouts = [MessageLayout.of([(f"v{j}", "Real", c * fields + j) for j in range(fields)]) for c in range(channels)]
    return times, data, layouts


def per_message_old(times, data, layouts):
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


def per_message_new(times, data, layouts):
    t0 = time.perf_counter()
    f = McapFile(io.BytesIO(), library="bench")
    ids = [f.channel(f"/c{c}", "json", f.schema(f"c{c}", "jsonschema", b"{}")) for c in range(len(layouts))]
    f.rows(np.rint(times * 1e9).astype(np.uint64), np.arange(len(times)),
           [(cid, rowtext.json_messages(times, data, {}, layout)) for cid, layout in zip(ids, layouts)])
    f.finish()
    return (time.perf_counter() - t0) / (len(times) * len(layouts)) * 1e6


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--build", default="build")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print("µs per recorded row (best of %d)" % args.repeat)
    print(f"{'system':24} {'in memory':>10} {'files':>10} {'files, plain':>13} {'writing':>9}")
    for name, stop in SYSTEMS:
        ssp = Path(args.build) / "ssp" / name
        best = {}
        for _ in range(args.repeat):
            for key, files, plain in (("memory", False, False), ("files", True, False), ("plain", True, True)):
                best[key] = min(best.get(key, np.inf), run(ssp, stop, files, plain))
        print(f"{name:24} {best['memory']:10.1f} {best['files']:10.1f} {best['plain']:13.1f} "
              f"{best['files'] / best['memory'] - 1:8.0%}")
    block = messages_block()
    old = min(per_message_old(*block) for _ in range(args.repeat))
    new = min(per_message_new(*block) for _ in range(args.repeat))
    print(f"\nJSON message into MCAP (10 fields): mcap Writer + json.dumps {old:.2f} µs, "
          f"McapFile + row text {new:.2f} µs ({old / new:.1f}× faster)")


if __name__ == "__main__":
    main()
