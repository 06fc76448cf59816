/* The SITL's battery: a Crazyflie 2.x's 250 mAh 1S LiPo drained by the rotors'
 * aerodynamic power. */
#ifndef SITL_BATTERY_H
#define SITL_BATTERY_H

#include "sitl_physics.h"

typedef struct {
    double energy_j; /* drawn since boot */
} sitl_battery;

/* The energy drawn in dt by the rotors at their present speeds. */
void sitl_battery_drain(sitl_battery *b, const sitl_body_params *bp, const sitl_body *body, double dt);
/* What is left, 0..1. */
double sitl_battery_fraction(const sitl_battery *b);
/* The terminal voltage (mV). */
double sitl_battery_mv(const sitl_battery *b);

#endif
