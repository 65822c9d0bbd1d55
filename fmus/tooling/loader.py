"""The FMU's linux64 entry library: finds a Python on the running machine, then forwards FMI
(FMI 2.0 and FMI 3.0 co-simulation).

pythonfmu's binary needs libpython's symbols when it is loaded; in a native host (a C/C++
tool) nothing provides them, and a library that cannot resolve them cannot even be opened,
so it could not report anything. The FMU's ``binaries/linux64/<model>.so`` is therefore
this small C library (compiled at build time with the system ``cc`` against fmpy's FMI
headers), and pythonfmu's binary moves beside it as ``<model>_pythonfmu.so``. On the first
``fmi2Instantiate`` it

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

When no suitable Python is found, or the library cannot be opened, fmi2Instantiate logs why
through the host's FMI logger (naming DOBSIM_PYTHON and the requirements file) and returns
NULL. When pythonfmu's instantiation fails with logging off, it is repeated once with logging
on, because pythonfmu otherwise drops the message saying why (a missing package: see the
entry script's requirement check in fmus/tooling/fmi2.py). Every call on a NULL instance returns
fmi2Error instead of dereferencing it (ecos, for one, does not check fmi2Instantiate's result).

An FMI 3.0 FMU (pythonfmu3) gets the same library in ``binaries/x86_64-linux/<model>.so``,
speaking FMI 3.0: ``fmi3InstantiateCoSimulation`` finds Python as above, or logs why it cannot
through the host's ``fmi3LogMessageCallback`` and returns NULL (pythonfmu3 itself logs a failed
instantiation whatever ``loggingOn`` says, so it is not repeated); the calls forwarded to
``<model>_pythonfmu.so`` (pythonfmu3's binary) are read from the standard's
``fmi3FunctionTypes.h`` (:func:`fmi3_functions`); every call on a NULL instance returns fmi3Error.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
import sysconfig
from pathlib import Path

ENV_VAR = "DOBSIM_PYTHON"


def real_name(model):
    """File name of pythonfmu's binary inside binaries/linux64/."""
    return f"{model}_pythonfmu.so"


# (name, parameters after the component, argument names) of the FMI 2.0 calls forwarded
FORWARDED = [
    ("fmi2SetDebugLogging", "fmi2Boolean a, size_t b, const fmi2String c_[]", "a, b, c_"),
    ("fmi2SetupExperiment", "fmi2Boolean a, fmi2Real b, fmi2Real c_, fmi2Boolean d, fmi2Real e",
     "a, b, c_, d, e"),
    ("fmi2EnterInitializationMode", "", ""),
    ("fmi2ExitInitializationMode", "", ""),
    ("fmi2Terminate", "", ""),
    ("fmi2Reset", "", ""),
    ("fmi2GetReal", "const fmi2ValueReference a[], size_t b, fmi2Real d[]", "a, b, d"),
    ("fmi2GetInteger", "const fmi2ValueReference a[], size_t b, fmi2Integer d[]", "a, b, d"),
    ("fmi2GetBoolean", "const fmi2ValueReference a[], size_t b, fmi2Boolean d[]", "a, b, d"),
    ("fmi2GetString", "const fmi2ValueReference a[], size_t b, fmi2String d[]", "a, b, d"),
    ("fmi2SetReal", "const fmi2ValueReference a[], size_t b, const fmi2Real d[]", "a, b, d"),
    ("fmi2SetInteger", "const fmi2ValueReference a[], size_t b, const fmi2Integer d[]", "a, b, d"),
    ("fmi2SetBoolean", "const fmi2ValueReference a[], size_t b, const fmi2Boolean d[]", "a, b, d"),
    ("fmi2SetString", "const fmi2ValueReference a[], size_t b, const fmi2String d[]", "a, b, d"),
    ("fmi2GetFMUstate", "fmi2FMUstate *a", "a"),
    ("fmi2SetFMUstate", "fmi2FMUstate a", "a"),
    ("fmi2FreeFMUstate", "fmi2FMUstate *a", "a"),
    ("fmi2SerializedFMUstateSize", "fmi2FMUstate a, size_t *b", "a, b"),
    ("fmi2SerializeFMUstate", "fmi2FMUstate a, fmi2Byte b[], size_t d", "a, b, d"),
    ("fmi2DeSerializeFMUstate", "const fmi2Byte a[], size_t b, fmi2FMUstate *d", "a, b, d"),
    ("fmi2GetDirectionalDerivative", "const fmi2ValueReference a[], size_t b, "
     "const fmi2ValueReference d[], size_t e, const fmi2Real f[], fmi2Real g[]", "a, b, d, e, f, g"),
    ("fmi2SetRealInputDerivatives", "const fmi2ValueReference a[], size_t b, const fmi2Integer d[], "
     "const fmi2Real e[]", "a, b, d, e"),
    ("fmi2GetRealOutputDerivatives", "const fmi2ValueReference a[], size_t b, const fmi2Integer d[], "
     "fmi2Real e[]", "a, b, d, e"),
    ("fmi2DoStep", "fmi2Real a, fmi2Real b, fmi2Boolean d", "a, b, d"),
    ("fmi2CancelStep", "", ""),
    ("fmi2GetStatus", "const fmi2StatusKind a, fmi2Status *b", "a, b"),
    ("fmi2GetRealStatus", "const fmi2StatusKind a, fmi2Real *b", "a, b"),
    ("fmi2GetIntegerStatus", "const fmi2StatusKind a, fmi2Integer *b", "a, b"),
    ("fmi2GetBooleanStatus", "const fmi2StatusKind a, fmi2Boolean *b", "a, b"),
    ("fmi2GetStringStatus", "const fmi2StatusKind a, fmi2String *b", "a, b"),
]

