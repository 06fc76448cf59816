/* Differential flatness (3.7)-(3.30): from the flat outputs (x, y, z, yaw) and their
 * derivatives to attitude, thrust, body rates, body accelerations and torques. The
 * same maps as gcs.flatness, in float32. */
#ifndef FC_FLAT_H
#define FC_FLAT_H

#include "fc_mat3.h"
#include "fc_params.h"
#include "fc_quat.h"
#include "fc_state.h"

typedef struct {
    float thrust;   /* N, (3.8) */
    fc_mat3 r;      /* body to world, (3.9)-(3.10) */
    fc_quat q;
    fc_vec3 omega;  /* body rates, rad/s, (3.15)-(3.18) */
    fc_vec3 alpha;  /* body angular acceleration, rad/s^2, (3.25)-(3.29) */
    fc_vec3 torque; /* N m, (3.30) */
    int ok;         /* 0 when singular (free fall, or y_C parallel to z_B) */
} fc_flat;

/* Returns ok. On a singular point, gives level attitude at the yaw, zero rates. */
int fc_flatness(const fc_params *p, const fc_setpoint *sp, fc_flat *out);

#endif
