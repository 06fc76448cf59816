/* Set-point weighted PID (B.1)-(B.3). */
#include "fc_pid.h"
#include "harness.h"

static void test_proportional_and_weighting(void) {
    fc_pid_gains g = {2.0f, 0.0f, 0.0f, 10.0f, 1.0f, 0.5f, -100.0f, 100.0f};
    fc_pid c;
    fc_pid_init(&c, &g, 0.01f);
    CHECK_NEAR(fc_pid_update(&c, 1.0f, 0.2f), 2.0 * (0.5 * 1.0 - 0.2), 1e-6); /* K (beta r - y) */
}

static void test_derivative_sign(void) {
    /* a growing error must give a positive D part (the thesis's (B.2) sign would give a
     * negative one, see fc_pid.c) */
    fc_pid_gains g = {1.0f, 0.0f, 0.5f, 10.0f, 1.0f, 0.0f, -100.0f, 100.0f};
    fc_pid c;
    fc_pid_init(&c, &g, 0.01f);
    float u = 0;
    for (int k = 0; k < 200; k++) {
        u = fc_pid_update(&c, 0.0f, -0.01f * (float)k); /* y falls: e = r - y rises at 1/s */
    }
    /* P = K (0*r - y) = 1.99, D -> K Td de/dt = 0.5 once the filter has settled */
    CHECK_NEAR(u - 1.99, 0.5, 1e-3);
    /* derivative of the reference weighted by gamma = 1 (no kick suppression) */
    fc_pid_init(&c, &g, 0.01f);
    fc_pid_update(&c, 0.0f, 0.0f);
    float kick = fc_pid_update(&c, 1.0f, 0.0f);
    CHECK_NEAR(kick, 1.0 * 0.5 * 10.0 / (0.5 + 10.0 * 0.01) * 1.0, 1e-4);
}

static void test_integral_and_antiwindup(void) {
    fc_pid_gains g = {1.0f, 1.0f, 0.0f, 10.0f, 1.0f, 1.0f, -2.0f, 2.0f};
    fc_pid c;
    fc_pid_init(&c, &g, 0.01f);
    for (int k = 0; k < 100; k++) {
        fc_pid_update(&c, 0.5f, 0.0f); /* unsaturated: I = K h/Ti sum e = 0.5 after 1 s */
    }
    CHECK_NEAR(c.i, 0.5, 1e-4);
    fc_pid_init(&c, &g, 0.01f);
    for (int k = 0; k < 1000; k++) {
        CHECK(fc_pid_update(&c, 10.0f, 0.0f) == 2.0f); /* saturated */
    }
    CHECK(c.i == 0.0f); /* conditional anti-windup: no integration while saturated */
    float u = fc_pid_update(&c, 1.0f, 0.0f);
    CHECK_NEAR(u, 1.0, 1e-6); /* recovers at once: nothing wound up */
}

TEST_MAIN("pid", test_proportional_and_weighting, test_derivative_sign, test_integral_and_antiwindup)
