/**
 * @file fix_bench_kernels.c
 * @brief The EKF's covariance propagation as benchmark kernels: F P F^T (the covariance form of adcs_ekf.c) and F S
 *        (the same propagation of a square-root factor, P = S S^T, S lower-triangular, the process noise left out),
 *        each in two arithmetics:
 *        - in the build's flight scalar (adcs_real.h: Q23.40 for fix, binary32 for f32), with the same calls and
 *          the same order as the EKF's prediction (adcs_ekf.c: G = F P column by column, then the upper triangle
 *          of G F^T, F = Omega(w) written out per row);
 *        - in 32-bit q31 storage with 64-bit accumulators (CMSIS-DSP's arm_mat_mult_q31 convention), the candidate
 *          for the fixed-point core: F in Q1.30, P and G in Q(-15).46 (the EKF variances reach 1.0e-5 < 2^-15), S in
 *          Q(-7).38 (its entries reach 3.5e-3 < 2^-8); four 32 x 32 -> 64 products summed exactly, then rounded to
 *          nearest and saturated (counted).
 *        tools/fix_bench/run counts the instructions of each on the Cortex-M3 (fix, and f32 in soft-float) and on the
 *        Cortex-M4F (f32). The q31 kernels are a measurement of what the format would cost, not flight code.
 */
#include "adcs/adcs_real.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

#include "fix_bench.h"

/* F = Omega(w) by its seven numbers (c, psi, -psi), as ekf_omega_t. */
typedef struct {
    adcs_real_t c, p1, p2, p3, n1, n2, n3;
} kf_real_t;
typedef struct {
    int32_t c, p1, p2, p3, n1, n2, n3; /* Q1.30 */
} kf_q31_t;

static kf_real_t f_real[FIX_BENCH_K];
static adcs_cov_t p_real[FIX_BENCH_K][4][4];
static kf_q31_t f_q31[FIX_BENCH_K];
static int32_t p_q31[FIX_BENCH_K][4][4]; /* Q(-15).46 */
static adcs_real_t s_real[FIX_BENCH_K][4][4];
static int32_t s_q31[FIX_BENCH_K][4][4]; /* Q(-7).38 */
static double f_dbl[FIX_BENCH_K][4][4];
static double p_dbl[FIX_BENCH_K][4][4];
static double s_dbl[FIX_BENCH_K][4][4];
/* results of the timed phases, checked after them */
static adcs_cov_t c_real[FIX_BENCH_K][10];
static int32_t c_q31[FIX_BENCH_K][10];
static adcs_real_t fs_real_out[FIX_BENCH_K][4][4];
static int32_t fs_q31_out[FIX_BENCH_K][4][4];
static int32_t q31_sat; /* saturations of the q31 kernel (none expected: F is orthogonal, |C_ij| <= max C_ii) */

#define Q30 1073741824.0     /* 2^30: Q1.30 */
#define Q46 70368744177664.0 /* 2^46: Q(-15).46 */
#define Q38 274877906944.0   /* 2^38: Q(-7).38 */

static uint64_t krng = 0x2545F4914F6CDD1Du;
static double uniform(void) /* [0, 1) */
{
    krng ^= krng << 13;
    krng ^= krng >> 7;
    krng ^= krng << 17;
    return (double)(krng >> 11) * (1.0 / 9007199254740992.0);
}

static int32_t to_q(double x, double scale)
{
    const double y = x * scale;
    return (int32_t)(int64_t)((y < 0.0) ? (y - 0.5) : (y + 0.5));
}

/* |w| up to 0.25 rad/s, dt = 0.01 s: c = cos(x), psi = (dt/2) sinc(x) w, x = |w| dt / 2 (series, x < 2e-3);
 * S lower-triangular with diagonal 3.2e-5, 1e-4, .. 3.2e-3 and entries below it within +-s_ii / 4, P = S S^T:
 * variances 1e-9 .. 1.2e-5, correlations below 0.5. */
