/* Minimal native FMI 2.0 co-simulation host (no Python anywhere in it).
 *
 * usage: native_host STEP NSTEPS FMU [FMU ...]
 *        where each FMU is: UNZIPPED_DIR MODEL_IDENTIFIER GUID NVR VR_1 ... VR_NVR
 *
 * For each FMU in turn, in one process (as a co-simulation tool loads several): dlopen
 * UNZIPPED_DIR/binaries/linux64/MODEL_IDENTIFIER.so (RTLD_LOCAL, as FMI hosts do),
 * instantiate one co-simulation slave, setupExperiment, enter/exit initialization mode,
 * NSTEPS fmi2DoStep calls of size STEP, printing "MODEL t v_1 ... v_NVR" (%.17g) for the
 * Real value references after initialisation and after every step; then terminate, free
 * and dlclose. Exit status 0 only if every call of every FMU returned fmi2OK. Used by
 * tests/test_native_host.py under `env -i`.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef const char *fmi2String;
typedef int fmi2Boolean;
typedef double fmi2Real;
typedef unsigned int fmi2ValueReference;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;

typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                     const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean, fmi2Real);
typedef fmi2Status (*OneArg)(fmi2Component);
typedef fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef void (*FreeInstance)(fmi2Component);

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s] %s status=%d: ", name ? name : "?", category ? category : "", (int)status);
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

static void *sym(void *lib, const char *name) {
    void *f = dlsym(lib, name);
    if (!f) {
        fprintf(stderr, "native_host: missing symbol %s: %s\n", name, dlerror());
        exit(3);
    }
    return f;
}

#define CHECK(call, what)                                                          \
    do {                                                                           \
        fmi2Status s_ = (call);                                                    \
        if (s_ != fmi2OK) {                                                        \
            fprintf(stderr, "native_host: %s: %s returned status %d\n", model, what, (int)s_); \
            return 4;                                                              \
        }                                                                          \
    } while (0)

static int run_one(const char *dir, const char *model, const char *guid, double h, int nsteps,
                   int nvr, char **vr_args) {
    fmi2ValueReference vrs[1024];
    fmi2Real values[1024];
    if (nvr > 1024) nvr = 1024;
    for (int i = 0; i < nvr; i++) vrs[i] = (fmi2ValueReference)strtoul(vr_args[i], NULL, 10);

    char path[4096], resources[4200];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, model);
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "native_host: %s: dlopen failed: %s\n", model, dlerror());
        return 5;
    }
    Instantiate instantiate = (Instantiate)sym(lib, "fmi2Instantiate");
    SetupExperiment setup = (SetupExperiment)sym(lib, "fmi2SetupExperiment");
    OneArg enter = (OneArg)sym(lib, "fmi2EnterInitializationMode");
    OneArg exit_ = (OneArg)sym(lib, "fmi2ExitInitializationMode");
    DoStep do_step = (DoStep)sym(lib, "fmi2DoStep");
    GetReal get_real = (GetReal)sym(lib, "fmi2GetReal");
    OneArg terminate = (OneArg)sym(lib, "fmi2Terminate");
    FreeInstance free_instance = (FreeInstance)sym(lib, "fmi2FreeInstance");

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate(model, fmi2CoSimulation, guid, resources, &cb, 0, 0);
    if (!c) {
        fprintf(stderr, "native_host: %s: fmi2Instantiate returned NULL\n", model);
        return 6;
    }
    CHECK(setup(c, 0, 0.0, 0, 0, 0.0), "fmi2SetupExperiment");
    CHECK(enter(c), "fmi2EnterInitializationMode");
    CHECK(exit_(c), "fmi2ExitInitializationMode");
    double t = 0.0;
    for (int k = 0;; k++) {
        if (nvr > 0) CHECK(get_real(c, vrs, (size_t)nvr, values), "fmi2GetReal");
        printf("%s %.17g", model, t);
        for (int i = 0; i < nvr; i++) printf(" %.17g", values[i]);
        printf("\n");
        if (k == nsteps) break;
        CHECK(do_step(c, t, h, 1), "fmi2DoStep");
        t = (k + 1) * h;
    }
    CHECK(terminate(c), "fmi2Terminate");
    free_instance(c);
    if (dlclose(lib) != 0) {
        fprintf(stderr, "native_host: %s: dlclose failed: %s\n", model, dlerror());
        return 7;
    }
    return 0;
}

int main(int argc, char **argv) {
    if (argc < 8) {
        fprintf(stderr, "usage: %s STEP NSTEPS DIR MODEL GUID NVR VR... [DIR MODEL GUID NVR VR...]\n", argv[0]);
        return 2;
    }
    double h = atof(argv[1]);
    int nsteps = atoi(argv[2]);
    int status = 0;
    for (int i = 3; i + 3 < argc;) {
        int nvr = atoi(argv[i + 3]);
        if (i + 4 + nvr > argc) {
            fprintf(stderr, "native_host: %s: %d value references announced, fewer given\n", argv[i + 1], nvr);
            return 2;
        }
        int rc = run_one(argv[i], argv[i + 1], argv[i + 2], h, nsteps, nvr, argv + i + 4);
        fflush(stdout);
        if (rc != 0) status = rc;
        i += 4 + nvr;
    }
    return status;
}
