/* CPython extension around the generated kernels, compiled as written: the model's size, the
   module's name and which kernels it wraps come from armdyn_config.h, which
   armdyn.codegen.extension_source writes beside it (ExtensionConfig). Two entries per function:

   * name(in..., out) -> status: the kernel convention (armdyn.compiled.array_kernels.KernelSet)
     on any float64 C-contiguous buffers of matching sizes;
   * name_fast(in..., out_or_None) -> result, or None: the single call of the Python methods.
     It checks the NumPy arrays themselves (exact ndarray, native float64, aligned,
     C-contiguous, shape (n,) or (N, n), all alike; out None or of the result's shape,
     writable), allocates the result (tau_derivatives and ddq_derivatives: a tuple of its
     three blocks, views of out or of the batch's result), and answers None whenever
     anything is not so or a state fails (not finite, M not positive definite): the caller
     then takes its checked path, which says what is wrong.

   Batches run over a persistent pool of threads: the states are cut into chunks taken from
   an atomic counter by the calling thread and by whichever workers get a core, so a worker
   that never runs costs nothing but its wake-up. The caller must still wait for a chunk a
   worker has taken, and a worker that loses its core mid-chunk on a busy machine holds
   the call for a whole time slice of the scheduler; so workers are woken only for cores
   that are free (Linux: the runnable threads of /proc/loadavg, read at most once per
   CHECK_NS), and a call that waited for a worker longer than two of its chunks keeps the
   following calls on one thread for a while (BACKOFF_MIN_NS, doubling up to
   BACKOFF_MAX_NS while it recurs). */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
/* ARMDYN_MODULE_NAME, ARMDYN_MODULE_INIT, ARMDYN_DOF, ARMDYN_NPARAM, ARMDYN_NPREPARED; which
   module (ARMDYN_DERIVATIVES, ARMDYN_REGRESSOR, ARMDYN_ENERGY, else the model's kernels);
   ARMDYN_TAU_KERNEL (a tau kernel of its own, paired); ARMDYN_FREE_FLYER (see ff_entry). */
#include "armdyn_config.h"

/* A parametric model's kernels take its prepared parameters (NPREPARED values that
   armdyn_prepare computes from the NPARAM parameters) before out; P_DECL/P_PASS are that
   argument or nothing. */
#if ARMDYN_NPARAM
#define P_DECL , const double *p
#define P_PASS , p
#else
#define P_DECL
#define P_PASS
#endif

/* The generated kernels (armdyn.codegen.c_source, armdyn.codegen.derivative_source). */
#if defined(ARMDYN_DERIVATIVES)
int armdyn_tau_derivatives(const double *q, const double *dq, const double *x P_DECL, double *out);
int armdyn_ddq_derivatives(const double *q, const double *dq, const double *x P_DECL, double *out);
int armdyn_g_derivative(const double *q, const double *dq, const double *x P_DECL, double *out);
int armdyn_Minv(const double *q, const double *dq, const double *x P_DECL, double *out);
int armdyn_tau_derivatives_x2(const double *q, const double *dq, const double *x P_DECL,
                              double *out);
int armdyn_g_derivative_x2(const double *q, const double *dq, const double *x P_DECL,
                           double *out);
#elif defined(ARMDYN_REGRESSOR)
void armdyn_Y(const double *q, const double *dq, const double *ddq, double *out);
void armdyn_Y_x2(const double *q, const double *dq, const double *ddq, double *out);
#elif defined(ARMDYN_ENERGY)
void armdyn_T(const double *q, const double *dq, const double *ddq, double *out);
void armdyn_T_x2(const double *q, const double *dq, const double *ddq, double *out);
void armdyn_V(const double *q, const double *dq, const double *ddq, double *out);
void armdyn_V_x2(const double *q, const double *dq, const double *ddq, double *out);
#else
void armdyn_M(const double *q, const double *dq, const double *ddq P_DECL, double *out);
void armdyn_g(const double *q, const double *dq, const double *ddq P_DECL, double *out);
void armdyn_C(const double *q, const double *dq, const double *ddq P_DECL, double *out);
void armdyn_tau(const double *q, const double *dq, const double *ddq P_DECL, double *out);
void armdyn_M_x2(const double *q, const double *dq, const double *ddq P_DECL, double *out);
void armdyn_g_x2(const double *q, const double *dq, const double *ddq P_DECL, double *out);
void armdyn_C_x2(const double *q, const double *dq, const double *ddq P_DECL, double *out);
#if ARMDYN_TAU_KERNEL
void armdyn_tau_x2(const double *q, const double *dq, const double *ddq P_DECL, double *out);
#endif
int armdyn_ddq(const double *q, const double *dq, const double *tau P_DECL, double *out);
#endif
#if ARMDYN_NPARAM
void armdyn_prepare(const double *p, double *e);
#endif
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>
#include <pthread.h>
#include <stdatomic.h>
#include <string.h>
#include <time.h>
#ifdef __linux__
#include <fcntl.h>
#include <unistd.h>
#endif

enum { DOF = ARMDYN_DOF, NPARAM = ARMDYN_NPARAM, NPREPARED = ARMDYN_NPREPARED };
/* A batch of at least PARALLEL_MIN states first runs PROBE states on the caller, timed: the
   pool is woken only when the rest would take at least WORTH_NS on one thread (waking a
   sleeping worker costs the caller ~4 µs and the worker ~3-4 µs to start on a busy 2-core
   KVM guest, much more when its core is idle: on a quiet machine batches of ~70 µs ran
   1.26x slower over the pool, ~140 µs 0.93x), and then in chunks of about CHUNK_NS of work, CHUNK_MIN to CHUNK_MAX
   states, an even number (so that the states paired for the two-state kernels are the same
   whatever the threads: results are bitwise those of one thread). Batches of fewer than
   UNLOCKED_MIN states keep the GIL (releasing it costs more than they take). */
