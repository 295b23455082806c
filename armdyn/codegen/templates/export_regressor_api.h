
/* Y(q, dq, ddq), row-major n x 10n, with Y pi = tau (rigid bodies, the URDF's gravity). */
void ${p}regressor(const double q[${n}], const double dq[${n}], const double ddq[${n}],
                  double Y[${ny}]);
/* y_T(q, dq) with y_T pi = T = dq^T M(q) dq / 2. */
void ${p}kinetic_energy_regressor(const double q[${n}], const double dq[${n}], double y_T[${w}]);
/* y_V(q) with y_V pi = V = -sum m g0^T c (c in the root link's frame). */
void ${p}potential_energy_regressor(const double q[${n}], double y_V[${w}]);
