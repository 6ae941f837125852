/**
 * @file adcs_range_probe.c
 * @brief Signal-range probe of the flight core (host only, never part of the flight step): replays a recorded
 *        run through the f64 core (the reader of adcs_app_replay.h) and, after every step, walks the explicit
 *        state and output structs, recording per signal the largest magnitude, the smallest non-zero one, the
 *        number of samples and a histogram of floor(log2 |x|). The basis of the 32-bit Q formats in
 *        docs/fixed-point.md (tools/fixed_ranges merges the runs and chooses the formats).
 *
 * Intermediates the state does not keep come from the compile-time hooks of adcs_range_probe.h: this program
 * links a second build of the f64 core with ADCS_RANGE_PROBE defined (the flight libraries are built without
 * it, where the hooks expand to nothing). From the hooked prior covariance the probe forms S (EKF: P- + R;
 * MEKF: H P- H^T + R, whose off-diagonal magnitudes are those of P-); the Cholesky factors, gains, innovations
 * and the robust law's high-gain products are recorded as the core computed them.
 *
 * The replayed core must reproduce the recorded run bit for bit (identical: encoded telemetry and commands),
 * and the covariance diagonal read from the state must equal the recorded telemetry's at every step
 * (p_diag_tlm_max_abs_diff = 0): the probe reads the same numbers the run flew.
 *
 * usage: adcs_range_probe LOG
 * Prints one JSON object. Exit 0: the replay was identical and the covariance check passed; 1 otherwise; 2 usage
 * or log error.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "adcs/adcs_range_probe.h"
#include "adcs_app_replay.h"

#if !defined(ADCS_REAL_F64) || !defined(ADCS_RANGE_PROBE)
#error "the range probe is built on the f64 core with ADCS_RANGE_PROBE"
#endif

#define PROBE_MAX_SIGNALS 80
#define PROBE_HIST_LO (-140) /* bins floor(log2 |x|) from PROBE_HIST_LO to PROBE_HIST_HI (clamped) */
#define PROBE_HIST_HI 60
#define PROBE_HIST_N (PROBE_HIST_HI - PROBE_HIST_LO + 1)

typedef struct {
    const char *name;
    const char *cls;   /* signal class (docs/fixed-point.md) */
    double min_nonzero;
    double max_abs;
    long samples;      /* values recorded (zeros included) */
    long zeros;
    long nonfinite;
    long hist[PROBE_HIST_N];
} signal_t;

static signal_t g_sig[PROBE_MAX_SIGNALS];
static int g_nsig;
static long g_overflow; /* values of signals beyond PROBE_MAX_SIGNALS (must stay 0) */
static const adcs_fsw_state_t *g_fsw; /* the core being replayed (the hooks need its R) */

static signal_t *sig(const char *name, const char *cls)
{
    for (int i = 0; i < g_nsig; ++i) {
        if (strcmp(g_sig[i].name, name) == 0) { return &g_sig[i]; }
    }
    if (g_nsig == PROBE_MAX_SIGNALS) { return NULL; }
    signal_t *s = &g_sig[g_nsig++];
    memset(s, 0, sizeof *s);
    s->name = name;
    s->cls = cls;
    s->min_nonzero = HUGE_VAL;
    return s;
}

static void rec(const char *name, const char *cls, double x)
{
    signal_t *s = sig(name, cls);
    if (s == NULL) {
        g_overflow++;
        return;
    }
    s->samples++;
    const double a = fabs(x);
    if (!isfinite(a)) {
        s->nonfinite++;
    } else if (a == 0.0) {
        s->zeros++;
    } else {
        if (a > s->max_abs) { s->max_abs = a; }
        if (a < s->min_nonzero) { s->min_nonzero = a; }
        int e;
        (void)frexp(a, &e); /* a in [2^(e-1), 2^e) */
        int b = e - 1;
        b = (b < PROBE_HIST_LO) ? PROBE_HIST_LO : ((b > PROBE_HIST_HI) ? PROBE_HIST_HI : b);
        s->hist[b - PROBE_HIST_LO]++;
    }
}

