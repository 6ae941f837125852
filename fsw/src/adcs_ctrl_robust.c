/**
 * @file adcs_ctrl_robust.c
 * @brief Robust PD-type (3.11-3.12) and PID-type (3.20) laws [001 3.3.2], gains [001 4.3, 4.4].
 */
#include "adcs/adcs_ctrl_robust.h"
#include "adcs/adcs_check.h"
#include "adcs/adcs_range_probe.h"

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
    if (p != NULL) {
        /* [001 4.3] */
        robust_fill(p, dt_s, 1.8721e6, -0.1969e6, 1.3787e6, 1.8261e6, 1.0435e6);
        p->integral = 0;
        p->b1 = adcs_r(1.0); /* not printed for the PD-type; unused by (3.11) */
        p->b2 = adcs_r(16.1222);
        p->ki = adcs_r(0.0);
    }
}

void adcs_ctrl_robust_params_default_pid(adcs_ctrl_robust_params_t *p, double dt_s)
{
    if (p != NULL) {
        /* [001 4.4] */
        robust_fill(p, dt_s, 1.1004e9, -0.0968e9, 8.6713e8, 1.3318e9, 0.8636e9);
        p->integral = 1;
        p->b1 = adcs_r(19.2771);
        p->b2 = adcs_r(265.8488);
        p->ki = adcs_r(13324.0);
    }
}

int adcs_ctrl_robust_gain_spd(const adcs_real_t m[3][3])
{
    adcs_mat3_t a;
    adcs_real_t scale = adcs_r(0.0);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) {
            if (adcs_in_range(m[r][c], -1.0e12, 1.0e12) == 0) {
                return 0; /* cppcheck-suppress misra-c2012-15.5 ; early return */
            }
            a.m[r][c] = m[r][c];
            scale = adcs_max(scale, adcs_abs(m[r][c]));
        }
    }
    if (!(scale > adcs_r(0.0))) {
        return 0; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    /* relative test: divide by the largest entry so 1e9-sized gains are checked like 1-sized ones */
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) { a.m[r][c] = adcs_div(a.m[r][c], scale); }
    }
    return adcs_m3_is_spd(&a, adcs_r(ADCS_ROBUST_SYM_TOL), adcs_r(ADCS_ROBUST_MIN_PIVOT));
}

adcs_status_t adcs_ctrl_robust_params_validate(const adcs_ctrl_robust_params_t *p)
{
    adcs_status_t st = ADCS_E_NULL;
    if (p != NULL) {
        int32_t bad = 0;
        adcs_req_int(&bad, p->integral, 0, 1);
        /* the gain tests do arithmetic: each only after the checks before it passed, as a chain of returns would */
        if (bad == 0) {
            adcs_req(&bad, adcs_ctrl_robust_gain_spd(p->Kp1));
        }
        if (bad == 0) {
            adcs_req(&bad, adcs_ctrl_robust_gain_spd(p->Kd1));
        }
        adcs_req_range(&bad, p->kp2, 0.0, 1.0e12);
        adcs_req_pos(&bad, p->kp2);
        adcs_req_range(&bad, p->b1, 1.0e-9, 1.0e9);
        adcs_req_range(&bad, p->b2, 1.0e-9, 1.0e9);
        adcs_req_range(&bad, p->ki, 0.0, 1.0e12);
        adcs_req_range(&bad, p->u_max_Nm, 1.0e-9, 10.0);
        adcs_req_range(&bad, p->dt_s, 1.0e-6, 1.0);
        if (p->integral == 1) {
            adcs_req_pos(&bad, p->ki); /* (3.21) */
        }
        st = (bad == 0) ? ADCS_OK : ADCS_E_PARAM;
    }
    return st;
}

void adcs_ctrl_robust_init(adcs_ctrl_robust_state_t *s)
{
    if (s != NULL) {
        s->eta = adcs_v3_zero();
        s->sat_count = 0;
        s->aw_hold_count = 0;
    }
}

void adcs_ctrl_robust_reset(adcs_ctrl_robust_state_t *s)
{
    if (s != NULL) {
        s->eta = adcs_v3_zero();
    }
}

/* out = (a I - S(q)) x = a x - q x x, with the operations of adcs_v3_scale, adcs_v3_cross and adcs_v3_sub */
static void robust_aI_minus_S(adcs_real_t a, const adcs_real_t q[3], const adcs_real_t x[3], adcs_real_t out[3])
{
    const adcs_real_t c0 = adcs_sub(adcs_mul(q[1], x[2]), adcs_mul(q[2], x[1]));
    const adcs_real_t c1 = adcs_sub(adcs_mul(q[2], x[0]), adcs_mul(q[0], x[2]));
    const adcs_real_t c2 = adcs_sub(adcs_mul(q[0], x[1]), adcs_mul(q[1], x[0]));
    out[0] = adcs_sub(adcs_mul(x[0], a), c0);
    out[1] = adcs_sub(adcs_mul(x[1], a), c1);
    out[2] = adcs_sub(adcs_mul(x[2], a), c2);
}

