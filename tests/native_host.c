/* Minimal native FMI 2.0 co-simulation host (no Python anywhere in it).
 *
 * usage: native_host UNZIPPED_DIR MODEL_IDENTIFIER GUID STEP NSTEPS [VR ...]
 *
 * dlopens UNZIPPED_DIR/binaries/linux64/MODEL_IDENTIFIER.so, instantiates one
 * co-simulation slave, runs setupExperiment, enter/exit initialization mode,
 * NSTEPS fmi2DoStep calls of size STEP, and prints "t v1 v2 ..." (%.17g) for the
 * Real value references VR after initialisation and after every step; then
 * terminate, free and dlclose. Exit status 0 only if every call returned fmi2OK. Used by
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

#define CHECK(call, what)                                                    \
    do {                                                                     \
        fmi2Status s_ = (call);                                              \
        if (s_ != fmi2OK) {                                                  \
            fprintf(stderr, "native_host: %s returned status %d\n", what, (int)s_); \
            return 4;                                                        \
        }                                                                    \
    } while (0)

int main(int argc, char **argv) {
    if (argc < 6) {
        fprintf(stderr, "usage: %s DIR MODEL GUID STEP NSTEPS [VR ...]\n", argv[0]);
        return 2;
    }
    const char *dir = argv[1], *model = argv[2], *guid = argv[3];
    double h = atof(argv[4]);
    int nsteps = atoi(argv[5]);
    int nvr = argc - 6;
    fmi2ValueReference *vrs = calloc(nvr > 0 ? nvr : 1, sizeof *vrs);
    fmi2Real *values = calloc(nvr > 0 ? nvr : 1, sizeof *values);
    for (int i = 0; i < nvr; i++) vrs[i] = (fmi2ValueReference)strtoul(argv[6 + i], NULL, 10);

    char path[4096], resources[4200];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, model);
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);  /* what FMI hosts do */
    if (!lib) {
        fprintf(stderr, "native_host: dlopen failed: %s\n", dlerror());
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
    fmi2Component c = instantiate("native", fmi2CoSimulation, guid, resources, &cb, 0, 0);
    if (!c) {
        fprintf(stderr, "native_host: fmi2Instantiate returned NULL\n");
        return 6;
    }
    CHECK(setup(c, 0, 0.0, 0, 0, 0.0), "fmi2SetupExperiment");
    CHECK(enter(c), "fmi2EnterInitializationMode");
    CHECK(exit_(c), "fmi2ExitInitializationMode");
    double t = 0.0;
    for (int k = 0;; k++) {
        if (nvr > 0) CHECK(get_real(c, vrs, (size_t)nvr, values), "fmi2GetReal");
        printf("%.17g", t);
        for (int i = 0; i < nvr; i++) printf(" %.17g", values[i]);
        printf("\n");
        if (k == nsteps) break;
        CHECK(do_step(c, t, h, 1), "fmi2DoStep");
        t = (k + 1) * h;
    }
    CHECK(terminate(c), "fmi2Terminate");
    free_instance(c);
    /* Unload as FMI hosts do. (pythonfmu 0.7 finalises its interpreter from the library's
     * destructor; a host that exits without dlclose hits pythonfmu's static-destructor
     * order bug and may abort at exit.) */
    if (dlclose(lib) != 0) {
        fprintf(stderr, "native_host: dlclose failed: %s\n", dlerror());
        return 7;
    }
    free(vrs);
    free(values);
    return 0;
}
