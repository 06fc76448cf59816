/* Quaternions and 3x3 matrices. */
#include "fc_mat3.h"
#include "fc_quat.h"
#include "harness.h"

static void test_rotation_consistency(void) {
    fc_quat q = fc_quat_normalized(fc_quat_make(0.8f, 0.3f, -0.4f, 0.2f));
    fc_vec3 v = fc_vec3_make(0.3f, -1.2f, 2.0f);
    fc_vec3 a = fc_quat_rotate(q, v);
    fc_vec3 b = fc_mat3_mulv(fc_quat_to_mat3(q), v);
    /* q (x) (0, v) (x) q* */
    fc_quat p = fc_quat_mul(fc_quat_mul(q, fc_quat_make(0, v.x, v.y, v.z)), fc_quat_conj(q));
    CHECK_NEAR(a.x, b.x, 1e-6);
    CHECK_NEAR(a.y, p.y, 1e-6);
    CHECK_NEAR(a.z, p.z, 1e-6);
    fc_vec3 back = fc_quat_rotate_inv(q, a);
    CHECK_NEAR(back.x, v.x, 1e-6);
    fc_mat3 R = fc_quat_to_mat3(q);
    CHECK_NEAR(fc_mat3_det(R), 1.0, 1e-6);
    fc_mat3 I = fc_mat3_mul(fc_mat3_transpose(R), R);
    CHECK_NEAR(I.m[0][0], 1.0, 1e-6);
    CHECK_NEAR(I.m[0][1], 0.0, 1e-6);
}

static void test_from_mat3_roundtrip(void) {
    const float qs[4][4] = {{1, 0, 0, 0}, {0.1f, 0.9f, 0.3f, -0.2f}, {0.05f, 0.1f, -0.2f, 0.95f}, {0.0f, 0.0f, 1.0f, 0.0f}};
    for (int i = 0; i < 4; i++) {
        fc_quat q = fc_quat_normalized(fc_quat_make(qs[i][0], qs[i][1], qs[i][2], qs[i][3]));
        fc_quat r = fc_quat_from_mat3(fc_quat_to_mat3(q));
        float dot = q.w * r.w + q.x * r.x + q.y * r.y + q.z * r.z;
        CHECK_NEAR(fabs(dot), 1.0, 1e-6); /* same rotation up to sign */
        CHECK(r.w >= 0.0f);
    }
}

static void test_euler_and_exp(void) {
    fc_quat q = fc_quat_from_euler(0.3f, -0.5f, 2.0f);
    fc_vec3 e = fc_quat_to_euler(q);
    CHECK_NEAR(e.x, 0.3, 1e-5);
    CHECK_NEAR(e.y, -0.5, 1e-5);
    CHECK_NEAR(e.z, 2.0, 1e-5);
    /* R = Rz(yaw) Ry(pitch) Rx(roll) (2.1): compose from single-axis exponentials */
    fc_quat c = fc_quat_mul(fc_quat_mul(fc_quat_exp(fc_vec3_make(0, 0, 2.0f)), fc_quat_exp(fc_vec3_make(0, -0.5f, 0))),
                            fc_quat_exp(fc_vec3_make(0.3f, 0, 0)));
    CHECK_NEAR(c.w, q.w, 1e-6);
    CHECK_NEAR(c.x, q.x, 1e-6);
    CHECK_NEAR(c.z, q.z, 1e-6);
    fc_quat small = fc_quat_exp(fc_vec3_make(1e-6f, 0, 0));
    CHECK_NEAR(small.x, 5e-7, 1e-12);
    CHECK_NEAR(fc_quat_norm(small), 1.0, 1e-7);
}

static void test_skew_vee(void) {
    fc_vec3 a = fc_vec3_make(1, 2, 3), b = fc_vec3_make(-1, 0.5f, 2);
    fc_vec3 c1 = fc_mat3_mulv(fc_mat3_skew(a), b), c2 = fc_vec3_cross(a, b);
    CHECK_NEAR(c1.x, c2.x, 1e-6);
    CHECK_NEAR(c1.y, c2.y, 1e-6);
    fc_vec3 v = fc_mat3_vee(fc_mat3_skew(a));
    CHECK_NEAR(v.z, 3.0, 1e-6);
    CHECK(fc_quat_normalized(fc_quat_make(NAN, 0, 0, 0)).w == 1.0f);
}

TEST_MAIN("math", test_rotation_consistency, test_from_mat3_roundtrip, test_euler_and_exp, test_skew_vee)
