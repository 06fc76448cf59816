/* Power distribution (4.1): total thrust and body torques -> rotor speeds (x or +
 * configuration, the inverse of M_Omega^2->tau of (2.9)-(2.11)) saturated by S_Omega
 * -> PWM duty cycle by inverting the thrust map T(d) of Table A.1.
 * Rotor numbering as in (2.9): 1 front right, 2 back right, 3 back left, 4 front left
 * (x configuration, FLU body); + configuration: 1 front, 2 right, 3 back, 4 left. */
#ifndef FC_POWER_H
#define FC_POWER_H

#include "fc_params.h"
#include "fc_vec3.h"

typedef struct {
    float omega[4];  /* rad/s, after S_Omega */
    float pwm[4];    /* duty cycle 0..1 */
    float thrust;    /* N, the thrust and torques asked for (after S_T, S_tau) */
    fc_vec3 torque;  /* N m */
    int saturated;   /* some rotor speed was clipped */
} fc_motors;

/* (T, tau) -> Omega^2 per rotor (unsaturated, may be negative). */
void fc_power_omega2(const fc_params *p, float thrust, fc_vec3 torque, float omega2[4]);
/* Omega^2 per rotor -> (T, tau) of (2.9)/(2.10). */
void fc_power_forward(const fc_params *p, const float omega2[4], float *thrust, fc_vec3 *torque);
/* Duty cycle of one rotor producing thrust f (N), inverting f = (c1 d + c2 d^2)/4. */
float fc_power_pwm_of_thrust(const fc_params *p, float f);
/* The whole chain (4.1) with S_Omega. */
void fc_power_distribute(const fc_params *p, float thrust, fc_vec3 torque, fc_motors *out);
void fc_motors_zero(fc_motors *m);

#endif