static void kernels_fill(void)
{
    for (int k = 0; k < FIX_BENCH_K; ++k) {
        double w[3];
        double w2 = 0.0;
        for (int i = 0; i < 3; ++i) {
            w[i] = (uniform() - 0.5) * 0.5;
            w2 += w[i] * w[i];
        }
        const double h = 0.005;
        const double x2 = w2 * h * h;
        const double c = 1.0 - x2 / 2.0 + x2 * x2 / 24.0;
        const double s = h * (1.0 - x2 / 6.0 + x2 * x2 / 120.0);
        const double o[7] = {c, w[0] * s, w[1] * s, w[2] * s, -w[0] * s, -w[1] * s, -w[2] * s};
        /* rows of ekf_fdot: (c, p3, n2, p1), (n3, c, p1, p2), (p2, n1, c, p3), (n1, n2, n3, c) */
        const int idx[4][4] = {{0, 3, 5, 1}, {6, 0, 1, 2}, {2, 4, 0, 3}, {4, 5, 6, 0}};
        for (int i = 0; i < 4; ++i) {
            for (int j = 0; j < 4; ++j) { f_dbl[k][i][j] = o[idx[i][j]]; }
        }
        f_real[k] = (kf_real_t){adcs_r(o[0]), adcs_r(o[1]), adcs_r(o[2]), adcs_r(o[3]), adcs_r(o[4]), adcs_r(o[5]),
                                adcs_r(o[6])};
        f_q31[k] = (kf_q31_t){to_q(o[0], Q30), to_q(o[1], Q30), to_q(o[2], Q30), to_q(o[3], Q30), to_q(o[4], Q30),
                              to_q(o[5], Q30), to_q(o[6], Q30)};
        for (int i = 0; i < 4; ++i) {
            const int m = (int)(uniform() * 5.0);
            double d = 3.1622776601683795e-5; /* sqrt(1e-9) */
            for (int n = 0; n < m; ++n) { d *= 3.1622776601683795; }
            for (int j = 0; j < 4; ++j) {
                s_dbl[k][i][j] = (j < i) ? ((uniform() - 0.5) * 0.5 * d) : ((j == i) ? d : 0.0);
            }
        }
        for (int i = 0; i < 4; ++i) {
            for (int j = 0; j < 4; ++j) {
                double x = 0.0;
                for (int n = 0; n < 4; ++n) { x += s_dbl[k][i][n] * s_dbl[k][j][n]; }
                p_dbl[k][i][j] = x;
                p_real[k][i][j] = adcs_cov_r(x);
                p_q31[k][i][j] = to_q(x, Q46);
                s_real[k][i][j] = adcs_r(s_dbl[k][i][j]);
                s_q31[k][i][j] = to_q(s_dbl[k][i][j], Q38);
            }
        }
    }
}

/* ekf_fdot of adcs_ekf.c: row i of F times x, the same calls in the same order. */
static inline adcs_real_t fdot_real(const kf_real_t *f, int i, adcs_real_t x0, adcs_real_t x1, adcs_real_t x2,
                                    adcs_real_t x3)
{
    adcs_real_t e;
    if (i == 0) {
        e = adcs_mac(f->p1, x3, adcs_mac(f->n2, x2, adcs_mac(f->p3, x1, adcs_mul(f->c, x0))));
    } else if (i == 1) {
        e = adcs_mac(f->p2, x3, adcs_mac(f->p1, x2, adcs_mac(f->c, x1, adcs_mul(f->n3, x0))));
    } else if (i == 2) {
        e = adcs_mac(f->p3, x3, adcs_mac(f->c, x2, adcs_mac(f->n1, x1, adcs_mul(f->p2, x0))));
    } else {
        e = adcs_mac(f->c, x3, adcs_mac(f->n3, x2, adcs_mac(f->n2, x1, adcs_mul(f->n1, x0))));
    }
    return e;
}

/* Round a 64-bit sum of Q1.30 x Q(-15).46 products to Q(-15).46: to nearest, ties up (floor((acc + 2^29) / 2^30);
 * GCC's >> of a negative int64 is arithmetic), then saturated to the int32 range and counted. One test of the high
 * word: r fits when r + 2^31 is below 2^32. */
