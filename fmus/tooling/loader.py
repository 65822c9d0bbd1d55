"""The FMU's linux64 entry library: finds a Python on the running machine, then forwards FMI
(FMI 2.0 and FMI 3.0 co-simulation).

pythonfmu's binary needs libpython's symbols when it is loaded; in a native host (a C/C++
tool) nothing provides them, and a library that cannot resolve them cannot even be opened,
so it could not report anything. The FMU's ``binaries/linux64/<model>.so`` is therefore
this small C library, ``c/loader.c`` beside this module (compiled at build time with the system
``cc`` against fmpy's FMI headers), and pythonfmu's binary moves beside it as
``<model>_pythonfmu.so``. On the first ``fmi2Instantiate`` it

1. uses the host's interpreter when one is running (a Python host: fmpy, ecospy,
   libcosimpy); otherwise
2. finds a Python of the building minor version: the executable named by the environment
   variable ``DOBSIM_PYTHON`` if set (only that one), else the building executable if it
   still exists, else ``python3.X`` then ``python3`` on ``PATH`` (``/usr/local/bin:/usr/bin:/bin``
   when unset). Its shared libpython is looked up from its prefix (for a virtual environment,
   the ``home`` of its ``pyvenv.cfg``) in ``lib/`` and ``lib/<multiarch>/``; the interpreter
   starts as that executable would (program name), so it finds its standard library and
   site-packages, where the packages of ``resources/requirements.txt`` must be;
3. opens ``<model>_pythonfmu.so`` and forwards every FMI call to it.

When no suitable Python is found, fmi2Instantiate logs so through the host's FMI logger (naming
DOBSIM_PYTHON and the requirements file), when pythonfmu's binary cannot be opened it logs the
loader's error, and returns NULL. The message is complete text: the FMI 2.0 logger's format has
no conversions left (its ``%`` doubled), so a host that formats it and one that shows it as it is
(FMPy, dobsim) show the same. When pythonfmu's instantiation fails with logging off, it is
repeated once with logging on, because pythonfmu otherwise drops the message saying why (a
missing package: see the entry script's requirement check in fmus/tooling/fmi2.py). Every call on
a NULL instance returns fmi2Error instead of dereferencing it (ecos, for one, does not check
fmi2Instantiate's result).

An FMI 3.0 FMU (pythonfmu3) gets the same library in ``binaries/x86_64-linux/<model>.so``,
speaking FMI 3.0: ``fmi3InstantiateCoSimulation`` finds Python as above, or logs why it cannot
through the host's ``fmi3LogMessageCallback`` and returns NULL (pythonfmu3 itself logs a failed
instantiation whatever ``loggingOn`` says, so it is not repeated); the calls forwarded to
``<model>_pythonfmu.so`` (pythonfmu3's binary) are read from the standard's
``fmi3FunctionTypes.h`` (:func:`fmi3_functions`); every call on a NULL instance returns fmi3Error.

Once a dobsim component is initialised, the entry library also takes the FMI calls of every step
off pythonfmu's path (which enters Python in each of them): fmi2SetReal/fmi3SetFloat64 and
fmi2GetReal/fmi3GetFloat64 read and write the component's value buffer from C, marking what
``Component._mark`` would, and fmi2DoStep/fmi3DoStep enters Python once, in
``Component._fast_step``. A get while the outputs are stale (an input they depend on was set),
every other call, a component overriding the per-call methods, model exchange and
``DOBSIM_FMU_FAST=0`` in the environment go pythonfmu's way, after the component learned the
marks set in C, and the component's flags are read back after: the Python code sees the same
calls, values and flags in the same order, so results are bit-identical (tests/test_fast_path.py).

What differs per FMU reaches the fixed C files through a header written at build time,
``dobsim_fmu_config.h`` (:func:`config_header`): the FMI version, the model, the building Python
and, for FMI 3.0, the tables of forwarded calls as X-macros (the FMI 2.0 ones are fixed, in
``c/fmi2_calls.h``). The native-host shim (:mod:`fmus.tooling.native`) is compiled with it too.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

ENV_VAR = "DOBSIM_PYTHON"
C_DIR = Path(__file__).parent / "c"  # loader.c, fmi2_calls.h; the shim's shim.c, thread_state.c
CONFIG_HEADER = "dobsim_fmu_config.h"  # what differs per FMU, written at build time
# the FMI 3.0 calls that loader.c forwards by a definition of its own (the time variable; the
# one-crossing fast path)
FORWARDED_OWN = ("fmi3EnterInitializationMode", "fmi3GetFloat64", "fmi3SetFloat64", "fmi3DoStep", "fmi3Reset")


def real_name(model):
    """File name of pythonfmu's binary inside binaries/linux64/."""
    return f"{model}_pythonfmu.so"


