/* dobsim FMU entry library, binaries/<platform>/<model>.so (FMI 2.0 and FMI 3.0 co-simulation).
 *
 * Finds a Python on the running machine (or uses the host's), opens pythonfmu's binary
 * <model>_pythonfmu.so beside it and forwards every FMI call to it; when that cannot be done,
 * the instantiation says why through the host's logger and returns NULL. See
 * dobsim/fmus/tooling/loader.py, which compiles this file for each FMU with
 *
 *   cc -shared -fPIC -I<folder of the generated dobsim_fmu_config.h> -I<fmpy's FMI headers>
 *
 * dobsim_fmu_config.h holds what differs per FMU: the FMI version (DOBSIM_FMI_MAJOR), the model,
 * the building Python (its version, libpython's soname, multiarch, executable) and, for FMI 3.0,
 * the tables of forwarded calls read from the standard's fmi3FunctionTypes.h; the FMI 2.0
 * tables are fixed, in fmi2_calls.h. A table is an X-macro of X(name, (parameters), (arguments)):
 * DOBSIM_INSTANTIATIONS (load first), DOBSIM_FORWARDED (forwarded as they are) and
 * DOBSIM_FORWARDED_OWN (forwarded by a definition of this file's own). */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <wchar.h>

#include "dobsim_fmu_config.h"

#if DOBSIM_FMI_MAJOR == 2
#include "fmi2Functions.h"
#include "fmi2_calls.h"
#define DOBSIM_INSTANTIATE fmi2Instantiate /* the FMU's own instantiation */
#define DOBSIM_DEPLOY "pythonfmu deploy"
static const char FREE_INSTANCE[] = "fmi2FreeInstance";
typedef fmi2FreeInstanceTYPE FreeInstanceTYPE;
#elif DOBSIM_FMI_MAJOR == 3
#include "fmi3Functions.h"
#define DOBSIM_INSTANTIATE fmi3InstantiateCoSimulation
#define DOBSIM_DEPLOY "pythonfmu3 deploy"
static const char FREE_INSTANCE[] = "fmi3FreeInstance";
typedef fmi3FreeInstanceTYPE FreeInstanceTYPE;
#else
#error "dobsim_fmu_config.h: DOBSIM_FMI_MAJOR is 2 or 3"
#endif

static const char MODEL[] = DOBSIM_MODEL;
static const char REAL[] = DOBSIM_REAL;                           /* pythonfmu's binary, beside */
static const char VERSION_PREFIX[] = DOBSIM_PYTHON_VERSION ".";   /* Py_GetVersion() must start so */
static const char LIBPYTHON[] = DOBSIM_LIBPYTHON;
static const char MULTIARCH[] = DOBSIM_MULTIARCH;
static const char BUILD_PYTHON[] = DOBSIM_BUILD_PYTHON;
static const char ENV_VAR[] = DOBSIM_ENV_VAR;

#define DOBSIM_MEMBER(name, params, args) name##TYPE *name;
#define DOBSIM_RESOLVE(name, params, args) real.name = (name##TYPE *)dlsym(lib, #name);

static struct {
    FreeInstanceTYPE *free_instance;
    DOBSIM_INSTANTIATIONS(DOBSIM_MEMBER)
    DOBSIM_FORWARDED(DOBSIM_MEMBER)
    DOBSIM_FORWARDED_OWN(DOBSIM_MEMBER)
} real;
static int loaded;
static int out_of_maps; /* a dlopen failed for want of memory maps or memory, not of a Python */
static pthread_mutex_t lock = PTHREAD_MUTEX_INITIALIZER;

static int is_file(const char *p) { return access(p, R_OK) == 0; }

/* dlopen(path), noting a failure that is the process's resources (the kernel refused a mapping:
 * vm.max_map_count reached, or no memory), not the library's. */
static void *open_library(const char *path, int flags, char *why, size_t n) {
    void *lib = dlopen(path, flags);
    if (!lib) {
        const char *err = dlerror();
        snprintf(why, n, "%s", err ? err : "dlopen failed");
        if (strstr(why, "failed to map segment") || strstr(why, "Cannot allocate memory") ||
            strstr(why, "cannot allocate") || strstr(why, "memory protection"))
            out_of_maps = 1;
    }
    return lib;
}

