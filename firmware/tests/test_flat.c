/* Flatness (3.7)-(3.30) against independent checks: hover, the translational
 * dynamics, rates from the rotation's finite difference (R^T dR/dt = [w]x), angular
 * accelerations from the rates' finite difference, torques from Euler's equation.
 * Parameter set: crazyflie2. */
#include <string.h>

#include "fc_flat.h"
#include "fc_traj.h"
#include "harness.h"

static void test_hover(void) {
    const fc_params *p = fc_params_crazyflie2();
    fc_setpoint s;
    memset(&s, 0, sizeof(s));
    s.yaw = 0.7f;
    fc_flat f;
    CHECK(fc_flatness(p, &s, &f));
    CHECK_NEAR(f.thrust, 0.027 * 9.81, 1e-6);
    CHECK_NEAR(f.q.w, cos(0.35), 1e-6);
    CHECK_NEAR(f.q.z, sin(0.35), 1e-6);
    CHECK_NEAR(fc_vec3_norm(f.omega), 0.0, 1e-7);
    CHECK_NEAR(fc_vec3_norm(f.torque), 0.0, 1e-12);
}

static void test_free_fall_is_flagged(void) {
    fc_setpoint s;
    memset(&s, 0, sizeof(s));
    s.acc.z = -9.81f;
    fc_flat f;
    CHECK(fc_flatness(fc_params_crazyflie2(), &s, &f) == 0);
    CHECK(f.thrust == 0.0f);
    CHECK(f.torque.x == 0.0f);
}

/* A smooth aggressive flat-output trajectory: sinusoids in all four outputs. */
static fc_piece test_piece(void) {
    fc_piece p;
    memset(&p, 0, sizeof(p));
    p.type = FC_PIECE_SINUSOID;
    p.duration = 10.0f;
    const float prm[4][6] = {{1.0f, 0.0f, 0.0f, 0.0f, 2.0f, 0.0f},
                             {0.8f, 0.05f, 0.0f, 0.0f, 1.5f, 0.4f},
                             {0.3f, 0.0f, 1.0f, 0.0f, 3.0f, 0.1f},
                             {0.9f, 0.0f, 0.2f, 0.0f, 0.8f, 0.0f}};
    for (int a = 0; a < 4; a++) {
        memcpy(p.c[a], prm[a], sizeof(prm[a]));
    }
    return p;
}

static void test_against_dynamics(void) {
    const fc_params *p = fc_params_crazyflie2();
    fc_piece pc = test_piece();
    const double h = 1e-3;
    double worst_w = 0, worst_a = 0, worst_T = 0;
    for (int k = 1; k < 40; k++) {
        float t = 0.2f * (float)k;
        fc_setpoint s0, s1, s2;
        fc_piece_eval(&pc, t - (float)h, &s0);
        fc_piece_eval(&pc, t, &s1);
        fc_piece_eval(&pc, t + (float)h, &s2);
        fc_flat f0, f1, f2;
        CHECK(fc_flatness(p, &s0, &f0) && fc_flatness(p, &s1, &f1) && fc_flatness(p, &s2, &f2));
        /* m a = T z_B - m g z (3.11) */
        fc_vec3 zb = fc_mat3_col(f1.r, 2);
        worst_T = fmax(worst_T, fabs(f1.thrust * zb.x / p->mass - s1.acc.x));
        worst_T = fmax(worst_T, fabs(f1.thrust * zb.z / p->mass - p->gravity - s1.acc.z));
        /* yaw of R equals the flat output (ZYX) */
        fc_vec3 eta = fc_quat_to_euler(f1.q);
        CHECK_NEAR(cos(eta.z), cos(s1.yaw), 1e-4);
        CHECK_NEAR(sin(eta.z), sin(s1.yaw), 1e-4);
        /* [w]x = R^T dR/dt, central difference */
        fc_mat3 dR = fc_mat3_scale(fc_mat3_sub(f2.r, f0.r), (float)(1.0 / (2 * h)));
        fc_vec3 w_fd = fc_mat3_vee(fc_mat3_mul(fc_mat3_transpose(f1.r), dR));
        worst_w = fmax(worst_w, fc_vec3_norm(fc_vec3_sub(w_fd, f1.omega)));
        /* alpha = d omega / dt */
        fc_vec3 a_fd = fc_vec3_scale(fc_vec3_sub(f2.omega, f0.omega), (float)(1.0 / (2 * h)));
        double an = fc_vec3_norm(f1.alpha);
        worst_a = fmax(worst_a, fc_vec3_norm(fc_vec3_sub(a_fd, f1.alpha)) / (1.0 + an));
        /* (3.30) */
        double I[3] = {p->inertia[0], p->inertia[1], p->inertia[2]};
        double w[3] = {f1.omega.x, f1.omega.y, f1.omega.z};
        double tz = I[2] * f1.alpha.z + (w[0] * I[1] * w[1] - w[1] * I[0] * w[0]);
        CHECK_NEAR(f1.torque.z, tz, 1e-9);
    }
    CHECK(worst_T < 1e-4);
    CHECK(worst_w < 2e-3);  /* float32 finite differences */
    CHECK(worst_a < 2e-3);  /* catches the thesis's phi_dot in place of theta_dot in (3.28) */
    printf("flat: max |w - w_fd| %.3g rad/s, max rel |alpha - alpha_fd| %.3g\n", worst_w, worst_a);
}

TEST_MAIN("flat", test_hover, test_free_fall_is_flagged, test_against_dynamics)
