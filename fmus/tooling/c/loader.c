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
static void *real_library; /* pythonfmu's binary, once loaded */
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
    real_library = lib;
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

/* --- One Python crossing per step ------------------------------------------------------------
 * pythonfmu enters Python for every call (fmi2SetReal, fmi2DoStep, fmi2GetReal: three crossings
 * a step; pythonfmu3 the same). A dobsim Component keeps every value in one float64 buffer
 * (fmus/_component.py; FMI 2.0: index = value reference, FMI 3.0: a value reference is a run of
 * it), so once it is initialised this library serves fmi2SetReal/fmi3SetFloat64 and
 * fmi2GetReal/fmi3GetFloat64 from that buffer itself and enters Python once per doStep, through
 * the component's _fast_step. What the component's own get/set would have done is mirrored: a set
 * input (parameter) marks the outputs (the setup) stale, exactly as Component._mark does, and a
 * get while they are stale, any other call, a component that overrides the per-call methods, or
 * DOBSIM_FMU_FAST=0 takes pythonfmu's path (the marks handed over first, the component's flags
 * read back after). So the component's Python code sees the same calls, values and flags in the
 * same order: results are bit-identical. */
typedef struct _object PyObject; /* opaque: no Python header, libpython is found at run time */

static struct {
    int (*ensure)(void);
    void (*release)(int);
    PyObject *(*sys_get)(const char *);
    unsigned long (*thread_ident)(void);
    PyObject *(*long_from_ulong)(unsigned long);
    PyObject *(*long_from_long)(long);
    long (*as_long)(PyObject *);
    void *(*as_voidptr)(PyObject *);
    PyObject *(*float_from)(double);
    PyObject *(*dict_get)(PyObject *, PyObject *);
    int (*dict_del)(PyObject *, PyObject *);
    PyObject *(*call_object)(PyObject *, PyObject *);
    PyObject *(*call_method)(PyObject *, const char *, const char *, ...);
    PyObject *(*get_attr)(PyObject *, const char *);
    PyObject *(*tuple_get)(PyObject *, long);
    long (*tuple_size)(PyObject *);
    char *(*bytes_as)(PyObject *);
    long (*bytes_size)(PyObject *);
    PyObject *(*vectorcall)(PyObject *, PyObject *const *, size_t, PyObject *);
    void (*decref)(PyObject *);
    void (*err_clear)(void);
} py;
static int py_state; /* 0 not tried, 1 resolved, -1 not available */

static void *python_symbol(void *lib, const char *name) {
    void *f = dlsym(RTLD_DEFAULT, name); /* the host's interpreter first, as pythonfmu's binary binds */
    return f ? f : dlsym(lib, name);
}

#define DOBSIM_PY(member, name) if (!(*(void **)&py.member = python_symbol(lib, name))) return 0;
static int resolve_python(void *lib) {
    DOBSIM_PY(ensure, "PyGILState_Ensure") DOBSIM_PY(release, "PyGILState_Release")
    DOBSIM_PY(sys_get, "PySys_GetObject") DOBSIM_PY(thread_ident, "PyThread_get_thread_ident")
    DOBSIM_PY(long_from_ulong, "PyLong_FromUnsignedLong") DOBSIM_PY(long_from_long, "PyLong_FromLong")
    DOBSIM_PY(as_long, "PyLong_AsLong") DOBSIM_PY(as_voidptr, "PyLong_AsVoidPtr")
    DOBSIM_PY(float_from, "PyFloat_FromDouble") DOBSIM_PY(dict_get, "PyDict_GetItem")
    DOBSIM_PY(dict_del, "PyDict_DelItem") DOBSIM_PY(call_object, "PyObject_CallObject")
    DOBSIM_PY(call_method, "PyObject_CallMethod") DOBSIM_PY(get_attr, "PyObject_GetAttrString")
    DOBSIM_PY(tuple_get, "PyTuple_GetItem")
    DOBSIM_PY(tuple_size, "PyTuple_Size") DOBSIM_PY(bytes_as, "PyBytes_AsString")
    DOBSIM_PY(bytes_size, "PyBytes_Size") DOBSIM_PY(vectorcall, "PyObject_Vectorcall")
    DOBSIM_PY(decref, "Py_DecRef") DOBSIM_PY(err_clear, "PyErr_Clear")
    return 1;
}
#undef DOBSIM_PY


