/**
 * @file test_adcs_real_fix.c
 * @brief Fixed-point primitives (fix variant) against a double (sqrt, div) or long double (sin, cos, atan2)
 *        reference over their input range: error in LSBs of Q23.40 and SNR (CMSIS-DSP style). Bounds
 *        (docs/fixed-point.md): sin/cos/atan2 <= 1 LSB, sqrt and div <= 0.5 LSB (+ the 2^-53 relative
 *        rounding of the double reference), mul exact to round-to-nearest (checked against __int128 on the
 *        host), saturation counted, NaN propagated.
 *        Built for the fix variant only (tests/fsw/CMakeLists.txt): f64 / f32 have no fixed-point layer.
 */
#include "adcs_test.h"

#include <math.h>

#if !defined(ADCS_REAL_FIX)
#error "test_adcs_real_fix tests the fixed-point layer: build it for the fix variant only"
#endif

/* __int128 is a GCC extension, used only as the exact host reference of the product (not flight code). */
__extension__ typedef __int128 i128_t;
#define LSB (1.0 / 1099511627776.0)

typedef struct {
    double max_lsb;
    double sig;
    double err;
} stats_t;

static void acc(stats_t *s, double got, double ref)
{
    const double e = got - ref;
    const double l = fabs(e) / LSB;
    if (l > s->max_lsb) { s->max_lsb = l; }
    s->sig += ref * ref;
    s->err += e * e;
}

static double snr_db(const stats_t *s) { return (s->err > 0.0) ? 10.0 * log10(s->sig / s->err) : 999.0; }

/* Error of a Q23.40 result against an exact long double reference (64-bit significand: the operands, at most
 * 63 significant bits, convert exactly, and sinl/cosl/atan2l are accurate to a few 2^-64 relative). */
static void acc_l(stats_t *s, adcs_real_t got, long double ref)
{
    const long double e = ((long double)got / 1099511627776.0L) - ref;
    const double l = (double)(fabsl(e) * 1099511627776.0L);
    if (l > s->max_lsb) { s->max_lsb = l; }
    s->sig += (double)(ref * ref);
    s->err += (double)(e * e);
}

static long double q40_ld(adcs_real_t x) { return (long double)x / 1099511627776.0L; }

static void test_sin_cos(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01");
    stats_t ss = {0.0, 0.0, 0.0};
    stats_t sc = {0.0, 0.0, 0.0};
    stats_t sl = {0.0, 0.0, 0.0};
    for (int k = -200000; k <= 200000; ++k) { /* dense on [-2 pi, 2 pi] and the kinematics' tiny half-angles */
        const adcs_real_t x = adcs_r(k * (2.0 * ADCS_TEST_PI / 200000.0) + 1e-8 * k);
        acc_l(&ss, adcs_sin(x), sinl(q40_ld(x)));
        acc_l(&sc, adcs_cos(x), cosl(q40_ld(x)));
    }
    for (int o = -8; o <= 8; ++o) { /* both sides of every octant boundary k pi/4, LSB by LSB */
        const adcs_real_t c = adcs_r(o * ADCS_TEST_PI / 4.0);
        for (adcs_real_t d = -64; d <= 64; ++d) {
            acc_l(&ss, adcs_sin(c + d), sinl(q40_ld(c + d)));
            acc_l(&sc, adcs_cos(c + d), cosl(q40_ld(c + d)));
        }
    }
    for (int k = 0; k < 20000; ++k) { /* large arguments, up to 8e6 rad: range reduction */
        const adcs_real_t x = adcs_r(-8.0e6 + 800.0 * k + 0.123 * k);
        acc_l(&sl, adcs_sin(x), sinl(q40_ld(x)));
        acc_l(&sl, adcs_cos(x), cosl(q40_ld(x)));
    }
    const adcs_real_t xmax = ADCS_FIX_MAX; /* the largest argument, 2^23 - 2^-40 */
    acc_l(&sl, adcs_sin(xmax), sinl(q40_ld(xmax)));
    acc_l(&sl, adcs_cos(-xmax), cosl(q40_ld(-xmax)));
    print_message("[fix] sin max %.3f LSB SNR %.1f dB, cos max %.3f LSB SNR %.1f dB, large |x| max %.3f LSB\n",
                  ss.max_lsb, snr_db(&ss), sc.max_lsb, snr_db(&sc), sl.max_lsb);
    /* 0.5 (rounding) + 0.023 (the omitted Taylor terms) + the reduction, |k| 2^-62 (0.2 LSB at 8e6) */
    assert_true(ss.max_lsb <= 1.0);
    assert_true(sc.max_lsb <= 1.0);
    assert_true(sl.max_lsb <= 1.0);
    assert_true(snr_db(&ss) > 230.0);
    assert_true(adcs_sin(0) == 0);
    assert_true(adcs_cos(0) == ADCS_FIX_ONE);
}

