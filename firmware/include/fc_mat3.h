/* 3x3 matrices in float32, row-major m[row][col]. */
#ifndef FC_MAT3_H
#define FC_MAT3_H

#include "fc_vec3.h"

typedef struct {
    float m[3][3];
} fc_mat3;

fc_mat3 fc_mat3_identity(void);
fc_mat3 fc_mat3_diag(float a, float b, float c);
/* Matrix with the given columns. */
fc_mat3 fc_mat3_from_cols(fc_vec3 c0, fc_vec3 c1, fc_vec3 c2);
fc_vec3 fc_mat3_col(fc_mat3 a, int j);
fc_mat3 fc_mat3_mul(fc_mat3 a, fc_mat3 b);
fc_mat3 fc_mat3_transpose(fc_mat3 a);
fc_vec3 fc_mat3_mulv(fc_mat3 a, fc_vec3 v);
/* a^T v */
fc_vec3 fc_mat3_tmulv(fc_mat3 a, fc_vec3 v);
fc_mat3 fc_mat3_add(fc_mat3 a, fc_mat3 b);
fc_mat3 fc_mat3_sub(fc_mat3 a, fc_mat3 b);
fc_mat3 fc_mat3_scale(fc_mat3 a, float s);
float fc_mat3_det(fc_mat3 a);
float fc_mat3_trace(fc_mat3 a);
/* [v]x, the cross-product matrix: [v]x w = v x w. */
fc_mat3 fc_mat3_skew(fc_vec3 v);
/* The vee map, inverse of [.]x, of the skew part: vee((a - a^T)/2). */
fc_vec3 fc_mat3_vee(fc_mat3 a);

#endif
