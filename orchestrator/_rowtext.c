/* Recorded rows as text: the compiled fast path of orchestrator/rowtext.py (same output, byte for
 * byte; tests/test_results_files.py compares the two, and the shortest float text against repr()).
 * The numbers are formatted without the GIL (a results writer thread formats while the stepping
 * thread steps): '%.17g' by the C library's correctly rounded printf, JSON's float text (Python's
 * repr, the shortest that reads back) by trying fewer digits with printf and strtod. Where the C
 * library's decimal point is not '.' (a locale) the numbers take CPython's PyOS_double_to_string. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <locale.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "mcap_messages writes MCAP's little-endian integers as stored: build without it (the Python path)"
#endif
#include <string.h>

/* raw memory, so that it grows without the GIL; a failed allocation is remembered in failed */
typedef struct { char *p; Py_ssize_t n, cap; int failed; } Buf;

static int put(Buf *b, const char *s, Py_ssize_t len) {
    if (b->failed) return -1;
    if (b->n + len > b->cap) {
        Py_ssize_t cap = b->cap ? b->cap : 4096;
        while (cap < b->n + len) cap *= 2;
        char *p = PyMem_RawRealloc(b->p, cap);
        if (!p) { b->failed = 1; return -1; }
        b->p = p; b->cap = cap;
    }
    memcpy(b->p + b->n, s, len);
    b->n += len;
    return 0;
}

/* The first p significant digits of a > 0 (correctly rounded) into d, and the decimal point
 * position (a = 0.d * 10**decpt); e17 holds a's 17 digits ("%.16e"), rounded from when that is exact. */
static void digits_of(double a, const char *e17, int p, char *d, int *decpt) {
    int e = atoi(e17 + 19);
    char all[17];
    all[0] = e17[0];
    memcpy(all + 1, e17 + 2, 16);
    *decpt = e + 1;
    if (p == 17) { memcpy(d, all, 17); return; }
    int up = all[p] > '5', tie = all[p] == '5';
    for (int i = p + 1; tie && i < 17; i++)
        if (all[i] != '0') { tie = 0; up = 1; }
    if (tie) {  /* ...5000: the 17 digits are rounded themselves; ask printf for p */
        char s[40];
        snprintf(s, sizeof s, "%.*e", p - 1, a);
        d[0] = s[0];
        if (p > 1) memcpy(d + 1, s + 2, p - 1);
        *decpt = atoi(strchr(s, 'e') + 1) + 1;
        return;
    }
    memcpy(d, all, p);
    if (!up) return;
    int i = p - 1;
    while (i >= 0 && d[i] == '9') d[i--] = '0';
    if (i >= 0) { d[i]++; return; }
    d[0] = '1';  /* 9.99 -> 10.0 */
    for (i = 1; i < p; i++) d[i] = '0';
    *decpt += 1;
}

static double read_back(const char *d, int p, int decpt) {
    char s[48];
    int n = 0;
    s[n++] = d[0];
    s[n++] = '.';
    memcpy(s + n, d + 1, p - 1);
    n += p - 1;
    snprintf(s + n, sizeof s - n, "e%d", decpt - 1);
    return strtod(s, NULL);
}

/* Do p digits read back as a? d gets them: the nearest p-digit decimal, or (a a power of two,
 * whose interval is narrower below) the next one above. */
static int reads_back(double a, const char *e17, int p, int pow2, char *d, int *decpt) {
    digits_of(a, e17, p, d, decpt);
    double back = read_back(d, p, *decpt);
    if (back == a) return 1;
    if (!pow2 || back > a) return 0;
    int i = p - 1;
    while (i >= 0 && d[i] == '9') d[i--] = '0';
    if (i >= 0) d[i]++;
    else { d[0] = '1'; for (i = 1; i < p; i++) d[i] = '0'; *decpt += 1; }
    return read_back(d, p, *decpt) == a;
}

