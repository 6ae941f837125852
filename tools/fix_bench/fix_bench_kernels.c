/**
 * @file fix_bench_kernels.c
 * @brief The EKF's covariance arithmetic as benchmark kernels: F P F^T (the covariance form of adcs_ekf.c), F S
 *        (the same propagation of a square-root factor, P = S S^T, S lower-triangular, the process noise left out),
 *        and the two steps a square-root filter has in their place: the time update with the process noise,
 *        S- = tria([F S, Q^1/2]) (Householder reflections from the right, a lower-triangular factor back), and the
 *        measurement update with H = I and R diagonal, four scalar updates of Potter's form
 *        (S <- S - gamma (S t) t^T, t = S^T e_i / sqrt(a), a = P_ii + r_i, gamma = 1 / (1 + sqrt(r_i / a))),
 *        and the same two steps of a UD filter (P = U D U^T, U unit upper-triangular): Bierman's measurement update
 *        and Thornton's time update (modified weighted Gram-Schmidt), divisions and no square roots,
 *        each in two arithmetics:
 *        - in the build's flight scalar (adcs_real.h: Q23.40 for fix, binary32 for f32), with the same calls and
 *          the same order as the EKF's prediction (adcs_ekf.c: G = F P column by column, then the upper triangle
 *          of G F^T, F = Omega(w) written out per row);
 *        - in 32-bit q31 storage with 64-bit accumulators (CMSIS-DSP's arm_mat_mult_q31 convention), the candidate
 *          for the fixed-point core: F in Q1.30, P and G in Q(-15).46 (the EKF variances reach 1.0e-5 < 2^-15), S in
 *          Q(-7).38 (its entries reach 3.5e-3 < 2^-8); four 32 x 32 -> 64 products summed exactly, then rounded to
 *          nearest and saturated (counted). The two square-root steps keep S, sqrt(r_i) and sqrt(Q_i) in Q(-6).37
 *          (a row norm of [F S, Q^1/2] reaches 5e-3; one bit of headroom), their sums of squares exact in 64 bits
 *          (Q(-12).74), the unit vectors t and the Householder vectors in Q1.30 and Q2.29; the square roots and
 *          reciprocals are block-floating: CLZ normalisation, a 96-entry table and two Newton steps in 32 x 32 -> 64
 *          products (1/sqrt), a hardware UDIV estimate and one Newton step (1/x). The UD steps keep U and W in Q6.25,
 *          D in Q(-15).46 and the innovation variances exact in 64 bits, with block-floating quotients.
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
static int32_t q31_sat; /* saturations of the q31 kernels (none expected: F is orthogonal, |C_ij| <= max C_ii) */
/* the square-root steps: S in Q(-6).37, sqrt(r_i) and sqrt(Q_i) of adcs_ekf_params_default */
static const double r_dbl[4] = {3.3847e-7, 3.3847e-7, 1.0154e-5, 1.1458e-11}; /* R_diag [001 4.2] */
static const double qn_dbl[4] = {1.3538e-12, 1.3538e-12, 2.1662e-11, 0.0}; /* Q_diag [001 4.1] */
static adcs_real_t sr_real[4];
static adcs_real_t sqn_real[4];
static int32_t sr_q31[4];
static int32_t sqn_q31[4];
static int32_t s37_q31[FIX_BENCH_K][4][4];
static adcs_real_t pu_real_out[FIX_BENCH_K][4][4]; /* S+ of the measurement update */
static int32_t pu_q31_out[FIX_BENCH_K][4][4];
static adcs_real_t tr_real_out[FIX_BENCH_K][4][4]; /* S- of the time update */
static int32_t tr_q31_out[FIX_BENCH_K][4][4];
static uint32_t rsqrt_tab[96]; /* 1/sqrt(X) at the middle of X in [(32 + n) / 128, (33 + n) / 128), Q2.30 */
/* the UD steps: P = U D U^T, U unit upper-triangular in Q6.25 (its entries reach 30), D, Q and the updates' v, b in
 * Q(-15).46, r and the innovation variances alpha in 64 bits (Q(-8).71, exact sums of Q46 x Q25 products) */
static double u_dbl[FIX_BENCH_K][4][4];
static double d_dbl[FIX_BENCH_K][4];
static adcs_real_t u_real[FIX_BENCH_K][4][4];
static adcs_cov_t d_real[FIX_BENCH_K][4];
static int32_t u_q31[FIX_BENCH_K][4][4];
static int32_t d_q31[FIX_BENCH_K][4];
static adcs_cov_t r_cov[4];
static adcs_cov_t qn_cov[4];
static int64_t r_q71[4];
static int32_t qn_q46[4];
static adcs_real_t um_real_out[FIX_BENCH_K][4][4]; /* U+, D+ of the measurement update */
static adcs_cov_t dm_real_out[FIX_BENCH_K][4];
static int32_t um_q31_out[FIX_BENCH_K][4][4];
static int32_t dm_q31_out[FIX_BENCH_K][4];
static adcs_real_t ut_real_out[FIX_BENCH_K][4][4]; /* U-, D- of the time update */
static adcs_cov_t dt_real_out[FIX_BENCH_K][4];
static int32_t ut_q31_out[FIX_BENCH_K][4][4];
static int32_t dt_q31_out[FIX_BENCH_K][4];

#define Q30 1073741824.0     /* 2^30: Q1.30 */
#define Q46 70368744177664.0 /* 2^46: Q(-15).46 */
#define Q38 274877906944.0   /* 2^38: Q(-7).38 */
#define Q37 137438953472.0   /* 2^37: Q(-6).37 */
#define Q25 33554432.0        /* 2^25: Q6.25 */
#define Q71 2361183241434822606848.0 /* 2^71 */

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

