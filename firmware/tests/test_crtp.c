/* CRTP service layer (fc_crtp.h): the packet formats cflib sends and expects, the
 * bounds of the memory and of trajectory definitions, the acceptance on the CRTP face,
 * and a fuzz run (random, truncated and mutated packets on every port, out-of-range
 * memory offsets and counts) under ASan/UBSan (test_crtp_asan): no crash, no
 * out-of-bounds access, nothing outside the memory ever accepted. */
#include <math.h>
#include <string.h>

#include "fc_crtp.h"
#include "fc_crtp_ports.h" /* the TOCs' counts and checksums */
#include "harness.h"

static fc_core core;
static fc_params params;
static fc_crtp crtp;
static uint64_t now_us;

static void setup(void) {
    params = *fc_params_crazyflie2();
    params.estimator = FC_ESTIMATOR_PERFECT;
    fc_core_init(&core, &params);
    fc_crtp_init(&crtp, &core, &params);
    now_us = 1000000u;
}

/* One tick with perfect tracking: the true state follows the setpoint. The link stays
 * alive as cflib's 10 Hz ping keeps it (any packet is a heartbeat: test_link...). */
static void tick(void) {
    now_us += 1000u;
    if (now_us % 100000u == 0) fc_core_heartbeat(&core, now_us);
    fc_state truth;
    memset(&truth, 0, sizeof(truth));
    truth.pos = fc_core_setpoint(&core)->pos;
    truth.q = fc_quat_identity();
    fc_core_set_true_state(&core, &truth);
    fc_core_tick(&core, now_us);
    fc_crtp_tick(&crtp, now_us);
}

static int send(uint8_t port, uint8_t channel, const uint8_t *d, uint32_t n) {
    uint8_t pkt[64];
    pkt[0] = (uint8_t)((port << 4) | 0x0C | channel);
    memcpy(pkt + 1, d, n);
    return fc_crtp_receive(&crtp, pkt, 1 + n, now_us);
}

/* The next queued reply (replies come before log data and console). */
static uint32_t reply(uint8_t *out) { return fc_crtp_next(&crtp, now_us, out, FC_CRTP_MAX_PACKET); }

static void drain(void) {
    uint8_t out[FC_CRTP_MAX_PACKET];
    for (int i = 0; i < 256 && reply(out) > 0; i++) {
    }
}

static void test_link_platform_and_tocs(void) {
    setup();
    uint8_t out[FC_CRTP_MAX_PACKET];
    uint8_t zero = 0;
    CHECK(send(FC_CRTP_PORT_LINK, 1, &zero, 1) == FC_OK);
    uint32_t n = reply(out);
    CHECK(n == 19 && memcmp(out + 1, "Bitcraze Crazyflie", 18) == 0 && out[0] == 0xFD);
    CHECK(send(FC_CRTP_PORT_PLATFORM, 1, &zero, 1) == FC_OK);
    CHECK(reply(out) == 3 && out[2] == FC_CRTP_PROTOCOL_VERSION);
    const uint8_t ping[9] = {0, 1, 2, 3, 4, 5, 6, 7, 8};
    CHECK(send(FC_CRTP_PORT_LINK, 0, ping, 9) == FC_OK);
    CHECK(reply(out) == 10 && memcmp(out + 1, ping, 9) == 0);
    CHECK(core.commander.last_heartbeat_us == now_us); /* any packet keeps the link alive */
    /* log TOC v2: count and CRC, then every element parses as type, group, name */
    const uint8_t info = 3;
    CHECK(send(FC_CRTP_PORT_LOG, 0, &info, 1) == FC_OK);
    CHECK(reply(out) >= 8 && fc_crtp_get_u16(out + 2) == fc_crtp_log_toc_count());
    CHECK(fc_crtp_get_u32(out + 4) == fc_crtp_log_toc_crc() && fc_crtp_log_toc_crc() != fc_crtp_param_toc_crc());
    int found_z = 0;
    for (uint16_t i = 0; i < fc_crtp_log_toc_count(); i++) {
        const uint8_t item[3] = {2, (uint8_t)i, (uint8_t)(i >> 8)};
        CHECK(send(FC_CRTP_PORT_LOG, 0, item, 3) == FC_OK);
        n = reply(out);
        CHECK(n >= 7 && fc_crtp_get_u16(out + 2) == i && out[n - 1] == 0);
        if (n > 4 && memcmp(out + 5, "stateEstimate\0z\0", 16) == 0) found_z = 1;
    }
    CHECK(found_z);
    const uint8_t past[3] = {2, 0xFF, 0x7F};
    CHECK(send(FC_CRTP_PORT_LOG, 0, past, 3) == FC_ERR_INVALID && reply(out) == 0);
    CHECK(send(FC_CRTP_PORT_PARAM, 0, &info, 1) == FC_OK);
    CHECK(reply(out) == 8 && fc_crtp_get_u16(out + 2) == fc_crtp_param_toc_count());
    /* the memory: one trajectory memory of our capacity */
    const uint8_t nbr = 1, det[2] = {2, 0};
    CHECK(send(FC_CRTP_PORT_MEM, 0, &nbr, 1) == FC_OK && reply(out) == 3 && out[2] == 1);
    CHECK(send(FC_CRTP_PORT_MEM, 0, det, 2) == FC_OK && reply(out) == 16);
    CHECK(out[3] == FC_CRTP_MEM_TRAJ_TYPE && fc_crtp_get_u32(out + 4) == FC_TRAJ_CAPACITY * 132u);
}

