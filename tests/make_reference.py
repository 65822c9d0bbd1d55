"""Write the readable references: the first 200 steps of every packed FMI 2.0 system (BUILD/ssp),
under both masters, as tests/data/reference/<paper>/<system>__<master>.csv.

    python tests/make_reference.py BUILD_DIR                  # (re)write every reference file
    python tests/make_reference.py BUILD_DIR --check [SYSTEM ...] [--ulp up|down]
                                                              # compare a run with them (one JSON line
                                                              # per system and master; exit 1 on a miss)

The format is that of the Modelica Reference-FMUs' ``<Model>_ref.csv``: a header of quoted column
names, ``"time"`` first, then one row per communication point (the start time and 200 steps). Every
value is written with ``repr()``, the shortest text that reads back as the same double, so a file holds
the numbers of the run that wrote it exactly. tests/test_reference.py compares runs with them; its
docstring says which machine wrote the committed files and why the tolerance is what it is.
``--check`` is that comparison in a process of its own (the test runs it under a restricted numpy
SIMD dispatch, ``NPY_DISABLE_CPU_FEATURES``, which numpy reads once, at import); ``--ulp`` moves every
start value of the system one ulp first (:func:`one_ulp_start_values`).
"""
import argparse
import csv
import hashlib
import json
import re
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

STEPS = 200
MASTERS = ("jacobi", "gauss-seidel")
REFERENCE = Path(__file__).parent / "data" / "reference"


def systems(build):
    """The packed FMI 2.0 systems of a build folder, as "paper/system"."""
    return sorted(f"{p.parent.name}/{p.stem}" for p in Path(build, "ssp").glob("*/*.ssp"))


def csv_path(system, master, root=REFERENCE):
    """root/<paper>/<system>__<master>.csv of a system "paper/system"."""
    paper, name = system.split("/")
    return Path(root) / paper / f"{name}__{master}.csv"


def columns_of(result):
    """{"time": ..., name: ...} of an orchestrator Result, every column as float64."""
    return {"time": np.asarray(result.time, dtype=float),
            **{n: np.asarray(result[n], dtype=float) for n in result.names}}


