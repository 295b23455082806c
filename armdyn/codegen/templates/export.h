${comment}
#ifndef ${guard}
#define ${guard}

${defines}
#ifdef __cplusplus
extern "C" {
#endif

${api}
#ifdef __cplusplus
}
#endif

#endif
