/* The vehicle state and the setpoint (flat outputs and their derivatives). */
#ifndef FC_STATE_H
#define FC_STATE_H

#include "fc_quat.h"
#include "fc_vec3.h"

/* Rigid-body state: position and velocity in the ENU world frame, attitude body to
 * world, body rates in the FLU body frame. */
typedef struct {
    fc_vec3 pos, vel;
    fc_quat q;
    fc_vec3 omega;
} fc_state;

/* Flat outputs gamma = (x, y, z, yaw), (3.6), with derivatives 0..4 of position and
 * 0..2 of yaw, in the world frame. */
typedef struct {
    fc_vec3 pos, vel, acc, jerk, snap;
    float yaw, yaw_rate, yaw_acc;
} fc_setpoint;

#endif
