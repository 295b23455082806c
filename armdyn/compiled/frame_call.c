/* The caller of compiled frame kernels (armdyn.compiled.frame_c): one type, Kernel, a C
   callable around one kernel `void f(const double *q, const double *dq, const double *ddq,
   double *out)` of a shared library the frame kernels were compiled into (its address, from
   ctypes). The same for every model and frame, so it is compiled once per machine.

   Kernel(address, n, inputs, rows, cols, library, extra) calls as k(x1[, x2[, x3]][, p][, out]):
   `inputs` arrays that are exact ndarrays of native float64, aligned, C-contiguous, all of
   shape (n,) or all (N, n) with N >= 1, every value finite; with extra > 0 one more such
   array p of shape (extra,) or (N, extra) (`void f(q, dq, ddq, p, out)`: a wrench); and out
   None or such an array of the result's shape, writable. With total > 0 the kernel writes
   `total` values of which the result is those from `offset` on (a frame's kernel of every
   quantity, armdyn.compiled.frames.FrameKernels.prepare). The result is (rows, cols), or (rows,) when cols is 0, with a leading N for a
   batch. Any other call answers None, and the caller takes its checked path, which converts,
   broadcasts and says what is wrong.

   A result is a new array, or one of the last two this kernel returned if nothing else holds
   it any more (its reference count is the kernel's own, no view, weak reference or buffer
   holds it, and it still has the result's shape and flags), for one state (a batch's array
   is not kept): the allocation and release of a small array cost as much as a placement's
   kernel, and a loop that drops each result (or rebinds one name) reuses them. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

typedef void (*kernel_t)(const double *q, const double *dq, const double *ddq, double *out);
typedef void (*kernel_p_t)(const double *q, const double *dq, const double *ddq,
                           const double *p, double *out);

typedef struct {
    PyObject_HEAD
    vectorcallfunc vectorcall;
    void *kernel;
    Py_ssize_t n, inputs, rows, cols, width, extra, offset, total;
    PyObject *library; /* keeps the shared library loaded */
    PyObject *spare[2]; /* the last two results returned (or NULL), reused once dropped */
    int next;           /* the slot the next new result replaces */
} Kernel;

static int usable(PyObject *object, int ndim, const npy_intp *dims) {
    if (Py_TYPE(object) != &PyArray_Type) return 0;
    PyArrayObject *a = (PyArrayObject *)object;
    if (PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_ISCARRAY_RO(a) || !PyArray_ISNOTSWAPPED(a)
        || PyArray_NDIM(a) != ndim)
        return 0;
    for (int d = 0; d < ndim; ++d)
        if (PyArray_DIMS(a)[d] != dims[d]) return 0;
    return 1;
}

static int all_finite(const double *x, Py_ssize_t count) {
    double sum = 0.0; /* x·0 is 0 for every finite x and NaN for inf and NaN */
    for (Py_ssize_t i = 0; i < count; ++i) sum += x[i] * 0.0;
    return sum == 0.0;
}

/* A result array of `shape`: a spare no one else holds, or a new one kept as a spare. */
static PyObject *result_array(Kernel *self, int rank, const npy_intp *shape) {
#ifndef Py_GIL_DISABLED /* reference counts say who holds an array only with the GIL */
    for (int k = 0; k < 2; ++k) {
        PyObject *spare = self->spare[k];
        if (spare == NULL || Py_REFCNT(spare) != 1) continue;
        PyArrayObject *a = (PyArrayObject *)spare;
        if (((PyArrayObject_fields *)a)->weakreflist != NULL || !usable(spare, rank, shape)
            || !PyArray_CHKFLAGS(a, NPY_ARRAY_OWNDATA | NPY_ARRAY_WRITEABLE)
            || PyArray_BASE(a) != NULL)
            continue;
        Py_INCREF(spare);
        return spare;
    }
#endif
    PyObject *out = PyArray_SimpleNew(rank, (npy_intp *)shape, NPY_DOUBLE);
    if (out == NULL) return NULL;
#ifndef Py_GIL_DISABLED
    Py_INCREF(out);
    Py_XDECREF(self->spare[self->next]);
    self->spare[self->next] = out;
    self->next ^= 1;
#endif
    return out;
}