static void test_atan2(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01");
    stats_t s = {0.0, 0.0, 0.0};
    const double mags[5] = {1e-9, 1e-5, 0.1, 1.0, 1e3};
    for (int m = 0; m < 5; ++m) {
        for (int k = 0; k < 4000; ++k) {
            const double a = -ADCS_TEST_PI + (2.0 * ADCS_TEST_PI * k) / 4000.0 + 1e-4;
            const adcs_real_t y = adcs_r(mags[m] * sin(a));
            const adcs_real_t x = adcs_r(mags[m] * cos(a));
            acc_l(&s, adcs_atan2(y, x), atan2l(q40_ld(y), q40_ld(x)));
        }
    }
    print_message("[fix] atan2 max %.3f LSB SNR %.1f dB\n", s.max_lsb, snr_db(&s));
    assert_true(s.max_lsb <= 1.0);
    assert_true(adcs_atan2(adcs_r(0.0), adcs_r(0.0)) == 0);
}

static void test_sqrt_div_mul(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01");
    stats_t sq = {0.0, 0.0, 0.0};
    stats_t dv = {0.0, 0.0, 0.0};
    double mul_lsb = 0.0;
    for (int k = 0; k < 20000; ++k) {
        const adcs_real_t x = adcs_r(pow(10.0, -12.0 + 18.0 * k / 20000.0)); /* 1e-12 .. 1e6 */
        acc(&sq, adcs_to_double(adcs_sqrt(x)), sqrt(adcs_to_double(x)));
        const adcs_real_t b = adcs_r(pow(10.0, -3.0 + 6.0 * ((k * 7919) % 20000) / 20000.0) * ((k & 1) ? -1.0 : 1.0));
        const adcs_real_t a = adcs_r(sin(k * 0.37));
        acc(&dv, adcs_to_double(adcs_div(a, b)), adcs_to_double(a) / adcs_to_double(b));
        const i128_t p = (i128_t)a * (i128_t)b;
        const i128_t h = (i128_t)1 << 39;
        const i128_t r = (p >= 0) ? ((p + h) >> 40) : -((-p + h) >> 40);
        const double d = fabs((double)(adcs_mul(a, b) - (int64_t)r));
        if (d > mul_lsb) { mul_lsb = d; }
    }
    print_message("[fix] sqrt max %.3f LSB SNR %.1f dB, div max %.3f LSB SNR %.1f dB, mul max %.0f LSB from exact rounding\n",
                  sq.max_lsb, snr_db(&sq), dv.max_lsb, snr_db(&dv), mul_lsb);
    assert_true(sq.max_lsb <= 0.5 + 1e-3);
    assert_true(dv.max_lsb <= 0.5 + 1e-2); /* + the double reference's rounding of results up to 1e3 */
    assert_true(mul_lsb == 0.0);
}

static void test_saturation_and_nan(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-02");
    adcs_num_sat_reset();
    const adcs_real_t big = adcs_r(8.0e6);
    assert_true(adcs_add(big, big) == ADCS_FIX_MAX);
    assert_true(adcs_sub(adcs_neg(big), big) == -ADCS_FIX_MAX);
    assert_true(adcs_mul(big, big) == ADCS_FIX_MAX);
    assert_true(adcs_mul(big, adcs_neg(big)) == -ADCS_FIX_MAX);
    assert_true(adcs_div(adcs_r(1.0), 0) == ADCS_FIX_MAX);
    assert_true(adcs_div(big, adcs_r(1e-6)) == ADCS_FIX_MAX);
    assert_true(adcs_r(1e9) == ADCS_FIX_MAX);
    assert_int_equal(adcs_num_sat_count(), 7);
    /* the class shifts: the high-gain form saturates and counts; the NIS form clamps at the same top by design
     * and does not count (a NIS that large only meets the gate) */
    assert_true(adcs_hgain_form(big) == ADCS_FIX_MAX);
    assert_int_equal(adcs_num_sat_count(), 8);
    assert_true(adcs_icov_form(big) == ADCS_FIX_MAX);
    assert_true(adcs_icov_form(adcs_neg(big)) == -ADCS_FIX_MAX);
    assert_true(adcs_icov_form(adcs_r(0.25)) == adcs_r(0.25 * 16777216.0)); /* in range: exact shift by 24 */
    assert_int_equal(adcs_num_sat_count(), 8);
    const adcs_real_t n = adcs_r(NAN);
    assert_int_equal(adcs_isfinite(n), 0);
    assert_int_equal(adcs_isfinite(adcs_mul(n, adcs_r(1.0))), 0);
    assert_int_equal(adcs_isfinite(adcs_add(adcs_r(1.0), n)), 0);
    assert_int_equal(adcs_isfinite(adcs_sqrt(n)), 0);
    /* each NaN operand of a division or atan2 alone gives NaN */
    assert_true(adcs_div(n, adcs_r(2.0)) == ADCS_FIX_NAN);
    assert_true(adcs_div(adcs_r(2.0), n) == ADCS_FIX_NAN);
    assert_true(adcs_atan2(n, adcs_r(1.0)) == ADCS_FIX_NAN);
    assert_true(adcs_atan2(adcs_r(1.0), n) == ADCS_FIX_NAN);
    assert_int_equal(adcs_isfinite(adcs_r(INFINITY)), 0);
    /* the class formats round-trip */
    ADCS_ASSERT_NEAR(adcs_cov_to_double(adcs_cov_r(1.3538e-12)), 1.3538e-12, 3e-20);
    ADCS_ASSERT_NEAR(adcs_hgain_to_double(adcs_hgain_r(1.1004e9)), 1.1004e9, 1e-9);
}

