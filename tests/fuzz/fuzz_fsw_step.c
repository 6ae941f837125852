/**
 * @file fuzz_fsw_step.c
 * @brief libFuzzer target fsw_step_<variant>: adcs_fsw_step of one numeric variant under arbitrary inputs,
 *        then a recovery phase of genuine inputs (docs/fuzzing.md).
 *
 * Input (every byte string decodes; missing bytes read as 0):
 *   3 header bytes: estimator (EKF, EKF as published, MEKF, raw), controller (PD, robust PD, robust PID,
 *   underactuated), flags (bit 0 gyro installed, bit 1 scale limit) applied to the UYS-1 default table;
 *   then up to FUZZ_STEPS steps, each a mask byte saying which fields of a nominal input (10 ms after the
 *   previous input, a new sample of the current attitude tagged at the step time) are replaced by fuzzed
 *   values: bit 0 step time, 1 sample tag, 2 star-tracker q, 3 rate, 4 statuses, 5 tach, 6 gyro, 7 re-send
 *   the previous sample tag. Fuzzed reals come from a selector byte: 0, +-1, NaN, +-Inf, +-1e300, float
 *   overflow, subnormal, small values, raw IEEE bits (the variant's raw code in fix); times include
 *   INT64_MIN / INT64_MAX, equal, backwards and future tags.
 *
 * Invariants of every step (abort on violation):
 *   - status OK or E_INPUT; a step the step-time rule refuses (model_runs) is refused (E_INPUT, zero commands);
 *   - every real output finite (commands, estimate, covariance, errors, NIS, k_D);
 *   - |torque_wheel_Nm[j]| <= torque_max_Nm[j] of the table; exactly 0 for a wheel not installed, not
 *     configured enabled or declared failed, and for every wheel in STANDBY;
 *   - mode, flags, counters within their documented sets.
 * Recovery (docs/fuzzing.md, "Recovery"): K steps with times continuing from the last step the FSW accepted,
 * each carrying a genuine sample (tag = step time, valid status) of a simulated rigid body that starts at rest at
 * the reference attitude and responds to the commanded torques, a perfect gyro and a tachometer that integrates
 * the commanded torque (the wheel does what it is told, so FDIR's residual is 0);
 * K = FDIR settling + max_consecutive_rejects + 1 + the longer of rd_dwell and mode_min_dwell, in steps, + 2.
 * Then: no input rejected during the whole phase, estimator initialised, the last sample through the gate
 * and accepted, no outage / divergence flag, and the mode the actuation left allows: POINTING with no wheel
 * failed, UNDERACTUATED about the failed wheel's axis with one (UYS-1: wheel j on body axis j), RATE_DAMPING
 * with two or more.
 */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "adcs_fuzz.h"
#include "adcs_cfg_uys1.h"
#include "adcs/adcs_fsw.h"

#define FUZZ_STEPS 48       /* fuzzed steps per input: bounded */
#define FUZZ_DT_US 10000    /* nominal step [us] (UYS-1 table: 0.01 s) */

static int64_t sat_add(int64_t a, int64_t b)
{
    if ((b > 0) && (a > (INT64_MAX - b))) { return INT64_MAX; }
    if ((b < 0) && (a < (INT64_MIN - b))) { return INT64_MIN; }
    return a + b;
}