static PyObject *kernel_call(PyObject *self_, PyObject *const *args, size_t nargsf,
                             PyObject *kwnames) {
    Kernel *self = (Kernel *)self_;
    Py_ssize_t given = PyVectorcall_NARGS(nargsf);
    Py_ssize_t taken = self->inputs + (self->extra > 0);
    if (kwnames != NULL || given < taken || given > taken + 1 || Py_TYPE(args[0]) != &PyArray_Type)
        Py_RETURN_NONE;
    PyArrayObject *first = (PyArrayObject *)args[0];
    int ndim = PyArray_NDIM(first);
    if (ndim != 1 && ndim != 2) Py_RETURN_NONE;
    npy_intp dims[2] = {PyArray_DIMS(first)[0], ndim == 2 ? PyArray_DIMS(first)[1] : 0};
    if (dims[ndim - 1] != self->n || dims[0] < 1) Py_RETURN_NONE;
    npy_intp states = ndim == 2 ? dims[0] : 1;
    const double *x[3];
    for (Py_ssize_t k = 0; k < self->inputs; ++k) {
        if (!usable(args[k], ndim, dims)) Py_RETURN_NONE;
        x[k] = (const double *)PyArray_DATA((PyArrayObject *)args[k]);
        if (!all_finite(x[k], states * self->n)) Py_RETURN_NONE;
    }
    for (Py_ssize_t k = self->inputs; k < 3; ++k) x[k] = x[0];
    const double *p = NULL;
    if (self->extra) {
        npy_intp extra_dims[2] = {dims[0], self->extra};
        if (ndim == 1) extra_dims[0] = self->extra;
        if (!usable(args[self->inputs], ndim, extra_dims)) Py_RETURN_NONE;
        p = (const double *)PyArray_DATA((PyArrayObject *)args[self->inputs]);
        if (!all_finite(p, states * self->extra)) Py_RETURN_NONE;
    }
    npy_intp shape[3];
    int rank = 0;
    if (ndim == 2) shape[rank++] = states;
    shape[rank++] = self->rows;
    if (self->cols) shape[rank++] = self->cols;
    PyObject *out;
    if (given > taken && args[taken] != Py_None) {
        out = args[taken];
        if (!usable(out, rank, shape) || !PyArray_ISWRITEABLE((PyArrayObject *)out))
            Py_RETURN_NONE;
        Py_INCREF(out);
    } else {
        out = ndim == 1 ? result_array(self, rank, shape)
                        : PyArray_SimpleNew(rank, shape, NPY_DOUBLE);
        if (out == NULL) return NULL;
    }
    double *result = (double *)PyArray_DATA((PyArrayObject *)out);
    Py_ssize_t n = self->n, width = self->width, extra = self->extra;
    if (extra) {
        kernel_p_t kernel = (kernel_p_t)self->kernel;
        for (npy_intp s = 0; s < states; ++s)
            kernel(x[0] + s * n, x[1] + s * n, x[2] + s * n, p + s * extra, result + s * width);
    } else if (self->total) {
        kernel_t kernel = (kernel_t)self->kernel;
        double stack[1024], *buffer = stack;
        if (self->total > 1024) {
            buffer = PyMem_Malloc(self->total * sizeof(double));
            if (buffer == NULL) {
                Py_DECREF(out);
                return PyErr_NoMemory();
            }
        }
        for (npy_intp s = 0; s < states; ++s) {
            kernel(x[0] + s * n, x[1] + s * n, x[2] + s * n, buffer);
            memcpy(result + s * width, buffer + self->offset, width * sizeof(double));
        }
        if (buffer != stack) PyMem_Free(buffer);
    } else {
        kernel_t kernel = (kernel_t)self->kernel;
        for (npy_intp s = 0; s < states; ++s)
            kernel(x[0] + s * n, x[1] + s * n, x[2] + s * n, result + s * width);
    }
    return out;
}

