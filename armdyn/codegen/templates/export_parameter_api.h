
/* The parameters p every function takes, in order, with their nominal values. */
extern const char *const ${p}parameter_names[${k}];
extern const double ${p}parameter_nominal[${k}];
