/* fc_lqr: the gain parameter's parser, the model, its linearisation (A.62) and ZOH
 * (2.59)-(2.60), the Riccati recursion (B.19)-(B.20) against the gains scipy computed
 * (the firmware's defaults, gcs.model.lqr), the law and its conditional anti-windup. */
#include <string.h>

#include "fc_lqr.h"
#include "fc_sat.h"
#include "fc_status.h"
#include "harness.h"

static void test_parse_gains(void) {
    float k[4] = {9, 9, 9, 9};
    int n = -1;
    CHECK(fc_lqr_parse_gains("1,-2.5,3e-4, 4E+1", k, 4, &n) == FC_OK && n == 4);
    CHECK_NEAR(k[0], 1.0, 0);
    CHECK_NEAR(k[1], -2.5, 0);
    CHECK_NEAR(k[2], 3e-4, 1e-10);
    CHECK_NEAR(k[3], 40.0, 0);
    float keep[4] = {7, 7, 7, 7};
    /* too few, too many: FC_ERR_BOUNDS, count read; nothing written */
    CHECK(fc_lqr_parse_gains("1,2,3", keep, 4, &n) == FC_ERR_BOUNDS && n == 3);
    CHECK(fc_lqr_parse_gains("1,2,3,4,5", keep, 4, &n) == FC_ERR_BOUNDS && n == 5);
    /* not a number, not finite, out of bounds, trailing comma: the bad entry's index */
    CHECK(fc_lqr_parse_gains("1,x,3,4", keep, 4, &n) == FC_ERR_INVALID && n == 1);
    CHECK(fc_lqr_parse_gains("1,2,nan,4", keep, 4, &n) == FC_ERR_INVALID && n == 2);
    CHECK(fc_lqr_parse_gains("1,2,inf,4", keep, 4, &n) == FC_ERR_INVALID && n == 2);
    CHECK(fc_lqr_parse_gains("1,2,3,1e999", keep, 4, &n) == FC_ERR_INVALID && n == 3);
    CHECK(fc_lqr_parse_gains("1,2,3,1001", keep, 4, &n) == FC_ERR_INVALID && n == 3);
    CHECK(fc_lqr_parse_gains("1,2,3,", keep, 4, &n) == FC_ERR_INVALID);
    CHECK(fc_lqr_parse_gains("1;2;3;4", keep, 4, &n) == FC_ERR_INVALID && n == 0);
    CHECK(fc_lqr_parse_gains("", keep, 4, &n) == FC_ERR_BOUNDS && n == 0);
    CHECK(fc_lqr_parse_gains("1,2,3,4", keep, 49, &n) == FC_ERR_INVALID);
    CHECK(keep[0] == 7 && keep[3] == 7);
}

static void test_linearisation_at_hover(void) {
    const fc_params *p = fc_params_crazyflie2();
    float x0[8] = {1, 0, 0, 0, 0, 0, 0, 0}, u0[4] = {p->mass * p->gravity, 0, 0, 0};
    float A[64], B[32], xd[8];
    fc_lqr_dynamics(p, x0, u0, xd);
    CHECK_NEAR(xd[1], 0.0, 1e-6); /* hover is an equilibrium */
    fc_lqr_linearise(p, x0, u0, A, B);
    /* (A.62) truncated: double integrators, drag on z_dot, B = [1/m; I^-1] */
    for (int i = 0; i < 8; i++) {
        for (int j = 0; j < 8; j++) {
            double want = ((i == 0 && j == 1) || (i >= 2 && i < 5 && j == i + 3)) ? 1.0 : 0.0;
            if (i == 1 && j == 1) {
                want = -p->drag[2] / p->mass;
            }
            CHECK_NEAR(A[i * 8 + j], want, 2e-3);
        }
    }
    CHECK_NEAR(B[1 * 4 + 0], 1.0 / p->mass, 1e-2);
    for (int a = 0; a < 3; a++) {
        CHECK_NEAR(B[(5 + a) * 4 + 1 + a] * p->inertia[a], 1.0, 1e-3);
    }
    /* tilted: thrust direction and gravity coupling d z_ddot / d phi = -T sin(phi) cos(theta) / m */
    float x1[8] = {1, 0, 0.4f, -0.2f, 0.3f, 0, 0, 0};
    float u1[4] = {0.3f, 0, 0, 0};
    fc_lqr_linearise(p, x1, u1, A, B);
    CHECK_NEAR(A[1 * 8 + 2], -0.3 * sin(0.4) * cos(0.2) / p->mass, 2e-2);
    CHECK_NEAR(B[1 * 4 + 0], cos(0.4) * cos(0.2) / p->mass, 1e-2);
}

