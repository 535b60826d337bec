/* can_node.c: see can_node.h. */
#include "can_node.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "cycles.h"
#include "nvm.h"
#include "scheduler.h"

static uint64_t now_us(void)
{
    return (uint64_t)(monotonic_seconds() * 1e6);
}

/* Everything the node queued goes on the bus: its own frames to every peer, its SDO answers
 * (popped last) to the peer of the last SDO request, whose answers they are. */
static void flush(can_node *n)
{
    lsvd_can_frame f;
    struct can_frame out;
    while (lsvd_node_pop(&n->node, &f) == LSVD_NODE_FRAME) {
        bus_from_codec(&f, &out);
        if (f.id == 0x580u + n->node.node_id) {
            bus_answer(n->bus, &out, n->sdo_source);
        } else {
            bus_send(n->bus, &out);
        }
    }
}

/* The block the node asks to store ("save" or "load" by SDO), written to the file; the node's
 * SDO answer says whether it was. */
static void store(can_node *n)
{
    uint8_t block[LSVD_NODE_STORE_BYTES];
    int written = LSVD_ERR_ARGUMENT;
    if (lsvd_node_store_pending(&n->node) != LSVD_NODE_STORE) {
        return;
    }
    if (n->nvm_path != NULL) {
        const int len = lsvd_node_store_block(&n->node, block, sizeof block);
        if (nvm_write(n->nvm_path, block, (size_t)len) == 0) {
            written = LSVD_OK;
        } else {
            fprintf(stderr, "lsvd-sim: --nvm %s: %s\n", n->nvm_path, strerror(errno));
        }
    }
    (void)lsvd_node_store_done(&n->node, written);
}

/* One frame from the bus; returns true when it was a SYNC. An SDO request is answered at once,
 * to the peer that sent it (a store of the parameters once the file is written). */
static bool receive(can_node *n, const struct can_frame *in)
{
    lsvd_can_frame f;
    uint32_t flags = 0u;
    bool sync;
    flags |= (in->can_id & CAN_EFF_FLAG) ? LSVD_FRAME_EXTENDED : 0u;
    flags |= (in->can_id & CAN_RTR_FLAG) ? LSVD_FRAME_REMOTE : 0u;
    flags |= (in->can_id & CAN_ERR_FLAG) ? LSVD_FRAME_ERROR : 0u;
    flags |= in->__res0 == BUS_FRAME_FD ? LSVD_FRAME_FD : 0u;
    bus_to_codec(in, &f);
    sync = lsvd_node_receive(&n->node, &f, flags, now_us()) == LSVD_NODE_SYNC;
    if (in->can_id == 0x600u + n->node.node_id) {
        n->sdo_source = BUS_SOURCE_OF(in);
        store(n);
        flush(n);
    }
    return sync;
}

int can_node_init(can_node *n, sim_bus *bus, lsvd_controller *ctrl, uint8_t node_id,
                  const lsvd_node_identity *identity)
{
    int rc;
    memset(n, 0, sizeof *n);
    n->bus = bus;
    rc = lsvd_node_init(&n->node, ctrl, node_id, identity, now_us());
    flush(n); /* the boot-up */
    return rc;
}

/* Why the node refused a block: EMCY 0x5530's detail, the newest entry of its error history. */
static void say_refused(const can_node *n, const char *path)
{
    const unsigned why = (unsigned)(n->node.emcy.history[0] >> 16);
    const char *text = why == LSVD_NODE_STORE_BAD_SIZE       ? "not a block of stored parameters"
                       : why == LSVD_NODE_STORE_BAD_CHECKSUM ? "its checksum does not match"
                       : why == LSVD_NODE_STORE_BAD_LAYOUT   ? "another firmware's layout"
                                                             : NULL;
    if (text != NULL) {
        fprintf(stderr, "lsvd-sim: --nvm %s refused (%s): the defaults are in force\n", path, text);
    } else {
        fprintf(stderr,
                "lsvd-sim: --nvm %s refused (a value of 0x%04X): the defaults are in force\n", path,
                why);
    }
}

