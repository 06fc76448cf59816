/* CRTP memory service (fc_crtp.h): one memory, the trajectory memory (type 0x12), in
 * the layout cflib's TrajectoryMemory writes: per piece x[8], y[8], z[8], yaw[8]
 * (ascending coefficients, time local to the piece) and the duration, float32
 * little-endian, 132 bytes; FC_TRAJ_CAPACITY pieces (the core's capacity, reported as
 * the memory's size). Bytes go straight into decoded POLY7 pieces (s->image), so the
 * memory costs no more than the pieces it holds. Writing here changes nothing the
 * vehicle flies: only a define/start of the high-level commander (fc_crtp_hl.c) takes
 * pieces from it, after the acceptance check.
 * Requests: info (count, details), read [id, addr u32, len] -> [id, addr, status,
 * data], write [id, addr u32, data] -> [id, addr, status]; a range outside the memory
 * is refused whole (status EIO) and nothing is written. */
#include "fc_crtp_ports.h"

#include <string.h>

#define CH_INFO 0
#define CH_READ 1
#define CH_WRITE 2
#define INFO_VER 0
#define INFO_NBR 1
#define INFO_DETAILS 2
#define MEM_ID_TRAJ 0
#define READ_MAX 24 /* FC_CRTP_MAX_DATA - 6 */

/* The float that byte `addr` of the memory belongs to (addr < FC_CRTP_TRAJ_MEM_BYTES). */
static float *word_of(fc_crtp *s, uint32_t addr, uint32_t *shift) {
    fc_piece *p = &s->image[addr / FC_CRTP_PIECE_BYTES];
    uint32_t off = addr % FC_CRTP_PIECE_BYTES, word = off / 4u;
    *shift = 8u * (off % 4u);
    return word < 32u ? &p->c[word / 8u][word % 8u] : &p->duration;
}

static void put_byte(fc_crtp *s, uint32_t addr, uint8_t b) {
    uint32_t shift, u;
    float *f = word_of(s, addr, &shift);
    memcpy(&u, f, 4);
    u = (u & ~(0xFFu << shift)) | ((uint32_t)b << shift);
    memcpy(f, &u, 4);
}

static uint8_t get_byte(fc_crtp *s, uint32_t addr) {
    uint32_t shift, u;
    float *f = word_of(s, addr, &shift);
    memcpy(&u, f, 4);
    return (uint8_t)(u >> shift);
}

/* [addr, addr + len) inside the memory, without overflow. */
static int in_range(uint32_t addr, uint32_t len) {
    return addr <= FC_CRTP_TRAJ_MEM_BYTES && len <= FC_CRTP_TRAJ_MEM_BYTES - addr;
}

const fc_piece *fc_crtp_mem_piece(const fc_crtp *s, uint32_t i) {
    return i < FC_TRAJ_CAPACITY ? &s->image[i] : 0;
}

static int info_packet(fc_crtp *s, const uint8_t *d, uint32_t n) {
    uint8_t r[2 + 1 + 4 + 8];
    if (n < 1) {
        return FC_ERR_INVALID;
    }
    r[0] = d[0];
    if (d[0] == INFO_NBR) {
        r[1] = 1;
        (void)fc_crtp_reply(s, FC_CRTP_PORT_MEM, CH_INFO, r, 2);
    } else if (d[0] == INFO_VER) {
        r[1] = 1;
        (void)fc_crtp_reply(s, FC_CRTP_PORT_MEM, CH_INFO, r, 2);
    } else if (d[0] == INFO_DETAILS && n >= 2) {
        r[1] = d[1];
        if (d[1] != MEM_ID_TRAJ) {
            (void)fc_crtp_reply(s, FC_CRTP_PORT_MEM, CH_INFO, r, 2); /* no such memory */
            return FC_OK;
        }
        r[2] = FC_CRTP_MEM_TRAJ_TYPE;
        fc_crtp_put_u32(r + 3, FC_CRTP_TRAJ_MEM_BYTES);
        memset(r + 7, 0, 8);
        (void)fc_crtp_reply(s, FC_CRTP_PORT_MEM, CH_INFO, r, sizeof(r));
    } else {
        return FC_ERR_INVALID;
    }
    return FC_OK;
}

static int read_packet(fc_crtp *s, const uint8_t *d, uint32_t n) {
    if (n != 6) {
        return FC_ERR_INVALID;
    }
    uint8_t r[FC_CRTP_MAX_DATA];
    uint32_t addr = fc_crtp_get_u32(d + 1), len = d[5];
    memcpy(r, d, 5);
    if (d[0] != MEM_ID_TRAJ || len > READ_MAX || !in_range(addr, len)) {
        r[5] = FC_CRTP_EIO;
        (void)fc_crtp_reply(s, FC_CRTP_PORT_MEM, CH_READ, r, 6);
        return FC_OK;
    }
    r[5] = 0;
    for (uint32_t i = 0; i < len; i++) {
        r[6 + i] = get_byte(s, addr + i);
    }
    (void)fc_crtp_reply(s, FC_CRTP_PORT_MEM, CH_READ, r, 6 + len);
    return FC_OK;
}

static int write_packet(fc_crtp *s, const uint8_t *d, uint32_t n) {
    if (n < 5) {
        return FC_ERR_INVALID;
    }
    uint8_t r[6];
    uint32_t addr = fc_crtp_get_u32(d + 1), len = n - 5;
    memcpy(r, d, 5);
    if (d[0] != MEM_ID_TRAJ || !in_range(addr, len)) {
        r[5] = FC_CRTP_EIO;
        s->refused++;
    } else {
        for (uint32_t i = 0; i < len; i++) {
            put_byte(s, addr + i, d[5 + i]);
        }
        r[5] = 0;
    }
    (void)fc_crtp_reply(s, FC_CRTP_PORT_MEM, CH_WRITE, r, 6);
    return FC_OK;
}

int fc_crtp_mem_packet(fc_crtp *s, uint8_t channel, const uint8_t *d, uint32_t n) {
    switch (channel) {
    case CH_INFO: return info_packet(s, d, n);
    case CH_READ: return read_packet(s, d, n);
    case CH_WRITE: return write_packet(s, d, n);
    default: return FC_ERR_INVALID;
    }
}