static void test_discretisation(void) {
    /* a double integrator: Phi = [[1, h], [0, 1]], Gamma = [h^2/2, h] b */
    float A[64] = {0}, B[32] = {0}, Phi[64], Gam[32];
    A[0 * 8 + 1] = 1.0f;
    B[1 * 4 + 0] = 2.0f;
    float h = 0.01f;
    fc_lqr_discretise(8, A, B, h, Phi, Gam);
    CHECK_NEAR(Phi[0], 1.0, 1e-7);
    CHECK_NEAR(Phi[1], h, 1e-9);
    CHECK_NEAR(Phi[9], 1.0, 1e-7);
    CHECK_NEAR(Gam[0 * 4 + 0], 2.0 * h * h / 2, 1e-9);
    CHECK_NEAR(Gam[1 * 4 + 0], 2.0 * h, 1e-8);
    /* a stable first-order lag: exp(-a h) */
    float A1[64] = {0}, B1[32] = {0};
    A1[0] = -5.0f;
    B1[0] = 5.0f;
    fc_lqr_discretise(8, A1, B1, 0.02f, Phi, Gam);
    CHECK_NEAR(Phi[0], exp(-0.1), 1e-6);
    CHECK_NEAR(Gam[0], 1.0 - exp(-0.1), 1e-6);
}

/* Iterating (B.19) from S = Q converges to the DARE solution: the C recursion gives the
 * default gains that scipy computed (the parameter set's lqr_k, lqri_k: facts.toml
 * [params.vehicles.*.lqr]) */
static void converge(const fc_params *p, int integral, float *K) {
    float x0[8] = {1, 0, 0, 0, 0, 0, 0, 0}, u0[4] = {p->mass * p->gravity, 0, 0, 0};
    float A[64], B[32], Ae[144], Be[48], Phi[144], Gam[48], S[144], S2[144];
    fc_lqr_linearise(p, x0, u0, A, B);
    int n = integral ? 12 : 8;
    const float *q = integral ? p->lqri_q : p->lqr_q;
    if (integral) {
        fc_lqr_extend(A, B, Ae, Be);
        fc_lqr_discretise(12, Ae, Be, 0.001f, Phi, Gam);
    } else {
        fc_lqr_discretise(8, A, B, 0.001f, Phi, Gam);
    }
    memset(S, 0, sizeof(S));
    for (int i = 0; i < n; i++) {
        S[i * n + i] = q[i];
    }
    int ok = 1;
    for (int it = 0; it < 30000 && ok; it++) {
        ok = fc_lqr_riccati_step(n, Phi, Gam, q, p->lqr_r, S, S2, K) == FC_OK;
        memcpy(S, S2, sizeof(S));
    }
    CHECK(ok);
}

static void test_recursion_reaches_the_scipy_gains(void) {
    const fc_params *p = fc_params_crazyflie2();
    float K[48];
    converge(p, 0, K);
    for (int j = 0; j < 4; j++) {
        for (int i = 0; i < 8; i++) {
            double want = p->lqr_k[j][i];
            CHECK_NEAR(K[j * 8 + i], want, 0.01 * fabs(want) + 1e-6);
        }
    }
    converge(p, 1, K);
    for (int j = 0; j < 4; j++) {
        for (int i = 0; i < 12; i++) {
            double want = p->lqri_k[j][i];
            CHECK_NEAR(K[j * 12 + i], want, 0.01 * fabs(want) + 1e-6);
        }
    }
    /* R + B^T S B not positive definite: refused, outputs untouched */
    float Phi[64] = {0}, Gam[32] = {0}, S[64] = {0}, S2[64], q[8] = {0}, r[4] = {-1, 1, 1, 1};
    S2[0] = 42.0f;
    CHECK(fc_lqr_riccati_step(8, Phi, Gam, q, r, S, S2, K) == FC_ERR_INVALID && S2[0] == 42.0f);
    CHECK(fc_lqr_riccati_step(13, Phi, Gam, q, r, S, S2, K) == FC_ERR_INVALID);
}

