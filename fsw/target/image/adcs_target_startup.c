/**
 * @file adcs_target_startup.c
 * @brief Reset and fault handling of the PIL image (Cortex-M4F on QEMU mps2-an386, Cortex-M3 on mps2-an385), the
 * project's own.
 *
 * Reset: enable the FPU on the M4F (before any floating-point instruction; the M3 has none and its images are
 * soft-float), copy .data from its load address, zero
 * .bss, paint the unused stack with a pattern (worst stack use = painted words overwritten), call main().
 * Faults exit the emulator through semihosting with a distinct status so the bridge reports them.
 */
#include <stdint.h>

#include "adcs_target.h"

/* Symbols of mps2.ld. */
extern uint32_t __data_start[], __data_end[], __data_load[], __bss_start[], __bss_end[];
extern uint32_t __stack_bottom[], __stack_top[];

int main(void);
void adcs_reset_handler(void);
void adcs_fault_handler(void);
void adcs_default_handler(void);

#define ADCS_SCB_CPACR (*(volatile uint32_t *)0xE000ED88UL) /* coprocessor access control */

void adcs_reset_handler(void)
{
#if defined(__ARM_FP)
    /* Hard-float build (M4F): CP10 and CP11 (the FPv4-SP unit) full access. Nothing before this line may touch
     * s0..s31. A soft-float build never touches the FPU, so the M3 (no coprocessors) skips this. */
    ADCS_SCB_CPACR |= (0xFUL << 20);
    __asm__ volatile("dsb\n\tisb" ::: "memory");
#endif

    const uint32_t *src = __data_load;
    for (uint32_t *dst = __data_start; dst < __data_end; ++dst) { *dst = *src++; }
    for (uint32_t *dst = __bss_start; dst < __bss_end; ++dst) { *dst = 0U; }

    /* Paint from the bottom of the stack up to 64 bytes below the current stack pointer. */
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    for (uint32_t *p = __stack_bottom; (uintptr_t)p < (uintptr_t)(sp - 64U); ++p) { *p = ADCS_STACK_PAINT; }

    adcs_semihost_exit(main());
    for (;;) { }
}

/* Deepest use (bytes below the top) seen so far; the per-step paint overwrites older marks inside its window,
 * so the whole-image figure keeps them here. */
static uint32_t adcs_stack_high_water;
static int adcs_step_painted;

static uint32_t adcs_stack_scan(void)
{
    const uint32_t *p = __stack_bottom;
    while (p < __stack_top && *p == ADCS_STACK_PAINT) { ++p; }
    return (uint32_t)((uintptr_t)__stack_top - (uintptr_t)p);
}

uint32_t adcs_target_stack_used(void)
{
    const uint32_t now = adcs_stack_scan();
    return (now > adcs_stack_high_water) ? now : adcs_stack_high_water;
}

uint32_t adcs_target_step_stack_paint(void)
{
    uint32_t sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    if (!adcs_step_painted) {
        adcs_stack_high_water = adcs_stack_scan(); /* initialisation (table loading) before the first step */
        adcs_step_painted = 1;
    }
    /* Our own frame is within the 64 bytes below sp; the caller's stack pointer is above them. */
    uint32_t *lo = (uint32_t *)(uintptr_t)(sp - ADCS_STEP_STACK_WINDOW);
    if ((uintptr_t)lo < (uintptr_t)__stack_bottom) { lo = __stack_bottom; }
    for (uint32_t *p = lo; (uintptr_t)p < (uintptr_t)(sp - 64U); ++p) { *p = ADCS_STACK_PAINT; }
    return sp;
}

uint32_t adcs_target_step_stack_used(uint32_t sp)
{
    const uint32_t *p = (const uint32_t *)(uintptr_t)(sp - ADCS_STEP_STACK_WINDOW);
    if ((uintptr_t)p < (uintptr_t)__stack_bottom) { p = __stack_bottom; }
    while ((uintptr_t)p < (uintptr_t)(sp - 64U) && *p == ADCS_STACK_PAINT) { ++p; }
    const uint32_t deepest = (uint32_t)((uintptr_t)__stack_top - (uintptr_t)p);
    if (deepest > adcs_stack_high_water) { adcs_stack_high_water = deepest; }
    return (uint32_t)(sp - (uintptr_t)p);
}

uint32_t adcs_target_stack_size(void)
{
    return (uint32_t)((uintptr_t)__stack_top - (uintptr_t)__stack_bottom);
}

void adcs_fault_handler(void)
{
    adcs_semihost_exit(ADCS_TARGET_EXIT_FAULT);
    for (;;) { }
}

void adcs_default_handler(void)
{
    adcs_semihost_exit(ADCS_TARGET_EXIT_UNEXPECTED_IRQ);
    for (;;) { }
}

/* Vector table: initial SP, reset, then the system exceptions (NMI .. SysTick). No device interrupts are
 * enabled, so the table stops at SysTick (16 words). */
typedef void (*adcs_vector_t)(void);
__attribute__((section(".vectors"), used)) static const adcs_vector_t adcs_vectors[16] = {
    (adcs_vector_t)(uintptr_t)__stack_top, /* 0: initial main stack pointer */
    adcs_reset_handler,                    /* 1: reset */
    adcs_fault_handler,                    /* 2: NMI */
    adcs_fault_handler,                    /* 3: HardFault */
    adcs_fault_handler,                    /* 4: MemManage */
    adcs_fault_handler,                    /* 5: BusFault */
    adcs_fault_handler,                    /* 6: UsageFault */
    0, 0, 0, 0,                            /* 7-10: reserved */
    adcs_default_handler,                  /* 11: SVCall */
    adcs_default_handler,                  /* 12: DebugMonitor */
    0,                                     /* 13: reserved */
    adcs_default_handler,                  /* 14: PendSV */
    adcs_default_handler,                  /* 15: SysTick (its interrupt is never enabled) */
};
