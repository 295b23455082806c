${storage}void ${prefix}tau(const double *q, const double *dq, const double *ddq, ${p_decl}double *out) {
    enum { n = ${n} };
    double m[n * n], c[n * n], g[n];
    ${prefix}M(q, dq, ddq, ${p_pass}m);
    ${prefix}C(q, dq, ddq, ${p_pass}c);
    ${prefix}g(q, dq, ddq, ${p_pass}g);
    for (int i = 0; i < n; ++i) {
        double s = g[i];
        for (int j = 0; j < n; ++j) s += m[i * n + j] * ddq[j] + c[i * n + j] * dq[j];
        out[i] = s;
    }
}