/* double -> Q23.40 rounds to nearest (half away from zero) in every binade: the code of x is round(x * 2^40).
 * For 4096 <= |x| < 8192, x * 2^40 lies in [2^52, 2^53), where a double is an integer and x * 2^40 + 0.5 is a
 * tie the FPU rounds to even: 7358.75 * 2^40 = 8091031190896640 exactly, and that is its code, not one LSB above
 * (a finding of the LCM decoder fuzz target). */
static void test_conversion_rounds_to_nearest(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01");
    assert_true(adcs_r(7358.75) == (adcs_real_t)8091031190896640LL);
    assert_true(adcs_r(-7358.75) == -(adcs_real_t)8091031190896640LL);
    assert_true(adcs_r(4096.0 + 1.0 / 1099511627776.0) == (adcs_real_t)4503599627370497LL); /* 2^52 + 1 */
    assert_true(adcs_r(1.5 / 1099511627776.0) == (adcs_real_t)2); /* a half LSB rounds away from zero */
    assert_true(adcs_r(-1.5 / 1099511627776.0) == (adcs_real_t)-2);
    assert_true(adcs_r(1.25 / 1099511627776.0) == (adcs_real_t)1);
    for (int k = 0; k < 4000; ++k) { /* odd codes in every binade from 2^-30 to 2^22, both signs */
        const double x = ldexp(1.0 + (double)(2 * k + 1) / 8192.0, (k % 53) - 30) * (((k & 1) != 0) ? -1.0 : 1.0);
        assert_true((double)adcs_r(x) == round(ldexp(x, 40))); /* libm round: exact, half away from zero */
    }
}

/* ---- Equivalence with the previous algorithms -------------------------------------------------------------
 * The reference implementations below are the former bit-serial ones (restoring long division, digit-by-digit
 * square root), kept verbatim in arithmetic: the faster flight algorithms (normalised Knuth division, Newton
 * square root) must give the same bits and the same saturation count on every input. */
static int ref_sat; /* saturations counted by the reference */

static uint64_t ref_mag(int64_t a) { return (a < 0) ? ((uint64_t)0 - (uint64_t)a) : (uint64_t)a; }

static int64_t ref_signed(uint64_t m, int neg)
{
    if (m > (uint64_t)ADCS_FIX_MAX) {
        ++ref_sat;
        return neg ? -ADCS_FIX_MAX : ADCS_FIX_MAX;
    }
    return neg ? -(int64_t)m : (int64_t)m;
}

static int64_t ref_div(int64_t a, int64_t b)
{
    if ((a == ADCS_FIX_NAN) || (b == ADCS_FIX_NAN)) { return ADCS_FIX_NAN; }
    const int neg = ((a < 0) != (b < 0));
    const uint64_t d = ref_mag(b);
    if (d == 0u) {
        ++ref_sat;
        return (a < 0) ? -ADCS_FIX_MAX : ((a > 0) ? ADCS_FIX_MAX : 0);
    }
    const uint64_t ua = ref_mag(a);
    const uint64_t nhi = ua >> 24;
    const uint64_t nlo = ua << 40;
    uint64_t rem = 0u;
    uint64_t q = 0u;
    int ovf = 0;
    for (int i = 103; i >= 0; --i) { /* restoring division, one quotient bit per step */
        const uint64_t bit = ((i >= 64) ? (nhi >> (i - 64)) : (nlo >> i)) & 1u;
        const uint64_t carry = rem >> 63;
        rem = (rem << 1) | bit;
        if ((q >> 63) != 0u) { ovf = 1; }
        q = q << 1;
        if ((carry != 0u) || (rem >= d)) {
            rem = rem - d;
            q = q | 1u;
        }
    }
    if ((rem >= (d - rem)) && (ovf == 0)) {
        if (q == UINT64_MAX) { ovf = 1; } else { q = q + 1u; }
    }
    return ref_signed((ovf != 0) ? ((uint64_t)ADCS_FIX_MAX + 1u) : q, neg);
}

static int64_t ref_sqrt(int64_t x)
{
    if (x == ADCS_FIX_NAN) { return ADCS_FIX_NAN; }
    if (x <= 0) {
        if (x < 0) { ++ref_sat; }
        return 0;
    }
    const uint64_t ux = (uint64_t)x;
    uint64_t root = 0u;
    uint64_t rem = 0u;
    for (int i = 51; i >= 0; --i) { /* digit by digit, one root bit per bit pair of x * 2^40 */
        const int sh = (2 * i) - 40;
        const uint64_t pair = (sh >= 0) ? ((ux >> sh) & 3u) : 0u;
        rem = (rem << 2) | pair;
        const uint64_t trial = (root << 2) | 1u;
        root = root << 1;
        if (rem >= trial) {
            rem = rem - trial;
            root = root | 1u;
        }
    }
    if (rem > root) { root = root + 1u; }
    return (int64_t)root;
}

static uint64_t rng_state = 0x2545F4914F6CDD1DULL;
static uint64_t rng_next(void) /* splitmix64 */
{
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}

/* Operands of several shapes: uniform 64-bit, log-uniform magnitude (every bit length), sparse (1 to 3 bits
 * set: exact quotients, ties of the rounding, perfect squares) and all-ones runs; random sign when sgn. */
