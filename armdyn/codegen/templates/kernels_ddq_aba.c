${storage}int ${prefix}ddq(const double *q, const double *dq, const double *tau, ${p_decl}double *out) {
    enum { n = ${n} };
    double r[2 * n];
    ${prefix}aba(q, dq, tau, r);
    for (int i = 0; i < n; ++i) {
        if (!(r[n + i] > 0.0)) return 1;
        out[i] = r[i];
    }
    return 0;
}
