#include "cpu_features.h"

int ml_cpu_avx2(void)
{
#if defined(ML_CPU_DISPATCH)
    return __builtin_cpu_supports("avx2") ? 1 : 0;
#else
    return 0;
#endif
}
