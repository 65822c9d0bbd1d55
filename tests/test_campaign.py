"""Campaigns on real Dask clusters (a LocalCluster and a `dask scheduler` + 2 `dask worker`
processes on 127.0.0.1) over real SSPs: the example and a system of C FMUs that diverge, abort()
and hang."""
import hashlib
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cfmu.system import make_ssp
from dobsim.orchestrator import SimulationError, campaign, simulate
from dobsim.orchestrator.campaign import design, metrics
from dobsim.cli import main

# expected: an input the system leaves unconnected keeps its start value, and the run says so
pytestmark = pytest.mark.filterwarnings("ignore:inputs? .* (is|are) not connected:UserWarning")

ROOT = Path(__file__).resolve().parent.parent
DASK = Path(sys.executable).parent / "dask"
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
STOP = 0.3
GRID = {"controller.kp": [8, 16, 32], "controller.kd": [2, 4], "noise.seed": [1, 2]}
METRICS = ["e=maxabs(plant.x, t>=0.2)", "rms(controller.F)", "settle(plant.x, 0.05)"]


def _single(path, params, stop=STOP):
    return simulate(path, stop=stop, parameters=params)


@pytest.fixture(scope="module")
def grid_campaign(example_ssp, tmp_path_factory):
    """The 12-case grid on dobsim's default engine: a LocalCluster of 2 worker processes."""
    out = tmp_path_factory.mktemp("grid")
    table = campaign.run(example_ssp, campaign.grid(GRID), {"stop": STOP}, out, workers=2,
                         metrics=METRICS, keep_trajectories=True, progress=False)
    return table, out


