/**
 * @file adcs_target.h
 * @brief Board support of the PIL image: semihosting, the byte channel, SysTick, stack measurement.
 */
#ifndef ADCS_TARGET_H
#define ADCS_TARGET_H

#include <stddef.h>
#include <stdint.h>

#define ADCS_STACK_PAINT 0xC0DEFACEUL

/* Exit statuses of the emulator (semihosting SYS_EXIT_EXTENDED), reported by the bridge. */
#define ADCS_TARGET_EXIT_OK 0             /* HALT frame or end of input */
#define ADCS_TARGET_EXIT_CHANNEL 10       /* the channel failed */
#define ADCS_TARGET_EXIT_FAULT 11         /* HardFault / MemManage / BusFault / UsageFault / NMI */
#define ADCS_TARGET_EXIT_UNEXPECTED_IRQ 12
#define ADCS_TARGET_EXIT_HEAP 13          /* the init-time arena was used after the first step */

/**
 * Leave the emulator with a status (semihosting SYS_EXIT_EXTENDED). Does not return under QEMU. In a build
 * without semihosting (ADCS_TARGET_SEMIHOSTING=0, a board) it parks the core with interrupts off.
 */
void adcs_semihost_exit(int status);

/**
 * The byte channel the frames travel on, chosen at build time: semihosting stdin/stdout
 * (ADCS_TARGET_CHAN_UART=0) or UART0, a CMSDK APB UART (ADCS_TARGET_CHAN_UART=1, ADCS_TARGET_BAUD bit/s).
 * read: up to n bytes, blocking until at least one; returns the count, 0 at end of input, < 0 on error.
 * write: all n bytes; returns 0 or < 0 on error.
 */
int adcs_chan_open(void);
long adcs_chan_read(uint8_t *buf, size_t n);
int adcs_chan_write(const uint8_t *buf, size_t n);
/** Receive overruns of the UART so far (bytes lost; 0 on semihosting). */
uint32_t adcs_chan_overruns(void);

/** SysTick as a free-running 24-bit down-counter on the processor clock (no interrupt). */
void adcs_systick_start(void);
uint32_t adcs_systick_now(void);
/** Ticks elapsed from an earlier adcs_systick_now() value (modulo 2^24). */
uint32_t adcs_systick_since(uint32_t t0);

/** Worst stack use so far (bytes of the painted stack overwritten) and the stack size. */
uint32_t adcs_target_stack_used(void);
uint32_t adcs_target_stack_size(void);

/** Bytes below the caller's stack pointer painted before each step (the step's stack is measured within). */
#define ADCS_STEP_STACK_WINDOW 4096U
/**
 * Stack use of one call: adcs_target_step_stack_paint() paints the ADCS_STEP_STACK_WINDOW bytes below the
 * caller's stack pointer (leaving 64 bytes for its own frame) and returns that stack pointer;
 * adcs_target_step_stack_used(sp) after the call returns the bytes below sp overwritten since
 * (ADCS_STEP_STACK_WINDOW when the whole window was used: the call may have used more).
 */
uint32_t adcs_target_step_stack_paint(void);
uint32_t adcs_target_step_stack_used(uint32_t sp);

/** Init-time arena of newlib (adcs_target_syscalls.c): lock it before stepping; bytes handed out. */
void adcs_target_arena_lock(void);
uint32_t adcs_target_arena_used(void);

#endif /* ADCS_TARGET_H */
