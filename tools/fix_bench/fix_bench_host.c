/**
 * @file fix_bench_host.c
 * @brief Host build of the microbenchmark: the same phases, the checksum printed for comparison with the target.
 */
#include <inttypes.h>
#include <stdio.h>

uint64_t fix_bench_main(void);

int main(void)
{
    printf("checksum %016" PRIx64 "\n", fix_bench_main());
    return 0;
}