static PyObject *kernel_new(PyTypeObject *type, PyObject *args, PyObject *kwargs) {
    unsigned long long address;
    Py_ssize_t n, inputs, rows, cols, extra = 0, offset = 0, total = 0;
    PyObject *library;
    if (kwargs != NULL && PyDict_GET_SIZE(kwargs)) {
        PyErr_SetString(PyExc_TypeError, "Kernel takes positional arguments only");
        return NULL;
    }
    if (!PyArg_ParseTuple(args, "KnnnnO|nnn", &address, &n, &inputs, &rows, &cols, &library,
                          &extra, &offset, &total))
        return NULL;
    if (address == 0 || n < 1 || inputs < 1 || inputs > 3 || rows < 1 || cols < 0
        || extra < 0 || offset < 0 || total < 0 || (total && (extra
        || offset + rows * (cols ? cols : 1) > total))) {
        PyErr_SetString(PyExc_ValueError, "Kernel: bad address or sizes");
        return NULL;
    }
    Kernel *self = (Kernel *)type->tp_alloc(type, 0);
    if (self == NULL) return NULL;
    self->vectorcall = kernel_call;
    self->kernel = (void *)(uintptr_t)address;
    self->n = n;
    self->inputs = inputs;
    self->rows = rows;
    self->cols = cols;
    self->width = rows * (cols ? cols : 1);
    self->extra = extra;
    self->offset = offset;
    self->total = total;
    Py_INCREF(library);
    self->library = library;
    return (PyObject *)self;
}

static void kernel_dealloc(PyObject *self) {
    Py_XDECREF(((Kernel *)self)->spare[0]);
    Py_XDECREF(((Kernel *)self)->spare[1]);
    Py_XDECREF(((Kernel *)self)->library);
    Py_TYPE(self)->tp_free(self);
}

static PyTypeObject KernelType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "armdyn_frame_call.Kernel",
    .tp_basicsize = sizeof(Kernel),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_VECTORCALL,
    .tp_vectorcall_offset = offsetof(Kernel, vectorcall),
    .tp_call = PyVectorcall_Call,
    .tp_new = kernel_new,
    .tp_dealloc = kernel_dealloc,
    .tp_doc = "Kernel(address, n, inputs, rows, cols, library, extra=0, offset=0, total=0): "
              "a frame kernel as a C callable",
};

/* Dispatch(tables, spatial, fallback, states, referenced, default_reference): a model's frame
   method as a C callable, name(x1, ..., frame[, reference][, classical][, out]) with `states`
   arrays first. It looks the kernel up, tables[reference][frame] (tables[frame] when not
   referenced; spatial[reference][frame] when classical is False), and calls it; any other
   call, a kernel not built yet, or arrays the kernel does not take go to fallback (the
   Python method) with the arguments as given, so results and errors are the method's. */
typedef struct {
    PyObject_HEAD
    vectorcallfunc vectorcall;
    PyObject *tables, *spatial, *fallback, *default_reference;
    Py_ssize_t states;
    int referenced;
} Dispatch;

static PyObject *dispatch_call(PyObject *self_, PyObject *const *args, size_t nargsf,
                               PyObject *kwnames) {
    Dispatch *self = (Dispatch *)self_;
    Py_ssize_t given = PyVectorcall_NARGS(nargsf), s = self->states;
    Py_ssize_t keywords = kwnames ? PyTuple_GET_SIZE(kwnames) : 0;
    /* the optional arguments after frame, in order: [reference], [classical], out */
    const char *names[3];
    PyObject *values[3];
    int count = 0, at_reference = -1, at_classical = -1;
    if (self->referenced) {
        at_reference = count;
        names[count] = "reference";
        values[count++] = self->default_reference;
    }
    if (self->spatial != Py_None) {
        at_classical = count;
        names[count] = "classical";
        values[count++] = Py_True;
    }
    names[count] = "out";
    values[count++] = Py_None;
    if (given < s + 1 || given > s + 1 + count) goto fallback;
    for (Py_ssize_t a = s + 1; a < given; ++a) values[a - s - 1] = args[a];
    for (Py_ssize_t k = 0; k < keywords; ++k) {
        PyObject *key = PyTuple_GET_ITEM(kwnames, k);
        int found = 0;
        for (int slot = (int)(given - s - 1); slot < count; ++slot)
            if (PyUnicode_CompareWithASCIIString(key, names[slot]) == 0) {
                values[slot] = args[given + k];
                found = 1;
                break;
            }
        if (!found) goto fallback;
    }
    PyObject *tables = self->tables;
    if (at_classical >= 0) {
        PyObject *classical = values[at_classical];
        if (classical == Py_False) tables = self->spatial;
        else if (classical != Py_True) goto fallback;
    }
    PyObject *frame = args[s];
    if (!PyUnicode_CheckExact(frame)) goto fallback;
    PyObject *table = tables;
    if (at_reference >= 0) {
        PyObject *reference = values[at_reference];
        if (!PyUnicode_CheckExact(reference)) goto fallback;
        table = PyDict_GetItemWithError(tables, reference);
        if (table == NULL || !PyDict_CheckExact(table)) {
            PyErr_Clear();
            goto fallback;
        }
    }
    PyObject *kernel = PyDict_GetItemWithError(table, frame);
    if (kernel == NULL || Py_TYPE(kernel) != &KernelType) {
        PyErr_Clear();
        goto fallback;
    }
    PyObject *call[4];
    for (Py_ssize_t a = 0; a < s; ++a) call[a] = args[a];
    call[s] = values[count - 1];
    PyObject *result = kernel_call(kernel, call, (size_t)(s + 1), NULL);
    if (result != Py_None) return result; /* the result, or NULL: an error */
    Py_DECREF(result);
fallback:
    return PyObject_Vectorcall(self->fallback, args, nargsf, kwnames);
}

