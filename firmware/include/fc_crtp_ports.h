/* CRTP services behind the dispatcher (fc_crtp.c): log (fc_crtp_log.c), param
 * (fc_crtp_param.c), memory (fc_crtp_mem.c), high-level commander and localization
 * (fc_crtp_hl.c). Each takes one packet's channel and payload. */
#ifndef FC_CRTP_PORTS_H
#define FC_CRTP_PORTS_H

#include <stdint.h>

#include "fc_crtp_link.h"

int fc_crtp_log_packet(fc_crtp *s, uint8_t channel, const uint8_t *d, uint32_t n);
uint32_t fc_crtp_log_next(fc_crtp *s, uint64_t now_us, uint8_t *out, uint32_t cap);
uint16_t fc_crtp_log_toc_count(void);
uint32_t fc_crtp_log_toc_crc(void);
int fc_crtp_param_packet(fc_crtp *s, uint8_t channel, const uint8_t *d, uint32_t n);
uint16_t fc_crtp_param_toc_count(void);
uint32_t fc_crtp_param_toc_crc(void);
int fc_crtp_mem_packet(fc_crtp *s, uint8_t channel, const uint8_t *d, uint32_t n);
/* Decoded piece i of the trajectory memory (NULL outside it). */
const fc_piece *fc_crtp_mem_piece(const fc_crtp *s, uint32_t i);
int fc_crtp_hl_packet(fc_crtp *s, uint8_t channel, const uint8_t *d, uint32_t n);
int fc_crtp_loc_packet(fc_crtp *s, uint8_t channel, const uint8_t *d, uint32_t n);

#endif