/* A fuzzed real of the variant. */
static adcs_real_t fuzz_real(adcs_fuzz_rd_t *r)
{
    const uint8_t s = adcs_fuzz_u8(r);
    double x = 0.0;
    switch (s % 16U) {
    case 0: x = 0.0; break;
    case 1: x = 1.0; break;
    case 2: x = -1.0; break;
    case 3: x = (double)NAN; break;
    case 4: x = (double)INFINITY; break;
    case 5: x = -(double)INFINITY; break;
    case 6: x = 1.0e300; break;
    case 7: x = -1.0e300; break;
    case 8: x = 2.0 * (double)FLT_MAX; break;
    case 9: x = 4.9406564584124654e-324; break;
    case 10: x = (double)(int8_t)adcs_fuzz_u8(r) * 1.0e-3; break;
    case 11: x = (double)(int16_t)adcs_fuzz_u16(r) * 1.0e-6; break;
    case 12: x = adcs_fuzz_f64_bits(r); break;
    case 13: x = 0.5; break;
    case 14: x = 8388607.0; break; /* largest magnitude of Q23.40 */
    default: {
#if defined(ADCS_REAL_FIX)
        return (adcs_real_t)adcs_fuzz_i64(r); /* any code, including the NaN code INT64_MIN */
#else
        x = adcs_fuzz_f64_bits(r);
#endif
    } break;
    }
    return adcs_r(x);
}

static int64_t fuzz_time(adcs_fuzz_rd_t *r, int64_t base, int64_t prev)
{
    const uint8_t s = adcs_fuzz_u8(r);
    int64_t t = base;
    switch (s % 8U) {
    case 0: t = sat_add(prev, (int64_t)(int16_t)adcs_fuzz_u16(r) * 1000); break;
    case 1: t = INT64_MIN; break;
    case 2: t = INT64_MAX; break;
    case 3: t = 0; break;
    case 4: t = adcs_fuzz_i64(r); break;
    case 5: t = prev; break;
    case 6: t = sat_add(base, 1); break;
    default: t = sat_add(prev, -1); break;
    }
    return t;
}

static adcs_quat_t quat_d(double x, double y, double z, double w)
{
    adcs_quat_t q;
    q.q[0] = adcs_r(x);
    q.q[1] = adcs_r(y);
    q.q[2] = adcs_r(z);
    q.q[3] = adcs_r(w);
    return q;
}

/* A unit quaternion from a rotation vector of three signed bytes (up to ~127 deg per axis). */
static adcs_quat_t fuzz_attitude(adcs_fuzz_rd_t *r)
{
    const double v[3] = {(double)(int8_t)adcs_fuzz_u8(r) * 0.0175, (double)(int8_t)adcs_fuzz_u8(r) * 0.0175,
                         (double)(int8_t)adcs_fuzz_u8(r) * 0.0175};
    const double a = sqrt((v[0] * v[0]) + (v[1] * v[1]) + (v[2] * v[2]));
    if (a < 1e-12) { return quat_d(0.0, 0.0, 0.0, 1.0); }
    const double s = sin(0.5 * a) / a;
    return quat_d(v[0] * s, v[1] * s, v[2] * s, cos(0.5 * a));
}

static int32_t fuzz_status(adcs_fuzz_rd_t *r)
{
    const uint8_t s = adcs_fuzz_u8(r);
    return ((s & 0x80U) == 0U) ? 0 : (int32_t)(int8_t)s; /* half valid, half any int8 status */
}

static int real_ok(adcs_real_t x) { return adcs_isfinite(x); }

typedef struct {
    int have_step;       /* the FSW accepted a step */
    int64_t t_acc;       /* [us] time of the last step it accepted */
    int64_t runs;        /* steps it ran */
    int32_t last_mode;
    int64_t resync_t;    /* [us] the last refused step time */
    int32_t resync_n;    /* refused step times in a row, each 1 us .. st_outage_us after the one before */
} fuzz_model_t;

/* a - b saturated to the int64 range (the model's own, no undefined behaviour) */
static int64_t model_diff(int64_t a, int64_t b)
{
    int64_t d;
    if (__builtin_sub_overflow(a, b, &d)) {
        d = (b < 0) ? INT64_MAX : INT64_MIN;
    }
    return d;
}

/* The step-time rule (docs/icd.md): a step runs when its time is 1 us .. st_outage_us after the last step run;
 * otherwise it is refused, unless it is the ADCS_FSW_RESYNC_STEPS-th refused time in a row, each 1 us ..
 * st_outage_us after the previous refused one (the clock was set: adopted as the new time base). */
