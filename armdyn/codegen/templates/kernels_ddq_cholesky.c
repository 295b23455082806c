${storage}int ${prefix}ddq(const double *q, const double *dq, const double *tau, ${p_decl}double *out) {
    enum { n = ${n} };
    double m[n * n], rhs[n], zero[n];
    for (int i = 0; i < n; ++i) zero[i] = 0.0;
    ${prefix}M(q, dq, zero, ${p_pass}m);
    ${prefix}tau(q, dq, zero, ${p_pass}rhs);
    for (int i = 0; i < n; ++i) rhs[i] = tau[i] - rhs[i];
    /* In-place Cholesky M = L L^T (lower triangle). */
    for (int j = 0; j < n; ++j) {
        double d = m[j * n + j];
        for (int k = 0; k < j; ++k) d -= m[j * n + k] * m[j * n + k];
        if (!(d > 0.0)) return 1;
        d = sqrt(d);
        m[j * n + j] = d;
        for (int i = j + 1; i < n; ++i) {
            double s = m[i * n + j];
            for (int k = 0; k < j; ++k) s -= m[i * n + k] * m[j * n + k];
            m[i * n + j] = s / d;
        }
    }
    for (int i = 0; i < n; ++i) {          /* L y = rhs */
        double s = rhs[i];
        for (int k = 0; k < i; ++k) s -= m[i * n + k] * rhs[k];
        rhs[i] = s / m[i * n + i];
    }
    for (int i = n - 1; i >= 0; --i) {     /* L^T x = y */
        double s = rhs[i];
        for (int k = i + 1; k < n; ++k) s -= m[k * n + i] * rhs[k];
        rhs[i] = s / m[i * n + i];
    }
    for (int i = 0; i < n; ++i) out[i] = rhs[i];
    return 0;
}