def write_csv(path, columns):
    """Write {name: 1-D array} ("time" first) as a reference file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    names = ["time"] + [n for n in columns if n != "time"]
    with path.open("w", newline="") as f:
        f.write(",".join(f'"{n}"' for n in names) + "\n")
        for k in range(len(columns["time"])):
            f.write(",".join(repr(float(columns[n][k])) for n in names) + "\n")


def read_csv(path):
    """{name: float64 array} of a reference file (repr() text reads back as the same double)."""
    with Path(path).open(newline="") as f:
        rows = csv.reader(f)
        names = next(rows)
        data = np.array([[float(x) for x in row] for row in rows], dtype=float)
    return {n: data[:, i] for i, n in enumerate(names)}


def digest(columns):
    """A short hash of every column, bit for bit (to tell two runs on one machine apart)."""
    h = hashlib.sha256()
    for name in sorted(columns):
        h.update(name.encode() + b"\0" + np.ascontiguousarray(columns[name], dtype="<f8").tobytes())
    return h.hexdigest()[:16]


def parameter_values(path):
    """{"component.variable": value} of every parameter of a system: the SSD's binding, else the
    FMU's start (and the parameter's Variable, for its type and description)."""
    from dobsim.orchestrator.system import open_system
    with tempfile.TemporaryDirectory() as tmp:
        system, problems = open_system(path, tmp)
        if system is None:
            raise RuntimeError(f"{path}: {problems}")
        return {f"{c.name}.{v.name}": (c.parameters.get(v.name, v.start), v)
                for c in system.components.values() for v in c.fmu.variables if v.causality == "parameter"}


def one_ulp_start_values(path, direction="up"):
    """Every state-like start value of a system moved one ulp (``np.nextafter`` towards +-inf), as
    ``simulate(parameters=...)`` takes them.

    A start value is a Real parameter named ``<x>0`` or ``<x>0[i]`` whose description says "initial"
    (x0, v0, q0, qdot0, qd0, the EKF's P0, the critic's W0; not the Liu plant's input gain c0 nor the
    QCM reference's move times t0) -- the SSD's binding, else the FMU's start. A controller that draws
    W(0) from ``default_rng(seed)`` (``random_init`` = 1) gets ``random_init = 0`` and the drawn
    weights moved one ulp (the same weights unmoved give the seeded run bit for bit). A start value
    of 0 moves to +-4.9e-324, which is nearly a no-op.
    """
    from dobsim.controllers.oadp import initial_weights
    to = np.inf if direction == "up" else -np.inf
    values = parameter_values(path)
    drawn = {name.split(".")[0] for name, (value, _) in values.items() if name.endswith(".random_init") and value}
    out = {}
    for name, (value, v) in values.items():
        comp, var = name.split(".", 1)
        if (v.type == "Real" and re.fullmatch(r"[A-Za-z_]+0(\[\d+\])?", var) and "initial" in v.description
                and value is not None and not (comp in drawn and var.startswith("W0["))):
            out[name] = float(np.nextafter(float(value), to))
    for comp in sorted(drawn):
        out[f"{comp}.random_init"] = 0
        for i, w in enumerate(initial_weights(int(values[f"{comp}.seed"][0])), 1):
            out[f"{comp}.W0[{i}]"] = float(np.nextafter(w, to))
    return out


def stop_time(path):
    """The system's start time plus STEPS of its communication step."""
    from dobsim.orchestrator.system import open_system
    with tempfile.TemporaryDirectory() as tmp:
        exp = open_system(path, tmp)[0].experiment
    return (exp.start or 0.0) + STEPS * exp.step


def run(path, master, parameters=None):
    """The first STEPS steps of a packed system under a master, as {name: array}."""
    from dobsim.orchestrator import simulate
    with warnings.catch_warnings():
        # an input the system leaves unconnected keeps its start value
        warnings.filterwarnings("ignore", r"inputs? .* (is|are) not connected", UserWarning)
        return columns_of(simulate(path, master=master, stop=stop_time(path), parameters=parameters))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("build", help="a `dobsim build --out` folder")
    ap.add_argument("systems", nargs="*", help="paper/system (default: every packed system)")
    ap.add_argument("--check", action="store_true", help="compare with the reference files instead of writing them")
    ap.add_argument("--ulp", choices=("up", "down"), help="move every start value one ulp first")
    ap.add_argument("--out", default=str(REFERENCE), help="reference folder (default tests/data/reference)")
    args = ap.parse_intermixed_args(argv)
    chosen = args.systems or systems(args.build)
    missed = False
    if args.check:   # what this process's numpy dispatches to (NPY_DISABLE_CPU_FEATURES shows here)
        from numpy._core import _multiarray_umath as mu
        print(json.dumps(dict(numpy=np.__version__, dispatch=[f for f in mu.__cpu_dispatch__
                                                               if mu.__cpu_features__.get(f)])), flush=True)
    for system in chosen:
        path = Path(args.build) / "ssp" / f"{system}.ssp"
        params = one_ulp_start_values(path, args.ulp) if args.ulp else None
        for master in MASTERS:
            cols = run(path, master, params)
            if args.check:
                from test_reference import compare
                problems, used = compare(cols, read_csv(csv_path(system, master, args.out)))
                missed |= bool(problems)
                print(json.dumps(dict(system=system, master=master, problems=problems, used=used,
                                      digest=digest(cols), moved=sorted(params or ()))), flush=True)
            else:
                write_csv(csv_path(system, master, args.out), cols)
        if not args.check:
            print(f"{system}: {len(cols)} columns x {len(cols['time'])} rows")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).parent))
    sys.exit(main())
