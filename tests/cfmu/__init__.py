"""Third-party-style FMI 2.0 and FMI 3.0 co-simulation FMUs written in C, compiled at test time.

Each FMI 2.0 model is ``models/<Name>.c`` (its variables, start values, get/set and step — the
parts of a Reference-FMUs model) plus ``models/<Name>.xml`` (its modelDescription.xml, written
by hand as a third-party tool would ship it); ``fmi2.c`` implements every FMI 2.0 function once
over the model's descriptor (``cfmu.h``). The FMI 3.0 models are ``models3/<Name>.c|xml`` over
``fmi3.c`` / ``cfmu3.h`` in the same way. :func:`build` / :func:`build3` compile one model with
the system C compiler against the FMI headers that fmpy ships and zip it into ``<Name>.fmu``.

    from cfmu import build, build_all        # in tests/ (pytest puts tests/ on sys.path);
    fmu = build("Counter", tmp_path)         # from the repository root: tests.cfmu
    fmus = build_all(tmp_path)               # {name: Path}; the session fixture is c_fmus
    fmus3 = build_all3(tmp_path)             # the FMI 3.0 ones; the session fixture is c_fmus3

FMI 2.0 models (``MODELS``; value references in brackets; full variable lists in the .xml files):

- ``Counter``: Integer output ``count`` [1] (start 0), +1 per doStep; Real parameter ``t_end``
  [2] (start 1). A doStep at a communication point t >= t_end (up to 1e-9 h) returns
  fmi2Discard with count unchanged; then fmi2GetBooleanStatus(fmi2Terminated) is true and
  fmi2GetRealStatus(fmi2LastSuccessfulTime) is that t (= t_end on a grid that hits it); a
  further doStep is fmi2Error. DefaultExperiment stop 2, stepSize 0.1.
- ``Feedthrough``: inputs ``real_in`` [1], ``int_in`` [2], ``bool_in`` [3], ``string_in``
  [4], ``enum_in`` [5] (Enumeration ``Colour``: red 1, green 2, blue 3), each copied to
  ``real_out`` [11], ``int_out`` [12], ``bool_out`` [13], ``string_out`` [14], ``enum_out``
  [15] (declared direct dependencies; visible right after fmi2Set*). Starts 0, 0, false, "",
  1; strings up to 255 bytes.
- ``Oscillator`` (Model Exchange and Co-Simulation, no ``description`` attributes): states
  ``x`` [1] (output, position) and ``v`` [2], derivatives ``der(x)`` [3], ``der(v)`` [4];
  input ``F`` [5]; parameters ``m`` [6], ``c`` [7], ``k`` [8]. m x'' + c x' + k x = F, starts
  x 1, v 0, F 0, m 1, c 0.5, k 4. A Co-Simulation step is one classical Runge-Kutta (RK4) step
  over h with F held constant (within 1e-8 of the analytic solution at h = 0.01 over 10 s).
  Output x declares dependencies="" (a state: no input); InitialUnknowns der(x), der(v).
- ``NoDeps``: input ``u`` [1]; outputs ``y`` [2] (lag y' = (u - y)/T, start 0) and ``z`` [3]
  (z = k u); parameters ``T`` [4] (1), ``k`` [5] (2). Outputs carry no ``dependencies``
  attribute (FMI 2.0: each depends on every input).
- ``Crash``: Real output ``y`` [1] = time reached (start 0); parameter ``t_crash`` [2] (start
  0.5): a doStep at t >= t_crash logs (fmi2Fatal) and calls abort() (SIGABRT).
- ``Hang``: Real output ``y`` [1] = time reached (start 0); parameter ``t_hang`` [2] (start
  0.5): a doStep at t >= t_hang logs (fmi2Warning) and sleeps forever (ctypes releases the
  GIL meanwhile). Crash and Hang: DefaultExperiment stop 1, stepSize 0.1.
- ``Gain``: input ``u`` [1], output ``y`` [2] = k u (dependency on u), parameter ``k`` [3] (-1).
- ``Lag``: input ``u`` [1], output ``y`` [2] (start 1, depends on no input), parameter ``T``
  [3] (1); y' = (u - y)/T stepped exactly for u held constant: y += (u - y)(1 - exp(-h/T)).

- ``Stair``: Integer output ``counter`` [1] = 1 + floor(t); parameter ``t_end`` [2] (9). The
  doStep whose interval reaches t_end integrates to t_end and returns fmi2Discard with
  fmi2Terminated true and fmi2LastSuccessfulTime = t_end (the Reference-FMUs' Stair).
  DefaultExperiment stop 10, stepSize 0.2.
- ``Vector``: a vector input flattened into scalars ``u[1]`` [1], ``u[2]`` [2], ``u[3]`` [3]
  (starts 1 2 3), as FMI 2.0 FMUs (pythonfmu's) carry vectors; output ``y`` [4] = their sum
  (depends on each). DefaultExperiment stop 1, stepSize 0.1.
- ``Once``: Gain's variables and behaviour, with canBeInstantiatedOnlyOncePerProcess: a second
  fmi2Instantiate while an instance of the same loaded library is alive returns NULL (logged).
- ``Leak``: Gain's variables and behaviour; every instantiation maps memory it never unmaps
  (8 memory maps), as an FMU leaking per instance would (campaign workers' map safety net).

Lag and NoDeps step their lag the same exact way. Gain and Lag (lag.y -> gain.u, gain.y ->
lag.u) close a loop that, with the start values, is negative feedback decaying from y = 1:
a non-trivial, stable loop even in a tool that ignores the SSD's parameter bindings.
DefaultExperiment stepSize: 1 ms for Gain and Lag (benchmarks), 0.01 s NoDeps and Oscillator,
0.1 s for Counter, Feedthrough, Crash and Hang.

FMI 2.0 Model Exchange models (``nx``/``nz``, the ``event`` and ``completed_step`` hooks of
``cfmu.h``): ``BouncingBall`` (ME only; h'' = -g, state event z = h, v := -e v), ``VanDerPol``
and ``Dahlquist`` (ME and CS), ``StairME`` (ME only, no states: time events every second),
``Quit`` (ME only, ends itself in three ways, parameter ``how``) and ``MassSpringDamper`` (ME and
CS, the example system's plant); their .c files say more.

FMI 3.0 models (``MODELS3``): Co-Simulation only, instantiationToken checked,
binaries/x86_64-linux/<name>.so, value reference 0 is the independent variable ``time``;
every function of fmi3FunctionTypes.h is exported (Model Exchange, Scheduled Execution, Event
Mode, clocks, configuration mode and derivatives return fmi3Error, or NULL, with a log line,
unless the model has them: Event Mode with an update hook, clocks with a Clock table);
FMU state get/set/serialise; fmi3DoStep sets earlyReturn and eventHandlingNeeded false and
lastSuccessfulTime; get/set of arrays are row-major copies, nValues checked.

- ``Gain3``: Float64[3] input ``u`` [1] (start 1 -2 3), Float64[3] output ``y`` [2] = k u
  (dependency on u, visible right after fmi3SetFloat64), parameter ``k`` [3] (2), Int32
  output ``count`` [4] (+1 per doStep), Boolean output ``positive`` [5] = y[1] > 0,
  Float64[2, 2] parameter ``M`` [6] (start 1 2 3 4, row-major) and Float64[2] output ``My``
  [7] = M u[1:2]. DefaultExperiment stop 1, stepSize 0.1.
- ``Lag3``: input ``u`` [1] (start 1), output ``y`` [2] (start 0, depends on no input),
  parameter ``T`` [3] (0.5 s, > 0 checked at fmi3ExitInitializationMode); stepped exactly like
  Lag. DefaultExperiment stop 5, stepSize 0.01.
- ``Feedthrough3``: one input and one output of every FMI 3.0 type, each output a copy of its
  input (declared direct dependencies): ``f32_in`` [1] .. ``enum_in`` [14] -> ``f32_out`` [101]
  .. ``enum_out`` [114] for Float32, Float64, Int8, UInt8, Int16, UInt16, Int32, UInt32, Int64,
  UInt64, Boolean, String (up to 255 bytes), Binary (up to 64 bytes), Enumeration ``Colour``
  (red 1, green 2, blue 3; through fmi3Get/SetInt64). Starts 0.5, 1.5, -8, 200, -16000, 60000,
  -2000000000, 4000000000, 2**53 + 1, 18000000000000000000, true, "abc", 00ff10, 2. ``f64_out``
  has an ``<Alias>`` ``f64_alias``. DefaultExperiment stop 1, stepSize 0.1.
- ``Typed3``: Feedthrough3 without Int64, UInt64, String and Binary (the same source compiled
  with NUMBERS_ONLY): the types a float64 holds exactly, which the compiled kernel carries.
- ``Numbers3``: Feedthrough3 without String and Binary (compiled with NO_TEXT): every numeric
  type, Int64 and UInt64 beyond 2^53 included, all of which the compiled kernel carries.
- ``Sampler3``: x' = u (input ``u`` [1], start 1; output ``x`` [2]); every ``period`` [5]
  (0.25 s) a time event sets ``held`` [3] (alias ``sample``) = x and counts ``samples`` [4].
  hasEventMode and mightReturnEarlyFromDoStep: without Event Mode it samples inside its step at
  the event time; with Event Mode it returns eventHandlingNeeded and samples in
  fmi3UpdateDiscreteStates (at the step's end, or, with early return allowed, at the event
  time it returned at). DefaultExperiment stop 1, stepSize 0.1.
- ``Integrators3``: UInt64 structural parameter ``n`` [1] (1 .. 8, start 2) sizes Float64[n]
  input ``u`` [2] (start 1), parameter ``k`` [3] (start 1) and output ``x`` [4]: x' = k u
  (exact for u held); ``total`` [5] = sum of x. DefaultExperiment stop 1, stepSize 0.1.
- ``BouncingBall3`` (``MODELS3_ME``, Model Exchange only, with ``fmi3.c``'s Model Exchange
  functions): models/BouncingBall.c in FMI 3.0, plus output ``v``.
- ``Clocked3``: FMI 3.0 clocks (hasEventMode): periodic input Clock ``tick`` [1]
  (intervalDecimal 0.2, shiftDecimal 0.1) whose ticks count Int32 ``count`` [5] and add the
  input ``u`` [4] (start 1) to ``sum`` [6]; triggered output Clock ``every3`` [2], raised at
  every ``every``-th tick (parameter [9], 3) with ``batches`` [7] = count / every; triggered
  input Clock ``trigger`` [3] counted in ``triggered`` [8]; triggered output Clock ``alarm``
  [10] that doStep raises (eventHandlingNeeded) every ``alarm_every`` [12] (4) steps, counted in
  ``alarms`` [11]. Clocked variables keep their last tick's value; fmi3GetClock reports an
  output clock once; fmi3UpdateDiscreteStates deactivates every clock. DefaultExperiment stop 2,
  stepSize 0.1.
- ``VanDerPol3`` (``MODELS3_ME``, Model Exchange and Co-Simulation): models/VanDerPol.c in FMI
  3.0 (outputs ``x0`` [1], ``x1`` [3], parameter ``mu`` [5]; its Co-Simulation step is the same
  10 RK4 steps per doStep).
- ``Stop3``: Int32 output ``count`` [1] (+1 per doStep); parameters ``t_end`` [2] (1) and
  Boolean ``fail`` [3] (false). The doStep that reaches t_end (t + h >= t_end up to 1e-9 h) is
  taken and returns fmi3OK with terminateSimulation true and lastSuccessfulTime t + h (fmpy's
  run ends at t_end); a further doStep is fmi3Error. With ``fail`` true that step returns
  fmi3Error with a log line instead. DefaultExperiment stop 2, stepSize 0.1.
"""
from __future__ import annotations

