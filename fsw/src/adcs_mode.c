/**
 * @file adcs_mode.c
 * @brief Mode manager, rate damping and the unactuated axis (adcs_mode.h; transitions in docs/controllers.md).
 */
#include "adcs/adcs_mode.h"

#include "adcs/adcs_check.h"
#include "adcs/adcs_params.h"
#include "adcs/adcs_spd3.h"
#include "adcs/adcs_time.h"

/* The body axis within 8 deg of the normal of the plane of the usable axes (the widest pair of them), or -2. */
static int32_t plane_axis(const adcs_wheels_params_t *wp, const int32_t use[ADCS_WHEELS_MAX])
{
    /* cppcheck-suppress misra-c2012-9.3 ; struct copy, no partial initialiser, docs/deviations.md */
    adcs_vec3_t best = adcs_v3_zero();
    adcs_real_t best_n = adcs_r(0.0);
    for (int a = 0; a < ADCS_WHEELS_MAX; ++a) {
        for (int b = a + 1; b < ADCS_WHEELS_MAX; ++b) {
            if ((use[a] != 0) && (use[b] != 0)) {
                /* cppcheck-suppress misra-c2012-9.3 ; struct copy, no partial initialiser, docs/deviations.md */
                const adcs_vec3_t c = adcs_v3_cross(wp->axis_B[a], wp->axis_B[b]);
                const adcs_real_t n = adcs_v3_norm(c);
                if (n > best_n) {
                    best_n = n;
                    best = c;
                }
            }
        }
    }
    if (!(best_n > adcs_r(0.1))) {
        return -2; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    int32_t f = 0;
    for (int i = 1; i < 3; ++i) {
        if (adcs_abs(best.v[i]) > adcs_abs(best.v[f])) {
            f = (int32_t)i;
        }
    }
    return (adcs_abs(best.v[f]) >= adcs_mul(adcs_r(0.99), best_n)) ? f : -2;
}

int32_t adcs_mode_unactuated_axis(const adcs_wheels_params_t *wp, const int32_t failed[ADCS_WHEELS_MAX],
                                  adcs_mat3_t *g)
{
    int32_t use[ADCS_WHEELS_MAX];
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        use[j] = ((j < wp->n_wheels) && (wp->enabled[j] != 0) && (failed[j] == 0)) ? (int32_t)1 : (int32_t)0;
    }
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            adcs_real_t acc = adcs_r(0.0);
            for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
                if (use[j] != 0) {
                    acc = adcs_mac(wp->axis_B[j].v[r], wp->axis_B[j].v[c], acc);
                }
            }
            g->m[r][c] = acc;
        }
    }
    return (adcs_m3_is_spd(g, adcs_r(1.0e-6), adcs_r(1.0e-6)) != 0) ? -1 : plane_axis(wp, use);
}