def libpython_soname():
    """The soname of the running interpreter's shared libpython."""
    return sysconfig.get_config_var("INSTSONAME") or sysconfig.get_config_var("LDLIBRARY")


def _signature(params):
    """(parameters, argument names) of a C parameter list, whitespace normalised."""
    params = [" ".join(p.split()) for p in params.split(",") if p.strip()]
    return ", ".join(params), ", ".join(re.search(r"(\w+)\s*(\[\])?$", p).group(1) for p in params)


def fmi3_functions(header=None):
    """The FMI 3.0 calls the entry library exports, read from the standard's fmi3FunctionTypes.h.

    pythonfmu3's binary exports every function of the header, and fmpy resolves all of them
    when it opens an FMI 3.0 FMU, so every one is forwarded (a co-simulation FMU's host calls
    only the common and co-simulation ones).

    Parameters
    ----------
    header : str or pathlib.Path, optional
        The header (default: fmpy's copy, :func:`fmi_headers`).

    Returns
    -------
    (list of (str, str, str), list of (str, str, str))
        The instantiations (name, parameters, argument names), which load first, and the
        forwarded calls (name, parameters after the instance, argument names): every function
        that takes an ``fmi3Instance`` and returns ``fmi3Status``. fmi3GetVersion and
        fmi3FreeInstance are the entry library's own.
    """
    text = Path(header or fmi_headers() / "fmi3FunctionTypes.h").read_text()
    instantiations = [(name, *_signature(params)) for name, params in
                      re.findall(r"typedef\s+fmi3Instance\s+(fmi3\w+)TYPE\s*\(([^;]*?)\);", text)]
    forwarded = [(name, *_signature(params)) for name, params in
                 re.findall(r"typedef\s+fmi3Status\s+(fmi3\w+)TYPE\s*\(\s*fmi3Instance\s+\w+\s*"
                            r"((?:,[^;]*?)?)\);", text)]
    return instantiations, forwarded


def _c_string(text):
    """A C string literal of text's UTF-8 bytes (quotes, backslashes and unprintable bytes escaped)."""
    escaped = "".join("\\" + chr(b) if chr(b) in '"\\?' else chr(b) if 32 <= b < 127 else f"\\{b:03o}"
                      for b in text.encode())
    return f'"{escaped}"'


def _c_array(values):
    """A C initialiser of the values and a terminating 0."""
    return "{" + ", ".join(str(v) for v in values) + ", 0}"


def _x_macro(name, calls):
    """``#define name(X)`` with an ``X(name, (parameters), (arguments))`` per call."""
    return " \\\n    ".join([f"#define {name}(X)"] + [f"X({n}, ({params}), ({args}))" for n, params, args in calls])