static void test_log_blocks(void) {
    setup();
    uint8_t out[FC_CRTP_MAX_PACKET];
    /* stateEstimate.z (id 2) as float, fc.mode (id 28) as uint8 */
    const uint8_t create[8] = {6, 7, 0x77, 2, 0, 0x11, 28, 0};
    CHECK(send(FC_CRTP_PORT_LOG, 1, create, 8) == FC_OK);
    CHECK(reply(out) == 4 && out[1] == 6 && out[2] == 7 && out[3] == 0);
    CHECK(send(FC_CRTP_PORT_LOG, 1, create, 8) == FC_OK && reply(out) == 4 && out[3] == FC_CRTP_EEXIST);
    const uint8_t unknown[5] = {6, 8, 0x77, 0xFF, 0x7F};
    CHECK(send(FC_CRTP_PORT_LOG, 1, unknown, 5) == FC_OK && reply(out) == 4 && out[3] == FC_CRTP_ENOENT);
    uint8_t big[2 + 27];
    big[0] = 6;
    big[1] = 9;
    for (int i = 0; i < 9; i++) { big[2 + 3 * i] = 0x77; big[3 + 3 * i] = 0; big[4 + 3 * i] = 0; }
    CHECK(send(FC_CRTP_PORT_LOG, 1, big, 29) == FC_OK && reply(out) == 4 && out[3] == FC_CRTP_E2BIG);
    const uint8_t truncated[4] = {6, 10, 0x77, 2};
    CHECK(send(FC_CRTP_PORT_LOG, 1, truncated, 4) == FC_OK && reply(out) == 4 && out[3] == FC_CRTP_EINVAL);
    const uint8_t start[3] = {3, 7, 1};
    CHECK(send(FC_CRTP_PORT_LOG, 1, start, 3) == FC_OK && reply(out) == 4 && out[3] == 0);
    tick();
    uint32_t n = reply(out);
    CHECK(n == 1 + 4 + 5 && out[0] == 0x5E && out[1] == 7);
    CHECK(fc_crtp_get_f32(out + 5) == fc_core_setpoint(&core)->pos.z && out[9] == FC_MODE_IDLE);
    CHECK(reply(out) == 0); /* the next one is due in 10 ms */
    for (int i = 0; i < 10; i++) tick();
    CHECK(reply(out) == 10);
    const uint8_t stop[2] = {4, 7};
    CHECK(send(FC_CRTP_PORT_LOG, 1, stop, 2) == FC_OK && reply(out) == 4 && out[3] == 0);
    for (int i = 0; i < 20; i++) tick();
    CHECK(reply(out) == 0);
    for (uint8_t id = 20; id < 20 + FC_CRTP_LOG_BLOCKS; id++) {
        const uint8_t c[5] = {6, id, 0x77, 2, 0};
        CHECK(send(FC_CRTP_PORT_LOG, 1, c, 5) == FC_OK);
        CHECK(reply(out) == 4 && out[3] == (id < 20 + FC_CRTP_LOG_BLOCKS - 1 ? 0 : FC_CRTP_ENOMEM));
    }
    const uint8_t reset = 5;
    CHECK(send(FC_CRTP_PORT_LOG, 1, &reset, 1) == FC_OK && reply(out) == 4);
    CHECK(send(FC_CRTP_PORT_LOG, 1, start, 3) == FC_OK && reply(out) == 4 && out[3] == FC_CRTP_ENOENT);
}