static inline int32_t q31_round30(int64_t acc)
{
    const int64_t r = (acc + ((int64_t)1 << 29)) >> 30;
    int32_t out = (int32_t)r;
    if ((((uint64_t)r + 0x80000000u) >> 32) != 0u) {
        ++q31_sat;
        out = (r > 0) ? INT32_MAX : INT32_MIN;
    }
    return out;
}

static inline int32_t fdot_q31(const kf_q31_t *f, int i, int32_t x0, int32_t x1, int32_t x2, int32_t x3)
{
    int64_t a;
    if (i == 0) {
        a = (int64_t)f->c * x0 + (int64_t)f->p3 * x1 + (int64_t)f->n2 * x2 + (int64_t)f->p1 * x3;
    } else if (i == 1) {
        a = (int64_t)f->n3 * x0 + (int64_t)f->c * x1 + (int64_t)f->p1 * x2 + (int64_t)f->p2 * x3;
    } else if (i == 2) {
        a = (int64_t)f->p2 * x0 + (int64_t)f->n1 * x1 + (int64_t)f->c * x2 + (int64_t)f->p3 * x3;
    } else {
        a = (int64_t)f->n1 * x0 + (int64_t)f->n2 * x1 + (int64_t)f->n3 * x2 + (int64_t)f->c * x3;
    }
    return q31_round30(a);
}

/* Upper triangle of F P F^T, row by row (c[0..9] = (0,0) (0,1) (0,2) (0,3) (1,1) ... (3,3)), as ekf_predict. */
#define KERNEL_BODY(T, FDOT)                                                                                          \
    T g[4][4];                                                                                                        \
    for (int j = 0; j < 4; ++j) {                                                                                     \
        for (int i = 0; i < 4; ++i) { g[i][j] = FDOT(f, i, p[0][j], p[1][j], p[2][j], p[3][j]); }                     \
    }                                                                                                                 \
    int n = 0;                                                                                                        \
    for (int i = 0; i < 4; ++i) {                                                                                     \
        for (int j = i; j < 4; ++j) { c[n++] = FDOT(f, j, g[i][0], g[i][1], g[i][2], g[i][3]); }                      \
    }

__attribute__((noinline)) static void fpft_real(const kf_real_t *f, const adcs_cov_t p[4][4], adcs_cov_t c[10])
{
    KERNEL_BODY(adcs_cov_t, fdot_real)
}

__attribute__((noinline)) static void fpft_q31(const kf_q31_t *f, const int32_t p[4][4], int32_t c[10])
{
    KERNEL_BODY(int32_t, fdot_q31)
}

/* C = F S, column by column (as G = F P in ekf_predict). */
#define KERNEL_FS(FDOT)                                                                                               \
    for (int j = 0; j < 4; ++j) {                                                                                     \
        for (int i = 0; i < 4; ++i) { c[i][j] = FDOT(f, i, p[0][j], p[1][j], p[2][j], p[3][j]); }                     \
    }

__attribute__((noinline)) static void fs_real(const kf_real_t *f, const adcs_real_t p[4][4], adcs_real_t c[4][4])
{
    KERNEL_FS(fdot_real)
}

__attribute__((noinline)) static void fs_q31(const kf_q31_t *f, const int32_t p[4][4], int32_t c[4][4])
{
    KERNEL_FS(fdot_q31)
}

__attribute__((noinline)) static void fpft_nop(const void *f, const void *p, void *c)
{
    __asm__ volatile("" ::"r"(f), "r"(p), "r"(c) : "memory");
}

__attribute__((noinline)) void fix_bench_mark(int32_t phase) { __asm__ volatile("" ::"r"(phase) : "memory"); }

static uint64_t bits_of(const void *v, size_t n)
{
    uint64_t b = 0u;
    memcpy(&b, v, n);
    return b;
}

/* One timed phase: the kernel call over the K cases between two marks, nothing else in the loop. */
#define TIMED_PHASE(phase, call)                                                                                      \
    do {                                                                                                              \
        fix_bench_mark(phase);                                                                                        \
        for (int k = 0; k < FIX_BENCH_K; ++k) { call; }                                                               \
        fix_bench_mark((phase) + 100);                                                                                \
    } while (0)