void adcs_mode_set(adcs_fsw_state_t *s, int32_t mode, adcs_reason_t why, int64_t t_us, int force)
{
    if ((mode == s->mode) && (force == 0)) {
        return; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    s->mode = mode;
    s->mode_reason = (int32_t)why;
    s->mode_since_us = t_us;
    adcs_count_inc(&s->mode_transitions);
    s->rd_low = 0;
    s->rd_low_since_us = t_us;
}

int32_t adcs_mode_base(const adcs_fsw_state_t *s)
{
    int32_t m;
    if (s->ua_axis == -1) {
        m = (int32_t)ADCS_MODE_POINTING;
    } else if (s->ua_axis >= 0) {
        m = (int32_t)ADCS_MODE_UNDERACTUATED;
    } else {
        m = (int32_t)ADCS_MODE_RATE_DAMPING;
    }
    return m;
}

/* |w| over the axes the wheels can still torque [rad/s]. */
static adcs_real_t rate_metric(const adcs_fsw_state_t *s, const adcs_vec3_t *w)
{
    adcs_real_t acc = adcs_r(0.0);
    for (int i = 0; i < 3; ++i) {
        if ((int32_t)i != s->ua_axis) {
            acc = adcs_mac(w->v[i], w->v[i], acc);
        }
    }
    return adcs_sqrt(acc);
}

/* 1 when no sample was accepted for longer than st_fallback (since_sample_us: formed by the step at t). */
static int32_t outage_long(const adcs_fsw_state_t *s)
{
    return ((s->have_accepted != 0) && (s->since_sample_us > s->params.st_fallback_us)) ? (int32_t)1 : (int32_t)0;
}

/* From STANDBY once the estimate is ready. */
static void from_standby(adcs_fsw_state_t *s, int64_t t, adcs_real_t r)
{
    const int32_t base = adcs_mode_base(s);
    if (r > s->params.rd_enter_rad_s) {
        adcs_mode_set(s, (int32_t)ADCS_MODE_RATE_DAMPING, ADCS_REASON_RATE_HIGH, t, 1);
    } else {
        adcs_mode_set(s, base, (base == (int32_t)ADCS_MODE_POINTING) ? ADCS_REASON_EST_READY : ADCS_REASON_WHEEL_FAILED,
                      t, 1);
    }
}

/* From POINTING or UNDERACTUATED. */
static void from_active(adcs_fsw_state_t *s, int64_t t, int32_t newly_failed, int32_t outage, adcs_real_t r)
{
    if (newly_failed > 0) {
        adcs_mode_set(s, adcs_mode_base(s), ADCS_REASON_WHEEL_FAILED, t, 1);
    } else if (outage != 0) {
        adcs_mode_set(s, (int32_t)ADCS_MODE_RATE_DAMPING, ADCS_REASON_ST_OUTAGE, t, 1);
    } else if (r > s->params.rd_enter_rad_s) {
        adcs_mode_set(s, (int32_t)ADCS_MODE_RATE_DAMPING, ADCS_REASON_RATE_HIGH, t, 1);
    } else {
        /* stay */
    }
}

/* RATE_DAMPING for another reason than an outage: leave once |w| stayed below rd_exit for rd_dwell. */
static void from_damping(adcs_fsw_state_t *s, int64_t t, int32_t newly_failed, adcs_real_t r)
{
    const int32_t base = adcs_mode_base(s);
    if (newly_failed > 0) {
        adcs_mode_set(s, (int32_t)ADCS_MODE_RATE_DAMPING, ADCS_REASON_WHEEL_FAILED, t, 1);
    }
    if (!(r < s->params.rd_exit_rad_s)) {
        s->rd_low = 0;
    } else if (s->rd_low == 0) {
        s->rd_low = 1;
        s->rd_low_since_us = t;
    } else if ((adcs_time_diff_us(t, s->rd_low_since_us) >= s->params.rd_dwell_us) &&
               (base != (int32_t)ADCS_MODE_RATE_DAMPING)) {
        adcs_mode_set(s, base, ADCS_REASON_RATE_LOW, t, 1);
    } else {
        /* keep damping */
    }
}

void adcs_mode_update(adcs_fsw_state_t *s, int64_t t, int32_t est_ok, int32_t newly_failed, const adcs_vec3_t *w)
{
    const int32_t outage = outage_long(s);
    const adcs_real_t r = rate_metric(s, w);
    if (est_ok == 0) {
        if (s->mode != (int32_t)ADCS_MODE_STANDBY) {
            adcs_mode_set(s, (int32_t)ADCS_MODE_STANDBY, ADCS_REASON_EST_LOST, t, 0);
        }
    } else if (s->tbl.corrupt != 0) {
        /* safe mode until a table is activated */
        if ((s->mode != (int32_t)ADCS_MODE_RATE_DAMPING) || (s->mode_reason != (int32_t)ADCS_REASON_TABLE_CORRUPT)) {
            adcs_mode_set(s, (int32_t)ADCS_MODE_RATE_DAMPING, ADCS_REASON_TABLE_CORRUPT, t, 1);
        }
    } else if (s->mode == (int32_t)ADCS_MODE_STANDBY) {
        from_standby(s, t, r);
    } else if (s->mode != (int32_t)ADCS_MODE_RATE_DAMPING) {
        from_active(s, t, newly_failed, outage, r);
    } else if (outage != 0) {
        if (s->mode_reason != (int32_t)ADCS_REASON_ST_OUTAGE) {
            adcs_mode_set(s, (int32_t)ADCS_MODE_RATE_DAMPING, ADCS_REASON_ST_OUTAGE, t, 1);
        }
    } else if (s->mode_reason == (int32_t)ADCS_REASON_ST_OUTAGE) {
        if (adcs_time_diff_us(t, s->mode_since_us) >= s->params.mode_min_dwell_us) {
            adcs_mode_set(s, adcs_mode_base(s), ADCS_REASON_ST_RECOVERED, t, 1);
        }
    } else {
        from_damping(s, t, newly_failed, r);
    }
}

int32_t adcs_mode_dead_reckoned(const adcs_fsw_state_t *s)
{
    int32_t dr = 0;
    if (s->mode == (int32_t)ADCS_MODE_RATE_DAMPING) {
        if (s->mode_reason == (int32_t)ADCS_REASON_ST_OUTAGE) {
            dr = 1;
        } else if (s->mode_reason == (int32_t)ADCS_REASON_TABLE_CORRUPT) {
            dr = outage_long(s);
        } else {
            /* a measured rate */
        }
    }
    return dr;
}

void adcs_mode_rate_damping(adcs_fsw_state_t *s, const adcs_vec3_t *w, adcs_vec3_t *u)
{
    const adcs_torque_t umax = adcs_params_u_max(&s->params.wheels);
    adcs_torque_t h[3];
    const adcs_fsw_params_t *prm = &s->params; /* const: the table as adcs_m3a_mul_to takes it */
    adcs_m3a_mul_to(prm->J_B, w->v, h);         /* J w */
    int32_t sat = 0;
    for (int i = 0; i < 3; ++i) {
        const adcs_torque_t ui = adcs_neg(adcs_mul(s->params.rd_gain, h[i]));
        u->v[i] = adcs_clamp(ui, adcs_neg(umax), umax);
        if (u->v[i] != ui) {
            sat = 1;
        }
        if ((int32_t)i == s->ua_axis) {
            u->v[i] = adcs_r(0.0);
        }
    }
    if (sat != 0) {
        adcs_count_inc(&s->rd_sat_count);
    }
}
