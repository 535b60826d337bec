/*
 * lsvd/sdo.h: the node's SDO server (CiA 301): requests on 0x600 + node id, answers on 0x580 +
 * node id; expedited and segmented upload and download, one transfer at a time, on an object
 * dictionary (od.h); block transfers are answered "command specifier not valid".
 *
 * Each request is answered at once, into the queue passed in, but a download whose value the
 * dictionary takes with LSVD_OD_DEFERRED (od.h: a store of the parameters, 0x1010): its answer
 * waits for lsvd_sdo_server_complete, and meanwhile the server answers other requests with
 * 0x08000022 (not in the present state). A segmented transfer left idle, or a deferred answer
 * not completed, for LSVD_SDO_TIMEOUT_US is aborted by lsvd_sdo_server_process, which reports
 * when that is due (lsvd_next_due). The dictionary's values are reached through the lsvd_od passed with each
 * request: the server knows no object itself.
 *
 * Integration: the node (node.h) holds one lsvd_sdo_server, passes it the requests it accepts
 * (of length 8, in pre-operational and operational) and calls lsvd_sdo_server_process with its
 * timers; pointers non-NULL, unchecked (lsvd/service.h). Time: one request per call, bounded by the
 * dictionary's search (od.h); at most one answer queued. Memory: *server only (the transfer's
 * buffer of LSVD_OD_MAX_BYTES).
 */
#ifndef LSVD_SDO_H
#define LSVD_SDO_H

#include <stdint.h>

#include "codec.h"
#include "od.h"
#include "service.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_SDO_TIMEOUT_US 1000000u /* a segmented transfer idle for 1 s is aborted */

typedef struct {
    uint8_t node_id;
    uint8_t state;   /* idle, downloading or uploading segments, or a deferred answer waiting */
    uint8_t confirm; /* the command byte of the deferred answer's confirmation */
    uint8_t toggle;
    uint16_t index;
    uint8_t sub;
    uint8_t buffer[LSVD_OD_MAX_BYTES];
    uint32_t size;
    uint32_t offset;
    uint64_t deadline_us; /* a segmented transfer idle past then is aborted */
    uint32_t requests;    /* since power-on */
    uint32_t aborts;      /* abort answers sent, since power-on */
} lsvd_sdo_server;

/* Idle, for node_id, nothing counted. O(1). */
void lsvd_sdo_server_init(lsvd_sdo_server *server, uint8_t node_id);
/* Reset communication: the transfer under way, if any, ends without an answer. */
void lsvd_sdo_server_reset(lsvd_sdo_server *server);
/* One request (of length 8) at now_us on the dictionary od: its answer (or none, for a client's
 * abort) into out. */
void lsvd_sdo_server_receive(lsvd_sdo_server *server, const lsvd_can_frame *request,
                             uint64_t now_us, const lsvd_od *od, lsvd_frame_queue *out);
/* The answer of the download that waits (LSVD_OD_DEFERRED): abort 0 confirms it, another code
 * aborts it; into out. Nothing when no answer waits (the client aborted, or it timed out). */
void lsvd_sdo_server_complete(lsvd_sdo_server *server, uint32_t abort, lsvd_frame_queue *out);
/* The timeout at now_us: a segmented transfer idle, or a deferred answer waiting, for longer
 * than LSVD_SDO_TIMEOUT_US is aborted (LSVD_SDO_ABORT_TIMEOUT, into out). Lowers *next_us to the
 * time until the timeout of the transfer under way (none when idle). */
void lsvd_sdo_server_process(lsvd_sdo_server *server, uint64_t now_us, lsvd_frame_queue *out,
                             uint32_t *next_us);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_SDO_H */
