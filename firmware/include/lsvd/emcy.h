/*
 * lsvd/emcy.h: the node's EMCY producer (CiA 301): the emergency frame (0x080 + node id), the
 * error register (0x1001) and the pre-defined error field (0x1003, newest first).
 *
 * lsvd_emcy_send packs one EMCY into the queue passed in and keeps the register and the history
 * in step with it; the COB-ID EMCY (0x1014: 0x80 + node id, bit 31 set disables the frame, while
 * the register and the history go on) is written in pre-operational and restored by NMT reset
 * communication; which events raise an EMCY, and how often, is the caller's (node.h: a fault
 * that changed, a refused target at most once per reason every 140 cycles). An EMCY whose
 * values do not fit its frame (a fault code outside 0..255) is counted and entered in the
 * history, not sent.
 *
 * Integration: the node (node.h) holds one lsvd_emcy and calls these functions; pointers non-NULL,
 * unchecked (lsvd/service.h). Time: O(LSVD_EMCY_HISTORY) per EMCY, one frame queued. Memory: *emcy
 * only.
 */
#ifndef LSVD_EMCY_H
#define LSVD_EMCY_H

#include <stdint.h>

#include "codec.h"
#include "service.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_EMCY_HISTORY 8u /* entries of 0x1003 */

typedef struct {
    uint8_t node_id;
    uint8_t error_register;              /* 0x1001 */
    uint8_t error_count;                 /* 0x1003 sub 0 */
    uint32_t history[LSVD_EMCY_HISTORY]; /* newest first: the code, the detail in the high half */
    uint32_t sent;                       /* EMCYs raised, since power-on */
    uint32_t cob_id;                     /* 0x1014: 0x80 + node id, bit 31: not sent */
} lsvd_emcy;

/* Cleared, for node_id: no error, no history, COB-ID 0x80 + node_id. O(1). */
void lsvd_emcy_init(lsvd_emcy *emcy, uint8_t node_id);
/* 0x1014 written: bit 31 disables (1) or enables (0) the EMCY frame; bit 30 is ignored; the rest
 * must be 0x80 + node id. Returns LSVD_OK, or LSVD_ERR_RANGE (another identifier, or bit 29: an
 * extended frame; nothing changed). O(1). */
int lsvd_emcy_set_cob_id(lsvd_emcy *emcy, uint32_t cob_id);
/* Reset communication: the COB-ID of power-on again. O(1). */
void lsvd_emcy_reset_communication(lsvd_emcy *emcy);
/* One EMCY: error code `code` (LSVD_EMCY_*; LSVD_EMCY_ERROR_RESET when an error cleared), the
 * controller's fault, the node's cycle (its low 16 bits are sent) and a 16-bit detail. Sets the
 * error register (bit 0 generic, bit 4 communication for 0x8xxx, bit 7 manufacturer specific
 * for 0xFFxx; 0 on an error reset) and enters every code but the error reset in 0x1003; queues
 * the frame unless bit 31 of the COB-ID disables it. */
void lsvd_emcy_send(lsvd_emcy *emcy, uint16_t code, int fault, uint32_t cycle, uint16_t detail,
                    lsvd_frame_queue *out);
/* 0x1003 sub 0 written with 0: the history is empty (the error register stays). */
void lsvd_emcy_clear_history(lsvd_emcy *emcy);
/* Reset node: no history and an error register of 0. */
void lsvd_emcy_reset(lsvd_emcy *emcy);
/* The EMCY code that reports a controller fault (controller.h; LSVD_EMCY_ERROR_RESET for
 * LSVD_CTRL_OK, LSVD_EMCY_INVALID_INPUT for a code outside the controller's faults). */
uint16_t lsvd_emcy_of_fault(int fault);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_EMCY_H */
