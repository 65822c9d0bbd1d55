/* dobsim native-host shim, lib<model>_pyhome.so (with shim.c): native hosts get one Python
 * thread state per host thread and one Python start-up. The same for every FMU (no per-FMU value).
 *
 * pythonfmu wraps every FMI call in PyGILState_Ensure/PyGILState_Release, and initialises
 * Python on a thread of its own. So a native host's threads have no Python thread state: on
 * every call Ensure creates one (malloc, and mmap of a frame stack) and the matching Release
 * destroys it (munmap) -- most of an FMI call's cost in a native host. This Ensure gives such a
 * thread, on its first call, a thread state that lives as long as the thread: the call's
 * Ensure/Release pair then only takes and drops the GIL, as in a Python host. The kept state is
 * deleted when the thread exits. A thread that already has a thread state (any thread in a
 * Python host, where the interpreter's own Ensure binds first anyway) passes straight through. */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <pthread.h>
#include <stdlib.h>

#include "shim.h"

typedef enum { DOBSIM_GIL_LOCKED, DOBSIM_GIL_UNLOCKED } DobsimGILState;  /* PyGILState_STATE */
typedef struct _ts DobsimThreadState;                                   /* PyThreadState */

static struct {
    DobsimGILState (*ensure)(void);
    DobsimThreadState *(*this_thread)(void);  /* PyGILState_GetThisThreadState */
    DobsimThreadState *(*save)(void);         /* PyEval_SaveThread */
    void (*restore)(DobsimThreadState *);     /* PyEval_RestoreThread */
    void (*clear)(DobsimThreadState *);       /* PyThreadState_Clear */
    void (*delete_current)(void);             /* PyThreadState_DeleteCurrent */
    int (*initialized)(void);                 /* Py_IsInitialized */
    int (*finalizing)(void);                  /* Py_IsFinalizing (3.13) / _Py_IsFinalizing */
} py;
static pthread_once_t py_resolved = PTHREAD_ONCE_INIT;
static pthread_key_t kept_state;  /* this thread's kept thread state, deleted at thread exit */

static void *real(const char *name) {
    void *f = dlsym(RTLD_NEXT, name);  /* libpython: the next library in the model's scope */
    if (!f) abort();
    return f;
}

static void delete_kept_state(void *tstate) {
    if (!py.initialized() || (py.finalizing && py.finalizing()))
        return;  /* Py_Finalize deletes every thread state */
    py.restore((DobsimThreadState *)tstate);
    py.clear((DobsimThreadState *)tstate);
    py.delete_current();  /* also releases the GIL */
}

static void resolve_python(void) {
    py.ensure = (DobsimGILState (*)(void))real("PyGILState_Ensure");
    py.this_thread = (DobsimThreadState *(*)(void))real("PyGILState_GetThisThreadState");
    py.save = (DobsimThreadState *(*)(void))real("PyEval_SaveThread");
    py.restore = (void (*)(DobsimThreadState *))real("PyEval_RestoreThread");
    py.clear = (void (*)(DobsimThreadState *))real("PyThreadState_Clear");
    py.delete_current = (void (*)(void))real("PyThreadState_DeleteCurrent");
    py.initialized = (int (*)(void))real("Py_IsInitialized");
    py.finalizing = (int (*)(void))dlsym(RTLD_NEXT, "Py_IsFinalizing");
    if (!py.finalizing) py.finalizing = (int (*)(void))dlsym(RTLD_NEXT, "_Py_IsFinalizing");
    /* the key's destructor runs at thread exit, maybe after the host dlclosed the model: stay */
    Dl_info self;
    if (!dladdr((void *)delete_kept_state, &self) || !self.dli_fname ||
        !dlopen(self.dli_fname, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE)) abort();
    if (pthread_key_create(&kept_state, delete_kept_state) != 0) abort();
}

DobsimGILState PyGILState_Ensure(void) {
    pthread_once(&py_resolved, resolve_python);
    if (py.this_thread() == NULL) {
        py.ensure();                  /* a new thread state for this thread, GIL taken */
        DobsimThreadState *kept = py.save();  /* GIL released, the thread state stays */
        pthread_setspecific(kept_state, kept);
    }
    return py.ensure();  /* GIL taken; the matching PyGILState_Release keeps the state */
}

/* One Python initialisation for all FMUs. Every model .so carries its own copy of pythonfmu,
 * which asks Py_IsInitialized and then calls Py_Initialize under a lock of its own: two FMUs
 * instantiated at once from two threads both start Python, and crash. Every dobsim shim in the
 * process shares one lock (a GNU unique symbol: the loader binds all shims' references to the
 * first definition, across RTLD_LOCAL libraries); a Py_IsInitialized that answers "no" keeps it
 * until that thread's Py_Initialize has run, so the other FMU waits and then sees Python. */
struct dobsim_python_start { pthread_mutex_t lock; pthread_t starter; int starting; };
struct dobsim_python_start dobsim_python_start = {PTHREAD_MUTEX_INITIALIZER, 0, 0};
__asm__(".type dobsim_python_start, @gnu_unique_object");

int Py_IsInitialized(void) {
    pthread_once(&py_resolved, resolve_python);
    struct dobsim_python_start *s = &dobsim_python_start;
    if (__atomic_load_n(&s->starting, __ATOMIC_ACQUIRE) && pthread_equal(s->starter, pthread_self()))
        return 0;  /* asked again by the thread that is about to start Python */
    pthread_mutex_lock(&s->lock);
    if (py.initialized()) {
        pthread_mutex_unlock(&s->lock);
        return 1;
    }
    s->starter = pthread_self();
    __atomic_store_n(&s->starting, 1, __ATOMIC_RELEASE);  /* released by after_python_started() */
    /* The caller, pythonfmu in one model's .so, now starts Python and finalises it when that
     * library is unloaded: keep the library, other FMUs' threads may still run Python. */
    Dl_info caller;
    if (dladdr(__builtin_return_address(0), &caller) && caller.dli_fname)
        dlopen(caller.dli_fname, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
    return 0;
}

/* Py_Initialize, first: an FMU loaded later resolves PyGILState_Ensure in the global scope
 * first, and must find this shim's, so it goes global before libpython does. */
void before_python_starts(void) {
    Dl_info self;
    if (dladdr((void *)before_python_starts, &self) && self.dli_fname)
        dlopen(self.dli_fname, RTLD_NOW | RTLD_NOLOAD | RTLD_GLOBAL);
}

/* Py_Initialize, last (on pythonfmu's own thread, which later runs Py_Finalize): import
 * threading there, so that thread is Python's main thread -- otherwise the first host thread
 * to call in becomes it, and Py_Finalize waits forever for that thread's kept state to go;
 * then let other FMUs' Py_IsInitialized see Python running. */
void after_python_started(void) {
    pthread_once(&py_resolved, resolve_python);
    void *threading = ((void *(*)(const char *))real("PyImport_ImportModule"))("threading");
    if (threading) ((void (*)(void *))real("Py_DecRef"))(threading);
    else ((void (*)(void))real("PyErr_Clear"))();
    struct dobsim_python_start *s = &dobsim_python_start;
    if (__atomic_load_n(&s->starting, __ATOMIC_ACQUIRE) && pthread_equal(s->starter, pthread_self())) {
        __atomic_store_n(&s->starting, 0, __ATOMIC_RELEASE);
        pthread_mutex_unlock(&s->lock);
    }
}