/* Lines of /proc/self/maps (the process's memory maps), -1 when unreadable; no allocation. */
static long maps_in_use(void) {
    int fd = open("/proc/self/maps", O_RDONLY);
    if (fd < 0) return -1;
    char buf[4096];
    long lines = 0;
    ssize_t got;
    while ((got = read(fd, buf, sizeof buf)) > 0)
        for (ssize_t i = 0; i < got; i++) lines += buf[i] == '\n';
    close(fd);
    return lines;
}

static long max_map_count(void) {
    int fd = open("/proc/sys/vm/max_map_count", O_RDONLY);
    if (fd < 0) return -1;
    char buf[32] = "";
    ssize_t got = read(fd, buf, sizeof buf - 1);
    close(fd);
    return got > 0 ? strtol(buf, NULL, 10) : -1;
}

/* The shared libpython of the Python whose executable is exe, or "" (dst has PATH_MAX bytes). */
static void libpython_of(const char *exe, char *dst) {
    char dir[PATH_MAX], cfg[PATH_MAX + 16], line[PATH_MAX + 16], prefix[PATH_MAX] = "";
    dst[0] = 0;
    snprintf(dir, sizeof dir, "%s", exe);
    char *slash = strrchr(dir, '/');
    if (!slash) return;
    *slash = 0;                                         /* dir = <prefix>/bin */
    snprintf(cfg, sizeof cfg, "%s/../pyvenv.cfg", dir); /* a virtual environment */
    FILE *f = fopen(cfg, "r");
    if (f) {
        while (fgets(line, sizeof line, f)) {
            char *v = line + strspn(line, " \t");
            if (strncmp(v, "home", 4) == 0 && (v = strchr(v, '='))) {
                v += 1 + strspn(v + 1, " \t");
                v[strcspn(v, "\r\n")] = 0;
                snprintf(prefix, sizeof prefix, "%s/..", v); /* home = <base prefix>/bin */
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
        snprintf(prefix, sizeof prefix, "%s/..", resolved);
    }
    snprintf(dst, PATH_MAX, "%s/lib/%s", prefix, LIBPYTHON);
    if (is_file(dst)) return;
    snprintf(dst, PATH_MAX, "%s/lib/%s/%s", prefix, MULTIARCH, LIBPYTHON); /* Debian's /usr */
    if (!MULTIARCH[0] || !is_file(dst)) dst[0] = 0;
}

/* Open the libpython of exe and check its version; on success set its program name to exe. */
static int try_python(const char *exe, char *why, size_t n) {
    char lib[PATH_MAX];
    if (!is_file(exe)) { snprintf(why, n, "%s: not found", exe); return 0; }
    libpython_of(exe, lib);
    if (!lib[0]) { snprintf(why, n, "%s: no %s beside it", exe, LIBPYTHON); return 0; }
    char err[PATH_MAX + 512];
    void *py = open_library(lib, RTLD_NOW | RTLD_LOCAL, err, sizeof err);
    if (!py) { snprintf(why, n, "%s: %s", lib, err); return 0; }
    const char *(*version)(void) = (const char *(*)(void))dlsym(py, "Py_GetVersion");
    if (!version || strncmp(version(), VERSION_PREFIX, strlen(VERSION_PREFIX)) != 0) {
        snprintf(why, n, "%s: Python %.6s, not %s", lib, version ? version() : "?", VERSION_PREFIX);
        dlclose(py);
        return 0;
    }
    if (!getenv("PYTHONHOME")) { /* start as exe would: its stdlib and (venv) site-packages */
        void (*set_program_name)(const wchar_t *) =
            (void (*)(const wchar_t *))dlsym(py, "Py_SetProgramName");
        static wchar_t program[PATH_MAX];
        if (set_program_name && mbstowcs(program, exe, PATH_MAX) != (size_t)-1) set_program_name(program);
    }
    return 1; /* stays open: pythonfmu's binary binds to it by its soname */
}

static int find_python(char *why, size_t n) {
    const char *chosen = getenv(ENV_VAR);
    if (chosen && chosen[0]) {
        if (try_python(chosen, why, n)) return 1;
        size_t used = strlen(why);
        snprintf(why + used, n - used, " (from %s)", ENV_VAR);
        return 0;
    }
    char tried[4096] = "", one[PATH_MAX + 256];
    if (try_python(BUILD_PYTHON, one, sizeof one)) return 1;
    snprintf(tried, sizeof tried, "%s", one);
    const char *path = getenv("PATH");
    char dirs[8192];
    snprintf(dirs, sizeof dirs, "%s", path && path[0] ? path : "/usr/local/bin:/usr/bin:/bin");
    const char *names[] = {"python" DOBSIM_PYTHON_VERSION, "python3"};
    for (char *save = NULL, *d = strtok_r(dirs, ":", &save); d; d = strtok_r(NULL, ":", &save)) {
        for (int i = 0; i < 2; i++) {
            char exe[PATH_MAX];
            snprintf(exe, sizeof exe, "%s/%s", d, names[i]);
            if (!is_file(exe)) continue;
            if (try_python(exe, one, sizeof one)) return 1;
            size_t used = strlen(tried);
            snprintf(tried + used, sizeof tried - used, "; %s", one);
        }
    }
    snprintf(why, n, "tried %s", tried);
    return 0;
}

/* Find Python unless the host runs one, open pythonfmu's binary and resolve its calls; on failure
 * say why, and whether it was no Python to be found. */
static int load(char *why, size_t n, int *no_python) {
    Dl_info self;
    char path[PATH_MAX];
    if (!dladdr((void *)&load, &self) || !self.dli_fname) { snprintf(why, n, "dladdr failed"); return 0; }
    snprintf(path, sizeof path, "%s", self.dli_fname);
    char *slash = strrchr(path, '/');
    snprintf(slash ? slash + 1 : path, sizeof path - (slash ? (size_t)(slash + 1 - path) : 0), "%s", REAL);
    int chosen = !dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (chosen && !find_python(why, n)) { *no_python = 1; return 0; }
    void *lib = open_library(path, RTLD_NOW | RTLD_LOCAL, why, n);
    if (!lib) return 0;
    int *shim_flag = (int *)dlsym(lib, "dobsim_python_chosen"); /* in the shim, shim.c */
    if (chosen && shim_flag) *shim_flag = 1;
    real.free_instance = (FreeInstanceTYPE *)dlsym(lib, FREE_INSTANCE);
    DOBSIM_INSTANTIATIONS(DOBSIM_RESOLVE)
    DOBSIM_FORWARDED(DOBSIM_RESOLVE)
    DOBSIM_FORWARDED_OWN(DOBSIM_RESOLVE)
    if (!real.DOBSIM_INSTANTIATE || !real.free_instance) { snprintf(why, n, "%s lacks FMI functions", path); return 0; }
    return 1;
}

/* Load on the first instantiation (again on the next while it fails). When it fails, message
 * (n bytes) says why as plain text, every printf conversion filled in. */
static int loaded_or_why(char *message, size_t n) {
    char why[8192] = "";
    int no_python = 0;
    pthread_mutex_lock(&lock);
    out_of_maps = 0;
    if (!loaded) loaded = load(why, sizeof why, &no_python);
    int ok = loaded, resources = out_of_maps;
    pthread_mutex_unlock(&lock);
    if (ok) return 1;
    if (resources) { /* not the FMU's fault, nor a missing Python: say what the kernel refused */
        long used = maps_in_use(), limit = max_map_count();
        snprintf(message, n,
                 "%s.fmu: cannot load %s: %s. The process is out of memory maps or memory: it holds %ld "
                 "memory maps, vm.max_map_count is %ld (each FMU library loaded maps several)",
                 MODEL, REAL, why, used, limit);
    } else if (no_python)
        snprintf(message, n,
                 "%s.fmu: no usable Python " DOBSIM_PYTHON_VERSION " with a shared libpython for this FMU (%s). "
                 "Install Python " DOBSIM_PYTHON_VERSION " with the packages of the FMU's resources/requirements.txt "
                 "(" DOBSIM_DEPLOY " -f %s.fmu) and put its python" DOBSIM_PYTHON_VERSION " on PATH, or set %s to "
                 "that python executable.",
                 MODEL, why, MODEL, ENV_VAR);
    else
        snprintf(message, n, "%s.fmu: cannot load %s: %s", MODEL, REAL, why);
    return 0;
}

#define DOBSIM_MESSAGE_SIZE (8192 + 1024)

#if DOBSIM_FMI_MAJOR == 2

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

/* The FMI 2.0 logger takes a printf format and its arguments: a host formats them
 * (tests/native_host.c does), or shows the format as it is (FMPy and dobsim: a ctypes callback
 * takes no variable arguments). So the message is formatted here and goes as the format, with
 * no arguments and its '%' (only a path can hold one) doubled: every host shows the text. */
static void log_error(const fmi2CallbackFunctions *functions, fmi2String instanceName, const char *message) {
    char format[2 * DOBSIM_MESSAGE_SIZE];
    size_t j = 0;
    for (const char *p = message; *p && j + 2 < sizeof format; p++) {
        if (*p == '%') format[j++] = '%';
        format[j++] = *p;
    }
    format[j] = 0;
    functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError", format);
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    char message[DOBSIM_MESSAGE_SIZE];
    if (!loaded_or_why(message, sizeof message)) {
        if (functions && functions->logger) log_error(functions, instanceName, message);
        return NULL;
    }
    fmi2Component c = real.fmi2Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions,
                                           visible, loggingOn);
    if (!c && !loggingOn) /* pythonfmu drops every message, the reason too, unless logging is on */
        c = real.fmi2Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible,
                                 fmi2True);
    return c;
}

