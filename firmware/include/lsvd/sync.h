/*
 * lsvd/sync.h: the node's SYNC consumer (CiA 301): the SYNC (0x080, 0x1005) with no data or with
 * the one-byte counter, and the counter's overflow value (0x1019).
 *
 * A SYNC tells the caller to run one control cycle in sync mode (node.h: LSVD_NODE_SYNC); the
 * service checks its length, counts it and keeps its counter.
 *
 * Integration: the node (node.h) holds one lsvd_sync and calls these functions; pointers non-NULL,
 * unchecked (lsvd/service.h). Time: O(1) per call, no frame sent. Memory: *sync only.
 */
#ifndef LSVD_SYNC_H
#define LSVD_SYNC_H

#include <stdint.h>

#include "codec.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_SYNC_RECEIVED 1 /* lsvd_sync_receive: a SYNC, run a cycle */

typedef struct {
    uint8_t overflow;  /* 0x1019: 0 (no counter) or 2..240 */
    uint8_t counter;   /* of the last SYNC (0 when it carried none) */
    uint32_t received; /* SYNCs, since power-on */
} lsvd_sync;

/* Cleared: no counter expected, none received. O(1). */
void lsvd_sync_init(lsvd_sync *sync);
/* Reset communication: 0x1019 back to 0. */
void lsvd_sync_reset(lsvd_sync *sync);
/* A frame on the SYNC identifier. Returns LSVD_SYNC_RECEIVED for a length of 0 or 1 (counted,
 * its counter kept), else LSVD_ERR_LENGTH (not a SYNC; nothing kept). */
int lsvd_sync_receive(lsvd_sync *sync, const lsvd_can_frame *frame);
/* Write 0x1019 (0..240 checked by the dictionary). Returns LSVD_OK, or LSVD_ERR_RANGE for 1,
 * which CiA 301 does not allow (unchanged). */
int lsvd_sync_set_overflow(lsvd_sync *sync, uint8_t overflow);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_SYNC_H */