LOADER_SOURCE = r"""
/* dobsim FMU entry library for %(model)s (generated by fmus/tooling/loader.py): finds a Python, opens
 * pythonfmu's binary %(real)s beside it and forwards every %(standard)s call to it. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <wchar.h>
#include "%(header)s"

static const char MODEL[] = "%(model)s";
static const char REAL[] = "%(real)s";
static const char VERSION_PREFIX[] = "%(version)s.";       /* Py_GetVersion() must start so */
static const char LIBPYTHON[] = "%(soname)s";
static const char MULTIARCH[] = "%(multiarch)s";
static const char BUILD_PYTHON[] = {%(build_python)s};
static const char ENV_VAR[] = "%(env_var)s";

static struct {
    %(instantiate)sTYPE *%(instantiate)s;
    %(fmi)sFreeInstanceTYPE *%(fmi)sFreeInstance;
%(members)s
} real;
static int loaded;
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;

static int is_file(const char *p) { return access(p, R_OK) == 0; }

/* The shared libpython of the Python whose executable is exe, or "" (dst has PATH_MAX bytes). */
static void libpython_of(const char *exe, char *dst) {
    char dir[PATH_MAX], cfg[PATH_MAX + 16], line[PATH_MAX + 16], prefix[PATH_MAX] = "";
    dst[0] = 0;
    snprintf(dir, sizeof dir, "%%s", exe);
    char *slash = strrchr(dir, '/');
    if (!slash) return;
    *slash = 0;                                           /* dir = <prefix>/bin */
    snprintf(cfg, sizeof cfg, "%%s/../pyvenv.cfg", dir);  /* a virtual environment */
    FILE *f = fopen(cfg, "r");
    if (f) {
        while (fgets(line, sizeof line, f)) {
            char *v = line + strspn(line, " \t");
            if (strncmp(v, "home", 4) == 0 && (v = strchr(v, '='))) {
                v += 1 + strspn(v + 1, " \t");
                v[strcspn(v, "\r\n")] = 0;
                snprintf(prefix, sizeof prefix, "%%s/..", v);   /* home = <base prefix>/bin */
            }
        }
        fclose(f);
    }
    if (!prefix[0]) {
        char resolved[PATH_MAX];
        if (!realpath(exe, resolved)) return;
        slash = strrchr(resolved, '/');
        if (!slash) return;
        *slash = 0;
        snprintf(prefix, sizeof prefix, "%%s/..", resolved);
    }
    snprintf(dst, PATH_MAX, "%%s/lib/%%s", prefix, LIBPYTHON);
    if (is_file(dst)) return;
    snprintf(dst, PATH_MAX, "%%s/lib/%%s/%%s", prefix, MULTIARCH, LIBPYTHON);  /* Debian's /usr */
    if (!MULTIARCH[0] || !is_file(dst)) dst[0] = 0;
}

/* Open the libpython of exe and check its version; on success set its program name to exe. */
static int try_python(const char *exe, char *why, size_t n) {
    char lib[PATH_MAX];
    if (!is_file(exe)) { snprintf(why, n, "%%s: not found", exe); return 0; }
    libpython_of(exe, lib);
    if (!lib[0]) { snprintf(why, n, "%%s: no %%s beside it", exe, LIBPYTHON); return 0; }
    void *py = dlopen(lib, RTLD_NOW | RTLD_LOCAL);
    if (!py) { snprintf(why, n, "%%s: %%s", lib, dlerror()); return 0; }
    const char *(*version)(void) = (const char *(*)(void))dlsym(py, "Py_GetVersion");
    if (!version || strncmp(version(), VERSION_PREFIX, strlen(VERSION_PREFIX)) != 0) {
        snprintf(why, n, "%%s: Python %%.6s, not %%s", lib, version ? version() : "?", VERSION_PREFIX);
        dlclose(py);
        return 0;
    }
    if (!getenv("PYTHONHOME")) {  /* start as exe would: its stdlib and (venv) site-packages */
        void (*set_program_name)(const wchar_t *) =
            (void (*)(const wchar_t *))dlsym(py, "Py_SetProgramName");
        static wchar_t program[PATH_MAX];
        if (set_program_name && mbstowcs(program, exe, PATH_MAX) != (size_t)-1) set_program_name(program);
    }
    return 1;   /* stays open: pythonfmu's binary binds to it by its soname */
}

static int find_python(char *why, size_t n) {
    const char *chosen = getenv(ENV_VAR);
    if (chosen && chosen[0]) {
        if (try_python(chosen, why, n)) return 1;
        size_t used = strlen(why);
        snprintf(why + used, n - used, " (from %%s)", ENV_VAR);
        return 0;
    }
    char tried[4096] = "", one[PATH_MAX + 256];
    if (try_python(BUILD_PYTHON, one, sizeof one)) return 1;
    snprintf(tried, sizeof tried, "%%s", one);
    const char *path = getenv("PATH");
    char dirs[8192];
    snprintf(dirs, sizeof dirs, "%%s", path && path[0] ? path : "/usr/local/bin:/usr/bin:/bin");
    const char *names[] = {"python%(version)s", "python3"};
    for (char *save = NULL, *d = strtok_r(dirs, ":", &save); d; d = strtok_r(NULL, ":", &save)) {
        for (int i = 0; i < 2; i++) {
            char exe[PATH_MAX];
            snprintf(exe, sizeof exe, "%%s/%%s", d, names[i]);
            if (!is_file(exe)) continue;
            if (try_python(exe, one, sizeof one)) return 1;
            size_t used = strlen(tried);
            snprintf(tried + used, sizeof tried - used, "; %%s", one);
        }
    }
    snprintf(why, n, "tried %%s", tried);
    return 0;
}

static int load(char *why, size_t n) {
    Dl_info self;
    char path[PATH_MAX];
    if (!dladdr((void *)&load, &self) || !self.dli_fname) { snprintf(why, n, "dladdr failed"); return 0; }
    snprintf(path, sizeof path, "%%s", self.dli_fname);
    char *slash = strrchr(path, '/');
    snprintf(slash ? slash + 1 : path, sizeof path - (slash ? (size_t)(slash + 1 - path) : 0), "%%s", REAL);
    int chosen = !dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (chosen && !find_python(why, n)) return 0;
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { snprintf(why, n, "%%s", dlerror()); return 0; }
    int *shim_flag = (int *)dlsym(lib, "dobsim_python_chosen");  /* in the shim, fmus/tooling/native.py */
    if (chosen && shim_flag) *shim_flag = 1;
    real.%(instantiate)s = (%(instantiate)sTYPE *)dlsym(lib, "%(instantiate)s");
    real.%(fmi)sFreeInstance = (%(fmi)sFreeInstanceTYPE *)dlsym(lib, "%(fmi)sFreeInstance");
%(resolve)s
    if (!real.%(instantiate)s || !real.%(fmi)sFreeInstance) { snprintf(why, n, "%%s lacks FMI functions", path); return 0; }
    return 1;
}

"""