static void rec_n(const char *name, const char *cls, const double *x, int n)
{
    for (int i = 0; i < n; ++i) { rec(name, cls, x[i]); }
}

/* The hooks of the core (adcs_range_probe.h). */
void adcs_range_probe_note(const char *name, const adcs_real_t *x, int32_t n)
{
    if (strcmp(name, "ekf.P_prior") == 0) { /* S = P- + R (H = I) */
        for (int i = 0; i < 4; ++i) {
            rec("ekf.S_diag", "cov", x[i * 4 + i] + g_fsw->params.ekf.R_diag[i]);
            for (int j = i + 1; j < 4; ++j) { rec("ekf.S_offdiag", "cov", x[i * 4 + j]); }
        }
    } else if (strcmp(name, "ekf.L_inv") == 0) { /* packed upper triangle: the diagonal at 0, 4, 7, 9 */
        for (int k = 0; k < n; ++k) {
            const int diag = (k == 0) || (k == 4) || (k == 7) || (k == 9);
            rec(diag ? "ekf.L_inv_diag" : "ekf.L_inv_offdiag", "icov_sqrt", x[k]);
        }
    } else if (strcmp(name, "ekf.A") == 0) { /* A = R S^-1 = I - K */
        for (int i = 0; i < 4; ++i) {
            for (int j = 0; j < 4; ++j) {
                rec("ekf.I_minus_K", "unit", x[i * 4 + j]);
                rec("ekf.K", "unit", (i == j) ? 1.0 - x[i * 4 + j] : -x[i * 4 + j]);
            }
        }
    } else if (strcmp(name, "ekf.nu") == 0) {
        rec_n("ekf.nu", "unit", x, n);
    } else if (strcmp(name, "mekf.P_prior") == 0) { /* S = H P- H^T + R, H = diag(I, +-I) */
        for (int i = 0; i < 6; ++i) {
            rec((i < 3) ? "mekf.S_att_diag" : "mekf.S_rate_diag", "cov", x[i * 6 + i] + g_fsw->mekf.r_diag[i]);
            for (int j = i + 1; j < 6; ++j) { rec("mekf.S_offdiag", "cov", x[i * 6 + j]); }
        }
    } else if (strcmp(name, "mekf.nu") == 0) {
        rec_n("mekf.nu_att", "unit", x, 3);
        rec_n("mekf.nu_rate", "rate", x + 3, 3);
    } else if (strcmp(name, "mekf.L") == 0) { /* lower triangle, 1/l_jj on the diagonal */
        for (int i = 0; i < 6; ++i) {
            rec("mekf.L_inv_diag", "icov_sqrt", x[i * 6 + i]);
            for (int j = 0; j < i; ++j) { rec("mekf.L_offdiag", "cov_sqrt", x[i * 6 + j]); }
        }
    } else if (strcmp(name, "mekf.L_inv_nu") == 0) {
        rec_n("mekf.L_inv_nu", "icov_sqrt", x, n);
    } else if (strcmp(name, "mekf.S_inv_nu") == 0) {
        rec_n("mekf.S_inv_nu", "icov", x, n);
    } else if (strcmp(name, "mekf.K") == 0) {
        rec_n("mekf.K", "unit", x, n);
    } else if (strcmp(name, "mekf.Phi") == 0) {
        rec_n("mekf.Phi", "unit", x, n);
    } else if (strcmp(name, "mekf.dtheta") == 0) {
        rec_n("mekf.dtheta", "unit", x, n);
    } else if ((strcmp(name, "robust.Kp_term") == 0) || (strcmp(name, "robust.Kd_term") == 0)) {
        rec_n(name, "hgain", x, n);
    } else {
        rec_n(name, "unclassified", x, n);
    }
}

typedef struct {
    long tlm_compared;
    double p_diag_diff;
    long first_diff;
} probe_t;

