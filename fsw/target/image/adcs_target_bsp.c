/**
 * @file adcs_target_bsp.c
 * @brief Semihosting channel and SysTick of the PIL image (QEMU mps2-an386 or mps2-an385, run with
 *        -semihosting-config enable=on,target=native).
 *
 * Semihosting on M profile: BKPT 0xAB with the operation in r0 and a pointer to its argument block in r1;
 * the result comes back in r0. QEMU's ":tt" handles are its own stdin/stdout, which the bridge pipes.
 */
#include <stddef.h>
#include <stdint.h>

#include "adcs_target.h"

#define SYS_OPEN 0x01U
#define SYS_WRITE 0x05U
#define SYS_READ 0x06U
#define SYS_EXIT_EXTENDED 0x20U
#define ADP_STOPPED_APPLICATION_EXIT 0x20026U

static int adcs_chan_in = -1;
static int adcs_chan_out = -1;

static int32_t adcs_semihost(uint32_t op, const void *args)
{
    register uint32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = args;
    __asm__ volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
    return (int32_t)r0;
}

void adcs_semihost_exit(int status)
{
    const uint32_t args[2] = {ADP_STOPPED_APPLICATION_EXIT, (uint32_t)status};
    (void)adcs_semihost(SYS_EXIT_EXTENDED, args);
}

static int adcs_semihost_open_tt(uint32_t mode)
{
    static const char tt[] = ":tt";
    const uint32_t args[3] = {(uint32_t)(uintptr_t)tt, mode, 3U};
    return (int)adcs_semihost(SYS_OPEN, args);
}

int adcs_chan_open(void)
{
    adcs_chan_in = adcs_semihost_open_tt(0U);  /* mode "r": stdin */
    adcs_chan_out = adcs_semihost_open_tt(4U); /* mode "w": stdout */
    return (adcs_chan_in >= 0 && adcs_chan_out >= 0) ? 0 : -1;
}

long adcs_chan_read(uint8_t *buf, size_t n)
{
    const uint32_t args[3] = {(uint32_t)adcs_chan_in, (uint32_t)(uintptr_t)buf, (uint32_t)n};
    const int32_t not_read = adcs_semihost(SYS_READ, args); /* bytes NOT read; n means end of input */
    if (not_read < 0 || (uint32_t)not_read > n) { return -1; }
    return (long)(n - (uint32_t)not_read);
}

int adcs_chan_write(const uint8_t *buf, size_t n)
{
    size_t done = 0U;
    while (done < n) {
        const uint32_t args[3] = {(uint32_t)adcs_chan_out, (uint32_t)(uintptr_t)&buf[done], (uint32_t)(n - done)};
        const int32_t left = adcs_semihost(SYS_WRITE, args); /* bytes NOT written */
        if (left < 0 || (uint32_t)left >= (uint32_t)(n - done)) { return -1; }
        done = n - (size_t)left;
    }
    return 0;
}

#define SYST_CSR (*(volatile uint32_t *)0xE000E010UL)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014UL)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018UL)
#define SYST_MASK 0x00FFFFFFUL

void adcs_systick_start(void)
{
    SYST_CSR = 0U;
    SYST_RVR = SYST_MASK;
    SYST_CVR = 0U;   /* any write clears the counter; it reloads on the next tick */
    SYST_CSR = 0x5U; /* ENABLE | CLKSOURCE = processor clock, TICKINT off */
}

uint32_t adcs_systick_now(void)
{
    return SYST_CVR & SYST_MASK;
}

uint32_t adcs_systick_since(uint32_t t0)
{
    return (t0 - adcs_systick_now()) & SYST_MASK; /* down-counter */
}