static int64_t rng_operand(int sgn)
{
    const uint64_t r = rng_next();
    const uint64_t w = rng_next();
    const unsigned len = (unsigned)(w % 64u);
    uint64_t m;
    switch ((r >> 60) & 3u) {
    case 0u: m = r; break;
    case 1u: m = (len == 0u) ? 0u : ((r >> (64u - len)) | (1ULL << (len - 1u))); break;
    case 2u: m = (1ULL << (w & 63u)) | (((w >> 8) & 1u) ? (1ULL << ((w >> 16) & 63u)) : 0u)
                 | (((w >> 9) & 1u) ? (1ULL << ((w >> 24) & 63u)) : 0u); break;
    default: m = (len == 0u) ? 0u : ((~0ULL >> (64u - len)) ^ (((w >> 40) & 1u) ? 1u : 0u)); break;
    }
    m &= (uint64_t)ADCS_FIX_MAX;
    const int64_t v = (int64_t)m;
    return (sgn && ((r >> 62) & 1u)) ? -v : v;
}

/* Edge values: 0, +-1, +-2^k -1/0/+1 for every k, +-ADCS_FIX_MAX and the NaN code. */
static int edge_values(int64_t *e)
{
    int n = 0;
    e[n++] = 0;
    e[n++] = ADCS_FIX_NAN;
    for (int k = 0; k < 63; ++k) {
        const int64_t p = (int64_t)(1ULL << k);
        const int64_t c[3] = {p - 1, p, p + 1};
        for (int j = 0; j < 3; ++j) {
            if (c[j] > 0) {
                e[n++] = c[j];
                e[n++] = -c[j];
            }
        }
    }
    e[n++] = ADCS_FIX_MAX;
    e[n++] = -ADCS_FIX_MAX;
    e[n++] = ADCS_FIX_MAX - 1;
    return n;
}

/* One division old vs new: same bits, same saturation count. */
static long div_mismatch(int64_t a, int64_t b)
{
    ref_sat = 0;
    const int64_t want = ref_div(a, b);
    const int32_t before = adcs_num_sat_count();
    const int64_t got = adcs_div(a, b);
    const int32_t sat = adcs_num_sat_count() - before;
    if ((got != want) || (sat != ref_sat)) {
        print_error("div(%lld, %lld): %lld (sat %d), reference %lld (sat %d)\n", (long long)a, (long long)b,
                    (long long)got, (int)sat, (long long)want, ref_sat);
        return 1;
    }
    return 0;
}

/* The former product: four full partial products, a 128-bit rounding shift. */
static int64_t ref_mul(int64_t a, int64_t b)
{
    if ((a == ADCS_FIX_NAN) || (b == ADCS_FIX_NAN)) { return ADCS_FIX_NAN; }
    const int neg = ((a < 0) != (b < 0));
    const uint64_t ua = ref_mag(a);
    const uint64_t ub = ref_mag(b);
    const uint64_t al = ua & 0xFFFFFFFFu, ah = ua >> 32, bl = ub & 0xFFFFFFFFu, bh = ub >> 32;
    const uint64_t ll = al * bl, lh = al * bh, hl = ah * bl, hh = ah * bh;
    const uint64_t mid = (ll >> 32) + (lh & 0xFFFFFFFFu) + (hl & 0xFFFFFFFFu);
    const uint64_t lo = (mid << 32) | (ll & 0xFFFFFFFFu);
    const uint64_t hi = hh + (lh >> 32) + (hl >> 32) + (mid >> 32);
    const uint64_t l = lo + (1ULL << 39);
    const uint64_t h = hi + ((l < lo) ? 1u : 0u);
    const int ovf = (h >> 39) != 0u;
    const uint64_t m = (h << 24) | (l >> 40);
    return ref_signed(ovf ? ((uint64_t)ADCS_FIX_MAX + 1u) : m, neg);
}

/* One product new vs old vs the exact 128-bit rounding (ties away from zero, saturating): same bits, same
 * saturation count. */
static long mul_mismatch(int64_t a, int64_t b)
{
    ref_sat = 0;
    const int64_t want = ref_mul(a, b);
    int64_t exact = ADCS_FIX_NAN;
    if ((a != ADCS_FIX_NAN) && (b != ADCS_FIX_NAN)) {
        const i128_t p = (i128_t)a * (i128_t)b;
        const i128_t h = (i128_t)1 << 39;
        const i128_t r = (p >= 0) ? ((p + h) >> 40) : -((-p + h) >> 40);
        exact = (r > ADCS_FIX_MAX) ? ADCS_FIX_MAX : ((r < -ADCS_FIX_MAX) ? -ADCS_FIX_MAX : (int64_t)r);
    }
    const int32_t before = adcs_num_sat_count();
    const int64_t got = adcs_mul(a, b);
    const int32_t sat = adcs_num_sat_count() - before;
    if ((got != want) || (got != exact) || (sat != ref_sat)) {
        print_error("mul(%lld, %lld): %lld (sat %d), reference %lld (sat %d), exact %lld\n", (long long)a,
                    (long long)b, (long long)got, (int)sat, (long long)want, ref_sat, (long long)exact);
        return 1;
    }
    return 0;
}

/* Mismatches of a binary primitive against its reference over every pair of edge values and then `random` pairs
 * of random operands of every shape; *n counts the pairs. */
