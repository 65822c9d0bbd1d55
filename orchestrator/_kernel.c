/* Compiled stepping kernel: the fixed-step Jacobi / Gauss-Seidel macro step over FMI 2.0 and
 * FMI 3.0 co-simulation FMUs, calling the FMUs' function pointers directly for a whole chunk of
 * steps.
 *
 * The semantics are those of orchestrator/kernel.py's docstring (the contract the Python
 * reference master implements too); compiled with -ffp-contract=off so that
 * sig[src]*factor + offset rounds exactly as numpy's separate multiply and add do.
 *
 * The GIL is released while stepping: Python-based FMUs (pythonfmu, pythonfmu3) take it with
 * PyGILState_Ensure for each call.
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <string.h>

/* FMI 2.0 types (fmi2TypesPlatform.h / fmi2FunctionTypes.h), declared here so that the build
 * needs no header outside the project. */
typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef int fmi2Status; /* enum: OK, Warning, Discard, Error, Fatal, Pending */
enum { fmi2OK = 0, fmi2Warning = 1, fmi2Discard = 2 };
enum { fmi2LastSuccessfulTime = 2, fmi2Terminated = 3 }; /* fmi2StatusKind */

typedef fmi2Status (*SetRealFn)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
typedef fmi2Status (*SetIntFn)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Integer *);
typedef fmi2Status (*GetRealFn)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*GetIntFn)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Integer *);
typedef fmi2Status (*DoStepFn)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*GetBoolStatusFn)(fmi2Component, int, fmi2Boolean *);
typedef fmi2Status (*GetRealStatusFn)(fmi2Component, int, fmi2Real *);

/* FMI 3.0 types (fmi3PlatformTypes.h / fmi3FunctionTypes.h): the status values are those of
 * FMI 2.0; value references are uint32 like fmi2ValueReference; fmi3Boolean is C99 bool. Every
 * get/set passes the value references (one per array) and the number of values (whole arrays). */
typedef void *fmi3Instance;
typedef uint32_t fmi3ValueReference;
typedef int32_t fmi3Int32;
typedef bool fmi3Boolean;
typedef int fmi3Status;
typedef fmi3Status (*Set3RealFn)(fmi3Instance, const fmi3ValueReference *, size_t, const double *, size_t);
typedef fmi3Status (*Set3IntFn)(fmi3Instance, const fmi3ValueReference *, size_t, const fmi3Int32 *, size_t);
typedef fmi3Status (*Set3BoolFn)(fmi3Instance, const fmi3ValueReference *, size_t, const fmi3Boolean *, size_t);
typedef fmi3Status (*Get3RealFn)(fmi3Instance, const fmi3ValueReference *, size_t, double *, size_t);
typedef fmi3Status (*Get3IntFn)(fmi3Instance, const fmi3ValueReference *, size_t, fmi3Int32 *, size_t);
typedef fmi3Status (*Get3BoolFn)(fmi3Instance, const fmi3ValueReference *, size_t, fmi3Boolean *, size_t);
typedef fmi3Status (*DoStep3Fn)(fmi3Instance, double, double, fmi3Boolean, fmi3Boolean *, fmi3Boolean *,
                                fmi3Boolean *, double *);

_Static_assert(sizeof(fmi2Integer) == sizeof(fmi3Int32), "fmi2Integer and fmi3Int32 share a buffer");
_Static_assert(sizeof(fmi2ValueReference) == sizeof(fmi3ValueReference), "value references share a buffer");

/* run() return codes (kernel.py names them) */
enum { K_OK = 0, K_TERMINATED = 1, K_DIVERGED = 2, K_FMI_ERROR = 3, K_EARLY_RETURN = 4 };
enum { REAL = 0, INTEGER = 1, BOOLEAN = 2 }; /* the kinds of value a port carries */

/* One port: n signals (wired inputs, or outputs) in a buffer of `total` values that the FMU's
 * get/set reads or writes under nvr value references. FMI 2.0: nvr == n == total, signal i
 * is value i. FMI 3.0: one value reference per array, the buffer holds whole arrays; input
 * signal i is value pos[i] (pos NULL: value i), the values no signal writes keep their initial
 * contents for the whole run. */
typedef struct {
    size_t n, nvr, total;
    fmi2ValueReference *vr;
    int64_t *idx;    /* src (inputs) or dst (outputs) index into sig, per signal */
    int64_t *pos;    /* FMI 3.0 inputs: buffer index per signal, or NULL */
    double *factor;  /* real inputs only */
    double *offset;  /* real inputs only */
    double *rval;    /* value buffer (real) */
    fmi2Integer *ival; /* value buffer (integer; FMI 2.0 boolean) */
    fmi3Boolean *bval; /* value buffer (FMI 3.0 boolean) */
} Port;

/* FMI 3.0 numeric types beside Float64, Int32 and Boolean (kernel.py's TYPED3); Enumeration
 * values are Int64 */
enum { C_F32 = 0, C_I8, C_U8, C_I16, C_U16, C_U32, C_I64, C_I64X, C_U64X, N_CTYPES };
static const size_t CTYPE_SIZE[N_CTYPES] = {sizeof(float), 1, 1, 2, 2, 4, 8, 8, 8};
/* Int64 / UInt64 (C_I64X, C_U64X) are "wide": exact, their signals live in the int64 vector
 * isig (a UInt64 bit for bit), never in the doubles of sig */
#define WIDE(ctype) ((ctype) >= C_I64X)
typedef fmi3Status (*Set3AnyFn)(fmi3Instance, const fmi3ValueReference *, size_t, const void *, size_t);
typedef fmi3Status (*Get3AnyFn)(fmi3Instance, const fmi3ValueReference *, size_t, void *, size_t);

/* A typed FMI 3.0 port: the Port's indices and layout (its rval/ival/bval unused), the values
 * in their own C type in buf, and the get or set function of that type. */
typedef struct {
    Port p;
    int input, kind, ctype;
    void *fn;
    void *buf;
    char name[32];
} TypedPort;

/* v as numpy's float64 -> ctype assignment stores it (C casts: round to nearest for float,
 * truncation toward zero for the integers) */
static void put_value(void *buf, int ctype, size_t i, double v)
{
    switch (ctype) {
    case C_F32: ((float *)buf)[i] = (float)v; break;
    case C_I8: ((int8_t *)buf)[i] = (int8_t)v; break;
    case C_U8: ((uint8_t *)buf)[i] = (uint8_t)v; break;
    case C_I16: ((int16_t *)buf)[i] = (int16_t)v; break;
    case C_U16: ((uint16_t *)buf)[i] = (uint16_t)v; break;
    case C_U32: ((uint32_t *)buf)[i] = (uint32_t)v; break;
    default: ((int64_t *)buf)[i] = (int64_t)v; break;
    }
}

