/* Closed-loop rotor control (4.2) and rotor estimation (4.3) in the flight core:
 * the PID of Table 4.1 and the MIT-rule MRAC of Table 4.2 driving the DC rotor of
 * sim.h (2.41)-(2.47) from measured speeds, the RLS / ct-RLS of (4.12)-(4.13) on the
 * ARX model of H_{U->I}, the Thesis erratum of the printed update, and (with
 * FC_ROTOR_TWIN=file, written by tests/model/test_rotor_twins.py) the C against the Python
 * twins gcs.model.rotor_control / gcs.model.rls on the same inputs. */
#include <stdlib.h>
#include <string.h>

#include "fc_mrac.h"
#include "fc_rls.h"
#include "fc_rotor_ctrl.h"
#include "harness.h"
#include "sim.h"

/* Rotor 1 on a speed step 0 -> target with measured speeds; returns the speed after
 * `seconds` and the largest duty seen. */
static double closed_step(fc_rotor_control_kind kind, double target, double seconds, double *max_duty) {
    fc_params p = *fc_params_crazyflie2();
    p.rotor_control = kind;
    fc_rotor_ctrl c;
    fc_rotor_ctrl_init(&c);
    double w[4] = {0}, i[4] = {0};
    float cmd[4], stat[4] = {0}, pwm[4], meas[4], cur[4];
    *max_duty = 0.0;
    int n = (int)(seconds * 1000.0);
    for (int k = 0; k < n; k++) {
        for (int r = 0; r < 4; r++) {
            cmd[r] = (float)target;
            meas[r] = (float)w[r];
            cur[r] = (float)i[r];
        }
        fc_rotor_ctrl_measure(&c, meas, cur);
        fc_rotor_ctrl_update(&c, &p, cmd, stat, 1, 1e-3f, pwm);
        CHECK(fc_rotor_ctrl_closed(&c, &p));
        for (int r = 0; r < 4; r++) {
            CHECK(pwm[r] >= 0.0f && pwm[r] <= 1.0f);
            if (pwm[r] > *max_duty) *max_duty = pwm[r];
            sim_dc_rotor(&p, pwm[r], 1e-3, &w[r], &i[r]);
        }
    }
    return w[0];
}

static void test_pid_and_mrac_reach_the_reference(void) {
    double dmax;
    double w_pid = closed_step(FC_ROTOR_PID, 2000.0, 3.0, &dmax);
    CHECK_NEAR(w_pid, 2000.0, 40.0);
    CHECK(dmax <= 1.0);
    double w_mrac = closed_step(FC_ROTOR_MRAC, 2000.0, 8.0, &dmax);
    CHECK_NEAR(w_mrac, 2000.0, 100.0);
    printf("rotor 0 -> 2000 rad/s: PID %.1f after 3 s, MRAC %.1f after 8 s\n", w_pid, w_mrac);
}

static void test_without_measurements_it_stays_open_loop(void) {
    fc_params p = *fc_params_crazyflie2();
    p.rotor_control = FC_ROTOR_PID;
    fc_rotor_ctrl c;
    fc_rotor_ctrl_init(&c);
    float cmd[4] = {1800, 1800, 1800, 1800}, stat[4] = {0.6f, 0.6f, 0.6f, 0.6f}, pwm[4];
    fc_rotor_ctrl_update(&c, &p, cmd, stat, 1, 1e-3f, pwm);
    CHECK(!fc_rotor_ctrl_closed(&c, &p));
    float meas[4] = {1800, 1800, 1800, 1800};
    fc_rotor_ctrl_measure(&c, meas, 0);
    CHECK(fc_rotor_ctrl_closed(&c, &p));
    for (unsigned k = 0; k <= FC_ROTOR_MEAS_STALE; k++) fc_rotor_ctrl_update(&c, &p, cmd, stat, 1, 1e-3f, pwm);
    CHECK(!fc_rotor_ctrl_closed(&c, &p)); /* stale: back to the open-loop law */
    float bad[4] = {1800, NAN, 1800, 1800};
    fc_rotor_ctrl_measure(&c, bad, 0);
    CHECK(!fc_rotor_ctrl_closed(&c, &p));
}

/* The ARX model (4.9) with theta = [a1 a0 b1 b0] of a stable second-order system. */
static const float theta_true[4] = {-1.6f, 0.64f, 0.5f, 0.3f};

