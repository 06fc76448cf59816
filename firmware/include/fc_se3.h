/* Geometric SE(3) tracking controller (5.13)-(5.21) with flatness feed-forward
 * (Lee et al. 2010 in the thesis's sign convention). */
#ifndef FC_SE3_H
#define FC_SE3_H

#include "fc_flat.h"
#include "fc_params.h"
#include "fc_state.h"

typedef struct {
    fc_vec3 e_pos, e_vel, e_r, e_w; /* last errors (5.13), (5.16), (5.19) */
    float psi;                      /* attitude error function (5.15) */
} fc_se3;

void fc_se3_init(fc_se3 *c);
/* Thrust (N, along body z) and body torques (N m), before the saturations. `ff` is the
 * flatness of the setpoint (rotation, rates, torques). */
void fc_se3_update(fc_se3 *c, const fc_params *p, const fc_state *x, const fc_setpoint *sp,
                   const fc_flat *ff, float *thrust, fc_vec3 *torque);

#endif