static int model_runs(fuzz_model_t *m, int64_t t, int64_t lim)
{
    int run = 1;
    if (m->have_step != 0) {
        const int64_t dt = model_diff(t, m->t_acc);
        if ((dt <= 0) || (dt > lim)) {
            const int64_t dr = model_diff(t, m->resync_t);
            m->resync_n = ((m->resync_n > 0) && (dr > 0) && (dr <= lim)) ? (m->resync_n + 1) : 1;
            m->resync_t = t;
            run = (m->resync_n >= ADCS_FSW_RESYNC_STEPS) ? 1 : 0;
        }
    }
    if (run != 0) {
        m->resync_n = 0;
    }
    return run;
}

/* The invariants of one step (see the file comment). */
static void check_step(const adcs_fsw_state_t *s, const adcs_fsw_in_t *in, const adcs_fsw_out_t *out,
                       adcs_status_t st, fuzz_model_t *m)
{
    const int refused = (model_runs(m, in->utime_us, (int64_t)s->params.st_outage_us) == 0);
    ADCS_FUZZ_CHECK((st == ADCS_OK) || (st == ADCS_E_INPUT), "status %d", (int)st);
    if (refused) {
        ADCS_FUZZ_CHECK(st == ADCS_E_INPUT, "step at t=%lld after t=%lld not refused", (long long)in->utime_us,
                        (long long)m->t_acc);
        ADCS_FUZZ_CHECK(out->step == m->runs, "refused step counted: step %lld runs %lld", (long long)out->step,
                        (long long)m->runs);
        ADCS_FUZZ_CHECK(out->mode == m->last_mode, "refused step changed the mode %d -> %d", (int)m->last_mode,
                        (int)out->mode);
    } else {
        ADCS_FUZZ_CHECK(out->step == m->runs, "step counter %lld, expected %lld", (long long)out->step,
                        (long long)m->runs);
        m->have_step = 1;
        m->t_acc = in->utime_us;
        m->runs++;
    }
    m->last_mode = out->mode;
    ADCS_FUZZ_CHECK((out->mode >= (int32_t)ADCS_MODE_STANDBY) && (out->mode <= (int32_t)ADCS_MODE_UNDERACTUATED),
                    "mode %d", (int)out->mode);
    ADCS_FUZZ_CHECK((out->fault_flags & ~(int32_t)2047) == 0, "fault flags 0x%x", (unsigned)out->fault_flags);
    ADCS_FUZZ_CHECK((out->est_initialized == 0) || (out->est_initialized == 1), "est_initialized %d",
                    (int)out->est_initialized);
    for (int i = 0; i < 4; ++i) {
        ADCS_FUZZ_CHECK(real_ok(out->q_BN_est.q[i]) && real_ok(out->q_err.q[i]), "non-finite q_BN_est/q_err[%d]", i);
    }
    for (int i = 0; i < 3; ++i) {
        ADCS_FUZZ_CHECK(real_ok(out->torque_body_Nm.v[i]), "non-finite torque_body_Nm[%d] = %g", i,
                        adcs_to_double(out->torque_body_Nm.v[i]));
        ADCS_FUZZ_CHECK(real_ok(out->w_BN_B_est.v[i]) && real_ok(out->err_B_deg.v[i]),
                        "non-finite w_BN_B_est/err_B_deg[%d]", i);
    }
    for (int i = 0; i < ADCS_FSW_P_DIAG_MAX; ++i) {
        ADCS_FUZZ_CHECK(real_ok(out->P_diag[i]), "non-finite P_diag[%d]", i);
    }
    ADCS_FUZZ_CHECK(real_ok(out->err_angle_deg) && real_ok(out->nis) && real_ok(out->ua_kD),
                    "non-finite err_angle_deg / nis / ua_kD");
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        const adcs_torque_t u = out->torque_wheel_Nm[j];
        ADCS_FUZZ_CHECK(real_ok(u), "non-finite torque_wheel_Nm[%d]", j);
        const int usable = (j < s->params.wheels.n_wheels) && (s->params.wheels.enabled[j] != 0) &&
                           (out->wheel_failed[j] == 0) && (out->mode != (int32_t)ADCS_MODE_STANDBY) && !refused;
        if (usable) {
            ADCS_FUZZ_CHECK(adcs_abs(u) <= s->params.wheels.torque_max_Nm[j],
                            "|torque_wheel_Nm[%d]| = %.17g above torque_max %.17g", j, adcs_to_double(adcs_abs(u)),
                            adcs_to_double(s->params.wheels.torque_max_Nm[j]));
        } else {
            ADCS_FUZZ_CHECK(u == adcs_r(0.0), "torque_wheel_Nm[%d] = %.17g on a wheel that may not be commanded "
                            "(mode %d, failed %d, refused %d)", j, adcs_to_double(u), (int)out->mode,
                            (int)out->wheel_failed[j], refused);
        }
    }
    if ((out->mode == (int32_t)ADCS_MODE_STANDBY) || refused) {
        for (int i = 0; i < 3; ++i) {
            ADCS_FUZZ_CHECK(out->torque_body_Nm.v[i] == adcs_r(0.0), "body torque in STANDBY / refused step");
        }
    }
    for (int i = 0; i < ADCS_REJECT_SLOTS; ++i) {
        ADCS_FUZZ_CHECK(out->input_reject_count[i] >= 0, "input_reject_count[%d] < 0", i);
    }
    ADCS_FUZZ_CHECK((out->torque_clip_count >= 0) && (out->momentum_limit_count >= 0) &&
                    (out->innov_reject_count >= 0) && (out->mode_transition_count >= 0) && (out->ctrl_sat_count >= 0),
                    "negative counter");
}

