/**
 * @file fix_bench.h
 * @brief Shared declarations of the microbenchmark (tools/fix_bench/run).
 */
#ifndef FIX_BENCH_H
#define FIX_BENCH_H

#include <stdint.h>

#define FIX_BENCH_K 32        /* calls of each kernel */
#define FIX_BENCH_ERR_ROWS 12 /* error rows: two per kernel */

/** Phase boundary: tools/fix_bench/run counts the instructions between two calls. */
void fix_bench_mark(int32_t phase);
/** The kernels (fix_bench_kernels.c), phases phase0 (empty call), then two phases per kernel, in the build's scalar
 *  and in q31: phase0 + 1, + 2 F P F^T; + 3, + 4 F S; + 5, + 6 the square-root measurement update (Potter); + 7, + 8
 *  the square-root time update (Householder); + 9, + 10 the UD measurement update (Bierman); + 11, + 12 the UD time
 *  update (Thornton); returns a checksum of the results. */
uint64_t fix_bench_kernels(int32_t phase0);
/** After fix_bench_kernels: the largest error of the covariance each kernel gives in that run against the same step
 *  in double, (absolute [variance units], relative to sqrt(P_ii P_jj)), err[2 m] in the build's scalar and
 *  err[2 m + 1] in q31 for kernel m = 0 .. 5 (the order of the phases); the q31 kernels' saturations in *sat (host). */
void fix_bench_kernel_errors(double err[FIX_BENCH_ERR_ROWS][2], int32_t *sat);

#endif /* FIX_BENCH_H */
