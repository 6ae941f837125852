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
/** The F P F^T kernels (fix_bench_kernels.c), phases phase0 (empty call), phase0 + 1 (the build's scalar) and
 *  phase0 + 2 (q31); returns the XOR of the results. */
uint64_t fix_bench_kernels(int32_t phase0);
/** Largest error of each kernel against double: absolute [variance units] (err[0] the build's scalar, err[1] q31)
 *  and relative to sqrt(C_ii C_jj) (err[2], err[3]); the q31 kernel's saturations in *sat (host). */
void fix_bench_kernel_errors(double err[4], int32_t *sat);

#endif /* FIX_BENCH_H */