static void test_params(void) {
    setup();
    uint8_t out[FC_CRTP_MAX_PACKET];
    /* se3.kpX is index 9 */
    uint8_t w[6] = {9, 0};
    fc_crtp_put_f32(w + 2, 0.5f);
    CHECK(send(FC_CRTP_PORT_PARAM, 2, w, 6) == FC_OK);
    CHECK(reply(out) == 7 && fc_crtp_get_f32(out + 3) == 0.5f && params.se3_kp[0] == 0.5f);
    const float bad[4] = {NAN, -1.0f, 1000.0f, INFINITY};
    for (int i = 0; i < 4; i++) {
        fc_crtp_put_f32(w + 2, bad[i]);
        CHECK(send(FC_CRTP_PORT_PARAM, 2, w, 6) == FC_OK);
        CHECK(reply(out) == 7 && fc_crtp_get_f32(out + 3) == 0.5f && params.se3_kp[0] == 0.5f);
    }
    CHECK(send(FC_CRTP_PORT_PARAM, 2, w, 5) == FC_ERR_INVALID && reply(out) == 0);
    const uint8_t ro[4] = {5, 0, 0x10, 0}; /* fc.trajCapacity (read-only u16) */
    CHECK(send(FC_CRTP_PORT_PARAM, 2, ro, 4) == FC_OK && reply(out) == 5 && fc_crtp_get_u16(out + 3) == FC_TRAJ_CAPACITY);
    const uint8_t rd[2] = {9, 0};
    CHECK(send(FC_CRTP_PORT_PARAM, 1, rd, 2) == FC_OK && reply(out) == 8 && out[3] == 0 && fc_crtp_get_f32(out + 4) == 0.5f);
    const uint8_t def[3] = {8, 9, 0};
    CHECK(send(FC_CRTP_PORT_PARAM, 3, def, 3) == FC_OK && reply(out) == 9);
    CHECK(out[4] == 0 && fc_crtp_get_f32(out + 5) == fc_params_crazyflie2()->se3_kp[0]);
    uint8_t byname[32] = {0};
    const char name[] = "fc\0controller";
    memcpy(byname + 1, name, sizeof(name));
    byname[1 + sizeof(name)] = 0x08;
    byname[2 + sizeof(name)] = 1;
    CHECK(send(FC_CRTP_PORT_PARAM, 3, byname, 3 + sizeof(name)) == FC_OK);
    CHECK(reply(out) > 0 && out[1 + 1 + sizeof(name)] == 0 && params.controller == FC_CONTROLLER_PID);
}

static void put_piece(uint8_t *img, const fc_piece *p) {
    for (int a = 0; a < 4; a++)
        for (int k = 0; k < 8; k++) fc_crtp_put_f32(img + 4 * (8 * a + k), p->c[a][k]);
    fc_crtp_put_f32(img + 128, p->duration);
}

static int write_mem(uint32_t addr, const uint8_t *data, uint32_t n) {
    uint8_t pkt[30] = {0};
    uint8_t out[FC_CRTP_MAX_PACKET];
    fc_crtp_put_u32(pkt + 1, addr);
    memcpy(pkt + 5, data, n);
    CHECK(send(FC_CRTP_PORT_MEM, 2, pkt, 5 + n) == FC_OK);
    CHECK(reply(out) == 7 && fc_crtp_get_u32(out + 2) == addr);
    return out[6];
}

static void write_pieces(uint32_t first, const fc_piece *p, uint32_t count) {
    uint8_t img[132];
    for (uint32_t i = 0; i < count; i++) {
        put_piece(img, &p[i]);
        for (uint32_t at = 0; at < 132; at += 24) {
            CHECK(write_mem((first + i) * 132 + at, img + at, at + 24 <= 132 ? 24 : 132 - at) == 0);
        }
    }
}