# Why fmiXInstantiate returns NULL: a printf format and its arguments (C, part of ENTRY)
NO_PYTHON = r""""%%s.fmu: no usable Python %(version)s with a shared libpython for this FMU (%%s). "
                       "Install Python %(version)s with the packages of the FMU's resources/requirements.txt "
                       "(%(deploy)s -f %%s.fmu) and put its python%(version)s on PATH, or set %%s to "
                       "that python executable.", MODEL, why, MODEL, ENV_VAR"""

# The functions that load: instantiation, which finds Python and reports why it cannot, and
# freeing; per FMI version (LOADER_SOURCE's placeholders are filled from STANDARDS too).
ENTRY = {"2.0": r"""const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging) {
    char why[8192] = "";
    pthread_mutex_lock(&lock);
    if (!loaded) loaded = load(why, sizeof why);
    pthread_mutex_unlock(&lock);
    if (!loaded) {
        if (cb && cb->logger)
            cb->logger(cb->componentEnvironment, name, fmi2Error, "logStatusError",
                       """ + NO_PYTHON + r""");
        return NULL;
    }
    fmi2Component c = real.fmi2Instantiate(name, type, guid, resources, cb, visible, logging);
    if (!c && !logging)  /* pythonfmu drops every message, the reason too, unless logging is on */
        c = real.fmi2Instantiate(name, type, guid, resources, cb, visible, fmi2True);
    return c;
}

void fmi2FreeInstance(fmi2Component c) {
    if (c) real.fmi2FreeInstance(c);
}

""", "3.0": r"""const char *fmi3GetVersion(void) { return fmi3Version; }

/* Every instantiation loads first and, when that fails, says why through the host's logger.
 * (pythonfmu3 reports its own failed instantiation through logMessage, logging on or not.) */
static int loaded_or_logged(fmi3InstanceEnvironment env, fmi3LogMessageCallback log_message) {
    char why[8192] = "";
    pthread_mutex_lock(&lock);
    if (!loaded) loaded = load(why, sizeof why);
    pthread_mutex_unlock(&lock);
    if (!loaded && log_message) {
        char message[sizeof why + 1024];
        snprintf(message, sizeof message,
                       """ + NO_PYTHON + r""");
        log_message(env, fmi3Error, "logStatusError", message);
    }
    return loaded;
}

void fmi3FreeInstance(fmi3Instance c) {
    if (c) real.fmi3FreeInstance(c);
}

"""}

