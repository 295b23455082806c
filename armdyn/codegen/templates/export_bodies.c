
void ${p}M(const double q[${n}], ${pp}double M[${nn}]) { ${prepare}${k}M(q, q, q, ${e}M); }
void ${p}C(const double q[${n}], const double dq[${n}], ${pp}double C[${nn}]) { ${prepare}${k}C(q, dq, q, ${e}C); }
void ${p}g(const double q[${n}], ${pp}double g[${n}]) { ${prepare}${k}g(q, q, q, ${e}g); }
void ${p}tau(const double q[${n}], const double dq[${n}], const double ddq[${n}], ${pp}double tau[${n}]) {
    ${prepare}${k}tau(q, dq, ddq, ${e}tau);
}
int ${p}ddq(const double q[${n}], const double dq[${n}], const double tau[${n}], ${pp}double ddq[${n}]) {
    ${prepare}return ${k}ddq(q, dq, tau, ${e}ddq);
}