static void define(uint8_t id, uint32_t offset, uint8_t count) {
    uint8_t d[9] = {6, id, 1, 0, 0, 0, 0, 0, count};
    fc_crtp_put_u32(d + 4, offset);
    CHECK(send(FC_CRTP_PORT_HL, 0, d, 9) == FC_OK);
}

static int defined(uint8_t id) {
    for (int i = 0; i < FC_CRTP_TRAJ_IDS; i++)
        if (crtp.defs[i].used && crtp.defs[i].id == id) return 1;
    return 0;
}

static void test_memory_bounds(void) {
    setup();
    const uint8_t two[2] = {1, 2};
    CHECK(write_mem(FC_CRTP_TRAJ_MEM_BYTES - 1, two, 2) == FC_CRTP_EIO);
    CHECK(write_mem(FC_CRTP_TRAJ_MEM_BYTES, two, 1) == FC_CRTP_EIO);
    CHECK(write_mem(0xFFFFFFFFu, two, 2) == FC_CRTP_EIO); /* addr + n overflows */
    CHECK(write_mem(FC_CRTP_TRAJ_MEM_BYTES - 2, two, 2) == 0);
    uint8_t out[FC_CRTP_MAX_PACKET], rd[6] = {0};
    fc_crtp_put_u32(rd + 1, FC_CRTP_TRAJ_MEM_BYTES - 2);
    rd[5] = 2;
    CHECK(send(FC_CRTP_PORT_MEM, 1, rd, 6) == FC_OK && reply(out) == 9 && out[6] == 0 && out[7] == 1 && out[8] == 2);
    rd[5] = 3;
    CHECK(send(FC_CRTP_PORT_MEM, 1, rd, 6) == FC_OK && reply(out) == 7 && out[6] == FC_CRTP_EIO);
    rd[5] = 25;
    fc_crtp_put_u32(rd + 1, 0);
    CHECK(send(FC_CRTP_PORT_MEM, 1, rd, 6) == FC_OK && reply(out) == 7 && out[6] == FC_CRTP_EIO);
}

static fc_piece hover_piece(float x, float d) {
    fc_piece p;
    fc_piece_rest_to_rest(&p, fc_vec3_make(0.0f, 0.0f, 1.0f), fc_vec3_make(x, 0.0f, 1.0f), 0.0f, d);
    return p;
}

static void fly_to_hover(void) {
    uint8_t t[15] = {7, 0};
    fc_crtp_put_f32(t + 2, 1.0f);
    fc_crtp_put_f32(t + 11, 1.0f);
    CHECK(send(FC_CRTP_PORT_HL, 0, t, 15) == FC_OK);
    CHECK(fc_core_mode(&core) == FC_MODE_TAKEOFF);
    for (int i = 0; i < 1500; i++) tick();
    CHECK(fc_core_mode(&core) == FC_MODE_HOVER);
}

static void start(uint8_t id, int relative, int reversed, float time_scale) {
    uint8_t d[10] = {13, 0, (uint8_t)relative, 0, (uint8_t)reversed, id};
    fc_crtp_put_f32(d + 6, time_scale);
    CHECK(send(FC_CRTP_PORT_HL, 0, d, 10) == FC_OK);
}

