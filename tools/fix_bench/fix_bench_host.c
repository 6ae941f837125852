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
    printf("checksum %016" PRIx64 "\n", fix_bench_main());
    double err[4];
    int32_t sat = 0;
    fix_bench_kernel_errors(err, &sat);
    printf("kernel error %.3e q31 %.3e relative %.3e q31 %.3e sat %d\n", err[0], err[1], err[2], err[3], (int)sat);
    return 0;
}
