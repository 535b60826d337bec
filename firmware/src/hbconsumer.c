/* hbconsumer.c: the heartbeat consumer. See lsvd/hbconsumer.h. */
#include "lsvd/hbconsumer.h"

#include <string.h>

#include "lsvd/error.h"
#include "lsvd/service.h"

static uint8_t producer(uint32_t entry)
{
    return (uint8_t)((entry >> 16) & 0xFFu);
}

static uint32_t time_ms(uint32_t entry)
{
    return entry & 0xFFFFu;
}

static bool used(uint32_t entry)
{
    return producer(entry) != 0u && time_ms(entry) != 0u;
}

void lsvd_hb_consumer_init(lsvd_hb_consumer *c, uint8_t node_id)
{
    memset(c, 0, sizeof *c);
    c->node_id = node_id;
}

void lsvd_hb_consumer_reset(lsvd_hb_consumer *c)
{
    memset(c->entry, 0, sizeof c->entry);
    memset(c->state, 0, sizeof c->state);
}

int lsvd_hb_consumer_set(lsvd_hb_consumer *c, uint8_t sub, uint32_t value)
{
    const unsigned k = sub - 1u;
    unsigned i;
    if (used(value)) {
        if (producer(value) == c->node_id) {
            return LSVD_ERR_ARGUMENT; /* its own heartbeat never comes back to it */
        }
        for (i = 0u; i < LSVD_HB_CONSUMERS; ++i) {
            if (i != k && used(c->entry[i]) && producer(c->entry[i]) == producer(value)) {
                return LSVD_ERR_ARGUMENT; /* CiA 301: one entry per producer */
            }
        }
    }
    c->entry[k] = value;
    c->state[k] = used(value) ? LSVD_HB_WAITING : LSVD_HB_UNUSED;
    return LSVD_OK;
}

int lsvd_hb_consumer_receive(lsvd_hb_consumer *c, const lsvd_can_frame *f, uint64_t now_us)
{
    unsigned i;
    for (i = 0u; i < LSVD_HB_CONSUMERS; ++i) {
        if (c->state[i] != LSVD_HB_UNUSED && f->id == 0x700u + producer(c->entry[i])) {
            if (f->len != 1u) {
                return LSVD_ERR_LENGTH;
            }
            /* the first heartbeat starts the watch, each one restarts the producer's time */
            c->state[i] = LSVD_HB_ACTIVE;
            c->deadline_us[i] = now_us + 1000u * (uint64_t)time_ms(c->entry[i]);
            return LSVD_HB_SEEN;
        }
    }
    return LSVD_OK;
}

int lsvd_hb_consumer_process(lsvd_hb_consumer *c, uint64_t now_us, bool watching,
                             uint8_t lost[LSVD_HB_CONSUMERS], uint32_t *next_us)
{
    int n = 0;
    unsigned i;
    for (i = 0u; i < LSVD_HB_CONSUMERS; ++i) {
        if (c->state[i] == LSVD_HB_UNUSED) {
            continue;
        }
        if (!watching) {
            c->state[i] = LSVD_HB_WAITING; /* the watch starts again with a first heartbeat */
        } else if (c->state[i] == LSVD_HB_ACTIVE) {
            if (now_us > c->deadline_us[i]) {
                c->state[i] = LSVD_HB_LOST;
                c->events += 1u;
                lost[n++] = producer(c->entry[i]);
            } else {
                lsvd_next_due(next_us, now_us, c->deadline_us[i] + 1u); /* silent past it */
            }
        }
    }
    return n;
}