static double dmax(double a, double b) { return (a > b) ? a : b; }

/* Recovery steps K from the documented rules (file comment, docs/fuzzing.md). */
static int64_t recovery_steps(const adcs_fsw_params_t *p)
{
    const double dt = adcs_to_double(p->dt_s);
    /* FDIR: the largest filtered residual accepted tach values can leave (|h| <= h_meas_max, twice over one
     * step, plus the largest command) decays by (1 - alpha) per step until below r_thr. */
    const double hmax = adcs_to_double(p->h_meas_max_Nms);
    double tmax = 0.0;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { tmax = dmax(tmax, adcs_to_double(p->wheels.torque_max_Nm[j])); }
    const double r0 = (2.0 * hmax / dt) + tmax;
    const double alpha = dt / (adcs_to_double(p->fdir.tau_f_s) + dt);
    const double thr = adcs_to_double(p->fdir.r_thr_Nm);
    const double n_fdir = ceil(log(r0 / thr) / -log(1.0 - alpha)) + (double)p->fdir.n_persist;
    const int32_t rejects = (p->estimator == (int32_t)ADCS_EST_MEKF) ? p->mekf.max_consecutive_rejects
                                                                      : p->ekf.max_consecutive_rejects;
    const double dwell = ceil(dmax((double)p->rd_dwell_us, (double)p->mode_min_dwell_us) / (dt * 1.0e6));
    return (int64_t)n_fdir + (int64_t)rejects + 1 + (int64_t)dwell + 2;
}

/* The body of the recovery phase: a rigid body (the table's J_B and wheel axes, double precision) that starts
 * at rest at the reference attitude and responds to the commanded wheel torques, so that every sample, gyro
 * rate and tach value is what a real spacecraft would report (a fixed attitude would not be: an estimator that
 * models the applied torque, the MEKF, would see torque without motion). Vectors are body components;
 * quaternions vector part first, scalar last, propagated with the exact discrete kinematics [001 2.19-2.21]. */
