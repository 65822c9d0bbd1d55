"""Which third-party tool runs which dobsim artefact: the table of docs/tools.md, measured.

    python benchmarks/tools_table.py [--build build] [--steps 100] [--tools fmpy,ecos,...] [--json out.json]
    python benchmarks/tools_table.py --build build --write docs/tools.md   # refresh the docs' table

Runs every artefact of a `dobsim build` folder in every tool, for real, and prints the table as
markdown (a cell: artefacts that passed / artefacts, and the first error line of the first
failure), then every failure with its error line. Columns: the FMI 2.0 FMUs (fmus/), the FMI
3.0 FMUs (fmus3/), the systems with FMI 2.0 components (ssp/, SSP 1.0) and those with FMI 3.0
components (ssp3/), split into the SSP 1.0 and the SSP 2.0 archives. Tools:

* fmpy: ``fmpy.simulate_fmu`` (FMUs), ``fmpy.ssp.simulation.simulate_ssp`` (systems);
* ecos (ecospy): an FMU as a one-model ``EcosSimulationStructure``, a system from its .ssp;
* libcosim (libcosimpy): an FMU as a ``CosimLocalSlave``, a system by ``from_ssp_file``;
* the Modelica FMU Compliance Checker (``fmuCheck.linux64`` on PATH), FMUs only, when installed;
* dobsim itself, for reference: ``orchestrator.simulate`` on the systems (it runs FMUs only
  inside a system).

An artefact passes when the tool loads it, initialises it, takes --steps steps of the FMU's
DefaultExperiment stepSize (the system's dobsim master step; 1 ms if none) on its default start
values and parameters, and every output it reads is finite. An FMU run in ecos or libcosim must
also give every float output (each element of an array) equal to fmpy's after the same steps
(to 1e-9 relative): the FMU alone has no convention to differ in. Systems are not compared (the
tools' masters differ on purpose: docs/interop.md). Each run is a process of its own, so a
crash or a hang (120 s) fails that artefact only.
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
BEGIN, END = "<!-- tools_table.py: begin -->", "<!-- tools_table.py: end -->"
CELL = 170  # characters of an error line shown in a table cell
DEFAULT_STEP = 1e-3
COLUMNS = (
    ("fmi2", "FMI 2.0 FMU"),
    ("fmi3", "FMI 3.0 FMU"),
    ("ssp-fmi2", "SSP 1.0, FMI 2.0 components"),
    ("ssp1-fmi3", "SSP 1.0, FMI 3.0 components"),
    ("ssp2-fmi3", "SSP 2.0, FMI 3.0 components"),
)
TOOLS = ("fmpy", "ecos", "libcosim", "fmucheck", "dobsim")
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


def fmpy_reference(fmu, n):
    """({output name: fmpy's value after n steps (array for an FMI 3.0 array)}, step)."""
    import fmpy
    from fmpy import read_model_description
    md = read_model_description(str(fmu), validate=False)
    names = [v.name for v in md.modelVariables if v.causality == "output" and v.type in REAL]
    h = fmu_step(fmu)
    res = fmpy.simulate_fmu(str(fmu), stop_time=n * h, output_interval=h, output=names)
    return {name: res[name][-1] for name in names}, h


def agree(got, ref):
    """Raise naming the first output where the tool's value (None: not readable) is not fmpy's."""
    import numpy as np
    for name, want in ref.items():
        value = got.get(name)
        if value is None:
            raise RuntimeError(f"output {name} not readable")
        value, want = np.asarray(value, dtype=float), np.asarray(want, dtype=float)
        if value.shape != want.shape:
            raise RuntimeError(f"output {name}: {value.size} value(s) read, {want.size} in the FMU "
                               f"({np.array2string(value, precision=6)} vs fmpy {np.array2string(want, precision=6)})")
        if not np.allclose(value, want, rtol=1e-9, atol=1e-9):
            raise RuntimeError(f"output {name}: {np.array2string(value, precision=9)} vs fmpy "
                               f"{np.array2string(want, precision=9)}")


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
    """{name: value} of the named real properties after n steps."""
    if not sim.init():
        raise RuntimeError("EcosSimulation.init returned false")
    sim.step(n)
    if abs(sim.get_time() - n * h) > 1e-9 * n * h:
        raise RuntimeError(f"time {sim.get_time()} after {n} steps of {h}")
    values = {name: sim.get_real(name) for name in names}
    finite(values, "outputs")
    return values


def ecos_fmu(fmu, n):
    from ecospy import EcosSimulation, EcosSimulationStructure
    ref, h = fmpy_reference(fmu, n)
    structure = EcosSimulationStructure()
    structure.add_model("m", str(fmu))
    with EcosSimulation(structure=structure, step_size=h) as sim:
        got = ecos_run(sim, n, h, [f"m::{name}" for name in ref])  # ecospy reads one value per name
    agree({name[3:]: value for name, value in got.items()}, ref)


def ecos_ssp(ssp, n):
    from ecospy import EcosSimulation
    h = ssp_step(ssp)
    with EcosSimulation(ssp_path=str(ssp), step_size=h) as sim:
        ecos_run(sim, n, h, ssp_outputs(ssp))


def libcosim_run(ex, n):
    """{"slave.variable": value} of every real output after n steps."""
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
    return values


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
    ref, h = fmpy_reference(fmu, n)
    ex = CosimExecution.from_step_size(round(h * 1e9))
    slave = CosimLocalSlave(fmu_path=str(fmu), instance_name="m")
    if not slave.ptr() or ex.add_local_slave(slave) < 0:
        raise RuntimeError(libcosim_error())
    got = libcosim_run(ex, n)
    agree({name[2:]: value for name, value in got.items()}, ref)


def libcosim_ssp(ssp, n):
    from libcosimpy.CosimExecution import CosimExecution
    quiet_libcosim()
    try:
        ex = CosimExecution.from_ssp_file(str(ssp), step_size=round(ssp_step(ssp) * 1e9))
    except AssertionError:
        raise RuntimeError(libcosim_error()) from None
    libcosim_run(ex, n)


def fmucheck():
    """The FMU Compliance Checker executable, or None."""
    return shutil.which("fmuCheck.linux64") or shutil.which("fmuCheck")


def fmucheck_fmu(fmu, n):
    with tempfile.TemporaryDirectory() as tmp:
        run = subprocess.run([fmucheck(), "-n", str(n + 1), "-h", repr(fmu_step(fmu)), "-s", repr(n * fmu_step(fmu)),
                              "-o", os.path.join(tmp, "out.csv"), str(fmu)], check=False, capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(next((line for line in (run.stderr + run.stdout).splitlines() if "ERROR" in line),
                                f"exit {run.returncode}"))


def dobsim_ssp(ssp, n):
    import warnings

    from dobsim.orchestrator import simulate
    h = ssp_step(ssp)
    with tempfile.TemporaryDirectory() as out, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # open inputs and the like are announced; irrelevant here
        res = simulate(ssp, step=h, stop=n * h, out_dir=out)
    if len(res.time) != n + 1:
        raise RuntimeError(f"{len(res.time)} rows, expected {n + 1}")
    finite({name: res[name] for name in res.names}, "signals")


RUNNERS = {("dobsim", "ssp"): dobsim_ssp, ("fmpy", "fmu"): fmpy_fmu, ("fmpy", "ssp"): fmpy_ssp, ("ecos", "fmu"): ecos_fmu,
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
    line = re.sub(r"\{http://ssp-standard\.org/SSP1/SystemStructure(Description|Common|ParameterValues)\}",
                  lambda m: {"Description": "ssd:", "Common": "ssc:", "ParameterValues": "ssv:"}[m[1]], line)
    return re.sub(r"(?<![\w:/.])(/[\w.+-]+)+/([\w.+-]+)", r"\2", line)[:300]


def run_one(tool, path, n):
    try:
        run = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", tool, str(path), "--steps", str(n)],
                             check=False, capture_output=True, text=True, timeout=TIMEOUT, cwd=tempfile.gettempdir())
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
                results[(tool, column)] = "not installed" if column in ("fmi2", "fmi3") else "(FMUs only)"
                continue
            if tool == "dobsim" and not column.startswith("ssp"):
                results[(tool, column)] = "(systems only)"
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
    if fail is None:
        return text
    short = fail if len(fail) <= CELL else fail[:CELL - 1] + "…"
    return f"{text}: `{short.replace('|', '/')}`"


def pattern(error):
    """An error line with the artefact's own names and values taken out, to group failures by cause."""
    error = re.sub(r"[\w-]+\.(fmu|so)\b", r"*.\1", error)
    if error.startswith("RuntimeError: output "):
        error = re.sub(r" \(.*$", "", re.sub(r"^RuntimeError: output [^:]+:", "RuntimeError: output *:", error))
        error = re.sub(r"\b\d+\b", "#", error)
    return error


def versions():
    from importlib.metadata import PackageNotFoundError, version
    out = []
    for package in ("fmpy", "ecospy", "libcosimpy"):
        try:
            out.append(f"{package} {version(package)}")
        except PackageNotFoundError:
            out.append(f"{package} not installed")
    return ", ".join(out)


def markdown(results, tools, n):
    lines = [f"{versions()}; {n} steps per artefact.", "",
             f"| tool | {' | '.join(title for _, title in COLUMNS)} |", "|---" * (len(COLUMNS) + 1) + "|"]
    for tool in tools:
        lines.append(f"| {tool} | " + " | ".join(cell(results[(tool, c)]) for c, _ in COLUMNS) + " |")
    lines += ["", f"Failures ({n} steps each; artefact: first error line):", ""]
    for tool in tools:
        for column, title in COLUMNS:
            rows = results[(tool, column)]
            if isinstance(rows, str):
                continue
            errors = Counter(pattern(o["error"]) for _, o in rows if not o["ok"])
            for error, count in errors.most_common():
                failed = [(name, o["error"]) for name, o in rows if not o["ok"] and pattern(o["error"]) == error]
                shown = ", ".join(name for name, _ in failed[:4]) + (f" and {count - 4} more" if count > 4 else "")
                lines.append(f"* {tool}, {title}: {count}x, e.g. `{failed[0][1]}` ({shown})")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", type=Path, default=ROOT / "build", help="a `dobsim build --out` folder")
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--tools", default=",".join(TOOLS), help=f"comma-separated, of {', '.join(TOOLS)}")
    ap.add_argument("--json", type=Path, help="also write every outcome here")
    ap.add_argument("--write", type=Path, metavar="MD",
                    help=f"put the table between the lines {BEGIN!r} and {END!r} of this markdown file")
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
    table = markdown(results, tools, args.steps)
    if args.write:
        text = args.write.read_text()
        head, begin, rest = text.partition(BEGIN)
        _, end, tail = rest.partition(END)
        if not (begin and end):
            ap.error(f"{args.write}: expected the lines {BEGIN!r} and {END!r} around the table")
        args.write.write_text(f"{head}{BEGIN}\n{table}\n{END}{tail}")
    print(table)


if __name__ == "__main__":
    main()
