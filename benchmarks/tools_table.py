"""Which third-party tool runs which dobsim artefact: the table of docs/tools.md, measured.

    python benchmarks/tools_table.py [--build build] [--steps 100] [--tools fmpy,ecos,...] [--json out.json]

Runs every artefact of a `dobsim build` folder in every tool, for real, and prints the table as
markdown (a cell: artefacts that passed / artefacts, and the first error line of the first
failure), then every failure with its error line. Columns: the FMI 2.0 FMUs (fmus/), the FMI
3.0 FMUs (fmus3/), the systems with FMI 2.0 components (ssp/, SSP 1.0) and those with FMI 3.0
components (ssp3/), split into the SSP 1.0 and the SSP 2.0 archives. Tools:

* fmpy: ``fmpy.simulate_fmu`` (FMUs), ``fmpy.ssp.simulation.simulate_ssp`` (systems);
* ecos (ecospy): an FMU as a one-model ``EcosSimulationStructure``, a system from its .ssp;
* libcosim (libcosimpy): an FMU as a ``CosimLocalSlave``, a system by ``from_ssp_file``;
* the Modelica FMU Compliance Checker (``fmuCheck.linux64`` on PATH), FMUs only, when installed.

An artefact passes when the tool loads it, initialises it, takes --steps steps of the FMU's
DefaultExperiment stepSize (the system's dobsim master step; 1 ms if none) on its default start
values and parameters, and every output it reads is finite. Each run is a process of its own,
so a crash or a hang (120 s) fails that artefact only.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import zipfile
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MARK = "@@tools_table "
TIMEOUT = 120.0
DEFAULT_STEP = 1e-3
COLUMNS = (
    ("fmi2", "FMI 2.0 FMU"),
    ("fmi3", "FMI 3.0 FMU"),
    ("ssp-fmi2", "SSP 1.0, FMI 2.0 components"),
    ("ssp1-fmi3", "SSP 1.0, FMI 3.0 components"),
    ("ssp2-fmi3", "SSP 2.0, FMI 3.0 components"),
)
TOOLS = ("fmpy", "ecos", "libcosim", "fmucheck")
REAL = ("Real", "Float64", "Float32")


# --- what to run -----------------------------------------------------------------------------
def ssd_of(ssp):
    from lxml import etree
    with zipfile.ZipFile(ssp) as z:
        return etree.fromstring(z.read("SystemStructure.ssd"), etree.XMLParser(resolve_entities=False))


def artefacts(build):
    """{column: [path, ...]} of a build folder."""
    out = {"fmi2": sorted((build / "fmus").glob("*.fmu")), "fmi3": sorted((build / "fmus3").glob("*.fmu")),
           "ssp-fmi2": sorted((build / "ssp").glob("*/*.ssp")), "ssp1-fmi3": [], "ssp2-fmi3": []}
    for ssp in sorted((build / "ssp3").glob("*/*.ssp")):
        out["ssp2-fmi3" if ssd_of(ssp).get("version", "").startswith("2") else "ssp1-fmi3"].append(ssp)
    return out


def fmu_step(fmu):
    from fmpy import read_model_description
    exp = read_model_description(str(fmu), validate=False).defaultExperiment
    return float(exp.stepSize) if exp is not None and exp.stepSize else DEFAULT_STEP


def ssp_step(ssp):
    """The dobsim master step of the system (org.dobsim.master annotation), else 1 ms."""
    for master in ssd_of(ssp).iter("{*}Master"):
        if master.get("step"):
            return float(master.get("step"))
    return DEFAULT_STEP


def ssp_outputs(ssp):
    """['component::connector'] of the SSD's real output connectors (ecos reads by these names)."""
    return [f"{comp.get('name')}::{con.get('name')}" for comp in ssd_of(ssp).iter("{*}Component")
            for con in comp.iter("{*}Connector")
            if con.get("kind") == "output" and any(con.find(f"{{*}}{t}") is not None for t in REAL)]


def finite(values, what):
    import numpy as np
    bad = [name for name, v in values.items() if not np.all(np.isfinite(np.asarray(v, dtype=float)))]
    if bad:
        raise RuntimeError(f"{what}: non-finite {', '.join(bad[:3])}")


# --- the tools, each run in a child process -----------------------------------------------------
def fmpy_fmu(fmu, n):
    import fmpy
    h = fmu_step(fmu)
    res = fmpy.simulate_fmu(str(fmu), stop_time=n * h, output_interval=h)
    if len(res) != n + 1:
        raise RuntimeError(f"{len(res)} rows, expected {n + 1}")
    finite({k: res[k] for k in res.dtype.names if res[k].dtype.kind in "fiub"}, "outputs")


