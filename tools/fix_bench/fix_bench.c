/**
 * @file fix_bench.c
 * @brief Bare-metal microbenchmark of the fixed-point primitives (adcs_real_fix.c) for QEMU mps2-an385
 *        (Cortex-M3, no FPU). Each phase calls one primitive on the same pseudo-random operands; the driver
 *        (tools/fix_bench/run) counts the instructions executed between the calls of fix_bench_mark() in
 *        QEMU's one-instruction-per-block trace. The XOR of all results is printed (semihosting) so that the
 *        target's results can be compared with the host's.
 */
#include "adcs/adcs_real.h"

#include <stdint.h>

#include "fix_bench.h"

#define BENCH_N 256

void fix_bench_reset(void);
int64_t fix_bench_nop(int64_t a, int64_t b);

static int64_t opa[BENCH_N];
static int64_t opb[BENCH_N];
static uint64_t rng = 0x9E3779B97F4A7C15u;

static uint64_t next_u64(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return rng;
}

/* Log-uniform magnitude from 2^lo to 2^hi LSB, random sign when sgn != 0. */
static int64_t operand(uint32_t lo, uint32_t hi, int sgn)
{
    const uint64_t r = next_u64();
    const uint32_t e = lo + (uint32_t)((r >> 32) % (uint64_t)(hi - lo + 1u));
    const uint64_t m = ((r & 0xFFFFFFFFu) | ((uint64_t)(r >> 40) << 32)) >> (64u - e - 1u);
    const int64_t v = (int64_t)(m | ((uint64_t)1 << e));
    return ((sgn != 0) && ((r & 0x100u) != 0u)) ? -v : v;
}

__attribute__((noinline)) int64_t fix_bench_nop(int64_t a, int64_t b)
{
    __asm__ volatile("" ::: "memory");
    return a ^ b;
}

static void fill(uint32_t alo, uint32_t ahi, uint32_t blo, uint32_t bhi, int sgn)
{
    for (int i = 0; i < BENCH_N; ++i) {
        opa[i] = operand(alo, ahi, sgn);
        opb[i] = operand(blo, bhi, sgn);
    }
}

typedef int64_t (*fn2_t)(int64_t, int64_t);
static int64_t s_sin(int64_t a, int64_t b) { (void)b; return adcs_sin(a); }
static int64_t s_cos(int64_t a, int64_t b) { (void)b; return adcs_cos(a); }
static int64_t s_sqrt(int64_t a, int64_t b) { (void)b; return adcs_sqrt(a); }

static uint64_t run(int32_t phase, fn2_t f)
{
    uint64_t x = 0u;
    fix_bench_mark(phase);
    for (int i = 0; i < BENCH_N; ++i) {
        x ^= (uint64_t)f(opa[i], opb[i]);
    }
    fix_bench_mark(phase + 100);
    return x;
}

uint64_t fix_bench_main(void);
uint64_t fix_bench_main(void)
{
    uint64_t x = 0u;
    /* operands 2^-20 .. 2^12 (Q23.40: 2^20 .. 2^52 LSB), as the step's signals */
    fill(20u, 52u, 20u, 52u, 1);
    x ^= run(1, fix_bench_nop);
    x ^= run(2, adcs_mul);
    x ^= run(3, adcs_div);
    x ^= run(4, adcs_add);
    x ^= run(5, adcs_sub);
    fill(0u, 62u, 0u, 62u, 0);
    x ^= run(6, s_sqrt);
    fill(20u, 43u, 20u, 43u, 1); /* angles up to 8 rad */
    x ^= run(7, s_sin);
    x ^= run(8, s_cos);
    x ^= run(9, adcs_atan2);
    x ^= fix_bench_kernels(10);
    return x;
}
