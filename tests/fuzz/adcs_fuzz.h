/**
 * @file adcs_fuzz.h
 * @brief Shared helpers of the libFuzzer targets (docs/fuzzing.md): a bounded reader over the fuzz bytes and
 *        the invariant check that aborts (a libFuzzer crash, saved as an artifact) with the rule it broke.
 *
 * The reader never fails: past the end of the input it returns zeros, so every input, however short, decodes
 * into a complete, deterministic test case.
 */
#ifndef ADCS_FUZZ_H
#define ADCS_FUZZ_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef __cplusplus
extern "C" {
#endif

/** Invariant of a target: on violation print where and what, then abort (libFuzzer reports the crash). */
#define ADCS_FUZZ_CHECK(cond, ...)                                                       \
    do {                                                                                 \
        if (!(cond)) {                                                                   \
            (void)fprintf(stderr, "\nFUZZ INVARIANT VIOLATED %s:%d: %s\n  ", __FILE__, __LINE__, #cond); \
            (void)fprintf(stderr, __VA_ARGS__);                                          \
            (void)fprintf(stderr, "\n");                                                 \
            abort();                                                                     \
        }                                                                                \
    } while (0)

typedef struct {
    const uint8_t *p;
    size_t n;
    size_t at;
} adcs_fuzz_rd_t;

static inline adcs_fuzz_rd_t adcs_fuzz_rd(const uint8_t *data, size_t size)
{
    adcs_fuzz_rd_t r = {data, size, 0U};
    return r;
}

/**
 * Measuring mode, for findings already known and reported (docs/fuzzing.md, "Known findings"): with the
 * environment variable ADCS_FUZZ_AVOID_KNOWN=1 (tools/fuzz --avoid-known) the targets steer their inputs away
 * from the known triggers (time tags beyond +-2^61 us, sample tags later than their step; fix: the rounding of
 * message values of magnitude 4096..8192), so that a campaign
 * explores the rest instead of finding the same bug again. Off by default: ctest, CI and the regressions always
 * run the real invariants on the real inputs.
 */
#define ADCS_FUZZ_TIME_LIMIT ((int64_t)1 << 61)
static inline int adcs_fuzz_avoid_known(void)
{
    static int mode = -1;
    if (mode < 0) {
        const char *e = getenv("ADCS_FUZZ_AVOID_KNOWN");
        mode = ((e != NULL) && (e[0] == '1')) ? 1 : 0;
    }
    return mode;
}

static inline int64_t adcs_fuzz_clamp_time(int64_t t)
{
    return (t > ADCS_FUZZ_TIME_LIMIT) ? ADCS_FUZZ_TIME_LIMIT : ((t < -ADCS_FUZZ_TIME_LIMIT) ? -ADCS_FUZZ_TIME_LIMIT : t);
}

static inline int adcs_fuzz_more(const adcs_fuzz_rd_t *r) { return (r->at < r->n) ? 1 : 0; }

static inline uint8_t adcs_fuzz_u8(adcs_fuzz_rd_t *r)
{
    uint8_t v = 0U;
    if (r->at < r->n) {
        v = r->p[r->at];
        r->at++;
    }
    return v;
}

static inline uint16_t adcs_fuzz_u16(adcs_fuzz_rd_t *r)
{
    const uint16_t hi = adcs_fuzz_u8(r);
    return (uint16_t)((hi << 8) | adcs_fuzz_u8(r));
}

static inline uint64_t adcs_fuzz_u64(adcs_fuzz_rd_t *r)
{
    uint64_t v = 0U;
    for (int i = 0; i < 8; ++i) { v = (v << 8) | adcs_fuzz_u8(r); }
    return v;
}

static inline int64_t adcs_fuzz_i64(adcs_fuzz_rd_t *r)
{
    const uint64_t u = adcs_fuzz_u64(r);
    int64_t v;
    (void)memcpy(&v, &u, sizeof v);
    return v;
}

static inline double adcs_fuzz_f64_bits(adcs_fuzz_rd_t *r)
{
    const uint64_t u = adcs_fuzz_u64(r);
    double v;
    (void)memcpy(&v, &u, sizeof v);
    return v;
}

#ifdef __cplusplus
}
#endif

#endif /* ADCS_FUZZ_H */
