/* nmt.c: the NMT slave and heartbeat producer. See lsvd/nmt.h. */
#include "lsvd/nmt.h"

#include <string.h>

static void send_heartbeat(const lsvd_nmt *nmt, lsvd_frame_queue *out)
{
    const real_t state = (real_t)nmt->state;
    lsvd_can_frame f;
    (void)lsvd_codec_pack(LSVD_MSG_HEARTBEAT, nmt->node_id, &state, &f); /* a state always fits */
    lsvd_frame_queue_push(out, &f);
}

void lsvd_nmt_init(lsvd_nmt *nmt, uint8_t node_id)
{
    memset(nmt, 0, sizeof *nmt);
    nmt->node_id = node_id;
    nmt->state = LSVD_NMT_STATE_BOOT_UP;
}

void lsvd_nmt_boot(lsvd_nmt *nmt, uint16_t heartbeat_ms, uint64_t now_us, lsvd_frame_queue *out)
{
    nmt->heartbeat_ms = heartbeat_ms;
    nmt->boot_at_us = 0u;
    nmt->state = LSVD_NMT_STATE_BOOT_UP;
    send_heartbeat(nmt, out);
    nmt->state = LSVD_NMT_STATE_PRE_OPERATIONAL;
    nmt->next_heartbeat_us = now_us + 1000u * (uint64_t)heartbeat_ms;
}

void lsvd_nmt_enter(lsvd_nmt *nmt, uint8_t state, lsvd_frame_queue *out)
{
    nmt->state = state;
    send_heartbeat(nmt, out);
}

unsigned lsvd_nmt_command(lsvd_nmt *nmt, unsigned command, uint64_t now_us, lsvd_frame_queue *out)
{
    nmt->commands += 1u;
    switch (command) {
    case LSVD_NMT_START:
        lsvd_nmt_enter(nmt, LSVD_NMT_STATE_OPERATIONAL, out);
        return command;
    case LSVD_NMT_STOP:
        lsvd_nmt_enter(nmt, LSVD_NMT_STATE_STOPPED, out);
        return command;
    case LSVD_NMT_PRE_OPERATIONAL:
        lsvd_nmt_enter(nmt, LSVD_NMT_STATE_PRE_OPERATIONAL, out);
        return command;
    case LSVD_NMT_RESET_NODE:
    case LSVD_NMT_RESET_COMMUNICATION:
        /* off the bus for the reset's time, as a device that reboots is */
        nmt->state = LSVD_NMT_STATE_BOOT_UP;
        nmt->boot_at_us = now_us + LSVD_NODE_RESET_US;
        return command;
    default:
        return 0u;
    }
}

bool lsvd_nmt_resetting(const lsvd_nmt *nmt)
{
    return nmt->boot_at_us != 0u;
}

int lsvd_nmt_set_heartbeat(lsvd_nmt *nmt, uint16_t heartbeat_ms, uint64_t now_us)
{
    /* a master watches an operational node's heartbeat: it may come more often, not less */
    if (nmt->state == LSVD_NMT_STATE_OPERATIONAL && nmt->heartbeat_ms != 0u &&
        (heartbeat_ms == 0u || heartbeat_ms > nmt->heartbeat_ms)) {
        return LSVD_ERR_ARGUMENT;
    }
    nmt->heartbeat_ms = heartbeat_ms;
    nmt->next_heartbeat_us = now_us + 1000u * (uint64_t)heartbeat_ms;
    return LSVD_OK;
}

int lsvd_nmt_process(lsvd_nmt *nmt, uint64_t now_us, lsvd_frame_queue *out, uint32_t *next_us)
{
    if (nmt->boot_at_us != 0u) {
        if (now_us >= nmt->boot_at_us) {
            nmt->boot_at_us = 0u;
            return LSVD_NMT_BOOT;
        }
        lsvd_next_due(next_us, now_us, nmt->boot_at_us);
        return LSVD_NMT_RESETTING;
    }
    if (nmt->heartbeat_ms > 0u) {
        if (now_us >= nmt->next_heartbeat_us) {
            send_heartbeat(nmt, out);
            nmt->next_heartbeat_us = now_us + 1000u * (uint64_t)nmt->heartbeat_ms;
        }
        lsvd_next_due(next_us, now_us, nmt->next_heartbeat_us);
    }
    return LSVD_OK;
}
