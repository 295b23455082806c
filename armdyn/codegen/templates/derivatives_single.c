
${storage}int ${prefix}tau_derivatives(const double *q, const double *dq, const double *ddq, ${p_decl}double *out) {
    ${prefix}d_dtauM(q, dq, ddq, ${p_pass}out);
    return 0;
}

${storage}int ${prefix}g_derivative(const double *q, const double *dq, const double *ddq, ${p_decl}double *out) {
    (void)dq; (void)ddq;
    ${prefix}d_dg(q, q, q, ${p_pass}out);
    return 0;
}