import hashlib
import os
import re
import shutil
import subprocess
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree

import fmpy

__all__ = ["MODELS", "MODELS3", "MODELS3_ME", "BuildError", "build", "build3", "build_all", "build_all3"]

HERE = Path(__file__).resolve().parent
MODELS = ("Counter", "Feedthrough", "Oscillator", "NoDeps", "Crash", "Hang", "Gain", "Lag", "Once", "Stair",
          "Vector", "BouncingBall", "VanDerPol", "Dahlquist", "StairME", "Quit", "MassSpringDamper",
          "Leak")
MODELS3 = ("Gain3", "Lag3", "Stop3", "Feedthrough3", "Sampler3", "Typed3", "Numbers3", "Integrators3", "Clocked3")
MODELS3_ME = ("BouncingBall3", "VanDerPol3")  # FMI 3.0 Model Exchange (MODELS3 are co-simulation only FMUs)
HEADERS = Path(fmpy.__file__).parent / "c-code"
CFLAGS = ("-fPIC", "-O2", "-Wall", "-Wextra", "-Werror", "-fvisibility=hidden")


class BuildError(RuntimeError):
    """A C FMU could not be compiled (the message carries the compiler's output)."""


@dataclass(frozen=True)
class _Standard:
    """What differs between the FMI 2.0 and FMI 3.0 builds."""
    layer: str        # the shared FMI layer, fmi2.c / fmi3.c
    contract: str     # its header with the model, cfmu.h / cfmu3.h
    headers: str      # glob of fmpy's FMI headers it includes
    models: tuple     # model names
    folder: str       # models/ or models3/
    platform: str     # binaries/<platform>/ in the FMU


