/**
 * @file adcs_stage.h
 * @brief ADCS_STAGE: a static function kept out of line, so that its locals live in its own frame only while
 *        it runs.
 *
 * The step's deepest stack path is the sum of the frames on it. A stage inlined into its caller adds its
 * locals to the caller's frame, and they stay there while the caller's other callees (a later stage, a
 * kernel) run on top. A stage kept out of line is popped before the next one is called: the deepest path is
 * the driver plus the largest stage, not their sum (docs/architecture.md, memory figures). Only the call is
 * changed; no arithmetic moves, so every variant gives the same bits.
 *
 * f32 keeps its stages inlined: every value fits one 32-bit register (or an FPU register on the Cortex-M4F), so
 * its inlined frames are well within the budget (docs/pil.md, "Measuring the stack"), and an out-of-line stage
 * would cost the M4F step calls and lost constant propagation (about 170 instructions of its 3,000 budget).
 * Without GCC / Clang the macro is empty too (the code stays correct, only the bound is not kept).
 */
#ifndef ADCS_STAGE_H
#define ADCS_STAGE_H

#if defined(__GNUC__) && !defined(ADCS_REAL_F32)
#define ADCS_STAGE __attribute__((noinline))
#else
#define ADCS_STAGE
#endif

#endif /* ADCS_STAGE_H */