enum { PARALLEL_MIN = 48, PROBE = 16, CHUNK_MIN = 2, CHUNK_MAX = 1024, UNLOCKED_MIN = 8,
       MAX_THREADS = 64 };
#define WORTH_NS 150000LL
#define CHUNK_NS 20000LL
static int threads = 1, always = 0;
#define CHECK_NS 10000000LL
#define BACKOFF_MIN_NS 2000000LL
#define BACKOFF_MAX_NS 1000000000LL

typedef int (*kernel_fn)(const double *, const double *, const double * P_DECL, double *);

/* ARMDYN_DERIVATIVES: the module of the derivative functions (armdyn.codegen.derivative_source);
   ARMDYN_REGRESSOR (its width): the module of the regressor Y (armdyn.symbolic.regressor);
   ARMDYN_ENERGY: the module of the energy regressors y_T(q, dq), y_V(q) (armdyn.symbolic.energy);
   else the model's kernels. All share the batch machinery below. */
#if !defined(ARMDYN_DERIVATIVES) && !defined(ARMDYN_REGRESSOR) && !defined(ARMDYN_ENERGY)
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
/* Two states at once: M, g, C, and tau where it is a kernel of its own. */
#define PAIR(name) \
    static int name##_k2(const double *q, const double *dq, const double *ddq P_DECL, \
                         double *out) { armdyn_##name##_x2(q, dq, ddq P_PASS, out); return 0; }
PAIR(M)
PAIR(g)
PAIR(C)
#if ARMDYN_TAU_KERNEL
PAIR(tau)
#define TAU_PAIR tau_k2
#else
#define TAU_PAIR NULL
#endif
#elif defined(ARMDYN_REGRESSOR)
static int Y_k(const double *q, const double *dq, const double *ddq P_DECL, double *out) {
    armdyn_Y(q, dq, ddq P_PASS, out); return 0;
}
static int Y_k2(const double *q, const double *dq, const double *ddq P_DECL, double *out) {
    armdyn_Y_x2(q, dq, ddq P_PASS, out); return 0;
}
#elif defined(ARMDYN_ENERGY)
#define ENERGY(name) \
    static int name##_k(const double *q, const double *dq, const double *ddq P_DECL, \
                        double *out) { armdyn_##name(q, dq, ddq P_PASS, out); return 0; } \
    static int name##_k2(const double *q, const double *dq, const double *ddq P_DECL, \
                         double *out) { armdyn_##name##_x2(q, dq, ddq P_PASS, out); return 0; }
ENERGY(T)
ENERGY(V)
#endif

/* One function: its kernels, inputs, output width per state and result shape per state. */
typedef struct {
    kernel_fn fn, fn2;
    int inputs;
    Py_ssize_t width;
    int ndim;            /* of one state's result */
    npy_intp dims[3];
} function_t;

typedef struct {
    const function_t *f;
    Py_ssize_t states, chunk;
    const double *in[3];
    const double *p;      /* NPARAM parameters per state, or (p_stride 0) one set prepared */
    Py_ssize_t p_stride;  /* NPARAM, or 0 for one prepared set (twice: for the pair kernels) */
    double *out;
    atomic_llong next;    /* the first state no thread has taken yet */
    atomic_llong stop;    /* states from here on need not be computed (a failure before) */
    int active;           /* workers inside the job (pool lock) */
    Py_ssize_t failed;    /* the earliest failing state (states: none), with its code */
    long long code;       /* 0, or 1 + s (non-finite input at state s), or -(1 + s) (M not PD) */
} job_t;

/* States [begin, end) (begin even): 0, or the code of the first failing state *where. */
static long long run_range(const job_t *job, Py_ssize_t begin, Py_ssize_t end,
                           Py_ssize_t *where) {
    const function_t *f = job->f;
    for (Py_ssize_t s = begin; s < end;) {
        Py_ssize_t step = f->fn2 && s + 1 < end ? 2 : 1;
        for (Py_ssize_t t = s; t < s + step; ++t)
            for (int a = 0; a < f->inputs; ++a)
                for (int i = 0; i < DOF; ++i)
                    if (!isfinite(job->in[a][t * DOF + i])) { *where = t; return 1 + t; }
        const double *q = job->in[0] + s * DOF;
        const double *dq = f->inputs > 1 ? job->in[1] + s * DOF : q;
        const double *ddq = f->inputs > 2 ? job->in[2] + s * DOF : q;
#if ARMDYN_NPARAM
        double prepared[2 * NPREPARED];  /* one set per state of the step */
        const double *p = job->p;
        if (job->p_stride) {
            for (Py_ssize_t t = 0; t < step; ++t) {
                const double *raw = job->p + (s + t) * NPARAM;
                for (int i = 0; i < NPARAM; ++i)
                    if (!isfinite(raw[i])) { *where = s + t; return 1 + s + t; }
                armdyn_prepare(raw, prepared + t * NPREPARED);
            }
            p = prepared;
        }
#endif
        if ((step == 2 ? f->fn2 : f->fn)(q, dq, ddq P_PASS, job->out + s * f->width)) {
            *where = s;
            return -(1 + s);
        }
        s += step;
    }
    return 0;
}

/* Take chunks until none is left (or a failure makes the rest unneeded); 0 or the code of
   this thread's first failure (its earliest: chunks are taken in order) at *where. */
static long long run_chunks(job_t *job, Py_ssize_t *where, int *chunks) {
    for (;; ++*chunks) {
        long long begin = atomic_fetch_add_explicit(&job->next, job->chunk, memory_order_relaxed);
        if (begin >= atomic_load_explicit(&job->stop, memory_order_relaxed)) return 0;
        Py_ssize_t end = begin + job->chunk < job->states ? begin + job->chunk : job->states;
        long long code = run_range(job, (Py_ssize_t)begin, end, where);
        if (code) {
            long long seen = atomic_load(&job->stop);
            while (*where < seen && !atomic_compare_exchange_weak(&job->stop, &seen, *where)) {}
            return code;
        }
    }
}

/* One chunk, before the pool is open (the caller alone takes it): 0 or its failure's code. */
static long long run_chunks_once(job_t *job, Py_ssize_t *where) {
    long long begin = atomic_fetch_add_explicit(&job->next, job->chunk, memory_order_relaxed);
    Py_ssize_t end = begin + job->chunk < job->states ? begin + job->chunk : job->states;
    long long code = run_range(job, (Py_ssize_t)begin, end, where);
    if (code) atomic_store(&job->stop, *where);
    return code;
}

/* The pool: workers sleep on `wake` until a job is open, join it, take chunks, and leave.
   The caller closes the job when no chunk is left and waits only for the workers that
   joined it. One job at a time: a second concurrent caller runs its batch alone. */
static struct {
    pthread_mutex_t lock;
    pthread_cond_t wake, done;
    job_t *job;
    unsigned long generation;
    int open, busy, workers, wanted;
    int free;                        /* cores free at the last check (may be < 0) */
    long long checked, quiet_until, backoff;  /* ns: that check; one thread until; next */
    long long pooled, alone, waits;  /* batches: over the pool, alone, that waited long */
} pool = {PTHREAD_MUTEX_INITIALIZER, PTHREAD_COND_INITIALIZER, PTHREAD_COND_INITIALIZER,
          NULL, 0, 0, 0, 0, 0, MAX_THREADS, -CHECK_NS, 0, BACKOFF_MIN_NS, 0, 0, 0};

static long long now_ns(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1000000000LL + t.tv_nsec;
}

/* Cores no runnable thread but the caller wants: online CPUs minus the runnable threads of
   /proc/loadavg ("0.50 0.40 0.30 3/512 1234": 3 runnable, the caller included), below 0
   when more threads want a core than there are; MAX_THREADS when that cannot be read (not
   Linux). */
static int free_cores(void) {
#ifdef __linux__
    char text[128];
    int fd = open("/proc/loadavg", O_RDONLY | O_CLOEXEC);
    if (fd < 0) return MAX_THREADS;
    ssize_t got = read(fd, text, sizeof text - 1);
    close(fd);
    if (got <= 0) return MAX_THREADS;
    text[got] = 0;
    long running = 0;
    if (sscanf(text, "%*s %*s %*s %ld/", &running) != 1) return MAX_THREADS;
    long online = sysconf(_SC_NPROCESSORS_ONLN);
    return online < 1 ? MAX_THREADS : (int)(online - running);
#else
    return MAX_THREADS;
#endif
}

static void *worker(void *arg) {
    int index = (int)(intptr_t)arg;
    unsigned long seen = 0;
    pthread_mutex_lock(&pool.lock);
    for (;;) {
        while (!pool.open || pool.generation == seen || index >= pool.wanted)
            pthread_cond_wait(&pool.wake, &pool.lock);
        seen = pool.generation;
        job_t *job = pool.job;
        ++job->active;
        pthread_mutex_unlock(&pool.lock);
        Py_ssize_t where = 0;
        int chunks = 0;
        long long code = run_chunks(job, &where, &chunks);
        pthread_mutex_lock(&pool.lock);
        if (code && where < job->failed) { job->failed = where; job->code = code; }
        if (--job->active == 0) pthread_cond_signal(&pool.done);
    }
    return NULL;
}

/* After fork() the child has no workers: forget them (the lock is held across the fork). */
static void pool_prepare(void) { pthread_mutex_lock(&pool.lock); }
static void pool_parent(void) { pthread_mutex_unlock(&pool.lock); }
static void pool_child(void) {
    pthread_mutex_init(&pool.lock, NULL);
    pthread_cond_init(&pool.wake, NULL);
    pthread_cond_init(&pool.done, NULL);
    pool.job = NULL; pool.open = pool.busy = pool.workers = 0;
    pool.checked = -CHECK_NS; pool.quiet_until = 0;
}

/* Open `job` to the pool (starting workers up to count - 1, fewer when cores are busy); 0
   when it runs on the caller alone: the pool is taken, no core is free, or backing off. */
static int pool_open(job_t *job, int count) {
    if (pthread_mutex_trylock(&pool.lock)) return 0;
    long long now = now_ns();
    if (now - pool.checked >= CHECK_NS) { pool.free = free_cores(); pool.checked = now; }
    if (!always && pool.free + 1 < count) count = pool.free + 1;
    if (pool.busy || count < 2 || (!always && now < pool.quiet_until)) {
        ++pool.alone;
        pthread_mutex_unlock(&pool.lock);
        return 0;
    }
    ++pool.pooled;
    while (pool.workers < count - 1) {
        pthread_t id;
        if (pthread_create(&id, NULL, worker, (void *)(intptr_t)pool.workers)) break;
        pthread_detach(id);
        ++pool.workers;
    }
    pool.wanted = count - 1;
    pool.job = job; pool.busy = pool.open = 1; ++pool.generation;
    pthread_cond_broadcast(&pool.wake);
    pthread_mutex_unlock(&pool.lock);
    return 1;
}

/* Close `job` and wait for the workers inside it. `chunk_ns`: the time of one of the
   caller's chunks; a longer wait than two of them starts (or doubles) the back-off. */
static void pool_close(job_t *job, long long chunk_ns) {
    long long start = now_ns();
    pthread_mutex_lock(&pool.lock);
    pool.open = 0;
    while (job->active) pthread_cond_wait(&pool.done, &pool.lock);
    long long end = now_ns();
    if (end - start > 2 * chunk_ns + 20000) {
        ++pool.waits;
        pool.quiet_until = end + pool.backoff;
        pool.backoff = 2 * pool.backoff < BACKOFF_MAX_NS ? 2 * pool.backoff : BACKOFF_MAX_NS;
    } else if (pool.backoff > BACKOFF_MIN_NS) {
        pool.backoff /= 2;
    }
    pool.job = NULL; pool.busy = 0;
    pthread_mutex_unlock(&pool.lock);
}

/* States per chunk for kernels of `state_ns` a state: about CHUNK_NS, even. */
static Py_ssize_t chunk_of(long long state_ns) {
    long long chunk = CHUNK_NS / (state_ns > 0 ? state_ns : 1);
    chunk = chunk < CHUNK_MIN ? CHUNK_MIN : chunk > CHUNK_MAX ? CHUNK_MAX : chunk;
    return (Py_ssize_t)(chunk + (chunk & 1));
}

/* Every state of `job` (inputs, p and out set), over the pool when that is worth it: 0 or
   the status code of the earliest failing state. */
static long long execute(job_t *job) {
    Py_ssize_t states = job->states, where = 0;
    atomic_init(&job->next, 0);
    atomic_init(&job->stop, states);
    job->active = 0; job->failed = states; job->code = 0;
    job->chunk = states > 0 ? states : 1;
    PyThreadState *saved = states >= UNLOCKED_MIN ? PyEval_SaveThread() : NULL;
    long long code = 0;
    int pooled = 0, chunks = 0;
    if (threads > 1 && states >= PARALLEL_MIN) {
        job->chunk = PROBE;
        long long start = now_ns();
        code = run_chunks_once(job, &where);
        long long state_ns = (now_ns() - start) / PROBE;
        job->chunk = chunk_of(state_ns);
        if (!code && (always || (states - PROBE) * state_ns >= WORTH_NS))
            pooled = pool_open(job, threads);
        if (!pooled) job->chunk = states;  /* the rest in one go: no worker sees the job */
    }
    long long start = pooled ? now_ns() : 0;
    if (!code) code = run_chunks(job, &where, &chunks);
    if (pooled) pool_close(job, (now_ns() - start) / (chunks > 0 ? chunks : 1));
    if (saved) PyEval_RestoreThread(saved);
    if (code && where < job->failed) { job->failed = where; job->code = code; }
    return job->code;
}

#if ARMDYN_NPARAM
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

/* Runs `job` with the parameters at `p` (NULL without; p_stride as job_t): the status code.
   `shared` holds one prepared set twice over. */
static long long run_job(job_t *job, const double *p, Py_ssize_t p_stride, double *shared) {
    job->p_stride = p_stride;
    job->p = p;
#if ARMDYN_NPARAM
    if (!p_stride) {
        if (job->states > 0 && prepare_shared(p, shared, job->states > 1)) return 1;
        job->p = shared;
    }
#else
    (void)shared;
#endif
    return execute(job);
}

/* kernel(in..., out) -> 0 ok; 1 + s: non-finite input at state s; -(1 + s): M not
   positive definite at state s; None: the buffers are not float64, C-contiguous, of
   matching sizes (the caller then checks them itself and says what is wrong). */
static PyObject *call(const function_t *f, PyObject *const *args, Py_ssize_t nargs) {
    const int inputs = f->inputs, last = inputs + (NPARAM ? 1 : 0);  /* the output's argument */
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
        if (b[0].len != states * 8 * DOF || b[last].len != states * 8 * f->width) ok = 0;
        for (int a = 1; a < inputs; ++a) if (b[a].len != b[0].len) ok = 0;
        if (NPARAM && b[inputs].len != 8 * NPARAM && b[inputs].len != states * 8 * NPARAM) ok = 0;
    }
    long long code = 0;
    if (ok) {
        job_t job;
        job.f = f; job.states = states; job.out = b[last].buf;
        for (int a = 0; a < inputs; ++a) job.in[a] = b[a].buf;
        double shared[2 * NPREPARED];
        Py_ssize_t p_stride = NPARAM && b[inputs].len != 8 * NPARAM ? NPARAM : 0;
        code = run_job(&job, NPARAM ? b[inputs].buf : NULL, p_stride, shared);
    }
    for (int i = 0; i < got; ++i) PyBuffer_Release(&b[i]);
    if (!ok) Py_RETURN_NONE;
    return PyLong_FromLongLong(code);
}