typedef struct {
    double J[3][3];
    double Jinv[3][3];
    double a[ADCS_WHEELS_MAX][3]; /* wheel axes */
    double q[4];                  /* q_BN */
    double w[3];                  /* [rad/s] w_BN_B */
    double h[ADCS_WHEELS_MAX];    /* [N m s] wheel momenta */
} fuzz_body_t;

static void inv3(const double m[3][3], double r[3][3])
{
    const double c00 = (m[1][1] * m[2][2]) - (m[1][2] * m[2][1]);
    const double c01 = (m[1][2] * m[2][0]) - (m[1][0] * m[2][2]);
    const double c02 = (m[1][0] * m[2][1]) - (m[1][1] * m[2][0]);
    const double det = (m[0][0] * c00) + (m[0][1] * c01) + (m[0][2] * c02);
    r[0][0] = c00 / det;
    r[1][0] = c01 / det;
    r[2][0] = c02 / det;
    r[0][1] = ((m[0][2] * m[2][1]) - (m[0][1] * m[2][2])) / det;
    r[1][1] = ((m[0][0] * m[2][2]) - (m[0][2] * m[2][0])) / det;
    r[2][1] = ((m[0][1] * m[2][0]) - (m[0][0] * m[2][1])) / det;
    r[0][2] = ((m[0][1] * m[1][2]) - (m[0][2] * m[1][1])) / det;
    r[1][2] = ((m[0][2] * m[1][0]) - (m[0][0] * m[1][2])) / det;
    r[2][2] = ((m[0][0] * m[1][1]) - (m[0][1] * m[1][0])) / det;
}

/* One period dt [s] under the motor torques tau [N m]: the body gets -sum a_j tau_j (docs/sim.md, FSW-WHL-01),
 * J w' = T - w x (J w + h_B), the wheels h_j += tau_j dt. */
static void body_step(fuzz_body_t *b, const adcs_torque_t tau[ADCS_WHEELS_MAX], double dt)
{
    double t_b[3] = {0.0, 0.0, 0.0};
    double h_b[3] = {0.0, 0.0, 0.0};
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        for (int i = 0; i < 3; ++i) {
            t_b[i] -= b->a[j][i] * adcs_to_double(tau[j]);
            h_b[i] += b->a[j][i] * b->h[j];
        }
    }
    double l[3];
    for (int i = 0; i < 3; ++i) {
        l[i] = h_b[i] + (b->J[i][0] * b->w[0]) + (b->J[i][1] * b->w[1]) + (b->J[i][2] * b->w[2]);
    }
    const double g[3] = {t_b[0] - ((b->w[1] * l[2]) - (b->w[2] * l[1])), t_b[1] - ((b->w[2] * l[0]) - (b->w[0] * l[2])),
                         t_b[2] - ((b->w[0] * l[1]) - (b->w[1] * l[0]))};
    /* attitude over the period with the rate held (the rate then changes by the torque) */
    const double wn = sqrt((b->w[0] * b->w[0]) + (b->w[1] * b->w[1]) + (b->w[2] * b->w[2]));
    const double c = cos(0.5 * wn * dt);
    const double sk = (wn > 1e-15) ? (sin(0.5 * wn * dt) / wn) : (0.5 * dt);
    const double *w = b->w;
    const double q0 = b->q[0], q1 = b->q[1], q2 = b->q[2], q3 = b->q[3];
    /* q' = (c I + sk Omega(w)) q, Omega(w) q = [q4 w - w x qv; -w . qv] */
    double qn[4];
    qn[0] = (c * q0) + (sk * ((q3 * w[0]) - ((w[1] * q2) - (w[2] * q1))));
    qn[1] = (c * q1) + (sk * ((q3 * w[1]) - ((w[2] * q0) - (w[0] * q2))));
    qn[2] = (c * q2) + (sk * ((q3 * w[2]) - ((w[0] * q1) - (w[1] * q0))));
    qn[3] = (c * q3) - (sk * ((w[0] * q0) + (w[1] * q1) + (w[2] * q2)));
    const double n = sqrt((qn[0] * qn[0]) + (qn[1] * qn[1]) + (qn[2] * qn[2]) + (qn[3] * qn[3]));
    for (int i = 0; i < 4; ++i) { b->q[i] = qn[i] / n; }
    for (int i = 0; i < 3; ++i) {
        b->w[i] += ((b->Jinv[i][0] * g[0]) + (b->Jinv[i][1] * g[1]) + (b->Jinv[i][2] * g[2])) * dt;
    }
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { b->h[j] += adcs_to_double(tau[j]) * dt; }
}