static double rls_error_after(const fc_rls_params *rp, int n, int printed_update) {
    fc_rls r;
    fc_rls_init(&r, rp, 0);
    float I[3] = {0}, U[3] = {0};
    for (int k = 0; k < n; k++) {
        U[0] = (float)(sin(0.05 * k) + 0.5 * sin(0.31 * k));
        float phi[4] = {-I[1], -I[2], U[1], U[2]};
        float y = 0.0f;
        for (int j = 0; j < 4; j++) y += phi[j] * theta_true[j];
        I[0] = y;
        if (printed_update) { /* (4.12) as printed: theta += eps P theta */
            float eps = y, Pt[4];
            for (int j = 0; j < 4; j++) eps -= phi[j] * r.theta[j];
            for (int a = 0; a < 4; a++) {
                Pt[a] = 0.0f;
                for (int b = 0; b < 4; b++) Pt[a] += r.P[a][b] * r.theta[b];
            }
            for (int a = 0; a < 4; a++) r.theta[a] += eps * Pt[a];
        } else {
            fc_rls_update(&r, phi, y);
        }
        I[2] = I[1]; I[1] = I[0];
        U[2] = U[1]; U[1] = U[0];
    }
    double e = 0.0;
    for (int j = 0; j < 4; j++) e += (r.theta[j] - theta_true[j]) * (r.theta[j] - theta_true[j]);
    return sqrt(e);
}

static void test_rls_and_constant_trace_converge(void) {
    fc_rls_params rls = FC_SHARED_RLS_RLS; /* Table 4.4 (facts.toml [rls]) */
    fc_rls_params ct = FC_SHARED_RLS_CT_RLS;
    rls.delta = 100.0f; /* small P0 converges too slowly for a short unit test */
    CHECK(rls_error_after(&rls, 2000, 0) < 1e-3);
    CHECK(rls_error_after(&ct, 2000, 0) < 1e-2);
    fc_rls r;
    fc_rls_init(&r, &ct, 0);
    float phi[4] = {0.1f, 0.2f, 1.0f, 0.5f};
    for (int k = 0; k < 100; k++) fc_rls_update(&r, phi, 1.0f);
    CHECK_NEAR(fc_rls_trace(&r), (double)ct.c1 + 4.0 * (double)ct.c2, (double)ct.c1 * 1e-4); /* c1 + tr(c2 I) */
}

/* Thesis erratum (4.12): theta_k = theta_{k-1} + eps_k P_k theta_{k-1} never leaves 0. */
static void test_printed_update_never_leaves_zero(void) {
    fc_rls_params rls = {100.0f, 0.97f, 0.0f, 0.0f};
    CHECK(rls_error_after(&rls, 2000, 1) > 0.5 * sqrt(1.6 * 1.6 + 0.64 * 0.64 + 0.25 + 0.09));
}

/* FC_ROTOR_TWIN: `mrac <n>` rows uc y u_python theta_u theta_y, then `rls <n>` rows
 * phi(4) y theta_python(4) (ct-RLS of Table 4.4 from theta = 0). */
static void test_twins(void) {
    const char *path = getenv("FC_ROTOR_TWIN");
    if (!path) {
        printf("FC_ROTOR_TWIN not set: twin comparison skipped\n");
        return;
    }
    FILE *f = fopen(path, "r");
    CHECK(f != 0);
    if (!f) return;
    const fc_params *p = fc_params_crazyflie2();
    fc_mrac m;
    fc_mrac_init(&m, &p->mrac_rotor, 0.002f);
    int n = 0;
    CHECK(fscanf(f, " mrac %d", &n) == 1);
    for (int k = 0; k < n && k < 100000; k++) {
        double uc, y, u, tu, ty;
        CHECK(fscanf(f, "%lf %lf %lf %lf %lf", &uc, &y, &u, &tu, &ty) == 5);
        float uc_ = fc_mrac_update(&m, (float)uc, (float)y, 0.0f, 1.0e9f);
        CHECK_NEAR(uc_, u, 1e-3 * fabs(u) + 1e-4); /* u = theta_u uc - theta_y y cancels */
        CHECK_NEAR(m.theta_u, tu, 1e-3 * fabs(tu) + 1e-9);
        CHECK_NEAR(m.theta_y, ty, 1e-3 * fabs(ty) + 1e-9);
    }
    fc_rls r;
    fc_rls_init(&r, &p->rls_rotor, 0);
    CHECK(fscanf(f, " rls %d", &n) == 1);
    for (int k = 0; k < n && k < 100000; k++) {
        double v[9];
        for (int j = 0; j < 9; j++) CHECK(fscanf(f, "%lf", &v[j]) == 1);
        float phi[4] = {(float)v[0], (float)v[1], (float)v[2], (float)v[3]};
        fc_rls_update(&r, phi, (float)v[4]);
        /* c1 / c2 = 1e7 (Table 4.4) makes P ill-conditioned: float32 drifts from float64
         * by up to ~0.5 % along the weakly excited directions; a wrong formula is off by
         * far more */
        for (int j = 0; j < 4; j++) CHECK_NEAR(r.theta[j], v[5 + j], 1e-2 * fabs(v[5 + j]) + 2e-3);
    }
    fclose(f);
}

TEST_MAIN("rotor_closed", test_pid_and_mrac_reach_the_reference,
          test_without_measurements_it_stays_open_loop, test_rls_and_constant_trace_converge,
          test_printed_update_never_leaves_zero, test_twins)