static long pairs_mismatch(long (*mismatch)(int64_t, int64_t), long random, long *n)
{
    int64_t e[400];
    const int ne = edge_values(e);
    long bad = 0;
    for (int i = 0; i < ne; ++i) {
        for (int j = 0; j < ne; ++j) {
            bad += mismatch(e[i], e[j]);
            ++*n;
        }
    }
    for (long k = 0; k < random; ++k) {
        bad += mismatch(rng_operand(1), rng_operand(1));
        ++*n;
    }
    return bad;
}

static void test_mul_equivalence(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01, FSW-NUM-02");
    adcs_num_sat_reset();
    long n = 0;
    long bad = pairs_mismatch(mul_mismatch, 4000000, &n);
    for (long k = 0; k < 1000000; ++k) { /* products at the saturation limit and at rounding ties */
        const int64_t a = rng_operand(1);
        const uint64_t ma = ref_mag(a);
        const unsigned la = (ma == 0u) ? 0u : (64u - (unsigned)__builtin_clzll(ma));
        const unsigned sh = 103u - ((la > 62u) ? 62u : ((la < 41u) ? 41u : la)); /* 41 .. 62 */
        const int64_t b = (int64_t)(((uint64_t)1 << sh) / ((ma == 0u) ? 1u : ma))
                          + (int64_t)(rng_next() % 5u) - 2; /* |a b| near 2^103 */
        bad += mul_mismatch(a, b);
        const int64_t t = (int64_t)(((rng_next() >> 34) << 1) | 1u) << (rng_next() % 20u); /* odd * 2^k */
        bad += mul_mismatch(t, (int64_t)1 << (39 - (int)(rng_next() % 20u)));
        n += 2;
    }
    print_message("[fix] mul: %ld operand pairs, %ld different from the four-product reference or exact\n", n, bad);
    assert_int_equal(bad, 0);
    assert_true(n > 5000000);
}

/* The former atan2: magnitudes scaled by a 64-step search for the shift, then the same CORDIC vectoring. */
static const int64_t ref_atan_q61[62] = {
    1811004864519280711, 1069098597953152948, 564882337777596249, 286743094836456889, 143927976672616092,
    72034151524184357, 36025865417378411, 18014032019027246, 9007153442175927, 4503593900760542,
    2251799097857775, 1125899817364151, 562949942236502, 281474975312555, 140737488180565,
    70368744155819, 35184372086101, 17592186044075, 8796093022165, 4398046511099,
    2199023255551, 1099511627776, 549755813888, 274877906944, 137438953472,
    68719476736, 34359738368, 17179869184, 8589934592, 4294967296,
    2147483648, 1073741824, 536870912, 268435456, 134217728,
    67108864, 33554432, 16777216, 8388608, 4194304,
    2097152, 1048576, 524288, 262144, 131072,
    65536, 32768, 16384, 8192, 4096,
    2048, 1024, 512, 256, 128,
    64, 32, 16, 8, 4,
    2, 1};

static int64_t ref_asr(int64_t v, int s)
{
    const uint64_t m = ref_mag(v) >> s;
    return (v < 0) ? -(int64_t)m : (int64_t)m;
}

static int64_t ref_atan2(int64_t y, int64_t x)
{
    if ((x == ADCS_FIX_NAN) || (y == ADCS_FIX_NAN)) { return ADCS_FIX_NAN; }
    uint64_t ux = ref_mag(x);
    uint64_t uy = ref_mag(y);
    if ((ux == 0u) && (uy == 0u)) { return 0; }
    const uint64_t big = (ux > uy) ? ux : uy;
    int up = 0;
    int down = 0;
    for (int i = 0; i < 64; ++i) {
        if ((big << up) < (1ULL << 58)) { up = up + 1; }
        if ((big >> down) >= (1ULL << 59)) { down = down + 1; }
    }
    ux = (ux << up) >> down;
    uy = (uy << up) >> down;
    int64_t vx = (int64_t)ux;
    int64_t vy = (int64_t)uy;
    int64_t z = 0;
    for (int i = 0; i < 62; ++i) {
        const int64_t dx = ref_asr(vy, i);
        const int64_t dy = ref_asr(vx, i);
        if (vy > 0) {
            vx = vx + dx;
            vy = vy - dy;
            z = z + ref_atan_q61[i];
        } else {
            vx = vx - dx;
            vy = vy + dy;
            z = z - ref_atan_q61[i];
        }
    }
    if (x < 0) { z = 7244019458077122842LL - z; } /* pi in Q61 */
    const uint64_t m = ref_mag(z);
    const int64_t r = (int64_t)((m + 1048576u) >> 21); /* Q61 -> Q40, half away from zero */
    const int64_t rs = (z < 0) ? -r : r;
    return (y < 0) ? -rs : rs;
}

/* Every pair of edge values and random operands of every bit length: within 1 LSB of the exact atan2l and of the
 * former 62-iteration CORDIC (both round to nearest from errors well below 1 LSB). */
