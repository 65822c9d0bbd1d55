/* Instantiates an FMU entry library once and prints what its logger got (no Python in it).
 *
 * usage: instantiate_host 2|3 LIBRARY
 *
 * FMI 2.0: "raw: MESSAGE" is the logger's message argument as it is (what a host sees whose
 * logger takes no variable arguments: FMPy's and dobsim's ctypes callbacks), "formatted: TEXT"
 * the message formatted with the logger's arguments (what tests/native_host.c prints).
 * FMI 3.0: "message: MESSAGE". Exit status 0 when the instantiation returned NULL, 1 when it
 * returned an instance, 2 when the library cannot be used. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

static void logger2(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                    fmi2String message, ...) {
    (void)env;
    (void)name;
    (void)status;
    (void)category;
    char text[65536];
    va_list args;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    printf("raw: %s\nformatted: %s\n", message, text);
}

static void logger3(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    (void)env;
    (void)status;
    (void)category;
    printf("message: %s\n", message);
}

int main(int argc, char **argv) {
    if (argc != 3 || (strcmp(argv[1], "2") != 0 && strcmp(argv[1], "3") != 0)) {
        fprintf(stderr, "usage: instantiate_host 2|3 LIBRARY\n");
        return 2;
    }
    void *lib = dlopen(argv[2], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "instantiate_host: %s\n", dlerror());
        return 2;
    }
    void *instance;
    if (argv[1][0] == '2') {
        fmi2InstantiateTYPE *instantiate = (fmi2InstantiateTYPE *)dlsym(lib, "fmi2Instantiate");
        if (!instantiate) return 2;
        fmi2CallbackFunctions cb = {logger2, calloc, free, NULL, NULL};
        instance = instantiate("instance", fmi2CoSimulation, "{guid}", "file:///nowhere", &cb, fmi2False,
                               fmi2False);
    } else {
        fmi3InstantiateCoSimulationTYPE *instantiate =
            (fmi3InstantiateCoSimulationTYPE *)dlsym(lib, "fmi3InstantiateCoSimulation");
        if (!instantiate) return 2;
        instance = instantiate("instance", "{token}", "/nowhere/", fmi3False, fmi3False, fmi3False, fmi3False,
                               NULL, 0, NULL, logger3, NULL);
    }
    fflush(stdout);
    return instance ? 1 : 0;
}
