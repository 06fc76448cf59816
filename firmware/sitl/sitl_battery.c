/* The battery model (sitl_battery.h). */
#include "sitl_battery.h"

/* A Crazyflie 2.x's 250 mAh 1S LiPo (3.7 V nominal), drained by the rotors'
 * aerodynamic power at MOTOR_EFFICIENCY; its voltage falls linearly from 4.2 V full to
 * 3.0 V empty. */
#define BATTERY_CAPACITY_J (0.25 * 3.7 * 3600.0)
#define BATTERY_EMPTY_MV 3000.0
#define BATTERY_SPAN_MV 1200.0
#define MOTOR_EFFICIENCY 0.5

void sitl_battery_drain(sitl_battery *b, const sitl_body_params *bp, const sitl_body *body, double dt) {
    double power = 0.0;
    for (int i = 0; i < 4; i++) {
        double w = body->x[SITL_R + i];
        power += bp->b * w * w * w; /* aerodynamic power, rotor drag torque times speed */
    }
    b->energy_j += power * dt / MOTOR_EFFICIENCY;
}

double sitl_battery_fraction(const sitl_battery *b) {
    double frac = 1.0 - b->energy_j / BATTERY_CAPACITY_J;
    return frac < 0.0 ? 0.0 : frac;
}

double sitl_battery_mv(const sitl_battery *b) {
    return BATTERY_EMPTY_MV + BATTERY_SPAN_MV * sitl_battery_fraction(b);
}