/* A state argument fit for the fast entry: its data, and its states in *states (-1: a
   single state, shape (n,)); NULL when it is not an exact, aligned, native float64
   C-contiguous ndarray of shape (n,) or (N, n). */
static const double *state_data(PyObject *object, Py_ssize_t *states) {
    if (!PyArray_CheckExact(object)) return NULL;
    PyArrayObject *a = (PyArrayObject *)object;
    if (PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(a)
        || !PyArray_CHKFLAGS(a, NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED)) return NULL;
    int ndim = PyArray_NDIM(a);
    const npy_intp *dims = PyArray_DIMS(a);
    if (ndim == 1 && dims[0] == DOF) *states = -1;
    else if (ndim == 2 && dims[1] == DOF) *states = dims[0];
    else return NULL;
    return PyArray_DATA(a);
}

/* The three (n, n) blocks of a (3, n, n) result, or (N, n, n) of an (N, 3, n, n) one, as a
   tuple of views of it (what the Python methods return; slicing there costs ~0.5 µs). */
static PyObject *blocks(PyObject *whole, Py_ssize_t batch) {
    PyArrayObject *a = (PyArrayObject *)whole;
    PyObject *tuple = PyTuple_New(3);
    if (!tuple) { Py_DECREF(whole); return NULL; }
    npy_intp dims[3] = {batch, DOF, DOF}, strides[3] = {3 * DOF * DOF * 8, DOF * 8, 8};
    int nd = batch < 0 ? 2 : 3, first = batch < 0 ? 1 : 0;
    for (int k = 0; k < 3; ++k) {
        PyArray_Descr *descr = PyArray_DESCR(a);
        Py_INCREF(descr);
        PyObject *view = PyArray_NewFromDescr(
            &PyArray_Type, descr, nd, dims + first, strides + first,
            (char *)PyArray_DATA(a) + k * DOF * DOF * 8,
            PyArray_FLAGS(a) & NPY_ARRAY_WRITEABLE, NULL);
        if (!view) { Py_DECREF(tuple); Py_DECREF(whole); return NULL; }
        Py_INCREF(whole);
        if (PyArray_SetBaseObject((PyArrayObject *)view, whole) < 0) {
            Py_DECREF(view); Py_DECREF(tuple); Py_DECREF(whole); return NULL;
        }
        PyTuple_SET_ITEM(tuple, k, view);
    }
    Py_DECREF(whole);
    return tuple;
}