static void test_define_bounds_and_acceptance(void) {
    setup();
    fc_piece ok[2] = {hover_piece(0.5f, 2.0f), hover_piece(0.5f, 2.0f)};
    ok[1] = hover_piece(0.0f, 2.0f);
    ok[1].c[0][0] = 0.5f; /* back from 0.5 to 0: p(t) = 0.5 + (0 - 0.5) s(t) */
    for (int k = 4; k < 8; k++) ok[1].c[0][k] = -ok[0].c[0][k];
    write_pieces(0, ok, 2);
    define(1, 0, 2);
    CHECK(defined(1) && crtp.define_result == 1);
    define(2, 1, 1); /* offset not a piece boundary */
    define(3, 0, 0);
    define(4, 63 * 132, 2); /* runs past the end */
    define(5, 0xFFFFFF00u, 200);
    define(6, 64 * 132, 1);
    CHECK(!defined(2) && !defined(3) && !defined(4) && !defined(5) && !defined(6));
    fc_piece far = hover_piece(30.0f, 20.0f); /* leaves the flight volume, slowly */
    write_pieces(10, &far, 1);
    define(7, 10 * 132, 1);
    CHECK(!defined(7) && crtp.define_result == 2 && crtp.define_rule == FC_RULE_VOLUME);
    uint8_t compressed[9] = {6, 8, 1, 1, 0, 0, 0, 0, 2};
    CHECK(send(FC_CRTP_PORT_HL, 0, compressed, 9) == FC_OK && !defined(8));

    fly_to_hover();
    start(1, 0, 0, 1.0f);
    CHECK(fc_core_mode(&core) == FC_MODE_FOLLOW && core.traj.count == 2 && crtp.playing_id == 1);
    for (int i = 0; i < 4100; i++) tick();
    CHECK(fc_core_mode(&core) == FC_MODE_HOVER);
    CHECK_NEAR(fc_core_setpoint(&core)->pos.x, 0.0f, 1e-4);
    /* a start that would leave the volume (relative from x = 19.8) is refused before
     * the core's trajectory memory is touched */
    fc_piece before[2];
    memcpy(before, core.traj.pieces, sizeof(before));
    core.commander.hold.pos.x = 19.8f;
    for (int i = 0; i < 3000; i++) tick();
    start(1, 1, 0, 1.0f);
    CHECK(fc_core_mode(&core) == FC_MODE_HOVER);
    CHECK(memcmp(before, core.traj.pieces, sizeof(before)) == 0);
    /* too fast: time scale 1/16 of a trajectory at 2.5 m/s peak... refused at START */
    start(1, 0, 0, 0.01f);
    CHECK(fc_core_mode(&core) == FC_MODE_HOVER);
    start(9, 0, 0, 1.0f); /* never defined */
    CHECK(fc_core_mode(&core) == FC_MODE_HOVER);
}

static void test_reversed_relative_and_land(void) {
    setup();
    fc_piece p = hover_piece(0.5f, 2.0f);
    write_pieces(0, &p, 1);
    define(1, 0, 1);
    fly_to_hover();
    start(1, 1, 1, 2.0f); /* reversed (from x = 0.5 back to 0), moved to start here, half speed */
    CHECK(fc_core_mode(&core) == FC_MODE_FOLLOW);
    CHECK_NEAR(core.traj.pieces[0].c[0][0], fc_core_setpoint(&core)->pos.x, 1e-5);
    fc_setpoint end;
    fc_piece_eval(&core.traj.pieces[0], 2.0f, &end);
    CHECK_NEAR(end.pos.x - core.traj.pieces[0].c[0][0], -0.5f, 1e-4);
    CHECK_NEAR(core.commander.player.scale, 0.5f, 1e-6);
    for (int i = 0; i < 4100; i++) tick();
    CHECK(fc_core_mode(&core) == FC_MODE_HOVER);
    uint8_t l[15] = {8, 0};
    fc_crtp_put_f32(l + 11, 1.0f);
    CHECK(send(FC_CRTP_PORT_HL, 0, l, 15) == FC_OK && fc_core_mode(&core) == FC_MODE_LANDING);
    for (int i = 0; i < 1100; i++) tick();
    CHECK(fc_core_mode(&core) == FC_MODE_IDLE);
    /* a group this vehicle is not in is not obeyed */
    const uint8_t mask[2] = {0, 0x02};
    CHECK(send(FC_CRTP_PORT_HL, 0, mask, 2) == FC_OK);
    uint8_t t[15] = {7, 0x04};
    fc_crtp_put_f32(t + 2, 1.0f);
    fc_crtp_put_f32(t + 11, 1.0f);
    CHECK(send(FC_CRTP_PORT_HL, 0, t, 15) == FC_OK && fc_core_mode(&core) == FC_MODE_IDLE);
    t[1] = 0x06;
    CHECK(send(FC_CRTP_PORT_HL, 0, t, 15) == FC_OK && fc_core_mode(&core) == FC_MODE_TAKEOFF);
    const uint8_t estop = 3;
    CHECK(send(FC_CRTP_PORT_LOCALIZATION, 1, &estop, 1) == FC_OK && fc_core_mode(&core) == FC_MODE_EMERGENCY);
}

/* ---- fuzz ---- */
static uint64_t rng = 0x9E3779B97F4A7C15ull;
static uint32_t rnd(void) {
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 32);
}

static uint8_t shadow[FC_CRTP_TRAJ_MEM_BYTES];

