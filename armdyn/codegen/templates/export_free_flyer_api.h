/* A free flyer, Pinocchio's conventions (JointModelFreeFlyer):
   q = [x, y, z, qx, qy, qz, qw, joints] (${nq} = n + 7 entries: the base's position in the
   world in m, its orientation as a unit quaternion, then the joints in rad or m);
   v = [vx, vy, vz, wx, wy, wz, dq] (${nv} = n + 6: the base's linear and angular velocity in
   the base frame, then the joints'), a the same for accelerations (the time derivative of v);
   tau = [force, moment on the base in the base frame, joint torques]. Matrices ${nv} x ${nv},
   the base's rows and columns first. Each function returns 0, or 2 when the quaternion's
   norm is further than ${P}QUATERNION_TOL from 1 (nothing written: it is never normalised). */
/* M(q): mass matrix. */
int ${p}M(const double q[${nq}], double M[${nvnv}]);
/* C(q, v): Coriolis matrix, Christoffel-consistent (Pinocchio's computeCoriolisMatrix). */
int ${p}C(const double q[${nq}], const double v[${nv}], double C[${nvnv}]);
/* g(q): generalised gravity (the base's first: the wrench that holds the robot up). */
int ${p}g(const double q[${nq}], double g[${nv}]);
/* nle(q, v) = C(q, v) v + g(q) (Pinocchio's nonLinearEffects). */
int ${p}nle(const double q[${nq}], const double v[${nv}], double nle[${nv}]);
/* tau = M(q) a + C(q, v) v + g(q): inverse dynamics (Pinocchio's rnea). */
int ${p}tau(const double q[${nq}], const double v[${nv}], const double a[${nv}], double tau[${nv}]);
/* a = M(q)^-1 (tau - C(q, v) v - g(q)): forward dynamics (Pinocchio's aba). Also returns 1
   when M is not positive definite (no result written). */
int ${p}ddq(const double q[${nq}], const double v[${nv}], const double tau[${nv}], double a[${nv}]);

/* The joints (q[7 + i], v[6 + i]), with their URDF limits: position (rad or m; -INFINITY and
   INFINITY for continuous joints), velocity (rad/s or m/s) and effort (N m or N), INFINITY
   where the URDF gives none. */
extern const char *const ${p}joint_names[${n}];
extern const double ${p}position_lower[${n}], ${p}position_upper[${n}];
extern const double ${p}velocity_limit[${n}], ${p}effort_limit[${n}];
