/**
 * @file adcs_cfg_uys1.c
 * @brief UYS-1 parameter table [001]. Values not given by the thesis are marked "assumed".
 */
#include "adcs_cfg_uys1.h"

#include <stddef.h>

void adcs_cfg_uys1_fill(adcs_fsw_params_t *p)
{
    if (p == NULL) {
        return;
    }
    static const double dt_s = 0.01;                               /* [s] [001 4.4] */
    static const double j_diag[3] = {0.1521, 0.1521, 0.0375};      /* [kg m^2] [001 3.1] */
    p->dt_s = adcs_r(dt_s);
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) { p->J_B[r][c] = adcs_r((r == c) ? j_diag[r] : 0.0); }
    }
    p->estimator = (int32_t)ADCS_EST_EKF;
    p->controller = (int32_t)ADCS_CTRL_PD_EMPIRICAL;
    p->kp = adcs_r(1.0);  /* [001 4.1] */
    p->kd = adcs_r(2.5);  /* [001 4.1] */
    p->q_BN_ref = adcs_quat_identity();
    p->w_BN_B_ref = adcs_v3_zero();
    adcs_ekf_params_default(&p->ekf, dt_s); /* Q, R [001 4.1, 4.2]; P0 = R, gate, reject limit assumed */
    p->gyro = 0;                              /* UYS-1 carries no gyro [001] (future work) */
    adcs_mekf_params_default(&p->mekf, dt_s); /* S3S noise, 7e-6 N m s^0.5 disturbance (docs/mekf.md) */
    adcs_wheels_params_default(&p->wheels, dt_s); /* 3 wheels on x, y, z; 2 mNm, 30 mNms [001 Tab 3.2] */
    p->q_unit_tol = adcs_r(1.0e-3);        /* assumed: sensor quaternions are unit to ~1e-6 */
    p->w_meas_max_rad_s = adcs_r(0.5);     /* assumed: ~29 deg/s, beyond any UYS-1 manoeuvre */
    p->h_meas_max_Nms = adcs_r(36.0e-3);   /* assumed: 1.2 x the 30 mNms wheel limit */
    p->st_outage_us = (int64_t)2000000;    /* assumed: 2 s = 4 missed samples at 2 Hz */
    adcs_ctrl_robust_params_default_pd(&p->robust_pd, dt_s);   /* gains [001 4.3] */
    adcs_ctrl_robust_params_default_pid(&p->robust_pid, dt_s); /* gains [001 4.4] */
    adcs_ctrl_ua_params_default(&p->ua, j_diag, dt_s);         /* [001 4.4]: CNBQ, a = 0.04, k = 0.4, g = 1.2 */
    p->ua_axis = 2;                        /* [001 3.3.3]: the thesis fails the z (third) wheel */
    adcs_fdir_params_default(&p->fdir, dt_s); /* assumed: 1 mNm, 0.1 s filter, 0.5 s persistence */
    p->rd_enter_rad_s = adcs_r(0.349);     /* assumed: 20 deg/s, above the slew peaks of every pointing law on
                                              the UYS-1 scenarios (PD 180 deg slew ~12 deg/s), i.e. a tumble */
    p->rd_exit_rad_s = adcs_r(0.0349);     /* assumed: 2 deg/s, hysteresis factor 10 */
    p->rd_dwell_us = (int64_t)5000000;     /* assumed: 5 s below rd_exit before pointing */
    p->rd_gain = adcs_r(0.5);              /* assumed: 2 s time constant when unsaturated */
    p->st_fallback_us = (int64_t)30000000; /* assumed: 30 s of outage before giving up pointing */
    p->mode_min_dwell_us = (int64_t)5000000; /* assumed: 5 s minimum in the outage fallback */
}
