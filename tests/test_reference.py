"""Every packed system gives, bit for bit, the first 200 steps the earlier orchestrator gave
(tests/data/reference_200.json, hashes per recorded column; see tests/make_reference.py)."""
import json
import tempfile

import pytest

from make_reference import OUT, STEPS, column_hash
from dobsim.orchestrator import simulate
from dobsim.orchestrator.system import open_system

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")

REFERENCE = json.loads(OUT.read_text())


@pytest.mark.parametrize("system", sorted(REFERENCE))
@pytest.mark.parametrize("master", ["jacobi", "gauss-seidel"])
def test_first_steps_are_bit_identical_to_the_previous_release(build_for, system, master):
    built = build_for(system)
    path = built / "ssp" / f"{system}.ssp"
    with tempfile.TemporaryDirectory() as tmp:
        exp = open_system(path, tmp)[0].experiment
    res = simulate(path, master=master, stop=(exp.start or 0.0) + STEPS * exp.step)
    expected = REFERENCE[system][master]
    got = {"time": column_hash(res.time), **{n: column_hash(res[n]) for n in res.names}}
    assert set(expected) <= set(got), f"columns lost: {set(expected) - set(got)}"
    changed = [n for n in expected if got[n] != expected[n]]
    assert not changed, f"{system} ({master}): {len(changed)} column(s) differ, e.g. {changed[:3]}"