/* What the host holds as its fmi2Component / fmi3Instance. */
typedef struct {
    void *real;           /* pythonfmu's instance */
    PyObject *slave;      /* the Python component (a reference), NULL: pythonfmu's path only */
    PyObject *step;       /* its bound _fast_step */
    PyObject *refresh;    /* its bound _fast_refresh (NULL: a get of stale outputs takes pythonfmu's path) */
    double *buf;          /* its value buffer, index = value reference */
    size_t n;
    char *kind;           /* per buffer index: 'p' parameter, 'u' input marking the outputs, 'n' */
    long long *runs;      /* FMI 3.0: per value reference its first index and count (< 0: not fast) */
    size_t nruns;
    int active;           /* initialised: set/get/doStep may take the fast path */
    int clean;            /* the buffer's outputs are current (the component's flags are clear) */
    int marks;            /* flags set here since Python last saw them: 1 outputs, 2 setup stale */
    int fast_time;        /* the last completed doStep was fast: lastSuccessfulTime is ... */
    double last_time;
    int discarded;        /* a fast doStep was discarded: cppfmu's fmi2Terminated, which stays true */
} Instance;

enum { FAST_DISCARD = 1, FAST_MESSAGES = 2, FAST_RAISED = 4, FAST_INITIALIZED = 8, FAST_CLEAN = 16 };

static void fast_release(Instance *w) { /* GIL held */
    if (w->step) py.decref(w->step);
    if (w->refresh) py.decref(w->refresh);
    w->refresh = NULL;
    if (w->slave) py.decref(w->slave);
    free(w->kind);
    free(w->runs);
    w->slave = w->step = NULL;
    w->kind = NULL;
    w->runs = NULL;
    w->active = 0;
}

static void fast_disable(Instance *w) {
    if (!w->slave) return;
    int g = py.ensure();
    fast_release(w);
    py.release(g);
}

/* The component this thread's instantiation made (fmus/_component.py registers it in
 * sys._dobsim_fast under the thread's id) and its buffer, when take; nothing when there is none.
 * The registration is taken out either way (a later instance on this thread finds only its own). */
static void fast_connect(Instance *w, int take) {
    const char *off = getenv("DOBSIM_FMU_FAST");
    if (off && strcmp(off, "0") == 0) take = 0;
    pthread_mutex_lock(&lock);
    if (!py_state) py_state = resolve_python(real_library) ? 1 : -1;
    pthread_mutex_unlock(&lock);
    if (py_state < 0) return;
    int g = py.ensure();
    PyObject *pending = py.sys_get("_dobsim_fast"), *key = py.long_from_ulong(py.thread_ident());
    PyObject *ref = pending && key ? py.dict_get(pending, key) : NULL; /* borrowed */
    PyObject *slave = ref ? py.call_object(ref, NULL) : NULL;          /* the weak reference's object */
    if (ref) py.dict_del(pending, key);
    if (key) py.decref(key);
    PyObject *layout = slave && take ? py.call_method(slave, "_fast_connect", NULL) : NULL;
    PyObject *addr = NULL, *size = NULL, *kinds = NULL, *runs = NULL;
    long items = layout ? py.tuple_size(layout) : -1;
    if (items >= 3 && (addr = py.tuple_get(layout, 0)) && (size = py.tuple_get(layout, 1)) &&
        (kinds = py.tuple_get(layout, 2)) && (items < 4 || (runs = py.tuple_get(layout, 3))) &&
        (w->step = py.get_attr(slave, "_fast_step"))) {
        w->buf = (double *)py.as_voidptr(addr);
        w->n = (size_t)py.as_long(size);
        w->kind = malloc(w->n + 1);
        w->nruns = runs ? (size_t)py.bytes_size(runs) / (2 * sizeof(long long)) : 0;
        w->runs = runs ? malloc(2 * sizeof(long long) * (w->nruns + 1)) : NULL;
        if (w->buf && w->kind && (size_t)py.bytes_size(kinds) == w->n && (!runs || w->runs)) {
            memcpy(w->kind, py.bytes_as(kinds), w->n);
            if (runs) memcpy(w->runs, py.bytes_as(runs), 2 * sizeof(long long) * w->nruns);
            w->refresh = py.get_attr(slave, "_fast_refresh"); /* optional: an older component has none */
            w->slave = slave;
            slave = NULL;
        } else {
            free(w->kind);
            free(w->runs);
            w->kind = NULL;
            w->runs = NULL;
            py.decref(w->step);
            w->step = NULL;
        }
    }
    if (layout) py.decref(layout);
    if (slave) py.decref(slave); /* not fast: a None layout, or an override of the per-call methods */
    py.err_clear();
    py.release(g);
}