static PyObject *dispatch_new(PyTypeObject *type, PyObject *args, PyObject *kwargs) {
    PyObject *tables, *spatial, *fallback, *default_reference;
    Py_ssize_t states;
    int referenced;
    if (kwargs != NULL && PyDict_GET_SIZE(kwargs)) {
        PyErr_SetString(PyExc_TypeError, "Dispatch takes positional arguments only");
        return NULL;
    }
    if (!PyArg_ParseTuple(args, "O!OOnpO", &PyDict_Type, &tables, &spatial, &fallback, &states,
                          &referenced, &default_reference))
        return NULL;
    if (states < 1 || states > 3 || (spatial != Py_None && !PyDict_Check(spatial))) {
        PyErr_SetString(PyExc_ValueError, "Dispatch: bad states or spatial tables");
        return NULL;
    }
    Dispatch *self = (Dispatch *)type->tp_alloc(type, 0);
    if (self == NULL) return NULL;
    self->vectorcall = dispatch_call;
    Py_INCREF(tables);
    Py_INCREF(spatial);
    Py_INCREF(fallback);
    Py_INCREF(default_reference);
    self->tables = tables;
    self->spatial = spatial;
    self->fallback = fallback;
    self->default_reference = default_reference;
    self->states = states;
    self->referenced = referenced;
    return (PyObject *)self;
}

static void dispatch_dealloc(PyObject *self_) {
    Dispatch *self = (Dispatch *)self_;
    Py_XDECREF(self->tables);
    Py_XDECREF(self->spatial);
    Py_XDECREF(self->fallback);
    Py_XDECREF(self->default_reference);
    Py_TYPE(self_)->tp_free(self_);
}

static PyObject *dispatch_doc(PyObject *self, void *closure) {
    (void)closure;
    return PyObject_GetAttrString(((Dispatch *)self)->fallback, "__doc__");
}

static PyGetSetDef dispatch_getset[] = {{"__doc__", dispatch_doc, NULL, NULL, NULL},
                                        {NULL, NULL, NULL, NULL, NULL}};

static PyTypeObject DispatchType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "armdyn_frame_call.Dispatch",
    .tp_basicsize = sizeof(Dispatch),
    .tp_flags = Py_TPFLAGS_DEFAULT | Py_TPFLAGS_HAVE_VECTORCALL,
    .tp_vectorcall_offset = offsetof(Dispatch, vectorcall),
    .tp_call = PyVectorcall_Call,
    .tp_new = dispatch_new,
    .tp_dealloc = dispatch_dealloc,
    .tp_getset = dispatch_getset,
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "@MODULE@",
                                    "The caller of compiled frame kernels.", -1, NULL};

PyMODINIT_FUNC PyInit_@MODULE@(void) {
    import_array();
    if (PyType_Ready(&KernelType) < 0 || PyType_Ready(&DispatchType) < 0) return NULL;
    PyObject *m = PyModule_Create(&module);
    if (m == NULL) return NULL;
    Py_INCREF(&KernelType);
    if (PyModule_AddObject(m, "Kernel", (PyObject *)&KernelType) < 0) {
        Py_DECREF(&KernelType);
        Py_DECREF(m);
        return NULL;
    }
    Py_INCREF(&DispatchType);
    if (PyModule_AddObject(m, "Dispatch", (PyObject *)&DispatchType) < 0) {
        Py_DECREF(&DispatchType);
        Py_DECREF(m);
        return NULL;
    }
    return m;
}