void can_node_restore(can_node *n, const char *path)
{
    uint8_t block[LSVD_NODE_STORE_BYTES + 1u];
    size_t len = 0;
    int rc;
    n->nvm_path = path;
    n->restored = "none";
    rc = nvm_read(path, block, sizeof block, &len);
    if (rc == 0) {
        return; /* nothing stored yet: the defaults */
    }
    if (rc < 0) {
        fprintf(stderr, "lsvd-sim: --nvm %s: %s\n", path, strerror(errno));
        len = 0; /* refused as any block that cannot be read */
    }
    if (lsvd_node_restore_block(&n->node, block, len) == LSVD_OK) {
        n->restored = "restored";
    } else {
        n->restored = "refused";
        say_refused(n, path);
    }
    flush(n);
}

/* The node's timers now; returns the time until the next, at most cap_us. */
static uint32_t process(can_node *n, uint32_t cap_us)
{
    uint32_t next_us = cap_us;
    (void)lsvd_node_process(&n->node, now_us(), &next_us);
    flush(n);
    return next_us;
}

void can_node_idle(can_node *n, int timeout_ms)
{
    const uint32_t cap_us = timeout_ms > 0 ? (uint32_t)timeout_ms * 1000u : 0u;
    const uint32_t next_us = process(n, cap_us);
    /* poll's milliseconds, rounded up: the wait never ends before the node's event is due */
    bus_poll(n->bus, (int)((next_us + 999u) / 1000u));
    (void)process(n, 0u);
}

void can_node_before_call(void *ctx, lsvd_controller *ctrl, uint32_t cycle)
{
    can_node *n = (can_node *)ctx;
    struct can_frame f;
    int handled = 0;
    (void)ctrl;
    lsvd_node_cycle_begin(&n->node, cycle);
    /* realtime and fast modes: what arrived, up to the budget. Sync mode: sync_wait has handled
     * the frames up to this cycle's SYNC; what follows belongs to the next cycle. */
    if (!n->sync_mode) {
        bus_poll(n->bus, 0);
        while (handled < NODE_FRAMES_PER_CYCLE && bus_next(n->bus, &f)) {
            (void)receive(n, &f);
            handled += 1;
        }
    }
    (void)process(n, 0u);
}

void can_node_after_call(void *ctx, const lsvd_controller *ctrl, const real_t next[6], int code,
                         double exec_us)
{
    can_node *n = (can_node *)ctx;
    const double ns = exec_us * 1e3;
    const uint32_t exec_ns = ns <= 0.0 ? 0u : (ns >= 4.0e9 ? 4000000000u : (uint32_t)ns);
    (void)ctrl;
    if (code == SIM_STATUS_OVERRUN) {
        lsvd_node_overrun(&n->node, next, exec_ns);
    } else {
        lsvd_node_cycle_end(&n->node, next, code, exec_ns);
    }
    (void)process(n, 0u);
    bus_poll(n->bus, 0); /* push the frames out now */
}

int can_node_sync_wait(void *ctx)
{
    can_node *n = (can_node *)ctx;
    struct can_frame f;
    const double start = monotonic_seconds();
    for (;;) {
        int handled = 0;
        int wait_ms = NODE_WAIT_MAX_MS;
        while (handled < NODE_FRAMES_PER_CYCLE && bus_next(n->bus, &f)) {
            handled += 1;
            if (receive(n, &f)) {
                flush(n);
                return 1; /* frames after this SYNC belong to the next cycle */
            }
        }
        flush(n); /* SDO answers while waiting */
        if (n->stop != NULL && *n->stop) {
            return 0;
        }
        if (n->sync_timeout_s > 0.0) {
            const double left = n->sync_timeout_s - (monotonic_seconds() - start);
            if (left < 0.0) {
                return 0;
            }
            wait_ms = left * 1e3 < wait_ms ? (int)(left * 1e3) + 1 : wait_ms;
        }
        /* until a frame arrives or the node's next event is due (can_node_idle) */
        can_node_idle(n, n->bus->count > 0 ? 0 : wait_ms);
    }
}

void can_node_stall(void *ctx, uint64_t periods)
{
    can_node *n = (can_node *)ctx;
    lsvd_node_stall(&n->node, periods);
    flush(n);
    bus_poll(n->bus, 0);
}
