
/* Derivatives of inverse dynamics: dtau/dq, dtau/ddq and dtau/dddq = M(q). */
void ${p}tau_derivatives(const double q[${n}], const double dq[${n}], const double ddq[${n}],
                        ${pp}double dtau_dq[${nn}], double dtau_ddq[${nn}], double M[${nn}]);
/* Derivatives of forward dynamics at ddq = ddq(q, dq, tau): dddq/dq = -M^-1 dtau/dq,
   dddq/ddq = -M^-1 dtau/ddq and dddq/dtau = M^-1. Returns 0, or 1 when M is not positive
   definite (no result written). */
int ${p}ddq_derivatives(const double q[${n}], const double dq[${n}], const double tau[${n}],
                       ${pp}double dddq_dq[${nn}], double dddq_ddq[${nn}], double Minv[${nn}]);
/* dg/dq: derivative of generalised gravity. */
void ${p}g_derivative(const double q[${n}], ${pp}double dg_dq[${nn}]);
/* M(q)^-1. Returns 0, or 1 when M is not positive definite (no result written). */
int ${p}Minv(const double q[${n}], ${pp}double Minv[${nn}]);