static double get_value(const void *buf, int ctype, size_t i)
{
    switch (ctype) {
    case C_F32: return ((const float *)buf)[i];
    case C_I8: return ((const int8_t *)buf)[i];
    case C_U8: return ((const uint8_t *)buf)[i];
    case C_I16: return ((const int16_t *)buf)[i];
    case C_U16: return ((const uint16_t *)buf)[i];
    case C_U32: return ((const uint32_t *)buf)[i];
    default: return (double)((const int64_t *)buf)[i];
    }
}

typedef struct {
    void *c;          /* fmi2Component / fmi3Instance */
    int fmi3;
    union {
        struct {
            SetRealFn set_real;
            SetIntFn set_integer, set_boolean;
            GetRealFn get_real;
            GetIntFn get_integer, get_boolean;
            DoStepFn do_step;
            GetBoolStatusFn get_boolean_status;
            GetRealStatusFn get_real_status;
        } f2;
        struct {
            Set3RealFn set_float64;
            Set3IntFn set_int32;
            Set3BoolFn set_boolean;
            Get3RealFn get_float64;
            Get3IntFn get_int32;
            Get3BoolFn get_boolean;
            DoStep3Fn do_step;
        } f3;
    } fn;
    const volatile int64_t *errors; /* error-level log messages so far (host's logger), or NULL */
    long long rate;
    Port rin, iin, bin, rout, iout, bout; /* out value buffers are the pending buffers */
    TypedPort *typed; /* FMI 3.0 ports of the other numeric types, outputs after inputs */
    Py_ssize_t n_typed;
    double *undo;     /* sig values overwritten by this step's publish (restored on a stop) */
    int64_t *iundo;   /* isig values alike (wide typed outputs) */
    int published;    /* published in the current macro step */
} Comp;

typedef struct {
    PyObject_HEAD
    Py_buffer sig_buf;
    double *sig;
    Py_ssize_t n_sig;
    Comp *comps;
    Py_ssize_t n_comps;
    Py_ssize_t *order;
    Py_ssize_t n_order;
    int jacobi;
    double start, h, limit;
    int zero_first_inputs;
    int64_t *record;
    Py_ssize_t n_record;
    Py_buffer isig_buf; /* the int64 signals (Int64 / UInt64), or none */
    int64_t *isig;
    Py_ssize_t n_isig;
    int64_t *irecord;   /* indices of isig written to each int64 row */
    Py_ssize_t n_irecord;
    Py_ssize_t ending;  /* FMI 3.0: a component that completed this macro step's doStep and asked
                           to end (terminateSimulation with fmi3OK/Warning), or -1 */
    double ending_t;    /* its t + N h */
    volatile double *progress; /* during run(), when given: [calls, comp, t, rows] for a watchdog
                                  thread (calls is odd while a doStep has not returned) */
} Kernel;

/* Mark a doStep's start (component ci at t) and end for the watchdog thread. */
static void call_started(Kernel *K, Py_ssize_t ci, double t)
{
    if (K->progress) { K->progress[1] = (double)ci; K->progress[2] = t; K->progress[0] += 1.0; }
}

static void call_returned(Kernel *K)
{
    if (K->progress) K->progress[0] += 1.0;
}

/* fault details filled by the stepping code */
typedef struct {
    int code;
    Py_ssize_t comp;
    const char *function;
    int status;
    Py_ssize_t index;
    double value, t;
} Stop;

/* ------------------------------------------------------------------------------------------ */
/* construction helpers                                                                       */