/*
 * The law works on plain arrays through the helpers above (no adcs_vec3_t by value: in f64 each such
 * argument or result is a 24-byte copy on the stack); every expression keeps the operations and their
 * order of the adcs_v3_* form it replaces, so the results are unchanged bit for bit.
 */
/* The integrator of the PID-type law: eta' = q + b2/(2 b1) [(2 - q4) I - S(q)] w_e (3.20), frozen on an axis whose
 * unclamped torque u is beyond u_max and which integrating would push further out (anti-windup), |k_i eta| <= u_max. */
static void robust_integrate(const adcs_ctrl_robust_params_t *p, adcs_ctrl_robust_state_t *s, const adcs_real_t qv[3],
                             const adcs_real_t we[3], adcs_real_t q4, const adcs_real_t u[3])
{
    adcs_real_t t[3];
    const adcs_real_t w = adcs_div(p->b2, adcs_mul(adcs_r(2.0), p->b1));
    robust_aI_minus_S(adcs_sub(adcs_r(2.0), q4), qv, we, t);
    const adcs_real_t eta_max = adcs_div(p->u_max_Nm, p->ki);
    for (int i = 0; i < 3; ++i) {
        const adcs_real_t d = adcs_add(qv[i], adcs_mul(t[i], w));
        /* the integral term is -k_i eta: integrating d moves u_i by -k_i dt d */
        const int pushes_out = (((u[i] > p->u_max_Nm) && (d < adcs_r(0.0))) ||
                                ((u[i] < adcs_neg(p->u_max_Nm)) && (d > adcs_r(0.0)))) ? (int)1 : (int)0;
        if (pushes_out != 0) {
            adcs_count_inc(&s->aw_hold_count);
        } else {
            const adcs_real_t e = adcs_mac(p->dt_s, d, s->eta.v[i]);
            s->eta.v[i] = adcs_clamp(e, adcs_neg(eta_max), eta_max);
        }
    }
}

adcs_status_t adcs_ctrl_robust_step(const adcs_ctrl_robust_params_t *p, adcs_ctrl_robust_state_t *s,
                                    const adcs_ctrl_pd_in_t *in, adcs_ctrl_robust_out_t *out)
{
    if ((p == NULL) || (s == NULL) || (in == NULL) || (out == NULL)) {
        return ADCS_E_NULL; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    adcs_quat_t qe;
    adcs_quat_error_to(&in->q_BN_est, &in->q_BN_ref, &qe);
    adcs_real_t qv[3];  /* [-] vector part of q_BR = conj(q_e) */
    adcs_real_t we[3];  /* [rad/s] w_est - w_ref */
    for (int i = 0; i < 3; ++i) {
        qv[i] = adcs_neg(qe.q[i]);
        out->q_BR.q[i] = qv[i];
        we[i] = adcs_sub(in->w_BN_B_est.v[i], in->w_BN_B_ref.v[i]);
        out->w_e_B.v[i] = we[i];
    }
    const adcs_real_t q4 = qe.q[3];
    out->q_BR.q[3] = q4;
    /* K(q_e) q_e = (q4 I - S(q)) K_p1 q + k_p2 (1 - q4) q   (3.12), then + K_d1 w_e */
    adcs_real_t t[3];
    adcs_real_t kq[3];
    adcs_m3a_mul_to(p->Kp1, qv, t);
    robust_aI_minus_S(q4, qv, t, kq);
    adcs_m3a_mul_to(p->Kd1, we, t);
    const adcs_real_t k2 = adcs_mul(p->kp2, adcs_sub(adcs_r(1.0), q4));
    ADCS_RANGE_PROBE_NOTE("robust.Kp_term", kq, 3);
    ADCS_RANGE_PROBE_NOTE("robust.Kd_term", t, 3);
    /* K_p1, K_d1, k_p2 are high-gain class: the factor -1/b2 brings the sum back to a torque */
    const adcs_real_t g = adcs_hgain_form(adcs_neg(adcs_div(adcs_r(1.0), p->b2)));
    adcs_real_t u[3];
    out->saturated = 0;
    for (int i = 0; i < 3; ++i) {
        u[i] = adcs_mul(adcs_add(adcs_add(kq[i], adcs_mul(qv[i], k2)), t[i]), g);
        if (p->integral != 0) {
            u[i] = adcs_sub(u[i], adcs_mul(s->eta.v[i], p->ki)); /* - k_i eta (3.20) */
        }
        out->torque_unsat_B.v[i] = u[i];
        out->torque_B.v[i] = adcs_clamp(u[i], adcs_neg(p->u_max_Nm), p->u_max_Nm);
        if (out->torque_B.v[i] != u[i]) {
            out->saturated = out->saturated + 1;
        }
    }
    if (out->saturated > 0) {
        adcs_count_inc(&s->sat_count);
    }
    if (p->integral != 0) {
        robust_integrate(p, s, qv, we, q4, u);
    }
    return ADCS_OK;
}
