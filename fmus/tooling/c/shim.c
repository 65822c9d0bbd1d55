/* dobsim native-host shim, lib<model>_pyhome.so, for a pythonfmu or pythonfmu3 FMU: this file
 * and thread_state.c, compiled by dobsim/fmus/tooling/native.py with the FMU's generated
 * dobsim_fmu_config.h (libpython's soname, the building Python, the FMI version).
 *
 * pythonfmu's binary lists this library before libpython in DT_NEEDED, so in a host without
 * Python in its global scope the binary's call to Py_Initialize binds here; in a Python
 * host the interpreter's own Py_Initialize (global scope) wins and nothing here runs. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdlib.h>
#include <wchar.h>

#include "dobsim_fmu_config.h"
#include "shim.h"

static const char LIBPYTHON[] = DOBSIM_LIBPYTHON;          /* soname: the libpython already loaded */
static const wchar_t PROGRAM[] = DOBSIM_BUILD_PYTHON_WIDE;

/* Set by the FMU's entry library (loader.c) when it chose the Python on this machine and set its
 * program name; without an entry library the building Python is the one. */
__attribute__((visibility("protected"))) int dobsim_python_chosen = 0; /* read here, not interposed */

void Py_Initialize(void) {
    before_python_starts();
    void *py = dlopen(LIBPYTHON, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD); /* global: extension modules */
    if (!py) abort();
    if (!dobsim_python_chosen && !getenv("PYTHONHOME")) {
        /* as if started as the building Python: finds its stdlib and venv site-packages */
        void (*set_program_name)(const wchar_t *) =
            (void (*)(const wchar_t *))dlsym(py, "Py_SetProgramName");
        if (set_program_name) set_program_name(PROGRAM);
    }
    void (*initialize)(void) = (void (*)(void))dlsym(py, "Py_Initialize");
    if (!initialize) abort();
    initialize();
    after_python_started();
}

#if DOBSIM_FMI_MAJOR >= 3
/* --- pythonfmu3: keep the program name -------------------------------------------------------
 * pythonfmu3 (PyState.hpp; not pythonfmu 0.7) names the program "./PythonFMU" right before it
 * starts Python, which would undo the name the entry library chose (the interpreter would look
 * for its standard library from the working directory). Its call binds here, before libpython,
 * and is ignored: Py_Initialize above then starts the Python that was chosen (or, chosen by
 * nobody, the building one). In a Python host, Python is running and pythonfmu3 makes no such
 * call. */
void Py_SetProgramName(const wchar_t *name) { (void)name; }
#endif