static uint32_t boundary_u32(void) {
    static const uint32_t B[] = {0, 1, 131, 132, 133, FC_CRTP_TRAJ_MEM_BYTES - 24, FC_CRTP_TRAJ_MEM_BYTES - 1,
                                 FC_CRTP_TRAJ_MEM_BYTES, FC_CRTP_TRAJ_MEM_BYTES + 1, 63 * 132, 64 * 132,
                                 0x7FFFFFFFu, 0xFFFFFFFFu, 0xFFFFFFE8u, 0x80000000u};
    return rnd() % 2 ? B[rnd() % (sizeof(B) / sizeof(B[0]))] : rnd();
}

/* A packet aimed at a service: a plausible command byte, boundary numbers. */
static uint32_t structured(uint8_t *pkt) {
    static const uint8_t PORTS[] = {0, 2, 3, 4, 5, 6, 7, 8, 9, 13, 15};
    uint8_t port = PORTS[rnd() % sizeof(PORTS)];
    pkt[0] = (uint8_t)((port << 4) | 0x0C | (rnd() % 4));
    uint32_t n = rnd() % (FC_CRTP_MAX_DATA + 1);
    for (uint32_t i = 0; i < n; i++) pkt[1 + i] = (uint8_t)rnd();
    if (n >= 1) pkt[1] = (uint8_t)(rnd() % 16);
    if (port == FC_CRTP_PORT_MEM && n >= 5) fc_crtp_put_u32(pkt + 2, boundary_u32());
    if (port == FC_CRTP_PORT_HL && rnd() % 2) {
        static const uint8_t LEN[14] = {2, 10, 10, 2, 23, 9, 9, 15, 15, 0, 0, 0, 24, 10};
        pkt[1] = (uint8_t)(rnd() % 14);
        n = LEN[pkt[1]] ? LEN[pkt[1]] : n;
        if (pkt[1] == 6) { /* define: offsets and counts at the edges */
            pkt[3] = 1;
            pkt[4] = 0;
            fc_crtp_put_u32(pkt + 5, rnd() % 2 ? 132u * (rnd() % 70) : boundary_u32());
            pkt[9] = (uint8_t)(rnd() % 2 ? rnd() % 70 : rnd());
        }
        pkt[2] = 0;
    }
    if (port == FC_CRTP_PORT_LOG && n >= 2 && rnd() % 2) pkt[1] = (uint8_t)(rnd() % 8);
    return 1 + n;
}

/* What the layer must have done with a memory write: the shadow follows only writes
 * wholly inside the memory. */
static void shadow_write(const uint8_t *pkt, uint32_t len) {
    if ((pkt[0] >> 4) != FC_CRTP_PORT_MEM || (pkt[0] & 3) != 2 || len < 6 || pkt[1] != 0) return;
    uint32_t addr = fc_crtp_get_u32(pkt + 2), n = len - 6;
    if ((uint64_t)addr + n > FC_CRTP_TRAJ_MEM_BYTES) return;
    memcpy(shadow + addr, pkt + 6, n);
}

static void check_invariants(void) {
    uint8_t out[64];
    CHECK(crtp.tx_count <= FC_CRTP_TX_SLOTS && crtp.con_count <= FC_CRTP_CONSOLE_BYTES);
    for (int i = 0; i < FC_CRTP_LOG_BLOCKS; i++) {
        CHECK(crtp.blocks[i].bytes <= FC_CRTP_LOG_BLOCK_BYTES && crtp.blocks[i].n_vars <= FC_CRTP_LOG_BLOCK_BYTES);
    }
    for (int i = 0; i < FC_CRTP_TRAJ_IDS; i++) {
        const fc_crtp_traj_def *d = &crtp.defs[i];
        CHECK(!d->used || (d->count > 0 && d->first + d->count <= FC_TRAJ_CAPACITY));
    }
    CHECK(core.traj.status != FC_TRAJ_VALID || (uint32_t)core.traj.offset + core.traj.count <= FC_TRAJ_CAPACITY);
    CHECK(core.traj.status != FC_TRAJ_INVALID); /* the CRTP face never leaves a refused definition */
    CHECK(fc_setpoint_finite(fc_core_setpoint(&core)));
    for (int k = 0; k < 64; k++) {
        uint32_t n = fc_crtp_next(&crtp, now_us, out, sizeof(out));
        CHECK(n <= FC_CRTP_MAX_PACKET);
        if (n == 0) break;
    }
}