static void test_atan2_equivalence(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01");
    int64_t e[400];
    const int ne = edge_values(e);
    stats_t s = {0.0, 0.0, 0.0};
    long far = 0;
    long differ = 0;
    long n = 0;
    for (int i = 0; i < ne; ++i) {
        for (int j = 0; j < ne; ++j) {
            const int64_t got = adcs_atan2(e[i], e[j]);
            const int64_t want = ref_atan2(e[i], e[j]);
            if ((e[i] == ADCS_FIX_NAN) || (e[j] == ADCS_FIX_NAN)) {
                far += (got != ADCS_FIX_NAN) ? 1 : 0;
            } else {
                acc_l(&s, got, atan2l(q40_ld(e[i]), q40_ld(e[j])));
                far += ((got - want) > 1 || (want - got) > 1) ? 1 : 0;
            }
            differ += (got != want) ? 1 : 0;
            ++n;
        }
    }
    for (long k = 0; k < 300000; ++k) { /* every magnitude: the scale shift of each bit length */
        const int64_t y = rng_operand(1);
        const int64_t x = rng_operand(1);
        const int64_t got = adcs_atan2(y, x);
        const int64_t want = ref_atan2(y, x);
        acc_l(&s, got, atan2l(q40_ld(y), q40_ld(x)));
        far += ((got - want) > 1 || (want - got) > 1) ? 1 : 0;
        differ += (got != want) ? 1 : 0;
        ++n;
    }
    print_message("[fix] atan2: %ld operand pairs, max %.3f LSB from atan2l, %ld differ from the CORDIC by 1 LSB, "
                  "%ld by more\n", n, s.max_lsb, differ, far);
    assert_true(s.max_lsb <= 1.0);
    assert_int_equal(far, 0);
    assert_true(n > 400000);
}

/* The former saturating sum and difference: NaN test, then the two overflow tests, on every call. */
static int64_t ref_add(int64_t a, int64_t b)
{
    if ((a == ADCS_FIX_NAN) || (b == ADCS_FIX_NAN)) { return ADCS_FIX_NAN; }
    if ((b > 0) && (a > (ADCS_FIX_MAX - b))) { ++ref_sat; return ADCS_FIX_MAX; }
    if ((b < 0) && (a < (-ADCS_FIX_MAX - b))) { ++ref_sat; return -ADCS_FIX_MAX; }
    return a + b;
}

static int64_t ref_sub(int64_t a, int64_t b)
{
    if ((a == ADCS_FIX_NAN) || (b == ADCS_FIX_NAN)) { return ADCS_FIX_NAN; }
    if ((b < 0) && (a > (ADCS_FIX_MAX + b))) { ++ref_sat; return ADCS_FIX_MAX; }
    if ((b > 0) && (a < (-ADCS_FIX_MAX + b))) { ++ref_sat; return -ADCS_FIX_MAX; }
    return a - b;
}

static long addsub_mismatch(int64_t a, int64_t b)
{
    ref_sat = 0;
    const int64_t want_s = ref_add(a, b);
    const int64_t want_d = ref_sub(a, b);
    const int32_t before = adcs_num_sat_count();
    const int64_t got_s = adcs_add(a, b);
    const int64_t got_d = adcs_sub(a, b);
    const int32_t sat = adcs_num_sat_count() - before;
    if ((got_s != want_s) || (got_d != want_d) || (sat != ref_sat)) {
        print_error("add/sub(%lld, %lld): %lld %lld (sat %d), reference %lld %lld (sat %d)\n", (long long)a,
                    (long long)b, (long long)got_s, (long long)got_d, (int)sat, (long long)want_s,
                    (long long)want_d, ref_sat);
        return 1;
    }
    return 0;
}

static void test_add_sub_equivalence(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-02");
    adcs_num_sat_reset();
    long n = 0;
    /* the edge values include +-2^61 +-1, the bounds of the fast path, and +-2^62 */
    const long bad = pairs_mismatch(addsub_mismatch, 2000000, &n);
    print_message("[fix] add/sub: %ld operand pairs, %ld different from the reference\n", n, bad);
    assert_int_equal(bad, 0);
    assert_true(n > 2000000);
}

static void test_div_equivalence(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01, FSW-NUM-02");
    adcs_num_sat_reset();
    long n = 0;
    long bad = pairs_mismatch(div_mismatch, 3000000, &n);
    for (long k = 0; k < 1000000; ++k) { /* quotients at the saturation limit 2^23 and at the rounding ties */
        const int64_t b = rng_operand(1) >> (rng_next() % 24u);
        const int64_t a = (int64_t)(((ref_mag(b) << 23) + (rng_next() % 5u) - 2u) & (uint64_t)ADCS_FIX_MAX);
        bad += div_mismatch((a > 0) ? a : 1, b);
        const uint64_t d = 2u * ((rng_next() >> 24) | 1u); /* even divisor < 2^41: (q d + d/2) / 2^40 ties */
        const uint64_t q = rng_next() >> 40;
        const uint64_t nn = q * d + d / 2u;
        bad += div_mismatch((int64_t)(nn >> 40), (int64_t)d);
        n += 2;
    }
    print_message("[fix] div: %ld operand pairs, %ld different from the bit-serial reference\n", n, bad);
    assert_int_equal(bad, 0);
    assert_true(n > 4000000);
}

static long sqrt_mismatch(int64_t x)
{
    ref_sat = 0;
    const int64_t want = ref_sqrt(x);
    const int32_t before = adcs_num_sat_count();
    const int64_t got = adcs_sqrt(x);
    const int32_t sat = adcs_num_sat_count() - before;
    if ((got != want) || (sat != ref_sat)) {
        print_error("sqrt(%lld): %lld (sat %d), reference %lld (sat %d)\n", (long long)x, (long long)got, (int)sat,
                    (long long)want, ref_sat);
        return 1;
    }
    return 0;
}

