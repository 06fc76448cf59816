/* COMMAND_LONG handling (sitl_commands.c). */
#ifndef SITL_COMMANDS_H
#define SITL_COMMANDS_H

#include "sitl_vehicle.h"

/* One COMMAND_LONG from the ground: answered with COMMAND_ACK (a repeat gets the
 * first answer and is not applied again). */
void sitl_handle_command(sitl *s, const mavlink_message_t *rx);
/* Why the trajectory check refused, in one STATUSTEXT (50 characters). */
void sitl_report_refusal(sitl *s, const char *what, const fc_traj_refusal *r);

#endif
