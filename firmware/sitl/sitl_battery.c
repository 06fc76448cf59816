/* The battery model (sitl_battery.h).
 *
 * Where the numbers come from:
 * - Capacity: the Crazyflie 2.x's stock battery, 250 mAh 1S LiPo, 3.7 V nominal
 *   (Bitcraze's product page): 0.25 Ah x 3.7 V x 3600 = 3330 J.
 * - Voltage: linear in the charge from 4.2 V full to 3.0 V empty (a LiPo cell's
 *   charge cut-off and discharge floor; the real curve is flatter in the middle).
 * - Drain: the rotors' shaft power, drag torque times speed, sum of b w^3 (the
 *   airframe's b, (A.4)), divided by one efficiency for motors, drivers and the
 *   avionics. Power grows with w^3 while thrust grows with w^2, so anything beyond a
 *   level hover (climbing, tilting to accelerate, braking) drains more than hover.
 * - Efficiency: the one unknown, fitted so that a hover of the airframe (a
 *   Crazyflie 2.x weighs 27-34 g with its decks; the crazyflie2 set flies 27 g)
 *   empties a full battery in HOVER_ENDURANCE_S. For the crazyflie2 set: 2.76 W of
 *   shaft power at 1735 rad/s, 8.2 W (2.2 A at 3.7 V) from the battery, an efficiency
 *   of 0.34. The thesis set's b (A.4: a rough string experiment, 7.6 times the
 *   identified one) gives a fitted "efficiency" above 1: there the calibration keeps
 *   the endurance, not the physics.
 * - HOVER_ENDURANCE_S: Bitcraze publishes "about 7 minutes" of flight on the stock
 *   battery; 405 s (6.75 min) from full to empty, of which the core's low-battery
 *   landing (FC_CORE_LOW_BATTERY_V, 5 % left) takes the last ~20 s: a hover lasts
 *   about 6.4 minutes before it lands, above the missions' default
 *   vehicle.endurance_s of 360 s. */
#include "sitl_battery.h"

#include <math.h>

#include "fc_shared.h" /* [battery] of facts.toml: the numbers above, one source with the ground */

#define BATTERY_CAPACITY_J (FC_SHARED_BATTERY_CAPACITY_MAH * 1e-3 * FC_SHARED_BATTERY_NOMINAL_V * 3600.0)
#define BATTERY_EMPTY_MV (FC_SHARED_BATTERY_EMPTY_V * 1e3)
#define BATTERY_SPAN_MV (FC_SHARED_BATTERY_FULL_V * 1e3 - FC_SHARED_BATTERY_EMPTY_V * 1e3) /* 1200 exactly */
#define HOVER_ENDURANCE_S FC_SHARED_BATTERY_HOVER_ENDURANCE_S

static double shaft_power_w(const sitl_body_params *bp, const double w[4]) {
    double power = 0.0;
    for (int i = 0; i < 4; i++) power += bp->b * w[i] * w[i] * w[i]; /* drag torque times speed */
    return power;
}

/* The four rotors' shaft power in a level hover: each carries m g / 4 = k w^2. */
static double hover_shaft_power_w(const sitl_body_params *bp) {
    double w = sqrt(bp->mass * bp->gravity / (4.0 * bp->k));
    const double ws[4] = {w, w, w, w};
    return shaft_power_w(bp, ws);
}

void sitl_battery_init(sitl_battery *b, const sitl_body_params *bp, double fraction) {
    if (!(fraction >= 0.0)) fraction = 0.0; /* NaN too */
    if (fraction > 1.0) fraction = 1.0;
    b->capacity_j = BATTERY_CAPACITY_J;
    b->energy_j = (1.0 - fraction) * BATTERY_CAPACITY_J;
    b->efficiency = hover_shaft_power_w(bp) * HOVER_ENDURANCE_S / BATTERY_CAPACITY_J;
}

void sitl_battery_drain(sitl_battery *b, const sitl_body_params *bp, const sitl_body *body, double dt) {
    b->energy_j += shaft_power_w(bp, body->x + SITL_R) * dt / b->efficiency;
}

double sitl_battery_fraction(const sitl_battery *b) {
    double frac = 1.0 - b->energy_j / b->capacity_j;
    return frac < 0.0 ? 0.0 : frac;
}

double sitl_battery_mv(const sitl_battery *b) {
    return BATTERY_EMPTY_MV + BATTERY_SPAN_MV * sitl_battery_fraction(b);
}

double sitl_battery_hover_w(const sitl_battery *b, const sitl_body_params *bp) {
    return hover_shaft_power_w(bp) / b->efficiency;
}
