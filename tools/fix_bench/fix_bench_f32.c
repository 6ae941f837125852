/**
 * @file fix_bench_f32.c
 * @brief Entry of the binary32 build of the kernel benchmark (Cortex-M4F, Cortex-M3 soft-float and host): the
 *        kernels only (the primitives of fix_bench.c are the fixed-point ones).
 */
#include "fix_bench.h"

uint64_t fix_bench_main(void);
uint64_t fix_bench_main(void) { return fix_bench_kernels(10); }
