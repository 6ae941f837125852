/**
 * @file adcs_fdir.c
 * @brief Wheel failure detection by torque/momentum-rate residual with persistence (see adcs_fdir.h).
 */
#include "adcs/adcs_fdir.h"
#include "adcs/adcs_check.h"

#include <stddef.h>

void adcs_fdir_params_default(adcs_fdir_params_t *p, double dt_s)
{
    if (p != NULL) {
        p->enabled = 1;
        p->r_thr_Nm = adcs_r(1.0e-3);
        p->tau_f_s = adcs_r(0.1);
        p->n_persist = 50;
        p->dt_s = adcs_r(dt_s);
        adcs_fdir_params_derive(p);
    }
}

void adcs_fdir_params_derive(adcs_fdir_params_t *p)
{
    if (p != NULL) {
        p->alpha = adcs_div(p->dt_s, adcs_add(p->tau_f_s, p->dt_s));
        p->inv_dt_s = adcs_div(adcs_r(1.0), p->dt_s);
    }
}

adcs_status_t adcs_fdir_params_validate(const adcs_fdir_params_t *p)
{
    adcs_status_t st = ADCS_E_NULL;
    if (p != NULL) {
        int32_t bad = 0;
        adcs_req_int(&bad, p->enabled, 0, 1);
        adcs_req_range(&bad, p->r_thr_Nm, 1.0e-9, 10.0);
        adcs_req_range(&bad, p->tau_f_s, 0.0, 100.0);
        adcs_req_int(&bad, p->n_persist, 1, 1000000);
        adcs_req_range(&bad, p->dt_s, 1.0e-6, 1.0);
        st = (bad == 0) ? ADCS_OK : ADCS_E_PARAM;
    }
    return st;
}

void adcs_fdir_init(adcs_fdir_state_t *s)
{
    if (s != NULL) {
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
            s->h_prev[j] = adcs_r(0.0);
            s->tau_prev[j] = adcs_r(0.0);
            s->have_prev[j] = 0;
            s->r_f[j] = adcs_r(0.0);
            s->count[j] = 0;
            s->failed[j] = 0;
        }
    }
}

void adcs_fdir_set_failed(adcs_fdir_state_t *s, int32_t wheel)
{
    if ((s != NULL) && (wheel >= 0) && (wheel < ADCS_WHEELS_MAX)) {
        s->failed[wheel] = 1;
    }
}

void adcs_fdir_command(adcs_fdir_state_t *s, const adcs_torque_t tau_Nm[ADCS_WHEELS_MAX])
{
    if ((s != NULL) && (tau_Nm != NULL)) {
        for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
            s->tau_prev[j] = (adcs_isfinite(tau_Nm[j]) != 0) ? tau_Nm[j] : adcs_r(0.0);
        }
    }
}

/* Wheel j with a previous sample: residual of the momentum rate against the held command, filtered, and the
 * persistence count; 1 when the wheel is declared failed at this step. */
static int32_t fdir_residual(const adcs_fdir_params_t *p, adcs_fdir_state_t *s, int j, adcs_torque_t h,
                             adcs_real_t alpha, adcs_real_t inv_dt, int32_t n_persist)
{
    int32_t newly = 0;
    const adcs_torque_t hdot = adcs_mul(adcs_sub(h, s->h_prev[j]), inv_dt);
    const adcs_torque_t r = adcs_sub(hdot, s->tau_prev[j]);
    s->r_f[j] = adcs_mac(alpha, adcs_sub(r, s->r_f[j]), s->r_f[j]);
    if (adcs_abs(s->r_f[j]) > p->r_thr_Nm) {
        s->count[j] = s->count[j] + 1;
    } else if (s->count[j] > 0) {
        s->count[j] = s->count[j] - 1;
    } else {
        s->count[j] = 0;
    }
    if (s->count[j] >= n_persist) {
        s->failed[j] = 1;
        newly = 1;
    }
    return newly;
}

adcs_status_t adcs_fdir_step(const adcs_fdir_params_t *p, adcs_fdir_state_t *s, int32_t n_wheels,
                             const adcs_fdir_in_t *in, adcs_fdir_out_t *out)
{
    if ((p == NULL) || (s == NULL) || (in == NULL) || (out == NULL)) {
        return ADCS_E_NULL; /* cppcheck-suppress misra-c2012-15.5 ; early return */
    }
    out->newly_failed = 0;
    const adcs_real_t alpha = p->alpha;   /* derived once per table */
    const adcs_real_t inv_dt = p->inv_dt_s;
    /* loop invariants read once (stores to s could alias them otherwise); detection off examines no wheel */
    const int32_t n_use = (p->enabled != 0) ? n_wheels : 0;
    const int32_t n_persist = p->n_persist;
    for (int j = 0; j < ADCS_WHEELS_MAX; ++j) {
        const int use = ((j < n_use) && (in->h_valid[j] != 0) && (s->failed[j] == 0) &&
                         (adcs_isfinite(in->h_Nms[j]) != 0)) ? (int)1 : (int)0;
        if ((use != 0) && (s->have_prev[j] != 0)) {
            out->newly_failed = out->newly_failed + fdir_residual(p, s, j, in->h_Nms[j], alpha, inv_dt, n_persist);
        }
        if (use != 0) {
            s->h_prev[j] = in->h_Nms[j];
            s->have_prev[j] = 1;
        } else {
            s->have_prev[j] = 0;
        }
        out->failed[j] = s->failed[j];
        out->r_f[j] = s->r_f[j];
    }
    return ADCS_OK;
}
