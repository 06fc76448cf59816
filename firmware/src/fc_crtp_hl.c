/* CRTP high-level commander and localization (fc_crtp.h).
 *
 * High-level commander (port 8), packets as cflib's HighLevelCommander packs them:
 *   0 set group mask [mask]; 3 stop [gm]; 1/7 takeoff, 2/8 land [gm, height, (yaw,
 *   use current yaw,) duration]; 4/12 go_to [gm, relative, (linear,) x, y, z, yaw,
 *   duration]; 5/13 start [gm, relative, (relative yaw,) reversed, id, time scale];
 *   6 define [id, location, type, offset u32, pieces].
 * A command with a group mask gm acts when gm == 0 or gm shares a bit with ours.
 * How they map onto the core (the same calls and the same acceptance as the MAVLink
 * face, fc_core.h):
 *   takeoff  arms when idle, then climbs to the absolute height (yaw kept);
 *   land     descends to the take-off height (the height argument is not used);
 *   stop     motors off at once (emergency stop, then disarmed: it may take off again);
 *   define   only poly4d pieces from the trajectory memory (offset a multiple of 132,
 *            offset and count inside it): the pieces must pass fc_core_check_pieces
 *            at scale 1, else the definition is refused and the id undefined;
 *   start    pieces [first, first + count) of the memory, in reverse if asked
 *            (p(d - t) of each piece, last piece first), moved so that they start at
 *            the current setpoint (relative) and turned about their start by the
 *            current yaw less their start yaw (relative yaw); played at the core's
 *            scale 1 / time_scale (cflib's time_scale stretches durations). Every
 *            transformed piece is checked at scale 1 and at that scale BEFORE the
 *            core's trajectory memory is touched; then written, defined and started
 *            (which check the whole again): a refused start leaves what was there;
 *   go_to    one rest-to-rest POLY7 from the current setpoint (fc_piece_rest_to_rest)
 *            flown as a one-piece trajectory, from hover only.
 * Refusals are told on the console (there is no reply packet in the protocol).
 *
 * Localization (port 6): external position [x, y, z] (channel 0) and external pose
 * (channel 1, type 8: the position is fused as motion capture; the EKF here has no
 * attitude measurement, the quaternion is not used); emergency stop (type 3, latched
 * until a supervisor recover) and its watchdog (type 4). */
#include "fc_crtp_ports.h"

#include <math.h>
#include <string.h>

#define HL_SET_GROUP_MASK 0
#define HL_TAKEOFF 1
#define HL_LAND 2
#define HL_STOP 3
#define HL_GO_TO 4
#define HL_START 5
#define HL_DEFINE 6
#define HL_TAKEOFF_2 7
#define HL_LAND_2 8
#define HL_GO_TO_2 12
#define HL_START_2 13
#define LOCATION_MEM 1
#define TYPE_POLY4D 0
#define LOC_POSITION_CH 0
#define LOC_GENERIC_CH 1
#define LOC_EMERGENCY_STOP 3
#define LOC_EMERGENCY_WATCHDOG 4
#define LOC_EXT_POSE 8

static void refuse(fc_crtp *s, const char *what, const char *why) {
    s->refused++;
    fc_crtp_say(s, "hl: ", what, INT32_MIN, why);
}

static void refuse_check(fc_crtp *s, const char *what, int id, const fc_traj_refusal *why) {
    s->refused++;
    fc_crtp_say(s, what, " refused: ", id, "");
    fc_crtp_say(s, "  rule ", fc_traj_rule_name(why->rule), why->piece, " (piece)");
}

static int group_match(const fc_crtp *s, uint8_t gm) { return gm == 0 || (gm & s->group_mask) != 0; }

/* ---- piece transforms (exact for polynomials) ---- */
static float binom(uint32_t n, uint32_t k) {
    float r = 1.0f;
    for (uint32_t i = 1; i <= k; i++) {
        r = r * (float)(n - k + i) / (float)i;
    }
    return r;
}

/* q(t) = p(d - t): q_k = (-1)^k sum_{j >= k} C(j, k) d^(j - k) p_j. */
static void reverse_piece(fc_piece *p) {
    const float d = p->duration;
    for (int a = 0; a < 4; a++) {
        float q[FC_PIECE_COEFFS];
        for (uint32_t k = 0; k < FC_PIECE_COEFFS; k++) {
            float sum = 0.0f, dp = 1.0f;
            for (uint32_t j = k; j < FC_PIECE_COEFFS; j++) {
                sum += binom(j, k) * dp * p->c[a][j];
                dp *= d;
            }
            q[k] = (k % 2u) ? -sum : sum;
        }
        memcpy(p->c[a], q, sizeof(q));
    }
}

