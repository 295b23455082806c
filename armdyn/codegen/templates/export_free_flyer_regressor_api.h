
/* Y(q, v, a), row-major ${nv} x ${w}, with Y pi = tau (rigid bodies, the URDF's gravity):
   pi is the base body's ten parameters (the root link's, about its origin, in its frame:
   m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz), then each body's, as
   Pinocchio's computeJointTorqueRegressor of the free-flyer model. Returns 0, or 2 for a
   quaternion not of unit length. Uses ${nv} x ${wv} doubles of stack. */
int ${p}regressor(const double q[${nq}], const double v[${nv}], const double a[${nv}], double Y[${ny}]);
