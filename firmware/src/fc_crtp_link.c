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

/* ---- tables of contents (log and param services) ---- */
#define TOC_ITEM_V1 0
#define TOC_INFO_V1 1
#define TOC_ITEM_V2 2
#define TOC_INFO_V2 3

uint32_t fc_crtp_name_len(const char *t) {
    uint32_t n = 0;
    while (t[n] != 0 && n < 64) {
        n++;
    }
    return n;
}

uint32_t fc_crtp_toc_element(const fc_crtp_toc_entry *e, uint8_t *out, uint32_t cap) {
    uint32_t g = fc_crtp_name_len(e->group), m = fc_crtp_name_len(e->name);
    if (3u + g + m > cap) {
        return 0;
    }
    out[0] = e->type;
    memcpy(out + 1, e->group, g);
    out[1 + g] = 0;
    memcpy(out + 2 + g, e->name, m);
    out[2 + g + m] = 0;
    return 3u + g + m;
}

uint32_t fc_crtp_toc_crc(const fc_crtp_toc_entry *toc, uint32_t count) {
    uint32_t crc = 0;
    uint8_t buf[FC_CRTP_MAX_DATA];
    for (uint32_t i = 0; i < count; i++) {
        crc = fc_crtp_crc32(crc, buf, fc_crtp_toc_element(&toc[i], buf, sizeof(buf)));
    }
    return crc;
}

uint32_t fc_crtp_toc_answer(const fc_crtp_toc_entry *toc, uint32_t count, const uint8_t *d, uint32_t n,
                            const uint8_t *extra, uint32_t n_extra, uint8_t r[FC_CRTP_MAX_DATA]) {
    if (n < 1) {
        return 0;
    }
    r[0] = d[0];
    if (d[0] == TOC_INFO_V2 || d[0] == TOC_INFO_V1) {
        uint32_t at = d[0] == TOC_INFO_V2 ? 3u : 2u;
        if (d[0] == TOC_INFO_V2) {
            fc_crtp_put_u16(r + 1, (uint16_t)count);
        } else {
            r[1] = (uint8_t)count;
        }
        if (at + 4u + n_extra > FC_CRTP_MAX_DATA) {
            return 0;
        }
        fc_crtp_put_u32(r + at, fc_crtp_toc_crc(toc, count));
        if (n_extra > 0) {
            memcpy(r + at + 4u, extra, n_extra);
        }
        return at + 4u + n_extra;
    }
    uint32_t id, at;
    if (d[0] == TOC_ITEM_V2 && n >= 3) {
        id = fc_crtp_get_u16(d + 1);
        fc_crtp_put_u16(r + 1, (uint16_t)id);
        at = 3;
    } else if (d[0] == TOC_ITEM_V1 && n >= 2) {
        id = d[1];
        r[1] = d[1];
        at = 2;
    } else {
        return 0;
    }
    if (id >= count) {
        return 0;
    }
    return at + fc_crtp_toc_element(&toc[id], r + at, FC_CRTP_MAX_DATA - at);
}
