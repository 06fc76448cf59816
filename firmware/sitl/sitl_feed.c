/* Sensors into the core, every 1 ms tick: the IMU and rotor sensors, the true state
 * (perfect sensors), or the samples of the sensor set taken now and delivered after
 * their latency (sitl_sensors.h). */
#define _GNU_SOURCE
#include <string.h>

#include "sitl_feed.h"

/* Perfect sensors: the body's state as the core's estimate. */
void sitl_feed_truth(sitl *s) {
    const double *x = s->body.x;
    fc_state truth;
    truth.pos = sitl_fv(x + SITL_P);
    truth.vel = sitl_fv(x + SITL_V);
    truth.q = (fc_quat){(float)x[SITL_Q], (float)x[SITL_Q + 1], (float)x[SITL_Q + 2], (float)x[SITL_Q + 3]};
    truth.omega = sitl_fv(x + SITL_W);
    fc_core_set_true_state(&s->core, &truth);
}

/* Rotor speed and current sensors (4.2: a rotor micro-controller; speed noise
 * N(0, 15) rad/s as the thesis's simulations, current noise 1e-4 A), every tick, with
 * their own random stream so that the other sensors' noise does not change. */
#define SITL_ROTOR_SPEED_SIGMA 15.0
#define SITL_ROTOR_CURRENT_SIGMA 1.0e-4
static void feed_rotors(sitl *s, uint64_t t) {
    float w[4], cur[4];
    for (int r = 0; r < 4; r++) {
        w[r] = (float)(s->body.x[SITL_R + r] + SITL_ROTOR_SPEED_SIGMA * sitl_rng_normal(&s->rotor_rng));
        cur[r] = (float)(s->body.x[SITL_I + r] + SITL_ROTOR_CURRENT_SIGMA * sitl_rng_normal(&s->rotor_rng));
    }
    fc_core_feed_rotor_speeds(&s->core, t, w, s->bp.rotor_model == SITL_ROTOR_DC ? cur : 0);
}

/* A delivered sample into the core, stamped with the time it was taken. */
static void feed_sample(sitl *s, const sitl_sample *m) {
    const sitl_sensors *se = &s->sens;
    const double *v = m->v;
    switch (m->kind) {
    case SITL_KIND_MOCAP: fc_core_feed_mocap(&s->core, m->t_us, sitl_fv(v), (float)v[3]); break;
    case SITL_KIND_UWB:
        if (m->tdoa)
            fc_core_feed_uwb_tdoa(&s->core, m->t_us, sitl_fv(se->anchors[m->a]), sitl_fv(se->anchors[m->b]), (float)v[0],
                                  (float)v[1]);
        else
            fc_core_feed_uwb_toa(&s->core, m->t_us, sitl_fv(se->anchors[m->a]), (float)v[0], (float)v[1]);
        break;
    case SITL_KIND_LASER: fc_core_feed_laser(&s->core, m->t_us, (float)v[0]); break;
    case SITL_KIND_FLOW: fc_core_feed_flow(&s->core, m->t_us, (float)v[0], (float)v[1], (float)v[2]); break;
    case SITL_KIND_TARGET:
        fc_core_feed_floor_target(&s->core, m->t_us, (float)se->target[0], (float)se->target[1], (float)v[0],
                                  (float)v[1]);
        break;
    default: break;
    }
}

void sitl_feed_battery(sitl *s, uint64_t t) {
    fc_core_feed_battery(&s->core, t, (float)(sitl_battery_mv(&s->battery) * 1e-3));
}

void sitl_sense_and_feed(sitl *s, uint64_t t) {
    sitl_sensors *se = &s->sens;
    const uint64_t k = s->sim_us / 1000u; /* tick index */
    double g[3], a[3];
    sitl_sense_imu(se, &s->bp, &s->body, g, a);
    fc_core_feed_imu(&s->core, t, sitl_fv(g), sitl_fv(a));
    feed_rotors(s, t);
    sitl_feed_battery(s, t);
    if (se->set == SITL_SENSORS_PERFECT) {
        sitl_feed_truth(s);
        return;
    }
#define EVERY(hz) ((k % (uint64_t)(1000.0 / (hz) + 0.5)) == 0)
    /* every sample is taken now (stamped t) and delivered after its latency */
    const double ts = (double)s->sim_us * 1e-6;
    sitl_sample smp;
    int uwb = se->set == SITL_SENSORS_UWB_TOA || se->set == SITL_SENSORS_FLOW_LASER_UWB;
    int flow = se->set == SITL_SENSORS_FLOW_LASER || se->set == SITL_SENSORS_FLOW_LASER_UWB;
    if (uwb && EVERY(se->uwb_hz) && !sitl_sensors_stopped(se, SITL_KIND_UWB, ts) &&
        sitl_sense_uwb(se, &s->body, ts, &smp)) {
        smp.t_us = t;
        sitl_sensors_emit(se, &smp);
    }
    if (se->set == SITL_SENSORS_UWB_TDOA && EVERY(se->uwb_hz) && !sitl_sensors_stopped(se, SITL_KIND_UWB, ts)) {
        memset(&smp, 0, sizeof(smp));
        smp.v[0] = sitl_sense_tdoa(se, &s->body, &smp.a, &smp.b);
        int dead = (smp.a == se->dead_anchor || smp.b == se->dead_anchor) && ts >= se->dead_from_s;
        if (smp.b == se->nlos_anchor && ts >= se->nlos_from_s) smp.v[0] += se->nlos_bias;
        if (smp.a == se->nlos_anchor && ts >= se->nlos_from_s) smp.v[0] -= se->nlos_bias;
        smp.kind = SITL_KIND_UWB;
        smp.tdoa = 1;
        smp.v[1] = se->tdoa_sigma;
        smp.t_us = t;
        if (!dead) sitl_sensors_emit(se, &smp);
    }
    if (se->set == SITL_SENSORS_MOCAP && EVERY(se->mocap_hz) && !sitl_sensors_stopped(se, SITL_KIND_MOCAP, ts)) {
        memset(&smp, 0, sizeof(smp));
        smp.kind = SITL_KIND_MOCAP;
        smp.t_us = t;
        sitl_sense_mocap(se, &s->body, smp.v);
        smp.v[3] = se->mocap_sigma;
        sitl_sensors_emit(se, &smp);
    }
    if (flow && EVERY(se->laser_hz) && !sitl_sensors_stopped(se, SITL_KIND_LASER, ts)) {
        memset(&smp, 0, sizeof(smp));
        smp.kind = SITL_KIND_LASER;
        smp.t_us = t;
        smp.v[0] = sitl_sense_laser(se, &s->body);
        sitl_sensors_emit(se, &smp);
    }
    if (flow && EVERY(se->flow_hz)) {
        memset(&smp, 0, sizeof(smp));
        smp.kind = SITL_KIND_FLOW;
        smp.t_us = t;
        smp.v[2] = 1.0 / se->flow_hz;
        if (sitl_sense_flow(se, &s->body, smp.v[2], smp.v) && !sitl_sensors_stopped(se, SITL_KIND_FLOW, ts))
            sitl_sensors_emit(se, &smp);
    }
    if (flow && se->has_target && EVERY(se->target_hz) && !sitl_sensors_stopped(se, SITL_KIND_TARGET, ts)) {
        memset(&smp, 0, sizeof(smp));
        smp.kind = SITL_KIND_TARGET;
        smp.t_us = t;
        if (sitl_sense_target(se, &s->body, smp.v)) sitl_sensors_emit(se, &smp);
    }
#undef EVERY
    while (sitl_sensors_due(se, t, &smp)) feed_sample(s, &smp);
}