def config_header(model, fmi_version="2.0"):
    """Text of ``dobsim_fmu_config.h``: what differs per FMU in the C sources of :data:`C_DIR`.

    Parameters
    ----------
    model : str
        The FMU's model identifier.
    fmi_version : str
        "2.0" or "3.0".

    Returns
    -------
    str
        C macros: ``DOBSIM_FMI_MAJOR``, the model and pythonfmu's binary, the building Python
        (version, libpython's soname, multiarch, its executable as bytes and as wide characters)
        and the environment variable naming another; for FMI 3.0 also the X-macro tables of the
        calls loader.c forwards (:func:`fmi3_functions`).
    """
    # a virtual environment's bin/python stays unresolved: the interpreter finds pyvenv.cfg beside it
    program = os.path.abspath(sys.executable)
    lines = [f"/* {CONFIG_HEADER} for {model}, FMI {fmi_version}: written at build time by "
             "dobsim.fmus.tooling.loader. */",
             f"#define DOBSIM_FMI_MAJOR {fmi_version.split('.')[0]}",
             f"#define DOBSIM_MODEL {_c_string(model)}",
             f"#define DOBSIM_REAL {_c_string(real_name(model))}",
             f"#define DOBSIM_PYTHON_VERSION \"{sys.version_info.major}.{sys.version_info.minor}\"",
             f"#define DOBSIM_LIBPYTHON {_c_string(libpython_soname())}",
             f"#define DOBSIM_MULTIARCH {_c_string(sysconfig.get_config_var('MULTIARCH') or '')}",
             f"#define DOBSIM_BUILD_PYTHON {_c_array(os.fsencode(program))}",
             f"#define DOBSIM_BUILD_PYTHON_WIDE {_c_array(ord(c) for c in program)}",
             f"#define DOBSIM_ENV_VAR {_c_string(ENV_VAR)}"]
    if fmi_version != "2.0":
        instantiations, forwarded = fmi3_functions()
        forwarded = [(name, "fmi3Instance c" + (f", {params}" if params else ""), "c" + (f", {args}" if args else ""))
                     for name, params, args in forwarded]
        lines += ["", _x_macro("DOBSIM_INSTANTIATIONS", instantiations), "",
                  _x_macro("DOBSIM_FORWARDED", [f for f in forwarded if f[0] not in FORWARDED_OWN]), "",
                  _x_macro("DOBSIM_FORWARDED_OWN", [f for f in forwarded if f[0] in FORWARDED_OWN])]
    return "\n".join(lines) + "\n"


def fmi_headers():
    """Folder with fmi2Functions.h and fmi3Functions.h (fmpy ships the standard headers)."""
    import fmpy
    return Path(fmpy.__file__).parent / "c-code"


def compile_library(model, out_path, sources, fmi_version="2.0", flags=()):
    """Compile C files of :data:`C_DIR` with the FMU's generated ``dobsim_fmu_config.h`` into
    the shared library out_path, whose soname is its file name.

    Parameters
    ----------
    model : str
        The FMU's model identifier.
    out_path : str or pathlib.Path
        The library to write.
    sources : sequence of str
        File names in :data:`C_DIR`.
    fmi_version : str
        "2.0" or "3.0".
    flags : sequence of str
        More compiler options.

    Returns
    -------
    pathlib.Path
        out_path.
    """
    out_path = Path(out_path)
    with tempfile.TemporaryDirectory(prefix="dobsim_c_") as include:
        (Path(include) / CONFIG_HEADER).write_text(config_header(model, fmi_version))
        subprocess.run([os.environ.get("CC", "cc"), "-shared", "-fPIC", "-O2", "-Wall", *flags, f"-I{include}",
                        "-o", str(out_path), *(str(C_DIR / name) for name in sources), "-ldl", "-lpthread",
                        f"-Wl,-soname,{out_path.name}"], check=True, capture_output=True, text=True)
    return out_path


def compile_loader(model, out_path, fmi_version="2.0"):
    """Compile the entry library of ``model`` for FMI ``fmi_version`` to out_path (its soname is
    the file name)."""
    return compile_library(model, out_path, ["loader.c"], fmi_version,
                           ["-Werror", "-Wno-format-truncation", f"-I{fmi_headers()}"])
