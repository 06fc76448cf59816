/* CRTP service layer, the shared part (fc_crtp_link.h): little-endian codecs, the TOC
 * checksum, the reply queue and the console. */
#include "fc_crtp_link.h"

#include <string.h>

/* ---- little-endian helpers ---- */
uint16_t fc_crtp_get_u16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }

uint32_t fc_crtp_get_u32(const uint8_t *p) {
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

float fc_crtp_get_f32(const uint8_t *p) {
    uint32_t u = fc_crtp_get_u32(p);
    float f;
    memcpy(&f, &u, sizeof(f));
    return f;
}

void fc_crtp_put_u16(uint8_t *p, uint16_t v) {
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

void fc_crtp_put_u32(uint8_t *p, uint32_t v) {
    for (int i = 0; i < 4; i++) {
        p[i] = (uint8_t)(v >> (8 * i));
    }
}

void fc_crtp_put_f32(uint8_t *p, float v) {
    uint32_t u;
    memcpy(&u, &v, sizeof(u));
    fc_crtp_put_u32(p, u);
}

/* CRC-32 (IEEE, reflected 0xEDB88320, zlib's): the TOC checksums cflib caches by. */
uint32_t fc_crtp_crc32(uint32_t crc, const uint8_t *data, uint32_t n) {
    crc = ~crc;
    for (uint32_t i = 0; i < n; i++) {
        crc ^= data[i];
        for (int b = 0; b < 8; b++) {
            crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
        }
    }
    return ~crc;
}

/* ---- output ---- */
int fc_crtp_reply(fc_crtp *s, uint8_t port, uint8_t channel, const uint8_t *data, uint32_t n) {
    if (s->tx_count >= FC_CRTP_TX_SLOTS || n > FC_CRTP_MAX_DATA) {
        s->tx_dropped++;
        return 0;
    }
    fc_crtp_packet *p = &s->tx[(s->tx_head + s->tx_count) % FC_CRTP_TX_SLOTS];
    p->header = (uint8_t)(((port & 0x0Fu) << 4) | 0x0Cu | (channel & 0x03u));
    p->size = (uint8_t)n;
    if (n > 0) {
        memcpy(p->data, data, n);
    }
    s->tx_count++;
    return 1;
}

void fc_crtp_console(fc_crtp *s, const char *text) {
    uint32_t n = 0;
    while (n < FC_CRTP_CONSOLE_BYTES && text[n] != 0) {
        n++;
    }
    if (n + 1u > (uint32_t)(FC_CRTP_CONSOLE_BYTES - s->con_count)) {
        s->console_dropped++;
        return;
    }
    for (uint32_t i = 0; i <= n; i++) {
        char c = i < n ? text[i] : '\n';
        s->console[(s->con_head + s->con_count) % FC_CRTP_CONSOLE_BYTES] = c;
        s->con_count++;
    }
}

static uint32_t append_text(char *buf, uint32_t at, uint32_t cap, const char *t) {
    for (uint32_t i = 0; t != 0 && t[i] != 0 && at + 1 < cap; i++) {
        buf[at++] = t[i];
    }
    buf[at] = 0;
    return at;
}

static uint32_t append_int(char *buf, uint32_t at, uint32_t cap, int32_t v) {
    char digits[12];
    uint32_t n = 0;
    uint32_t u = v < 0 ? (uint32_t)0 - (uint32_t)v : (uint32_t)v;
    do {
        digits[n++] = (char)('0' + (u % 10u));
        u /= 10u;
    } while (u != 0 && n < sizeof(digits));
    if (v < 0 && at + 1 < cap) {
        buf[at++] = '-';
    }
    while (n > 0 && at + 1 < cap) {
        buf[at++] = digits[--n];
    }
    buf[at] = 0;
    return at;
}

void fc_crtp_say(fc_crtp *s, const char *a, const char *b, int32_t num, const char *c) {
    char line[96];
    uint32_t at = 0;
    line[0] = 0;
    at = append_text(line, at, sizeof(line), a);
    at = append_text(line, at, sizeof(line), b);
    if (num != INT32_MIN) {
        at = append_int(line, at, sizeof(line), num);
    }
    (void)append_text(line, at, sizeof(line), c);
    fc_crtp_console(s, line);
}
