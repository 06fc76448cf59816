/* Madgwick AHRS with bias compensation (6.5)-(6.14). */
#include "fc_madgwick.h"
#include "harness.h"
#include "sim.h"

static void test_converges_to_tilt(void) {
    fc_madgwick m;
    fc_madgwick_init(&m, 0.1f, 0.0f);
    fc_quat truth = fc_quat_from_euler(0.4f, -0.3f, 0.0f);
    fc_vec3 acc = fc_quat_rotate_inv(truth, fc_vec3_make(0, 0, 9.81f)); /* specific force at rest */
    uint64_t t = 0;
    for (int k = 0; k < 20000; k++) {
        t += 1000;
        fc_madgwick_update(&m, fc_vec3_make(0, 0, 0), acc, t);
    }
    fc_vec3 e = fc_quat_to_euler(m.q);
    CHECK_NEAR(e.x, 0.4, 1e-3);
    CHECK_NEAR(e.y, -0.3, 1e-3);
}

static void test_follows_rotation(void) {
    /* rotate about z at 1 rad/s with gravity along z: yaw integrates, tilt stays 0 */
    fc_madgwick m;
    fc_madgwick_init(&m, 0.05f, 0.0f);
    uint64_t t = 0;
    for (int k = 0; k <= 1000; k++) {
        t += 1000;
        fc_madgwick_update(&m, fc_vec3_make(0, 0, 1.0f), fc_vec3_make(0, 0, 9.81f), t);
    }
    fc_vec3 e = fc_quat_to_euler(m.q);
    CHECK_NEAR(e.z, 1.0, 2e-3);
    CHECK_NEAR(e.x, 0.0, 1e-4);
}

static void test_bias_estimated(void) {
    /* a constant gyro bias about x at rest: with zeta > 0 the bias estimate (6.13)
     * converges to it */
    const float bias = 0.02f;
    fc_madgwick a, b;
    fc_madgwick_init(&a, 0.05f, 0.05f);
    fc_madgwick_init(&b, 0.05f, 0.0f);
    uint64_t t = 0;
    for (int k = 0; k < 120000; k++) {
        t += 1000;
        fc_vec3 g = fc_vec3_make(bias + (float)(0.002 * sim_gauss()), 0, 0);
        fc_madgwick_update(&a, g, fc_vec3_make(0, 0, 9.81f), t);
        fc_madgwick_update(&b, g, fc_vec3_make(0, 0, 9.81f), t);
    }
    printf("madgwick: bias %.4f (true %.4f), roll with/without bias compensation %.4f/%.4f\n",
           a.bias.x, bias, fc_quat_to_euler(a.q).x, fc_quat_to_euler(b.q).x);
    CHECK_NEAR(a.bias.x, bias, 0.004);
    CHECK(fabsf(a.bias.y) < 0.002f && fabsf(a.bias.z) < 0.002f);
    CHECK(b.bias.x == 0.0f); /* zeta = 0: no bias estimate */
}

TEST_MAIN("madgwick", test_converges_to_tilt, test_follows_rotation, test_bias_estimated)
