/* service.c: the frame queue and the next-due report the node's services share. See
 * lsvd/service.h. */
#include "lsvd/service.h"

void lsvd_frame_queue_init(lsvd_frame_queue *q, lsvd_can_frame *storage, uint8_t capacity)
{
    q->frame = storage;
    q->capacity = capacity;
    q->head = 0u;
    q->count = 0u;
    q->dropped = 0u;
}

void lsvd_frame_queue_push(lsvd_frame_queue *q, const lsvd_can_frame *f)
{
    if (q->count == q->capacity) {
        q->dropped += 1u;
        return;
    }
    q->frame[(q->head + q->count) % q->capacity] = *f;
    q->count = (uint8_t)(q->count + 1u);
}

int lsvd_frame_queue_pop(lsvd_frame_queue *q, lsvd_can_frame *f)
{
    if (q->count == 0u) {
        return 0;
    }
    *f = q->frame[q->head];
    q->head = (uint8_t)((q->head + 1u) % q->capacity);
    q->count = (uint8_t)(q->count - 1u);
    return 1;
}

void lsvd_next_due(uint32_t *next_us, uint64_t now_us, uint64_t due_us)
{
    const uint64_t left = due_us > now_us ? due_us - now_us : 0u;
    if (left < *next_us) {
        *next_us = (uint32_t)left;
    }
}
