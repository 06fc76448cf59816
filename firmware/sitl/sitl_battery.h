/* The SITL's battery: a Crazyflie 2.x's 250 mAh 1S LiPo drained by the rotors'
 * aerodynamic power, calibrated so that a hover empties it in Bitcraze's published
 * flight time (sitl_battery.c). */
#ifndef SITL_BATTERY_H
#define SITL_BATTERY_H

#include "sitl_physics.h"

typedef struct {
    double capacity_j; /* the full charge */
    double energy_j;   /* drawn (from a full charge) */
    double efficiency; /* rotor shaft power / battery power, fitted at init */
} sitl_battery;

/* A battery holding `fraction` (0..1) of a full charge, for the vehicle bp. */
void sitl_battery_init(sitl_battery *b, const sitl_body_params *bp, double fraction);
/* The energy drawn in dt by the rotors at their present speeds. */
void sitl_battery_drain(sitl_battery *b, const sitl_body_params *bp, const sitl_body *body, double dt);
/* What is left, 0..1. */
double sitl_battery_fraction(const sitl_battery *b);
/* The terminal voltage (mV). */
double sitl_battery_mv(const sitl_battery *b);
/* The power a hover draws from the battery (W). */
double sitl_battery_hover_w(const sitl_battery *b, const sitl_body_params *bp);

#endif
