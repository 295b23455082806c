enum { ${prefix}dn = ${n} };

/* M = L L^T in place (lower triangle), with 1 / L_jj on the diagonal (so that solving
   multiplies instead of dividing); 0, or 1 when M is not positive definite. */
static int ${prefix}d_cholesky(double *m) {
    const int n = ${prefix}dn;
    for (int j = 0; j < n; ++j) {
        double d = m[j * n + j];
        for (int k = 0; k < j; ++k) d -= m[j * n + k] * m[j * n + k];
        if (!(d > 0.0)) return 1;
        d = 1.0 / sqrt(d);
        m[j * n + j] = d;
        for (int i = j + 1; i < n; ++i) {
            double s = m[i * n + j];
            for (int k = 0; k < j; ++k) s -= m[i * n + k] * m[j * n + k];
            m[i * n + j] = s * d;
        }
    }
    return 0;
}

/* x = (L L^T)^-1 x in place (l from ${prefix}d_cholesky). */
static void ${prefix}d_solve(const double *l, double *x) {
    const int n = ${prefix}dn;
    for (int i = 0; i < n; ++i) {
        double s = x[i];
        for (int k = 0; k < i; ++k) s -= l[i * n + k] * x[k];
        x[i] = s * l[i * n + i];
    }
    for (int i = n - 1; i >= 0; --i) {
        double s = x[i];
        for (int k = i + 1; k < n; ++k) s -= l[k * n + i] * x[k];
        x[i] = s * l[i * n + i];
    }
}

/* M^-1 (row-major) from its Cholesky factor: L Y = I, then L^T X = Y, a row at a time for
   every column at once (independent sums, where a column at a time is one chain of
   dependent operations; each entry is summed in the same order either way). Y is lower
   triangular: Y_ic = 0 for c > i. */
static ${vectorised}void ${prefix}d_inverse(const double *l, double *out) {
    const int n = ${prefix}dn;
    for (int i = 0; i < n; ++i) {
        for (int c = 0; c <= i; ++c) {
            double s = i == c ? 1.0 : 0.0;
            for (int k = c; k < i; ++k) s -= l[i * n + k] * out[k * n + c];
            out[i * n + c] = s * l[i * n + i];
        }
        for (int c = i + 1; c < n; ++c) out[i * n + c] = 0.0;
    }
    for (int i = n - 1; i >= 0; --i)
        for (int c = 0; c < n; ++c) {
            double s = out[i * n + c];
            for (int k = i + 1; k < n; ++k) s -= l[k * n + i] * out[k * n + c];
            out[i * n + c] = s * l[i * n + i];
        }
}

/* out = -M^-1 d for the two blocks of d, a row at a time (n independent sums; each in the
   order of j). */
static ${vectorised}void ${prefix}d_products(const double *minv, const double *d,
                                                double *out) {
    const int n = ${prefix}dn;
    for (int b = 0; b < 2; ++b)
        for (int i = 0; i < n; ++i) {
            double *row = out + b * n * n + i * n, s[${prefix}dn];
            for (int k = 0; k < n; ++k) s[k] = 0.0;
            for (int j = 0; j < n; ++j)
                for (int k = 0; k < n; ++k) s[k] += minv[i * n + j] * d[b * n * n + j * n + k];
            for (int k = 0; k < n; ++k) row[k] = -s[k];
        }
}

${storage}int ${prefix}Minv(const double *q, const double *dq, const double *ddq, ${p_decl}double *out) {
    const int n = ${prefix}dn;
    double mb[${prefix}dn * ${prefix}dn + ${prefix}dn], zero[${prefix}dn];
    (void)dq; (void)ddq;
    for (int i = 0; i < n; ++i) zero[i] = 0.0;
    ${prefix}d_Mb(q, zero, zero, ${p_pass}mb);
    if (${prefix}d_cholesky(mb)) return 1;
    ${prefix}d_inverse(mb, out);
    return 0;
}

${storage}int ${prefix}ddq_derivatives(const double *q, const double *dq, const double *tau, ${p_decl}double *out) {
    const int n = ${prefix}dn;
    double w[${prefix}d_MbD_size], mb[${prefix}dn * ${prefix}dn + ${prefix}dn], ddq[${prefix}dn];
    double d[2 * ${prefix}dn * ${prefix}dn];
    ${prefix}d_MbD_early(q, dq, ${p_pass}w, mb);
    for (int i = 0; i < n; ++i) ddq[i] = tau[i] - mb[n * n + i];
    if (${prefix}d_cholesky(mb)) return 1;
    ${prefix}d_solve(mb, ddq);
    ${prefix}d_MbD_late(ddq, w, d);
    double *minv = out + 2 * n * n;
    ${prefix}d_inverse(mb, minv);
    ${prefix}d_products(minv, d, out);
    return 0;
}
