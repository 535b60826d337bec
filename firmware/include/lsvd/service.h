/*
 * lsvd/service.h: what every service of the CANopen node (node.h) shares: the bounded queue its
 * frames leave through, and the report of when it next needs a call.
 *
 * A service never sends: it pushes its frames into an lsvd_frame_queue its caller passes in, and
 * the caller empties the queue onto the bus. A full queue drops the frame pushed and counts it,
 * so no service can block or take another's place. A service with a timer lowers the caller's
 * *next_us to the time until it is due (lsvd_next_due), as CANopenNode's timerNext_us, so that
 * the caller can sleep until then instead of polling.
 *
 * The node calls these functions on the services it holds: pointers non-NULL, unchecked (an
 * integration uses node.h, which checks them). The queue keeps a pointer to its storage, which
 * its owner provides and keeps.
 * Time: O(1) per call. Memory: the queue's storage is its owner's; no state elsewhere.
 */
#ifndef LSVD_SERVICE_H
#define LSVD_SERVICE_H

#include <stdint.h>

#include "codec.h"

#ifdef __cplusplus
extern "C" {
#endif

/* A ring of frames waiting to be sent, oldest first. */
typedef struct {
    lsvd_can_frame *frame; /* capacity frames, the owner's storage */
    uint8_t capacity;
    uint8_t head;
    uint8_t count;
    uint32_t dropped; /* frames pushed while it was full */
} lsvd_frame_queue;

/* An empty queue on `capacity` (1..255) frames of storage, which must outlive it. O(1). */
void lsvd_frame_queue_init(lsvd_frame_queue *queue, lsvd_can_frame *storage, uint8_t capacity);
/* Append a copy of *frame; when the queue is full the frame is dropped and counted. O(1). */
void lsvd_frame_queue_push(lsvd_frame_queue *queue, const lsvd_can_frame *frame);
/* Move the oldest frame to *frame: returns 1 when it did, 0 when the queue is empty (*frame
 * untouched). O(1). */
int lsvd_frame_queue_pop(lsvd_frame_queue *queue, lsvd_can_frame *frame);

/* A timer due at due_us (us of the caller's monotonic clock) lowers *next_us to the time from
 * now_us until then: 0 when it is due already, at most UINT32_MAX. O(1). */
void lsvd_next_due(uint32_t *next_us, uint64_t now_us, uint64_t due_us);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_SERVICE_H */
