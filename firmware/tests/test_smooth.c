/* Smoothing filter (3.37)-(3.41): against the continuous step response of
 * a^5/(s + a)^5, y(t) = 1 - e^(-at) sum_(k<5) (at)^k/k!, and its derivatives. */
#include <string.h>

#include "fc_smooth.h"
#include "harness.h"

static double step_resp(double a, double t, int deriv) {
    /* d^j/dt^j of 1 - e^{-at} sum_{k<5} (at)^k/k!; for j >= 1 this is the j-1 th
     * derivative of the impulse response a^5 t^4 e^{-at}/4!. Numerically by series. */
    if (deriv == 0) {
        double s = 0, term = 1;
        for (int k = 0; k < 5; k++) {
            s += term;
            term *= a * t / (k + 1);
        }
        return 1 - exp(-a * t) * s;
    }
    double h = 1e-4;
    return (step_resp(a, t + h, deriv - 1) - step_resp(a, t - h, deriv - 1)) / (2 * h);
}

static void test_step_matches_continuous(void) {
    fc_smooth f;
    fc_smooth_init(&f, 7.5f, 0.02f);
    fc_setpoint s0, out;
    memset(&s0, 0, sizeof(s0));
    fc_smooth_reset(&f, &s0, 0);
    float u[4] = {1.0f, -2.0f, 0.5f, 0.3f};
    double worst = 0, worst_v = 0;
    float amax = 0;
    for (uint64_t t = 1000; t <= 3000000; t += 1000) {
        fc_smooth_update(&f, u, t, &out);
        double ts = (double)t * 1e-6;
        worst = fmax(worst, fabs(out.pos.x - step_resp(7.5, ts, 0)));
        worst_v = fmax(worst_v, fabs(out.vel.x - step_resp(7.5, ts, 1)));
        amax = fmaxf(amax, fc_vec3_norm(out.acc) / fc_vec3_norm(fc_vec3_make(u[0], u[1], u[2])));
    }
    /* Tustin at h = 0.02 with a = 7.5 (a h = 0.15) stays close to continuous time */
    CHECK(worst < 0.02);
    CHECK(worst_v < 0.08);
    CHECK_NEAR(out.pos.x, 1.0, 1e-4); /* unit static gain */
    CHECK_NEAR(out.pos.y, -2.0, 2e-4);
    CHECK_NEAR(out.yaw, 0.3, 1e-4);
    /* (3.41): acceleration of a unit step below 10 m/s^2 (per unit step length) */
    CHECK(amax < 10.0f);
    printf("smooth: max |y - y_c| %.3g, max |dy - dy_c| %.3g, max |a|/step %.3g\n", worst, worst_v, amax);
}

static void test_derivatives_consistent(void) {
    fc_smooth f;
    fc_smooth_init(&f, 7.5f, 0.02f);
    fc_setpoint s0, a, b;
    memset(&s0, 0, sizeof(s0));
    fc_smooth_reset(&f, &s0, 0);
    float u[4] = {1.0f, 0, 0, 0};
    fc_smooth_update(&f, u, 300000, &a);
    fc_smooth_update(&f, u, 301000, &b);
    /* outputs at 1 kHz between 50 Hz filter steps are consistent with each other */
    CHECK_NEAR((b.pos.x - a.pos.x) / 1e-3, 0.5 * (a.vel.x + b.vel.x), 5e-3);
    CHECK_NEAR((b.vel.x - a.vel.x) / 1e-3, 0.5 * (a.acc.x + b.acc.x), 5e-2);
    CHECK_NEAR((b.acc.x - a.acc.x) / 1e-3, 0.5 * (a.jerk.x + b.jerk.x), 1.0);
}

static void test_tustin_dc_and_stability(void) {
    /* one raw axis: repeated steps converge to u with all derivatives -> 0 */
    fc_smooth f;
    fc_smooth_init(&f, 7.5f, 0.02f);
    float x[5] = {0, 0, 0, 0, 0};
    for (int k = 0; k < 2000; k++) {
        fc_smooth_step_axis(&f, x, 1.0f, 1.0f);
    }
    CHECK_NEAR(x[0], 1.0, 1e-5);
    for (int i = 1; i < 5; i++) {
        CHECK_NEAR(x[i], 0.0, 1e-5);
    }
}

static void test_bumpless_reset(void) {
    fc_smooth f;
    fc_smooth_init(&f, 7.5f, 0.02f);
    fc_setpoint s, out;
    memset(&s, 0, sizeof(s));
    s.pos = fc_vec3_make(1, 2, 3);
    s.vel = fc_vec3_make(0.5f, 0, 0);
    fc_smooth_reset(&f, &s, 1000000);
    float u[4] = {1, 2, 3, 0};
    fc_smooth_update(&f, u, 1000000, &out);
    CHECK_NEAR(out.pos.x, 1.0, 1e-6);
    CHECK_NEAR(out.vel.x, 0.5, 1e-5);
}

TEST_MAIN("smooth", test_step_matches_continuous, test_derivatives_consistent,
          test_tustin_dc_and_stability, test_bumpless_reset)
