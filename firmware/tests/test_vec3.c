#include "fc_vec3.h"
#include "harness.h"

static void test_cross_is_right_handed(void) {
    fc_vec3 z = fc_vec3_cross(fc_vec3_make(1, 0, 0), fc_vec3_make(0, 1, 0));
    CHECK_NEAR(z.x, 0.0, 0.0);
    CHECK_NEAR(z.y, 0.0, 0.0);
    CHECK_NEAR(z.z, 1.0, 0.0);
}

static void test_normalized_guards_zero(void) {
    fc_vec3 fb = fc_vec3_make(0, 0, 1);
    fc_vec3 n = fc_vec3_normalized(fc_vec3_make(0, 0, 0), 1e-6f, fb);
    CHECK(n.x == 0.0f && n.y == 0.0f && n.z == 1.0f);
    n = fc_vec3_normalized(fc_vec3_make(3, 4, 0), 1e-6f, fb);
    CHECK_NEAR(n.x, 0.6, 1e-7);
    CHECK_NEAR(n.y, 0.8, 1e-7);
    CHECK_NEAR(fc_vec3_norm(n), 1.0, 1e-7);
}

TEST_MAIN("vec3", test_cross_is_right_handed, test_normalized_guards_zero)
