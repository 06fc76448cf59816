/* What the SITL sends and when (sitl_telemetry.c). */
#ifndef SITL_TELEMETRY_H
#define SITL_TELEMETRY_H

#include "sitl_vehicle.h"

/* Everything due at this tick, then the datagram goes out. */
void sitl_telemetry_tick(sitl *s);
/* A mode change (on a tick or on a command): HEARTBEAT, STATUSTEXT and a MODE line
 * on stdout; nothing when the mode is as last reported. */
void sitl_report_mode(sitl *s);
void sitl_send_heartbeat(sitl *s);
/* HOME_POSITION, EXTENDED_SYS_STATE, AUTOPILOT_VERSION and the TRAJ_CAPACITY
 * PARAM_VALUE: also sent on request. */
void sitl_send_home(sitl *s);
void sitl_send_extended_state(sitl *s);
void sitl_send_autopilot_version(sitl *s);
void sitl_send_capacity_param(sitl *s);

#endif
