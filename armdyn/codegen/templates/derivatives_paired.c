${storage}int ${function}_x2(const double *q, const double *dq, const double *ddq, ${p_decl}double *out) {
    ${prefix}d_${kernel}_x2(q, dq, ddq, ${p_pass}out);
    return 0;
}

${storage}int ${function}(const double *q, const double *dq, const double *ddq, ${p_decl}double *out) {
    double q2[2 * ${n}], dq2[2 * ${n}], ddq2[2 * ${n}], out2[2 * ${width}];
${copy_p}    for (int i = 0; i < ${n}; ++i) {
        q2[i] = q2[${n} + i] = q[i];
        dq2[i] = dq2[${n} + i] = dq[i];
        ddq2[i] = ddq2[${n} + i] = ddq[i];
    }
    ${prefix}d_${kernel}_x2(q2, dq2, ddq2, ${p2_pass}out2);
    for (int k = 0; k < ${width}; ++k) out[k] = out2[k];
    return 0;
}
