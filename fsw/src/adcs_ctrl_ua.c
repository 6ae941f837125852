/**
 * @file adcs_ctrl_ua.c
 * @brief Underactuated control [001 3.3.3, 4.4]: Horri-Palmer, CNBQ, hybrid, rate loop (3.50).
 */
#include "adcs/adcs_ctrl_ua.h"
#include "adcs/adcs_check.h"
#include "adcs/adcs_ctrl_pd.h"

#include <stddef.h>

static adcs_real_t ua_sign(adcs_real_t x)
{
    adcs_real_t s;
    if (x > adcs_r(0.0)) {
        s = adcs_r(1.0);
    } else if (x < adcs_r(0.0)) {
        s = adcs_r(-1.0);
    } else {
        s = adcs_r(0.0);
    }
    return s;
}

void adcs_ctrl_ua_params_default(adcs_ctrl_ua_params_t *p, const double J_B[3], double dt_s)
{
    if ((p != NULL) && (J_B != NULL)) {
        /* [001 4.4] */
        p->law = (int32_t)ADCS_UA_LAW_CNBQ;
        p->saturate = 1;
        p->k = adcs_r(0.4);
        p->g = adcs_r(1.2);
        for (int i = 0; i < 4; ++i) { p->a[i] = adcs_r(0.04); }
        p->kD_prime = adcs_r(0.5);
        p->hybrid_eps = adcs_r(1.0e-4);
        p->K_rate[0] = adcs_r(10.0);
        p->K_rate[1] = adcs_r(10.0);
        p->den_min = adcs_r(1.0e-12);
        for (int i = 0; i < 3; ++i) { p->J_B[i] = adcs_r(J_B[i]); }
        p->u_max_Nm = adcs_r(2.0e-3);
        p->dt_s = adcs_r(dt_s);
    }
}

adcs_status_t adcs_ctrl_ua_params_validate(const adcs_ctrl_ua_params_t *p)
{
    adcs_status_t st = ADCS_E_NULL;
    if (p != NULL) {
        int32_t bad = 0;
        adcs_req_int(&bad, p->law, (int32_t)ADCS_UA_LAW_HORRI_PALMER, (int32_t)ADCS_UA_LAW_HYBRID);
        adcs_req_int(&bad, p->saturate, 0, 1);
        adcs_req_range(&bad, p->k, 1.0e-9, 1.0e3);
        adcs_req_range(&bad, p->g, 1.0e-9, 1.0e3);
        adcs_req_range(&bad, p->kD_prime, 0.0, 1.0e3);
        adcs_req_range(&bad, p->hybrid_eps, 0.0, 1.0);
        adcs_req_range(&bad, p->den_min, 1.0e-30, 1.0e-2);
        adcs_req_range(&bad, p->u_max_Nm, 1.0e-9, 10.0);
        adcs_req_range(&bad, p->dt_s, 1.0e-6, 1.0);
        for (int i = 0; i < 4; ++i) { adcs_req_range(&bad, p->a[i], 1.0e-9, 1.0e6); }
        for (int i = 0; i < 2; ++i) { adcs_req_range(&bad, p->K_rate[i], 1.0e-9, 1.0e4); }
        for (int i = 0; i < 3; ++i) { adcs_req_range(&bad, p->J_B[i], 1.0e-9, 1.0e6); }
        st = (bad == 0) ? ADCS_OK : ADCS_E_PARAM;
    }
    return st;
}

void adcs_ctrl_ua_reset(adcs_ctrl_ua_state_t *s)
{
    if (s != NULL) {
        s->w_d_prev = adcs_v3_zero();
        s->have_prev = 0;
        s->switched = 0;
    }
}

void adcs_ctrl_ua_init(adcs_ctrl_ua_state_t *s)
{
    if (s != NULL) {
        adcs_ctrl_ua_reset(s);
        s->sat_count = 0;
    }
}

/* x, or sat(x, a) of (3.42) when saturating */
static adcs_real_t ua_sat(const adcs_ctrl_ua_params_t *p, adcs_real_t x, adcs_real_t a)
{
    return (p->saturate != 0) ? adcs_clamp(x, adcs_neg(a), a) : x;
}