# per FMI version: (function prefix, instance type, header, the FMU's instantiation, deploy command)
STANDARDS = {"2.0": ("fmi2", "fmi2Component", "fmi2Functions.h", "fmi2Instantiate", "pythonfmu deploy"),
             "3.0": ("fmi3", "fmi3Instance", "fmi3Functions.h", "fmi3InstantiateCoSimulation",
                     "pythonfmu3 deploy")}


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
        forwarded calls as :data:`FORWARDED` (name, parameters after the instance, argument
        names): every function that takes an ``fmi3Instance`` and returns ``fmi3Status``.
        fmi3GetVersion and fmi3FreeInstance are the entry library's own.
    """
    text = Path(header or fmi_headers() / "fmi3FunctionTypes.h").read_text()
    instantiations = [(name, *_signature(params)) for name, params in
                      re.findall(r"typedef\s+fmi3Instance\s+(fmi3\w+)TYPE\s*\(([^;]*?)\);", text)]
    forwarded = [(name, *_signature(params)) for name, params in
                 re.findall(r"typedef\s+fmi3Status\s+(fmi3\w+)TYPE\s*\(\s*fmi3Instance\s+\w+\s*"
                            r"((?:,[^;]*?)?)\);", text)]
    return instantiations, forwarded


def source(model, fmi_version="2.0"):
    """C source of the entry library of ``model`` for FMI ``fmi_version`` ("2.0" or "3.0")."""
    fmi, instance, header, instantiate, deploy = STANDARDS[fmi_version]
    instantiations, forwarded = ([], FORWARDED) if fmi_version == "2.0" else fmi3_functions()
    # the FMU's own instantiation is a member of LOADER_SOURCE's table already
    resolved = [n for n, _, _ in instantiations if n != instantiate] + [n for n, _, _ in forwarded]
    members = "\n".join(f"    {n}TYPE *{n};" for n in resolved)
    resolve = "\n".join(f'    real.{n} = ({n}TYPE *)dlsym(lib, "{n}");' for n in resolved)
    functions = []
    for name, params, args in instantiations:
        functions.append(f"{instance} {name}({params}) {{\n"
                         f"    return loaded_or_logged(instanceEnvironment, logMessage) && real.{name} ?\n"
                         f"        real.{name}({args}) : NULL;\n}}")
    for name, params, args in forwarded:
        params = f"{instance} c" + (f", {params}" if params else "")
        args = "c" + (f", {args}" if args else "")
        first = ""
        if name == "fmi3EnterInitializationMode":
            # pythonfmu3 drops startTime here: hand it to the slave as the time variable (value
            # reference 0, which dobsim's FMI 3.0 slave takes before initialisation only)
            first = ("    const fmi3ValueReference time_vr = 0;\n"
                     "    if (c && real.fmi3SetFloat64 &&\n"
                     "        real.fmi3SetFloat64(c, &time_vr, 1, &startTime, 1) > fmi3Warning)\n"
                     "        return fmi3Error;\n")
        functions.append(f"{fmi}Status {name}({params}) {{\n{first}"
                         f"    return c && real.{name} ? real.{name}({args}) : {fmi}Error;\n}}")
    build_python = ", ".join(str(b) for b in os.fsencode(os.path.abspath(sys.executable))) + ", 0"
    return (LOADER_SOURCE + ENTRY[fmi_version] + "%(functions)s\n") % dict(
        model=model, real=real_name(model), soname=sysconfig.get_config_var("INSTSONAME"),
        version=f"{sys.version_info.major}.{sys.version_info.minor}",
        multiarch=sysconfig.get_config_var("MULTIARCH") or "", build_python=build_python,
        env_var=ENV_VAR, members=members, resolve=resolve, functions="\n\n".join(functions),
        standard=f"FMI {fmi_version}", header=header, fmi=fmi, instantiate=instantiate, deploy=deploy)


def fmi_headers():
    """Folder with fmi2Functions.h and fmi3Functions.h (fmpy ships the standard headers)."""
    import fmpy
    return Path(fmpy.__file__).parent / "c-code"


def compile_loader(model, out_path, fmi_version="2.0"):
    """Compile the entry library of ``model`` for FMI ``fmi_version`` to out_path (its soname is
    the file name)."""
    out_path = Path(out_path)
    c_file = out_path.with_suffix(".loader.c")
    c_file.write_text(source(model, fmi_version))
    cc = os.environ.get("CC", "cc")
    subprocess.run([cc, "-shared", "-fPIC", "-O2", "-Wall", "-Werror", "-Wno-format-truncation",
                    f"-I{fmi_headers()}",
                    "-o", str(out_path), str(c_file), "-ldl", "-lpthread",
                    f"-Wl,-soname,{out_path.name}"], check=True, capture_output=True, text=True)
    return out_path
