/* sync.c: the SYNC consumer. See lsvd/sync.h. */
#include "lsvd/sync.h"

#include <string.h>

void lsvd_sync_init(lsvd_sync *sync)
{
    memset(sync, 0, sizeof *sync);
}

void lsvd_sync_reset(lsvd_sync *sync)
{
    sync->overflow = 0u;
}

int lsvd_sync_receive(lsvd_sync *sync, const lsvd_can_frame *f)
{
    /* CiA 301: no data, or one byte, the counter (with 0x1019) */
    if (f->len > 1u) {
        return LSVD_ERR_LENGTH;
    }
    sync->counter = f->len == 1u ? f->data[0] : 0u;
    sync->received += 1u;
    return LSVD_SYNC_RECEIVED;
}

int lsvd_sync_set_overflow(lsvd_sync *sync, uint8_t overflow)
{
    if (overflow == 1u) {
        return LSVD_ERR_RANGE; /* CiA 301: 0 (no counter) or 2 .. 240 */
    }
    sync->overflow = overflow;
    return LSVD_OK;
}
