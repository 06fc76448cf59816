/* The onboard smoothing filter (3.37)-(3.40): G(s) = a^n/(s + a)^n with n = 5 applied
 * to each flat output, giving the output and its derivatives 1..4 (the SIMO filter
 * F(s) = G(s) [s^4 s^3 s^2 s 1]^T), discretised with Tustin's approximation at step h.
 *
 * Realisation: the state x = (y, y', y'', y''', y'''') of (s + a)^5 Y = a^5 U in
 * companion form, integrated by the trapezoidal rule, which is exactly Tustin's
 * substitution s = (2/h)(z - 1)/(z + 1) applied to every output of F(s). Between
 * filter steps (the core ticks at 1 kHz, h = 0.02 s) the outputs are extended by the
 * Taylor series of the filter state. */
#ifndef FC_SMOOTH_H
#define FC_SMOOTH_H

#include <stdint.h>

#include "fc_state.h"

#define FC_SMOOTH_ORDER 5

typedef struct {
    float ad[FC_SMOOTH_ORDER][FC_SMOOTH_ORDER]; /* (I - Ah/2)^-1 (I + Ah/2) */
    float bd[FC_SMOOTH_ORDER];                  /* (I - Ah/2)^-1 B h/2 */
    float a;                                    /* pole, rad/s */
    float h;                                    /* s */
    uint32_t h_us;
    float x[4][FC_SMOOTH_ORDER]; /* per axis x, y, z, yaw: output and derivatives */
    float u_prev[4];
    uint64_t t_us;               /* time of the state x */
    int initialised;
} fc_smooth;

/* a: pole (rad/s), h: step (s). */
void fc_smooth_init(fc_smooth *f, float a, float h);
/* Sets the filter state to the setpoint (bumpless start from the current reference). */
void fc_smooth_reset(fc_smooth *f, const fc_setpoint *sp, uint64_t now_us);
/* Advances to now_us with the input point u (x, y, z, yaw) and writes the smoothed
 * flat outputs. */
void fc_smooth_update(fc_smooth *f, const float u[4], uint64_t now_us, fc_setpoint *out);
/* One raw step of a single axis (for tests): x <- Ad x + Bd (u_prev + u). */
void fc_smooth_step_axis(const fc_smooth *f, float x[FC_SMOOTH_ORDER], float u_prev, float u);

#endif
