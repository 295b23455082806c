
void ${p}regressor(const double q[${n}], const double dq[${n}], const double ddq[${n}],
                  double Y[${ny}]) {
    ${k}regressor_Y(q, dq, ddq, Y);
}
void ${p}kinetic_energy_regressor(const double q[${n}], const double dq[${n}], double y_T[${w}]) {
    double all[2 * ${w}];
    ${k}energy_Y(q, dq, dq, all);
    for (int i = 0; i < ${w}; ++i) y_T[i] = all[i];
}
void ${p}potential_energy_regressor(const double q[${n}], double y_V[${w}]) {
    double all[2 * ${w}];
    ${k}energy_Y(q, q, q, all);
    for (int i = 0; i < ${w}; ++i) y_V[i] = all[${w} + i];
}