/* One state of a function of three blocks without `out`: the three blocks as arrays of their
   own, copied from the stack (an array of 3 n^2 values is past NumPy's and malloc's caches
   of small blocks from n = 7: allocating it took ~300 ns, three of n^2 ~40 ns each). */
static PyObject *three_arrays(job_t *job, const double *p, Py_ssize_t p_stride) {
    double whole[3 * DOF * DOF], shared[2 * NPREPARED];
    job->out = whole;
    if (run_job(job, p, p_stride, shared)) Py_RETURN_NONE;
    PyObject *tuple = PyTuple_New(3);
    if (!tuple) return NULL;
    npy_intp dims[2] = {DOF, DOF};
    for (int k = 0; k < 3; ++k) {
        PyObject *block = PyArray_SimpleNew(2, dims, NPY_DOUBLE);
        if (!block) { Py_DECREF(tuple); return NULL; }
        memcpy(PyArray_DATA((PyArrayObject *)block), whole + k * DOF * DOF, sizeof whole / 3);
        PyTuple_SET_ITEM(tuple, k, block);
    }
    return tuple;
}

/* The fast entry (see the top of the file): the result, or None; the blocks of it (above)
   for the functions of three blocks. */
static PyObject *fast(const function_t *f, PyObject *const *args, Py_ssize_t nargs) {
    const int inputs = f->inputs, last = inputs + (NPARAM ? 1 : 0);
    if (nargs != last + 1) {
        PyErr_SetString(PyExc_TypeError, "wrong number of arguments");
        return NULL;
    }
    job_t job;
    Py_ssize_t batch = 0;
    for (int a = 0; a < inputs; ++a) {
        Py_ssize_t states;
        job.in[a] = state_data(args[a], &states);
        if (!job.in[a] || (a > 0 && states != batch)) Py_RETURN_NONE;
        batch = states;
    }
    job.states = batch < 0 ? 1 : batch;
    const double *p = NULL;
    Py_ssize_t p_stride = 0;
#if ARMDYN_NPARAM
    {   /* p: (k,); or, for a batch, (N, k); for one state, any shape of k values */
        PyObject *object = args[inputs];
        if (!PyArray_CheckExact(object)) Py_RETURN_NONE;
        PyArrayObject *a = (PyArrayObject *)object;
        if (PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(a)
            || !PyArray_CHKFLAGS(a, NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED)) Py_RETURN_NONE;
        int ndim = PyArray_NDIM(a);
        const npy_intp *dims = PyArray_DIMS(a);
        if (batch < 0 ? PyArray_SIZE(a) != NPARAM
                      : !(ndim == 1 && dims[0] == NPARAM)
                        && !(ndim == 2 && dims[0] == batch && dims[1] == NPARAM))
            Py_RETURN_NONE;
        p = PyArray_DATA(a);
        p_stride = batch >= 0 && ndim == 2 ? NPARAM : 0;
    }
#endif
    npy_intp dims[4];
    int ndim = 0;
    if (batch >= 0) dims[ndim++] = batch;
    for (int i = 0; i < f->ndim; ++i) dims[ndim++] = f->dims[i];
    PyObject *out = args[last];
    job.f = f;
    if (out == Py_None && f->ndim == 3 && batch < 0) return three_arrays(&job, p, p_stride);
    if (out == Py_None) {
        out = PyArray_SimpleNew(ndim, dims, NPY_DOUBLE);
        if (!out) return NULL;
    } else {
        if (!PyArray_CheckExact(out)) Py_RETURN_NONE;
        PyArrayObject *o = (PyArrayObject *)out;
        if (PyArray_TYPE(o) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(o)
            || !PyArray_CHKFLAGS(o, NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED
                                    | NPY_ARRAY_WRITEABLE)
            || PyArray_NDIM(o) != ndim || memcmp(PyArray_DIMS(o), dims, ndim * sizeof *dims))
            Py_RETURN_NONE;
        Py_INCREF(out);
    }
    job.out = PyArray_DATA((PyArrayObject *)out);
    double shared[2 * NPREPARED];
    if (run_job(&job, p, p_stride, shared)) {
        Py_DECREF(out);
        Py_RETURN_NONE;
    }
    return f->ndim == 3 ? blocks(out, batch) : out;
}

