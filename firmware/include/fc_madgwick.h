/* Madgwick AHRS with gyro-bias compensation (6.5)-(6.14). */
#ifndef FC_MADGWICK_H
#define FC_MADGWICK_H

#include <stdint.h>

#include "fc_quat.h"
#include "fc_vec3.h"

typedef struct {
    fc_quat q;      /* body to world */
    fc_vec3 bias;   /* gyro bias estimate, rad/s */
    float beta;     /* gradient step gain */
    float zeta;     /* bias gain */
    uint64_t t_us;
    int started;
} fc_madgwick;

void fc_madgwick_init(fc_madgwick *m, float beta, float zeta);
/* gyro rad/s, acc m/s^2 (any scale; normalised inside), at time t_us. */
void fc_madgwick_update(fc_madgwick *m, fc_vec3 gyro, fc_vec3 acc, uint64_t t_us);

#endif
