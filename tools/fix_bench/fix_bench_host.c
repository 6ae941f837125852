/**
 * @file fix_bench_host.c
 * @brief Host build of the microbenchmark: the same phases, the checksum printed for comparison with the target.
 */
#include <inttypes.h>
#include <stdio.h>

#include "fix_bench.h"

uint64_t fix_bench_main(void);

int main(void)
{
    printf("checksum %016" PRIx64 "\n", fix_bench_main()); /* runs the kernels: their errors below */
    double err[FIX_BENCH_ERR_ROWS][2];
    int32_t sat = 0;
    fix_bench_kernel_errors(err, &sat);
    for (int m = 0; m < FIX_BENCH_ERR_ROWS; ++m) {
        printf("kernel %d error %.3e relative %.3e\n", m, err[m][0], err[m][1]);
    }
    printf("q31 saturations %d\n", (int)sat);
    return 0;
}
