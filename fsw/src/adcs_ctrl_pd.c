/**
 * @file adcs_ctrl_pd.c
 * @brief PD-empirical controller [001 3.7-3.10].
 *
 * Sign: with q_e = q_est^-1 (x) q_ref, an estimate rotated by +theta about axis e from the reference gives
 * q_e = (-e sin(theta/2), cos(theta/2)), so 2 k_p J q_e,v q_e,4 = -k_p J e sin(theta): restoring.
 */
#include "adcs/adcs_ctrl_pd.h"
#include "adcs/adcs_check.h"

#include <stddef.h>

void adcs_ctrl_pd_params_default(adcs_ctrl_pd_params_t *p, const double J_B[3])
{
    if ((p != NULL) && (J_B != NULL)) {
        p->kp = adcs_r(1.0);
        p->kd = adcs_r(2.5);
        for (int i = 0; i < 3; ++i) { p->J_B[i] = adcs_r(J_B[i]); }
    }
}

adcs_status_t adcs_ctrl_pd_params_validate(const adcs_ctrl_pd_params_t *p)
{
    adcs_status_t st = ADCS_E_NULL;
    if (p != NULL) {
        int32_t bad = 0;
        adcs_req_range(&bad, p->kp, 0.0, 1.0e3);
        adcs_req_range(&bad, p->kd, 0.0, 1.0e3);
        for (int i = 0; i < 3; ++i) {
            adcs_req_range(&bad, p->J_B[i], 0.0, 1.0e6);
            adcs_req_pos(&bad, p->J_B[i]);
        }
        st = (bad == 0) ? ADCS_OK : ADCS_E_PARAM;
    }
    return st;
}

adcs_status_t adcs_ctrl_pd_step(const adcs_ctrl_pd_params_t *p, const adcs_ctrl_pd_in_t *in,
                                adcs_ctrl_pd_out_t *out)
{
    if ((p == NULL) || (in == NULL) || (out == NULL)) {
        return ADCS_E_NULL; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    adcs_quat_t qe;
    adcs_quat_error_to(&in->q_BN_est, &in->q_BN_ref, &qe);
    out->q_err = qe;
    /* The small-angle error, the rate error and the error angle are written out here with the operations of
     * adcs_quat_small_angle, adcs_v3_sub and adcs_quat_angle (same results, bit for bit): four calls and
     * their argument copies were most of this function's cost. */
    const adcs_real_t two_q4 = adcs_add(qe.q[3], qe.q[3]); /* 2 q_e,4: exact, as the product by 2 */
    for (int i = 0; i < 3; ++i) {
        /* Phi_e,i = 2 q_e,i q_e,4 (3.10), w_e = w_ref - w_est */
        const adcs_real_t err = adcs_mul(two_q4, qe.q[i]);
        const adcs_real_t w_err = adcs_sub(in->w_BN_B_ref.v[i], in->w_BN_B_est.v[i]);
        out->err_B.v[i] = err;
        out->w_err_B.v[i] = w_err;
        /* tau_i = k_p J_i Phi_e,i + k_d J_i w_e,i (3.8) */
        const adcs_real_t prop = adcs_mul(adcs_mul(p->kp, p->J_B[i]), err);
        out->torque_B.v[i] = adcs_mac(adcs_mul(p->kd, p->J_B[i]), w_err, prop);
    }
    /* |q_e,v|^2 in the order of adcs_v3_dot */
    const adcs_real_t vv = adcs_mac(qe.q[2], qe.q[2], adcs_mac(qe.q[1], qe.q[1], adcs_mul(qe.q[0], qe.q[0])));
    /* total error angle 2 atan2(|q_e,v|, |q_e,4|): exact at every angle (telemetry) */
    const adcs_real_t half = adcs_atan2(adcs_sqrt(vv), adcs_abs(qe.q[3]));
    out->err_angle = adcs_add(half, half);
    return ADCS_OK;
}
