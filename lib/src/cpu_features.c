#include "cpu_features.h"

int ml_cpu_avx2(void)
{
#if defined(ML_CPU_DISPATCH)
    return __builtin_cpu_supports("avx2") ? 1 : 0;
#else
    return 0;
#endif
}

int ml_cpu_avx2_fma(void)
{
#if defined(ML_CPU_DISPATCH)
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") ? 1 : 0;
#else
    return 0;
#endif
}

int ml_cpu_avx512f(void)
{
#if defined(ML_CPU_DISPATCH)
    return __builtin_cpu_supports("avx512f") ? 1 : 0;
#else
    return 0;
#endif
}

int ml_cpu_avx512_vnni(void)
{
#if defined(ML_CPU_DISPATCH)
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
           __builtin_cpu_supports("avx512vnni") ? 1 : 0;
#else
    return 0;
#endif
}
