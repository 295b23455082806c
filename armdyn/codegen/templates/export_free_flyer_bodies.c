
/* The free flyer's functions on the kernels above, which are its virtual chain's (six joints
   at the base, no gravity: armdyn.compiled.floating). */
#define FF_NV ${nv}
#define FF_KERNEL_M ${k}M
#define FF_KERNEL_C ${k}C
#define FF_KERNEL_TAU ${k}tau
#define FF_KERNEL_DDQ ${k}ddq
${free_flyer}
/* The world's gravity, m/s^2 (it enters in the base frame, g_B = R^T g). */
static const double ${p}gravity_world[3] = {${gravity}};

int ${p}M(const double q[${nq}], double M[${nvnv}]) {
    double qv[${nv}], gb[3];
    if (ff_configuration(q, ${p}gravity_world, ${P}QUATERNION_TOL, qv, gb)) return 2;
    return ff_compute(FF_M, qv, gb, 0, 0, 0, M);
}
int ${p}C(const double q[${nq}], const double v[${nv}], double C[${nvnv}]) {
    double qv[${nv}], gb[3], scratch[${nvnv}];
    if (ff_configuration(q, ${p}gravity_world, ${P}QUATERNION_TOL, qv, gb)) return 2;
    return ff_compute(FF_C, qv, gb, v, 0, scratch, C);
}
int ${p}g(const double q[${nq}], double g[${nv}]) {
    double qv[${nv}], gb[3];
    if (ff_configuration(q, ${p}gravity_world, ${P}QUATERNION_TOL, qv, gb)) return 2;
    return ff_compute(FF_G, qv, gb, 0, 0, 0, g);
}
int ${p}nle(const double q[${nq}], const double v[${nv}], double nle[${nv}]) {
    double qv[${nv}], gb[3];
    if (ff_configuration(q, ${p}gravity_world, ${P}QUATERNION_TOL, qv, gb)) return 2;
    return ff_compute(FF_NLE, qv, gb, v, 0, 0, nle);
}
int ${p}tau(const double q[${nq}], const double v[${nv}], const double a[${nv}], double tau[${nv}]) {
    double qv[${nv}], gb[3];
    if (ff_configuration(q, ${p}gravity_world, ${P}QUATERNION_TOL, qv, gb)) return 2;
    return ff_compute(FF_TAU, qv, gb, v, a, 0, tau);
}
int ${p}ddq(const double q[${nq}], const double v[${nv}], const double tau[${nv}], double a[${nv}]) {
    double qv[${nv}], gb[3];
    if (ff_configuration(q, ${p}gravity_world, ${P}QUATERNION_TOL, qv, gb)) return 2;
    return ff_compute(FF_DDQ, qv, gb, v, tau, 0, a);
}
