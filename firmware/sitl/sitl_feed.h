/* Sensors into the core (sitl_feed.c). */
#ifndef SITL_FEED_H
#define SITL_FEED_H

#include "sitl_vehicle.h"

static inline fc_vec3 sitl_fv(const double *d) { return fc_vec3_make((float)d[0], (float)d[1], (float)d[2]); }

/* Perfect sensors: the body's state as the core's estimate. */
void sitl_feed_truth(sitl *s);
/* The battery voltage, as the vehicle measures it. */
void sitl_feed_battery(sitl *s, uint64_t t);
/* This tick's samples (stamped t, the vehicle time) and those now due into the core. */
void sitl_sense_and_feed(sitl *s, uint64_t t);

#endif