static void test_law_and_anti_windup(void) {
    const fc_params *p = fc_params_crazyflie2();
    fc_lqr c;
    fc_lqr_init(&c);
    fc_lqr_ref r;
    memset(&r, 0, sizeof(r));
    r.x[0] = 1.2f; /* 20 cm below the reference */
    r.u[0] = p->mass * p->gravity;
    float x[8] = {1.0f, 0, 0, 0, 0, 0, 0, 0}, u[4];
    fc_vec3 up = fc_vec3_make(0, 0, 1);
    fc_lqr_control(&c, p, &p->lqr_k[0][0], 0, x, &r, up, 0.001f, u);
    CHECK_NEAR(u[0], r.u[0] + p->lqr_k[0][0] * 0.2f, 1e-6);
    CHECK_NEAR(u[1], 0.0, 1e-9);
    /* the yaw error is wrapped: reference pi - 0.1, yaw -pi + 0.1 is 0.2 rad away */
    float xw[8] = {1.2f, 0, 0, 0, -3.04159265f, 0, 0, 0};
    r.x[4] = 3.04159265f;
    fc_lqr_control(&c, p, &p->lqr_k[0][0], 0, xw, &r, up, 0.001f, u);
    CHECK_NEAR(u[3], -0.2 * p->lqr_k[3][4], 1e-6);
    r.x[4] = 0.0f;
    /* LQRi integrates while the thrust is within S_T ... */
    r.x[0] = 1.02f;
    fc_lqr_control(&c, p, &p->lqri_k[0][0], 1, x, &r, up, 0.001f, u);
    CHECK(!c.thrust_saturated);
    CHECK_NEAR(c.xi[0], 0.02 * 0.001, 1e-8);
    /* ... and holds x_i when it is saturated (5.11): a 5 m error asks for more than T_max */
    r.x[0] = 6.0f;
    float before = c.xi[0];
    fc_lqr_control(&c, p, &p->lqri_k[0][0], 1, x, &r, up, 0.001f, u);
    CHECK(u[0] > fc_sat_thrust_max(p, up));
    CHECK(c.thrust_saturated);
    CHECK(c.xi[0] == before);
    /* the integral state's own bound */
    r.x[0] = 1.3f;
    for (int i = 0; i < 200000; i++) {
        fc_lqr_control(&c, p, &p->lqri_k[0][0], 1, x, &r, up, 0.001f, u);
    }
    CHECK(c.xi[0] <= FC_LQR_XI_MAX);
    /* non-finite gains never reach the motors: u falls back to u_r */
    float bad[32];
    memcpy(bad, &p->lqr_k[0][0], sizeof(bad));
    bad[0] = NAN;
    fc_lqr_control(&c, p, bad, 0, x, &r, up, 0.001f, u);
    CHECK(u[0] == r.u[0]);
}

static void test_euler_rates(void) {
    /* omega = W eta_dot inverted: a pure roll rate at level attitude, and a tilted case */
    fc_vec3 ed = fc_lqr_euler_rates(fc_vec3_make(0, 0, 0.7f), fc_vec3_make(0.5f, 0, 0));
    CHECK_NEAR(ed.x, 0.5, 1e-7);
    CHECK_NEAR(ed.y, 0.0, 1e-7);
    float f = 0.3f, t = 0.4f, e[3] = {0.2f, -0.1f, 0.5f};
    float w[3] = {e[0] - sinf(t) * e[2], cosf(f) * e[1] + sinf(f) * cosf(t) * e[2],
                  -sinf(f) * e[1] + cosf(f) * cosf(t) * e[2]};
    ed = fc_lqr_euler_rates(fc_vec3_make(f, t, 0), fc_vec3_make(w[0], w[1], w[2]));
    CHECK_NEAR(ed.x, e[0], 1e-6);
    CHECK_NEAR(ed.y, e[1], 1e-6);
    CHECK_NEAR(ed.z, e[2], 1e-6);
    /* at gimbal lock the guard keeps it finite */
    ed = fc_lqr_euler_rates(fc_vec3_make(0, 1.5707963f, 0), fc_vec3_make(0.1f, 0.1f, 0.1f));
    CHECK(isfinite(ed.x) && isfinite(ed.z));
}

TEST_MAIN("lqr", test_parse_gains, test_linearisation_at_hover, test_discretisation,
          test_recursion_reaches_the_scipy_gains, test_law_and_anti_windup, test_euler_rates)
