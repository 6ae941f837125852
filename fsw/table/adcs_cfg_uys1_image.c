/**
 * @file adcs_cfg_uys1_image.c
 * @brief The UYS-1 default table image [001]: what a flight image boots with and what a scenario's [fsw]
 *        table is resolved on top of (docs/tables.md). Values not given by the thesis are marked "assumed".
 *        Variant independent (doubles): every numeric variant converts the same image (adcs_params_from_image).
 */
#include "adcs/adcs_table_image.h"

#include <string.h>

#define UYS1_DEG ADCS_DEG2RAD

/* The robust gain structure of [001 4.3, 4.4]: diagonal d, off-diagonal o. */
static void sym2(double m[9], double d, double o)
{
    for (int i = 0; i < 9; ++i) { m[i] = ((i % 4) == 0) ? d : o; }
}

static void uys1_estimators(adcs_table_image_t *t)
{
    static const double q_diag[4] = {1.3538e-12, 1.3538e-12, 2.1662e-11, 0.0};     /* [001 4.1] */
    static const double r_diag[4] = {3.3847e-7, 3.3847e-7, 1.0154e-5, 1.1458e-11}; /* [001 4.2] */
    static const double att_deg[3] = {0.002, 0.002, 0.02};  /* Sinclair S3S [001 Table 3.1], used as 1-sigma */
    static const double rate_deg_s[3] = {0.03, 0.03, 0.3};
    t->estimator[0] = 1; /* ekf */
    t->gyro[0] = 0;      /* UYS-1 carries no gyro [001] */
    for (int i = 0; i < 4; ++i) {
        t->ekf_Q_diag[i] = q_diag[i];
        t->ekf_R_diag[i] = r_diag[i];
        t->ekf_P0_diag[i] = r_diag[i]; /* initialised from one measurement: its covariance */
    }
    t->ekf_gate_nis[0] = 18.47;   /* chi-square, 4 degrees of freedom, 99.9 % */
    t->ekf_max_rejects[0] = 10;   /* assumed */
    /* 1e-5 N m over a 0.5 s star-tracker interval: 1e-5 * sqrt(0.5) = 7e-6 N m s^0.5 (docs/mekf.md) */
    t->mekf_torque_noise_sq[0] = 7.0e-6 * 7.0e-6;
    for (int i = 0; i < 3; ++i) {
        t->mekf_R_att[i] = (att_deg[i] * UYS1_DEG) * (att_deg[i] * UYS1_DEG);
        t->mekf_R_rate[i] = (rate_deg_s[i] * UYS1_DEG) * (rate_deg_s[i] * UYS1_DEG);
    }
    /* gyro form (a gyro of the class of the scenarios' gyro): 0.15 deg/sqrt(h), 0.5 deg/h/sqrt(h), 20 deg/h */
    t->mekf_gyro_arw_sq[0] = (0.15 * UYS1_DEG / 60.0) * (0.15 * UYS1_DEG / 60.0);
    t->mekf_gyro_rrw_sq[0] = (0.5 * UYS1_DEG / 3600.0 / 60.0) * (0.5 * UYS1_DEG / 3600.0 / 60.0);
    t->mekf_gyro_bias0_var[0] = (20.0 * UYS1_DEG / 3600.0) * (20.0 * UYS1_DEG / 3600.0);
    t->mekf_gate_nis[0] = 22.46;  /* chi-square, 6 degrees of freedom, 99.9 % */
    t->mekf_max_rejects[0] = 10;  /* assumed */
}

static void uys1_wheels(adcs_table_image_t *t)
{
    /* three Sinclair RW-0.03 on x, y, z: 2 mNm, 30 mNms [001 Table 3.2] */
    t->n_wheels[0] = 3;
    for (int j = 0; j < 4; ++j) {
        for (int c = 0; c < 3; ++c) { t->wheel_axis_B[(3 * j) + c] = ((j < 3) && (c == j)) ? 1.0 : 0.0; }
        t->wheel_enabled[j] = (j < 3) ? 1 : 0;
        t->wheel_torque_max_Nm[j] = 2.0e-3;
        t->wheel_h_max_Nms[j] = 30.0e-3;
    }
    t->wheel_limit[0] = 0; /* clip: each wheel saturates alone, as the thesis simulates */
}

