/* Recorded rows as text: the compiled fast path of orchestrator/rowtext.py (same output, byte for
 * byte; tests/test_rowtext.py compares the two). Numbers are formatted by CPython's own
 * PyOS_double_to_string, as Python's '%.17g' and repr() are, so no C library's printf decides. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "mcap_messages writes MCAP's little-endian integers as stored: build without it (the Python path)"
#endif
#include <string.h>

typedef struct { char *p; Py_ssize_t n, cap; } Buf;

static int put(Buf *b, const char *s, Py_ssize_t len) {
    if (b->n + len > b->cap) {
        Py_ssize_t cap = b->cap ? b->cap : 4096;
        while (cap < b->n + len) cap *= 2;
        char *p = PyMem_Realloc(b->p, cap);
        if (!p) { PyErr_NoMemory(); return -1; }
        b->p = p; b->cap = cap;
    }
    memcpy(b->p + b->n, s, len);
    b->n += len;
    return 0;
}

/* '%.17g' (CSV) when json is 0; json.dumps's text of a float (repr; NaN, Infinity) when 1. */
static int put_double(Buf *b, double v, int json) {
    if (json && !isfinite(v)) {
        const char *s = isnan(v) ? "NaN" : v > 0 ? "Infinity" : "-Infinity";
        return put(b, s, (Py_ssize_t)strlen(s));
    }
    char *s = json ? PyOS_double_to_string(v, 'r', 0, Py_DTSF_ADD_DOT_0, NULL)
                   : PyOS_double_to_string(v, 'g', 17, 0, NULL);
    if (!s) return -1;
    int rc = put(b, s, (Py_ssize_t)strlen(s));
    PyMem_Free(s);
    return rc;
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

/* csv_rows(times, data) -> bytes: "t,v1,...,vm\n" per row, %.17g; data is n x m row-major. */
static PyObject *csv_rows(PyObject *self, PyObject *args) {
    PyObject *t_obj, *d_obj;
    Py_ssize_t m;
    if (!PyArg_ParseTuple(args, "OOn", &t_obj, &d_obj, &m)) return NULL;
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
    for (Py_ssize_t i = 0; i < n; i++) {
        if (put_double(&b, t[i], 0) < 0) goto done;
        for (Py_ssize_t j = 0; j < m; j++)
            if (put(&b, ",", 1) < 0 || put_double(&b, d[i * m + j], 0) < 0) goto done;
        if (put(&b, "\n", 1) < 0) goto done;
    }
    out = PyBytes_FromStringAndSize(b.p ? b.p : "", b.n);
done:
    PyMem_Free(b.p);
    PyBuffer_Release(&tv);
    PyBuffer_Release(&dv);
    return out;
}

/* json_messages(times, data, m, parts, kinds, cols) -> list of bytes, one per row:
 * parts[0] time parts[1] value(cols[0]) parts[2] ... parts[-1], kinds[j] in b"RIB" (Real, an
 * integer kind, Boolean) saying how data[:, cols[j]] is written. */
static PyObject *json_messages(PyObject *self, PyObject *args) {
    PyObject *t_obj, *d_obj, *parts, *cols;
    Py_ssize_t m;
    const char *kinds;
    Py_ssize_t nk;
    if (!PyArg_ParseTuple(args, "OOnO!y#O!", &t_obj, &d_obj, &m, &PyTuple_Type, &parts, &kinds, &nk,
                          &PyTuple_Type, &cols)) return NULL;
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
    if (!(list = PyList_New(n))) goto done;
    for (Py_ssize_t i = 0; i < n; i++) {
        b.n = 0;
        PyObject *p = PyTuple_GET_ITEM(parts, 0);
        if (put(&b, PyBytes_AS_STRING(p), PyBytes_GET_SIZE(p)) < 0 || put_double(&b, t[i], 1) < 0) goto done;
        for (Py_ssize_t j = 0; j < nc; j++) {
            p = PyTuple_GET_ITEM(parts, j + 1);
            if (put(&b, PyBytes_AS_STRING(p), PyBytes_GET_SIZE(p)) < 0) goto done;
            double v = d[i * m + col[j]];
            int rc;
            if (kinds[j] == 'R') {
                rc = put_double(&b, v, 1);
            } else if (kinds[j] == 'B') {
                rc = v != 0 ? put(&b, "true", 4) : put(&b, "false", 5);
            } else {
                char s[32];
                rc = put(&b, s, snprintf(s, sizeof s, "%lld", (long long)v));
            }
            if (rc < 0) goto done;
        }
        p = PyTuple_GET_ITEM(parts, nc + 1);
        if (put(&b, PyBytes_AS_STRING(p), PyBytes_GET_SIZE(p)) < 0) goto done;
        PyObject *msg = PyBytes_FromStringAndSize(b.p, b.n);
        if (!msg) goto done;
        PyList_SET_ITEM(list, i, msg);
    }
    out = list;
    list = NULL;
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
    {"csv_rows", csv_rows, METH_VARARGS, "csv_rows(times, data, m) -> bytes: CSV rows, %.17g."},
    {"json_messages", json_messages, METH_VARARGS,
     "json_messages(times, data, m, parts, kinds, cols) -> list of bytes: one JSON message per row."},
    {"mcap_messages", mcap_messages, METH_VARARGS,
     "mcap_messages(log_times, sequences, channel_ids, messages) -> bytes: a block's MCAP Message records."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_rowtext", "Recorded rows as text.", -1, methods};

PyMODINIT_FUNC PyInit__rowtext(void) { return PyModule_Create(&module); }
