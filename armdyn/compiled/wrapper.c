/* CPython extension around the generated kernels (armdyn.compiled.c_extension fills in the
   @...@ fields): reads the argument buffers directly, loops over a batch without the GIL,
   split over threads. */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <pthread.h>
#include <string.h>

enum { DOF = @N@, NPARAM = @K@, NPREPARED = @E@ };
/* A parametric model's kernels take its prepared parameters (NPREPARED values that
   armdyn_prepare computes from the NPARAM parameters) before out; P_DECL/P_PASS are that
   argument or nothing. */
#if @K@
#define P_DECL , const double *p
#define P_PASS , p
#else
#define P_DECL
#define P_PASS
#endif
/* Batches of at least this many states are split over threads (measured on UR5: starting
   a thread costs about as much as 300 states). */
enum { PARALLEL_MIN = 512, MAX_THREADS = 64 };
static int threads = 1;

typedef int (*kernel_fn)(const double *, const double *, const double * P_DECL, double *);

/* ARMDYN_DERIVATIVES: the module of the derivative functions (armdyn.compiled.derivative_source);
   ARMDYN_REGRESSOR (its width): the module of the regressor Y (armdyn.symbolic.regressor);
   else the model's kernels. All share the batch machinery below. */
#if !defined(ARMDYN_DERIVATIVES) && !defined(ARMDYN_REGRESSOR)
static int M_k(const double *q, const double *dq, const double *ddq P_DECL, double *out) {
    armdyn_M(q, dq, ddq P_PASS, out); return 0;
}
static int g_k(const double *q, const double *dq, const double *ddq P_DECL, double *out) {
    armdyn_g(q, dq, ddq P_PASS, out); return 0;
}
static int C_k(const double *q, const double *dq, const double *ddq P_DECL, double *out) {
    armdyn_C(q, dq, ddq P_PASS, out); return 0;
}
static int tau_k(const double *q, const double *dq, const double *ddq P_DECL, double *out) {
    armdyn_tau(q, dq, ddq P_PASS, out); return 0;
}
/* Two states at once, where the kernel has a vector version (@X2@). */
#define PAIR(name) \
    static int name##_k2(const double *q, const double *dq, const double *ddq P_DECL, \
                         double *out) { armdyn_##name##_x2(q, dq, ddq P_PASS, out); return 0; }
@PAIRS@
#elif defined(ARMDYN_REGRESSOR)
static int Y_k(const double *q, const double *dq, const double *ddq P_DECL, double *out) {
    armdyn_Y(q, dq, ddq P_PASS, out); return 0;
}
static int Y_k2(const double *q, const double *dq, const double *ddq P_DECL, double *out) {
    armdyn_Y_x2(q, dq, ddq P_PASS, out); return 0;
}
#endif

typedef struct {
    kernel_fn fn, fn2;
    int inputs;
    Py_ssize_t width, begin, end;
    const double *in[3];
    const double *p;      /* NPARAM parameters per state, or (p_stride 0) one set prepared */
    Py_ssize_t p_stride;  /* NPARAM, or 0 for one prepared set (twice: for the pair kernels) */
    double *out;
    long long code; /* 0, or 1 + s (non-finite input at state s), or -(1 + s) (M not PD) */
} job_t;

static void *work(void *arg) {
    job_t *job = arg;
    for (Py_ssize_t s = job->begin; s < job->end;) {
        Py_ssize_t step = job->fn2 && s + 1 < job->end ? 2 : 1;
        for (Py_ssize_t t = s; t < s + step; ++t)
            for (int a = 0; a < job->inputs; ++a)
                for (int i = 0; i < DOF; ++i)
                    if (!isfinite(job->in[a][t * DOF + i])) { job->code = 1 + t; return NULL; }
        const double *q = job->in[0] + s * DOF;
        const double *dq = job->inputs > 1 ? job->in[1] + s * DOF : q;
        const double *ddq = job->inputs > 2 ? job->in[2] + s * DOF : q;
#if @K@
        double prepared[2 * NPREPARED];  /* one set per state of the step */
        const double *p = job->p;
        if (job->p_stride) {
            for (Py_ssize_t t = 0; t < step; ++t) {
                const double *raw = job->p + (s + t) * NPARAM;
                for (int i = 0; i < NPARAM; ++i)
                    if (!isfinite(raw[i])) { job->code = 1 + s + t; return NULL; }
                armdyn_prepare(raw, prepared + t * NPREPARED);
            }
            p = prepared;
        }
#endif
        if ((step == 2 ? job->fn2 : job->fn)(q, dq, ddq P_PASS, job->out + s * job->width)) {
            job->code = -(1 + s);
            return NULL;
        }
        s += step;
    }
    return NULL;
}

#if @K@
/* One parameter set for every state: checked and prepared once, twice over for the pair
   kernels. The last set prepared is kept (under the GIL), so repeated calls at the same
   parameters skip the preparation. Returns 0, or 1 when a parameter is not finite. */
static double last_raw[NPARAM], last_prepared[NPREPARED];
static int have_last = 0;
static int prepare_shared(const double *raw, double *out, int twice) {
    for (int i = 0; i < NPARAM; ++i) if (!isfinite(raw[i])) return 1;
    if (!have_last || memcmp(raw, last_raw, sizeof last_raw)) {
        armdyn_prepare(raw, last_prepared);
        memcpy(last_raw, raw, sizeof last_raw);
        have_last = 1;
    }
    memcpy(out, last_prepared, sizeof last_prepared);
    if (twice) memcpy(out + NPREPARED, last_prepared, sizeof last_prepared);
    return 0;
}
#endif

/* kernel(in..., out) -> 0 ok; 1 + s: non-finite input at state s; -(1 + s): M not
   positive definite at state s; None: the buffers are not float64, C-contiguous, of
   matching sizes (the caller then checks them itself and says what is wrong). */
static PyObject *call(kernel_fn fn, kernel_fn fn2, int inputs, Py_ssize_t width,
                      PyObject *const *args, Py_ssize_t nargs) {
    const int last = inputs + (NPARAM ? 1 : 0);  /* the output's argument */
    if (nargs != last + 1) {
        PyErr_SetString(PyExc_TypeError, "wrong number of arguments");
        return NULL;
    }
    Py_buffer b[5];
    int got = 0, ok = 1;
    for (; got <= last; ++got) {
        int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (got == last ? PyBUF_WRITABLE : 0);
        if (PyObject_GetBuffer(args[got], &b[got], flags) < 0) { PyErr_Clear(); ok = 0; break; }
        if (b[got].itemsize != 8 || !b[got].format || strcmp(b[got].format, "d")) {
            ++got; ok = 0; break;
        }
    }
    Py_ssize_t states = ok ? b[0].len / (8 * DOF) : 0;
    if (ok) {
        if (b[0].len != states * 8 * DOF || b[last].len != states * 8 * width) ok = 0;
        for (int a = 1; a < inputs; ++a) if (b[a].len != b[0].len) ok = 0;
        if (NPARAM && b[inputs].len != 8 * NPARAM && b[inputs].len != states * 8 * NPARAM) ok = 0;
    }
    Py_ssize_t p_stride = NPARAM && ok && b[inputs].len != 8 * NPARAM ? NPARAM : 0;
    long long code = 0;
#if @K@
    double shared[2 * NPREPARED];
    if (ok && !p_stride && states > 0 && prepare_shared(b[inputs].buf, shared, states > 1)) code = 1;
#endif
    if (ok && !code) {
        int count = states >= PARALLEL_MIN ? threads : 1;
        if (count > states) count = (int)states;
        if (count < 1) count = 1;
        job_t jobs[MAX_THREADS];
        pthread_t ids[MAX_THREADS];
        int started[MAX_THREADS] = {0};
        Py_BEGIN_ALLOW_THREADS
        for (int t = 0; t < count; ++t) {
            job_t *job = &jobs[t];
            job->fn = fn; job->fn2 = fn2; job->inputs = inputs; job->width = width; job->code = 0;
            job->begin = states * t / count; job->end = states * (t + 1) / count;
            for (int a = 0; a < inputs; ++a) job->in[a] = b[a].buf;
#if @K@
            job->p = p_stride ? b[inputs].buf : shared;
#else
            job->p = NULL;
#endif
            job->p_stride = p_stride;
            job->out = b[last].buf;
            if (t > 0) started[t] = pthread_create(&ids[t], NULL, work, job) == 0;
        }
        for (int t = 1; t < count; ++t) if (!started[t]) work(&jobs[t]);
        work(&jobs[0]);
        for (int t = 1; t < count; ++t) if (started[t]) pthread_join(ids[t], NULL);
        Py_END_ALLOW_THREADS
        /* Report the failure at the earliest state (chunks are in order). */
        for (int t = 0; t < count && !code; ++t) code = jobs[t].code;
    }
    for (int i = 0; i < got; ++i) PyBuffer_Release(&b[i]);
    if (!ok) Py_RETURN_NONE;
    return PyLong_FromLongLong(code);
}

#if !defined(ARMDYN_DERIVATIVES) && !defined(ARMDYN_REGRESSOR)
static PyObject *py_M(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(M_k, @M2@, 1, DOF * DOF, args, n);
}
static PyObject *py_g(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(g_k, @g2@, 1, DOF, args, n);
}
static PyObject *py_C(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(C_k, @C2@, 2, DOF * DOF, args, n);
}
static PyObject *py_tau(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(tau_k, @tau2@, 3, DOF, args, n);
}
static PyObject *py_ddq(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(armdyn_ddq, NULL, 3, DOF, args, n);
}
#elif defined(ARMDYN_REGRESSOR)
static PyObject *py_Y(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(Y_k, Y_k2, 3, DOF * ARMDYN_REGRESSOR, args, n);
}
#else
static PyObject *py_tau_derivatives(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(armdyn_tau_derivatives, NULL, 3, 3 * DOF * DOF, args, n);
}
static PyObject *py_ddq_derivatives(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(armdyn_ddq_derivatives, NULL, 3, 3 * DOF * DOF, args, n);
}
static PyObject *py_g_derivative(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(armdyn_g_derivative, NULL, 1, DOF * DOF, args, n);
}
static PyObject *py_Minv(PyObject *self, PyObject *const *args, Py_ssize_t n) {
    (void)self; return call(armdyn_Minv, NULL, 1, DOF * DOF, args, n);
}
#endif
static PyObject *py_set_threads(PyObject *self, PyObject *arg) {
    (void)self;
    long value = PyLong_AsLong(arg);
    if (value == -1 && PyErr_Occurred()) return NULL;
    threads = value < 1 ? 1 : value > MAX_THREADS ? MAX_THREADS : (int)value;
    Py_RETURN_NONE;
}

#define FAST(name, doc) {#name, (PyCFunction)(void (*)(void))py_##name, METH_FASTCALL, doc}
static PyMethodDef methods[] = {
#if !defined(ARMDYN_DERIVATIVES) && !defined(ARMDYN_REGRESSOR)
    FAST(M, "M(q, out)"), FAST(g, "g(q, out)"), FAST(C, "C(q, dq, out)"),
    FAST(tau, "tau(q, dq, ddq, out)"), FAST(ddq, "ddq(q, dq, tau, out)"),
#elif defined(ARMDYN_REGRESSOR)
    FAST(Y, "Y(q, dq, ddq, out)"),
#else
    FAST(tau_derivatives, "tau_derivatives(q, dq, ddq, out)"),
    FAST(ddq_derivatives, "ddq_derivatives(q, dq, tau, out)"),
    FAST(g_derivative, "g_derivative(q, out)"), FAST(Minv, "Minv(q, out)"),
#endif
    {"set_threads", py_set_threads, METH_O, "threads for batches"},
    {NULL, NULL, 0, NULL}};
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "@MODULE@", NULL, -1, methods};
PyMODINIT_FUNC PyInit_@MODULE@(void) { return PyModule_Create(&module); }
