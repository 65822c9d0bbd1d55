"""Write tests/data/reference_200.json: a hash of every recorded column of every packed system's
first 200 steps, under both masters. Run once with the release the rebuild must match
(``python tests/make_reference.py BUILD_DIR``; the committed file
comes from commit 74f6850, the last release of the earlier orchestrator); tests/test_reference.py compares against it."""
import hashlib
import json
import sys
import warnings
from pathlib import Path

import numpy as np

from dobsim.orchestrator import simulate
from dobsim.orchestrator.system import open_system

STEPS = 200
OUT = Path(__file__).parent / "data" / "reference_200.json"


def column_hash(values):
    return hashlib.sha256(np.ascontiguousarray(values, dtype="<f8").tobytes()).hexdigest()[:16]


def systems(build):
    return sorted(Path(build, "ssp").glob("*/*.ssp"))


def stop_time(path, tmp):
    system, _ = open_system(path, tmp)
    return (system.experiment.start or 0.0) + STEPS * system.experiment.step


def main(build):
    import tempfile
    ref = {}
    for path in systems(build):
        key = f"{path.parent.name}/{path.stem}"
        with tempfile.TemporaryDirectory() as tmp:
            stop = stop_time(path, tmp)
        for master in ("jacobi", "gauss-seidel"):
            with warnings.catch_warnings():  # an input left unconnected keeps its start value
                warnings.filterwarnings("ignore", r"inputs? .* (is|are) not connected", UserWarning)
                res = simulate(path, master=master, stop=stop)
            ref.setdefault(key, {})[master] = {"time": column_hash(res.time),
                                               **{n: column_hash(res[n]) for n in res.names}}
        print(key, len(res.names), "columns")
    OUT.write_text(json.dumps(ref, indent=0, sort_keys=True) + "\n")


if __name__ == "__main__":
    main(sys.argv[1])