/* cppcheck-suppress misra-c2012-8.7 ; library API, docs/deviations.md */
void adcs_ctrl_ua_desired_rates(const adcs_ctrl_ua_params_t *p, const adcs_real_t q[4], adcs_real_t kD,
                                adcs_real_t *w_d1, adcs_real_t *w_d2)
{
    if ((p != NULL) && (q != NULL) && (w_d1 != NULL) && (w_d2 != NULL)) {
        const adcs_real_t n = adcs_mac(q[0], q[0], adcs_mul(q[1], q[1]));
        adcs_real_t r23; /* q2 q3 / n */
        adcs_real_t r13; /* q1 q3 / n */
        if (n > p->den_min) {
            /* Near the target q1, q2 -> 0 and n = q1^2 + q2^2 has few significant bits in fixed point (q1 = 1e-4
             * gives n = 1e-8, about 1e4 LSB of Q23.40). With m = max(|q1|, |q2|), q1 = a m, q2 = b m:
             * q2 q3 / n = b q3 / (m (a^2 + b^2)), where a^2 + b^2 is in [1, 2] and m keeps its own bits. */
            const adcs_real_t m = adcs_max(adcs_abs(q[0]), adcs_abs(q[1]));
            const adcs_real_t a = adcs_div(q[0], m);
            const adcs_real_t b = adcs_div(q[1], m);
            const adcs_real_t nm = adcs_mul(adcs_mac(a, a, adcs_mul(b, b)), m); /* n / m */
            r23 = adcs_div(adcs_mul(b, q[2]), nm);
            r13 = adcs_div(adcs_mul(a, q[2]), nm);
        } else {
            r23 = adcs_div(adcs_mul(q[1], q[2]), p->den_min);
            r13 = adcs_div(adcs_mul(q[0], q[2]), p->den_min);
        }
        const adcs_real_t hkd = adcs_mul(adcs_mul(p->g, kD), adcs_r(0.5)); /* g k_D / 2 */
        /* (3.41) / (3.40) */
        adcs_real_t w1 = adcs_mac(p->g, ua_sat(p, r23, p->a[0]), adcs_neg(adcs_mul(p->k, q[0])));
        adcs_real_t w2 = adcs_sub(adcs_neg(adcs_mul(p->k, q[1])), adcs_mul(p->g, ua_sat(p, r13, p->a[1])));
        /* + (g k_D / 2) sat(q1 q3 / n, a3), + (g k_D / 2) sat(q2 q3 / n, a4)   (3.49) / (3.48) */
        w1 = adcs_mac(hkd, ua_sat(p, r13, p->a[2]), w1);
        w2 = adcs_mac(hkd, ua_sat(p, r23, p->a[3]), w2);
        *w_d1 = w1;
        *w_d2 = w2;
    }
}

/*
 * Plain scalars and arrays throughout (no adcs_vec3_t / adcs_quat_t by value: in f64 each is a 24- or 32-byte
 * copy on the stack); every expression keeps the operations and their order of the adcs_v3_* / adcs_quat_*
 * form it replaces, so the results are unchanged bit for bit.
 */
/* q_BR = conj(q_e) in the hemisphere q4 >= 0 into out, and its elements relabelled (f+1, f+2, f, 4) into q. */
static void ua_relabel(const adcs_ctrl_ua_in_t *in, int f, adcs_ctrl_ua_out_t *out, adcs_real_t q[4])
{
    adcs_quat_t qr;
    adcs_quat_error_to(&in->q_BN_est, &in->q_BN_ref, &qr);
    for (int i = 0; i < 3; ++i) { qr.q[i] = adcs_neg(qr.q[i]); }
    if (qr.q[3] < adcs_r(0.0)) {
        for (int i = 0; i < 4; ++i) { qr.q[i] = adcs_neg(qr.q[i]); }
    }
    out->q_BR = qr;
    q[0] = qr.q[(f + 1) % 3];
    q[1] = qr.q[(f + 2) % 3];
    q[2] = qr.q[f];
    q[3] = qr.q[3];
}