static void uys1_laws(adcs_table_image_t *t)
{
    t->controller[0] = 1;  /* pd */
    t->kp[0] = 1.0;        /* [001 4.1] */
    t->kd[0] = 2.5;        /* [001 4.1] */
    sym2(t->robust_pd_Kp1, 1.8721e6, -0.1969e6); /* [001 4.3] */
    t->robust_pd_kp2[0] = 1.3787e6;
    sym2(t->robust_pd_Kd1, 1.8261e6, 1.0435e6);
    t->robust_pd_b1[0] = 1.0;  /* not printed for the PD-type; unused by (3.11) */
    t->robust_pd_b2[0] = 16.1222;
    t->robust_pd_ki[0] = 0.0;
    sym2(t->robust_pid_Kp1, 1.1004e9, -0.0968e9); /* [001 4.4] */
    t->robust_pid_kp2[0] = 8.6713e8;
    sym2(t->robust_pid_Kd1, 1.3318e9, 0.8636e9);
    t->robust_pid_b1[0] = 19.2771;
    t->robust_pid_b2[0] = 265.8488;
    t->robust_pid_ki[0] = 13324.0;
    t->ua_law[0] = 1;      /* cnbq [001 4.4] */
    t->ua_saturate[0] = 1;
    t->ua_k[0] = 0.4;
    t->ua_g[0] = 1.2;
    for (int i = 0; i < 4; ++i) { t->ua_a[i] = 0.04; }
    t->ua_kD[0] = 0.5;
    t->ua_hybrid_eps[0] = 1.0e-4;
    t->ua_K[0] = 10.0;
    t->ua_K[1] = 10.0;
    t->ua_den_min[0] = 1.0e-12; /* assumed */
    t->ua_axis[0] = 2;          /* [001 3.3.3]: the thesis fails the z (third) wheel */
}

static void uys1_modes(adcs_table_image_t *t)
{
    t->q_unit_tol[0] = 1.0e-3;       /* assumed: sensor quaternions are unit to ~1e-6 */
    t->w_meas_max_rad_s[0] = 0.5;    /* assumed: ~29 deg/s, beyond any UYS-1 manoeuvre */
    t->h_meas_max_Nms[0] = 36.0e-3;  /* assumed: 1.2 x the 30 mNms wheel limit */
    t->st_outage_us[0] = 2000000;    /* assumed: 2 s = 4 missed samples at 2 Hz */
    t->fdir_enabled[0] = 1;          /* assumed: 1 mNm, 0.1 s filter, 0.5 s persistence */
    t->fdir_threshold_Nm[0] = 1.0e-3;
    t->fdir_filter_s[0] = 0.1;
    t->fdir_persist_steps[0] = 50;
    t->rd_enter_rad_s[0] = 0.349;    /* assumed: 20 deg/s, above the slew peaks of every pointing law on the UYS-1
                                        scenarios (PD 180 deg slew ~12 deg/s), i.e. a tumble */
    t->rd_exit_rad_s[0] = 0.0349;    /* assumed: 2 deg/s, hysteresis factor 10 */
    t->rd_dwell_us[0] = 5000000;     /* assumed: 5 s below rd_exit before pointing */
    t->rd_gain[0] = 0.5;             /* assumed: 2 s time constant when unsaturated */
    t->st_fallback_us[0] = 30000000; /* assumed: 30 s of outage before giving up pointing */
    t->mode_min_dwell_us[0] = 5000000; /* assumed: 5 s minimum in the outage fallback */
    t->table_scrub_bytes[0] = 8;     /* assumed: the f64 table is re-checked every ~2 s at 100 Hz */
}

void adcs_cfg_uys1_image(adcs_table_image_t *img)
{
    if (img != NULL) {
        (void)memset(img, 0, sizeof *img);
        img->dt_s[0] = 0.01; /* [001 4.4] */
        /* J = diag(0.1521, 0.1521, 0.0375) kg m^2 [001 3.1] */
        img->J_B[0] = 0.1521;
        img->J_B[4] = 0.1521;
        img->J_B[8] = 0.0375;
        img->q_ref[3] = 1.0; /* identity */
        uys1_estimators(img);
        uys1_wheels(img);
        uys1_laws(img);
        uys1_modes(img);
    }
}