def fmpy_ssp(ssp, n):
    from fmpy.ssp.simulation import simulate_ssp
    h = ssp_step(ssp)
    res = simulate_ssp(str(ssp), stop_time=n * h, step_size=h)
    finite({k: res[k] for k in res.dtype.names if res[k].dtype.kind in "fiub"}, "outputs")


def ecos_run(sim, n, h, names):
    if not sim.init():
        raise RuntimeError("EcosSimulation.init returned false")
    sim.step(n)
    if abs(sim.get_time() - n * h) > 1e-9 * n * h:
        raise RuntimeError(f"time {sim.get_time()} after {n} steps of {h}")
    finite({name: sim.get_real(name) for name in names}, "outputs")


def ecos_fmu(fmu, n):
    from ecospy import EcosSimulation, EcosSimulationStructure
    from fmpy import read_model_description
    md = read_model_description(str(fmu), validate=False)
    names = [f"m::{v.name}" for v in md.modelVariables if v.causality == "output" and v.type in REAL]
    structure = EcosSimulationStructure()
    structure.add_model("m", str(fmu))
    h = fmu_step(fmu)
    with EcosSimulation(structure=structure, step_size=h) as sim:
        ecos_run(sim, n, h, names)


def ecos_ssp(ssp, n):
    from ecospy import EcosSimulation
    h = ssp_step(ssp)
    with EcosSimulation(ssp_path=str(ssp), step_size=h) as sim:
        ecos_run(sim, n, h, ssp_outputs(ssp))


def libcosim_run(ex, n):
    from libcosimpy.CosimEnums import CosimVariableCausality, CosimVariableType
    from libcosimpy.CosimObserver import CosimObserver
    obs = CosimObserver.create_last_value()
    ex.add_observer(obs)
    if not ex.step(n):
        raise RuntimeError(f"step failed: {libcosim_error()}")
    values = {}
    for info in ex.slave_infos():
        refs = [v for v in ex.slave_variables(info.index) if v.causality == CosimVariableCausality.OUTPUT.value
                and v.type == CosimVariableType.REAL.value]
        if refs:
            for v, value in zip(refs, obs.last_real_values(info.index, [v.reference for v in refs])):
                values[f"{info.name.decode()}.{v.name.decode()}"] = value
    finite(values, "outputs")


def libcosim_error():
    from libcosimpy._internal import get_last_error_message
    return get_last_error_message()


def quiet_libcosim():
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    log_output_level(CosimLogLevel.ERROR)


def libcosim_fmu(fmu, n):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimSlave import CosimLocalSlave
    quiet_libcosim()
    ex = CosimExecution.from_step_size(int(round(fmu_step(fmu) * 1e9)))
    slave = CosimLocalSlave(fmu_path=str(fmu), instance_name="m")
    if not slave.ptr() or ex.add_local_slave(slave) < 0:
        raise RuntimeError(libcosim_error())
    libcosim_run(ex, n)


def libcosim_ssp(ssp, n):
    from libcosimpy.CosimExecution import CosimExecution
    quiet_libcosim()
    try:
        ex = CosimExecution.from_ssp_file(str(ssp), step_size=int(round(ssp_step(ssp) * 1e9)))
    except AssertionError:
        raise RuntimeError(libcosim_error()) from None
    libcosim_run(ex, n)


def fmucheck():
    """The FMU Compliance Checker executable, or None."""
    return shutil.which("fmuCheck.linux64") or shutil.which("fmuCheck")