/* Phases phase0 .. phase0 + 4: the empty call, F P F^T in the build's scalar and in q31, F S in both (the results
 * are checked after the phases). */
uint64_t fix_bench_kernels(int32_t phase0)
{
    kernels_fill();
    q31_sat = 0;
    TIMED_PHASE(phase0, fpft_nop(&f_real[k], p_real[k], c_real[k]));
    TIMED_PHASE(phase0 + 1, fpft_real(&f_real[k], (const adcs_cov_t(*)[4])p_real[k], c_real[k]));
    TIMED_PHASE(phase0 + 2, fpft_q31(&f_q31[k], (const int32_t(*)[4])p_q31[k], c_q31[k]));
    TIMED_PHASE(phase0 + 3, fs_real(&f_real[k], (const adcs_real_t(*)[4])s_real[k], fs_real_out[k]));
    TIMED_PHASE(phase0 + 4, fs_q31(&f_q31[k], (const int32_t(*)[4])s_q31[k], fs_q31_out[k]));
    uint64_t x = (uint64_t)q31_sat;
    for (int k = 0; k < FIX_BENCH_K; ++k) {
        for (int n = 0; n < 16; ++n) {
            if (n < 10) {
                x ^= (bits_of(&c_real[k][n], sizeof c_real[k][n]) + (uint64_t)n) ^ ((uint64_t)(uint32_t)c_q31[k][n] << 7);
            }
            x ^= (bits_of(&fs_real_out[k][n / 4][n % 4], sizeof(adcs_real_t)) << 1) ^
                 ((uint64_t)(uint32_t)fs_q31_out[k][n / 4][n % 4] << 13);
            x = (x << 1) | (x >> 63);
        }
    }
    return x;
}

/* Largest error of P' = F P F^T computed by each kernel in the run of fix_bench_kernels (for F S: P' = C C^T formed
 * in double from its result) against F P F^T in double from the unquantised operands, in err[4][2]: (absolute
 * [variance units], relative to the entry's scale sqrt(P'_ii P'_jj)) for F P F^T in the build's scalar, in q31, F S in
 * the build's scalar, in q31; operand quantisation included (host only). */
void fix_bench_kernel_errors(double err[4][2], int32_t *sat)
{
    for (int m = 0; m < 4; ++m) { err[m][0] = 0.0; err[m][1] = 0.0; }
    *sat = q31_sat;
    for (int k = 0; k < FIX_BENCH_K; ++k) {
        double e[4][4];
        double got[4][4][4]; /* [kernel][i][j] */
        for (int i = 0; i < 4; ++i) {
            for (int j = 0; j < 4; ++j) {
                e[i][j] = 0.0;
                for (int a = 0; a < 4; ++a) {
                    for (int b = 0; b < 4; ++b) { e[i][j] += f_dbl[k][i][a] * p_dbl[k][a][b] * f_dbl[k][j][b]; }
                }
                double sr = 0.0;
                double sq = 0.0;
                for (int n = 0; n < 4; ++n) {
                    sr += adcs_to_double(fs_real_out[k][i][n]) * adcs_to_double(fs_real_out[k][j][n]);
                    sq += ((double)fs_q31_out[k][i][n] / Q38) * ((double)fs_q31_out[k][j][n] / Q38);
                }
                got[2][i][j] = sr;
                got[3][i][j] = sq;
            }
        }
        int n = 0;
        for (int i = 0; i < 4; ++i) {
            for (int j = i; j < 4; ++j) {
                got[0][i][j] = adcs_cov_to_double(c_real[k][n]);
                got[1][i][j] = (double)c_q31[k][n] / Q46;
                ++n;
                const double scale = sqrt(e[i][i] * e[j][j]);
                for (int m = 0; m < 4; ++m) {
                    const double d = fabs(got[m][i][j] - e[i][j]);
                    err[m][0] = (d > err[m][0]) ? d : err[m][0];
                    err[m][1] = ((d / scale) > err[m][1]) ? (d / scale) : err[m][1];
                }
            }
        }
    }
}
