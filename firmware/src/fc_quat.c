/* Hamilton quaternion algebra, (2.25)-(2.40) and (A.32)-(A.46). */
#include "fc_quat.h"

#include <math.h>

fc_quat fc_quat_make(float w, float x, float y, float z) {
    fc_quat q = {w, x, y, z};
    return q;
}

fc_quat fc_quat_identity(void) { return fc_quat_make(1.0f, 0.0f, 0.0f, 0.0f); }

fc_quat fc_quat_mul(fc_quat a, fc_quat b) {
    return fc_quat_make(a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z,
                        a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
                        a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x,
                        a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w);
}

fc_quat fc_quat_conj(fc_quat q) { return fc_quat_make(q.w, -q.x, -q.y, -q.z); }

float fc_quat_norm(fc_quat q) { return sqrtf(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z); }

fc_quat fc_quat_normalized(fc_quat q) {
    float n = fc_quat_norm(q);
    if (!(n > 1e-12f) || !isfinite(n)) {
        return fc_quat_identity();
    }
    float s = 1.0f / n;
    return fc_quat_make(q.w * s, q.x * s, q.y * s, q.z * s);
}

/* v' = v + 2 w (u x v) + 2 u x (u x v), u = vector part (unit q). */
fc_vec3 fc_quat_rotate(fc_quat q, fc_vec3 v) {
    fc_vec3 u = fc_vec3_make(q.x, q.y, q.z);
    fc_vec3 t = fc_vec3_scale(fc_vec3_cross(u, v), 2.0f);
    return fc_vec3_add(fc_vec3_add(v, fc_vec3_scale(t, q.w)), fc_vec3_cross(u, t));
}

fc_vec3 fc_quat_rotate_inv(fc_quat q, fc_vec3 v) { return fc_quat_rotate(fc_quat_conj(q), v); }

fc_mat3 fc_quat_to_mat3(fc_quat q) {
    float ww = q.w * q.w, xx = q.x * q.x, yy = q.y * q.y, zz = q.z * q.z;
    float xy = q.x * q.y, xz = q.x * q.z, yz = q.y * q.z;
    float wx = q.w * q.x, wy = q.w * q.y, wz = q.w * q.z;
    fc_mat3 r = {{{ww + xx - yy - zz, 2.0f * (xy - wz), 2.0f * (xz + wy)},
                  {2.0f * (xy + wz), ww - xx + yy - zz, 2.0f * (yz - wx)},
                  {2.0f * (xz - wy), 2.0f * (yz + wx), ww - xx - yy + zz}}};
    return r;
}

fc_quat fc_quat_from_mat3(fc_mat3 r) {
    /* Shepperd: pick the largest of 4w^2, 4x^2, 4y^2, 4z^2 to divide by. */
    float tr = r.m[0][0] + r.m[1][1] + r.m[2][2];
    fc_quat q;
    if (tr >= r.m[0][0] && tr >= r.m[1][1] && tr >= r.m[2][2]) {
        float s = 2.0f * sqrtf(fmaxf(1.0f + tr, 0.0f));
        q = fc_quat_make(0.25f * s, (r.m[2][1] - r.m[1][2]) / s, (r.m[0][2] - r.m[2][0]) / s,
                         (r.m[1][0] - r.m[0][1]) / s);
    } else if (r.m[0][0] >= r.m[1][1] && r.m[0][0] >= r.m[2][2]) {
        float s = 2.0f * sqrtf(fmaxf(1.0f + r.m[0][0] - r.m[1][1] - r.m[2][2], 0.0f));
        q = fc_quat_make((r.m[2][1] - r.m[1][2]) / s, 0.25f * s, (r.m[0][1] + r.m[1][0]) / s,
                         (r.m[0][2] + r.m[2][0]) / s);
    } else if (r.m[1][1] >= r.m[2][2]) {
        float s = 2.0f * sqrtf(fmaxf(1.0f - r.m[0][0] + r.m[1][1] - r.m[2][2], 0.0f));
        q = fc_quat_make((r.m[0][2] - r.m[2][0]) / s, (r.m[0][1] + r.m[1][0]) / s, 0.25f * s,
                         (r.m[1][2] + r.m[2][1]) / s);
    } else {
        float s = 2.0f * sqrtf(fmaxf(1.0f - r.m[0][0] - r.m[1][1] + r.m[2][2], 0.0f));
        q = fc_quat_make((r.m[1][0] - r.m[0][1]) / s, (r.m[0][2] + r.m[2][0]) / s,
                         (r.m[1][2] + r.m[2][1]) / s, 0.25f * s);
    }
    if (q.w < 0.0f) {
        q = fc_quat_make(-q.w, -q.x, -q.y, -q.z);
    }
    return fc_quat_normalized(q);
}

fc_quat fc_quat_exp(fc_vec3 theta) {
    float a = fc_vec3_norm(theta);
    float half = 0.5f * a;
    float s;
    if (a < 1e-4f) {
        s = 0.5f - a * a / 48.0f; /* sin(a/2)/a, series */
    } else {
        s = sinf(half) / a;
    }
    return fc_quat_make(cosf(half), theta.x * s, theta.y * s, theta.z * s);
}

fc_vec3 fc_quat_to_euler(fc_quat q) {
    float sp = 2.0f * (q.w * q.y - q.z * q.x);
    sp = fminf(1.0f, fmaxf(-1.0f, sp));
    return fc_vec3_make(atan2f(2.0f * (q.w * q.x + q.y * q.z), 1.0f - 2.0f * (q.x * q.x + q.y * q.y)),
                        asinf(sp),
                        atan2f(2.0f * (q.w * q.z + q.x * q.y), 1.0f - 2.0f * (q.y * q.y + q.z * q.z)));
}

fc_quat fc_quat_from_euler(float roll, float pitch, float yaw) {
    float cr = cosf(0.5f * roll), sr = sinf(0.5f * roll);
    float cp = cosf(0.5f * pitch), sp = sinf(0.5f * pitch);
    float cy = cosf(0.5f * yaw), sy = sinf(0.5f * yaw);
    return fc_quat_make(cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                        cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy);
}