/* The explicit state and outputs after every step. */
static void on_step(void *ctx, const adcs_fsw_state_t *f, const adcs_fsw_in_t *in, const adcs_fsw_out_t *out)
{
    (void)ctx;
    (void)in;
    if (f->ekf.initialized != 0) {
        rec_n("ekf.q_BN", "unit", f->ekf.q_BN.q, 4);
        for (int i = 0; i < 4; ++i) {
            rec("ekf.P_diag", "cov", f->ekf.P.m[i][i]);
            for (int j = i + 1; j < 4; ++j) { rec("ekf.P_offdiag", "cov", f->ekf.P.m[i][j]); }
        }
    }
    if (f->mekf.initialized != 0) {
        const adcs_mekf_state_t *m = &f->mekf;
        rec_n("mekf.q_BN", "unit", m->q_BN.q, 4);
        rec_n("mekf.w_BN_B", "rate", m->w_BN_B.v, 3);
        if (f->params.gyro != 0) { rec_n("mekf.bias", "rate", m->bias.v, 3); }
        rec_n("mekf.h_prev_B", "torque", m->h_prev_B.v, 3);
        for (int i = 0; i < 6; ++i) {
            rec((i < 3) ? "mekf.P_att_diag" : "mekf.P_rate_diag", "cov", m->P.m[i][i]);
            for (int j = i + 1; j < 6; ++j) { rec("mekf.P_offdiag", "cov", m->P.m[i][j]); }
        }
        rec_n("mekf.Q_d", "cov", m->q_d, ADCS_MEKF_NQ);
        rec_n("mekf.R", "cov", m->r_diag, ADCS_MEKF_N);
    }
    if (out->est_initialized != 0) {
        rec_n("q_BN_est", "unit", out->q_BN_est.q, 4);
        rec_n("w_BN_B_est", "rate", out->w_BN_B_est.v, 3);
        rec_n("q_err", "unit", out->q_err.q, 4);
        rec_n("err_B_deg", "angle", out->err_B_deg.v, 3);
        rec("err_angle_deg", "angle", out->err_angle_deg);
    }
    if (out->nis_dof > 0) { rec("nis", "nis", out->nis); }
    rec_n("torque_body_Nm", "torque", out->torque_body_Nm.v, 3);
    rec_n("torque_wheel_Nm", "torque", out->torque_wheel_Nm, out->n_wheels);
    rec_n("wheel_h_Nms", "torque", f->h_Nms, f->params.wheels.n_wheels);
    rec_n("fdir.r_f", "torque", f->fdir.r_f, f->params.wheels.n_wheels);
    rec_n("w_BN_B_meas", "rate", f->w_BN_B_meas.v, 3);
    rec_n("w_dr", "rate", f->w_dr.v, 3);
    rec_n("u_prev_B", "torque", f->u_prev_B.v, 3);
    if (f->active_ctrl == ADCS_CTRL_ROBUST_PID) {
        rec_n("robust.eta", "integrator", f->robust.eta.v, 3);
        for (int i = 0; i < 3; ++i) { rec("robust.ki_eta", "torque", f->robust.eta.v[i] * f->params.robust_pid.ki); }
    }
    if (f->active_ctrl == ADCS_CTRL_UNDERACTUATED) { rec_n("ua.w_d_prev", "rate", f->ua.w_d_prev.v, 3); }
}

static void on_tlm(void *ctx, const adcs_fsw_state_t *f, const adcs_fsw_telemetry_t *rec_tlm,
                   adcs_fsw_telemetry_t *new_tlm)
{
    static uint8_t buf_a[4096], buf_b[4096];
    probe_t *p = (probe_t *)ctx;
    memcpy(new_tlm->link_drop_count, rec_tlm->link_drop_count, sizeof new_tlm->link_drop_count);
    const int na = adcs_fsw_telemetry_t_encode(buf_a, 0, (int)sizeof buf_a, rec_tlm);
    const int nb = adcs_fsw_telemetry_t_encode(buf_b, 0, (int)sizeof buf_b, new_tlm);
    if ((na != nb || memcmp(buf_a, buf_b, (size_t)na) != 0) && p->first_diff < 0) { p->first_diff = (long)rec_tlm->step; }
    /* the covariance diagonal of the state against the recorded telemetry of the same step */
    const int ekf = (f->params.estimator == ADCS_EST_EKF) || (f->params.estimator == ADCS_EST_EKF_AS_PUBLISHED);
    for (int i = 0; i < rec_tlm->n_state && i < ADCS_FSW_P_DIAG_MAX; ++i) {
        const double v = (ekf && i < 4) ? f->ekf.P.m[i][i] : ((!ekf && i < 6) ? f->mekf.P.m[i][i] : (double)NAN);
        const double e = fabs(v - rec_tlm->P_diag[i]);
        if (!(e <= p->p_diag_diff)) { p->p_diag_diff = isnan(e) ? (double)INFINITY : e; }
    }
    p->tlm_compared++;
}