/* repr(v) of a finite v: the shortest digits that read back, fixed notation for 1e-4 <= |v| < 1e16. */
static int repr_double(char *out, double v) {
    if (v == 0) return sprintf(out, signbit(v) ? "-0.0" : "0.0");
    int n = 0, exp2;
    if (v < 0) out[n++] = '-';
    double a = fabs(v);
    int pow2 = frexp(a, &exp2) == 0.5;
    char e17[40], d[17];
    snprintf(e17, sizeof e17, "%.16e", a);
    int p, decpt;
    if (!reads_back(a, e17, 16, pow2, d, &decpt)) {
        p = 17;
        digits_of(a, e17, 17, d, &decpt);
    } else if (!reads_back(a, e17, 15, pow2, d, &decpt)) {  /* most values of a run: 16 or 17 */
        p = 16;
        reads_back(a, e17, 16, pow2, d, &decpt);
    } else {  /* the fewest digits: reading back holds from some count on */
        int lo = 1, hi = 15;
        while (lo < hi) {
            int mid = (lo + hi) / 2;
            if (reads_back(a, e17, mid, pow2, d, &decpt)) hi = mid;
            else lo = mid + 1;
        }
        p = hi;
        reads_back(a, e17, p, pow2, d, &decpt);
    }
    while (p > 1 && d[p - 1] == '0') p--;
    if (decpt > -4 && decpt <= 16) {
        if (decpt <= 0) {
            out[n++] = '0'; out[n++] = '.';
            for (int i = 0; i < -decpt; i++) out[n++] = '0';
            memcpy(out + n, d, p); n += p;
        } else if (decpt >= p) {
            memcpy(out + n, d, p); n += p;
            for (int i = p; i < decpt; i++) out[n++] = '0';
            out[n++] = '.'; out[n++] = '0';
        } else {
            memcpy(out + n, d, decpt); n += decpt;
            out[n++] = '.';
            memcpy(out + n, d + decpt, p - decpt); n += p - decpt;
        }
        out[n] = 0;
        return n;
    }
    out[n++] = d[0];
    if (p > 1) { out[n++] = '.'; memcpy(out + n, d + 1, p - 1); n += p - 1; }
    return n + sprintf(out + n, "e%c%02d", decpt - 1 < 0 ? '-' : '+', abs(decpt - 1));
}

/* Without the GIL only where asked (a process on one core formats faster with CPython's dtoa,
 * and has no core to overlap with) and where the C library's decimal point is '.'. */
static int c_locale(int gil_free) {
    if (!gil_free) return 0;
    const char *point = localeconv()->decimal_point;
    return point && point[0] == '.' && point[1] == 0;
}

/* '%.17g' (CSV) when json is 0; json.dumps's text of a float (repr; NaN, Infinity) when 1.
 * Called without the GIL when fast (the C locale), with it otherwise. */
static int put_double(Buf *b, double v, int json, int fast) {
    char s[48];
    if (!isfinite(v)) {
        const char *t = isnan(v) ? (json ? "NaN" : "nan") : v > 0 ? (json ? "Infinity" : "inf")
                                                                  : (json ? "-Infinity" : "-inf");
        return put(b, t, (Py_ssize_t)strlen(t));
    }
    if (fast) {
        int n = json ? repr_double(s, v) : snprintf(s, sizeof s, "%.17g", v);
        return put(b, s, n);
    }
    char *t = json ? PyOS_double_to_string(v, 'r', 0, Py_DTSF_ADD_DOT_0, NULL)
                   : PyOS_double_to_string(v, 'g', 17, 0, NULL);
    if (!t) { b->failed = 1; return -1; }
    int rc = put(b, t, (Py_ssize_t)strlen(t));
    PyMem_Free(t);
    return rc;
}

