#if defined(__GNUC__) && !defined(__clang__)
#define ARMDYN_VECTORISED __attribute__((optimize("O2", "tree-vectorize")))
#else
#define ARMDYN_VECTORISED
#endif
