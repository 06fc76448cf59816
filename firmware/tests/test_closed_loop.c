/* Closed loop through fc_core with perfect sensors (true state injected): takeoff,
 * hover, trajectory following (SE(3) with flatness feed-forward), landing; the PID
 * controller holding a hover. Parameter set: crazyflie2; the simulator in sim.h. */
#include <string.h>

#include "fc_core.h"
#include "harness.h"
#include "sim.h"

static fc_core core;
static sim_body body;

static void run(const fc_params *p, uint64_t *t, double seconds, double *sq_err, int *n) {
    uint64_t end = *t + (uint64_t)(seconds * 1e6);
    while (*t < end) {
        *t += 1000;
        fc_state x = sim_state(&body);
        fc_core_set_true_state(&core, &x);
        fc_core_feed_imu(&core, *t, x.omega, sim_accel(&body, p));
        fc_core_heartbeat(&core, *t);
        fc_core_tick(&core, *t);
        if (sq_err) {
            fc_vec3 e = fc_vec3_sub(fc_core_setpoint(&core)->pos, x.pos);
            *sq_err += fc_vec3_dot(e, e);
            (*n)++;
        }
        sim_step(&body, p, fc_core_motors(&core)->omega, 1e-3, 10);
    }
}

static void test_takeoff_circle_land_se3(void) {
    fc_params p = *fc_params_crazyflie2();
    p.estimator = FC_ESTIMATOR_PERFECT;
    fc_core_init(&core, &p);
    sim_init(&body, 0.0, 0.0, 0.0);
    uint64_t t = 10000000; /* uptime 10 s */
    run(&p, &t, 0.1, 0, 0);
    CHECK(fc_core_mode(&core) == FC_MODE_IDLE);
    CHECK(fc_core_takeoff(&core, t, 1.0f, 2.0f) == FC_ERR_STATE); /* not armed */
    CHECK(fc_core_arm(&core, t) == FC_OK);
    CHECK(fc_core_takeoff(&core, t, 1.0f, 2.0f) == FC_OK);
    run(&p, &t, 1.0, 0, 0);
    CHECK(fc_core_mode(&core) == FC_MODE_TAKEOFF);
    run(&p, &t, 2.0, 0, 0);
    CHECK(fc_core_mode(&core) == FC_MODE_HOVER);
    CHECK_NEAR(body.p[2], 1.0, 0.05);
    /* the circle of 5.3 ((cos 2t, sin 2t), z = 1) at radius 0.5, yaw -0.3, as one
     * SINUSOID piece per axis; starts at (0.5, 0, 1) */
    fc_piece pc;
    memset(&pc, 0, sizeof(pc));
    pc.type = FC_PIECE_SINUSOID;
    pc.duration = 2.0f * 3.14159265f;
    const float cx[6] = {0.5f, 0, 0, 0, 1.0f, 1.5707963f}, cy[6] = {0.5f, 0, 0, 0, 1.0f, 0};
    memcpy(pc.c[0], cx, sizeof(cx));
    memcpy(pc.c[1], cy, sizeof(cy));
    pc.c[2][2] = 1.0f;
    pc.c[3][2] = -0.3f;
    /* a HOLD piece first moves to the start, smoothed on board */
    fc_piece hold;
    memset(&hold, 0, sizeof(hold));
    hold.type = FC_PIECE_HOLD;
    hold.duration = 3.0f;
    hold.c[0][0] = 0.5f;
    hold.c[2][0] = 1.0f;
    hold.c[3][0] = -0.3f;
    fc_piece ps[2] = {hold, pc};
    CHECK(fc_core_write_pieces(&core, 10, ps, 2) == FC_OK);
    CHECK(fc_core_define_trajectory(&core, 10, 2) == FC_OK);
    CHECK(fc_core_start_trajectory(&core, t, t + 500000, 1.0f) == FC_OK); /* 0.5 s ahead */
    run(&p, &t, 0.4, 0, 0);
    CHECK(fc_core_mode(&core) == FC_MODE_FOLLOW);
    CHECK_NEAR(fc_core_setpoint(&core)->pos.x, 0.0, 1e-3); /* still hovering before start */
    double se = 0;
    int n = 0;
    run(&p, &t, 3.1, 0, 0);
    run(&p, &t, 6.2, &se, &n); /* the circle (radius 0.5 m at 1 rad/s) */
    double rmse = sqrt(se / n);
    printf("closed loop: circle tracking rmse %.4f m (SE(3), crazyflie2, perfect state)\n", rmse);
    CHECK(rmse < 0.05);
    run(&p, &t, 1.0, 0, 0);
    CHECK(fc_core_mode(&core) == FC_MODE_HOVER); /* trajectory over: hover at its end */
    CHECK_NEAR(body.p[0], 0.5, 0.05);
    fc_vec3 eta = fc_quat_to_euler(sim_state(&body).q);
    CHECK_NEAR(eta.z, -0.3, 0.05);
    CHECK(fc_core_land(&core, t, 0.0f) == FC_OK);
    run(&p, &t, 3.0, 0, 0);
    CHECK(fc_core_mode(&core) == FC_MODE_IDLE);
    CHECK(body.p[2] < 0.05);
    CHECK(fc_core_motors(&core)->omega[0] == 0.0f);
}