/* repr_text(v) -> str: repr_double's text, for the tests against repr(). */
static PyObject *repr_text(PyObject *self, PyObject *arg) {
    double v = PyFloat_AsDouble(arg);
    if (v == -1.0 && PyErr_Occurred()) return NULL;
    if (!isfinite(v)) return PyObject_Repr(arg);
    char s[48];
    int n = repr_double(s, v);
    return PyUnicode_FromStringAndSize(s, n);
}

static int as_doubles(PyObject *obj, Py_buffer *view, const char *what) {
    if (PyObject_GetBuffer(obj, view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return -1;
    if (view->itemsize != sizeof(double) || !view->format || strcmp(view->format, "d") != 0) {
        PyBuffer_Release(view);
        PyErr_Format(PyExc_TypeError, "%s: expected contiguous float64", what);
        return -1;
    }
    return 0;
}

/* csv_rows(times, data, m, gil_free=False) -> bytes: "t,v1,...,vm\n" per row, %.17g; data is
 * n x m row-major. */
static PyObject *csv_rows(PyObject *self, PyObject *args) {
    PyObject *t_obj, *d_obj;
    Py_ssize_t m;
    int gil_free = 0;
    if (!PyArg_ParseTuple(args, "OOn|p", &t_obj, &d_obj, &m, &gil_free)) return NULL;
    Py_buffer tv, dv;
    if (as_doubles(t_obj, &tv, "times") < 0) return NULL;
    if (as_doubles(d_obj, &dv, "data") < 0) { PyBuffer_Release(&tv); return NULL; }
    Py_ssize_t n = tv.len / (Py_ssize_t)sizeof(double);
    const double *t = tv.buf, *d = dv.buf;
    PyObject *out = NULL;
    Buf b = {0};
    if (dv.len != n * m * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_ValueError, "data: expected len(times) rows of m values");
        goto done;
    }
    int fast = c_locale(gil_free), failed = 0;
    PyThreadState *ts = fast ? PyEval_SaveThread() : NULL;
    for (Py_ssize_t i = 0; i < n && !failed; i++) {
        failed = put_double(&b, t[i], 0, fast) < 0;
        for (Py_ssize_t j = 0; j < m && !failed; j++)
            failed = put(&b, ",", 1) < 0 || put_double(&b, d[i * m + j], 0, fast) < 0;
        failed = failed || put(&b, "\n", 1) < 0;
    }
    if (ts) PyEval_RestoreThread(ts);
    if (failed) {
        if (!PyErr_Occurred()) PyErr_NoMemory();
        goto done;
    }
    out = PyBytes_FromStringAndSize(b.p ? b.p : "", b.n);
done:
    PyMem_RawFree(b.p);
    PyBuffer_Release(&tv);
    PyBuffer_Release(&dv);
    return out;
}

/* json_messages(times, data, m, parts, kinds, cols, gil_free=False) -> list of bytes, one per row:
 * parts[0] time parts[1] value(cols[0]) parts[2] ... parts[-1], kinds[j] in b"RIB" (Real, an
 * integer kind, Boolean) saying how data[:, cols[j]] is written. */
static PyObject *json_messages(PyObject *self, PyObject *args) {
    PyObject *t_obj, *d_obj, *parts, *cols;
    Py_ssize_t m;
    const char *kinds;
    Py_ssize_t nk;
    int gil_free = 0;
    if (!PyArg_ParseTuple(args, "OOnO!y#O!|p", &t_obj, &d_obj, &m, &PyTuple_Type, &parts, &kinds, &nk,
                          &PyTuple_Type, &cols, &gil_free)) return NULL;
    Py_ssize_t nc = PyTuple_GET_SIZE(cols);
    if (nk != nc || PyTuple_GET_SIZE(parts) != nc + 2) {
        PyErr_SetString(PyExc_ValueError, "json_messages: expected len(parts) == len(kinds) + 2 == len(cols) + 2");
        return NULL;
    }
    Py_buffer tv, dv;
    if (as_doubles(t_obj, &tv, "times") < 0) return NULL;
    if (as_doubles(d_obj, &dv, "data") < 0) { PyBuffer_Release(&tv); return NULL; }
    Py_ssize_t n = tv.len / (Py_ssize_t)sizeof(double);
    const double *t = tv.buf, *d = dv.buf;
    PyObject *out = NULL, *list = NULL;
    Py_ssize_t *col = PyMem_Malloc((nc + 1) * sizeof(Py_ssize_t));
    Buf b = {0};
    if (!col) { PyErr_NoMemory(); goto done; }
    if (dv.len != n * m * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_ValueError, "data: expected len(times) rows of m values");
        goto done;
    }
    for (Py_ssize_t j = 0; j < nc; j++) {
        col[j] = PyLong_AsSsize_t(PyTuple_GET_ITEM(cols, j));
        if (col[j] == -1 && PyErr_Occurred()) goto done;
        if (col[j] < 0 || col[j] >= m) { PyErr_SetString(PyExc_IndexError, "cols: column out of range"); goto done; }
    }
    for (Py_ssize_t j = 0; j < nc + 2; j++)
        if (!PyBytes_Check(PyTuple_GET_ITEM(parts, j))) { PyErr_SetString(PyExc_TypeError, "parts: expected bytes"); goto done; }
    const char **ps = PyMem_Malloc((nc + 2) * sizeof(char *));
    Py_ssize_t *pn = PyMem_Malloc((nc + 2) * sizeof(Py_ssize_t)), *ends = PyMem_Malloc((n + 1) * sizeof(Py_ssize_t));
    if (!ps || !pn || !ends) { PyErr_NoMemory(); goto free; }
    for (Py_ssize_t j = 0; j < nc + 2; j++) {
        ps[j] = PyBytes_AS_STRING(PyTuple_GET_ITEM(parts, j));
        pn[j] = PyBytes_GET_SIZE(PyTuple_GET_ITEM(parts, j));
    }
    /* every message into one buffer without the GIL, then one bytes object each */
    int fast = c_locale(gil_free), failed = 0;
    PyThreadState *ts = fast ? PyEval_SaveThread() : NULL;
    ends[0] = 0;
    for (Py_ssize_t i = 0; i < n && !failed; i++) {
        failed = put(&b, ps[0], pn[0]) < 0 || put_double(&b, t[i], 1, fast) < 0;
        for (Py_ssize_t j = 0; j < nc && !failed; j++) {
            double v = d[i * m + col[j]];
            if (put(&b, ps[j + 1], pn[j + 1]) < 0) failed = 1;
            else if (kinds[j] == 'R') failed = put_double(&b, v, 1, fast) < 0;
            else if (kinds[j] == 'B') failed = v != 0 ? put(&b, "true", 4) < 0 : put(&b, "false", 5) < 0;
            else {
                char s[32];
                failed = put(&b, s, snprintf(s, sizeof s, "%lld", (long long)v)) < 0;
            }
        }
        failed = failed || put(&b, ps[nc + 1], pn[nc + 1]) < 0;
        ends[i + 1] = b.n;
    }
    if (ts) PyEval_RestoreThread(ts);
    if (failed) {
        if (!PyErr_Occurred()) PyErr_NoMemory();
        goto free;
    }
    if (!(list = PyList_New(n))) goto free;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *msg = PyBytes_FromStringAndSize(b.p + ends[i], ends[i + 1] - ends[i]);
        if (!msg) goto free;
        PyList_SET_ITEM(list, i, msg);
    }
    out = list;
    list = NULL;