static void recover(adcs_fsw_state_t *s, fuzz_model_t *m)
{
    const adcs_fsw_params_t *p = &s->params;
    const int64_t k_steps = recovery_steps(p);
    const int64_t dt_us = (int64_t)llround(adcs_to_double(p->dt_s) * 1.0e6);
    const double dt = (double)dt_us * 1.0e-6;
    const int64_t t0 = (m->have_step != 0) ? m->t_acc : -dt_us;
    if (t0 > (INT64_MAX - ((k_steps + 1) * dt_us))) {
        /* the last accepted step time leaves no room for K later steps: time must increase (FSW-IN-03) */
        return;
    }
    static fuzz_body_t b;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) { b.J[r][c] = adcs_to_double(p->J_B[r][c]); }
    }
    inv3(b.J, b.Jinv);
    for (int i = 0; i < 4; ++i) { b.q[i] = adcs_to_double(p->q_BN_ref.q[i]); }
    for (int i = 0; i < 3; ++i) { b.w[i] = 0.0; }
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        for (int i = 0; i < 3; ++i) { b.a[j][i] = (j < p->wheels.n_wheels) ? adcs_to_double(p->wheels.axis_B[j].v[i]) : 0.0; }
        /* the wheel as the FSW last measured it, turned by the torque it was last told to give (FDIR residual 0) */
        const double h_prev = adcs_to_double((s->fdir.have_prev[j] != 0) ? s->fdir.h_prev[j] : s->h_Nms[j]);
        b.h[j] = h_prev + (adcs_to_double(s->fdir.tau_prev[j]) * dt);
    }
    int32_t rejects0[ADCS_REJECT_SLOTS];
    for (int i = 0; i < ADCS_REJECT_SLOTS; ++i) { rejects0[i] = s->input_reject_count[i]; }
    adcs_fsw_out_t out;
    adcs_status_t st = ADCS_OK;
    for (int64_t k = 1; k <= k_steps; ++k) {
        adcs_fsw_in_t in;
        (void)memset(&in, 0, sizeof in);
        in.utime_us = t0 + (k * dt_us);
        in.st_sample_utime_us = in.utime_us;
        for (int i = 0; i < 4; ++i) { in.st_q_BN.q[i] = adcs_r(b.q[i]); }
        for (int i = 0; i < 3; ++i) {
            in.st_w_BN_B.v[i] = adcs_r(b.w[i]);
            in.gyro_w_B.v[i] = adcs_r(b.w[i]);
        }
        in.st_status = ADCS_ST_STATUS_VALID;
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
            in.tach_h_Nms[j] = adcs_r(b.h[j]);
            in.tach_status[j] = ADCS_TACH_STATUS_OK;
        }
        in.gyro_status = ADCS_GYRO_STATUS_VALID;
        st = adcs_fsw_step(s, &in, &out);
        check_step(s, &in, &out, st, m);
        for (int i = 0; i < ADCS_REJECT_SLOTS; ++i) {
            ADCS_FUZZ_CHECK(out.input_reject_count[i] == rejects0[i],
                            "recovery step %lld of %lld: genuine input rejected, reason %d (adcs_reject_t; count %d -> "
                            "%d), sample tag %lld at step %lld", (long long)k, (long long)k_steps, i, (int)rejects0[i],
                            (int)out.input_reject_count[i], (long long)in.st_sample_utime_us, (long long)in.utime_us);
        }
        ADCS_FUZZ_CHECK(st == ADCS_OK, "recovery step %lld of %lld: an input was rejected (flags 0x%x)",
                        (long long)k, (long long)k_steps, (unsigned)out.fault_flags);
        body_step(&b, out.torque_wheel_Nm, dt);
    }
    ADCS_FUZZ_CHECK(out.est_initialized == 1, "estimator not initialised after %lld genuine samples",
                    (long long)k_steps);
    if (p->estimator != (int32_t)ADCS_EST_RAW) {
        ADCS_FUZZ_CHECK((out.nis_dof > 0) && (out.nis_rejected == 0),
                        "last genuine sample not accepted by the innovation gate (dof %d, rejected %d, nis %g)",
                        (int)out.nis_dof, (int)out.nis_rejected, adcs_to_double(out.nis));
    }
    const int32_t bad = (int32_t)ADCS_FAULT_ST_INVALID | (int32_t)ADCS_FAULT_ST_OUTAGE |
                        (int32_t)ADCS_FAULT_TACH_INVALID | (int32_t)ADCS_FAULT_EST_DIVERGED |
                        (int32_t)ADCS_FAULT_GYRO_INVALID | (int32_t)ADCS_FAULT_TABLE_CORRUPT |
                        (int32_t)ADCS_FAULT_NUM_SAT;
    ADCS_FUZZ_CHECK((out.fault_flags & bad) == 0, "fault flags 0x%x after recovery", (unsigned)out.fault_flags);
    int n_failed = 0;
    int32_t failed_axis = -1;
    for (int j = 0; j < p->wheels.n_wheels; ++j) {
        if (out.wheel_failed[j] != 0) {
            n_failed++;
            failed_axis = (int32_t)j;
        }
    }
    const int32_t want = (n_failed == 0) ? (int32_t)ADCS_MODE_POINTING
                         : (n_failed == 1) ? (int32_t)ADCS_MODE_UNDERACTUATED : (int32_t)ADCS_MODE_RATE_DAMPING;
    ADCS_FUZZ_CHECK(out.mode == want, "mode %d (reason %d since %lld) after %lld recovery steps, expected %d with %d "
                    "wheel(s) failed", (int)out.mode, (int)out.mode_reason, (long long)out.mode_since_utime_us,
                    (long long)k_steps, (int)want, n_failed);
    if (want == (int32_t)ADCS_MODE_UNDERACTUATED) {
        ADCS_FUZZ_CHECK(out.ua_axis == failed_axis, "ua_axis %d, failed wheel %d", (int)out.ua_axis,
                        (int)failed_axis);
    }
}