void fmi2FreeInstance(fmi2Component c) {
    if (c) real.free_instance(c);
}

#define DOBSIM_FORWARD(name, params, args) \
    fmi2Status name params { return c && real.name ? real.name args : fmi2Error; }

#else /* FMI 3.0 */

const char *fmi3GetVersion(void) { return fmi3Version; }

/* Every instantiation loads first and, when that fails, says why through the host's logger (an
 * FMI 3.0 message is plain text). pythonfmu3 reports its own failed instantiation through
 * logMessage, logging on or not, so it is not repeated. */
static int loaded_or_logged(fmi3InstanceEnvironment env, fmi3LogMessageCallback log_message) {
    char message[DOBSIM_MESSAGE_SIZE];
    if (loaded_or_why(message, sizeof message)) return 1;
    if (log_message) log_message(env, fmi3Error, "logStatusError", message);
    return 0;
}

#define DOBSIM_INSTANTIATION(name, params, args) \
    fmi3Instance name params { \
        return loaded_or_logged(instanceEnvironment, logMessage) && real.name ? real.name args : NULL; \
    }
DOBSIM_INSTANTIATIONS(DOBSIM_INSTANTIATION)

void fmi3FreeInstance(fmi3Instance c) {
    if (c) real.free_instance(c);
}

/* pythonfmu3 drops startTime here: hand it to the slave as the time variable (value reference 0,
 * which dobsim's FMI 3.0 slave takes before initialisation only). */
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    const fmi3ValueReference time_vr = 0;
    if (c && real.fmi3SetFloat64 && real.fmi3SetFloat64(c, &time_vr, 1, &startTime, 1) > fmi3Warning)
        return fmi3Error;
    return c && real.fmi3EnterInitializationMode ?
        real.fmi3EnterInitializationMode(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime) :
        fmi3Error;
}

#define DOBSIM_FORWARD(name, params, args) \
    fmi3Status name params { return c && real.name ? real.name args : fmi3Error; }

#endif

DOBSIM_FORWARDED(DOBSIM_FORWARD)