free:
    PyMem_Free(ps);
    PyMem_Free(pn);
    PyMem_Free(ends);
    goto done;
done:
    Py_XDECREF(list);
    PyMem_Free(col);
    PyMem_Free(b.p);
    PyBuffer_Release(&tv);
    PyBuffer_Release(&dv);
    return out;
}

/* mcap_messages(log_times, sequences, channel_ids, messages) -> bytes: the MCAP Message records
 * of a block, row by row and channel by channel: opcode 0x05, record length, channel id (u16),
 * sequence (u32), log time and publish time (u64, both log_times[i]), the payload. log_times and
 * sequences are n little-endian u64 (bytes); messages[j] is the list of n payloads of channel
 * channel_ids[j]. */
static PyObject *mcap_messages(PyObject *self, PyObject *args) {
    const char *tb, *sb;
    Py_ssize_t tn, sn;
    PyObject *ids, *messages;
    if (!PyArg_ParseTuple(args, "y#y#O!O!", &tb, &tn, &sb, &sn, &PyTuple_Type, &ids, &PyTuple_Type, &messages))
        return NULL;
    Py_ssize_t n = tn / 8, nc = PyTuple_GET_SIZE(ids);
    if (tn % 8 || sn != tn || PyTuple_GET_SIZE(messages) != nc) {
        PyErr_SetString(PyExc_ValueError, "mcap_messages: expected n u64 times and sequences, one list per channel");
        return NULL;
    }
    Py_ssize_t total = 0;
    for (Py_ssize_t j = 0; j < nc; j++) {
        PyObject *list = PyTuple_GET_ITEM(messages, j);
        if (!PyList_Check(list) || PyList_GET_SIZE(list) != n) {
            PyErr_SetString(PyExc_ValueError, "mcap_messages: each channel needs a list of n payloads");
            return NULL;
        }
        for (Py_ssize_t i = 0; i < n; i++) {
            PyObject *m = PyList_GET_ITEM(list, i);
            if (!PyBytes_Check(m)) { PyErr_SetString(PyExc_TypeError, "mcap_messages: payloads must be bytes"); return NULL; }
            total += 31 + PyBytes_GET_SIZE(m);
        }
    }
    PyObject *out = PyBytes_FromStringAndSize(NULL, total);
    if (!out) return NULL;
    unsigned char *p = (unsigned char *)PyBytes_AS_STRING(out);
    for (Py_ssize_t i = 0; i < n; i++) {
        uint64_t t, seq;
        memcpy(&t, tb + 8 * i, 8);
        memcpy(&seq, sb + 8 * i, 8);
        for (Py_ssize_t j = 0; j < nc; j++) {
            PyObject *m = PyList_GET_ITEM(PyTuple_GET_ITEM(messages, j), i);
            uint64_t len = 22 + (uint64_t)PyBytes_GET_SIZE(m);
            uint16_t cid = (uint16_t)PyLong_AsUnsignedLong(PyTuple_GET_ITEM(ids, j));
            uint32_t sq = (uint32_t)seq;
            *p++ = 0x05;
            memcpy(p, &len, 8); p += 8;
            memcpy(p, &cid, 2); p += 2;
            memcpy(p, &sq, 4); p += 4;
            memcpy(p, &t, 8); p += 8;
            memcpy(p, &t, 8); p += 8;
            memcpy(p, PyBytes_AS_STRING(m), PyBytes_GET_SIZE(m));
            p += PyBytes_GET_SIZE(m);
        }
    }
    if (PyErr_Occurred()) { Py_DECREF(out); return NULL; }
    return out;
}

static PyMethodDef methods[] = {
    {"csv_rows", csv_rows, METH_VARARGS, "csv_rows(times, data, m, gil_free=False) -> bytes: CSV rows, %.17g."},
    {"json_messages", json_messages, METH_VARARGS,
     "json_messages(times, data, m, parts, kinds, cols, gil_free=False) -> list of bytes: one JSON message per row."},
    {"repr_text", repr_text, METH_O, "repr_text(v) -> str: repr(v) of a finite float, formatted without the GIL."},
    {"mcap_messages", mcap_messages, METH_VARARGS,
     "mcap_messages(log_times, sequences, channel_ids, messages) -> bytes: a block's MCAP Message records."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_rowtext", "Recorded rows as text.", -1, methods};

PyMODINIT_FUNC PyInit__rowtext(void) { return PyModule_Create(&module); }