/* A Python method as C (bind below): name(in..., out=None) with `self` a tuple (method,
   checked): the Python method gets every call of another form (so that its TypeError is
   the method's), checked(inputs, out) the calls the fast entry refuses (so that every check
   and message stays the method's, without trying the fast entry twice). */
static PyObject *bound(const function_t *f, PyObject *self, PyObject *const *args,
                       size_t nargsf, PyObject *kwnames) {
    Py_ssize_t n = PyVectorcall_NARGS(nargsf), inputs = f->inputs;
    Py_ssize_t keywords = kwnames ? PyTuple_GET_SIZE(kwnames) : 0;
    int fits = NPARAM == 0 && inputs <= 3 && n >= inputs && n <= inputs + 1
               && (keywords == 0 || (keywords == 1 && n == inputs
                                     && PyUnicode_CompareWithASCIIString(
                                            PyTuple_GET_ITEM(kwnames, 0), "out") == 0));
    if (!fits) return PyObject_Vectorcall(PyTuple_GET_ITEM(self, 0), args, nargsf, kwnames);
    PyObject *given[4];
    for (Py_ssize_t a = 0; a < inputs; ++a) given[a] = args[a];
    given[inputs] = n + keywords > inputs ? args[inputs] : Py_None;
    PyObject *result = fast(f, given, inputs + 1);
    if (result != Py_None) return result;  /* the result, or NULL: an error */
    Py_DECREF(result);
    PyObject *values = PyTuple_New(inputs);
    if (!values) return NULL;
    for (Py_ssize_t a = 0; a < inputs; ++a) {
        Py_INCREF(given[a]);
        PyTuple_SET_ITEM(values, a, given[a]);
    }
    result = PyObject_CallFunctionObjArgs(PyTuple_GET_ITEM(self, 1), values, given[inputs], NULL);
    Py_DECREF(values);
    return result;
}

