/**
 * @file fix_bench_rt.c
 * @brief Minimal run time of the microbenchmark: vector table, FPU access (M4F), .data/.bss set-up, semihosting
 *        output/exit.
 */
#include <stdint.h>

extern uint32_t __data_start, __data_end, __data_load, __bss_start, __bss_end, __stack_top;
uint64_t fix_bench_main(void);
void fix_bench_reset(void);

static int32_t semihost(uint32_t op, const void *args)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = args;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return (int32_t)r0;
}

static void put_hex(uint64_t v)
{
    static char buf[32] = "checksum 0000000000000000\n";
    for (int i = 0; i < 16; ++i) {
        buf[9 + 15 - i] = "0123456789abcdef"[(v >> (4 * i)) & 0xFu];
    }
    (void)semihost(0x04u, buf); /* SYS_WRITE0 */
}

void fix_bench_reset(void)
{
#if defined(__ARM_FP)
    /* Cortex-M4F: full access to CP10/CP11 (the FPU) before the first floating-point instruction */
    *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif
    uint32_t *s = &__data_load;
    for (uint32_t *d = &__data_start; d < &__data_end; ++d) { *d = *s++; }
    for (uint32_t *d = &__bss_start; d < &__bss_end; ++d) { *d = 0u; }
    put_hex(fix_bench_main());
    const uint32_t args[2] = {0x20026u, 0u}; /* ADP_Stopped_ApplicationExit, status 0 */
    (void)semihost(0x20u, args);             /* SYS_EXIT_EXTENDED */
    for (;;) { }
}

__attribute__((section(".vectors"), used)) static const void *const vectors[2] = {&__stack_top, (void *)fix_bench_reset};