/* k_D of (3.44) for the law; the hybrid law latches k_D = 0 at the first T_e [001 4.6]. */
static adcs_real_t ua_kd(const adcs_ctrl_ua_params_t *p, adcs_ctrl_ua_state_t *s, const adcs_real_t q[4])
{
    adcs_real_t kD = adcs_r(0.0);
    if (p->law == (int32_t)ADCS_UA_LAW_HYBRID) {
        if (adcs_abs(adcs_sub(adcs_r(1.0), q[3])) <= p->hybrid_eps) {
            s->switched = 1;
        }
    }
    if ((p->law == (int32_t)ADCS_UA_LAW_CNBQ) ||
        ((p->law == (int32_t)ADCS_UA_LAW_HYBRID) && (s->switched == 0))) {
        kD = adcs_mul(p->kD_prime, adcs_mul(ua_sign(q[2]), ua_sign(q[3]))); /* (3.44) */
    }
    return kD;
}

/* The rate loop (3.50) on the actuated axes ia, ib: u = J (-K (w - w_d) + w_d'), K = diag(K_a, K_b, 0) in the
 * relabelled axes, w = w_est - w_ref; w_d' by backward difference (zero on the first step), then w_d becomes
 * the memory. */
static void ua_rate_loop(const adcs_ctrl_ua_params_t *p, adcs_ctrl_ua_state_t *s, const adcs_ctrl_ua_in_t *in,
                         int ia, int ib, adcs_ctrl_ua_out_t *out)
{
    const adcs_real_t inv_dt = adcs_div(adcs_r(1.0), p->dt_s);
    adcs_real_t wd_dot[3];
    for (int i = 0; i < 3; ++i) {
        wd_dot[i] = (s->have_prev != 0) ? adcs_mul(adcs_sub(out->w_d_B.v[i], s->w_d_prev.v[i]), inv_dt) : adcs_r(0.0);
        s->w_d_prev.v[i] = out->w_d_B.v[i];
    }
    s->have_prev = 1;
    for (int i = 0; i < 3; ++i) { out->torque_unsat_B.v[i] = adcs_r(0.0); }
    const int ax[2] = {ia, ib};
    for (int j = 0; j < 2; ++j) {
        const int i = ax[j];
        const adcs_real_t w_e = adcs_sub(in->w_BN_B_est.v[i], in->w_BN_B_ref.v[i]);
        const adcs_real_t e = adcs_sub(w_e, out->w_d_B.v[i]);
        out->torque_unsat_B.v[i] = adcs_mul(p->J_B[i], adcs_mac(adcs_neg(p->K_rate[j]), e, wd_dot[i]));
    }
}

/* Per-axis clamp to u_max, counted. */
static void ua_clamp(const adcs_ctrl_ua_params_t *p, adcs_ctrl_ua_state_t *s, adcs_ctrl_ua_out_t *out)
{
    out->saturated = 0;
    for (int i = 0; i < 3; ++i) {
        out->torque_B.v[i] = adcs_clamp(out->torque_unsat_B.v[i], adcs_neg(p->u_max_Nm), p->u_max_Nm);
        if (out->torque_B.v[i] != out->torque_unsat_B.v[i]) {
            out->saturated = out->saturated + 1;
        }
    }
    if (out->saturated > 0) {
        adcs_count_inc(&s->sat_count);
    }
}

adcs_status_t adcs_ctrl_ua_step(const adcs_ctrl_ua_params_t *p, adcs_ctrl_ua_state_t *s, const adcs_ctrl_ua_in_t *in,
                                adcs_ctrl_ua_out_t *out)
{
    adcs_status_t st = ADCS_OK;
    if ((p == NULL) || (s == NULL) || (in == NULL) || (out == NULL)) {
        st = ADCS_E_NULL;
    } else if ((in->failed_axis < 0) || (in->failed_axis > 2)) {
        st = ADCS_E_INPUT;
    } else {
        const int f = (int)in->failed_axis;
        const int ia = (f + 1) % 3; /* thesis axis 1 */
        const int ib = (f + 2) % 3; /* thesis axis 2 */
        adcs_real_t q[4];
        ua_relabel(in, f, out, q);
        const adcs_real_t kD = ua_kd(p, s, q);
        out->kD = kD;
        adcs_real_t wd1 = adcs_r(0.0);
        adcs_real_t wd2 = adcs_r(0.0);
        adcs_ctrl_ua_desired_rates(p, q, kD, &wd1, &wd2);
        for (int i = 0; i < 3; ++i) { out->w_d_B.v[i] = adcs_r(0.0); }
        out->w_d_B.v[ia] = wd1;
        out->w_d_B.v[ib] = wd2;
        ua_rate_loop(p, s, in, ia, ib, out);
        ua_clamp(p, s, out);
    }
    return st;
}