/* The functions' table, and the entries of each. */
#define FUNCTION(name, kernel, pair, count, w, nd, d0, d1, d2) \
    static const function_t name##_f = {kernel, pair, count, w, nd, {d0, d1, d2}}; \
    static PyObject *py_##name(PyObject *self, PyObject *const *args, Py_ssize_t n) { \
        (void)self; return call(&name##_f, args, n); \
    } \
    static PyObject *py_##name##_fast(PyObject *self, PyObject *const *args, Py_ssize_t n) { \
        (void)self; return fast(&name##_f, args, n); \
    } \
    static PyObject *py_##name##_bound(PyObject *self, PyObject *const *args, size_t n, \
                                       PyObject *kwnames) { \
        return bound(&name##_f, self, args, n, kwnames); \
    } \
    static PyMethodDef name##_bound_def = { \
        #name, (PyCFunction)(void (*)(void))py_##name##_bound, \
        METH_FASTCALL | METH_KEYWORDS, \
        "The Python method " #name " of armdyn.Dynamics, called in C when its fast entry " \
        "takes the arguments (see help(armdyn.Dynamics." #name "))"};
#if !defined(ARMDYN_DERIVATIVES) && !defined(ARMDYN_REGRESSOR) && !defined(ARMDYN_ENERGY)
FUNCTION(M, M_k, M_k2, 1, DOF * DOF, 2, DOF, DOF, 0)
FUNCTION(g, g_k, g_k2, 1, DOF, 1, DOF, 0, 0)
FUNCTION(C, C_k, C_k2, 2, DOF * DOF, 2, DOF, DOF, 0)
FUNCTION(tau, tau_k, TAU_PAIR, 3, DOF, 1, DOF, 0, 0)
FUNCTION(ddq, armdyn_ddq, NULL, 3, DOF, 1, DOF, 0, 0)
#elif defined(ARMDYN_REGRESSOR)
FUNCTION(Y, Y_k, Y_k2, 3, DOF * ARMDYN_REGRESSOR, 2, DOF, ARMDYN_REGRESSOR, 0)
#elif defined(ARMDYN_ENERGY)
FUNCTION(T, T_k, T_k2, 2, 10 * DOF, 1, 10 * DOF, 0, 0)
FUNCTION(V, V_k, V_k2, 1, 10 * DOF, 1, 10 * DOF, 0, 0)
#else
FUNCTION(tau_derivatives, armdyn_tau_derivatives, armdyn_tau_derivatives_x2, 3, 3 * DOF * DOF, 3, 3, DOF, DOF)
FUNCTION(ddq_derivatives, armdyn_ddq_derivatives, NULL, 3, 3 * DOF * DOF, 3, 3, DOF, DOF)
FUNCTION(g_derivative, armdyn_g_derivative, armdyn_g_derivative_x2, 1, DOF * DOF, 2, DOF, DOF, 0)
FUNCTION(Minv, armdyn_Minv, NULL, 1, DOF * DOF, 2, DOF, DOF, 0)
#endif
#if defined(ARMDYN_FREE_FLYER) && !ARMDYN_NPARAM
/* A free flyer's entries (armdyn.compiled.floating): the model is its virtual chain (six
   joints at the base, then the robot's; DOF = nv = n + 6), and these take the free flyer's
   own state, q = [x, y, z, qx, qy, qz, qw, joints] (NQ = n + 7 entries) and v, a, tau of nv,
   mapping it in C as FloatingDynamics does in Python: the virtual joints at 0, gravity in
   the base frame g_B = R^T g, and the base's velocity product and gravity c(v) + [g_B; 0]
   moved into the base's acceleration. One state of exact, aligned, C-contiguous float64
   ndarrays of shape (NQ,) / (DOF,), every entry finite, the quaternion of unit length
   (within the tolerance bound with the entry), no `out`; any other call is the Python
   method's (bound below), which takes batches and says what is wrong. */
enum { NQ = DOF + 1 };
static const int ff_inputs[] = {1, 1, 2, 2, 3, 3};

/* A vector argument fit for the free flyer's entries (all finite), or NULL. */
static const double *ff_vector(PyObject *object, npy_intp size) {
    if (!PyArray_CheckExact(object)) return NULL;
    PyArrayObject *a = (PyArrayObject *)object;
    if (PyArray_TYPE(a) != NPY_DOUBLE || !PyArray_ISNOTSWAPPED(a)
        || !PyArray_CHKFLAGS(a, NPY_ARRAY_C_CONTIGUOUS | NPY_ARRAY_ALIGNED)
        || PyArray_NDIM(a) != 1 || PyArray_DIMS(a)[0] != size) return NULL;
    const double *data = PyArray_DATA(a);
    for (npy_intp i = 0; i < size; ++i) if (!isfinite(data[i])) return NULL;
    return data;
}

/* The state map and ff_compute: the text the C export shares (templates/free_flyer.c,
   written beside this file as armdyn_free_flyer.h), on this module's kernels. */
#define FF_NV DOF
#define FF_KERNEL_M armdyn_M
#define FF_KERNEL_C armdyn_C
#define FF_KERNEL_TAU armdyn_tau
#define FF_KERNEL_DDQ armdyn_ddq
#include "armdyn_free_flyer.h"

/* The entry of `kind`, bound with self = (method, g_x, g_y, g_z, tol): the result of one
   state computed here, else the Python method's. */
static PyObject *ff_entry(int kind, PyObject *self, PyObject *const *args, size_t nargsf,
                          PyObject *kwnames) {
    PyObject *method = PyTuple_GET_ITEM(self, 0);
    const int inputs = ff_inputs[kind];
    if (kwnames || PyVectorcall_NARGS(nargsf) != inputs)
        return PyObject_Vectorcall(method, args, nargsf, kwnames);
    const double *q = ff_vector(args[0], NQ);
    const double *x1 = q && inputs > 1 ? ff_vector(args[1], DOF) : NULL;
    const double *x2 = x1 && inputs > 2 ? ff_vector(args[2], DOF) : NULL;
    double g[3], virtual[DOF], gb[3];
    for (int i = 0; i < 3; ++i) g[i] = PyFloat_AS_DOUBLE(PyTuple_GET_ITEM(self, 1 + i));
    double tol = PyFloat_AS_DOUBLE(PyTuple_GET_ITEM(self, 4));
    if (!q || (inputs > 1 && !x1) || (inputs > 2 && !x2)
        || ff_configuration(q, g, tol, virtual, gb))
        return PyObject_Vectorcall(method, args, nargsf, kwnames);
    npy_intp dims[2] = {DOF, DOF};
    PyObject *out = PyArray_SimpleNew(kind == FF_M || kind == FF_C ? 2 : 1, dims, NPY_DOUBLE);
    if (!out) return NULL;
    double *scratch = NULL;  /* C's M */
    if (kind == FF_C && !(scratch = PyMem_Malloc(sizeof(double) * DOF * DOF))) {
        Py_DECREF(out);
        return PyErr_NoMemory();
    }
    int status = ff_compute(kind, virtual, gb, x1, x2, scratch,
                            PyArray_DATA((PyArrayObject *)out));
    PyMem_Free(scratch);
    if (status == 0) return out;
    Py_DECREF(out);
    return PyObject_Vectorcall(method, args, nargsf, kwnames);
}

#define FF_ENTRY(name, kind) \
    static PyObject *py_ff_##name(PyObject *self, PyObject *const *args, size_t n, \
                                  PyObject *kwnames) { \
        return ff_entry(kind, self, args, n, kwnames); \
    } \
    static PyMethodDef ff_##name##_def = { \
        #name, (PyCFunction)(void (*)(void))py_ff_##name, METH_FASTCALL | METH_KEYWORDS, \
        "The Python method " #name " of armdyn.FloatingDynamics, with one state of a free " \
        "flyer computed in C (see help(armdyn.FloatingDynamics." #name "))"};
