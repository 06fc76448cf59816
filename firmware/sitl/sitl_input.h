/* Ground frames in (sitl_input.c). */
#ifndef SITL_INPUT_H
#define SITL_INPUT_H

#include "sitl_vehicle.h"

/* Reads and handles ground frames until the socket is empty or a lock-step grant is
 * pending (what follows the grant waits until the vehicle is there); then flushes. */
void sitl_poll_mav(sitl *s);

#endif
