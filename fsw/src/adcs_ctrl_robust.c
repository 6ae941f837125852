/**
 * @file adcs_ctrl_robust.c
 * @brief Robust PD-type (3.11-3.12) and PID-type (3.20) laws [001 3.3.2], gains [001 4.3, 4.4].
 */
#include "adcs/adcs_ctrl_robust.h"
#include "adcs/adcs_check.h"

#include <stddef.h>

#include "adcs/adcs_spd3.h"

#define ADCS_ROBUST_SYM_TOL 1.0e-6   /* relative symmetry tolerance of K_p1, K_d1 */
#define ADCS_ROBUST_MIN_PIVOT 1.0e-9 /* Cholesky pivots of K_p1, K_d1 [N m], [N m s] */

static void robust_fill(adcs_ctrl_robust_params_t *p, double dt_s, double kp_d, double kp_o, double kp2,
                        double kd_d, double kd_o)
{
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            p->Kp1[r][c] = adcs_hgain_r((r == c) ? kp_d : kp_o);
            p->Kd1[r][c] = adcs_hgain_r((r == c) ? kd_d : kd_o);
        }
    }
    p->kp2 = adcs_hgain_r(kp2);
    p->u_max_Nm = adcs_r(2.0e-3); /* RW-0.03 [001 Tab 3.2] */
    p->dt_s = adcs_r(dt_s);
}

void adcs_ctrl_robust_params_default_pd(adcs_ctrl_robust_params_t *p, double dt_s)
{
    if (p == NULL) {
        return;
    }
    /* [001 4.3] */
    robust_fill(p, dt_s, 1.8721e6, -0.1969e6, 1.3787e6, 1.8261e6, 1.0435e6);
    p->integral = 0;
    p->b1 = adcs_r(1.0); /* not printed for the PD-type; unused by (3.11) */
    p->b2 = adcs_r(16.1222);
    p->ki = adcs_r(0.0);
}

void adcs_ctrl_robust_params_default_pid(adcs_ctrl_robust_params_t *p, double dt_s)
{
    if (p == NULL) {
        return;
    }
    /* [001 4.4] */
    robust_fill(p, dt_s, 1.1004e9, -0.0968e9, 8.6713e8, 1.3318e9, 0.8636e9);
    p->integral = 1;
    p->b1 = adcs_r(19.2771);
    p->b2 = adcs_r(265.8488);
    p->ki = adcs_r(13324.0);
}

static int robust_spd(const adcs_real_t m[3][3])
{
    adcs_mat3_t a;
    adcs_real_t scale = adcs_r(0.0);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            if (!adcs_in_range(m[r][c], -1.0e12, 1.0e12)) {
                return 0;
            }
            a.m[r][c] = m[r][c];
            scale = adcs_max(scale, adcs_abs(m[r][c]));
        }
    }
    if (!(scale > adcs_r(0.0))) {
        return 0;
    }
    /* relative test: divide by the largest entry so 1e9-sized gains are checked like 1-sized ones */
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) { a.m[r][c] = adcs_div(a.m[r][c], scale); }
    }
    return adcs_m3_is_spd(&a, adcs_r(ADCS_ROBUST_SYM_TOL), adcs_r(ADCS_ROBUST_MIN_PIVOT));
}

adcs_status_t adcs_ctrl_robust_params_validate(const adcs_ctrl_robust_params_t *p)
{
    if (p == NULL) {
        return ADCS_E_NULL;
    }
    if ((p->integral != 0) && (p->integral != 1)) {
        return ADCS_E_PARAM;
    }
    if ((robust_spd(p->Kp1) == 0) || (robust_spd(p->Kd1) == 0)) {
        return ADCS_E_PARAM;
    }
    if (!adcs_in_range(p->kp2, 0.0, 1.0e12) || !(p->kp2 > adcs_r(0.0)) ||
        !adcs_in_range(p->b1, 1.0e-9, 1.0e9) || !adcs_in_range(p->b2, 1.0e-9, 1.0e9) ||
        !adcs_in_range(p->ki, 0.0, 1.0e12) || !adcs_in_range(p->u_max_Nm, 1.0e-9, 10.0) ||
        !adcs_in_range(p->dt_s, 1.0e-6, 1.0)) {
        return ADCS_E_PARAM;
    }
    if ((p->integral == 1) && !(p->ki > adcs_r(0.0))) {
        return ADCS_E_PARAM; /* (3.21) */
    }
    return ADCS_OK;
}

void adcs_ctrl_robust_init(adcs_ctrl_robust_state_t *s)
{
    if (s == NULL) {
        return;
    }
    s->eta = adcs_v3_zero();
    s->sat_count = 0;
    s->aw_hold_count = 0;
}