/* Before a call takes pythonfmu's path: the component learns the marks set here. */
static int fast_before(Instance *w) {
    if (!w->slave || !w->marks) return 1;
    int g = py.ensure();
    PyObject *r = py.call_method(w->slave, "_fast_sync", "i", w->marks);
    if (r) py.decref(r);
    else { /* the component would not see them: pythonfmu's path from now on */
        py.err_clear();
        fast_release(w);
    }
    py.release(g);
    w->marks = 0;
    return r != NULL;
}

/* After it: read the component's flags back (pythonfmu's path may have initialised it, refreshed
 * its outputs, restored a state...); after an error the fast path is off for good. */
static void fast_after(Instance *w, int status) {
    if (!w->slave) return;
    int g = py.ensure();
    PyObject *r = status > 2 /* discard */ ? NULL : py.call_method(w->slave, "_fast_status", NULL);
    long bits = r ? py.as_long(r) : -1;
    if (r) py.decref(r);
    if (bits < 0) {
        py.err_clear();
        fast_release(w);
    } else {
        w->active = (bits & FAST_INITIALIZED) != 0;
        w->clean = (bits & FAST_CLEAN) != 0;
    }
    py.release(g);
}

/* doStep's one crossing: _fast_step(t, h, marks); its result bits, or -1 (the fast path is then off). */
static long fast_step(Instance *w, double t, double h) {
    int g = py.ensure();
    PyObject *args[3] = {py.float_from(t), py.float_from(h), py.long_from_long(w->marks)};
    PyObject *r = args[0] && args[1] && args[2] ? py.vectorcall(w->step, args, 3, NULL) : NULL;
    for (int i = 0; i < 3; i++)
        if (args[i]) py.decref(args[i]);
    long bits = r ? py.as_long(r) : -1;
    if (r) py.decref(r);
    if (bits < 0) { /* not the component's doing (no memory): off, and the step is not taken */
        py.err_clear();
        fast_release(w);
    }
    py.release(g);
    if (bits < 0) return -1;
    w->marks = 0;
    w->active = (bits & FAST_INITIALIZED) != 0;
    w->clean = (bits & FAST_CLEAN) != 0;
    return bits;
}

/* A get of stale outputs, the one crossing: _fast_refresh(marks) refreshes them in the buffer.
 * 1: the buffer is current; 0: take pythonfmu's path (the component raised, which that path
 * reports, or it has no fast refresh; after an error of the call itself the fast path is off). */
static int fast_refresh(Instance *w) {
    if (!w->refresh) return 0;
    int g = py.ensure();
    PyObject *marks = py.long_from_long(w->marks);
    PyObject *r = marks ? py.vectorcall(w->refresh, &marks, 1, NULL) : NULL;
    if (marks) py.decref(marks);
    long bits = r ? py.as_long(r) : -1;
    if (r) py.decref(r);
    if (bits < 0) {
        py.err_clear();
        fast_release(w);
    }
    py.release(g);
    if (bits < 0) return 0;
    w->marks = 0; /* the component took them */
    w->active = (bits & FAST_INITIALIZED) != 0;
    w->clean = (bits & FAST_CLEAN) != 0;
    if (bits & FAST_MESSAGES) return 0; /* pythonfmu's get passes the queued messages to the host */
    return !(bits & FAST_RAISED) && w->active && w->clean;
}

/* A wrapped instance of pythonfmu's (NULL stays NULL), connected to its component when co-simulation. */
static void *wrap_instance(void *real_instance, int cosimulation, void (*free_real)(void *)) {
    if (!real_instance) return NULL;
    Instance *w = calloc(1, sizeof *w);
    if (!w) {
        free_real(real_instance);
        return NULL;
    }
    w->real = real_instance;
    fast_connect(w, cosimulation);
    return w;
}

static void free_instance(void *c) {
    Instance *w = c;
    if (!w) return;
    fast_disable(w);
    real.free_instance(w->real);
    free(w);
}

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
    return wrap_instance(c, fmuType == fmi2CoSimulation, real.free_instance);
}

void fmi2FreeInstance(fmi2Component c) { free_instance(c); }