def fmucheck_fmu(fmu, n):
    with tempfile.TemporaryDirectory() as tmp:
        run = subprocess.run([fmucheck(), "-n", str(n + 1), "-h", repr(fmu_step(fmu)), "-s", repr(n * fmu_step(fmu)),
                              "-o", os.path.join(tmp, "out.csv"), str(fmu)], capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(next((line for line in (run.stderr + run.stdout).splitlines() if "ERROR" in line),
                                f"exit {run.returncode}"))


RUNNERS = {("fmpy", "fmu"): fmpy_fmu, ("fmpy", "ssp"): fmpy_ssp, ("ecos", "fmu"): ecos_fmu,
           ("ecos", "ssp"): ecos_ssp, ("libcosim", "fmu"): libcosim_fmu, ("libcosim", "ssp"): libcosim_ssp,
           ("fmucheck", "fmu"): fmucheck_fmu}


def child(tool, path, n):
    """Run one artefact in one tool; print the outcome as a marked JSON line."""
    try:
        RUNNERS[(tool, Path(path).suffix[1:])](Path(path), n)
        outcome = {"ok": True}
    except Exception as err:  # any failure of the tool is the measurement
        outcome = {"ok": False, "error": first_line(f"{type(err).__name__}: {err}")}
    sys.stdout.flush()
    print(MARK + json.dumps(outcome), flush=True)


# --- the parent ---------------------------------------------------------------------------------
def first_line(text):
    """The first non-empty line (with the next when it ends in ':'), without temporary folders
    and this machine's paths."""
    lines = [s.strip() for s in str(text).splitlines() if s.strip()] or [""]
    line = " ".join(lines[:2]) if lines[0].endswith(":") else lines[0]
    line = re.sub(r"/tmp/[^\s'\"]*/", "", line)  # the tool's unpacking folder
    return re.sub(r"(?<![\w:/.])(/[\w.+-]+)+/([\w.+-]+)", r"\2", line)[:300]


def run_one(tool, path, n):
    try:
        run = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", tool, str(path), "--steps", str(n)],
                             capture_output=True, text=True, timeout=TIMEOUT, cwd=tempfile.gettempdir())
    except subprocess.TimeoutExpired:
        return {"ok": False, "error": f"no answer within {TIMEOUT:.0f} s"}
    for line in run.stdout.splitlines():
        if line.startswith(MARK):
            return json.loads(line[len(MARK):])
    code = f"signal {-run.returncode}" if run.returncode < 0 else f"exit {run.returncode}"
    return {"ok": False, "error": f"crashed ({code}): {first_line(run.stderr.splitlines()[-1] if run.stderr else '')}"}


def measure(build, tools, n, progress=print):
    """{(tool, column): [(artefact name, outcome)]}, or a string when the tool cannot run that column."""
    files = artefacts(build)
    results = {}
    for tool in tools:
        for column, _ in COLUMNS:
            if tool == "fmucheck" and (not fmucheck() or column.startswith("ssp")):
                results[(tool, column)] = "not installed" if not fmucheck() else "FMUs only"
                continue
            rows = []
            for path in files[column]:
                rows.append((f"{path.parent.name}/{path.name}", run_one(tool, path, n)))
                progress(f"{tool} {column} {rows[-1][0]}: {'ok' if rows[-1][1]['ok'] else rows[-1][1]['error']}")
            results[(tool, column)] = rows
    return results


def cell(rows):
    if isinstance(rows, str):
        return rows
    passed = sum(o["ok"] for _, o in rows)
    text = f"{passed}/{len(rows)}"
    fail = next((o["error"] for _, o in rows if not o["ok"]), None)
    return text if fail is None else f"{text}: `{fail.replace('|', '/')}`"


def markdown(results, tools, n):
    lines = [f"| tool | {' | '.join(title for _, title in COLUMNS)} |", "|---" * (len(COLUMNS) + 1) + "|"]
    for tool in tools:
        lines.append(f"| {tool} | " + " | ".join(cell(results[(tool, c)]) for c, _ in COLUMNS) + " |")
    lines += ["", f"Failures ({n} steps each; artefact: first error line):", ""]
    for tool in tools:
        for column, title in COLUMNS:
            rows = results[(tool, column)]
            if isinstance(rows, str):
                continue
            errors = Counter(o["error"] for _, o in rows if not o["ok"])
            for error, count in errors.most_common():
                names = [name for name, o in rows if not o["ok"] and o["error"] == error]
                shown = ", ".join(names[:4]) + (f" and {len(names) - 4} more" if len(names) > 4 else "")
                lines.append(f"* {tool}, {title}: {count}x `{error}` ({shown})")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", type=Path, default=ROOT / "build", help="a `dobsim build --out` folder")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--tools", default=",".join(TOOLS), help=f"comma-separated, of {', '.join(TOOLS)}")
    ap.add_argument("--json", type=Path, help="also write every outcome here")
    ap.add_argument("--child", nargs=2, metavar=("TOOL", "PATH"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        return child(*args.child, args.steps)
    tools = [t for t in args.tools.split(",") if t]
    unknown = set(tools) - set(TOOLS)
    if unknown:
        ap.error(f"unknown tool(s) {', '.join(sorted(unknown))}; expected some of {', '.join(TOOLS)}")
    if not (args.build / "fmus").is_dir():
        ap.error(f"{args.build}: expected a `dobsim build --out` folder with fmus/ (and fmus3/, ssp/, ssp3/)")
    results = measure(args.build, tools, args.steps, progress=lambda msg: print(msg, file=sys.stderr, flush=True))
    if args.json:
        args.json.write_text(json.dumps({f"{t} {c}": r for (t, c), r in results.items()}, indent=1))
    print(markdown(results, tools, args.steps))


if __name__ == "__main__":
    main()
