#include "fc_vec3.h"

#include <math.h>

fc_vec3 fc_vec3_make(float x, float y, float z) {
    fc_vec3 v = {x, y, z};
    return v;
}

fc_vec3 fc_vec3_add(fc_vec3 a, fc_vec3 b) { return fc_vec3_make(a.x + b.x, a.y + b.y, a.z + b.z); }

fc_vec3 fc_vec3_sub(fc_vec3 a, fc_vec3 b) { return fc_vec3_make(a.x - b.x, a.y - b.y, a.z - b.z); }

fc_vec3 fc_vec3_scale(fc_vec3 a, float s) { return fc_vec3_make(a.x * s, a.y * s, a.z * s); }

float fc_vec3_dot(fc_vec3 a, fc_vec3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

fc_vec3 fc_vec3_cross(fc_vec3 a, fc_vec3 b) {
    return fc_vec3_make(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

float fc_vec3_norm(fc_vec3 a) { return sqrtf(fc_vec3_dot(a, a)); }

fc_vec3 fc_vec3_normalized(fc_vec3 a, float eps, fc_vec3 fallback) {
    float n = fc_vec3_norm(a);
    if (!(n > eps)) {
        return fallback;
    }
    return fc_vec3_scale(a, 1.0f / n);
}
