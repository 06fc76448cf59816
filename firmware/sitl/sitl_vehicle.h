/* One simulated vehicle's state, shared by the SITL's files (sitl_main.c wires them):
 * physics, sensors, the flight core, the upload staging, the MAVLink socket and its
 * buffers, and the vehicle clock. */
#ifndef SITL_VEHICLE_H
#define SITL_VEHICLE_H

#include <netinet/in.h>
#include <stddef.h>
#include <stdint.h>

#include "fc_core.h"
#include "sitl_battery.h"
#include "sitl_crtp.h"
#include "sitl_mavlink.h"
#include "sitl_options.h"
#include "sitl_physics.h"
#include "sitl_sensors.h"
#include "sitl_upload.h"

/* component ids and the forced-disarm magic: shared with the ground (facts.toml) */
#define COMP_AUTOPILOT FC_SHARED_AUTOPILOT_COMPID
#define COMP_TRUTH FC_SHARED_TRUTH_COMPID
#define EMERGENCY_MAGIC FC_SHARED_EMERGENCY_MAGIC
/* The outgoing buffer, sent as one datagram of at most UDP_MAX bytes (below the
 * loopback's and any Ethernet MTU). */
#define OUTBUF 2048
#define UDP_MAX 1400

typedef struct sitl {
    sitl_options o;
    fc_params param_set;     /* the named set with overrides; the core reads it through its pointer */
    const fc_params *params; /* &param_set */
    sitl_body_params bp;
    sitl_body body;
    sitl_sensors sens;
    fc_core core;
    sitl_upload upload;
    double omega_cmd[4];
    uint64_t sim_us; /* simulated time since boot */
    uint64_t boot_mono_ns;
    int mav_fd;
    struct sockaddr_in remote;
    /* lock-step: the granted time, and the input not yet handled (a datagram is read
     * whole; what follows a SIM_CLOCK frame waits until the grant is reached) */
    uint64_t grant_us;
    int grant_pending;
    uint8_t rx_buf[4096];
    size_t rx_len, rx_pos;
    uint8_t out[OUTBUF];
    size_t out_len;
    mavlink_status_t *rx_status;
    mavlink_message_t rx_msg;
    mavlink_signing_t signing;
    mavlink_signing_streams_t streams;
    int signed_link;
    fc_mode last_mode;
    uint32_t frames_bad, frames_tx;
    uint32_t setpoint_faults; /* fc_core_setpoint_faults already reported */
    /* the last command and its result: a retry (confirmation > 0) or a duplicated frame
     * (same sequence number) of the same command gets the same answer and is not
     * applied twice */
    struct {
        int valid;
        uint8_t sysid, seq;
        uint16_t command;
        float param[7];
        uint8_t result;
    } last_cmd;
    sitl_battery battery;
    int battery_reported; /* the low-battery STATUSTEXT went out */
    uint32_t aid_landings_reported; /* fc_core aid_landings already reported */
    uint32_t status_gated;    /* gated measurements at the last ESTIMATOR_STATUS */
    const char *est_options[24]; /* estimator and sensor options, applied after init */
    int n_est_options;
    sitl_rng rotor_rng; /* noise of the rotor speed and current sensors (4.2) */
    sitl_crtp crtp;     /* fd -1 without --crtp-port */
} sitl;

/* CLOCK_MONOTONIC in ns. */
uint64_t sitl_mono_ns(void);
/* The vehicle clock at the last tick: us since boot plus --clock-offset-us. */
uint64_t sitl_vehicle_us(const sitl *s);
/* The vehicle clock right now, in ns: between ticks in wall-clock mode (TIMESYNC wants
 * the instant of reception, not the last tick), the paused time in lock-step. */
int64_t sitl_vehicle_now_ns(const sitl *s);

#endif
