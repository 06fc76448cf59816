/* Tait-Bryan PID attitude and elevation control (5.4)-(5.5) with the 2-DOF position
 * loop (5.12), on the PID of (B.1)-(B.3). */
#ifndef FC_ATTPID_H
#define FC_ATTPID_H

#include "fc_flat.h"
#include "fc_params.h"
#include "fc_pid.h"
#include "fc_state.h"

typedef struct {
    fc_pid thrust, roll, pitch, yaw, x, y;
    fc_vec3 eta_ref; /* last roll, pitch, yaw reference */
} fc_attpid;

void fc_attpid_init(fc_attpid *c, const fc_params *p, float h);
void fc_attpid_reset(fc_attpid *c);
void fc_attpid_update(fc_attpid *c, const fc_params *p, const fc_state *x, const fc_setpoint *sp,
                      const fc_flat *ff, float *thrust, fc_vec3 *torque);

#endif