@pytest.fixture(scope="module")
def dask_cluster(tmp_path_factory):
    """`dask scheduler` and two single-threaded `dask worker` processes on 127.0.0.1.

    allowed-failures 0: a task whose worker dies fails at once; the campaign retries it itself.
    """
    folder = tmp_path_factory.mktemp("dask")
    sched_file = folder / "scheduler.json"
    env = {**ENV, "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}
    procs = [subprocess.Popen([str(DASK), "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(sched_file)],
                              env=env, cwd=folder, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.is_file() and time.monotonic() < deadline:
            time.sleep(0.2)
        for i in range(2):
            procs.append(subprocess.Popen(
                [str(DASK), "worker", "--scheduler-file", str(sched_file), "--nthreads", "1",
                 "--no-dashboard", "--local-directory", str(folder / f"w{i}")],
                env=env, cwd=folder, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        from distributed import Client
        with Client(scheduler_file=str(sched_file), timeout=30) as client:
            client.wait_for_workers(2, timeout=60)
            address = client.scheduler.address
        yield address
        with Client(address, timeout=30) as client:
            client.shutdown()  # the scheduler closes its workers: quicker than signals
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()


@pytest.fixture(scope="module")
def faulty_ssp(c_fmus, tmp_path_factory):
    """One system of three unconnected C FMUs: an oscillator (diverges for c << 0), Crash
    (abort() in doStep at t >= t_crash) and Hang (doStep never returns at t >= t_hang)."""
    return make_ssp(tmp_path_factory.mktemp("faulty") / "faulty.ssp",
                    {"osc": c_fmus["Oscillator"], "crash": c_fmus["Crash"], "hang": c_fmus["Hang"]},
                    stop=1.0, step=0.05)


# --- engine -------------------------------------------------------------------------------
def test_grid_on_a_local_cluster_is_bit_identical_to_single_runs(grid_campaign, example_ssp):
    table, out = grid_campaign
    frame = table.frame
    assert len(frame) == 12 and set(frame.status) == {"ok"} and table.ran == 12
    assert frame.worker.nunique() == 2  # both worker processes took cases
    assert frame.case_id.is_unique
    info = json.loads((out / "campaign.json").read_text())
    assert info["system_sha256"] == hashlib.sha256(Path(example_ssp).read_bytes()).hexdigest()
    assert info["options"] == {"stop": STOP} and len(info["design"]) == 12
    for case, row in zip(campaign.grid(GRID), frame.itertuples()):
        assert all(getattr(frame, k)[row.Index] == v for k, v in case.items())
        ref = _single(example_ssp, case)
        traj = table.trajectory(row.case_id)
        assert list(traj.columns) == ["time"] + ref.names
        assert np.array_equal(traj.time.to_numpy(), ref.time)
        for name in ref.names:
            assert np.array_equal(traj[name].to_numpy(), ref[name]), (case, name)
        x = ref["plant.x"]
        assert row.e == np.max(np.abs(x[ref.time >= 0.2]))
        assert frame["rms(controller.F)"][row.Index] == np.sqrt(np.mean(ref["controller.F"] ** 2))


def test_rerun_of_a_finished_campaign_runs_nothing(grid_campaign, example_ssp):
    table, out = grid_campaign
    again = campaign.run(example_ssp, campaign.grid(GRID), {"stop": STOP}, out, metrics=METRICS,
                         keep_trajectories=True, progress=False)
    assert again.ran == 0 and again.reused == 12
    pd.testing.assert_frame_equal(again.frame, table.frame)
    pd.testing.assert_frame_equal(campaign.load_cases(out / "cases.parquet"), table.frame)


@pytest.mark.slow  # a Dask LocalCluster
def test_fault_crash_and_hang_are_recorded_and_the_others_finish(faulty_ssp, tmp_path):
    ok = {"osc.c": 0.5, "crash.t_crash": 10.0, "hang.t_hang": 10.0}
    cases = [ok, {**ok, "osc.k": 9.0}, {**ok, "osc.c": -500.0}, {**ok, "crash.t_crash": 0.2},
             {**ok, "hang.t_hang": 0.2}, {**ok, "osc.m": 2.0}]
    table = campaign.run(faulty_ssp, cases, {"divergence_limit": 1e3}, tmp_path,
                         workers=2, metrics=["x1=final(osc.x)"], timeout=5, progress=False)
    f = table.frame
    assert list(f.status) == ["ok", "ok", "fault", "crashed", "timeout", "ok"], f.to_string()
    assert "osc.x" in f.message[2] and "divergence limit" in f.message[2]
    assert f.attempts[3] == 2 and "died" in f.message[3]
    assert "--timeout 5 s" in f.message[4]
    for i in (0, 1, 5):
        ref = simulate(faulty_ssp, divergence_limit=1e3, parameters=cases[i])
        assert f.x1[i] == ref["osc.x"][-1]
    assert f.x1[2:5].isna().all()
    assert table.summary().startswith(
        "6 cases (6 run now, 0 from the store): 3 ok, 1 fault, 1 timeout, 1 crashed")


def test_resume_after_sigkill_runs_only_the_missing_cases(example_ssp, dask_cluster, tmp_path):
    argv = [sys.executable, "-m", "dobsim", "sweep", str(example_ssp), "--seeds", "1-10",
            "--stop", "0.3", "--metric", "maxabs(plant.x)", "--scheduler", dask_cluster, "-q"]
    out = tmp_path / "killed"
    driver = subprocess.Popen(argv + ["--out", str(out)], env=ENV, start_new_session=True,
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 90
    while len(list((out / "cases").glob("*.parquet"))) < 2 and driver.poll() is None \
            and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(driver.pid, signal.SIGKILL)
    driver.wait()
    assert not (out / "cases.parquet").exists()
    done = len(campaign.load_cases(out))  # finished cases are readable before compaction
    assert 2 <= done < 10, driver.stderr.read().decode()

    cases = design.build(seeds_=["1-10"])
    resumed = campaign.run(example_ssp, cases, {"stop": 0.3}, out, scheduler=dask_cluster,
                           metrics=["maxabs(plant.x)"], progress=False)
    assert resumed.ran == 10 - done and resumed.reused == done
    whole = campaign.run(example_ssp, cases, {"stop": 0.3}, tmp_path / "whole", scheduler=dask_cluster,
                         metrics=["maxabs(plant.x)"], progress=False, ship="path")
    keep = [c for c in whole.frame.columns if c not in ("wall_time", "worker", "attempts")]
    pd.testing.assert_frame_equal(resumed.frame[keep], whole.frame[keep])
    assert list(whole.frame["noise.seed"]) == list(range(1, 11))
    assert whole.frame.worker.str.startswith("tcp://127.0.0.1:").all()


def _ssv(path, **values):
    params = "".join(f'<ssv:Parameter name="{k.replace("__", ".")}"><ssv:Real value="{v}"/></ssv:Parameter>'
                     for k, v in values.items())
    path.write_text('<?xml version="1.0" encoding="UTF-8"?><ssv:ParameterSet '
                    'xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
                    f'version="1.0" name="{path.stem}"><ssv:Parameters>{params}</ssv:Parameters>'
                    '</ssv:ParameterSet>')
    return path


def test_uploaded_ssv_sets_error_status_and_retry_failed(example_ssp, dask_cluster, tmp_path):
    a, b = _ssv(tmp_path / "a.ssv", controller__kp=8), _ssv(tmp_path / "b.ssv", controller__kp=32)
    cases = campaign.product(campaign.ssv_sets(a, b), campaign.seeds([3], "noise.seed")) \
        + [{"noise.seed": 1.5}]
    run = lambda **kw: campaign.run(example_ssp, cases, {"stop": 0.2}, tmp_path / "c", progress=False,
                                    scheduler=dask_cluster, metrics=["final(plant.x)"], **kw)
    try:  # a value the FMU refuses: "fault" if simulate() raises SimulationError, else "error"
        simulate(example_ssp, stop=0.2, parameters=cases[2])
    except Exception as err:
        expected = "fault" if isinstance(err, SimulationError) else "error"
    table = run()  # workers get the archive and the .ssv files as bytes
    assert list(table.frame.status) == ["ok", "ok", expected] and table.frame.ssv[0] == str(a)
    assert "noise" in table.frame.message[2] and "seed" in table.frame.message[2]
    for i, f in enumerate((a, b)):
        ref = simulate(example_ssp, stop=0.2, ssv=[f], parameters={"noise.seed": 3})
        assert table.frame["final(plant.x)"][i] == ref["plant.x"][-1]
    assert run().ran == 0
    assert run(retry_failed=True).ran == 1


# --- bad input: one line, before any case runs ----------------------------------------------
@pytest.mark.parametrize("args, culprit", [
    (["--grid", "controller.kpp=1,2"], 'component "controller" has no variable "kpp"'),
    ([], "design: empty"),
    (["--range", "plant.c=0:1:0"], "n must be an integer >= 1"),
    (["--grid", "controller.kp=1", "--scheduler", "tcp://127.0.0.1:9"], "scheduler tcp://127.0.0.1:9"),
    (["--grid", "controller.kp=1", "--metric", "rms(plant.y)"], "no signal 'plant.y'"),
    (["--grid", "controller.kp=1", "--metric", "rms(__import__('os'))"], "is not a component.variable"),
    (["--seeds", "plant.m=1-3", "--zip", "--grid", "controller.kp=1,2"], "differ in length"),
])
def test_bad_input_is_one_line_before_any_case(example_ssp, tmp_path, capsys, args, culprit):
    out = tmp_path / "c"
    assert main(["sweep", str(example_ssp), "--stop", "0.1", "--out", str(out), "-q"] + args) == 2
    err = capsys.readouterr().err.strip()
    assert culprit in err and len(err.splitlines()) == 1 and err.startswith("error: ")
    assert not (out / "cases").exists()


# --- design and metrics ---------------------------------------------------------------------
def test_design_builders():
    g = campaign.grid({"a.x": [1, 2, 3], "b.y": [10, 20]})
    assert len(g) == 6 and g[0] == {"a.x": 1, "b.y": 10} and g[1] == {"a.x": 1, "b.y": 20}
    logs = [c["a.x"] for c in campaign.span("a.x", 1e-4, 1e-2, 3, log=True)]
    assert logs == pytest.approx([1e-4, 1e-3, 1e-2])
    box = {"a.x": (0, 1), "b.y": (10, 20)}
    s1, s2 = campaign.lhs(box, 8, seed=3), campaign.lhs(box, 8, seed=3)
    assert s1 == s2 and s1 != campaign.lhs(box, 8, seed=4)
    strata = sorted(int(c["a.x"] * 8) for c in s1)  # one point per eighth: a Latin hypercube
    assert strata == list(range(8)) and all(10 <= c["b.y"] <= 20 for c in s1)
    assert len(campaign.sobol({"a.x": (0, 1)}, 16, seed=1)) == 16
    assert design.parse_seeds("1-3,7") == ("*.seed", [1, 2, 3, 7])
    assert design.parse_seeds("noise.seed=5") == ("noise.seed", [5])
    z = campaign.zipped(campaign.span("a.x", 0, 1, 3), campaign.seeds([4, 5, 6]))
    assert z[2] == {"a.x": 1.0, "*.seed": 6}
    both = design.build(grids=["a.x=1,2"], ssv=["p.ssv,q.ssv+r.ssv"])
    assert both[3] == {"a.x": 2, "ssv": ("q.ssv", "r.ssv")} and both.spec["ssv"] == ["p.ssv,q.ssv+r.ssv"]
    assert len(design.build(ranges=["a.x=0:1", "b.y=1:100:log"], sample="sobol", n_samples=8)) == 8
    for bad in (lambda: design.build(ranges=["a.x=0:1"]), lambda: campaign.span("a.x", 0, 1, 0),
                lambda: design.parse_grid("a.x=1,b"), lambda: campaign.grid({"ax": [1]})):
        with pytest.raises(design.DesignError):
            bad()


def test_design_file(tmp_path):
    f = tmp_path / "d.toml"
    f.write_text('grid = ["controller.kp=8,16"]\nrange = ["plant.c=0.1:1:3:log"]\n')
    cases = design.load(f)
    assert len(cases) == 6 and cases[-1] == {"controller.kp": 16, "plant.c": pytest.approx(1.0)}
    f.write_text('grids = ["controller.kp=8"]\n')
    with pytest.raises(design.DesignError, match="unknown key"):
        design.load(f)


def test_metrics_against_numpy(example_ssp):
    res = _single(example_ssp, {}, stop=1.0)
    t, x = res.time, res["plant.x"]
    w = (t >= 0.3) & (t < 0.8)
    expect = {"maxabs": np.max(np.abs(x[w])), "max": x[w].max(), "min": x[w].min(), "mean": x[w].mean(),
              "rms": np.sqrt(np.mean(x[w] ** 2)), "final": x[w][-1], "tv": np.abs(np.diff(x[w])).sum()}
    for func, value in expect.items():
        assert metrics.parse(f"{func}(plant.x, t>=0.3, t<0.8)").evaluate(t, x) == value
    m = metrics.parse("ts = settle(plant.x, 0.05, 0.1)")
    inside = [k for k in range(len(t)) if t[k] >= 0.1 and np.all(np.abs(x[k:] - x[-1]) <= 0.05)]
    assert m.name == "ts" and m.evaluate(t, x) == t[inside[0]] - 0.1 > 0
    assert np.isnan(metrics.parse("max(plant.x, t>5)").evaluate(t, x))
    for bad in ("plant.x", "exp(plant.x)", "max(plant.x, t=>1)", "settle(plant.x)", "max(plant.x, 3)"):
        with pytest.raises(metrics.MetricError):
            metrics.parse(bad)


# --- plots ----------------------------------------------------------------------------------
def test_plot_of_cases_line_and_heat_map(grid_campaign, tmp_path, capsys):
    _, out = grid_campaign
    line, heat = tmp_path / "line.png", tmp_path / "heat.png"
    cases = str(out / "cases.parquet")
    assert main(["plot", cases, "--x", "controller.kp", "--y", "e", "-o", str(line)]) == 0
    assert main(["plot", cases, "--x", "controller.kp", "--x", "controller.kd", "--y", "e",
                 "-o", str(heat)]) == 0
    for png in (line, heat):
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    capsys.readouterr()
    assert main(["plot", cases, "--x", "plant.q", "--y", "e"]) == 2
    assert "no column(s) plant.q" in capsys.readouterr().err


def test_plot_of_a_kept_run_and_of_cases_without_axes(grid_campaign, tmp_path, capsys):
    _, out = grid_campaign
    run = sorted((out / "runs").glob("*.parquet"))[0]
    assert main(["plot", str(run), "plant.x", "controller.F", "--same-axes", "-o", str(tmp_path / "r.png")]) == 0
    assert (tmp_path / "r.png").read_bytes()[:4] == b"\x89PNG"
    capsys.readouterr()
    assert main(["plot", str(out / "cases.parquet")]) == 2
    assert "cases.parquet: a campaign's table of cases, not a run's results: plot a metric with --x PARAM " \
           "--y METRIC" in capsys.readouterr().err
