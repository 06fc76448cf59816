/* Trajectory memory: a fixed buffer of pieces (fc_piece.h), definitions checked by the
 * acceptance (fc_accept.h) against the memory's limits. */
#include "fc_traj.h"

#include <math.h>
#include <string.h>

void fc_traj_init(fc_traj_mem *m) {
    memset(m, 0, sizeof(*m));
    fc_traj_limits_default(&m->limits);
    m->refusal.piece = -1;
}

int fc_traj_write(fc_traj_mem *m, uint32_t offset, const fc_piece *pieces, uint32_t count) {
    if (pieces == 0 || count == 0 || offset >= FC_TRAJ_CAPACITY ||
        count > FC_TRAJ_CAPACITY - offset) {
        return FC_ERR_BOUNDS;
    }
    for (uint32_t i = 0; i < count; i++) {
        if (!fc_piece_valid(&pieces[i])) {
            return FC_ERR_INVALID;
        }
    }
    if (m->status != FC_TRAJ_UNDEFINED && offset < (uint32_t)m->offset + m->count &&
        (uint32_t)m->offset < offset + count) {
        m->status = FC_TRAJ_UNDEFINED;
        m->count = 0;
    }
    memcpy(&m->pieces[offset], pieces, count * sizeof(fc_piece));
    return FC_OK;
}

static uint32_t duration_us(float d) { return (uint32_t)(d * 1.0e6f + 0.5f); }

int fc_traj_define(fc_traj_mem *m, uint32_t offset, uint32_t count) {
    if (count == 0 || offset >= FC_TRAJ_CAPACITY || count > FC_TRAJ_CAPACITY - offset) {
        m->status = FC_TRAJ_INVALID;
        m->count = 0;
        memset(&m->refusal, 0, sizeof(m->refusal));
        m->refusal.rule = FC_RULE_BOUNDS;
        m->refusal.piece = -1;
        return FC_ERR_BOUNDS;
    }
    /* The whole acceptance check (per piece, total time, bounds at scale 1). */
    int rc = fc_traj_check_pieces(&m->limits, &m->pieces[offset], count, 1.0f, 0, &m->refusal);
    if (rc != FC_OK) {
        m->status = FC_TRAJ_INVALID;
        m->count = 0;
        return rc;
    }
    uint32_t total = 0;
    int hold = 0;
    for (uint32_t i = 0; i < count; i++) {
        const fc_piece *p = &m->pieces[offset + i];
        total += duration_us(p->duration); /* checked above: no overflow */
        m->end_us[i] = total;
        hold |= p->type == FC_PIECE_HOLD;
    }
    m->offset = (uint16_t)offset;
    m->count = (uint16_t)count;
    m->total_us = total;
    m->has_hold = (uint8_t)hold;
    m->status = FC_TRAJ_VALID;
    return FC_OK;
}

const fc_piece *fc_traj_piece(const fc_traj_mem *m, int index) {
    if (m->status != FC_TRAJ_VALID || index < 0 || index >= m->count) {
        return 0;
    }
    return &m->pieces[m->offset + index];
}

int fc_traj_locate(const fc_traj_mem *m, uint64_t tau_us, int hint, float *t_local) {
    if (m->status != FC_TRAJ_VALID || m->count == 0) {
        return -1;
    }
    int n = m->count;
    if (tau_us >= m->total_us) {
        *t_local = m->pieces[m->offset + n - 1].duration;
        return n - 1;
    }
    int i;
    uint32_t tau = (uint32_t)tau_us;
    uint32_t hint_start = (hint > 0 && hint < n) ? m->end_us[hint - 1] : 0;
    if (hint >= 0 && hint < n && tau >= hint_start && tau < m->end_us[hint]) {
        i = hint; /* sequential playback: usually still the same piece */
    } else {
        int lo = 0, hi = n - 1; /* first piece with end > tau */
        while (lo < hi) {
            int mid = (lo + hi) / 2;
            if (m->end_us[mid] > tau) {
                hi = mid;
            } else {
                lo = mid + 1;
            }
        }
        i = lo;
    }
    uint32_t start = i > 0 ? m->end_us[i - 1] : 0;
    float t = (float)(tau - start) * 1.0e-6f;
    float d = m->pieces[m->offset + i].duration;
    *t_local = t < d ? t : d;
    return i;
}

int fc_traj_set_limits(fc_traj_mem *m, const fc_traj_limits *l) {
    if (!fc_traj_limits_valid(l)) {
        return FC_ERR_INVALID;
    }
    m->limits = *l;
    return FC_OK;
}

int fc_traj_set_volume(fc_traj_mem *m, fc_vec3 lo, fc_vec3 hi) {
    fc_traj_limits l = m->limits;
    l.volume_min = lo;
    l.volume_max = hi;
    return fc_traj_set_limits(m, &l);
}

int fc_traj_set_smoothing(fc_traj_mem *m, float a, float h) {
    fc_traj_limits l = m->limits;
    l.smooth_a = a;
    l.smooth_h = h;
    return fc_traj_set_limits(m, &l);
}

int fc_traj_check_definition(const fc_traj_mem *m, float scale, const fc_setpoint *initial,
                             fc_traj_refusal *why) {
    if (m->status != FC_TRAJ_VALID || m->count == 0) {
        if (why != 0) { /* as the check refuses a count outside the memory */
            why->rule = FC_RULE_BOUNDS;
            why->axis = 0;
            why->piece = -1;
            why->value = 0.0f;
            why->limit = 0.0f;
            why->t = 0.0f;
            why->scale = scale;
        }
        return FC_ERR_INVALID;
    }
    int rc = fc_traj_check_pieces(&m->limits, &m->pieces[m->offset], m->count, scale, initial, why);
    return rc == FC_ERR_BOUNDS ? FC_ERR_INVALID : rc;
}