/* sqrt(x), 0 <= x < 1, for the set-up in double without libm (the bare-metal images link none): x scaled by 4^k
 * into [1/4, 1) (exact), Newton from 1 (above the root) until it stops decreasing, the root scaled back. */
static double sqrt_newton(double x)
{
    double m = x;
    double scale = 1.0;
    for (int k = 0; (k < 600) && (m > 0.0) && (m < 0.25); ++k) {
        m *= 4.0;
        scale *= 0.5;
    }
    double y = 1.0;
    for (int n = 0; (n < 64) && (m > 0.0); ++n) {
        const double z = 0.5 * (y + m / y);
        if (!(z < y)) { break; }
        y = z;
    }
    return (m > 0.0) ? (y * scale) : 0.0;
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
                s37_q31[k][i][j] = to_q(s_dbl[k][i][j], Q37);
            }
        }
    }
    for (int i = 0; i < 4; ++i) {
        const double sr = sqrt_newton(r_dbl[i]);
        const double sq = sqrt_newton(qn_dbl[i]);
        sr_real[i] = adcs_r(sr);
        sqn_real[i] = adcs_r(sq);
        sr_q31[i] = to_q(sr, Q37);
        sqn_q31[i] = to_q(sq, Q37);
    }
    for (int k = 0; k < FIX_BENCH_K; ++k) {
        /* P = U D U^T from the last column back: d_j = P_jj - sum_{m>j} d_m U_jm^2, U_ij = (P_ij - sum_{m>j} d_m U_im
         * U_jm) / d_j */
        for (int j = 3; j >= 0; --j) {
            double d = p_dbl[k][j][j];
            for (int m = j + 1; m < 4; ++m) { d -= d_dbl[k][m] * u_dbl[k][j][m] * u_dbl[k][j][m]; }
            d_dbl[k][j] = d;
            u_dbl[k][j][j] = 1.0;
            for (int i = 0; i < 4; ++i) {
                if (i < j) {
                    double x = p_dbl[k][i][j];
                    for (int m = j + 1; m < 4; ++m) { x -= d_dbl[k][m] * u_dbl[k][i][m] * u_dbl[k][j][m]; }
                    u_dbl[k][i][j] = x / d;
                } else if (i > j) {
                    u_dbl[k][i][j] = 0.0;
                }
            }
        }
        for (int i = 0; i < 4; ++i) {
            d_real[k][i] = adcs_cov_r(d_dbl[k][i]);
            d_q31[k][i] = to_q(d_dbl[k][i], Q46);
            for (int j = 0; j < 4; ++j) {
                u_real[k][i][j] = adcs_r(u_dbl[k][i][j]);
                u_q31[k][i][j] = to_q(u_dbl[k][i][j], Q25);
            }
        }
    }
    for (int i = 0; i < 4; ++i) {
        r_cov[i] = adcs_cov_r(r_dbl[i]);
        qn_cov[i] = adcs_cov_r(qn_dbl[i]);
        r_q71[i] = (int64_t)(r_dbl[i] * Q71 + 0.5);
        qn_q46[i] = to_q(qn_dbl[i], Q46);
    }
    for (int n = 0; n < 96; ++n) {
        rsqrt_tab[n] = (uint32_t)to_q(1.0 / sqrt_newton(((double)n + 32.5) / 128.0), 1073741824.0);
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

/* q31 helpers. acc / 2^sh rounded to nearest, ties up: floor((acc + 2^(sh-1)) / 2^sh) (GCC's >> of a negative int64
 * is arithmetic; a constant sh folds). */
static inline int64_t q_rnd(int64_t acc, int sh) { return (acc + ((int64_t)1 << (sh - 1))) >> sh; }

/* An int64 saturated to int32, the saturation counted. One test of the high word: r fits when r + 2^31 is below
 * 2^32. */
static inline int32_t q31_sat64(int64_t r)
{
    int32_t out = (int32_t)r;
    if ((((uint64_t)r + 0x80000000u) >> 32) != 0u) {
        ++q31_sat;
        out = (r > 0) ? INT32_MAX : INT32_MIN;
    }
    return out;
}

/* The empty asm makes a value a 32-bit register for the compiler. The square-root steps multiply their saturated
 * results again: without it GCC keeps the int64 a value was saturated from and multiplies it 64 x 64 (MUL, MLA,
 * UMULL) where SMULL does. The propagation kernels' dot products do not, and cost more with it (666 instructions
 * against 631 for F P F^T). */
static inline int32_t q31_reg(int32_t v)
{
    __asm__("" : "+r"(v));
    return v;
}

/* The square-root steps' rounding: acc / 2^sh rounded, saturated; and s - p / 2^sh with the product rounded the same
 * way (the same as rounding (s 2^sh - p) / 2^sh), saturated. */
static inline int32_t q31_round(int64_t acc, int sh) { return q31_reg(q31_sat64(q_rnd(acc, sh))); }
static inline int32_t q31_sub_round(int32_t s, int64_t p, int sh)
{
    return q31_reg(q31_sat64((int64_t)s - q_rnd(p, sh)));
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
    return q31_sat64(q_rnd(a, 30)); /* Q1.30 x Q(-15).46 (or Q(-7).38) products back to the format of x */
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

/* Potter's measurement update with H = I and R = diag(sr^2), the four components one after the other (R diagonal:
 * the sequence gives the batch update), S square (not kept triangular): for component i, f = S^T e_i (row i of S),
 * a = |f|^2 + r_i (the innovation variance), t = f / sqrt(a), gamma = 1 / (1 + sqrt(r_i / a)), S <- S - gamma (S t)
 * t^T, so that S+ S+^T = P - P e_i e_i^T P / a. Each row j of S needs only row j: u_j = S_j . t, then S_j. */
__attribute__((noinline)) static void potter_real(const adcs_real_t s_in[4][4], const adcs_real_t sr[4],
                                                  adcs_real_t s[4][4])
{
    for (int j = 0; j < 4; ++j) {
        for (int k = 0; k < 4; ++k) { s[j][k] = s_in[j][k]; }
    }
    for (int i = 0; i < 4; ++i) {
        adcs_real_t a = adcs_mul(sr[i], sr[i]);
        for (int k = 0; k < 4; ++k) { a = adcs_mac(s[i][k], s[i][k], a); }
        const adcs_real_t rs = adcs_rsqrt(a);
        adcs_real_t t[4];
        for (int k = 0; k < 4; ++k) { t[k] = adcs_mul(s[i][k], rs); }
        const adcs_real_t g = adcs_div(adcs_r(1.0), adcs_add(adcs_r(1.0), adcs_mul(sr[i], rs)));
        for (int j = 0; j < 4; ++j) {
            adcs_real_t u = adcs_mul(s[j][0], t[0]);
            for (int k = 1; k < 4; ++k) { u = adcs_mac(s[j][k], t[k], u); }
            const adcs_real_t v = adcs_mul(g, u);
            for (int k = 0; k < 4; ++k) { s[j][k] = adcs_sub(s[j][k], adcs_mul(v, t[k])); }
        }
    }
}

/* The pre-array A = [F S, diag(sq)] of the time update (F S column by column, as KERNEL_FS); the UD time update's
 * W = [F U, I] with sq = 1. */
#define KERNEL_PREARRAY(FDOT, ZERO)                                                                                   \
    for (int j = 0; j < 4; ++j) {                                                                                     \
        for (int i = 0; i < 4; ++i) { a[i][j] = FDOT(f, i, p[0][j], p[1][j], p[2][j], p[3][j]); }                     \
    }                                                                                                                 \
    for (int i = 0; i < 4; ++i) {                                                                                     \
        for (int j = 0; j < 4; ++j) { a[i][4 + j] = (i == j) ? sq[i] : (ZERO); }                                      \
    }

/* Time update of the factor: L lower-triangular with L L^T = A A^T, A = [F S, diag(sq)] (4 x 8), by Householder
 * reflections from the right. Reflection i zeroes row i right of column i: sigma = |A_i,i..7|, u = A_i,i..7 with
 * u_i = A_ii + sign(A_ii) sigma, scaled to w = u / sqrt(sigma (sigma + |A_ii|)) (|w|^2 = 2, |w_k| <= sqrt 2), and
 * rows r > i <- A_r - (A_r . w) w; row i becomes (-sign(A_ii) sigma, 0, ..). Column i of the rows below is final
 * after it. A zero row (a factor of rank < 4: the tangent form's P q = 0) is left as it is. */
__attribute__((noinline)) static void tria_real(const kf_real_t *f, const adcs_real_t p[4][4], const adcs_real_t sq[4],
                                                adcs_real_t l[4][4])
{
    adcs_real_t a[4][8];
    KERNEL_PREARRAY(fdot_real, adcs_r(0.0))
    for (int i = 0; i < 4; ++i) {
        adcs_real_t s2 = adcs_mul(a[i][i], a[i][i]);
        for (int k = i + 1; k < 8; ++k) { s2 = adcs_mac(a[i][k], a[i][k], s2); }
        adcs_real_t lii = adcs_r(0.0);
        if (s2 > adcs_r(0.0)) {
            const adcs_real_t sigma = adcs_sqrt(s2);
            const adcs_real_t aii = a[i][i];
            const adcs_real_t sg = (aii < adcs_r(0.0)) ? adcs_neg(sigma) : sigma;
            const adcs_real_t rs = adcs_rsqrt(adcs_mul(sigma, adcs_add(sigma, adcs_abs(aii))));
            adcs_real_t w[8];
            w[i] = adcs_mul(adcs_add(aii, sg), rs);
            for (int k = i + 1; k < 8; ++k) { w[k] = adcs_mul(a[i][k], rs); }
            for (int r = i + 1; r < 4; ++r) {
                adcs_real_t tau = adcs_mul(a[r][i], w[i]);
                for (int k = i + 1; k < 8; ++k) { tau = adcs_mac(a[r][k], w[k], tau); }
                for (int k = i; k < 8; ++k) { a[r][k] = adcs_sub(a[r][k], adcs_mul(tau, w[k])); }
            }
            lii = adcs_neg(sg);
        }
        l[i][i] = lii;
        for (int r = i + 1; r < 4; ++r) {
            l[r][i] = a[r][i];
            l[i][r] = adcs_r(0.0);
        }
    }
}

/* x^(-1/2) of an int64 x > 0 in block-floating form: x << n = m in [2^62, 2^64) (n even), X = (m >> 32) / 2^32 in
 * [1/4, 1); y = X^(-1/2) in Q2.30 (clamped below 2^31: y = 2 only at X = 1/4 exactly), from the table and two Newton
 * steps y <- y (3 - X y^2) / 2 (relative error 7.8e-3 -> 9e-5 -> 1.2e-8); xm = m >> 32 too, for sqrt(X) = X y.
 * A value v with |v| < 2^(32 - n/2) (|v| <= sqrt(x): the sum of squares' own terms) keeps its bits shifted left by
 * n/2 - 1, so v x^(-1/2) is the constant-shift product ((v << (n/2 - 1)) y) >> c. */
typedef struct {
    int32_t y;   /* X^(-1/2), Q2.30 */
    uint32_t xm; /* X, Q0.32 */
    int32_t h;   /* n / 2 - 1, the left shift of the values scaled by x^(-1/2) */
} q_rsqrt_t;

/* v << h without the undefined left shift of a negative value (GCC converts to int32 modulo 2^32). */
static inline int32_t q_shl(int32_t v, int32_t h) { return (int32_t)((uint32_t)v << h); }

/* x >= 2^62 (n = 0) is outside the formats of the kernels (a variance above 2.4e-4): counted as a saturation, with
 * h = 0 (the scaled values then off by 2). */
static inline q_rsqrt_t q_rsqrt64(uint64_t x)
{
    const int32_t n = (int32_t)__builtin_clzll(x) & ~1;
    if (n == 0) { ++q31_sat; }
    const uint32_t xm = (uint32_t)((x << n) >> 32);
    uint32_t y = rsqrt_tab[(xm >> 25) - 32u];
    for (int it = 0; it < 2; ++it) {
        const uint32_t xy = (uint32_t)(((uint64_t)xm * y) >> 32);           /* X y, Q2.30 */
        const uint32_t h = (uint32_t)(((uint64_t)xy * y) >> 30);            /* X y^2 ~ 1, Q2.30 */
        y = (uint32_t)(((uint64_t)y * (0xC0000000u - h)) >> 31);            /* y (3 - X y^2) / 2 */
    }
    return (q_rsqrt_t){(y > 0x7FFFFFFFu) ? INT32_MAX : (int32_t)y, xm, (n > 0) ? ((n >> 1) - 1) : 0};
}

/* 1/d for d in [1, 2] (Q1.30) in Q1.30: the UDIV estimate 2^46 / (d >> 14) (17 bits), one Newton step g (2 - d g). */
static inline int32_t q_recip12(uint32_t d)
{
    const uint32_t g0 = (0xFFFFFFFFu / (d >> 14)) << 14;
    const uint32_t dg = (uint32_t)(((uint64_t)d * g0) >> 30);             /* d g ~ 1, Q1.30 */
    return (int32_t)(((uint64_t)g0 * (0x80000000u - dg)) >> 30);
}

/* potter_real in q31: S, f and sqrt(r_i) in Q(-6).37, a in Q(-12).74 (exact), t and gamma in Q1.30 (|t_k| <= 1,
 * gamma in [1/2, 1]). With a = X 2^(-10-n) (q_rsqrt64's X and n), a^(-1/2) = y 2^(n/2 - 25), so a Q37 value v
 * times a^(-1/2) in Q30 is v y 2^(n/2 - 32) = ((v << (n/2 - 1)) y) >> 31 (|f_k|, sqrt(r_i) <= sqrt(a)). */
__attribute__((noinline)) static void potter_q31(const int32_t s_in[4][4], const int32_t sr[4], int32_t s[4][4])
{
    for (int j = 0; j < 4; ++j) {
        for (int k = 0; k < 4; ++k) { s[j][k] = s_in[j][k]; }
    }
    for (int i = 0; i < 4; ++i) {
        int64_t a = (int64_t)sr[i] * sr[i];
        for (int k = 0; k < 4; ++k) { a += (int64_t)s[i][k] * s[i][k]; }
        const q_rsqrt_t rs = q_rsqrt64((uint64_t)a); /* a >= r_i > 0 */
        int32_t t[4];
        for (int k = 0; k < 4; ++k) { t[k] = q31_round((int64_t)q_shl(s[i][k], rs.h) * rs.y, 31); }
        const int32_t rho = q31_round((int64_t)q_shl(sr[i], rs.h) * rs.y, 31); /* sqrt(r_i / a) in (0, 1] */
        const int32_t g = q_recip12((uint32_t)rho + 0x40000000u);
        for (int j = 0; j < 4; ++j) {
            const int32_t u = q31_round((int64_t)s[j][0] * t[0] + (int64_t)s[j][1] * t[1] + (int64_t)s[j][2] * t[2] +
                                            (int64_t)s[j][3] * t[3], 30);
            const int32_t v = q31_round((int64_t)g * u, 30); /* |v| <= |u|: gamma <= 1 */
            for (int k = 0; k < 4; ++k) { s[j][k] = q31_sub_round(s[j][k], (int64_t)v * t[k], 30); }
        }
    }
}

/* tria_real in q31: A in Q(-6).37, sigma^2 and sigma (sigma + |A_ii|) in Q(-12).74 (exact), w in Q2.29. sigma =
 * sqrt(X) 2^(32 - n/2) in Q37 with sqrt(X) = X y (Q2.30); w_k = u_k (sigma (sigma + |A_ii|))^(-1/2) =
 * u_k y 2^(n/2 - 33) in Q29 = ((u_k << (n/2 - 1)) y) >> 32: in 32 bits for |u_k| <= sigma (k > i), in 64 for
 * u_i = A_ii + sign(A_ii) sigma (|u_i| <= 2 sigma may pass 2^31; |w_i| <= sqrt 2 bounds the product). */
__attribute__((noinline)) static void tria_q31(const kf_q31_t *f, const int32_t p[4][4], const int32_t sq[4],
                                               int32_t l[4][4])
{
    int32_t a[4][8];
    KERNEL_PREARRAY(fdot_q31, 0)
    for (int i = 0; i < 4; ++i) {
        int64_t s2 = (int64_t)a[i][i] * a[i][i];
        for (int k = i + 1; k < 8; ++k) { s2 += (int64_t)a[i][k] * a[i][k]; }
        int32_t lii = 0;
        if (s2 > 0) {
            const q_rsqrt_t r2 = q_rsqrt64((uint64_t)s2);
            const uint32_t z = (uint32_t)(((uint64_t)r2.xm * (uint32_t)r2.y) >> 32); /* sqrt(X), Q2.30 */
            /* sigma = z 2^(1 - h) in Q37 (h = n/2 - 1) */
            const int32_t sigma = (r2.h > 1) ? q31_round((int64_t)z, r2.h - 1) : q31_round((int64_t)z << (2 - r2.h), 1);
            const int32_t aii = a[i][i];
            const int32_t sg = (aii < 0) ? -sigma : sigma;
            const uint32_t mag = (uint32_t)sigma + ((aii < 0) ? (uint32_t)(-(int64_t)aii) : (uint32_t)aii);
            const q_rsqrt_t re = q_rsqrt64((uint64_t)(uint32_t)sigma * mag); /* >= sigma^2 > 0 */
            int32_t w[8];
            const int64_t ui = (int64_t)((uint64_t)((int64_t)aii + sg) << re.h);
            w[i] = q31_round(ui * re.y, 32);
            for (int k = i + 1; k < 8; ++k) { w[k] = q31_round((int64_t)q_shl(a[i][k], re.h) * re.y, 32); }
            for (int r = i + 1; r < 4; ++r) {
                int64_t acc = (int64_t)a[r][i] * w[i];
                for (int k = i + 1; k < 8; ++k) { acc += (int64_t)a[r][k] * w[k]; }
                const int32_t tau = q31_round(acc, 29);
                for (int k = i; k < 8; ++k) { a[r][k] = q31_sub_round(a[r][k], (int64_t)tau * w[k], 29); }
            }
            lii = -sg;
        }
        l[i][i] = lii;
        for (int r = i + 1; r < 4; ++r) {
            l[r][i] = a[r][i];
            l[i][r] = 0;
        }
    }
}

/* Bierman's measurement update of P = U D U^T with H = I and R diagonal, the four components one after the other.
 * Component i: f = U^T e_i (row i of U: f_j = U_ij for j >= i, 0 below), v = D f, alpha_(i-1) = r_i; for j = i .. 3:
 * alpha_j = alpha_(j-1) + v_j f_j, d_j <- d_j alpha_(j-1) / alpha_j, lambda = -f_j / alpha_(j-1), and for every
 * column k < j: U_kj <- U_kj + b_k lambda, b_k <- b_k + U_kj (before) v_j; then b_j = v_j. (b is 0 until j = i, so
 * U changes only for j > i.) One division by each alpha_j: 4 + 3 + 2 + 1 per update. */
__attribute__((noinline)) static void ud_meas_real(const adcs_real_t u_in[4][4], const adcs_cov_t d_in[4],
                                                   const adcs_cov_t r[4], adcs_real_t u[4][4], adcs_cov_t d[4])
{
    for (int j = 0; j < 4; ++j) {
        d[j] = d_in[j];
        for (int k = 0; k < 4; ++k) { u[j][k] = u_in[j][k]; }
    }
    for (int i = 0; i < 4; ++i) {
        adcs_cov_t b[4] = {adcs_cov_r(0.0), adcs_cov_r(0.0), adcs_cov_r(0.0), adcs_cov_r(0.0)};
        adcs_cov_t alpha = r[i];
        for (int j = i; j < 4; ++j) {
            const adcs_real_t f = u[i][j];
            const adcs_cov_t v = adcs_mul(d[j], f);
            const adcs_cov_t ap = alpha;
            alpha = adcs_mac(v, f, ap);
            d[j] = adcs_mul(d[j], adcs_div(ap, alpha));
            if (j > i) {
                const adcs_real_t lambda = adcs_neg(adcs_div(f, ap));
                for (int k = 0; k < j; ++k) {
                    const adcs_real_t ukj = u[k][j];
                    u[k][j] = adcs_mac(b[k], lambda, ukj);
                    b[k] = adcs_mac(ukj, v, b[k]);
                }
            } else {
                for (int k = 0; k < j; ++k) { b[k] = adcs_mul(u[k][j], v); }
            }
            b[j] = v;
        }
    }
}

/* Thornton's time update of P = U D U^T: W = [F U, I] (4 x 8) with the weights D~ = (D, Q), so that P- = W D~ W^T,
 * made D~-orthogonal row by row from the last (modified weighted Gram-Schmidt): for j = 3 .. 0, c = D~ W_j,
 * d-_j = W_j . c, and for every row i < j, U-_ij = (W_i . c) / d-_j, W_i <- W_i - U-_ij W_j. One division by each
 * d-_j, j = 1 .. 3. A zero d-_j (a factor of rank < 4) leaves the column at 0. */
__attribute__((noinline)) static void ud_time_real(const kf_real_t *f, const adcs_real_t p[4][4],
                                                   const adcs_cov_t dd[4], const adcs_cov_t qn[4], adcs_real_t u[4][4],
                                                   adcs_cov_t d[4])
{
    adcs_real_t a[4][8];
    const adcs_real_t sq[4] = {adcs_r(1.0), adcs_r(1.0), adcs_r(1.0), adcs_r(1.0)}; /* W = [F U, I] */
    KERNEL_PREARRAY(fdot_real, adcs_r(0.0))
    for (int j = 3; j >= 0; --j) {
        adcs_cov_t c[8];
        for (int k = 0; k < 4; ++k) {
            c[k] = adcs_mul(dd[k], a[j][k]);
            c[4 + k] = adcs_mul(qn[k], a[j][4 + k]);
        }
        adcs_cov_t dn = adcs_mul(a[j][0], c[0]);
        for (int k = 1; k < 8; ++k) { dn = adcs_mac(a[j][k], c[k], dn); }
        d[j] = dn;
        u[j][j] = adcs_r(1.0);
        for (int i = 0; i < j; ++i) {
            adcs_real_t uij = adcs_r(0.0);
            if (dn > adcs_cov_r(0.0)) {
                adcs_cov_t s = adcs_mul(a[i][0], c[0]);
                for (int k = 1; k < 8; ++k) { s = adcs_mac(a[i][k], c[k], s); }
                uij = adcs_div(s, dn);
                for (int k = 0; k < 8; ++k) { a[i][k] = adcs_sub(a[i][k], adcs_mul(uij, a[j][k])); }
            }
            u[i][j] = uij;
            u[j][i] = adcs_r(0.0);
        }
    }
}

/* x = top 2^(32 - n) for 0 < x < 2^63: top = the leading 31 bits of x, in [2^30, 2^31) (truncated). */
typedef struct {
    uint32_t top;
    int32_t n;
} q_norm_t;
static inline q_norm_t q_norm64(uint64_t x)
{
    const int32_t n = (int32_t)__builtin_clzll(x) - 1;
    return (q_norm_t){(uint32_t)((x << n) >> 32), n};
}

/* 1/x of an int64 x > 0 in block-floating form: g = 2^60 / top in Q1.30 (q_recip12), 1/x = g 2^(n - 92). */
typedef struct {
    int32_t g;
    int32_t n;
} q_recip_t;
static inline q_recip_t q_recip64(int64_t x)
{
    const q_norm_t m = q_norm64((uint64_t)x);
    return (q_recip_t){q_recip12(m.top), m.n};
}

/* num / x, x given by its q_recip_t, as an int32 2^(-e) times the exact quotient of the two integers: with
 * num = top_num 2^(32 - n_num), num / x = top_num g 2^(n_x - n_num - 60), so the result is (top_num g) >> (60 + n_num -
 * n_x - e), rounded, saturated (a shift <= 0 is a quotient outside the format, counted). */
static inline int32_t q_quot(int64_t num, q_recip_t rx, int32_t e)
{
    if (num == 0) { return 0; }
    const uint64_t a = (num < 0) ? (uint64_t)(-num) : (uint64_t)num;
    const q_norm_t m = q_norm64(a);
    const int32_t sh = 60 + m.n - rx.n - e;
    int64_t q;
    if (sh <= 0) {
        ++q31_sat;
        q = INT32_MAX;
    } else if (sh >= 63) {
        q = 0;
    } else {
        q = q_rnd((int64_t)((uint64_t)m.top * (uint32_t)rx.g), sh);
    }
    return q31_reg(q31_sat64((num < 0) ? -q : q));
}

/* ud_meas_real in q31: U and f in Q6.25, D, v and b in Q(-15).46, alpha exact in Q(-8).71 (r in it, plus the
 * Q46 x Q25 products v_j f_j); the ratio alpha_(j-1) / alpha_j in Q1.30; the term b_k lambda = -(b_k f_j) / alpha_(j-1)
 * straight to Q25 with one reciprocal of alpha_(j-1) per j. */
__attribute__((noinline)) static void ud_meas_q31(const int32_t u_in[4][4], const int32_t d_in[4], const int64_t r[4],
                                                  int32_t u[4][4], int32_t d[4])
{
    for (int j = 0; j < 4; ++j) {
        d[j] = d_in[j];
        for (int k = 0; k < 4; ++k) { u[j][k] = u_in[j][k]; }
    }
    for (int i = 0; i < 4; ++i) {
        int32_t b[4] = {0, 0, 0, 0};
        int64_t alpha = r[i];
        q_recip_t rp = q_recip64(alpha);
        for (int j = i; j < 4; ++j) {
            const int32_t f = u[i][j];
            const int32_t v = q31_round((int64_t)d[j] * f, 25);
            const int64_t ap = alpha;
            alpha = ap + (int64_t)v * f;
            const q_recip_t ra = q_recip64(alpha);
            d[j] = q31_round((int64_t)d[j] * q_quot(ap, ra, 30), 30);
            if (j > i) {
                for (int k = 0; k < j; ++k) {
                    const int32_t ukj = u[k][j];
                    /* b_k f_j (Q71) / alpha_(j-1) (Q71) in Q25 */
                    u[k][j] = q31_sat64((int64_t)ukj - q_quot((int64_t)b[k] * f, rp, 25));
                    b[k] = q31_sat64((int64_t)b[k] + q_rnd((int64_t)ukj * v, 25));
                }
            } else {
                for (int k = 0; k < j; ++k) { b[k] = q31_round((int64_t)u[k][j] * v, 25); }
            }
            b[j] = v;
            rp = ra;
        }
    }
}

/* ud_time_real in q31: W in Q6.25 (F U from fdot_q31, Q1.30 x Q25), D~ in Q(-15).46, c = D~ W_j in Q(-11).42, the
 * sums W_i . c exact in Q(-4).67; U-_ij = (W_i . c) / (W_j . c) from the two exact sums (q_quot), d-_j rounded to
 * Q46. */
__attribute__((noinline)) static void ud_time_q31(const kf_q31_t *f, const int32_t p[4][4], const int32_t dd[4],
                                                  const int32_t qn[4], int32_t u[4][4], int32_t d[4])
{
    int32_t a[4][8];
    const int32_t sq[4] = {(int32_t)Q25, (int32_t)Q25, (int32_t)Q25, (int32_t)Q25}; /* W = [F U, I], Q25 */
    KERNEL_PREARRAY(fdot_q31, 0)
    for (int j = 3; j >= 0; --j) {
        int32_t c[8];
        for (int k = 0; k < 4; ++k) {
            c[k] = q31_round((int64_t)dd[k] * a[j][k], 29);
            c[4 + k] = q31_round((int64_t)qn[k] * a[j][4 + k], 29);
        }
        int64_t dn = 0;
        for (int k = 0; k < 8; ++k) { dn += (int64_t)a[j][k] * c[k]; }
        d[j] = q31_round(dn, 21);
        u[j][j] = (int32_t)Q25;
        const q_recip_t rd = (dn > 0) ? q_recip64(dn) : (q_recip_t){0, 0};
        for (int i = 0; i < j; ++i) {
            int32_t uij = 0;
            if (dn > 0) {
                int64_t s = 0;
                for (int k = 0; k < 8; ++k) { s += (int64_t)a[i][k] * c[k]; }
                uij = q_quot(s, rd, 25);
                for (int k = 0; k < 8; ++k) { a[i][k] = q31_sub_round(a[i][k], (int64_t)uij * a[j][k], 25); }
            }
            u[i][j] = uij;
            u[j][i] = 0;
        }
    }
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

/* Phases phase0 .. phase0 + 12: the empty call, F P F^T in the build's scalar and in q31, F S, the square-root
 * measurement update, the square-root time update, the UD measurement update and the UD time update in both (the
 * results are checked after the phases). */
uint64_t fix_bench_kernels(int32_t phase0)
{
    kernels_fill();
    q31_sat = 0;
    TIMED_PHASE(phase0, fpft_nop(&f_real[k], p_real[k], c_real[k]));
    TIMED_PHASE(phase0 + 1, fpft_real(&f_real[k], (const adcs_cov_t(*)[4])p_real[k], c_real[k]));
    TIMED_PHASE(phase0 + 2, fpft_q31(&f_q31[k], (const int32_t(*)[4])p_q31[k], c_q31[k]));
    TIMED_PHASE(phase0 + 3, fs_real(&f_real[k], (const adcs_real_t(*)[4])s_real[k], fs_real_out[k]));
    TIMED_PHASE(phase0 + 4, fs_q31(&f_q31[k], (const int32_t(*)[4])s_q31[k], fs_q31_out[k]));
    TIMED_PHASE(phase0 + 5, potter_real((const adcs_real_t(*)[4])s_real[k], sr_real, pu_real_out[k]));
    TIMED_PHASE(phase0 + 6, potter_q31((const int32_t(*)[4])s37_q31[k], sr_q31, pu_q31_out[k]));
    TIMED_PHASE(phase0 + 7, tria_real(&f_real[k], (const adcs_real_t(*)[4])s_real[k], sqn_real, tr_real_out[k]));
    TIMED_PHASE(phase0 + 8, tria_q31(&f_q31[k], (const int32_t(*)[4])s37_q31[k], sqn_q31, tr_q31_out[k]));
    TIMED_PHASE(phase0 + 9, ud_meas_real((const adcs_real_t(*)[4])u_real[k], d_real[k], r_cov, um_real_out[k],
                                         dm_real_out[k]));
    TIMED_PHASE(phase0 + 10, ud_meas_q31((const int32_t(*)[4])u_q31[k], d_q31[k], r_q71, um_q31_out[k], dm_q31_out[k]));
    TIMED_PHASE(phase0 + 11, ud_time_real(&f_real[k], (const adcs_real_t(*)[4])u_real[k], d_real[k], qn_cov,
                                          ut_real_out[k], dt_real_out[k]));
    TIMED_PHASE(phase0 + 12, ud_time_q31(&f_q31[k], (const int32_t(*)[4])u_q31[k], d_q31[k], qn_q46, ut_q31_out[k],
                                         dt_q31_out[k]));
    uint64_t x = (uint64_t)q31_sat;
    for (int k = 0; k < FIX_BENCH_K; ++k) {
        for (int n = 0; n < 16; ++n) {
            if (n < 10) {
                x ^= (bits_of(&c_real[k][n], sizeof c_real[k][n]) + (uint64_t)n) ^ ((uint64_t)(uint32_t)c_q31[k][n] << 7);
            }
            x ^= (bits_of(&fs_real_out[k][n / 4][n % 4], sizeof(adcs_real_t)) << 1) ^
                 ((uint64_t)(uint32_t)fs_q31_out[k][n / 4][n % 4] << 13);
            x ^= (bits_of(&pu_real_out[k][n / 4][n % 4], sizeof(adcs_real_t)) << 3) ^
                 ((uint64_t)(uint32_t)pu_q31_out[k][n / 4][n % 4] << 17);
            x ^= (bits_of(&tr_real_out[k][n / 4][n % 4], sizeof(adcs_real_t)) << 5) ^
                 ((uint64_t)(uint32_t)tr_q31_out[k][n / 4][n % 4] << 23);
            x ^= (bits_of(&um_real_out[k][n / 4][n % 4], sizeof(adcs_real_t)) << 7) ^
                 ((uint64_t)(uint32_t)um_q31_out[k][n / 4][n % 4] << 29);
            x ^= (bits_of(&ut_real_out[k][n / 4][n % 4], sizeof(adcs_real_t)) << 9) ^
                 ((uint64_t)(uint32_t)ut_q31_out[k][n / 4][n % 4] << 31);
            if (n < 4) {
                x ^= (bits_of(&dm_real_out[k][n], sizeof(adcs_cov_t)) << 11) ^
                     ((uint64_t)(uint32_t)dm_q31_out[k][n] << 19);
                x ^= (bits_of(&dt_real_out[k][n], sizeof(adcs_cov_t)) << 13) ^
                     ((uint64_t)(uint32_t)dt_q31_out[k][n] << 21);
            }
            x = (x << 1) | (x >> 63);
        }
    }
    return x;
}

/* P - P (P + R)^-1 P in double (the batch form of the measurement update with H = I), by Gauss-Jordan on P + R
 * (positive definite: no pivoting needed). */
static void update_ref(const double pm[4][4], double out[4][4])
{
    double m[4][8];
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            m[i][j] = pm[i][j] + ((i == j) ? r_dbl[i] : 0.0);
            m[i][4 + j] = pm[i][j];
        }
    }
    for (int c = 0; c < 4; ++c) {
        const double d = m[c][c];
        for (int j = 0; j < 8; ++j) { m[c][j] /= d; }
        for (int r = 0; r < 4; ++r) {
            if (r != c) {
                const double e = m[r][c];
                for (int j = 0; j < 8; ++j) { m[r][j] -= e * m[c][j]; }
            }
        }
    }
    for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
            double x = pm[i][j];
            for (int k = 0; k < 4; ++k) { x -= pm[i][k] * m[k][4 + j]; }
            out[i][j] = x;
        }
    }
}