void adcs_ctrl_robust_reset(adcs_ctrl_robust_state_t *s)
{
    if (s == NULL) {
        return;
    }
    s->eta = adcs_v3_zero();
}

/* m v for a raw 3x3 array */
static adcs_vec3_t robust_mv(const adcs_real_t m[3][3], adcs_vec3_t v)
{
    adcs_vec3_t out;
    for (int r = 0; r < 3; ++r) {
        adcs_real_t acc = adcs_r(0.0);
        for (int c = 0; c < 3; ++c) { acc = adcs_mac(m[r][c], v.v[c], acc); }
        out.v[r] = acc;
    }
    return out;
}

/* (a I - S(q)) x = a x - q x x */
static adcs_vec3_t robust_aI_minus_S(adcs_real_t a, adcs_vec3_t q, adcs_vec3_t x)
{
    return adcs_v3_sub(adcs_v3_scale(x, a), adcs_v3_cross(q, x));
}

adcs_status_t adcs_ctrl_robust_step(const adcs_ctrl_robust_params_t *p, adcs_ctrl_robust_state_t *s,
                                    const adcs_ctrl_pd_in_t *in, adcs_ctrl_robust_out_t *out)
{
    if ((p == NULL) || (s == NULL) || (in == NULL) || (out == NULL)) {
        return ADCS_E_NULL;
    }
    out->q_BR = adcs_quat_conj(adcs_quat_error(in->q_BN_est, in->q_BN_ref));
    out->w_e_B = adcs_v3_sub(in->w_BN_B_est, in->w_BN_B_ref);
    adcs_vec3_t qv;
    for (int i = 0; i < 3; ++i) { qv.v[i] = out->q_BR.q[i]; }
    const adcs_real_t q4 = out->q_BR.q[3];
    /* K(q_e) q_e = (q4 I - S(q)) K_p1 q + k_p2 (1 - q4) q   (3.12) */
    const adcs_vec3_t kq = adcs_v3_add(robust_aI_minus_S(q4, qv, robust_mv(p->Kp1, qv)),
                                       adcs_v3_scale(qv, adcs_mul(p->kp2, adcs_sub(adcs_r(1.0), q4))));
    const adcs_vec3_t pd = adcs_v3_add(kq, robust_mv(p->Kd1, out->w_e_B));
    /* K_p1, K_d1, k_p2 are high-gain class: the factor -1/b2 brings the sum back to a torque */
    adcs_vec3_t u = adcs_v3_scale(pd, adcs_hgain_form(adcs_neg(adcs_div(adcs_r(1.0), p->b2))));
    if (p->integral != 0) {
        u = adcs_v3_sub(u, adcs_v3_scale(s->eta, p->ki)); /* - k_i eta (3.20) */
    }
    out->torque_unsat_B = u;
    out->saturated = 0;
    for (int i = 0; i < 3; ++i) {
        out->torque_B.v[i] = adcs_clamp(u.v[i], adcs_neg(p->u_max_Nm), p->u_max_Nm);
        if (out->torque_B.v[i] != u.v[i]) {
            out->saturated = out->saturated + 1;
        }
    }
    if (out->saturated > 0) {
        adcs_count_inc(&s->sat_count);
    }
    if (p->integral != 0) {
        /* eta' = q + b2/(2 b1) [(2 - q4) I - S(q)] w_e   (3.20) */
        const adcs_real_t w = adcs_div(p->b2, adcs_mul(adcs_r(2.0), p->b1));
        const adcs_vec3_t rate = robust_aI_minus_S(adcs_sub(adcs_r(2.0), q4), qv, out->w_e_B);
        const adcs_vec3_t d = adcs_v3_add(qv, adcs_v3_scale(rate, w));
        const adcs_real_t eta_max = adcs_div(p->u_max_Nm, p->ki);
        for (int i = 0; i < 3; ++i) {
            /* the integral term is -k_i eta: integrating d_i moves u_i by -k_i dt d_i */
            const int pushes_out = (((u.v[i] > p->u_max_Nm) && (d.v[i] < adcs_r(0.0))) ||
                                    ((u.v[i] < adcs_neg(p->u_max_Nm)) && (d.v[i] > adcs_r(0.0)))) ? (int)1 : (int)0;
            if (pushes_out != 0) {
                adcs_count_inc(&s->aw_hold_count);
            } else {
                const adcs_real_t e = adcs_mac(p->dt_s, d.v[i], s->eta.v[i]);
                s->eta.v[i] = adcs_clamp(e, adcs_neg(eta_max), eta_max);
            }
        }
    }
    return ADCS_OK;
}
