/* SITL main: one simulated vehicle = physics + sensors + the unchanged flight core,
 * speaking MAVLink 2 over UDP on 127.0.0.1 only.
 *
 *   sitl --id N --remote-port P [--port P] [--sensors S] [--params NAME]
 *        [--home X,Y,Z] [--seed K] [--key-file F] [--telemetry-hz H]
 *        [--clock-offset-us T] [--lockstep] [--free-run S] [--battery-fraction F]
 *
 * Frames go to 127.0.0.1:remote-port (the bridge) and are read from --port (0: any
 * free port). Every 1 ms tick: RK4 physics step, sensor samples, fc_core_tick, motor
 * speeds back into the physics; telemetry every 1/H s in one datagram per tick.
 *
 * Time: the vehicle clock is uint64 us since boot plus --clock-offset-us.
 *   wall clock (default): ticks paced by CLOCK_MONOTONIC; boot is the instant printed
 *     as boot_monotonic_us on the READY line (so tests can map vehicle times to the
 *     shared OS clock).
 *   --lockstep: a co-simulation. The simulation advances only when the ground grants
 *     time with a SIM_CLOCK frame (gcs dialect) that comes through the MAVLink socket
 *     like every other ground frame: frames are handled in arrival order while paused
 *     (stamped with the paused time), and the socket is not read while stepping to a
 *     grant, so every frame sent before a grant is handled before the vehicle steps
 *     past that instant. When there, the SITL sends its frames up to then and, last,
 *     SIM_CLOCK with the same time. Nothing is sent while paused unless a frame asks
 *     for it, so a run is a function of the frames it is given.
 *   --free-run S: lock-step without a master, S simulated seconds as fast as
 *     possible, then exit (benchmarks).
 * Prints one line "READY mav_port=.. clock_port=.. boot_monotonic_us=.." on stdout.
 *
 * Truth as ODOMETRY from component 25 (MAV_COMP_ID_USER1), estimate as ODOMETRY and
 * setpoint as POSITION_TARGET_LOCAL_NED from component 1, all on the vehicle clock.
 * Wire frames NED/FRD, converted only in sitl_frames.c.
 *
 * Here: the run loops and the wiring. The command line is sitl_options.c, what is
 * sent and when sitl_telemetry.c, ground frames sitl_input.c, COMMAND_LONG
 * sitl_commands.c, sensors into the core sitl_feed.c, the battery sitl_battery.c,
 * the outgoing datagram sitl_link.c. */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "sitl_feed.h"
#include "sitl_input.h"
#include "sitl_link.h"
#include "sitl_telemetry.h"
#include "sitl_udp.h"
#include "sitl_vehicle.h"

#define TICK_NS 1000000ull /* the core's 1 kHz tick (fc_params tick_us) */
/* Wall clock: a process the scheduler starved runs the ticks it missed back to back,
 * each with its physics and sensor samples, so the core never sees time jump with no
 * measurements (a jump of 1 s is an aiding-lost landing, fc_core.h). Only this far
 * behind (a process suspended, not starved) is the schedule restarted at now. */
#define WALL_CLOCK_CATCH_UP_NS 5000000000ull
/* --free-run: input is read every this many ticks (a benchmark has little of it). */
#define FREE_RUN_POLL_TICKS 16u

static volatile sig_atomic_t g_stop;
static void on_signal(int s) { (void)s; g_stop = 1; }

static int bound_port(int fd) {
    struct sockaddr_in a;
    socklen_t n = sizeof(a);
    getsockname(fd, (struct sockaddr *)&a, &n);
    return ntohs(a.sin_port);
}

/* The 1 ms step: physics, sensors, the core, motor speeds back into the physics, the
 * battery, then what is due to be sent. */
static void step(sitl *s) {
    const double dt = 1e-3;
    sitl_body_step(&s->bp, &s->body, s->omega_cmd, dt);
    s->sim_us += 1000u;
    uint64_t t = sitl_vehicle_us(s);
    sitl_sense_and_feed(s, t);
    fc_core_tick(&s->core, t);
    const fc_motors *mo = fc_core_motors(&s->core);
    for (int i = 0; i < 4; i++) s->omega_cmd[i] = (double)mo->omega[i];
    sitl_battery_drain(&s->battery, &s->bp, &s->body, dt);
    sitl_telemetry_tick(s);
}

static sitl g_sitl; /* static storage: the core and staging buffers are large */

/* Lock-step: the time we are at, as the answer to a grant (after every frame up to it). */
static void answer_grant(sitl *s) {
    sitl_flush_out(s);
    mavlink_message_t m;
    mavlink_msg_sim_clock_pack_chan((uint8_t)s->o.id, COMP_AUTOPILOT, MAVLINK_COMM_0, &m, s->sim_us, 0, 0);
    sitl_send_msg(s, &m);
    sitl_flush_out(s);
    s->grant_pending = 0;
}

