/* Discrete set-point weighted PID with conditional anti-windup, (B.1)-(B.3). */
#ifndef FC_PID_H
#define FC_PID_H

#include "fc_params.h"

typedef struct {
    fc_pid_gains g;
    float h;             /* s */
    float i, d;          /* integral and derivative states */
    float r_prev, y_prev;
    int primed;          /* r_prev, y_prev hold values */
} fc_pid;

void fc_pid_init(fc_pid *c, const fc_pid_gains *g, float h);
void fc_pid_reset(fc_pid *c);
/* One step with reference r and measurement y; returns the saturated output. */
float fc_pid_update(fc_pid *c, float r, float y);

#endif
