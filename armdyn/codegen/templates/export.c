${comment}
#include <math.h>
#include "${name}.h"
#ifdef __cplusplus
#define restrict
#endif

${kernels}${functions}