static void on_cmd(void *ctx, const adcs_wheel_cmd_t *rec_cmd, const adcs_wheel_cmd_t *new_cmd)
{
    static uint8_t buf_a[4096], buf_b[4096];
    probe_t *p = (probe_t *)ctx;
    const int na = adcs_wheel_cmd_t_encode(buf_a, 0, (int)sizeof buf_a, rec_cmd);
    const int nb = adcs_wheel_cmd_t_encode(buf_b, 0, (int)sizeof buf_b, new_cmd);
    if ((na != nb || memcmp(buf_a, buf_b, (size_t)na) != 0) && p->first_diff < 0) { p->first_diff = (long)rec_cmd->step; }
}

static void print_num(double x)
{
    if (isfinite(x)) { printf("%.17g", x); } else { printf("null"); }
}

int main(int argc, char **argv)
{
    static adcs_fsw_state_t fsw;
    if (argc != 2) {
        fprintf(stderr, "usage: %s LOG\n", argv[0]);
        return 2;
    }
    probe_t p = {0, 0.0, -1};
    g_fsw = &fsw;
    const adcs_app_replay_hooks_t hooks = {on_step, on_tlm, on_cmd, &p};
    adcs_app_replay_stats_t st;
    if (adcs_app_replay_log(argv[1], "adcs_range_probe", &fsw, &hooks, &st) != 0) { return 2; }
    const int identical = (p.first_diff < 0) && (st.bad_events == 0) && (st.steps > 0);
    const int ok = identical && (p.p_diag_diff == 0.0) && (p.tlm_compared == st.steps) && (g_overflow == 0);
    printf("{\"variant\": \"%s\", \"steps\": %ld, \"identical\": %s, \"first_diff_step\": ", ADCS_VARIANT_NAME,
           st.steps, identical ? "true" : "false");
    if (p.first_diff < 0) { printf("null"); } else { printf("%ld", p.first_diff); }
    printf(", \"undecodable_events\": %ld, \"tables_loaded\": %ld, \"tables_refused\": %ld, \"tlm_compared\": %ld, "
           "\"p_diag_tlm_max_abs_diff\": ", st.bad_events, st.tables_loaded, st.tables_refused, p.tlm_compared);
    print_num(p.p_diag_diff);
    printf(", \"signals_dropped\": %ld, \"hist_lo\": %d, \"signals\": {", g_overflow, PROBE_HIST_LO);
    for (int i = 0; i < g_nsig; ++i) {
        const signal_t *s = &g_sig[i];
        printf("%s\n  \"%s\": {\"class\": \"%s\", \"samples\": %ld, \"zeros\": %ld, \"nonfinite\": %ld, \"max_abs\": ",
               i ? "," : "", s->name, s->cls, s->samples, s->zeros, s->nonfinite);
        print_num(s->max_abs);
        printf(", \"min_nonzero\": ");
        print_num(s->min_nonzero);
        printf(", \"log2_hist\": {");
        int first = 1;
        for (int b = 0; b < PROBE_HIST_N; ++b) {
            if (s->hist[b] != 0) {
                printf("%s\"%d\": %ld", first ? "" : ", ", b + PROBE_HIST_LO, s->hist[b]);
                first = 0;
            }
        }
        printf("}}");
    }
    printf("}}\n");
    return ok ? 0 : 1;
}