/* pythonfmu's path, name##_slow: c is the host's Instance, pythonfmu's the shadowing c inside. */
#define DOBSIM_SLOW(name, params, args) \
    static fmi2Status name##_slow params { \
        Instance *w_ = c; \
        if (!w_ || !real.name || !fast_before(w_)) return fmi2Error; \
        fmi2Status s_; \
        { \
            fmi2Component c = w_->real; \
            s_ = real.name args; \
        } \
        fast_after(w_, s_); \
        return s_; \
    }
#define DOBSIM_FORWARD(name, params, args) \
    DOBSIM_SLOW(name, params, args) \
    fmi2Status name params { return name##_slow args; }
DOBSIM_FORWARDED_OWN(DOBSIM_SLOW)

static int in_buffer(const Instance *w, const fmi2ValueReference vr[], size_t nvr) {
    for (size_t i = 0; i < nvr; i++)
        if (vr[i] >= w->n) return 0;
    return 1;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *w = c;
    if (w && w->active && in_buffer(w, vr, nvr) && ((w->clean && !w->marks) || fast_refresh(w))) {
        for (size_t i = 0; i < nvr; i++) value[i] = w->buf[vr[i]];
        return fmi2OK;
    }
    return fmi2GetReal_slow(c, vr, nvr, value); /* pythonfmu's path: the component refreshes, or reports */
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *w = c;
    if (w && w->active && in_buffer(w, vr, nvr)) {
        for (size_t i = 0; i < nvr; i++) {
            w->buf[vr[i]] = value[i];
            char k = w->kind[vr[i]]; /* Component._mark */
            if (k == 'u') w->marks |= 1;
            else if (k == 'p') w->marks |= 2;
        }
        if (w->marks & 1) w->clean = 0;
        return fmi2OK;
    }
    return fmi2SetReal_slow(c, vr, nvr, value);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *w = c;
    if (!w || !w->active) {
        fmi2Status s = fmi2DoStep_slow(c, currentCommunicationPoint, communicationStepSize,
                                       noSetFMUStatePriorToCurrentPoint);
        if (w && s <= fmi2Discard) w->fast_time = 0; /* cppfmu's lastSuccessfulTime is current */
        return s;
    }
    long bits = fast_step(w, currentCommunicationPoint, communicationStepSize);
    if (bits < 0) return fmi2Error;
    if (bits & FAST_RAISED) { /* pythonfmu's doStep raises the component's exception and reports it */
        fmi2Status s = fmi2DoStep_slow(c, currentCommunicationPoint, communicationStepSize,
                                       noSetFMUStatePriorToCurrentPoint);
        if (s <= fmi2Discard) w->fast_time = 0; /* a step that throws leaves cppfmu's lastSuccessfulTime */
        return s;
    }
    if (bits & FAST_MESSAGES) /* pythonfmu passes the queued messages to the host's logger after a call */
        real.fmi2SetReal(w->real, NULL, 0, NULL);
    w->fast_time = 1; /* cppfmu: the step's end, or its start when discarded */
    if (bits & FAST_DISCARD) w->discarded = 1;
    w->last_time = bits & FAST_DISCARD ? currentCommunicationPoint : currentCommunicationPoint + communicationStepSize;
    return bits & FAST_DISCARD ? fmi2Discard : fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    Instance *w = c;
    if (w && w->fast_time && s == fmi2LastSuccessfulTime && value) {
        *value = w->last_time;
        return fmi2OK;
    }
    return fmi2GetRealStatus_slow(c, s, value);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *w = c;
    if (w && w->discarded && s == fmi2Terminated && value) { /* as cppfmu after a discarded step */
        *value = fmi2True;
        return fmi2OK;
    }
    return fmi2GetBooleanStatus_slow(c, s, value);
}

/* pythonfmu's reset makes a new Python component: the fast path takes that one. */
fmi2Status fmi2Reset(fmi2Component c) {
    Instance *w = c;
    if (!w) return fmi2Error;
    int had = w->slave != NULL;
    fast_disable(w);
    fmi2Status s = fmi2Reset_slow(c);
    if (s <= fmi2Warning) fast_connect(w, had);
    return s;
}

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
        if (!loaded_or_logged(instanceEnvironment, logMessage) || !real.name) return NULL; \
        return wrap_instance(real.name args, strcmp(#name, "fmi3InstantiateCoSimulation") == 0, real.free_instance); \
    }
DOBSIM_INSTANTIATIONS(DOBSIM_INSTANTIATION)

void fmi3FreeInstance(fmi3Instance c) { free_instance(c); }

/* pythonfmu3's path, name##_slow: c is the host's Instance, pythonfmu3's the shadowing c inside. */
#define DOBSIM_SLOW(name, params, args) \
    static fmi3Status name##_slow params { \
        Instance *w_ = c; \
        if (!w_ || !real.name || !fast_before(w_)) return fmi3Error; \
        fmi3Status s_; \
        { \
            fmi3Instance c = w_->real; \
            s_ = real.name args; \
        } \
        fast_after(w_, s_); \
        return s_; \
    }
#define DOBSIM_FORWARD(name, params, args) \
    DOBSIM_SLOW(name, params, args) \
    fmi3Status name params { return name##_slow args; }
DOBSIM_FORWARDED_OWN(DOBSIM_SLOW)

/* pythonfmu3 drops startTime here: hand it to the slave as the time variable (value reference 0,
 * which dobsim's FMI 3.0 slave takes before initialisation only). */
fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    const fmi3ValueReference time_vr = 0;
    if (fmi3SetFloat64_slow(c, &time_vr, 1, &startTime, 1) > fmi3Warning) return fmi3Error;
    return fmi3EnterInitializationMode_slow(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime);
}

/* The buffer run of every value reference, when all are Float64 ones that hold nValues values. */
static int runs_hold(const Instance *w, const fmi3ValueReference vr[], size_t nvr, size_t nValues) {
    size_t total = 0;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= w->nruns || w->runs[2 * vr[i] + 1] < 0) return 0;
        total += (size_t)w->runs[2 * vr[i] + 1];
    }
    return total == nValues;
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues) {
    Instance *w = c;
    if (w && w->active && w->runs && runs_hold(w, vr, nvr, nValues) && ((w->clean && !w->marks) || fast_refresh(w))) {
        size_t k = 0;
        for (size_t i = 0; i < nvr; i++) {
            const double *from = w->buf + w->runs[2 * vr[i]];
            for (long long j = 0; j < w->runs[2 * vr[i] + 1]; j++) values[k++] = from[j];
        }
        return fmi3OK;
    }
    return fmi3GetFloat64_slow(c, vr, nvr, values, nValues);
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues) {
    Instance *w = c;
    if (w && w->active && w->runs && runs_hold(w, vr, nvr, nValues)) {
        size_t k = 0;
        for (size_t i = 0; i < nvr; i++) {
            long long first = w->runs[2 * vr[i]];
            for (long long j = 0; j < w->runs[2 * vr[i] + 1]; j++) {
                w->buf[first + j] = values[k++];
                char kind = w->kind[first + j]; /* Component._mark */
                if (kind == 'u') w->marks |= 1;
                else if (kind == 'p') w->marks |= 2;
            }
        }
        if (w->marks & 1) w->clean = 0;
        return fmi3OK;
    }
    return fmi3SetFloat64_slow(c, vr, nvr, values, nValues);
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *w = c;
    if (!w || !w->active)
        return fmi3DoStep_slow(c, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint,
                               eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime);
    long bits = fast_step(w, currentCommunicationPoint, communicationStepSize);
    if (bits < 0) return fmi3Error;
    if (bits & FAST_RAISED) /* pythonfmu3's doStep raises the component's exception and reports it */
        return fmi3DoStep_slow(c, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint,
                               eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime);
    if (bits & FAST_MESSAGES) /* pythonfmu3 passes the queued messages to the host's logger after a call */
        real.fmi3SetFloat64(w->real, NULL, 0, NULL, 0);
    /* as pythonfmu3 (Component3.do_step's result, terminateSimulation on a discard) and cppfmu */
    int discard = (bits & FAST_DISCARD) != 0;
    if (terminateSimulation) *terminateSimulation = discard ? fmi3True : fmi3False;
    if (lastSuccessfulTime)
        *lastSuccessfulTime = discard ? currentCommunicationPoint : currentCommunicationPoint + communicationStepSize;
    return discard ? fmi3Discard : fmi3OK;
}

/* pythonfmu3's reset makes a new Python component: the fast path takes that one. */
fmi3Status fmi3Reset(fmi3Instance c) {
    Instance *w = c;
    if (!w) return fmi3Error;
    int had = w->slave != NULL;
    fast_disable(w);
    fmi3Status s = fmi3Reset_slow(c);
    if (s <= fmi3Warning) fast_connect(w, had);
    return s;
}

#endif

DOBSIM_FORWARDED(DOBSIM_FORWARD)