/* Copy a 1-D contiguous buffer of `itemsize`-byte items into a fresh malloc'd array. */
static void *copy_array(PyObject *obj, Py_ssize_t itemsize, char kind, size_t *n, const char *what)
{
    Py_buffer b;
    if (PyObject_GetBuffer(obj, &b, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0)
        return NULL;
    const char *f = b.format ? b.format : "B";
    if (*f == '<' || *f == '=' || *f == '@') f++;
    int ok = b.itemsize == itemsize && b.ndim <= 1 &&
             ((kind == 'f' && *f == 'd') || (kind == 'i' && strchr("ilqn", *f)) ||
              (kind == 'u' && strchr("ILQN", *f)));
    if (!ok) {
        PyErr_Format(PyExc_TypeError, "%s: expected a 1-D array of %zd-byte %s, got format %s",
                     what, itemsize, kind == 'f' ? "floats" : "integers", b.format ? b.format : "B");
        PyBuffer_Release(&b);
        return NULL;
    }
    *n = (size_t)(b.len / itemsize);
    void *p = PyMem_Malloc(b.len ? (size_t)b.len : 1);
    if (p == NULL) {
        PyBuffer_Release(&b);
        PyErr_NoMemory();
        return NULL;
    }
    memcpy(p, b.buf, (size_t)b.len);
    PyBuffer_Release(&b);
    return p;
}

static int check_index(const int64_t *idx, size_t n, Py_ssize_t n_sig, const char *what)
{
    for (size_t i = 0; i < n; i++)
        if (idx[i] < 0 || idx[i] >= n_sig) {
            PyErr_Format(PyExc_ValueError, "%s: index %lld outside the signal buffer (%zd slots)",
                         what, (long long)idx[i], n_sig);
            return -1;
        }
    return 0;
}

static int is_float64(const Py_buffer *b)
{
    const char *f = b->format ? b->format : "B";
    if (*f == '<' || *f == '=' || *f == '@') f++;
    return b->itemsize == 8 && strcmp(f, "d") == 0;
}

/* A port from the 6-tuple (vr, idx, factor, offset, pos, init) kernel.py builds: factor and
 * offset for real inputs (else empty); pos and init empty but for FMI 3.0 inputs laid out over
 * whole arrays (init: the buffer's initial values, as float64). */
static int make_port(Port *p, PyObject *t, int kind, int input, int fmi3, Py_ssize_t n_sig, const char *what)
{
    size_t n_idx, n_x;
    double *init = NULL;
    if (!PyTuple_Check(t) || PyTuple_GET_SIZE(t) != 6) {
        PyErr_Format(PyExc_TypeError, "%s: expected a 6-tuple (vr, idx, factor, offset, pos, init)", what);
        return -1;
    }
    p->vr = copy_array(PyTuple_GET_ITEM(t, 0), sizeof(fmi2ValueReference), 'u', &p->nvr, what);
    if (p->vr == NULL) return -1;
    p->idx = copy_array(PyTuple_GET_ITEM(t, 1), sizeof(int64_t), 'i', &p->n, what);
    if (p->idx == NULL) return -1;
    if (check_index(p->idx, p->n, n_sig, what) < 0) return -1;
    if (kind == REAL && input) {
        p->factor = copy_array(PyTuple_GET_ITEM(t, 2), sizeof(double), 'f', &n_x, what);
        if (p->factor == NULL) return -1;
        if (n_x != p->n) {
            PyErr_Format(PyExc_ValueError, "%s: %zu inputs but %zu factors", what, p->n, n_x);
            return -1;
        }
        p->offset = copy_array(PyTuple_GET_ITEM(t, 3), sizeof(double), 'f', &n_x, what);
        if (p->offset == NULL) return -1;
        if (n_x != p->n) {
            PyErr_Format(PyExc_ValueError, "%s: %zu inputs but %zu offsets", what, p->n, n_x);
            return -1;
        }
    }
    p->pos = copy_array(PyTuple_GET_ITEM(t, 4), sizeof(int64_t), 'i', &n_idx, what);
    if (p->pos == NULL) return -1;
    init = copy_array(PyTuple_GET_ITEM(t, 5), sizeof(double), 'f', &n_x, what);
    if (init == NULL) return -1;
    p->total = n_x ? n_x : p->n;
    if (n_idx == 0) { /* signal i is value i */
        PyMem_Free(p->pos);
        p->pos = NULL;
    }
    if ((n_idx || n_x) && !(fmi3 && input)) {
        PyErr_Format(PyExc_ValueError, "%s: only FMI 3.0 inputs have a buffer layout", what);
        goto fail;
    }
    if (fmi3 ? (p->nvr > p->total || (p->n && !p->nvr)) : p->nvr != p->n) {
        PyErr_Format(PyExc_ValueError, "%s: %zu value references for %zu signals in %zu values",
                     what, p->nvr, p->n, p->total);
        goto fail;
    }
    if (p->pos == NULL ? p->total != p->n : n_idx != p->n) {
        PyErr_Format(PyExc_ValueError, "%s: %zu signals but %zu positions in %zu values",
                     what, p->n, n_idx, p->total);
        goto fail;
    }
    for (size_t i = 0; p->pos != NULL && i < p->n; i++)
        if (p->pos[i] < 0 || (size_t)p->pos[i] >= p->total) {
            PyErr_Format(PyExc_ValueError, "%s: position %lld outside the %zu values", what,
                         (long long)p->pos[i], p->total);
            goto fail;
        }
    size_t m = p->total ? p->total : 1;
    if (kind == REAL) p->rval = PyMem_Calloc(m, sizeof(double));
    else if (kind == BOOLEAN && fmi3) p->bval = PyMem_Calloc(m, sizeof(fmi3Boolean));
    else p->ival = PyMem_Calloc(m, sizeof(fmi2Integer));
    if (p->rval == NULL && p->ival == NULL && p->bval == NULL) {
        PyErr_NoMemory();
        goto fail;
    }
    for (size_t i = 0; i < n_x; i++) { /* the exact conversions of numpy's assignment */
        if (p->rval) p->rval[i] = init[i];
        else if (p->bval) p->bval[i] = init[i] != 0.0;
        else p->ival[i] = (fmi2Integer)init[i];
    }
    PyMem_Free(init);
    return 0;
fail:
    PyMem_Free(init);
    return -1;
}

static void free_port(Port *p)
{
    PyMem_Free(p->vr);
    PyMem_Free(p->idx);
    PyMem_Free(p->pos);
    PyMem_Free(p->factor);
    PyMem_Free(p->offset);
    PyMem_Free(p->rval);
    PyMem_Free(p->ival);
    PyMem_Free(p->bval);
}

static void Kernel_dealloc(Kernel *self)
{
    if (self->comps != NULL) {
        for (Py_ssize_t i = 0; i < self->n_comps; i++) {
            Comp *c = &self->comps[i];
            free_port(&c->rin); free_port(&c->iin); free_port(&c->bin);
            free_port(&c->rout); free_port(&c->iout); free_port(&c->bout);
            for (Py_ssize_t j = 0; j < c->n_typed; j++) {
                free_port(&c->typed[j].p);
                PyMem_Free(c->typed[j].buf);
            }
            PyMem_Free(c->typed);
            PyMem_Free(c->undo);
            PyMem_Free(c->iundo);
        }
        PyMem_Free(self->comps);
    }
    PyMem_Free(self->order);
    PyMem_Free(self->record);
    PyMem_Free(self->irecord);
    if (self->isig != NULL) PyBuffer_Release(&self->isig_buf);
    if (self->sig != NULL) PyBuffer_Release(&self->sig_buf);
    Py_TYPE(self)->tp_free((PyObject *)self);
}

/* A typed port from (input, kind, ctype, function address, function name, port 6-tuple). */
static int make_typed(TypedPort *tp, PyObject *t, Py_ssize_t n_sig, Py_ssize_t n_isig, const char *what)
{
    const char *name;
    if (!PyTuple_Check(t) || PyTuple_GET_SIZE(t) != 6) {
        PyErr_Format(PyExc_TypeError, "%s: expected a 6-tuple (input, kind, ctype, function, name, port)", what);
        return -1;
    }
    tp->input = PyObject_IsTrue(PyTuple_GET_ITEM(t, 0));
    tp->kind = (int)PyLong_AsLong(PyTuple_GET_ITEM(t, 1));
    tp->ctype = (int)PyLong_AsLong(PyTuple_GET_ITEM(t, 2));
    tp->fn = PyLong_AsVoidPtr(PyTuple_GET_ITEM(t, 3));
    name = PyUnicode_AsUTF8(PyTuple_GET_ITEM(t, 4));
    if (PyErr_Occurred() || tp->input < 0 || name == NULL) return -1;
    if (tp->kind < REAL || tp->kind > BOOLEAN || tp->ctype < 0 || tp->ctype >= N_CTYPES || tp->fn == NULL) {
        PyErr_Format(PyExc_ValueError, "%s: bad kind, C type or function address", what);
        return -1;
    }
    snprintf(tp->name, sizeof tp->name, "%s", name);
    /* the Port's own buffer (REAL: doubles) holds the initial values; buf their typed copy */
    if (make_port(&tp->p, PyTuple_GET_ITEM(t, 5), tp->kind == REAL ? REAL : INTEGER, tp->input, 1,
                  WIDE(tp->ctype) ? n_isig : n_sig, what) < 0)
        return -1;
    if (WIDE(tp->ctype) && (tp->kind != INTEGER || tp->p.pos != NULL)) { /* a double cannot hold their initial values */
        PyErr_Format(PyExc_ValueError, "%s: Int64 / UInt64 ports are Integer and whole arrays in order", what);
        return -1;
    }
    tp->buf = PyMem_Calloc(tp->p.total ? tp->p.total : 1, CTYPE_SIZE[tp->ctype]);
    if (tp->buf == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    for (size_t i = 0; i < tp->p.total && !WIDE(tp->ctype); i++)
        put_value(tp->buf, tp->ctype, i, tp->p.rval ? tp->p.rval[i] : (double)tp->p.ival[i]);
    return 0;
}

/* One component from the 12-tuple kernel.py builds: (component, functions, rate, fmi3,
 * error_count, real_in, integer_in, boolean_in, real_out, integer_out, boolean_out, typed). */
static int make_comp(Kernel *self, Comp *c, PyObject *t, Py_ssize_t i)
{
    static const char *port_names[] = {"real inputs", "integer inputs", "boolean inputs",
                                       "real outputs", "integer outputs", "boolean outputs"};
    char what[64];
    PyObject *fns;
    void *f[9];
    if (!PyTuple_Check(t) || PyTuple_GET_SIZE(t) != 12) {
        PyErr_Format(PyExc_TypeError, "component %zd: expected a 12-tuple", i);
        return -1;
    }
    c->c = PyLong_AsVoidPtr(PyTuple_GET_ITEM(t, 0));
    if (PyErr_Occurred()) return -1;
    c->fmi3 = PyObject_IsTrue(PyTuple_GET_ITEM(t, 3));
    if (c->fmi3 < 0) return -1;
    const Py_ssize_t n_fn = c->fmi3 ? 7 : 9;
    fns = PyTuple_GET_ITEM(t, 1);
    if (!PyTuple_Check(fns) || PyTuple_GET_SIZE(fns) != n_fn) {
        PyErr_Format(PyExc_TypeError, "component %zd: expected %zd function addresses", i, n_fn);
        return -1;
    }
    for (Py_ssize_t j = 0; j < n_fn; j++) {
        f[j] = PyLong_AsVoidPtr(PyTuple_GET_ITEM(fns, j));
        if (PyErr_Occurred()) return -1;
        if (f[j] == NULL && j < 7) { /* only fmi2GetBooleanStatus / fmi2GetRealStatus may be missing */
            PyErr_Format(PyExc_ValueError, "component %zd: a required FMI function address is 0", i);
            return -1;
        }
    }
    if (c->fmi3) {
        c->fn.f3.set_float64 = (Set3RealFn)f[0];
        c->fn.f3.set_int32 = (Set3IntFn)f[1];
        c->fn.f3.set_boolean = (Set3BoolFn)f[2];
        c->fn.f3.get_float64 = (Get3RealFn)f[3];
        c->fn.f3.get_int32 = (Get3IntFn)f[4];
        c->fn.f3.get_boolean = (Get3BoolFn)f[5];
        c->fn.f3.do_step = (DoStep3Fn)f[6];
    } else {
        c->fn.f2.set_real = (SetRealFn)f[0];
        c->fn.f2.set_integer = (SetIntFn)f[1];
        c->fn.f2.set_boolean = (SetIntFn)f[2];
        c->fn.f2.get_real = (GetRealFn)f[3];
        c->fn.f2.get_integer = (GetIntFn)f[4];
        c->fn.f2.get_boolean = (GetIntFn)f[5];
        c->fn.f2.do_step = (DoStepFn)f[6];
        c->fn.f2.get_boolean_status = (GetBoolStatusFn)f[7]; /* may be NULL */
        c->fn.f2.get_real_status = (GetRealStatusFn)f[8];       /* may be NULL */
    }
    c->rate = PyLong_AsLongLong(PyTuple_GET_ITEM(t, 2));
    if (PyErr_Occurred()) return -1;
    if (c->rate < 1) {
        PyErr_Format(PyExc_ValueError, "component %zd: rate must be >= 1, got %lld", i, c->rate);
        return -1;
    }
    c->errors = PyLong_AsVoidPtr(PyTuple_GET_ITEM(t, 4));
    if (PyErr_Occurred()) return -1;
    Port *ports[] = {&c->rin, &c->iin, &c->bin, &c->rout, &c->iout, &c->bout};
    for (int j = 0; j < 6; j++) {
        snprintf(what, sizeof what, "component %zd %s", i, port_names[j]);
        if (make_port(ports[j], PyTuple_GET_ITEM(t, 5 + j), j % 3, j < 3, c->fmi3, self->n_sig, what) < 0)
            return -1;
    }
    PyObject *typed = PyTuple_GET_ITEM(t, 11);
    if (!PyTuple_Check(typed)) {
        PyErr_Format(PyExc_TypeError, "component %zd: typed ports must be a tuple", i);
        return -1;
    }
    c->n_typed = PyTuple_GET_SIZE(typed);
    c->typed = PyMem_Calloc(c->n_typed ? (size_t)c->n_typed : 1, sizeof(TypedPort));
    if (c->typed == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    size_t n_out = c->rout.n + c->iout.n + c->bout.n, n_wide = 0;
    for (Py_ssize_t j = 0; j < c->n_typed; j++) {
        snprintf(what, sizeof what, "component %zd typed port %zd", i, j);
        if (!c->fmi3) {
            PyErr_Format(PyExc_ValueError, "%s: only FMI 3.0 components have typed ports", what);
            return -1;
        }
        if (make_typed(&c->typed[j], PyTuple_GET_ITEM(typed, j), self->n_sig, self->n_isig, what) < 0) return -1;
        if (!c->typed[j].input) *(WIDE(c->typed[j].ctype) ? &n_wide : &n_out) += c->typed[j].p.n;
    }
    c->undo = PyMem_Calloc(n_out ? n_out : 1, sizeof(double));
    c->iundo = PyMem_Calloc(n_wide ? n_wide : 1, sizeof(int64_t));
    if (c->undo == NULL || c->iundo == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    return 0;
}

static int Kernel_init(Kernel *self, PyObject *args, PyObject *kwds)
{
    static char *kwlist[] = {"sig", "components", "order", "jacobi", "start", "h", "limit",
                             "zero_first_inputs", "record", "isig", "irecord", NULL};
    PyObject *sig, *comps, *order, *record, *isig = Py_None, *irecord = Py_None;
    int jacobi, zero_first;
    size_t n;
    if (self->sig != NULL || self->comps != NULL) {
        PyErr_SetString(PyExc_RuntimeError, "Kernel already initialised");
        return -1;
    }
    if (!PyArg_ParseTupleAndKeywords(args, kwds, "OO!OpdddpO|OO", kwlist, &sig, &PyList_Type, &comps,
                                     &order, &jacobi, &self->start, &self->h, &self->limit,
                                     &zero_first, &record, &isig, &irecord))
        return -1;
    self->jacobi = jacobi;
    self->ending = -1;
    self->zero_first_inputs = zero_first;
    if (PyObject_GetBuffer(sig, &self->sig_buf, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE | PyBUF_FORMAT) < 0)
        return -1;
    if (!is_float64(&self->sig_buf)) {
        PyBuffer_Release(&self->sig_buf);
        PyErr_SetString(PyExc_TypeError, "sig: expected a writable contiguous float64 array");
        return -1;
    }
    self->sig = self->sig_buf.buf;
    self->n_sig = self->sig_buf.len / 8;
    if (isig != Py_None) {
        if (PyObject_GetBuffer(isig, &self->isig_buf, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE | PyBUF_FORMAT) < 0)
            return -1;
        const char *f = self->isig_buf.format ? self->isig_buf.format : "B";
        if (*f == '<' || *f == '=' || *f == '@') f++;
        if (self->isig_buf.itemsize != 8 || !strchr("lq", *f)) {
            PyBuffer_Release(&self->isig_buf);
            PyErr_SetString(PyExc_TypeError, "isig: expected a writable contiguous int64 array");
            return -1;
        }
        self->isig = self->isig_buf.buf;
        self->n_isig = self->isig_buf.len / 8;
    }

    self->n_comps = PyList_GET_SIZE(comps);
    self->comps = PyMem_Calloc(self->n_comps ? (size_t)self->n_comps : 1, sizeof(Comp));
    if (self->comps == NULL) {
        PyErr_NoMemory();
        return -1;
    }
    for (Py_ssize_t i = 0; i < self->n_comps; i++)
        if (make_comp(self, &self->comps[i], PyList_GET_ITEM(comps, i), i) < 0) return -1;

    int64_t *ord = copy_array(order, sizeof(int64_t), 'i', &n, "order");
    if (ord == NULL) return -1;
    self->n_order = (Py_ssize_t)n;
    self->order = PyMem_Calloc(n ? n : 1, sizeof(Py_ssize_t));
    if (self->order == NULL) {
        PyMem_Free(ord);
        PyErr_NoMemory();
        return -1;
    }
    for (size_t i = 0; i < n; i++) {
        if (ord[i] < 0 || ord[i] >= self->n_comps) {
            PyErr_Format(PyExc_ValueError, "order: component index %lld out of range", (long long)ord[i]);
            PyMem_Free(ord);
            return -1;
        }
        self->order[i] = (Py_ssize_t)ord[i];
    }
    PyMem_Free(ord);
    self->record = copy_array(record, sizeof(int64_t), 'i', &n, "record");
    if (self->record == NULL) return -1;
    self->n_record = (Py_ssize_t)n;
    if (check_index(self->record, n, self->n_sig, "record") < 0) return -1;
    if (irecord != Py_None) {
        self->irecord = copy_array(irecord, sizeof(int64_t), 'i', &n, "irecord");
        if (self->irecord == NULL) return -1;
        self->n_irecord = (Py_ssize_t)n;
        if (check_index(self->irecord, n, self->n_isig, "irecord") < 0) return -1;
    }
    return 0;
}

/* ------------------------------------------------------------------------------------------ */
/* stepping                                                                                   */

#define FAIL(fn, st)                                                              \
    do {                                                                          \
        stop->code = K_FMI_ERROR; stop->comp = ci; stop->function = (fn);         \
        stop->status = (st); stop->t = t;                                         \
        return -1;                                                                \
    } while (0)

/* buffer index of input signal i */
#define AT(p, i) ((p).pos ? (size_t)(p).pos[i] : (i))

static int set_inputs(Kernel *K, Py_ssize_t ci, int zero, double t, Stop *stop)
{
    Comp *c = &K->comps[ci];
    const double *sig = K->sig;
    int s;
    size_t i;
    if (c->rin.n) {
        for (i = 0; i < c->rin.n; i++)
            c->rin.rval[AT(c->rin, i)] = zero ? 0.0 : sig[c->rin.idx[i]] * c->rin.factor[i] + c->rin.offset[i];
        if (c->fmi3) {
            if ((s = c->fn.f3.set_float64(c->c, c->rin.vr, c->rin.nvr, c->rin.rval, c->rin.total)) > fmi2Warning)
                FAIL("fmi3SetFloat64", s);
        } else if ((s = c->fn.f2.set_real(c->c, c->rin.vr, c->rin.n, c->rin.rval)) > fmi2Warning)
            FAIL("fmi2SetReal", s);
    }
    if (c->iin.n) {
        for (i = 0; i < c->iin.n; i++)
            c->iin.ival[AT(c->iin, i)] = zero ? 0 : (fmi2Integer)sig[c->iin.idx[i]];
        if (c->fmi3) {
            if ((s = c->fn.f3.set_int32(c->c, c->iin.vr, c->iin.nvr, c->iin.ival, c->iin.total)) > fmi2Warning)
                FAIL("fmi3SetInt32", s);
        } else if ((s = c->fn.f2.set_integer(c->c, c->iin.vr, c->iin.n, c->iin.ival)) > fmi2Warning)
            FAIL("fmi2SetInteger", s);
    }
    if (c->bin.n) {
        if (c->fmi3) {
            for (i = 0; i < c->bin.n; i++)
                c->bin.bval[AT(c->bin, i)] = zero ? false : sig[c->bin.idx[i]] != 0.0;
            if ((s = c->fn.f3.set_boolean(c->c, c->bin.vr, c->bin.nvr, c->bin.bval, c->bin.total)) > fmi2Warning)
                FAIL("fmi3SetBoolean", s);
        } else {
            for (i = 0; i < c->bin.n; i++)
                c->bin.ival[i] = zero ? 0 : sig[c->bin.idx[i]] != 0.0;
            if ((s = c->fn.f2.set_boolean(c->c, c->bin.vr, c->bin.n, c->bin.ival)) > fmi2Warning)
                FAIL("fmi2SetBoolean", s);
        }
    }
    for (Py_ssize_t j = 0; j < c->n_typed; j++) {
        TypedPort *tp = &c->typed[j];
        if (!tp->input || !tp->p.n) continue;
        for (i = 0; WIDE(tp->ctype) && i < tp->p.n; i++) /* exact: the int64 bits as they are */
            ((int64_t *)tp->buf)[i] = zero ? 0 : K->isig[tp->p.idx[i]];
        for (i = 0; !WIDE(tp->ctype) && i < tp->p.n; i++) {
            const double v = sig[tp->p.idx[i]];
            put_value(tp->buf, tp->ctype, AT(tp->p, i),
                      zero ? 0.0 : tp->kind == REAL ? v * tp->p.factor[i] + tp->p.offset[i] : v);
        }
        if ((s = ((Set3AnyFn)tp->fn)(c->c, tp->p.vr, tp->p.nvr, tp->buf, tp->p.total)) > fmi2Warning)
            FAIL(tp->name, s);
    }
    return 0;
}

/* fmi2DoStep; 0 after a normal step, and after a step the FMU ended the simulation at its end
 * (fmi2LastSuccessfulTime = t + h: as orchestrator/fmu.py's Instance2.do_step, the macro step
 * finishes and the run stops after it, like FMI 3.0's terminateSimulation). */
static int do_step2(Kernel *K, Py_ssize_t ci, double t, Stop *stop)
{
    Comp *c = &K->comps[ci];
    const int64_t errors_before = c->errors ? *c->errors : 0;
    const double h = (double)c->rate * K->h;
    call_started(K, ci, t);
    fmi2Status s = c->fn.f2.do_step(c->c, t, h, 1);
    call_returned(K);
    if (s > fmi2Warning) {
        fmi2Boolean done = 0;
        fmi2Real last = t;
        /* an end the FMU explains with an error-level log message is a fault (pythonfmu
         * reports every failed step as fmi2Discard with fmi2Terminated true) */
        if (s == fmi2Discard && (c->errors == NULL || *c->errors == errors_before) &&
            c->fn.f2.get_boolean_status != NULL &&
            c->fn.f2.get_boolean_status(c->c, fmi2Terminated, &done) == fmi2OK && done) {
            if (c->fn.f2.get_real_status != NULL &&
                c->fn.f2.get_real_status(c->c, fmi2LastSuccessfulTime, &last) == fmi2OK &&
                last >= t + h * (1 - 1e-9)) {
                if (K->ending < 0) {
                    K->ending = ci; K->ending_t = t + h;
                }
                return 0;
            }
            stop->code = K_TERMINATED; stop->comp = ci; stop->t = t;
            return -1;
        }
        FAIL("fmi2DoStep", s);
    }
    return 0;
}

/* fmi3DoStep (noSetFMUStatePriorToCurrentPoint true); 0 after a completed step. Decided as
 * orchestrator/fmu.py's Instance3.do_step decides: a completed step with terminateSimulation
 * marks the kernel's `ending` (the macro step finishes, then the run stops); an uncompleted
 * one (fmi3Discard) stops it at t. */
static int do_step3(Kernel *K, Py_ssize_t ci, double t, Stop *stop)
{
    Comp *c = &K->comps[ci];
    const int64_t errors_before = c->errors ? *c->errors : 0;
    const double h = (double)c->rate * K->h;
    fmi3Boolean event = false, terminate = false, early = false;
    double last = 0.0;
    call_started(K, ci, t);
    fmi3Status s = c->fn.f3.do_step(c->c, t, h, true, &event, &terminate, &early, &last);
    call_returned(K);
    /* an end the FMU explains with an error-level log message is a fault (pythonfmu3 reports
     * a failed step as fmi3Discard with terminateSimulation true) */
    const int quiet = c->errors == NULL || *c->errors == errors_before;
    if (s <= fmi2Warning && early) { /* instantiated without early return: a fault */
        stop->code = K_EARLY_RETURN; stop->comp = ci; stop->t = t; stop->value = last;
        return -1;
    }
    if (s <= fmi2Warning && terminate && quiet && K->ending < 0) {
        K->ending = ci; K->ending_t = t + h;
    }
    if (s <= fmi2Warning && (quiet || !terminate)) return 0;
    if (s == fmi2Discard && terminate && quiet) {
        stop->code = K_TERMINATED; stop->comp = ci; stop->t = t;
        return -1;
    }
    FAIL("fmi3DoStep", s);
}

/* doStep then get the outputs into the pending buffers. */
static int step_comp(Kernel *K, Py_ssize_t ci, double t, Stop *stop)
{
    Comp *c = &K->comps[ci];
    int s;
    if (c->fmi3) {
        if (do_step3(K, ci, t, stop) < 0) return -1;
        if (c->rout.n && (s = c->fn.f3.get_float64(c->c, c->rout.vr, c->rout.nvr, c->rout.rval, c->rout.n)) > fmi2Warning)
            FAIL("fmi3GetFloat64", s);
        if (c->iout.n && (s = c->fn.f3.get_int32(c->c, c->iout.vr, c->iout.nvr, c->iout.ival, c->iout.n)) > fmi2Warning)
            FAIL("fmi3GetInt32", s);
        if (c->bout.n && (s = c->fn.f3.get_boolean(c->c, c->bout.vr, c->bout.nvr, c->bout.bval, c->bout.n)) > fmi2Warning)
            FAIL("fmi3GetBoolean", s);
        for (Py_ssize_t j = 0; j < c->n_typed; j++) {
            TypedPort *tp = &c->typed[j];
            if (!tp->input && tp->p.n && (s = ((Get3AnyFn)tp->fn)(c->c, tp->p.vr, tp->p.nvr, tp->buf, tp->p.n)) > fmi2Warning)
                FAIL(tp->name, s);
        }
        return 0;
    }
    if (do_step2(K, ci, t, stop) < 0) return -1;
    if (c->rout.n && (s = c->fn.f2.get_real(c->c, c->rout.vr, c->rout.n, c->rout.rval)) > fmi2Warning)
        FAIL("fmi2GetReal", s);
    if (c->iout.n && (s = c->fn.f2.get_integer(c->c, c->iout.vr, c->iout.n, c->iout.ival)) > fmi2Warning)
        FAIL("fmi2GetInteger", s);
    if (c->bout.n && (s = c->fn.f2.get_boolean(c->c, c->bout.vr, c->bout.n, c->bout.ival)) > fmi2Warning)
        FAIL("fmi2GetBoolean", s);
    return 0;
}

/* Check the pending Real outputs against the divergence limit, then copy pending into sig
 * (keeping the overwritten values for undo). t: the time the values belong to. */
static int publish(Kernel *K, Py_ssize_t ci, double t, Stop *stop)
{
    Comp *c = &K->comps[ci];
    double *sig = K->sig, *u = c->undo;
    size_t i;
    for (i = 0; i < c->rout.n; i++)
        if (!(fabs(c->rout.rval[i]) <= K->limit) || isinf(c->rout.rval[i])) { /* NaN and inf fail too */
            stop->code = K_DIVERGED; stop->comp = ci; stop->index = (Py_ssize_t)i;
            stop->value = c->rout.rval[i]; stop->t = t;
            return -1;
        }
    Py_ssize_t real_index = (Py_ssize_t)c->rout.n; /* typed Real outputs follow the Float64 ones */
    for (Py_ssize_t j = 0; j < c->n_typed; j++) {
        const TypedPort *tp = &c->typed[j];
        if (tp->input || tp->kind != REAL) continue;
        for (i = 0; i < tp->p.n; i++, real_index++) {
            const double v = get_value(tp->buf, tp->ctype, i);
            if (!(fabs(v) <= K->limit) || isinf(v)) {
                stop->code = K_DIVERGED; stop->comp = ci; stop->index = real_index;
                stop->value = v; stop->t = t;
                return -1;
            }
        }
    }
    for (i = 0; i < c->rout.n; i++) { *u++ = sig[c->rout.idx[i]]; sig[c->rout.idx[i]] = c->rout.rval[i]; }
    for (i = 0; i < c->iout.n; i++) { *u++ = sig[c->iout.idx[i]]; sig[c->iout.idx[i]] = (double)c->iout.ival[i]; }
    for (i = 0; i < c->bout.n; i++) {
        *u++ = sig[c->bout.idx[i]];
        sig[c->bout.idx[i]] = (c->fmi3 ? c->bout.bval[i] : c->bout.ival[i] != 0) ? 1.0 : 0.0;
    }
    int64_t *iu = c->iundo;
    for (Py_ssize_t j = 0; j < c->n_typed; j++) {
        const TypedPort *tp = &c->typed[j];
        if (tp->input) continue;
        for (i = 0; WIDE(tp->ctype) && i < tp->p.n; i++) {
            *iu++ = K->isig[tp->p.idx[i]];
            K->isig[tp->p.idx[i]] = ((const int64_t *)tp->buf)[i];
        }
        for (i = 0; !WIDE(tp->ctype) && i < tp->p.n; i++) {
            *u++ = sig[tp->p.idx[i]];
            sig[tp->p.idx[i]] = get_value(tp->buf, tp->ctype, i);
        }
    }
    c->published = 1;
    return 0;
}

/* Put back what this macro step published (reverse order: a slot written twice ends right). */
static void undo(Kernel *K)
{
    for (Py_ssize_t j = K->n_order - 1; j >= 0; j--) {
        Comp *c = &K->comps[K->order[j]];
        if (!c->published) continue;
        const double *u = c->undo;
        size_t i;
        for (i = 0; i < c->rout.n; i++) K->sig[c->rout.idx[i]] = *u++;
        for (i = 0; i < c->iout.n; i++) K->sig[c->iout.idx[i]] = *u++;
        for (i = 0; i < c->bout.n; i++) K->sig[c->bout.idx[i]] = *u++;
        const int64_t *iu = c->iundo;
        for (Py_ssize_t m = 0; m < c->n_typed; m++) {
            const TypedPort *tp = &c->typed[m];
            for (i = 0; !tp->input && i < tp->p.n; i++) {
                if (WIDE(tp->ctype)) K->isig[tp->p.idx[i]] = *iu++;
                else K->sig[tp->p.idx[i]] = *u++;
            }
        }
        c->published = 0;
    }
}

/* One macro step k. 0, or -1 with *stop filled and sig as it was at t_k. */
static int macro_step(Kernel *K, long long k, Stop *stop)
{
    const double t = K->start + (double)k * K->h;
    const double t_next = K->start + (double)(k + 1) * K->h;
    const int zero = K->zero_first_inputs && k == 0;
    Py_ssize_t j, ci;
    int rc = 0;
    for (j = 0; j < K->n_order; j++) K->comps[K->order[j]].published = 0;
    K->ending = -1;
    if (K->jacobi) {
        for (j = 0; j < K->n_order && rc == 0; j++)
            if (k % K->comps[ci = K->order[j]].rate == 0) rc = set_inputs(K, ci, zero, t, stop);
        for (j = 0; j < K->n_order && rc == 0; j++)
            if (k % K->comps[ci = K->order[j]].rate == 0) rc = step_comp(K, ci, t, stop);
        for (j = 0; j < K->n_order && rc == 0; j++)
            if ((k + 1) % K->comps[ci = K->order[j]].rate == 0) rc = publish(K, ci, t_next, stop);
    } else {
        for (j = 0; j < K->n_order && rc == 0; j++) {
            Comp *c = &K->comps[ci = K->order[j]];
            if (k % c->rate == 0) {
                rc = set_inputs(K, ci, zero, t, stop);
                if (rc == 0) rc = step_comp(K, ci, t, stop);
            }
            if (rc == 0 && (k + 1) % c->rate == 0) rc = publish(K, ci, t_next, stop);
        }
    }
    if (rc != 0) undo(K);
    return rc;
}

static long long n_records(long long k0, long long k_end, long long k_stop, long long every)
{
    if (k_end <= k0) return 0;
    long long n = k_end / every - k0 / every; /* multiples of every in (k0, k_end] (k0 >= 0) */
    if (k_stop > k0 && k_stop <= k_end && k_stop % every != 0) n++;
    return n;
}

static PyObject *Kernel_run(Kernel *self, PyObject *args)
{
    long long k0, k_end, k_stop, every, k;
    PyObject *times_obj, *rows_obj, *progress_obj = Py_None, *irows_obj = Py_None;
    Py_buffer tb, rb, pb = {0}, ib = {0};
    int have_ib = 0;
    if (!PyArg_ParseTuple(args, "LLLLOO|OO", &k0, &k_end, &k_stop, &every, &times_obj, &rows_obj, &progress_obj,
                          &irows_obj))
        return NULL;
    if (k0 < 0 || every < 1) {
        PyErr_SetString(PyExc_ValueError, "run: k0 must be >= 0 and record_every >= 1");
        return NULL;
    }
    if (PyObject_GetBuffer(times_obj, &tb, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE | PyBUF_FORMAT) < 0)
        return NULL;
    if (PyObject_GetBuffer(rows_obj, &rb, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE | PyBUF_FORMAT) < 0) {
        PyBuffer_Release(&tb);
        return NULL;
    }
    if (!is_float64(&tb) || !is_float64(&rb)) {
        PyBuffer_Release(&tb);
        PyBuffer_Release(&rb);
        PyErr_SetString(PyExc_TypeError, "run: times_out and rows_out must be C-contiguous float64 arrays");
        return NULL;
    }
    long long cap = tb.len / 8;
    if (self->n_record && rb.len / 8 / self->n_record < cap) cap = rb.len / 8 / self->n_record;
    if (self->n_irecord) { /* the int64 rows (Int64 / UInt64 columns) */
        if (irows_obj == Py_None ||
            PyObject_GetBuffer(irows_obj, &ib, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE | PyBUF_FORMAT) < 0) {
            if (irows_obj == Py_None)
                PyErr_SetString(PyExc_TypeError, "run: irows_out is needed for the recorded int64 signals");
            PyBuffer_Release(&tb);
            PyBuffer_Release(&rb);
            return NULL;
        }
        have_ib = 1;
        const char *f = ib.format ? ib.format : "B";
        if (*f == '<' || *f == '=' || *f == '@') f++;
        if (ib.itemsize != 8 || !strchr("lq", *f)) {
            PyBuffer_Release(&tb);
            PyBuffer_Release(&rb);
            PyBuffer_Release(&ib);
            PyErr_SetString(PyExc_TypeError, "run: irows_out must be a C-contiguous int64 array");
            return NULL;
        }
        if (ib.len / 8 / self->n_irecord < cap) cap = ib.len / 8 / self->n_irecord;
    }
    if (n_records(k0, k_end, k_stop, every) > cap) {
        PyBuffer_Release(&tb);
        PyBuffer_Release(&rb);
        if (have_ib) PyBuffer_Release(&ib);
        PyErr_Format(PyExc_ValueError, "run: steps %lld..%lld record %lld rows, the buffers hold %lld",
                     k0, k_end, n_records(k0, k_end, k_stop, every), cap);
        return NULL;
    }
    if (progress_obj != Py_None) {
        if (PyObject_GetBuffer(progress_obj, &pb, PyBUF_C_CONTIGUOUS | PyBUF_WRITABLE | PyBUF_FORMAT) < 0) {
            PyBuffer_Release(&tb);
            PyBuffer_Release(&rb);
            if (have_ib) PyBuffer_Release(&ib);
            return NULL;
        }
        if (!is_float64(&pb) || pb.len < 4 * 8) {
            PyBuffer_Release(&tb);
            PyBuffer_Release(&rb);
            if (have_ib) PyBuffer_Release(&ib);
            PyBuffer_Release(&pb);
            PyErr_SetString(PyExc_TypeError, "run: progress must be a C-contiguous float64 array of 4 or more");
            return NULL;
        }
        self->progress = pb.buf;
        self->progress[3] = 0.0;
    }
    double *times = tb.buf, *rows = rb.buf;
    int64_t *irows = ib.buf;
    Py_ssize_t n_rows = 0, r;
    Stop stop = {K_OK, -1, NULL, 0, -1, 0.0, 0.0};
    /* The GIL is released while the FMUs step: a Python FMU takes it back for each call
     * (pythonfmu's PyGILState_Ensure), and another thread (a campaign worker's timeout
     * watchdog, a progress bar) can run while a native FMU computes or hangs. */
    Py_BEGIN_ALLOW_THREADS
    for (k = k0; k < k_end; k++) {
        if (macro_step(self, k, &stop) != 0) break;
        long long kn = k + 1;
        if (kn % every == 0 || kn == k_stop) {
            times[n_rows] = self->start + (double)kn * self->h;
            double *row = rows + n_rows * self->n_record;
            for (r = 0; r < self->n_record; r++) row[r] = self->sig[self->record[r]];
            for (r = 0; r < self->n_irecord; r++) irows[n_rows * self->n_irecord + r] = self->isig[self->irecord[r]];
            n_rows++;
            if (self->progress) self->progress[3] = (double)n_rows;
        }
        if (self->ending >= 0) { /* the macro step is done and published: end at t_{k+1} */
            stop.code = K_TERMINATED; stop.comp = self->ending; stop.t = self->ending_t;
            k = kn;
            break;
        }
    }
    Py_END_ALLOW_THREADS
    PyBuffer_Release(&tb);
    PyBuffer_Release(&rb);
    if (have_ib) PyBuffer_Release(&ib);
    if (self->progress) {
        self->progress = NULL;
        PyBuffer_Release(&pb);
    }
    switch (stop.code) {
    case K_OK:
        return Py_BuildValue("(iLnnO)", K_OK, k, n_rows, (Py_ssize_t)-1, Py_None);
    case K_TERMINATED:
        return Py_BuildValue("(iLnnd)", stop.code, k, n_rows, stop.comp, stop.t);
    case K_EARLY_RETURN:
        return Py_BuildValue("(iLnn(dd))", stop.code, k, n_rows, stop.comp, stop.t, stop.value);
    case K_DIVERGED:
        return Py_BuildValue("(iLnn(ndd))", stop.code, k, n_rows, stop.comp, stop.index, stop.value, stop.t);
    default:
        return Py_BuildValue("(iLnn(sid))", stop.code, k, n_rows, stop.comp, stop.function, stop.status, stop.t);
    }
}

static PyMethodDef Kernel_methods[] = {
    {"run", (PyCFunction)Kernel_run, METH_VARARGS,
     "run(k0, k_end, k_stop, record_every, times_out, rows_out[, progress[, irows_out]]) -> (code, k_reached, n_rows, comp, detail)"},
    {NULL, NULL, 0, NULL}};

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "orchestrator._kernel.Kernel",
    .tp_basicsize = sizeof(Kernel),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "Compiled fixed-step master over FMI 2.0 and FMI 3.0 FMUs (see orchestrator/kernel.py).",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Kernel_init,
    .tp_dealloc = (destructor)Kernel_dealloc,
    .tp_methods = Kernel_methods,
};

/* Model Exchange: the integrators and the event loop of orchestrator/me.py in C (a separate file
 * for readability; compiled into this module). */
#include "_me.c"

static PyMethodDef module_methods[] = {
    ME_METHODS
    {NULL, NULL, 0, NULL}};

static struct PyModuleDef kernel_module = {PyModuleDef_HEAD_INIT, "_kernel",
                                           "Compiled stepping kernel of dobsim's masters.", -1, module_methods};

PyMODINIT_FUNC PyInit__kernel(void)
{
    if (PyType_Ready(&KernelType) < 0) return NULL;
    PyObject *m = PyModule_Create(&kernel_module);
    if (m == NULL) return NULL;
    Py_INCREF(&KernelType);
    if (PyModule_AddObject(m, "Kernel", (PyObject *)&KernelType) < 0) {
        Py_DECREF(&KernelType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