/* The co-simulation loop (see the header): handle frames in order; at a grant, step to
 * it without reading on, then answer. Waits for input without a timeout of its own:
 * the ground decides every instant. */
static int run_lockstep(sitl *s) {
    while (!g_stop) {
        if (s->grant_pending) {
            while (s->sim_us < s->grant_us && !g_stop) step(s);
            answer_grant(s);
            continue;
        }
        sitl_poll_mav(s);
        if (s->grant_pending) continue;
        struct pollfd pf = {s->mav_fd, POLLIN, 0};
        if (poll(&pf, 1, -1) < 0 && errno != EINTR) return 1;
    }
    return 0;
}


/* Physics, sensors (with --anchors) and the core (with the estimator options and
 * --volume) of sensor set `set`. 0, or the exit status. */
static int init_vehicle(sitl *s, int set) {
    sitl_body_params_from(&s->bp, s->params);
    if (s->o.rotor_tau > 0.0) s->bp.tau_rotor = s->o.rotor_tau;
    if (s->o.rotor_model && sitl_rotor_model_parse(s->o.rotor_model) < 0) {
        fprintf(stderr, "sitl: unknown --rotor-model %s (dc|lag)\n", s->o.rotor_model);
        return 2;
    }
    if (s->o.rotor_model) s->bp.rotor_model = (sitl_rotor_model)sitl_rotor_model_parse(s->o.rotor_model);
    s->bp.duty = s->core.motors.pwm; /* DC rotors run on the core's PWM output */
    sitl_rng_seed(&s->rotor_rng, s->o.seed * 104729u + (uint64_t)s->o.id);
    sitl_body_init(&s->body, s->o.home);
    sitl_battery_init(&s->battery, &s->bp, s->o.battery_fraction);
    sitl_sensors_init(&s->sens, (sitl_sensor_set)set, s->params, s->o.seed * 7919u + (uint64_t)s->o.id);
    if (s->o.anchors) { /* before the sensor options, which name anchors by number */
        char err[160];
        if (sitl_sensors_set_anchors(&s->sens, s->o.anchors, err, (int)sizeof(err)) != 0) {
            fprintf(stderr, "sitl: %s\n", err);
            return 2;
        }
    }
    fc_core_init(&s->core, s->params);
    fc_core_set_initial_position(&s->core, sitl_fv(s->body.x + SITL_P));
    for (int i = 0; i < s->n_est_options; i++) {
        if (sitl_apply_est_option(s, s->est_options[i]) != 0) {
            fprintf(stderr, "sitl: bad estimator option %s\n", s->est_options[i]);
            return 2;
        }
    }
    if (s->o.have_volume && fc_core_set_flight_volume(&s->core, sitl_fv(s->o.volume), sitl_fv(s->o.volume + 3)) != FC_OK) {
        fprintf(stderr, "sitl: --volume: not finite, or a min not below its max\n");
        return 2;
    }
    fc_core_use_true_state(&s->core, set == SITL_SENSORS_PERFECT);
    /* the state at boot, before the first tick: a command that comes first (lock-step
     * handles frames before any time is granted) must see the vehicle on its pad,
     * not at the origin */
    if (set == SITL_SENSORS_PERFECT) sitl_feed_truth(s);
    sitl_feed_battery(s, sitl_vehicle_us(s)); /* a low battery refuses the first ARM */
    return 0;
}

/* The MAVLink socket on 127.0.0.1 (and CRTP with --crtp-port), the bridge as the
 * remote. 0, or the exit status. */
static int open_links(sitl *s) {
    s->mav_fd = sitl_udp_bind_loopback(s->o.port);
    if (s->mav_fd < 0) {
        fprintf(stderr, "sitl: cannot bind 127.0.0.1:%d: %s\n", s->o.port, strerror(errno));
        return 1;
    }
    s->crtp.fd = -1;
    if (s->o.crtp && sitl_crtp_open(&s->crtp, s->o.crtp_port, &s->core, &s->param_set) != 0) {
        fprintf(stderr, "sitl: cannot bind CRTP 127.0.0.1:%d: %s\n", s->o.crtp_port, strerror(errno));
        return 1;
    }
    memset(&s->remote, 0, sizeof(s->remote));
    s->remote.sin_family = AF_INET;
    s->remote.sin_addr.s_addr = htonl(INADDR_LOOPBACK); /* never anywhere else */
    s->remote.sin_port = htons((uint16_t)s->o.remote_port);
    return 0;
}