static void test_sqrt_equivalence(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01, FSW-NUM-02");
    adcs_num_sat_reset();
    int64_t e[400];
    const int ne = edge_values(e);
    long bad = 0;
    long n = 0;
    for (int i = 0; i < ne; ++i) {
        bad += sqrt_mismatch(e[i]);
        ++n;
    }
    for (long k = 0; k < 3000000; ++k) {
        bad += sqrt_mismatch(rng_operand(1));
        ++n;
    }
    for (long k = 0; k < 1000000; ++k) { /* x * 2^40 at and next to perfect squares, and roots near a half */
        const uint64_t r = rng_next() >> (12u + (unsigned)(rng_next() % 40u)); /* root of x * 2^40 < 2^51.5 */
        const uint64_t s = (r >> 20) * (r >> 20); /* x = s: x * 2^40 = (2^20 sqrt s)^2 */
        const uint64_t t = (r >> 20) * ((r >> 20) + 1u); /* x = k (k + 1): the root just below k + 1/2 */
        for (int dlt = -1; dlt <= 1; ++dlt) {
            bad += sqrt_mismatch((int64_t)(s & (uint64_t)ADCS_FIX_MAX) + dlt);
            bad += sqrt_mismatch((int64_t)(t & (uint64_t)ADCS_FIX_MAX) + dlt);
        }
        n += 6;
    }
    print_message("[fix] sqrt: %ld operands, %ld different from the digit-by-digit reference\n", n, bad);
    assert_int_equal(bad, 0);
    assert_true(n > 4000000);
}

/* adcs_rsqrt against 2^60 / sqrtl(X) (X = x 2^40; long double: the reference is within 2^-64 relative). Bound
 * (docs/fixed-point.md): 0.5 LSB + 2^-57 relative, so <= 0.532 LSB for x >= 2^-24; x <= 0 saturates (counted),
 * NaN stays NaN, no x > 0 counts a saturation. The division-free result must also stay within 1 LSB of the
 * expression it replaces, adcs_div(1, adcs_sqrt(x)), wherever that one is itself within 0.5 LSB + its sqrt's share. */
static int rsqrt_check(int64_t x, double *worst_small, double *worst_rel)
{
    if (x <= 0) {
        return 0;
    }
    const int32_t before = adcs_num_sat_count();
    const adcs_real_t got = adcs_rsqrt(x);
    const long double ref = 1152921504606846976.0L / sqrtl((long double)x); /* 2^60 / sqrt(X) */
    const long double err = fabsl((long double)got - ref);
    const double rel = (double)(err / ref);
    int bad = (adcs_num_sat_count() != before) ? 1 : 0;
    if (ref <= 4503599627370496.0L) { /* Y <= 2^52: x >= 2^-24 */
        if ((double)err > *worst_small) { *worst_small = (double)err; }
        bad |= ((double)err > 0.532) ? 1 : 0;
    } else {
        if (rel > *worst_rel) { *worst_rel = rel; }
        bad |= (err > (0.5L + (ref * 6.94e-18L))) ? 1 : 0; /* 0.5 LSB + 2^-57 relative */
    }
    if (bad != 0) {
        print_error("rsqrt(%lld) = %lld, reference %.6Lf\n", (long long)x, (long long)got, ref);
    }
    return bad;
}

