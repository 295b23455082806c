/* A free flyer's state map and functions on its virtual chain's kernels
   (armdyn.compiled.floating): one text, included by the CPython extension (wrapper.c, as the
   header armdyn_free_flyer.h beside it) and pasted into the C export (armdyn.codegen.c_export),
   so that the two compute alike. Plain C99 (and C++): no field, no Python.

   The virtual chain is the robot on six joints at the base (prismatic x, y, z, revolute x,
   y, z; FF_NV = nv = n + 6 coordinates), with no gravity. The free flyer's own state is
   Pinocchio's: q = [x, y, z, qx, qy, qz, qw, joints] (FF_NV + 1 entries), v = [v, w, dq] and
   a, tau of FF_NV, the base's velocity and acceleration in the base frame. Mapped: the
   virtual joints at 0 (their rates are then v), gravity in the base frame g_B = R^T g, and
   the base's velocity product and gravity c(v) + [g_B; 0] moved into the base's
   acceleration; C = C_virtual + M[:, :6] Delta(v).

   The includer defines FF_NV and the virtual chain's kernels FF_KERNEL_M, FF_KERNEL_C,
   FF_KERNEL_TAU (void (q, dq, ddq, out)) and FF_KERNEL_DDQ (int (q, dq, tau, out): 0, or
   nonzero when M is not positive definite). */
enum { FF_M, FF_G, FF_NLE, FF_C, FF_TAU, FF_DDQ };
static const double ff_zero[FF_NV] = {0};

/* The virtual chain's q (qv) and g_B = R^T g (Eigen's rotation of [qx, qy, qz, qw], as
   Pinocchio and armdyn.compiled.floating_state.one_free_flyer_state) of a free flyer's q: 0,
   or 1 when the quaternion's norm is not within `tol` of 1 (it is never normalised). */
static int ff_configuration(const double *q, const double *g, double tol, double *qv,
                            double *gb) {
    const double x = q[3], y = q[4], z = q[5], w = q[6];
    if (!(fabs(sqrt(x * x + y * y + z * z + w * w) - 1) <= tol)) return 1;
    const double tx = 2 * x, ty = 2 * y, tz = 2 * z;
    const double twx = tx * w, twy = ty * w, twz = tz * w, txx = tx * x, txy = ty * x;
    const double txz = tz * x, tyy = ty * y, tyz = tz * y, tzz = tz * z;
    gb[0] = g[0] * (1 - (tyy + tzz)) + g[1] * (txy + twz) + g[2] * (txz - twy);
    gb[1] = g[0] * (txy - twz) + g[1] * (1 - (txx + tzz)) + g[2] * (tyz + twx);
    gb[2] = g[0] * (txz + twy) + g[1] * (tyz - twx) + g[2] * (1 - (txx + tyy));
    for (int i = 0; i < 6; ++i) qv[i] = 0;
    for (int i = 6; i < FF_NV; ++i) qv[i] = q[i + 1];
    return 0;
}

/* c(v) + [g_B; 0]: what the virtual chain's ddq lacks of the free flyer's (v NULL: 0). */
static void ff_shift(const double *v, const double *gb, double *shift) {
    if (!v) v = ff_zero;
    const double vx = v[0], vy = v[1], vz = v[2], wx = v[3], wy = v[4], wz = v[5];
    shift[0] = vy * wz - vz * wy + gb[0];
    shift[1] = vz * wx - vx * wz + gb[1];
    shift[2] = vx * wy - vy * wx + gb[2];
    shift[3] = wy * wz; shift[4] = -wx * wz; shift[5] = wx * wy;
}

/* C = C_virtual + M[:, :6] Delta(v) (armdyn.compiled.floating_state.coriolis_correction):
   Delta = [[w]x, 0; 0, D] with D's columns w x e_x, (-w_z, 0, 0), 0. M: FF_NV * FF_NV
   doubles of scratch. */
static void ff_coriolis(const double *qv, const double *v, double *M, double *out) {
    FF_KERNEL_C(qv, v, v, out);
    FF_KERNEL_M(qv, v, v, M);
    const double wx = v[3], wy = v[4], wz = v[5];
    const double delta[6][6] = {{0, -wz, wy, 0, 0, 0}, {wz, 0, -wx, 0, 0, 0},
                                {-wy, wx, 0, 0, 0, 0}, {0, 0, 0, 0, -wz, 0},
                                {0, 0, 0, wz, 0, 0}, {0, 0, 0, -wy, 0, 0}};
    for (int i = 0; i < FF_NV; ++i)
        for (int j = 0; j < 6; ++j) {
            double sum = 0;
            for (int k = 0; k < 6; ++k) sum += M[i * FF_NV + k] * delta[k][j];
            out[i * FF_NV + j] += sum;
        }
}

/* One free-flyer function `kind` of one mapped state (qv, gb of ff_configuration; x1 = v,
   x2 = a or tau, as the function takes them): 0, or 1 when M is not positive definite (ddq,
   nothing written). `scratch`: FF_NV * FF_NV doubles for C, else unused (may be NULL). */
static int ff_compute(int kind, const double *qv, const double *gb, const double *x1,
                      const double *x2, double *scratch, double *out) {
    double shift[6], a[FF_NV];
    ff_shift(kind == FF_M || kind == FF_G ? 0 : x1, gb, shift);
    switch (kind) {
    case FF_M: FF_KERNEL_M(qv, qv, qv, out); return 0;
    case FF_C: ff_coriolis(qv, x1, scratch, out); return 0;
    case FF_DDQ:
        if (FF_KERNEL_DDQ(qv, x1, x2, out)) return 1;
        for (int k = 0; k < 6; ++k) out[k] += shift[k];
        return 0;
    default:  /* g, nle, tau: the virtual chain's tau at a - c(v) - [g_B; 0] */
        for (int k = 0; k < FF_NV; ++k) a[k] = kind == FF_TAU ? x2[k] : 0;
        for (int k = 0; k < 6; ++k) a[k] -= shift[k];
        FF_KERNEL_TAU(qv, kind == FF_G ? ff_zero : x1, a, out);
        return 0;
    }
}
