
static void ${d}split(const double *all, double *a, double *b, double *c) {
    for (int i = 0; i < ${nn}; ++i) {
        a[i] = all[i]; b[i] = all[${nn} + i]; c[i] = all[2 * ${nn} + i];
    }
}
void ${p}tau_derivatives(const double q[${n}], const double dq[${n}], const double ddq[${n}],
                        ${pp}double dtau_dq[${nn}], double dtau_ddq[${nn}], double M[${nn}]) {
    double all[3 * ${nn}];${prepare}
    ${d}tau_derivatives(q, dq, ddq, ${e}all);
    ${d}split(all, dtau_dq, dtau_ddq, M);
}
int ${p}ddq_derivatives(const double q[${n}], const double dq[${n}], const double tau[${n}],
                       ${pp}double dddq_dq[${nn}], double dddq_ddq[${nn}], double Minv[${nn}]) {
    double all[3 * ${nn}];${prepare}
    if (${d}ddq_derivatives(q, dq, tau, ${e}all)) return 1;
    ${d}split(all, dddq_dq, dddq_ddq, Minv);
    return 0;
}
void ${p}g_derivative(const double q[${n}], ${pp}double dg_dq[${nn}]) {${prepare}
    ${d}g_derivative(q, q, q, ${e}dg_dq);
}
int ${p}Minv(const double q[${n}], ${pp}double Minv[${nn}]) {${prepare}
    return ${d}Minv(q, q, q, ${e}Minv);
}