/* Largest error of the covariance each kernel gives in the run of fix_bench_kernels, against the same step in
 * double from the unquantised operands, in err[FIX_BENCH_ERR_ROWS][2]: (absolute [variance units], relative to the
 * entry's scale sqrt(P'_ii P'_jj)), two rows per kernel (the build's scalar, then q31): F P F^T, F S (P' = C C^T of
 * its result C, formed in double; reference F P F^T), the square-root measurement update (S+ S+^T; reference
 * P - P (P + R)^-1 P) and time update (L L^T; reference F P F^T + Q), the UD measurement and time updates (U D U^T;
 * the same references); operand quantisation included (host only). */
void fix_bench_kernel_errors(double err[FIX_BENCH_ERR_ROWS][2], int32_t *sat)
{
    for (int m = 0; m < FIX_BENCH_ERR_ROWS; ++m) { err[m][0] = 0.0; err[m][1] = 0.0; }
    *sat = q31_sat;
    for (int k = 0; k < FIX_BENCH_K; ++k) {
        double e[3][4][4]; /* references: F P F^T, the update, F P F^T + Q */
        double got[FIX_BENCH_ERR_ROWS][4][4]; /* [kernel][i][j] */
        /* the reference of each row: F P F^T (0), the measurement update (1), F P F^T + Q (2) */
        static const int ref_of[FIX_BENCH_ERR_ROWS] = {0, 0, 0, 0, 1, 1, 2, 2, 1, 1, 2, 2};
        update_ref((const double(*)[4])p_dbl[k], e[1]);
        for (int i = 0; i < 4; ++i) {
            for (int j = 0; j < 4; ++j) {
                e[0][i][j] = 0.0;
                for (int a = 0; a < 4; ++a) {
                    for (int b = 0; b < 4; ++b) { e[0][i][j] += f_dbl[k][i][a] * p_dbl[k][a][b] * f_dbl[k][j][b]; }
                }
                e[2][i][j] = e[0][i][j] + ((i == j) ? qn_dbl[i] : 0.0);
                for (int m = 2; m < FIX_BENCH_ERR_ROWS; ++m) { got[m][i][j] = 0.0; }
                for (int n = 0; n < 4; ++n) {
                    got[2][i][j] += adcs_to_double(fs_real_out[k][i][n]) * adcs_to_double(fs_real_out[k][j][n]);
                    got[3][i][j] += ((double)fs_q31_out[k][i][n] / Q38) * ((double)fs_q31_out[k][j][n] / Q38);
                    got[4][i][j] += adcs_to_double(pu_real_out[k][i][n]) * adcs_to_double(pu_real_out[k][j][n]);
                    got[5][i][j] += ((double)pu_q31_out[k][i][n] / Q37) * ((double)pu_q31_out[k][j][n] / Q37);
                    got[6][i][j] += adcs_to_double(tr_real_out[k][i][n]) * adcs_to_double(tr_real_out[k][j][n]);
                    got[7][i][j] += ((double)tr_q31_out[k][i][n] / Q37) * ((double)tr_q31_out[k][j][n] / Q37);
                    /* U D U^T */
                    got[8][i][j] += adcs_to_double(um_real_out[k][i][n]) * adcs_cov_to_double(dm_real_out[k][n]) *
                                    adcs_to_double(um_real_out[k][j][n]);
                    got[9][i][j] += ((double)um_q31_out[k][i][n] / Q25) * ((double)dm_q31_out[k][n] / Q46) *
                                    ((double)um_q31_out[k][j][n] / Q25);
                    got[10][i][j] += adcs_to_double(ut_real_out[k][i][n]) * adcs_cov_to_double(dt_real_out[k][n]) *
                                     adcs_to_double(ut_real_out[k][j][n]);
                    got[11][i][j] += ((double)ut_q31_out[k][i][n] / Q25) * ((double)dt_q31_out[k][n] / Q46) *
                                     ((double)ut_q31_out[k][j][n] / Q25);
                }
            }
        }
        int n = 0;
        for (int i = 0; i < 4; ++i) {
            for (int j = i; j < 4; ++j) {
                got[0][i][j] = adcs_cov_to_double(c_real[k][n]);
                got[1][i][j] = (double)c_q31[k][n] / Q46;
                ++n;
                for (int m = 0; m < FIX_BENCH_ERR_ROWS; ++m) {
                    const double (*ref)[4] = e[ref_of[m]];
                    const double scale = sqrt(ref[i][i] * ref[j][j]);
                    const double d = fabs(got[m][i][j] - ref[i][j]);
                    err[m][0] = (d > err[m][0]) ? d : err[m][0];
                    err[m][1] = ((d / scale) > err[m][1]) ? (d / scale) : err[m][1];
                }
            }
        }
    }
}
