/*
 * auvsim._libm: the C library's elementary functions applied elementwise to float64 buffers.
 *
 * NumPy dispatches exp, log, pow, tan, atan, ... to implementations chosen by the CPU's SIMD
 * level (with AVX-512 it uses other code than with AVX2, and the last bits differ).  The compiled
 * loop computes its own transcendental functions with libm, and every number that enters it is
 * computed with libm too, through this module (auvsim/libm.py), so that a run gives the same bits
 * on any x86-64 CPU with the same C library.  Only the buffer protocol is used (no NumPy C API).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <string.h>

typedef double (*unary_fn)(double);
typedef double (*binary_fn)(double, double);

static const struct {
    const char *name;
    unary_fn f;
} UNARY[] = {
    {"exp", exp},   {"log", log},   {"log1p", log1p}, {"expm1", expm1}, {"sin", sin},   {"cos", cos},
    {"tan", tan},   {"asin", asin}, {"acos", acos},   {"atan", atan},   {"sinh", sinh}, {"cosh", cosh},
    {"tanh", tanh},
};

static const struct {
    const char *name;
    binary_fn f;
} BINARY[] = {{"pow", pow}, {"atan2", atan2}};

#define COUNT(a) ((int)(sizeof(a) / sizeof((a)[0])))

static int get_doubles(PyObject *obj, Py_buffer *view, int writable, const char *what) {
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, view, flags) != 0) {
        PyErr_Format(PyExc_TypeError, "%s: expected a %sC-contiguous float64 buffer", what, writable ? "writable " : "");
        return 0;
    }
    if (view->itemsize != sizeof(double) || view->format == NULL || strcmp(view->format, "d") != 0) {
        PyErr_Format(PyExc_TypeError, "%s: expected float64 items (format 'd')", what);
        PyBuffer_Release(view);
        return 0;
    }
    return 1;
}

PyDoc_STRVAR(apply_doc,
"apply(name, out, x[, y])\n"
"--\n\n"
"out[i] = name(x[i]) (or name(x[i], y[i])) with the C library's function, for every i.\n"
"out, x (and y) are C-contiguous float64 buffers of one length. Names: exp, log, log1p,\n"
"expm1, sin, cos, tan, asin, acos, atan, sinh, cosh, tanh; pow, atan2 (two arguments).");

static PyObject *py_apply(PyObject *self, PyObject *args) {
    const char *name;
    PyObject *oout, *ox, *oy = NULL;
    if (!PyArg_ParseTuple(args, "sOO|O", &name, &oout, &ox, &oy)) return NULL;
    unary_fn f1 = NULL;
    binary_fn f2 = NULL;
    for (int i = 0; i < COUNT(UNARY); i++)
        if (strcmp(name, UNARY[i].name) == 0) f1 = UNARY[i].f;
    for (int i = 0; i < COUNT(BINARY); i++)
        if (strcmp(name, BINARY[i].name) == 0) f2 = BINARY[i].f;
    if (!f1 && !f2) {
        PyErr_Format(PyExc_ValueError, "no libm function %R", PyTuple_GET_ITEM(args, 0));
        return NULL;
    }
    if ((f2 != NULL) != (oy != NULL)) {
        PyErr_Format(PyExc_TypeError, "%s takes %d argument(s)", name, f2 ? 2 : 1);
        return NULL;
    }
    Py_buffer out, x, y;
    if (!get_doubles(oout, &out, 1, "out")) return NULL;
    if (!get_doubles(ox, &x, 0, "x")) {
        PyBuffer_Release(&out);
        return NULL;
    }
    if (oy && !get_doubles(oy, &y, 0, "y")) {
        PyBuffer_Release(&x);
        PyBuffer_Release(&out);
        return NULL;
    }
    Py_ssize_t n = out.len / (Py_ssize_t)sizeof(double);
    if (x.len != out.len || (oy && y.len != out.len)) {
        PyErr_SetString(PyExc_ValueError, "out, x and y must have the same length");
        n = -1;
    }
    if (n >= 0) {
        double *o = out.buf;
        const double *a = x.buf, *b = oy ? y.buf : NULL;
        Py_BEGIN_ALLOW_THREADS
        if (f1)
            for (Py_ssize_t i = 0; i < n; i++) o[i] = f1(a[i]);
        else
            for (Py_ssize_t i = 0; i < n; i++) o[i] = f2(a[i], b[i]);
        Py_END_ALLOW_THREADS
    }
    if (oy) PyBuffer_Release(&y);
    PyBuffer_Release(&x);
    PyBuffer_Release(&out);
    if (n < 0) return NULL;
    Py_RETURN_NONE;
}

static PyObject *py_names(PyObject *self, PyObject *noargs) {
    PyObject *out = PyTuple_New(COUNT(UNARY) + COUNT(BINARY));
    if (!out) return NULL;
    for (int i = 0; i < COUNT(UNARY); i++) PyTuple_SET_ITEM(out, i, PyUnicode_FromString(UNARY[i].name));
    for (int i = 0; i < COUNT(BINARY); i++)
        PyTuple_SET_ITEM(out, COUNT(UNARY) + i, PyUnicode_FromString(BINARY[i].name));
    return out;
}

static PyMethodDef methods[] = {
    {"apply", py_apply, METH_VARARGS, apply_doc},
    {"names", py_names, METH_NOARGS, "The function names apply() takes (one argument, then two)."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
    PyModuleDef_HEAD_INIT, "_libm", "The C library's elementary functions on float64 buffers.", -1, methods,
};

PyMODINIT_FUNC PyInit__libm(void) { return PyModule_Create(&module); }
