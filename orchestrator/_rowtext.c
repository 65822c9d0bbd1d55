/* Recorded rows as text: the compiled fast path of orchestrator/rowtext.py (same output, byte for
 * byte; tests/test_results_files.py compares the two, and the shortest float text against repr()).
 * Every value is formatted once (row_text) and its text copied into the CSV lines (csv_text) and
 * the JSON messages (json_text). A Real's text is Python's repr, the shortest that reads back:
 * Ryu's digits (_ryu.h), without the GIL, or CPython's dtoa where Ryu is not available. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "mcap_messages writes MCAP's little-endian integers as stored: build without it (the Python path)"
#endif
#include <string.h>

#include "_ryu.h"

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

#ifdef __SIZEOF_INT128__
/* repr(v) of a finite v (Ryu's digits; ryu_ready): fixed notation for 1e-4 <= |v| < 1e16. */
static int repr_double(char *out, double v) {
    if (v == 0) return sprintf(out, signbit(v) ? "-0.0" : "0.0");
    int n = 0, decpt;
    if (v < 0) out[n++] = '-';
    char d[20];
    int p = ryu_digits(fabs(v), d, &decpt);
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

#endif

/* A Real's text, once for every file that shows it: the shortest that reads back (Python's repr;
 * the CSV text), nan, inf, -inf for the others (JSON's NaN, Infinity, -Infinity: json_text).
 * Called without the GIL when fast (Ryu), with it otherwise (CPython's dtoa). */
static int put_real(Buf *b, double v, int fast) {
    if (!isfinite(v)) {
        const char *t = isnan(v) ? "nan" : v > 0 ? "inf" : "-inf";
        return put(b, t, (Py_ssize_t)strlen(t));
    }
#ifdef __SIZEOF_INT128__
    char s[48];
    if (fast) return put(b, s, repr_double(s, v));
#endif
    char *t = PyOS_double_to_string(v, 'r', 0, Py_DTSF_ADD_DOT_0, NULL);
    if (!t) { b->failed = 1; return -1; }
    int rc = put(b, t, (Py_ssize_t)strlen(t));
    PyMem_Free(t);
    return rc;
}

/* code 'R' a Real, 'B' a Boolean (1 or 0), else an integer kind (its decimal digits) */
static int put_value(Buf *b, double v, char code, int fast) {
    if (code == 'R') return put_real(b, v, fast);
    if (code == 'B') return put(b, v != 0 ? "1" : "0", 1);
    char s[32];
    return put(b, s, snprintf(s, sizeof s, "%lld", (long long)v));
}

/* repr_text(v) -> str: put_real's text of a finite v (Ryu's once set_tables ran), for the tests
 * against repr(). */
static PyObject *repr_text(PyObject *self, PyObject *arg) {
    double v = PyFloat_AsDouble(arg);
    if (v == -1.0 && PyErr_Occurred()) return NULL;
    if (!isfinite(v)) return PyObject_Repr(arg);
    Buf b = {0};
    PyObject *out = put_real(&b, v, ryu_ready) < 0 ? PyErr_NoMemory() : PyUnicode_FromStringAndSize(b.p, b.n);
    PyMem_RawFree(b.p);
    return out;
}

/* set_tables(pow5, pow5_inv) -> bool: Ryu's tables (RYU_POW5_TABLE and RYU_POW5_INV_TABLE values,
 * two little-endian uint64 each, low first); True when Ryu formats from now on (a compiler with
 * 128-bit integers). */
static PyObject *set_tables(PyObject *self, PyObject *args) {
    Py_buffer p5, inv;
    if (!PyArg_ParseTuple(args, "y*y*", &p5, &inv)) return NULL;
    int ok = p5.len == (Py_ssize_t)sizeof ryu_pow5 && inv.len == (Py_ssize_t)sizeof ryu_pow5_inv;
    if (ok) {
        memcpy(ryu_pow5, p5.buf, sizeof ryu_pow5);
        memcpy(ryu_pow5_inv, inv.buf, sizeof ryu_pow5_inv);
    }
    PyBuffer_Release(&p5);
    PyBuffer_Release(&inv);
    if (!ok) { PyErr_SetString(PyExc_ValueError, "set_tables: wrong table sizes"); return NULL; }
#ifdef __SIZEOF_INT128__
    ryu_ready = 1;
#endif
    return PyBool_FromLong(ryu_ready);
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

/* row_text(times, data, m, codes) -> (text, ends): every value of a block as text, once for both
 * files: per row the time, then data's m columns (n x m row-major), codes[j] in b"RIB"
 * (put_value). ends: n * (m + 1) native int64 (bytes), where each value's text ends. Without the
 * GIL once Ryu's tables are set. */
static PyObject *row_text(PyObject *self, PyObject *args) {
    PyObject *t_obj, *d_obj;
    Py_ssize_t m, nk;
    const char *codes;
    if (!PyArg_ParseTuple(args, "OOny#", &t_obj, &d_obj, &m, &codes, &nk)) return NULL;
    if (nk != m) { PyErr_SetString(PyExc_ValueError, "row_text: expected one code per column"); return NULL; }
    Py_buffer tv, dv;
    if (as_doubles(t_obj, &tv, "times") < 0) return NULL;
    if (as_doubles(d_obj, &dv, "data") < 0) { PyBuffer_Release(&tv); return NULL; }
    Py_ssize_t n = tv.len / (Py_ssize_t)sizeof(double);
    const double *t = tv.buf, *d = dv.buf;
    PyObject *out = NULL;
    Buf b = {0};
    int64_t *ends = PyMem_RawMalloc((n * (m + 1) + 1) * sizeof(int64_t));
    if (!ends) { PyErr_NoMemory(); goto done; }
    if (dv.len != n * m * (Py_ssize_t)sizeof(double)) {
        PyErr_SetString(PyExc_ValueError, "data: expected len(times) rows of m values");
        goto done;
    }
    int fast = ryu_ready, failed = 0;
    PyThreadState *ts = fast ? PyEval_SaveThread() : NULL;
    int64_t *e = ends;
    for (Py_ssize_t i = 0; i < n && !failed; i++) {
        failed = put_real(&b, t[i], fast) < 0;
        *e++ = b.n;
        for (Py_ssize_t j = 0; j < m && !failed; j++) {
            failed = put_value(&b, d[i * m + j], codes[j], fast) < 0;
            *e++ = b.n;
        }
    }
    if (ts) PyEval_RestoreThread(ts);
    if (failed) {
        if (!PyErr_Occurred()) PyErr_NoMemory();
        goto done;
    }
    out = Py_BuildValue("(y#y#)", b.p ? b.p : "", b.n, (const char *)ends, n * (m + 1) * (Py_ssize_t)sizeof(int64_t));
done:
    PyMem_RawFree(ends);
    PyMem_RawFree(b.p);
    PyBuffer_Release(&tv);
    PyBuffer_Release(&dv);
    return out;
}

static int text_of(Py_buffer *tx, Py_buffer *en, Py_ssize_t m1, Py_ssize_t *n) {
    if (m1 < 1 || en->len % (m1 * (Py_ssize_t)sizeof(int64_t))) {
        PyErr_SetString(PyExc_ValueError, "ends: expected rows of m + 1 int64 ends");
        return -1;
    }
    *n = en->len / (m1 * (Py_ssize_t)sizeof(int64_t));
    const int64_t *e = en->buf;
    for (Py_ssize_t k = 0, at = 0; k < *n * m1; at = e[k++])
        if (e[k] < at || e[k] > tx->len) { PyErr_SetString(PyExc_ValueError, "ends: out of order or past the text"); return -1; }
    return 0;
}

/* csv_text(text, ends, m1) -> bytes: row_text's values as CSV lines, "t,v1,...,vm\n". */
static PyObject *csv_text(PyObject *self, PyObject *args) {
    Py_buffer tx, en;
    Py_ssize_t m1, n;
    if (!PyArg_ParseTuple(args, "y*y*n", &tx, &en, &m1)) return NULL;
    PyObject *out = NULL;
    if (text_of(&tx, &en, m1, &n) == 0 && (out = PyBytes_FromStringAndSize(NULL, tx.len + n * m1))) {
        char *p = PyBytes_AS_STRING(out);
        const char *s = tx.buf;
        const int64_t *e = en.buf;
        Py_BEGIN_ALLOW_THREADS
        for (Py_ssize_t k = 0, at = 0; k < n * m1; at = e[k++]) {
            memcpy(p, s + at, e[k] - at);
            p += e[k] - at;
            *p++ = (k + 1) % m1 ? ',' : '\n';
        }
        Py_END_ALLOW_THREADS
    }
    PyBuffer_Release(&tx);
    PyBuffer_Release(&en);
    return out;
}

/* json_text(text, ends, m1, parts, codes, cols[, joined]) -> list of bytes, one JSON message per
 * row: parts[0] time parts[1] value(cols[0]) parts[2] ... parts[-1], cols indexing data's columns
 * (the time is value 0 of a row), codes[j] b"RIB": a Real's nan/inf/-inf as NaN/Infinity/-Infinity
 * (json.dumps), a Boolean as true/false. joined: (payload, ends) instead, the messages one after
 * the other and the n + 1 int64 offsets where each begins (and the last ends), no object each. */
static PyObject *json_text(PyObject *self, PyObject *args) {
    Py_buffer tx, en;
    Py_ssize_t m1, n, nk;
    PyObject *parts, *cols, *out = NULL, *list = NULL;
    const char *codes;
    int joined = 0;
    if (!PyArg_ParseTuple(args, "y*y*nO!y#O!|p", &tx, &en, &m1, &PyTuple_Type, &parts, &codes, &nk, &PyTuple_Type,
                          &cols, &joined))
        return NULL;
    Py_ssize_t nc = PyTuple_GET_SIZE(cols);
    Py_ssize_t *col = PyMem_Malloc((nc + 1) * sizeof(Py_ssize_t));
    int64_t *ends = NULL;
    const char **ps = PyMem_Malloc((nc + 2) * sizeof(char *));
    Py_ssize_t *pn = PyMem_Malloc((nc + 2) * sizeof(Py_ssize_t));
    Buf b = {0};
    if (!col || !ps || !pn) { PyErr_NoMemory(); goto done; }
    if (text_of(&tx, &en, m1, &n) < 0) goto done;
    if (nk != nc || PyTuple_GET_SIZE(parts) != nc + 2) {
        PyErr_SetString(PyExc_ValueError, "json_text: expected len(parts) == len(codes) + 2 == len(cols) + 2");
        goto done;
    }
    for (Py_ssize_t j = 0; j < nc; j++) {
        col[j] = PyLong_AsSsize_t(PyTuple_GET_ITEM(cols, j)) + 1;
        if (col[j] == 0 && PyErr_Occurred()) goto done;
        if (col[j] < 1 || col[j] >= m1) { PyErr_SetString(PyExc_IndexError, "cols: column out of range"); goto done; }
    }
    for (Py_ssize_t j = 0; j < nc + 2; j++) {
        PyObject *part = PyTuple_GET_ITEM(parts, j);
        if (!PyBytes_Check(part)) { PyErr_SetString(PyExc_TypeError, "parts: expected bytes"); goto done; }
        ps[j] = PyBytes_AS_STRING(part);
        pn[j] = PyBytes_GET_SIZE(part);
    }
    if (!(ends = PyMem_Malloc((n + 1) * sizeof(int64_t)))) { PyErr_NoMemory(); goto done; }
    const char *s = tx.buf;
    const int64_t *e = en.buf;
    int failed = 0;
    ends[0] = 0;
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n && !failed; i++) {
        const int64_t *row = e + i * m1;
        for (Py_ssize_t j = 0; j <= nc && !failed; j++) {
            Py_ssize_t c = j ? col[j - 1] : 0;
            int64_t at = c ? row[c - 1] : (i ? row[-1] : 0);
            const char *v = s + at;
            Py_ssize_t len = row[c] - at;
            char code = j ? codes[j - 1] : 'R';
            if (code == 'B') { v = v[0] == '0' ? "false" : "true"; len = (Py_ssize_t)strlen(v); }
            else if (code == 'R' && (v[0] == 'n' || v[0] == 'i' || (v[0] == '-' && v[1] == 'i'))) {
                v = v[0] == 'n' ? "NaN" : v[0] == 'i' ? "Infinity" : "-Infinity";
                len = (Py_ssize_t)strlen(v);
            }
            failed = put(&b, ps[j], pn[j]) < 0 || put(&b, v, len) < 0;
        }
        failed = failed || put(&b, ps[nc + 1], pn[nc + 1]) < 0;
        ends[i + 1] = b.n;
    }
    Py_END_ALLOW_THREADS
    if (failed) { PyErr_NoMemory(); goto done; }
    if (joined) {
        out = Py_BuildValue("(y#y#)", b.p ? b.p : "", b.n, (const char *)ends, (Py_ssize_t)((n + 1) * sizeof(int64_t)));
        goto done;
    }
    if (!(list = PyList_New(n))) goto done;
    for (Py_ssize_t i = 0; i < n; i++) {
        PyObject *msg = PyBytes_FromStringAndSize(b.p + ends[i], ends[i + 1] - ends[i]);
        if (!msg) goto done;
        PyList_SET_ITEM(list, i, msg);
    }
    out = list;
    list = NULL;
done:
    Py_XDECREF(list);
    PyMem_Free(col);
    PyMem_Free(ps);
    PyMem_Free(pn);
    PyMem_Free(ends);
    PyMem_RawFree(b.p);
    PyBuffer_Release(&tx);
    PyBuffer_Release(&en);
    return out;
}

/* mcap_messages(log_times, sequences, channel_ids, payloads, ends) -> bytes: the MCAP Message
 * records of a block, row by row and channel by channel: opcode 0x05, record length, channel id
 * (u16), sequence (u32), log time and publish time (u64, both log_times[i]), the payload.
 * log_times and sequences are n little-endian u64 (bytes); channel channel_ids[j]'s message i is
 * payloads[j][ends[j][i]:ends[j][i + 1]], ends[j] n + 1 int64 (any buffer). */
static PyObject *mcap_messages(PyObject *self, PyObject *args) {
    const char *tb, *sb;
    Py_ssize_t tn, sn;
    PyObject *ids, *payloads, *endss, *out = NULL;
    if (!PyArg_ParseTuple(args, "y#y#O!O!O!", &tb, &tn, &sb, &sn, &PyTuple_Type, &ids, &PyTuple_Type, &payloads,
                          &PyTuple_Type, &endss))
        return NULL;
    Py_ssize_t n = tn / 8, nc = PyTuple_GET_SIZE(ids), got = 0, total = 0;
    if (tn % 8 || sn != tn || PyTuple_GET_SIZE(payloads) != nc || PyTuple_GET_SIZE(endss) != nc) {
        PyErr_SetString(PyExc_ValueError, "mcap_messages: expected n u64 times and sequences, a payload and ends per channel");
        return NULL;
    }
    Py_buffer *pv = PyMem_Calloc(nc ? nc : 1, sizeof(Py_buffer)), *ev = PyMem_Calloc(nc ? nc : 1, sizeof(Py_buffer));
    uint16_t *cid = PyMem_Calloc(nc ? nc : 1, sizeof(uint16_t));
    if (!pv || !ev || !cid) { PyErr_NoMemory(); goto done; }
    for (; got < nc; got++) {
        Py_ssize_t j = got;
        if (PyObject_GetBuffer(PyTuple_GET_ITEM(payloads, j), &pv[j], PyBUF_SIMPLE) < 0) goto done;
        if (PyObject_GetBuffer(PyTuple_GET_ITEM(endss, j), &ev[j], PyBUF_SIMPLE) < 0) {
            PyBuffer_Release(&pv[j]);
            goto done;
        }
        const int64_t *e = ev[j].buf;
        int bad = ev[j].len != (n + 1) * (Py_ssize_t)sizeof(int64_t);
        for (Py_ssize_t i = 0; i < n && !bad; i++) bad = e[i] < 0 || e[i + 1] < e[i] || e[i + 1] > pv[j].len;
        unsigned long id = PyLong_AsUnsignedLong(PyTuple_GET_ITEM(ids, j));
        if (bad || id > 0xFFFF) {
            if (!PyErr_Occurred())
                PyErr_SetString(PyExc_ValueError, bad ? "mcap_messages: ends must be n + 1 nondecreasing offsets into the payload"
                                                      : "mcap_messages: a channel id is a uint16");
            got++;  /* its buffers are held: released below */
            goto done;
        }
        cid[j] = (uint16_t)id;
        total += 31 * n + (Py_ssize_t)(e[n] - e[0]);
    }
    if (!(out = PyBytes_FromStringAndSize(NULL, total))) goto done;
    unsigned char *p = (unsigned char *)PyBytes_AS_STRING(out);
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < n; i++) {
        uint64_t t, seq;
        memcpy(&t, tb + 8 * i, 8);
        memcpy(&seq, sb + 8 * i, 8);
        uint32_t sq = (uint32_t)seq;
        for (Py_ssize_t j = 0; j < nc; j++) {
            const int64_t *e = ev[j].buf;
            uint64_t size = (uint64_t)(e[i + 1] - e[i]), len = 22 + size;
            *p++ = 0x05;
            memcpy(p, &len, 8); p += 8;
            memcpy(p, &cid[j], 2); p += 2;
            memcpy(p, &sq, 4); p += 4;
            memcpy(p, &t, 8); p += 8;
            memcpy(p, &t, 8); p += 8;
            memcpy(p, (const char *)pv[j].buf + e[i], size);
            p += size;
        }
    }
    Py_END_ALLOW_THREADS
done:
    for (Py_ssize_t j = 0; j < got; j++) {
        PyBuffer_Release(&pv[j]);
        PyBuffer_Release(&ev[j]);
    }
    PyMem_Free(pv);
    PyMem_Free(ev);
    PyMem_Free(cid);
    return out;
}

static PyMethodDef methods[] = {
    {"row_text", row_text, METH_VARARGS,
     "row_text(times, data, m, codes) -> (text, ends): every value of a block as text, once."},
    {"csv_text", csv_text, METH_VARARGS, "csv_text(text, ends, m1) -> bytes: row_text's rows as CSV lines."},
    {"json_text", json_text, METH_VARARGS,
     "json_text(text, ends, m1, parts, codes, cols[, joined]) -> list of bytes (joined: (payload, ends)): one JSON "
     "message per row."},
    {"repr_text", repr_text, METH_O, "repr_text(v) -> str: repr(v) of a finite float, as row_text formats it."},
    {"set_tables", set_tables, METH_VARARGS, "set_tables(pow5, pow5_inv) -> bool: Ryu's tables; True when Ryu is used."},
    {"mcap_messages", mcap_messages, METH_VARARGS,
     "mcap_messages(log_times, sequences, channel_ids, payloads, ends) -> bytes: a block's MCAP Message records."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_rowtext", "Recorded rows as text.", -1, methods};

PyMODINIT_FUNC PyInit__rowtext(void) { return PyModule_Create(&module); }
