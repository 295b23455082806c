typedef double armdyn_v2 __attribute__((vector_size(16)));
static inline armdyn_v2 armdyn_v2_of_scalar(double x) { return (armdyn_v2){x, x}; }
static inline armdyn_v2 armdyn_v2_of_vector(armdyn_v2 x) { return x; }
#define armdyn_v2_of(x) _Generic((x), armdyn_v2: armdyn_v2_of_vector, \
                                 default: armdyn_v2_of_scalar)(x)
static inline armdyn_v2 armdyn_v2_cos_(armdyn_v2 x) { return (armdyn_v2){cos(x[0]), cos(x[1])}; }
static inline armdyn_v2 armdyn_v2_sin_(armdyn_v2 x) { return (armdyn_v2){sin(x[0]), sin(x[1])}; }
static inline armdyn_v2 armdyn_v2_pow_(armdyn_v2 x, double y) {
    return (armdyn_v2){pow(x[0], y), pow(x[1], y)};
}
#define armdyn_v2_pow(x, y) armdyn_v2_pow_(armdyn_v2_of(x), (y))
static inline armdyn_v2 armdyn_v2_tan_(armdyn_v2 x) { return (armdyn_v2){tan(x[0]), tan(x[1])}; }
#define armdyn_v2_tan(x) armdyn_v2_tan_(armdyn_v2_of(x))
static inline armdyn_v2 armdyn_v2_sign_(armdyn_v2 x) {
    return (armdyn_v2){(x[0] > 0.0) - (x[0] < 0.0), (x[1] > 0.0) - (x[1] < 0.0)};
}
#define armdyn_v2_sign(x) armdyn_v2_sign_(armdyn_v2_of(x))
#define armdyn_v2_cos(x) armdyn_v2_cos_(armdyn_v2_of(x))
#define armdyn_v2_sin(x) armdyn_v2_sin_(armdyn_v2_of(x))