static void test_lateral_error_corrected(void) {
    /* SE(3) must correct a position error that the reference alone does not tilt for */
    fc_params p = *fc_params_crazyflie2();
    p.estimator = FC_ESTIMATOR_PERFECT;
    fc_core_init(&core, &p);
    sim_init(&body, 0.0, 0.0, 0.0);
    uint64_t t = 0;
    run(&p, &t, 0.01, 0, 0);
    fc_core_arm(&core, t);
    fc_core_takeoff(&core, t, 1.0f, 1.5f);
    run(&p, &t, 2.0, 0, 0);
    body.p[1] += 0.3; /* push the vehicle 30 cm sideways */
    run(&p, &t, 8.0, 0, 0);
    CHECK_NEAR(body.p[1], 0.0, 0.03);
    CHECK_NEAR(body.p[2], 1.0, 0.03);
}

static void test_pid_hover(void) {
    fc_params p = *fc_params_crazyflie2();
    p.estimator = FC_ESTIMATOR_PERFECT;
    p.controller = FC_CONTROLLER_PID;
    fc_core_init(&core, &p);
    sim_init(&body, 0.0, 0.0, 0.0);
    uint64_t t = 0;
    run(&p, &t, 0.01, 0, 0);
    fc_core_arm(&core, t);
    fc_core_takeoff(&core, t, 1.0f, 2.0f);
    run(&p, &t, 6.0, 0, 0);
    printf("closed loop: PID hover at (%.3f, %.3f, %.3f)\n", body.p[0], body.p[1], body.p[2]);
    CHECK(fc_core_mode(&core) == FC_MODE_HOVER);
    CHECK_NEAR(body.p[2], 1.0, 0.1);
    CHECK_NEAR(body.p[0], 0.0, 0.1);
    CHECK_NEAR(body.p[1], 0.0, 0.1);
}

static void test_emergency_stops_motors(void) {
    fc_params p = *fc_params_crazyflie2();
    p.estimator = FC_ESTIMATOR_PERFECT;
    fc_core_init(&core, &p);
    sim_init(&body, 0.0, 0.0, 0.0);
    uint64_t t = 0;
    run(&p, &t, 0.01, 0, 0);
    fc_core_arm(&core, t);
    fc_core_takeoff(&core, t, 1.0f, 1.0f);
    run(&p, &t, 1.5, 0, 0);
    CHECK(fc_core_motors(&core)->omega[0] > 1000.0f);
    fc_core_emergency_stop(&core, t);
    run(&p, &t, 0.01, 0, 0);
    CHECK(fc_core_mode(&core) == FC_MODE_EMERGENCY);
    for (int i = 0; i < 4; i++) {
        CHECK(fc_core_motors(&core)->omega[i] == 0.0f && fc_core_motors(&core)->pwm[i] == 0.0f);
    }
    CHECK(fc_core_arm(&core, t) == FC_ERR_STATE); /* latched */
    CHECK(fc_core_disarm(&core, t) == FC_OK);
    CHECK(fc_core_arm(&core, t) == FC_OK);
}

TEST_MAIN("closed_loop", test_takeoff_circle_land_se3, test_lateral_error_corrected, test_pid_hover,
          test_emergency_stops_motors)