static void check_image(void) {
    for (uint32_t a = 0; a < FC_CRTP_TRAJ_MEM_BYTES; a += 24) {
        uint8_t rd[6] = {0}, out[FC_CRTP_MAX_PACKET];
        uint32_t len = a + 24 <= FC_CRTP_TRAJ_MEM_BYTES ? 24 : FC_CRTP_TRAJ_MEM_BYTES - a;
        drain();
        fc_crtp_put_u32(rd + 1, a);
        rd[5] = (uint8_t)len;
        CHECK(send(FC_CRTP_PORT_MEM, 1, rd, 6) == FC_OK);
        CHECK(reply(out) == 7 + len && out[6] == 0 && memcmp(out + 7, shadow + a, len) == 0);
    }
}

static void test_fuzz_every_port(void) {
    setup();
    memset(shadow, 0, sizeof(shadow));
    fc_piece p = hover_piece(0.3f, 1.5f);
    write_pieces(0, &p, 1); /* something valid to define and start now and then */
    put_piece(shadow, &p);
    uint8_t valid[64];
    uint32_t valid_len = 0, accepted = 0, flights = 0;
    for (uint32_t iter = 0; iter < 500000u; iter++) {
        uint8_t pkt[64];
        uint32_t len, kind = rnd() % 8;
        if (kind < 3) { /* random bytes, random length, including 0 and too long */
            len = rnd() % 40;
            for (uint32_t i = 0; i < len; i++) pkt[i] = (uint8_t)rnd();
        } else if (kind < 7) {
            len = structured(pkt);
        } else if (valid_len > 0) { /* a truncated or bit-flipped accepted packet */
            memcpy(pkt, valid, valid_len);
            len = rnd() % 2 ? rnd() % valid_len : valid_len;
            if (len > 0) pkt[rnd() % len] ^= (uint8_t)(1u << (rnd() % 8));
        } else {
            len = 0;
        }
        if (iter % 5000 == 0) { /* now and then: define, take off, start (whatever state the fuzz left) */
            crtp.group_mask = 0;
            crtp.en_high_level = 1;
            crtp.watchdog_on = 0;
            if (fc_core_mode(&core) == FC_MODE_EMERGENCY) (void)fc_core_disarm(&core, now_us);
            drain();
            write_pieces(0, &p, 1);
            put_piece(shadow, &p);
            define(1, 0, 1);
            uint8_t t[15] = {7, 0};
            fc_crtp_put_f32(t + 2, fc_core_setpoint(&core)->pos.z + 1.0f);
            fc_crtp_put_f32(t + 11, 1.0f);
            (void)send(FC_CRTP_PORT_HL, 0, t, 15);
            for (int i = 0; i < 1500; i++) tick();
            start(1, (int)(rnd() % 2), (int)(rnd() % 2), 1.0f);
            flights += fc_core_mode(&core) == FC_MODE_FOLLOW;
        }
        int rc = fc_crtp_receive(&crtp, pkt, len, now_us);
        CHECK(rc == FC_OK || rc == FC_ERR_INVALID);
        CHECK(len >= 1 && len <= FC_CRTP_MAX_PACKET ? 1 : rc == FC_ERR_INVALID);
        if (rc == FC_OK) {
            accepted++;
            shadow_write(pkt, len);
            memcpy(valid, pkt, len);
            valid_len = len;
        }
        if (iter % 7 == 0) tick();
        if (iter % 97 == 0) check_invariants();
        if (iter % 100000 == 99999) check_image();
    }
    CHECK(fc_crtp_receive(&crtp, 0, 1, now_us) == FC_ERR_INVALID);
    check_image();
    CHECK(accepted > 1000 && flights > 10);
    printf("fuzz: %u accepted, %u malformed, %u refused commands, %u trajectories started\n", accepted,
           crtp.rx_bad, crtp.refused, flights);
}

TEST_MAIN("crtp", test_link_platform_and_tocs, test_log_blocks, test_params, test_memory_bounds,
          test_define_bounds_and_acceptance, test_reversed_relative_and_land, test_fuzz_every_port)