typedef struct {
    int reversed;
    fc_vec3 from, to; /* the trajectory's start point and where it is moved to */
    float c, s, dyaw; /* rotation about `from` (relative yaw) */
} xform;

static void apply_xform(const xform *x, fc_piece *p) {
    if (x->reversed) {
        reverse_piece(p);
    }
    for (uint32_t j = 0; j < FC_PIECE_COEFFS; j++) {
        float vx = p->c[0][j] - (j == 0 ? x->from.x : 0.0f);
        float vy = p->c[1][j] - (j == 0 ? x->from.y : 0.0f);
        p->c[0][j] = x->c * vx - x->s * vy + (j == 0 ? x->to.x : 0.0f);
        p->c[1][j] = x->s * vx + x->c * vy + (j == 0 ? x->to.y : 0.0f);
    }
    p->c[2][0] += x->to.z - x->from.z;
    p->c[3][0] += x->dyaw;
}

/* Piece k of the played trajectory. */
static void played_piece(const fc_crtp *s, const fc_crtp_traj_def *def, const xform *x, uint32_t k,
                         fc_piece *out) {
    uint32_t i = x->reversed ? def->first + def->count - 1u - k : def->first + k;
    *out = *fc_crtp_mem_piece(s, i);
    out->type = FC_PIECE_POLY7;
    apply_xform(x, out);
}

static fc_crtp_traj_def *find_def(fc_crtp *s, uint8_t id) {
    for (uint32_t i = 0; i < FC_CRTP_TRAJ_IDS; i++) {
        if (s->defs[i].used && s->defs[i].id == id) {
            return &s->defs[i];
        }
    }
    return 0;
}

/* ---- define ---- */
static void hl_define(fc_crtp *s, const uint8_t *d) {
    const uint8_t id = d[1], location = d[2], type = d[3], count = d[8];
    const uint32_t offset = fc_crtp_get_u32(d + 4);
    fc_crtp_traj_def *def = find_def(s, id);
    if (def != 0) {
        def->used = 0; /* redefined: the old definition goes, whatever happens next */
    }
    s->define_result = 2; /* refused, unless accepted below */
    s->define_rule = FC_RULE_BOUNDS;
    if (location != LOCATION_MEM || type != TYPE_POLY4D) {
        refuse(s, "define: ", "only poly4d pieces in the trajectory memory");
        return;
    }
    if (offset % FC_CRTP_PIECE_BYTES != 0 || count == 0 ||
        offset / FC_CRTP_PIECE_BYTES > FC_TRAJ_CAPACITY ||
        count > FC_TRAJ_CAPACITY - offset / FC_CRTP_PIECE_BYTES) {
        refuse(s, "define: ", "offset or count outside the trajectory memory");
        return;
    }
    const uint32_t first = offset / FC_CRTP_PIECE_BYTES;
    fc_traj_refusal why;
    if (fc_core_check_pieces(s->core, fc_crtp_mem_piece(s, first), count, 1.0f, &why) != FC_OK) {
        s->define_rule = why.rule;
        refuse_check(s, "hl: define", id, &why);
        return;
    }
    for (uint32_t i = 0; i < FC_CRTP_TRAJ_IDS; i++) {
        if (!s->defs[i].used) {
            s->defs[i] = (fc_crtp_traj_def){1, id, (uint16_t)first, count};
            s->define_result = 1;
            s->define_rule = FC_RULE_NONE;
            return;
        }
    }
    refuse(s, "define: ", "too many trajectory ids");
}

/* ---- start ---- */
static int check_played(fc_crtp *s, const fc_crtp_traj_def *def, const xform *x, float scale, uint8_t id) {
    uint64_t total_us = 0;
    for (uint32_t k = 0; k < def->count; k++) {
        fc_piece p;
        fc_traj_refusal why;
        played_piece(s, def, x, k, &p);
        if (fc_core_check_pieces(s->core, &p, 1, 1.0f, &why) != FC_OK ||
            fc_core_check_pieces(s->core, &p, 1, scale, &why) != FC_OK) {
            why.piece = (int16_t)k;
            refuse_check(s, "hl: start", id, &why);
            return 0;
        }
        /* checked: duration <= FC_PIECE_MAX_DURATION, so its us fit 32 bits (the FPU's
         * conversion; a float -> 64-bit one pulls ~2.5 KB of soft double into the M4) */
        total_us += (uint32_t)(p.duration * 1.0e6f + 0.5f);
    }
    if (total_us > FC_TRAJ_MAX_TOTAL_US) {
        refuse(s, "start: ", "trajectory too long");
        return 0;
    }
    return 1;
}

