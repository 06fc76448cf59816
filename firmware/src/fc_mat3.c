#include "fc_mat3.h"

fc_mat3 fc_mat3_identity(void) { return fc_mat3_diag(1.0f, 1.0f, 1.0f); }

fc_mat3 fc_mat3_diag(float a, float b, float c) {
    fc_mat3 r = {{{a, 0.0f, 0.0f}, {0.0f, b, 0.0f}, {0.0f, 0.0f, c}}};
    return r;
}

fc_mat3 fc_mat3_from_cols(fc_vec3 c0, fc_vec3 c1, fc_vec3 c2) {
    fc_mat3 r = {{{c0.x, c1.x, c2.x}, {c0.y, c1.y, c2.y}, {c0.z, c1.z, c2.z}}};
    return r;
}

fc_vec3 fc_mat3_col(fc_mat3 a, int j) {
    if (j < 0 || j > 2) {
        return fc_vec3_make(0.0f, 0.0f, 0.0f);
    }
    return fc_vec3_make(a.m[0][j], a.m[1][j], a.m[2][j]);
}

fc_mat3 fc_mat3_mul(fc_mat3 a, fc_mat3 b) {
    fc_mat3 r;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            r.m[i][j] = a.m[i][0] * b.m[0][j] + a.m[i][1] * b.m[1][j] + a.m[i][2] * b.m[2][j];
        }
    }
    return r;
}

fc_mat3 fc_mat3_transpose(fc_mat3 a) {
    fc_mat3 r;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            r.m[i][j] = a.m[j][i];
        }
    }
    return r;
}

fc_vec3 fc_mat3_mulv(fc_mat3 a, fc_vec3 v) {
    return fc_vec3_make(a.m[0][0] * v.x + a.m[0][1] * v.y + a.m[0][2] * v.z,
                        a.m[1][0] * v.x + a.m[1][1] * v.y + a.m[1][2] * v.z,
                        a.m[2][0] * v.x + a.m[2][1] * v.y + a.m[2][2] * v.z);
}

fc_vec3 fc_mat3_tmulv(fc_mat3 a, fc_vec3 v) {
    return fc_vec3_make(a.m[0][0] * v.x + a.m[1][0] * v.y + a.m[2][0] * v.z,
                        a.m[0][1] * v.x + a.m[1][1] * v.y + a.m[2][1] * v.z,
                        a.m[0][2] * v.x + a.m[1][2] * v.y + a.m[2][2] * v.z);
}

fc_mat3 fc_mat3_add(fc_mat3 a, fc_mat3 b) {
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            a.m[i][j] += b.m[i][j];
        }
    }
    return a;
}

fc_mat3 fc_mat3_sub(fc_mat3 a, fc_mat3 b) {
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            a.m[i][j] -= b.m[i][j];
        }
    }
    return a;
}

fc_mat3 fc_mat3_scale(fc_mat3 a, float s) {
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) {
            a.m[i][j] *= s;
        }
    }
    return a;
}

float fc_mat3_det(fc_mat3 a) {
    return a.m[0][0] * (a.m[1][1] * a.m[2][2] - a.m[1][2] * a.m[2][1]) -
           a.m[0][1] * (a.m[1][0] * a.m[2][2] - a.m[1][2] * a.m[2][0]) +
           a.m[0][2] * (a.m[1][0] * a.m[2][1] - a.m[1][1] * a.m[2][0]);
}

float fc_mat3_trace(fc_mat3 a) { return a.m[0][0] + a.m[1][1] + a.m[2][2]; }

fc_mat3 fc_mat3_skew(fc_vec3 v) {
    fc_mat3 r = {{{0.0f, -v.z, v.y}, {v.z, 0.0f, -v.x}, {-v.y, v.x, 0.0f}}};
    return r;
}

fc_vec3 fc_mat3_vee(fc_mat3 a) {
    return fc_vec3_make(0.5f * (a.m[2][1] - a.m[1][2]), 0.5f * (a.m[0][2] - a.m[2][0]),
                        0.5f * (a.m[1][0] - a.m[0][1]));
}
