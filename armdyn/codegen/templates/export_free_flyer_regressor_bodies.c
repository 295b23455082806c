
/* Y: the virtual chain's regressor at a - c(v) - [g_B; 0], without the columns of its five
   massless virtual bodies (armdyn.compiled.floating_regressors). */
int ${p}regressor(const double q[${nq}], const double v[${nv}], const double a[${nv}], double Y[${ny}]) {
    double qv[${nv}], gb[3], shift[6], shifted[${nv}], full[${nv} * ${wv}];
    if (ff_configuration(q, ${p}gravity_world, ${P}QUATERNION_TOL, qv, gb)) return 2;
    ff_shift(v, gb, shift);
    for (int k = 0; k < ${nv}; ++k) shifted[k] = a[k] - (k < 6 ? shift[k] : 0);
    ${k}regressor_Y(qv, v, shifted, full);
    for (int i = 0; i < ${nv}; ++i)
        for (int j = 0; j < ${w}; ++j) Y[i * ${w} + j] = full[i * ${wv} + 50 + j];
    return 0;
}
