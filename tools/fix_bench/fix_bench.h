/**
 * @file fix_bench.h
 * @brief Shared declarations of the microbenchmark (tools/fix_bench/run).
 */
#ifndef FIX_BENCH_H
#define FIX_BENCH_H

#include <stdint.h>

#define FIX_BENCH_K 32 /* calls of each kernel */

/** Phase boundary: tools/fix_bench/run counts the instructions between two calls. */
void fix_bench_mark(int32_t phase);
/** The kernels (fix_bench_kernels.c), phases phase0 (empty call), phase0 + 1 and + 2 (F P F^T in the build's scalar,
 *  in q31), phase0 + 3 and + 4 (F S, the same); returns a checksum of the results. */
uint64_t fix_bench_kernels(int32_t phase0);
/** After fix_bench_kernels: the largest error of each kernel's F P F^T in that run against double, (absolute
 *  [variance units], relative to sqrt(P_ii P_jj)): err[0] F P F^T in the build's scalar, err[1] in q31, err[2] F S in
 *  the build's scalar, err[3] in q31; the q31 kernels' saturations in *sat (host). */
void fix_bench_kernel_errors(double err[4][2], int32_t *sat);

#endif /* FIX_BENCH_H */