static void test_rsqrt(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01, FSW-NUM-02");
    adcs_num_sat_reset();
    double worst_small = 0.0;
    double worst_rel = 0.0;
    long bad = 0;
    long n = 0;
    int64_t e[400];
    const int ne = edge_values(e);
    for (int i = 0; i < ne; ++i) {
        bad += rsqrt_check(e[i], &worst_small, &worst_rel);
        ++n;
    }
    for (int64_t x = 1; x <= 200000; ++x) { /* the smallest operands, every one */
        bad += rsqrt_check(x, &worst_small, &worst_rel);
        ++n;
    }
    for (long k = 0; k < 2000000; ++k) {
        bad += rsqrt_check(rng_operand(0), &worst_small, &worst_rel);
        ++n;
    }
    for (long k = 0; k < 200000; ++k) { /* T = X 2^k next to 2^62, 2^63 and 2^64: the ends of the start value */
        const unsigned sh = (unsigned)(rng_next() % 61u);
        const int64_t d = (int64_t)(rng_next() % 2049u) - 1024;
        const int64_t base[3] = {(int64_t)(1ULL << sh), (int64_t)(3ULL << sh) / 2, (int64_t)(1ULL << (sh + 1u))};
        for (int j = 0; j < 3; ++j) {
            const int64_t x = base[j] + d;
            if (x > 0) {
                bad += rsqrt_check(x, &worst_small, &worst_rel);
                ++n;
            }
        }
    }
    print_message("[fix] rsqrt: %ld operands, worst %.4f LSB for x >= 2^-24, worst %.3g relative below, %ld out of "
                  "bound\n", n, worst_small, worst_rel, bad);
    assert_int_equal(bad, 0);
    assert_true(worst_small > 0.5); /* the bound is reached, not far above what the test can see */
    assert_true(n > 2500000);
    /* against the two-rounding expression it replaces: that one errs by up to 0.5 + 2^39 / X LSB (the sqrt's
     * rounding, amplified), so for x in [2, 2048) both are within 0.75 + 0.5 LSB and at most 1 LSB apart (below,
     * the division-free form is the more accurate one) */
    long apart = 0;
    for (long k = 0; k < 200000; ++k) {
        const int64_t x = (int64_t)(rng_next() >> (13u + (unsigned)(rng_next() % 10u))) | (int64_t)(1ULL << 41);
        const adcs_real_t a = adcs_rsqrt(x);
        const adcs_real_t b = adcs_div(adcs_r(1.0), adcs_sqrt(x));
        const int64_t dd = (a > b) ? (a - b) : (b - a);
        if (dd > 1) {
            ++apart;
        }
    }
    assert_int_equal(apart, 0);
    /* special operands */
    const int32_t s0 = adcs_num_sat_count();
    assert_int_equal(adcs_rsqrt(ADCS_FIX_NAN), ADCS_FIX_NAN);
    assert_int_equal(adcs_num_sat_count(), s0);
    assert_int_equal(adcs_rsqrt(0), ADCS_FIX_MAX);
    assert_int_equal(adcs_rsqrt(-ADCS_FIX_ONE), ADCS_FIX_MAX);
    assert_int_equal(adcs_num_sat_count(), s0 + 2);
    assert_int_equal(adcs_rsqrt(ADCS_FIX_ONE), ADCS_FIX_ONE);          /* 1/sqrt(1) = 1 exactly */
    assert_int_equal(adcs_rsqrt(4 * ADCS_FIX_ONE), ADCS_FIX_ONE / 2);  /* 1/sqrt(4) = 1/2 */
    assert_int_equal(adcs_rsqrt(ADCS_FIX_ONE / 4), 2 * ADCS_FIX_ONE);  /* 1/sqrt(1/4) = 2 */
}

/* adcs_mac against the two operations it stands for, adcs_add(adcs_mul(a, b), c): the same result and the same
 * saturation count, bit for bit, on both of its paths (the inline shortcut when the product is inline and |c| <
 * 2^61, the out-of-line one otherwise), including c at the edge of the shortcut's range, saturating sums and NaN. */
static void test_mac_equivalence(void **state)
{
    (void)state;
    ADCS_REQUIREMENT("FSW-NUM-01, FSW-NUM-02");
    adcs_num_sat_reset();
    int64_t e[400];
    const int ne = edge_values(e);
    long bad = 0;
    long n = 0;
    long shortcut = 0;
    for (long k = 0; k < 3000000; ++k) {
        const int64_t a = (k < (long)ne) ? e[k] : rng_operand(1);
        const int64_t b = ((k % 3) == 0) ? e[(unsigned long)k % (unsigned long)ne] : rng_operand(1);
        int64_t c = rng_operand(1);
        if ((k % 5) == 0) { /* next to the ends of the shortcut's range, +-2^61 */
            c = (int64_t)(1ULL << 61) + (int64_t)(rng_next() % 5u) - 2;
            c = ((k % 10) == 0) ? -c : c;
        } else if ((k % 7) == 0) { /* the edge values: 0, +-2^k +- 1, the NaN code, the largest magnitudes */
            c = e[(unsigned long)(k / 7) % (unsigned long)ne];
        }
        const int32_t s0 = adcs_num_sat_count();
        const adcs_real_t want = adcs_add(adcs_mul(a, b), c);
        const int32_t s1 = adcs_num_sat_count();
        const adcs_real_t got = adcs_mac(a, b, c);
        const int32_t s2 = adcs_num_sat_count();
        if ((got != want) || ((s2 - s1) != (s1 - s0))) {
            if (bad < 5) {
                print_error("mac(%lld, %lld, %lld) = %lld, add(mul) %lld\n", (long long)a, (long long)b,
                            (long long)c, (long long)got, (long long)want);
            }
            ++bad;
        }
        const uint64_t ua = (a < 0) ? (0u - (uint64_t)a) : (uint64_t)a;
        const uint64_t ub = (b < 0) ? (0u - (uint64_t)b) : (uint64_t)b;
        if ((((ua | ub) >> 48) == 0u) && (c > -(int64_t)(1ULL << 61)) && (c < (int64_t)(1ULL << 61))) {
            ++shortcut;
        }
        ++n;
    }
    print_message("[fix] mac: %ld operand triples (%ld on the inline shortcut), %ld different from add(mul)\n", n,
                  shortcut, bad);
    assert_int_equal(bad, 0);
    assert_true(shortcut > 100000);
    assert_true((n - shortcut) > 100000);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sin_cos),
        cmocka_unit_test(test_atan2),
        cmocka_unit_test(test_sqrt_div_mul),
        cmocka_unit_test(test_saturation_and_nan),
        cmocka_unit_test(test_conversion_rounds_to_nearest),
        cmocka_unit_test(test_add_sub_equivalence),
        cmocka_unit_test(test_mul_equivalence),
        cmocka_unit_test(test_div_equivalence),
        cmocka_unit_test(test_atan2_equivalence),
        cmocka_unit_test(test_sqrt_equivalence),
        cmocka_unit_test(test_rsqrt),
        cmocka_unit_test(test_mac_equivalence),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