static void hl_start(fc_crtp *s, int relative, int relative_yaw, int reversed, uint8_t id, float time_scale) {
    fc_crtp_traj_def *def = find_def(s, id);
    if (def == 0) {
        refuse(s, "start: ", "trajectory id not defined");
        return;
    }
    float scale = isfinite(time_scale) && time_scale > 0.0f ? 1.0f / time_scale : 0.0f;
    if (!(scale > 0.0f) || scale > FC_ACCEPT_SCALE_MAX || !isfinite(scale)) {
        refuse(s, "start: ", "time scale outside [1/16, inf)");
        return;
    }
    fc_mode m = fc_core_mode(s->core);
    if (m != FC_MODE_HOVER && m != FC_MODE_FOLLOW) {
        refuse(s, "start: ", "not flying (take off first)");
        return;
    }
    xform x = {reversed, {0.0f, 0.0f, 0.0f}, {0.0f, 0.0f, 0.0f}, 1.0f, 0.0f, 0.0f};
    fc_piece p0;
    played_piece(s, def, &x, 0, &p0); /* untransformed start of the played order */
    fc_setpoint start;
    fc_piece_eval(&p0, 0.0f, &start);
    x.from = x.to = start.pos;
    const fc_setpoint *sp = fc_core_setpoint(s->core);
    if (relative) {
        x.to = sp->pos;
    }
    if (relative_yaw) {
        x.dyaw = sp->yaw - start.yaw;
        x.c = cosf(x.dyaw);
        x.s = sinf(x.dyaw);
    }
    if (!check_played(s, def, &x, scale, id)) {
        return;
    }
    /* Accepted piece by piece at both scales: write, define and start run the same
     * checks on the same pieces and cannot refuse now. */
    for (uint32_t k = 0; k < def->count; k++) {
        fc_piece p;
        played_piece(s, def, &x, k, &p);
        (void)fc_core_write_pieces(s->core, k, &p, 1);
    }
    if (fc_core_define_trajectory(s->core, 0, def->count) != FC_OK ||
        fc_core_start_trajectory(s->core, s->now_us, s->now_us, scale) != FC_OK) {
        refuse_check(s, "hl: start", id, fc_core_trajectory_refusal(s->core));
        s->playing_id = -1;
        return;
    }
    s->playing_id = id;
}

/* ---- takeoff, land, go_to, stop ---- */
static void hl_takeoff(fc_crtp *s, float height, float duration) {
    fc_estimate e;
    fc_core_estimate(s->core, &e);
    float climb = height - e.pos.z;
    if (!isfinite(height) || !(climb > 0.0f) || climb > FC_CRTP_TAKEOFF_MAX_M ||
        !isfinite(duration) || duration < 0.0f || duration > FC_PIECE_MAX_DURATION) {
        refuse(s, "takeoff: ", "height not above the vehicle (by at most 10 m) or bad duration");
        return;
    }
    int armed_here = 0;
    if (fc_core_mode(s->core) == FC_MODE_IDLE) {
        if (fc_core_arm(s->core, s->now_us) != FC_OK) {
            refuse(s, "takeoff: ", "cannot arm");
            return;
        }
        armed_here = 1;
    }
    if (fc_core_takeoff(s->core, s->now_us, climb, duration) != FC_OK) {
        if (armed_here) {
            (void)fc_core_disarm(s->core, s->now_us);
        }
        refuse(s, "takeoff: ", "not on the ground and armed");
    }
}

static void hl_land(fc_crtp *s, float duration) {
    if (!isfinite(duration) || duration < 0.0f || duration > FC_PIECE_MAX_DURATION ||
        fc_core_land(s->core, s->now_us, duration) != FC_OK) {
        refuse(s, "land: ", "not flying or bad duration");
        return;
    }
    s->playing_id = -1;
}

static void hl_go_to(fc_crtp *s, int relative, const uint8_t *xyz) {
    float v[5];
    for (int i = 0; i < 5; i++) {
        v[i] = fc_crtp_get_f32(xyz + 4 * i);
    }
    if (fc_core_mode(s->core) != FC_MODE_HOVER) {
        refuse(s, "go_to: ", "only from hover");
        return;
    }
    const fc_setpoint *sp = fc_core_setpoint(s->core);
    fc_vec3 to = fc_vec3_make(v[0], v[1], v[2]);
    float yaw = v[3];
    if (relative) {
        to = fc_vec3_add(to, sp->pos);
        yaw += sp->yaw;
    }
    if (!isfinite(v[4]) || !(v[4] > 0.0f) || v[4] > FC_PIECE_MAX_DURATION) {
        refuse(s, "go_to: ", "duration not in (0, 3600] s");
        return;
    }
    fc_piece p, y;
    fc_piece_rest_to_rest(&p, sp->pos, to, sp->yaw, v[4]);
    fc_piece_rest_to_rest(&y, fc_vec3_make(sp->yaw, 0.0f, 0.0f), fc_vec3_make(yaw, 0.0f, 0.0f), 0.0f, v[4]);
    memcpy(p.c[3], y.c[0], sizeof(p.c[3]));
    fc_traj_refusal why;
    if (fc_core_check_pieces(s->core, &p, 1, 1.0f, &why) != FC_OK) {
        refuse_check(s, "hl: go_to", 0, &why);
        return;
    }
    if (fc_core_write_pieces(s->core, 0, &p, 1) != FC_OK || fc_core_define_trajectory(s->core, 0, 1) != FC_OK ||
        fc_core_start_trajectory(s->core, s->now_us, s->now_us, 1.0f) != FC_OK) {
        refuse_check(s, "hl: go_to", 0, fc_core_trajectory_refusal(s->core));
    }
    s->playing_id = -1;
}