/* --free-run S: S simulated seconds as fast as possible (benchmarks), then a DONE line. */
static int run_free(sitl *s) {
    uint64_t end = (uint64_t)(s->o.free_run_s * 1e6);
    uint64_t t0 = sitl_mono_ns();
    while (s->sim_us < end && !g_stop) {
        step(s);
        if ((s->sim_us / 1000u) % FREE_RUN_POLL_TICKS == 0) sitl_poll_mav(s);
    }
    double wall = (double)(sitl_mono_ns() - t0) * 1e-9;
    printf("DONE sim_s=%.3f wall_s=%.6f rtf=%.1f frames_tx=%u\n", (double)s->sim_us * 1e-6, wall,
           (double)s->sim_us * 1e-6 / wall, s->frames_tx);
    return 0;
}

/* Suspended beyond catching up: restart the schedule at now and say by how much the
 * vehicle's time jumped (the core will see its aiding lost). */
static void report_suspended(sitl *s, uint64_t behind_ns, uint64_t *next, uint64_t now) {
    printf("CLOCK_SKIP behind_ms=%llu t_us=%llu\n", (unsigned long long)(behind_ns / 1000000ull),
           (unsigned long long)sitl_vehicle_us(s));
    fflush(stdout);
    char text[50];
    snprintf(text, sizeof(text), "clock: suspended %llu ms, skipped", (unsigned long long)(behind_ns / 1000000ull));
    sitl_statustext(s, MAV_SEVERITY_CRITICAL, text);
    *next = now;
}

/* Wall clock: a tick at boot + k ms; input is read while waiting for the next, and
 * between the ticks of a catch-up. */
static int run_wall_clock(sitl *s) {
    uint64_t next = s->boot_mono_ns;
    while (!g_stop) {
        next += TICK_NS;
        uint64_t now = sitl_mono_ns();
        if (now + WALL_CLOCK_CATCH_UP_NS < next) next = now; /* should not happen */
        if (now > next + WALL_CLOCK_CATCH_UP_NS) report_suspended(s, now - next, &next, now);
        while (now < next) {
            struct pollfd pf[2] = {{s->mav_fd, POLLIN, 0}, {s->crtp.fd, POLLIN, 0}};
            uint64_t wait_ns = next - now;
            int ms = (int)(wait_ns / 1000000ull);
            if (ms >= 1) {
                if (poll(pf, s->crtp.fd >= 0 ? 2 : 1, ms) > 0) {
                    sitl_poll_mav(s);
                    sitl_crtp_receive(&s->crtp, sitl_vehicle_us(s));
                }
            } else {
                struct timespec ts = {(time_t)(next / 1000000000ull), (long)(next % 1000000000ull)};
                clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, 0);
            }
            now = sitl_mono_ns();
        }
        s->sim_us = (next - s->boot_mono_ns) / 1000u - 1000u; /* step() adds the tick */
        step(s);
        sitl_poll_mav(s);
        sitl_crtp_receive(&s->crtp, sitl_vehicle_us(s));
    }
    return 0;
}

int main(int argc, char **argv) {
    sitl *s = &g_sitl;
    if (sitl_parse_args(&s->o, argc, argv) != 0) {
        sitl_usage();
        return 2;
    }
    prctl(PR_SET_PDEATHSIG, SIGTERM); /* never outlive the launcher */
    signal(SIGTERM, on_signal);
    signal(SIGINT, on_signal);
    int rc = sitl_configure_params(s);
    if (rc != 0) return rc;
    int set = sitl_sensor_set_parse(s->o.sensors);
    if (set < 0) {
        fprintf(stderr, "sitl: unknown --sensors %s\n", s->o.sensors);
        return 2;
    }
    if ((rc = init_vehicle(s, set)) != 0) return rc;
    sitl_upload_init(&s->upload);
    s->rx_status = mavlink_get_channel_status(MAVLINK_COMM_0);
    s->last_mode = fc_core_mode(&s->core);
    if (s->o.key_file && sitl_setup_signing(s) != 0) return 2;
    if ((rc = open_links(s)) != 0) return rc;
    s->boot_mono_ns = sitl_mono_ns();
    printf("READY mav_port=%d boot_monotonic_us=%llu clock_offset_us=%llu sensors=%s "
           "params=%s signed=%d crtp_port=%d\n",
           bound_port(s->mav_fd),
           (unsigned long long)(s->boot_mono_ns / 1000u), (unsigned long long)s->o.clock_offset_us,
           sitl_sensor_set_name((sitl_sensor_set)set), s->params->name, s->signed_link,
           sitl_crtp_port(&s->crtp));
    fflush(stdout);
    sitl_send_heartbeat(s);
    sitl_flush_out(s);
    if (s->o.free_run_s > 0.0) return run_free(s);
    if (s->o.lockstep) return run_lockstep(s);
    return run_wall_clock(s);
}
