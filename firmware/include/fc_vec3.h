/* 3-vectors in float32 (SI units, ENU world frame / FLU body frame). */
#ifndef FC_VEC3_H
#define FC_VEC3_H

typedef struct {
    float x, y, z;
} fc_vec3;

fc_vec3 fc_vec3_make(float x, float y, float z);
fc_vec3 fc_vec3_add(fc_vec3 a, fc_vec3 b);
fc_vec3 fc_vec3_sub(fc_vec3 a, fc_vec3 b);
fc_vec3 fc_vec3_scale(fc_vec3 a, float s);
float fc_vec3_dot(fc_vec3 a, fc_vec3 b);
fc_vec3 fc_vec3_cross(fc_vec3 a, fc_vec3 b);
float fc_vec3_norm(fc_vec3 a);
/* a / |a|, or `fallback` when |a| is below `eps` (never divides by zero). */
fc_vec3 fc_vec3_normalized(fc_vec3 a, float eps, fc_vec3 fallback);

#endif
