/* CRTP, the Crazyflie's radio protocol, as a transport-free service layer over the
 * flight core: a board's radio link and the SITL's UDP socket both feed it packets and
 * send what it gives back. Written from the protocol's public description and from the
 * packet formats Bitcraze's client library (cflib) sends and expects; no Crazyflie
 * firmware code. The same core, the same acceptance: a trajectory the MAVLink upload
 * would refuse is refused here too (fc_core_check_pieces, fc_traj.h).
 *
 * A packet is one header byte (port << 4 | channel, bits 2-3 reserved and set) and at
 * most FC_CRTP_MAX_DATA bytes of payload. Services (port: what is answered):
 *   0  console     vehicle -> client text (the SITL's STATUSTEXT lines)
 *   2  param       TOC v2 with CRC, read, write, misc (set by name, defaults, type)
 *   4  memory      count, details, read, write; one trajectory memory (poly4d layout,
 *                  FC_CRTP_TRAJ_MEM_BYTES: FC_TRAJ_CAPACITY pieces of 132 bytes)
 *   5  log         TOC v2 with CRC, blocks v1/v2 create/append/delete/start/stop/reset
 *   6  localization external position / pose (position fused), emergency stop
 *   8  high-level  group mask, takeoff, land, go_to, start (relative, relative yaw,
 *                  reversed, time scale), stop, define (poly4d in memory)
 *   9  supervisor  state bitfield, arm/disarm, recover, emergency stop (+ watchdog)
 *   13 platform    protocol version, arming request (legacy)
 *   15 link        echo, source (identification), null packet
 * Low-level setpoints (ports 3 and 7) are not flown: counted and ignored.
 *
 * No heap, fixed buffers, every length and index checked before use, bounded loops.
 * One state struct (fc_crtp); the caller owns it. */
#ifndef FC_CRTP_H
#define FC_CRTP_H

#include <stdint.h>

#include "fc_core.h"
#include "fc_crtp_link.h"

/* params: writable, the object the core was initialised with (fc_core_init). */
void fc_crtp_init(fc_crtp *s, fc_core *core, fc_params *params);
/* What the core does not know: battery voltage and the sensor set (for the TOCs). */
void fc_crtp_set_host(fc_crtp *s, float vbat, uint8_t sensor_set);
/* One received packet: header + payload, 1..FC_CRTP_MAX_PACKET bytes. FC_OK, or
 * FC_ERR_INVALID when it is malformed (counted in rx_bad; nothing else changes).
 * Any well-formed packet keeps the core's link alive (fc_core_heartbeat). */
int fc_crtp_receive(fc_crtp *s, const uint8_t *packet, uint32_t len, uint64_t now_us);
/* Time passes (watchdog). Call once per tick or more often. */
void fc_crtp_tick(fc_crtp *s, uint64_t now_us);
/* The next packet to send (header + payload) into out (cap >= FC_CRTP_MAX_PACKET);
 * returns its length, 0 when there is nothing to send now. Replies first, then log
 * blocks that are due at now_us, then console text. */
uint32_t fc_crtp_next(fc_crtp *s, uint64_t now_us, uint8_t *out, uint32_t cap);

#endif
