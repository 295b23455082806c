/* M(q): mass matrix, row-major n x n. */
void ${p}M(const double q[${n}], ${pp}double M[${nn}]);
/* C(q, dq): Christoffel Coriolis matrix, row-major n x n; C(q, dq) dq is the bias. */
void ${p}C(const double q[${n}], const double dq[${n}], ${pp}double C[${nn}]);
/* g(q): generalised gravity. */
void ${p}g(const double q[${n}], ${pp}double g[${n}]);
/* tau = M(q) ddq + C(q, dq) dq + g(q): inverse dynamics. */
void ${p}tau(const double q[${n}], const double dq[${n}], const double ddq[${n}], ${pp}double tau[${n}]);
/* ddq = M(q)^-1 (tau - C(q, dq) dq - g(q)): forward dynamics. Returns 0, or 1 when M is
   not positive definite (no result written). */
int ${p}ddq(const double q[${n}], const double dq[${n}], const double tau[${n}], ${pp}double ddq[${n}]);

/* The joints in coordinate order, with their URDF limits: position (rad or m; -INFINITY and
   INFINITY for continuous joints), velocity (rad/s or m/s) and effort (N m or N), INFINITY
   where the URDF gives none. */
extern const char *const ${p}joint_names[${n}];
extern const double ${p}position_lower[${n}], ${p}position_upper[${n}];
extern const double ${p}velocity_limit[${n}], ${p}effort_limit[${n}];
