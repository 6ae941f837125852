/**
 * @file adcs_target_bsp.c
 * @brief Byte channel, exit and SysTick of the PIL image (QEMU mps2-an386 / mps2-an385 or a board with a CMSDK APB
 *        UART).
 *
 * Two channels for the frames, chosen at build time (docs/pil.md, "Transport"):
 * - ADCS_TARGET_CHAN_UART == 0: semihosting stdin/stdout (QEMU -semihosting-config enable=on,target=native;
 *   BKPT 0xAB with the operation in r0 and a pointer to its argument block in r1, the result in r0; QEMU's
 *   ":tt" handles are its own stdin/stdout, which the bridge pipes).
 * - ADCS_TARGET_CHAN_UART == 1: UART0 of the board, a CMSDK APB UART at 0x40004000 (mps2-an385/an386; QEMU
 *   connects it to its first -serial device), 8N1, polled, no interrupt.
 * ADCS_TARGET_SEMIHOSTING == 0 (a board build) removes every BKPT: adcs_semihost_exit() then parks the core
 * instead of reporting its status to the emulator. Nothing of the channel runs inside the SysTick window.
 */
#include <stddef.h>
#include <stdint.h>

#include "adcs_target.h"

#ifndef ADCS_TARGET_CHAN_UART
#define ADCS_TARGET_CHAN_UART 0
#endif
#ifndef ADCS_TARGET_SEMIHOSTING
#define ADCS_TARGET_SEMIHOSTING 1
#endif
#if (ADCS_TARGET_CHAN_UART == 0) && (ADCS_TARGET_SEMIHOSTING == 0)
#error "the semihosting channel needs ADCS_TARGET_SEMIHOSTING=1"
#endif

static uint32_t adcs_chan_rx_overruns = 0U; /* UART receive overruns (bytes lost) */

uint32_t adcs_chan_overruns(void)
{
    return adcs_chan_rx_overruns;
}

#if ADCS_TARGET_SEMIHOSTING
#define SYS_OPEN 0x01U
#define SYS_WRITE 0x05U
#define SYS_READ 0x06U
#define SYS_EXIT_EXTENDED 0x20U
#define ADP_STOPPED_APPLICATION_EXIT 0x20026U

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

#else
void adcs_semihost_exit(int status)
{
    (void)status; /* no host to tell: park the core (a watchdog or the debugger takes it from here) */
    __asm__ volatile("cpsid i" ::: "memory");
    for (;;) { __asm__ volatile("wfi"); }
}
#endif

#if ADCS_TARGET_CHAN_UART == 0
static int adcs_chan_in = -1;
static int adcs_chan_out = -1;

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

#else
/* CMSDK APB UART (ARM DDI0479C, as QEMU models it: cmsdk-apb-uart): a one-byte buffer each way. */
#define UART0_BASE 0x40004000UL
#define UART_DATA (*(volatile uint32_t *)(UART0_BASE + 0x00UL))
#define UART_STATE (*(volatile uint32_t *)(UART0_BASE + 0x04UL))
#define UART_CTRL (*(volatile uint32_t *)(UART0_BASE + 0x08UL))
#define UART_BAUDDIV (*(volatile uint32_t *)(UART0_BASE + 0x10UL))
#define UART_STATE_TXFULL 0x1UL
#define UART_STATE_RXFULL 0x2UL
#define UART_STATE_RXOVR 0x8UL  /* write 1 to clear */
#define UART_INTCLEAR (*(volatile uint32_t *)(UART0_BASE + 0x0CUL))
#define UART_CTRL_TXEN 0x1UL
#define UART_CTRL_RXEN 0x2UL
#define UART_CTRL_RXINTEN 0x8UL
#define UART_INT_RX 0x2UL
#define UART0_RX_IRQ 0U                                      /* mps2-an385/an386 interrupt map */
#define NVIC_ISER0 (*(volatile uint32_t *)0xE000E100UL)
#define NVIC_ICPR0 (*(volatile uint32_t *)0xE000E280UL)
#ifndef ADCS_TARGET_PCLK_HZ
#define ADCS_TARGET_PCLK_HZ 25000000UL /* [Hz] APB clock of mps2-an385/an386 */
#endif
#ifndef ADCS_TARGET_BAUD
#define ADCS_TARGET_BAUD 115200UL      /* [bit/s] */
#endif
#define UART_TX_SPINS 1000000UL        /* polls of TXFULL before the channel is declared failed (> 40 ms) */

int adcs_chan_open(void)
{
    const uint32_t div = (uint32_t)((ADCS_TARGET_PCLK_HZ + (ADCS_TARGET_BAUD / 2UL)) / ADCS_TARGET_BAUD);
    if (div < 16U) { return -1; } /* the UART's minimum divider */
    UART_CTRL = 0U;
    UART_BAUDDIV = div;
    UART_STATE = UART_STATE_RXOVR;
    /* The receive interrupt only wakes WFI: with PRIMASK set it is never taken (no handler, no vector). */
    __asm__ volatile("cpsid i" ::: "memory");
    UART_CTRL = UART_CTRL_TXEN | UART_CTRL_RXEN | UART_CTRL_RXINTEN;
    NVIC_ISER0 = 1UL << UART0_RX_IRQ;
    return 0;
}

/* Sleep until a byte is in: a polling loop would keep QEMU's CPU thread from serving its serial input. */
static void adcs_uart_wait_rx(void)
{
    while ((UART_STATE & UART_STATE_RXFULL) == 0U) {
        UART_INTCLEAR = UART_INT_RX;
        NVIC_ICPR0 = 1UL << UART0_RX_IRQ;
        if ((UART_STATE & UART_STATE_RXFULL) == 0U) { __asm__ volatile("dsb\n\twfi" ::: "memory"); }
    }
}

/* Waits for the host without bound (the target has nothing else to do), then takes what is there. */
long adcs_chan_read(uint8_t *buf, size_t n)
{
    if (n == 0U) { return 0; }
    adcs_uart_wait_rx();
    size_t got = 0U;
    while ((got < n) && ((UART_STATE & UART_STATE_RXFULL) != 0U)) { buf[got++] = (uint8_t)(UART_DATA & 0xFFUL); }
    if ((UART_STATE & UART_STATE_RXOVR) != 0U) {
        UART_STATE = UART_STATE_RXOVR; /* a byte was lost: the frame fails its CRC and the host sends it again */
        adcs_chan_rx_overruns++;
    }
    return (long)got;
}

int adcs_chan_write(const uint8_t *buf, size_t n)
{
    for (size_t i = 0U; i < n; ++i) {
        uint32_t spins = 0U;
        while ((UART_STATE & UART_STATE_TXFULL) != 0U) {
            if (++spins > UART_TX_SPINS) { return -1; }
        }
        UART_DATA = (uint32_t)buf[i];
    }
    return 0;
}
#endif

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
