/* dobsim native-host shim, lib<model>_pyhome.so: what its two files, shim.c and thread_state.c,
 * share. */
#ifndef DOBSIM_SHIM_H
#define DOBSIM_SHIM_H

/* Called by Py_Initialize (shim.c) around the real one; defined in thread_state.c. */
__attribute__((visibility("hidden"))) void before_python_starts(void);
__attribute__((visibility("hidden"))) void after_python_started(void);

#endif
