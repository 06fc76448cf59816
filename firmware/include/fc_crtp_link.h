/* CRTP service layer, the part every service shares (fc_crtp.h describes the layer):
 * sizes, ports and errno values of the protocol, the layer's state (fc_crtp), the
 * reply queue and the console, little-endian codecs, the TOC checksum. */
#ifndef FC_CRTP_LINK_H
#define FC_CRTP_LINK_H

#include <stdint.h>

#include "fc_core.h"

#define FC_CRTP_MAX_DATA 30
#define FC_CRTP_MAX_PACKET (1 + FC_CRTP_MAX_DATA)
/* The protocol version reported: 12 selects, in cflib, TOC/log/param v2, GO_TO_2,
 * START_TRAJECTORY_2, param misc v2 and the supervisor port. */
#define FC_CRTP_PROTOCOL_VERSION 12

#define FC_CRTP_PORT_CONSOLE 0
#define FC_CRTP_PORT_PARAM 2
#define FC_CRTP_PORT_COMMANDER 3
#define FC_CRTP_PORT_MEM 4
#define FC_CRTP_PORT_LOG 5
#define FC_CRTP_PORT_LOCALIZATION 6
#define FC_CRTP_PORT_GENERIC_SETPOINT 7
#define FC_CRTP_PORT_HL 8
#define FC_CRTP_PORT_SUPERVISOR 9
#define FC_CRTP_PORT_PLATFORM 13
#define FC_CRTP_PORT_LINK 15

#define FC_CRTP_TX_SLOTS 32          /* replies waiting to be sent */
#define FC_CRTP_CONSOLE_BYTES 256    /* console text waiting to be sent */
#define FC_CRTP_LOG_BLOCKS 16        /* cflib's Log.MAX_BLOCKS */
#define FC_CRTP_LOG_BLOCK_BYTES 26   /* payload of a log data packet after id + time */
#define FC_CRTP_TRAJ_IDS 8           /* trajectory ids defined at the same time */
#define FC_CRTP_PIECE_BYTES 132      /* poly4d: x[8] y[8] z[8] yaw[8] duration, f32 LE */
#define FC_CRTP_TRAJ_MEM_BYTES (FC_TRAJ_CAPACITY * FC_CRTP_PIECE_BYTES)
#define FC_CRTP_MEM_TRAJ_TYPE 0x12   /* cflib MemoryElement.TYPE_TRAJ */
#define FC_CRTP_TAKEOFF_MAX_M 10.0f  /* the MAVLink face's takeoff bound */
#define FC_CRTP_WATCHDOG_US 1000000u /* emergency-stop watchdog period */

/* errno values the protocol carries (cflib decodes them with Python's errno). */
#define FC_CRTP_ENOENT 2
#define FC_CRTP_EIO 5
#define FC_CRTP_E2BIG 7
#define FC_CRTP_ENOEXEC 8
#define FC_CRTP_ENOMEM 12
#define FC_CRTP_EEXIST 17
#define FC_CRTP_EINVAL 22

typedef struct {
    uint8_t header;
    uint8_t size; /* payload bytes, <= FC_CRTP_MAX_DATA */
    uint8_t data[FC_CRTP_MAX_DATA];
} fc_crtp_packet;

typedef struct {
    uint8_t used, id, started, n_vars, bytes;
    uint16_t var[FC_CRTP_LOG_BLOCK_BYTES];  /* log TOC index */
    uint8_t fetch[FC_CRTP_LOG_BLOCK_BYTES]; /* log type id sent as */
    uint32_t period_us;
    uint64_t next_us;
} fc_crtp_log_block;

typedef struct {
    uint8_t used, id;
    uint16_t first, count; /* pieces of the trajectory memory */
} fc_crtp_traj_def;

typedef struct {
    fc_core *core;
    fc_params *params;           /* the very object the core reads (gains, controller) */
    const fc_params *defaults;   /* the named set it started from (param defaults) */
    uint64_t now_us;
    /* host inputs */
    float vbat;                  /* V */
    uint8_t sensor_set;          /* the SITL's sensor set index (param fc.sensors) */
    /* replies, then log data, then console */
    fc_crtp_packet tx[FC_CRTP_TX_SLOTS];
    uint8_t tx_head, tx_count;
    char console[FC_CRTP_CONSOLE_BYTES];
    uint16_t con_head, con_count;
    /* log */
    fc_crtp_log_block blocks[FC_CRTP_LOG_BLOCKS];
    uint8_t log_cursor;
    /* params that are not in fc_params */
    uint8_t en_high_level, reset_estimation, estimator_param;
    /* the trajectory memory as the client wrote it, decoded in place (POLY7) */
    fc_piece image[FC_TRAJ_CAPACITY];
    /* high-level commander */
    uint8_t group_mask;
    fc_crtp_traj_def defs[FC_CRTP_TRAJ_IDS];
    int16_t playing_id;          /* trajectory id last started (-1: none, go_to) */
    uint8_t define_result;       /* of the last define: 0 none, 1 accepted, 2 refused */
    uint8_t define_rule;         /* fc_traj_rule of a refusal (FC_RULE_BOUNDS for bounds) */
    /* supervisor */
    uint8_t watchdog_on;
    uint64_t watchdog_deadline_us;
    /* counters */
    uint32_t rx, rx_bad, ignored, refused, tx_dropped, console_dropped;
} fc_crtp;

/* A console line (a '\n' is appended); dropped whole when it does not fit. */
void fc_crtp_console(fc_crtp *s, const char *text);

/* ---- for the services (fc_crtp*.c) ---- */
/* Queues a reply; 0 when the queue is full (counted). */
int fc_crtp_reply(fc_crtp *s, uint8_t port, uint8_t channel, const uint8_t *data, uint32_t n);
/* A console line built from up to three parts and a number (no stdio on the board). */
void fc_crtp_say(fc_crtp *s, const char *a, const char *b, int32_t num, const char *c);
uint16_t fc_crtp_get_u16(const uint8_t *p);
uint32_t fc_crtp_get_u32(const uint8_t *p);
float fc_crtp_get_f32(const uint8_t *p);
void fc_crtp_put_u16(uint8_t *p, uint16_t v);
void fc_crtp_put_u32(uint8_t *p, uint32_t v);
void fc_crtp_put_f32(uint8_t *p, float v);
uint32_t fc_crtp_crc32(uint32_t crc, const uint8_t *data, uint32_t n);


/* A table of contents (log variables, parameters): one entry a name, as cflib asks. */
typedef struct {
    const char *group, *name;
    uint8_t type;
} fc_crtp_toc_entry;
/* Length of a TOC name, at most 64. */
uint32_t fc_crtp_name_len(const char *t);
/* type, group, NUL, name, NUL: the element as cflib parses it (and as the CRC covers);
 * its length, 0 when it does not fit in cap. */
uint32_t fc_crtp_toc_element(const fc_crtp_toc_entry *e, uint8_t *out, uint32_t cap);
/* CRC-32 over every element in order: the checksum cflib caches a TOC by. */
uint32_t fc_crtp_toc_crc(const fc_crtp_toc_entry *toc, uint32_t count);
/* The answer to a TOC request d[0..n) (info v1/v2: count, CRC, then n_extra bytes of
 * extra; item v1/v2: the id, then its element) into r; its length, 0 when the request
 * is malformed or names no entry. */
uint32_t fc_crtp_toc_answer(const fc_crtp_toc_entry *toc, uint32_t count, const uint8_t *d, uint32_t n,
                            const uint8_t *extra, uint32_t n_extra, uint8_t r[FC_CRTP_MAX_DATA]);

#endif
