/* The generated MAVLink headers for every SITL file that encodes or parses frames.
 * The generated helpers keep the channel status (the outgoing sequence number, the
 * signing state) and the parse buffer in a static variable of an inline function:
 * one copy per file that includes them. The SITL's files share one (defined in
 * sitl_link.c), so that every frame counts in one sequence and is signed alike. */
#ifndef SITL_MAVLINK_H
#define SITL_MAVLINK_H

#define MAVLINK_EXTERNAL_RX_STATUS 1
#define MAVLINK_EXTERNAL_RX_BUFFER 1
#include "mavlink_types.h"
extern mavlink_status_t m_mavlink_status[MAVLINK_COMM_NUM_BUFFERS];
extern mavlink_message_t m_mavlink_buffer[MAVLINK_COMM_NUM_BUFFERS];
#include "gcs/mavlink.h"

#endif
