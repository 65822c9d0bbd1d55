"""Campaign workers short of memory maps are replaced before a case would fail: the headroom read
from the real /proc, and a campaign of the real example on dobsim's LocalCluster whose workers get
a budget of a few cases (DOBSIM_MAP_LIMIT)."""
import os
import subprocess
import sys
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from dobsim.orchestrator import campaign, simulate
from dobsim.orchestrator.campaign import engine, worker
from dobsim.cli import main

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = [pytest.mark.skipif(not Path("/proc/self/maps").is_file(), reason="no /proc (not Linux)"),
              pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")]
STOP = 0.2


def _maps():
    return Path("/proc/self/maps").read_text().splitlines()


def test_headroom_is_read_from_proc(example_ssp, tmp_path, monkeypatch, capsys):
    monkeypatch.delenv("DOBSIM_MAP_LIMIT", raising=False)
    assert worker.map_limit() == int(Path("/proc/sys/vm/max_map_count").read_text())
    assert abs(worker.maps_in_use() - len(_maps())) <= 2  # reading may itself map a page
    args = (str(example_ssp), "c", {}, [], {"stop": STOP}, [], False, None)
    worker.run_case(*args)
    before = set(_maps())
    r = worker.run_case(*args)
    after = _maps()
    # each FMU is loaded once per process (issue 26): a second case maps no library again
    libraries = [line for line in after if line not in before and ".so" in line]
    assert r["status"] == "ok" and libraries == [], libraries
    assert len(after) - len(before) <= 2
    assert abs(r["maps"]["used"] - len(after)) <= 2 and r["maps"]["limit"] == worker.map_limit()

    monkeypatch.setenv("DOBSIM_MAP_LIMIT", "1234")
    assert worker.map_limit() == 1234
    monkeypatch.setenv("DOBSIM_MAP_LIMIT", "lots")
    assert main(["sweep", str(example_ssp), "--seeds", "1", "--out", str(tmp_path / "c"), "-q"]) == 2
    err = capsys.readouterr().err.strip()
    assert err == "error: DOBSIM_MAP_LIMIT: expected a positive integer (memory maps), got 'lots'"


@pytest.fixture
def leaky_ssp(c_fmus, tmp_path):
    """Lag and Leak in a loop: Leak (tests/cfmu) maps memory at every instantiation and never
    unmaps it, so every case leaves maps behind however dobsim loads its FMUs (dobsim's own
    FMUs leave none: each is loaded once per process)."""
    from cfmu.system import make_ssp
    return make_ssp(tmp_path / "leaky.ssp", {"lag": c_fmus["Lag"], "leak": c_fmus["Leak"]},
                    [("lag.y", "leak.u"), ("leak.y", "lag.u")], stop=STOP, step=0.01)


@pytest.mark.slow  # Dask LocalClusters
def test_workers_short_of_maps_are_replaced_and_no_case_is_lost(leaky_ssp, tmp_path, monkeypatch):
    from distributed import Client, LocalCluster
    monkeypatch.delenv("DOBSIM_MAP_LIMIT", raising=False)
    # trajectories come back to the driver (ship bytes): the workers' first case then does not
    # also load pyarrow's libraries, which would make its estimate dwarf a budget of a few cases
    args = (str(leaky_ssp), "c", {"lag.T": 1.0}, [], {"stop": STOP}, [], True, None)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:  # what one case costs in a fresh worker process
        first, second = (client.submit(worker.run_case, *args, pure=False).result() for _ in range(2))
    assert first["status"] == second["status"] == "ok"
    assert second["maps"]["used"] - first["maps"]["used"] >= second["maps"]["per_case"] > 0
    # after its first case a worker needs room for twice that case's cost (it also loaded dobsim's
    # own libraries) and the margin; one steady case more: it runs a few cases, then is replaced
    budget = first["maps"]["used"] + engine.MAP_MARGIN + 2 * first["maps"]["per_case"] \
        + second["maps"]["per_case"]
    monkeypatch.setenv("DOBSIM_MAP_LIMIT", str(budget))
    cases = [{"lag.T": 0.5 + 0.1 * i} for i in range(16)]
    table = campaign.run(leaky_ssp, cases, {"stop": STOP}, tmp_path / "c", workers=2,
                         metrics=["final(lag.y)"], keep_trajectories=True, progress=False, ship="bytes")
    f = table.frame
    assert set(f.status) == {"ok"} and set(f.attempts) == {1}, f.to_string()
    per_worker = Counter(f.worker)
    assert len(per_worker) >= 4 and max(per_worker.values()) >= 2, per_worker  # replaced, not per case
    for case, row in zip(cases, f.itertuples()):
        ref = simulate(leaky_ssp, stop=STOP, parameters=case)
        traj = table.trajectory(row.case_id)
        assert np.array_equal(traj.time.to_numpy(), ref.time)
        assert all(np.array_equal(traj[n].to_numpy(), ref[n]) for n in ref.names), case
        assert f["final(lag.y)"][row.Index] == ref["lag.y"][-1]


@pytest.mark.slow  # a Dask scheduler and worker
def test_a_worker_without_a_nanny_is_named_and_kept(example_ssp, tmp_path, capfd):
    """`dask worker --no-nanny`: nothing could start a new process, so the worker stays."""
    from distributed import Client
    dask = Path(sys.executable).parent / "dask"
    sched_file = tmp_path / "scheduler.json"
    root = str(Path(__file__).resolve().parent.parent)  # the workers import this checkout's dobsim
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([root, os.environ.get("PYTHONPATH", "")])}
    quiet = dict(cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    procs = [subprocess.Popen([str(dask), "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(sched_file)], env=env, **quiet)]
    try:
        with Client(scheduler_file=str(sched_file), timeout=60) as client:
            procs.append(subprocess.Popen([str(dask), "worker", "--scheduler-file", str(sched_file),
                                           "--nthreads", "1", "--no-nanny", "--no-dashboard"],
                                          env={**env, "DOBSIM_MAP_LIMIT": "1"}, **quiet))  # always short
            client.wait_for_workers(1, timeout=60)
            table = campaign.run(example_ssp, campaign.seeds([1, 2, 3], "noise.seed"), {"stop": STOP},
                                 tmp_path / "c", scheduler=client, progress=False)
            client.shutdown()
    finally:
        for p in procs:
            p.terminate()
            p.wait(timeout=30)
    assert set(table.frame.status) == {"ok"} and table.frame.worker.nunique() == 1
    lines = [line for line in capfd.readouterr().err.splitlines() if "no nanny" in line]
    assert lines == [f"campaign: worker(s) {table.frame.worker[0]} have no nanny and cannot be replaced; "
                     "they fail cases once out of memory maps (vm.max_map_count)"]