FF_ENTRY(M, FF_M)
FF_ENTRY(g, FF_G)
FF_ENTRY(nle, FF_NLE)
FF_ENTRY(C, FF_C)
FF_ENTRY(tau, FF_TAU)
FF_ENTRY(ddq, FF_DDQ)

/* bind_free_flyer(name, method, gravity, tol): the free flyer's function `name` (M, g, nle,
   C, tau, ddq) as a C callable falling back on `method`; gravity: the world's (3 floats). */
static PyObject *py_bind_free_flyer(PyObject *self, PyObject *args) {
    (void)self;
    const char *name;
    PyObject *method;
    double gx, gy, gz, tol;
    if (!PyArg_ParseTuple(args, "sO(ddd)d", &name, &method, &gx, &gy, &gz, &tol)) return NULL;
    PyMethodDef *def = !strcmp(name, "M") ? &ff_M_def : !strcmp(name, "g") ? &ff_g_def
                     : !strcmp(name, "nle") ? &ff_nle_def : !strcmp(name, "C") ? &ff_C_def
                     : !strcmp(name, "tau") ? &ff_tau_def : !strcmp(name, "ddq") ? &ff_ddq_def
                     : NULL;
    if (!def) Py_RETURN_NONE;
    PyObject *bound_self = Py_BuildValue("(Odddd)", method, gx, gy, gz, tol);
    if (!bound_self) return NULL;
    PyObject *function = PyCFunction_NewEx(def, bound_self, NULL);
    Py_DECREF(bound_self);
    return function;
}
#endif