static void hl_stop(fc_crtp *s) {
    fc_core_emergency_stop(s->core, s->now_us);
    (void)fc_core_disarm(s->core, s->now_us);
    s->playing_id = -1;
}

/* Exact lengths: cflib packs every command to a fixed size. */
int fc_crtp_hl_packet(fc_crtp *s, uint8_t channel, const uint8_t *d, uint32_t n) {
    if (channel != 0 || n < 2) {
        return FC_ERR_INVALID;
    }
    static const uint8_t LEN[14] = {2, 10, 10, 2, 23, 9, 9, 15, 15, 0, 0, 0, 24, 10};
    if (d[0] >= sizeof(LEN) || LEN[d[0]] == 0 || n != LEN[d[0]]) {
        return FC_ERR_INVALID;
    }
    if (d[0] == HL_DEFINE) {
        hl_define(s, d);
        return FC_OK;
    }
    if (d[0] == HL_SET_GROUP_MASK) {
        s->group_mask = d[1];
        return FC_OK;
    }
    if (!group_match(s, d[1])) {
        return FC_OK;
    }
    if (!s->en_high_level) {
        refuse(s, "", "commander.enHighLevel is 0");
        return FC_OK;
    }
    switch (d[0]) {
    case HL_STOP: hl_stop(s); break;
    case HL_TAKEOFF: hl_takeoff(s, fc_crtp_get_f32(d + 2), fc_crtp_get_f32(d + 6)); break;
    case HL_TAKEOFF_2: hl_takeoff(s, fc_crtp_get_f32(d + 2), fc_crtp_get_f32(d + 11)); break;
    case HL_LAND: hl_land(s, fc_crtp_get_f32(d + 6)); break;
    case HL_LAND_2: hl_land(s, fc_crtp_get_f32(d + 11)); break;
    case HL_GO_TO: hl_go_to(s, d[2] != 0, d + 3); break;
    case HL_GO_TO_2: hl_go_to(s, d[2] != 0, d + 4); break; /* linear: flown smooth */
    case HL_START: hl_start(s, d[2] != 0, 0, d[3] != 0, d[4], fc_crtp_get_f32(d + 5)); break;
    case HL_START_2: hl_start(s, d[2] != 0, d[3] != 0, d[4] != 0, d[5], fc_crtp_get_f32(d + 6)); break;
    default: break;
    }
    return FC_OK;
}

/* ---- localization ---- */
int fc_crtp_loc_packet(fc_crtp *s, uint8_t channel, const uint8_t *d, uint32_t n) {
    if (channel == LOC_POSITION_CH && n == 12) {
        fc_vec3 p = fc_vec3_make(fc_crtp_get_f32(d), fc_crtp_get_f32(d + 4), fc_crtp_get_f32(d + 8));
        (void)fc_core_feed_mocap(s->core, s->now_us, p, 0.0f); /* the core gates non-finite input */
        return FC_OK;
    }
    if (channel != LOC_GENERIC_CH || n < 1) {
        return FC_ERR_INVALID;
    }
    if (d[0] == LOC_EXT_POSE && n == 29) {
        fc_vec3 p = fc_vec3_make(fc_crtp_get_f32(d + 1), fc_crtp_get_f32(d + 5), fc_crtp_get_f32(d + 9));
        (void)fc_core_feed_mocap(s->core, s->now_us, p, 0.0f);
    } else if (d[0] == LOC_EMERGENCY_STOP && n == 1) {
        fc_core_emergency_stop(s->core, s->now_us);
        fc_crtp_console(s, "emergency stop");
    } else if (d[0] == LOC_EMERGENCY_WATCHDOG && n == 1) {
        s->watchdog_on = 1;
        s->watchdog_deadline_us = s->now_us + FC_CRTP_WATCHDOG_US;
    } else {
        s->ignored++; /* range streams, LPP, lighthouse: not here */
    }
    return FC_OK;
}