/* The UYS-1 default table with the header's estimator / controller / gyro / limit choice. */
static void init_fsw(adcs_fsw_state_t *s, adcs_fuzz_rd_t *r)
{
    static const int32_t est[4] = {ADCS_EST_EKF, ADCS_EST_EKF_AS_PUBLISHED, ADCS_EST_MEKF, ADCS_EST_RAW};
    static const int32_t ctl[4] = {ADCS_CTRL_PD_EMPIRICAL, ADCS_CTRL_ROBUST_PD, ADCS_CTRL_ROBUST_PID,
                                   ADCS_CTRL_UNDERACTUATED};
    static adcs_fsw_params_t p;
    adcs_cfg_uys1_fill(&p);
    p.estimator = est[adcs_fuzz_u8(r) % 4U];
    p.controller = ctl[adcs_fuzz_u8(r) % 4U];
    const uint8_t flags = adcs_fuzz_u8(r);
    p.gyro = ((flags & 1U) != 0U) ? 1 : 0;
    p.wheels.limit_mode = ((flags & 2U) != 0U) ? ADCS_WHEELS_LIMIT_SCALE : ADCS_WHEELS_LIMIT_CLIP;
    if (adcs_fsw_init(s, &p) != ADCS_OK) {
        adcs_cfg_uys1_fill(&p);
        ADCS_FUZZ_CHECK(adcs_fsw_init(s, &p) == ADCS_OK, "the UYS-1 default table does not initialise");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static adcs_fsw_state_t s; /* static: the state is 4 KiB */
    adcs_fuzz_rd_t r = adcs_fuzz_rd(data, size);
    init_fsw(&s, &r);
    fuzz_model_t m = {0, 0, 0, (int32_t)ADCS_MODE_STANDBY, 0, 0};
    adcs_quat_t q_cur = s.params.q_BN_ref;
    adcs_fsw_in_t in;
    (void)memset(&in, 0, sizeof in);
    in.utime_us = -FUZZ_DT_US;
    in.st_sample_utime_us = 0;
    for (int k = 0; (k < FUZZ_STEPS) && (adcs_fuzz_more(&r) != 0); ++k) {
        const uint8_t mask = adcs_fuzz_u8(&r);
        const int64_t t_prev = in.utime_us;
        const int64_t tag_prev = in.st_sample_utime_us;
        in.utime_us = sat_add(t_prev, FUZZ_DT_US);
        in.st_sample_utime_us = ((mask & 0x80U) != 0U) ? tag_prev : in.utime_us;
        in.st_q_BN = q_cur;
        in.st_w_BN_B = adcs_v3_zero();
        in.st_status = ADCS_ST_STATUS_VALID;
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { in.tach_status[j] = ADCS_TACH_STATUS_OK; }
        in.gyro_w_B = adcs_v3_zero();
        in.gyro_status = ADCS_GYRO_STATUS_VALID;
        if ((mask & 0x01U) != 0U) { in.utime_us = fuzz_time(&r, in.utime_us, t_prev); }
        if ((mask & 0x02U) != 0U) { in.st_sample_utime_us = fuzz_time(&r, in.utime_us, tag_prev); }
        if ((mask & 0x04U) != 0U) {
            if ((adcs_fuzz_u8(&r) & 1U) != 0U) {
                q_cur = fuzz_attitude(&r);
                in.st_q_BN = q_cur;
            } else {
                for (int i = 0; i < 4; ++i) { in.st_q_BN.q[i] = fuzz_real(&r); }
            }
        }
        if ((mask & 0x08U) != 0U) {
            for (int i = 0; i < 3; ++i) { in.st_w_BN_B.v[i] = fuzz_real(&r); }
        }
        if ((mask & 0x10U) != 0U) {
            in.st_status = fuzz_status(&r);
            for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { in.tach_status[j] = fuzz_status(&r); }
            in.gyro_status = fuzz_status(&r);
        }
        if ((mask & 0x20U) != 0U) {
            for (int j = 0; j < ADCS_WHEELS_MAX; ++j) { in.tach_h_Nms[j] = fuzz_real(&r); }
        }
        if ((mask & 0x40U) != 0U) {
            for (int i = 0; i < 3; ++i) { in.gyro_w_B.v[i] = fuzz_real(&r); }
        }
        if (adcs_fuzz_avoid_known() != 0) {
            in.utime_us = adcs_fuzz_clamp_time(in.utime_us);
            in.st_sample_utime_us = adcs_fuzz_clamp_time(in.st_sample_utime_us);
            if (in.st_sample_utime_us > in.utime_us) { in.st_sample_utime_us = in.utime_us; }
        }
        adcs_fsw_out_t out;
        const adcs_status_t st = adcs_fsw_step(&s, &in, &out);
        check_step(&s, &in, &out, st, &m);
    }
    recover(&s, &m);
    return 0;
}