/* set_threads(count, always=False): threads for batches; `always` wakes them for every batch
   of PARALLEL_MIN states whatever the load and the work (no check of free cores, no back-off:
   for tests that must see them work). */
/* bind(name, method, checked): the function `name` as a C callable (see bound above); None
   for a name without one. */
static PyObject *py_bind(PyObject *self, PyObject *args) {
    (void)self;
    const char *name;
    PyObject *method, *checked;
    if (!PyArg_ParseTuple(args, "sOO", &name, &method, &checked)) return NULL;
    PyMethodDef *def = NULL;
#if !defined(ARMDYN_DERIVATIVES) && !defined(ARMDYN_REGRESSOR) && !defined(ARMDYN_ENERGY)
    if (!strcmp(name, "M")) def = &M_bound_def;
    else if (!strcmp(name, "g")) def = &g_bound_def;
    else if (!strcmp(name, "C")) def = &C_bound_def;
    else if (!strcmp(name, "tau")) def = &tau_bound_def;
    else if (!strcmp(name, "ddq")) def = &ddq_bound_def;
#elif defined(ARMDYN_REGRESSOR)
    if (!strcmp(name, "Y")) def = &Y_bound_def;
#elif defined(ARMDYN_ENERGY)
    if (!strcmp(name, "T")) def = &T_bound_def;
    else if (!strcmp(name, "V")) def = &V_bound_def;
#else
    if (!strcmp(name, "g_derivative")) def = &g_derivative_bound_def;
    else if (!strcmp(name, "Minv")) def = &Minv_bound_def;
    else if (!strcmp(name, "tau_derivatives")) def = &tau_derivatives_bound_def;
    else if (!strcmp(name, "ddq_derivatives")) def = &ddq_derivatives_bound_def;
#endif
    if (!def || NPARAM) Py_RETURN_NONE;
    PyObject *pair = PyTuple_Pack(2, method, checked);
    if (!pair) return NULL;
    PyObject *function = PyCFunction_NewEx(def, pair, NULL);
    Py_DECREF(pair);
    return function;
}

static PyObject *py_set_threads(PyObject *self, PyObject *args) {
    (void)self;
    long value;
    int force = 0;
    if (!PyArg_ParseTuple(args, "l|p", &value, &force)) return NULL;
    threads = value < 1 ? 1 : value > MAX_THREADS ? MAX_THREADS : (int)value;
    pthread_mutex_lock(&pool.lock);
    always = force;
    pool.quiet_until = 0;
    pthread_mutex_unlock(&pool.lock);
    Py_RETURN_NONE;
}

static PyObject *py_pool_stats(PyObject *self, PyObject *unused) {
    (void)self; (void)unused;
    pthread_mutex_lock(&pool.lock);
    PyObject *stats = Py_BuildValue("{sLsLsLsi}", "pooled", pool.pooled, "alone", pool.alone,
                                    "waited", pool.waits, "workers", pool.workers);
    pthread_mutex_unlock(&pool.lock);
    return stats;
}

#define FAST(name, doc) {#name, (PyCFunction)(void (*)(void))py_##name, METH_FASTCALL, doc}, \
    {#name "_fast", (PyCFunction)(void (*)(void))py_##name##_fast, METH_FASTCALL, \
     doc " as the Python method's single call: the result, or None (take the checked path)"}
static PyMethodDef methods[] = {
#if !defined(ARMDYN_DERIVATIVES) && !defined(ARMDYN_REGRESSOR) && !defined(ARMDYN_ENERGY)
    FAST(M, "M(q, out)"), FAST(g, "g(q, out)"), FAST(C, "C(q, dq, out)"),
    FAST(tau, "tau(q, dq, ddq, out)"), FAST(ddq, "ddq(q, dq, tau, out)"),
#elif defined(ARMDYN_REGRESSOR)
    FAST(Y, "Y(q, dq, ddq, out)"),
#elif defined(ARMDYN_ENERGY)
    FAST(T, "T(q, dq, out)"), FAST(V, "V(q, out)"),
#else
    FAST(tau_derivatives, "tau_derivatives(q, dq, ddq, out)"),
    FAST(ddq_derivatives, "ddq_derivatives(q, dq, tau, out)"),
    FAST(g_derivative, "g_derivative(q, out)"), FAST(Minv, "Minv(q, out)"),
#endif
#if defined(ARMDYN_FREE_FLYER) && !ARMDYN_NPARAM
    {"bind_free_flyer", py_bind_free_flyer, METH_VARARGS,
     "bind_free_flyer(name, method, gravity, tol): a free flyer's function as a C callable "
     "taking its own state (q of nv + 1), falling back on method"},
#endif
    {"bind", py_bind, METH_VARARGS,
     "bind(name, method, checked): the function as a C callable falling back on method "
     "(other call forms) or checked(inputs, out) (refused arguments); or None"},
    {"set_threads", py_set_threads, METH_VARARGS,
     "set_threads(count, always=False): threads for batches (always: whatever the load)"},
    {"pool_stats", py_pool_stats, METH_NOARGS,
     "batches worth the pool since loading: run over the pool, run alone "
     "(cores busy, backing off, or the pool taken), that waited long for a worker; workers"},
    {NULL, NULL, 0, NULL}};
static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, ARMDYN_MODULE_NAME, NULL, -1, methods};
PyMODINIT_FUNC ARMDYN_MODULE_INIT(void) {
    import_array();
    pthread_atfork(pool_prepare, pool_parent, pool_child);
    return PyModule_Create(&module);
}
