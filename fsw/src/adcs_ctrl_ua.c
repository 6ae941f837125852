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
    if ((p == NULL) || (J_B == NULL)) {
        return;
    }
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

adcs_status_t adcs_ctrl_ua_params_validate(const adcs_ctrl_ua_params_t *p)
{
    if (p == NULL) {
        return ADCS_E_NULL;
    }
    if ((p->law < (int32_t)ADCS_UA_LAW_HORRI_PALMER) || (p->law > (int32_t)ADCS_UA_LAW_HYBRID) ||
        ((p->saturate != 0) && (p->saturate != 1))) {
        return ADCS_E_PARAM;
    }
    if (!adcs_in_range(p->k, 1.0e-9, 1.0e3) || !adcs_in_range(p->g, 1.0e-9, 1.0e3) ||
        !adcs_in_range(p->kD_prime, 0.0, 1.0e3) || !adcs_in_range(p->hybrid_eps, 0.0, 1.0) ||
        !adcs_in_range(p->den_min, 1.0e-30, 1.0e-2) || !adcs_in_range(p->u_max_Nm, 1.0e-9, 10.0) ||
        !adcs_in_range(p->dt_s, 1.0e-6, 1.0)) {
        return ADCS_E_PARAM;
    }
    for (int i = 0; i < 4; ++i) {
        if (!adcs_in_range(p->a[i], 1.0e-9, 1.0e6)) {
            return ADCS_E_PARAM;
        }
    }
    for (int i = 0; i < 2; ++i) {
        if (!adcs_in_range(p->K_rate[i], 1.0e-9, 1.0e4)) {
            return ADCS_E_PARAM;
        }
    }
    for (int i = 0; i < 3; ++i) {
        if (!adcs_in_range(p->J_B[i], 1.0e-9, 1.0e6)) {
            return ADCS_E_PARAM;
        }
    }
    return ADCS_OK;
}

void adcs_ctrl_ua_reset(adcs_ctrl_ua_state_t *s)
{
    if (s == NULL) {
        return;
    }
    s->w_d_prev = adcs_v3_zero();
    s->have_prev = 0;
    s->switched = 0;
}

void adcs_ctrl_ua_init(adcs_ctrl_ua_state_t *s)
{
    if (s == NULL) {
        return;
    }
    adcs_ctrl_ua_reset(s);
    s->sat_count = 0;
}

/* x, or sat(x, a) of (3.42) when saturating */
static adcs_real_t ua_sat(const adcs_ctrl_ua_params_t *p, adcs_real_t x, adcs_real_t a)
{
    return (p->saturate != 0) ? adcs_clamp(x, adcs_neg(a), a) : x;
}

void adcs_ctrl_ua_desired_rates(const adcs_ctrl_ua_params_t *p, const adcs_real_t q[4], adcs_real_t kD,
                                adcs_real_t *w_d1, adcs_real_t *w_d2)
{
    if ((p == NULL) || (q == NULL) || (w_d1 == NULL) || (w_d2 == NULL)) {
        return;
    }
    const adcs_real_t n = adcs_max(adcs_mac(q[0], q[0], adcs_mul(q[1], q[1])), p->den_min);
    const adcs_real_t r23 = adcs_div(adcs_mul(q[1], q[2]), n); /* q2 q3 / n */
    const adcs_real_t r13 = adcs_div(adcs_mul(q[0], q[2]), n); /* q1 q3 / n */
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

/*
 * Plain scalars and arrays throughout (no adcs_vec3_t / adcs_quat_t by value: in f64 each is a 24- or 32-byte
 * copy on the stack); every expression keeps the operations and their order of the adcs_v3_* / adcs_quat_*
 * form it replaces, so the results are unchanged bit for bit.
 */
adcs_status_t adcs_ctrl_ua_step(const adcs_ctrl_ua_params_t *p, adcs_ctrl_ua_state_t *s, const adcs_ctrl_ua_in_t *in,
                                adcs_ctrl_ua_out_t *out)
{
    if ((p == NULL) || (s == NULL) || (in == NULL) || (out == NULL)) {
        return ADCS_E_NULL;
    }
    if ((in->failed_axis < 0) || (in->failed_axis > 2)) {
        return ADCS_E_INPUT;
    }
    const int f = (int)in->failed_axis;
    const int ia = (f + 1) % 3; /* thesis axis 1 */
    const int ib = (f + 2) % 3; /* thesis axis 2 */
    /* q_BR = conj(q_e), in the hemisphere q4 >= 0 */
    adcs_quat_t qr;
    adcs_quat_error_to(&in->q_BN_est, &in->q_BN_ref, &qr);
    for (int i = 0; i < 3; ++i) { qr.q[i] = adcs_neg(qr.q[i]); }
    if (qr.q[3] < adcs_r(0.0)) {
        for (int i = 0; i < 4; ++i) { qr.q[i] = adcs_neg(qr.q[i]); }
    }
    out->q_BR = qr;
    adcs_real_t q[4];
    q[0] = qr.q[ia];
    q[1] = qr.q[ib];
    q[2] = qr.q[f];
    q[3] = qr.q[3];
    adcs_real_t kD = adcs_r(0.0);
    if (p->law == (int32_t)ADCS_UA_LAW_HYBRID) {
        if (adcs_abs(adcs_sub(adcs_r(1.0), q[3])) <= p->hybrid_eps) {
            s->switched = 1; /* [001 4.6]: latched at the first T_e */
        }
    }
    if ((p->law == (int32_t)ADCS_UA_LAW_CNBQ) ||
        ((p->law == (int32_t)ADCS_UA_LAW_HYBRID) && (s->switched == 0))) {
        kD = adcs_mul(p->kD_prime, adcs_mul(ua_sign(q[2]), ua_sign(q[3]))); /* (3.44) */
    }
    out->kD = kD;
    adcs_real_t wd1 = adcs_r(0.0);
    adcs_real_t wd2 = adcs_r(0.0);
    adcs_ctrl_ua_desired_rates(p, q, kD, &wd1, &wd2);
    for (int i = 0; i < 3; ++i) { out->w_d_B.v[i] = adcs_r(0.0); }
    out->w_d_B.v[ia] = wd1;
    out->w_d_B.v[ib] = wd2;
    /* w_d' by backward difference (zero on the first step); then w_d becomes the memory */
    const adcs_real_t inv_dt = adcs_div(adcs_r(1.0), p->dt_s);
    adcs_real_t wd_dot[3];
    for (int i = 0; i < 3; ++i) {
        wd_dot[i] = (s->have_prev != 0) ? adcs_mul(adcs_sub(out->w_d_B.v[i], s->w_d_prev.v[i]), inv_dt) : adcs_r(0.0);
        s->w_d_prev.v[i] = out->w_d_B.v[i];
    }
    s->have_prev = 1;
    /* (3.50): u = J (-K (w - w_d) + w_d'), K = diag(K_a, K_b, 0) in the relabelled axes, w = w_est - w_ref */
    for (int i = 0; i < 3; ++i) { out->torque_unsat_B.v[i] = adcs_r(0.0); }
    const int ax[2] = {ia, ib};
    for (int j = 0; j < 2; ++j) {
        const int i = ax[j];
        const adcs_real_t w_e = adcs_sub(in->w_BN_B_est.v[i], in->w_BN_B_ref.v[i]);
        const adcs_real_t e = adcs_sub(w_e, out->w_d_B.v[i]);
        out->torque_unsat_B.v[i] = adcs_mul(p->J_B[i], adcs_mac(adcs_neg(p->K_rate[j]), e, wd_dot[i]));
    }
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
    return ADCS_OK;
}
