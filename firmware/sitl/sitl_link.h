/* The SITL's outgoing MAVLink: frames are gathered into one datagram to the bridge on
 * 127.0.0.1 and sent by sitl_flush_out (or when the next would not fit). */
#ifndef SITL_LINK_H
#define SITL_LINK_H

#include "sitl_vehicle.h"

void sitl_flush_out(sitl *s);
void sitl_send_msg(sitl *s, mavlink_message_t *m);
/* A STATUSTEXT (at most 50 characters are sent), and the same line on the CRTP console. */
void sitl_statustext(sitl *s, uint8_t severity, const char *text);

#endif