_FMI2 = _Standard("fmi2.c", "cfmu.h", "fmi2*.h", MODELS, "models", "linux64")
_FMI3 = _Standard("fmi3.c", "cfmu3.h", "fmi3*.h", MODELS3 + MODELS3_ME, "models3", "x86_64-linux")


def _compiler():
    cc = shutil.which(os.environ.get("CC", "cc"))
    if cc is None:
        raise BuildError("no C compiler: set CC or install cc")
    return cc


def _compile(cmd, what):
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        raise BuildError(f"{what}: {' '.join(cmd)} failed:\n{run.stderr}")


def _hash(cc, std, *paths):
    digest = hashlib.sha256(" ".join((cc, *CFLAGS)).encode())
    for path in (HERE / std.contract, *sorted(HEADERS.glob(std.headers)), HERE / std.layer, *paths):
        digest.update(path.name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def _layer_object(cc, std, out_dir):
    """The FMI layer compiled once per content into out_dir (the bulk of every model's code)."""
    obj = out_dir / f"{Path(std.layer).stem}-{_hash(cc, std)[:16]}.o"
    if not obj.is_file():
        part = obj.with_suffix(f".{os.getpid()}.part")
        _compile([cc, *CFLAGS, "-c", f"-I{HEADERS}", f"-I{HERE}", "-o", str(part), str(HERE / std.layer)], std.layer)
        os.replace(part, obj)
    return obj


def _build(std, name, out_dir):
    if name not in std.models:
        raise BuildError(f"unknown C FMU {name!r}; known: {', '.join(std.models)}")
    cc = _compiler()
    source, xml = HERE / std.folder / f"{name}.c", HERE / std.folder / f"{name}.xml"
    included = [HERE / std.folder / f for f in re.findall(r'#include "(\w+\.c)"', source.read_text())]
    stamp = _hash(cc, std, source, *included, xml).encode()
    out_dir = Path(out_dir)
    fmu = out_dir / f"{name}.fmu"
    if fmu.is_file():
        with zipfile.ZipFile(fmu) as z:
            if z.comment == stamp:
                return fmu
    root = ElementTree.parse(xml).getroot()
    identifier = (root.find("CoSimulation") if root.find("CoSimulation") is not None
                  else root.find("ModelExchange")).get("modelIdentifier")
    out_dir.mkdir(parents=True, exist_ok=True)
    obj = _layer_object(cc, std, out_dir)
    with tempfile.TemporaryDirectory(dir=out_dir) as tmp:
        so = Path(tmp) / f"{identifier}.so"
        _compile([cc, "-shared", *CFLAGS, f"-I{HEADERS}", f"-I{HERE}", "-o", str(so), str(source), str(obj), "-lm"],
                 name)
        part = Path(tmp) / fmu.name
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            z.write(xml, "modelDescription.xml")
            z.write(so, f"binaries/{std.platform}/{identifier}.so")
            z.comment = stamp
        os.replace(part, fmu)  # atomic: a concurrent build never sees half an FMU
    return fmu


def build(name: str, out_dir: str | os.PathLike) -> Path:
    """Compile the FMI 2.0 C model ``name`` and zip it into ``out_dir/<name>.fmu``.

    Parameters
    ----------
    name : str
        One of :data:`MODELS`.
    out_dir : path-like
        Folder for the FMU (created if missing).

    Returns
    -------
    Path
        The FMU. An existing one whose zip comment carries the same content hash (sources,
        headers, compiler and flags) is reused, so a session compiles each model once; the
        shared FMI layer is compiled once into ``out_dir/fmi2-<hash>.o``.

    Raises
    ------
    BuildError
        Unknown model, no compiler, or the compiler failed.
    """
    return _build(_FMI2, name, out_dir)


def build3(name: str, out_dir: str | os.PathLike) -> Path:
    """Compile the FMI 3.0 C model ``name`` (``models3/``) into ``out_dir/<name>.fmu``.

    Parameters
    ----------
    name : str
        One of :data:`MODELS3`.
    out_dir : path-like
        Folder for the FMU (created if missing).

    Returns
    -------
    Path
        The FMU, with ``binaries/x86_64-linux/<name>.so``; reused as in :func:`build` (the
        shared layer is ``out_dir/fmi3-<hash>.o``).

    Raises
    ------
    BuildError
        Unknown model, no compiler, or the compiler failed.
    """
    return _build(_FMI3, name, out_dir)


def build_all(out_dir: str | os.PathLike) -> dict[str, Path]:
    """Build every model of :data:`MODELS` into ``out_dir``; returns {name: FMU path}."""
    return {name: build(name, out_dir) for name in MODELS}


def build_all3(out_dir: str | os.PathLike) -> dict[str, Path]:
    """Build every model of :data:`MODELS3` and :data:`MODELS3_ME` into ``out_dir``; returns {name: FMU path}."""
    return {name: build3(name, out_dir) for name in MODELS3 + MODELS3_ME}
