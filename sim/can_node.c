/* can_node.c: see can_node.h. */
#include "can_node.h"

#include <string.h>

#include "cycles.h"
#include "scheduler.h"

static const char *const reject_names[LSVD_REJECT_COUNT] = {
    "none",           "wrong_length",       "not_operational", "stale_counter",
    "duplicate_counter", "incomplete_target", "invalid_quaternion", "invalid_target",
    "unreachable",    "jump",               "nmt_other_node",  "unknown_identifier",
    "not_classic",    "identifier_conflict", "feedforward",    "turn"};

const char *can_node_reject_name(unsigned reason)
{
    return reason < LSVD_REJECT_COUNT ? reject_names[reason] : "?";
}

static void send_kind(can_node *n, lsvd_msg_kind kind, const real_t *values);
static void send_emcy(can_node *n, uint16_t code, int fault, uint16_t detail);

static bool target_reason(unsigned reason)
{
    return (reason >= LSVD_REJECT_STALE && reason <= LSVD_REJECT_JUMP) ||
           reason == LSVD_REJECT_FEEDFORWARD || reason == LSVD_REJECT_TURN;
}

static void reject(can_node *n, unsigned reason)
{
    n->rejected[reason] += 1;
    n->last_reject = (uint8_t)reason;
    /* an operator must know about a rejected target or a second transmitter of our identifiers;
     * once a second per reason at most */
    if ((target_reason(reason) || reason == LSVD_REJECT_ID_CONFLICT) &&
        n->cycle >= n->emcy_quiet_until[reason]) {
        if (reason == LSVD_REJECT_ID_CONFLICT) {
            send_emcy(n, LSVD_EMCY_ID_COLLISION, 0, (uint16_t)reason);
        } else {
            send_emcy(n, LSVD_EMCY_INVALID_TARGET, LSVD_CTRL_ERR_INVALID_TARGET, (uint16_t)reason);
        }
        n->emcy_quiet_until[reason] = n->cycle + 140u;
    }
}

size_t can_node_transmit_ids(uint8_t node, uint32_t *ids, size_t cap)
{
    static const lsvd_msg_kind kinds[] = {LSVD_MSG_EMCY,   LSVD_MSG_HEARTBEAT, LSVD_MSG_JOINT1,
                                          LSVD_MSG_JOINT2, LSVD_MSG_JOINT3,    LSVD_MSG_STATUS};
    const real_t zeros[LSVD_CODEC_MAX_SIGNALS] = {LSVD_R(0.0)};
    size_t k;
    size_t n = 0;
    for (k = 0; k < sizeof kinds / sizeof kinds[0] && n < cap; ++k) {
        lsvd_can_frame f;
        if (lsvd_codec_pack(kinds[k], node, zeros, &f) == 0) {
            ids[n++] = f.id;
        }
    }
    return n;
}

static void send_kind(can_node *n, lsvd_msg_kind kind, const real_t *values)
{
    lsvd_can_frame f;
    struct can_frame out;
    if (lsvd_codec_pack(kind, n->node, values, &f) == 0) {
        bus_from_codec(&f, &out);
        bus_send(n->bus, &out);
    }
}

static void send_heartbeat(can_node *n)
{
    const real_t state = (real_t)n->nmt_state;
    send_kind(n, LSVD_MSG_HEARTBEAT, &state);
}

static void send_emcy(can_node *n, uint16_t code, int fault, uint16_t detail)
{
    /* error register: bit 0 generic, bit 4 communication, bit 7 manufacturer specific */
    const uint8_t reg = code == LSVD_EMCY_RESET ? 0u
                        : (code & 0xF000u) == 0x8000u ? 0x11u
                        : code >= 0xFF00u             ? 0x81u
                                                      : 0x01u;
    const real_t v[5] = {(real_t)code, (real_t)reg, (real_t)fault, (real_t)(n->cycle & 0xFFFFu),
                         (real_t)detail};
    send_kind(n, LSVD_MSG_EMCY, v);
    n->emcy_sent += 1;
}

void can_node_init(can_node *n, sim_bus *bus, lsvd_controller *ctrl, uint8_t node,
                   double heartbeat_ms)
{
    memset(n, 0, sizeof *n);
    n->bus = bus;
    n->ctrl = ctrl;
    n->node = node;
    n->heartbeat_s = heartbeat_ms * 1e-3;
    lsvd_target_assembler_init(&n->assembler);
    /* boot-up, then pre-operational until the host starts us (CiA 301) */
    n->nmt_state = LSVD_NMT_STATE_BOOTUP;
    send_heartbeat(n);
    n->nmt_state = LSVD_NMT_STATE_PREOPERATIONAL;
    n->next_heartbeat = monotonic_seconds();
}

static void heartbeat_tick(can_node *n)
{
    const double now = monotonic_seconds();
    if (n->heartbeat_s > 0.0 && now >= n->next_heartbeat) {
        send_heartbeat(n);
        n->next_heartbeat = now + n->heartbeat_s;
    }
}

static void handle_nmt(can_node *n, const real_t *v)
{
    const unsigned cs = (unsigned)v[0];
    const unsigned target = (unsigned)v[1];
    if (target != 0u && target != n->node) {
        reject(n, LSVD_REJECT_OTHER_NODE);
        return;
    }
    n->nmt_commands += 1;
    n->have_counter = false; /* whatever the command: the next target starts a new stream */
    switch (cs) {
    case LSVD_NMT_START:
        n->nmt_state = LSVD_NMT_STATE_OPERATIONAL;
        break;
    case LSVD_NMT_STOP:
        n->nmt_state = LSVD_NMT_STATE_STOPPED;
        break;
    case LSVD_NMT_PREOPERATIONAL:
        n->nmt_state = LSVD_NMT_STATE_PREOPERATIONAL;
        break;
    case LSVD_NMT_RESET_NODE:
        lsvd_target_assembler_init(&n->assembler);
        n->target_seen = false;
        n->have_counter = false;
        n->last_fault = 0;
        n->nmt_state = LSVD_NMT_STATE_BOOTUP;
        send_heartbeat(n);
        n->nmt_state = LSVD_NMT_STATE_PREOPERATIONAL;
        break;
    default:
        break;
    }
    send_heartbeat(n); /* tell the host at once */
}

/* One received frame; returns true when it was a SYNC. */
static bool handle_frame(can_node *n, const struct can_frame *in)
{
    lsvd_can_frame f;
    real_t v[LSVD_CODEC_MAX_SIGNALS];
    lsvd_msg_kind kind;
    bus_to_codec(in, &f);
    if (in->can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) {
        n->unknown_frames += 1;
        reject(n, LSVD_REJECT_NOT_CLASSIC);
        return false;
    }
    kind = lsvd_codec_classify(n->node, &f);
    switch (kind) {
    case LSVD_MSG_SYNC:
        if (f.len != 0u) {
            n->bad_length += 1;
            reject(n, LSVD_REJECT_LENGTH);
            return false;
        }
        n->syncs += 1;
        return true;
    case LSVD_MSG_NMT:
        if (lsvd_codec_unpack(kind, &f, v) == 0) {
            handle_nmt(n, v);
        } else {
            n->bad_length += 1;
            reject(n, LSVD_REJECT_LENGTH);
        }
        return false;
    case LSVD_MSG_TARGET1:
    case LSVD_MSG_TARGET2:
    case LSVD_MSG_TARGET3:
    case LSVD_MSG_TARGET4: {
        lsvd_target t;
        int rc;
        uint32_t dropped;
        if (n->nmt_state != LSVD_NMT_STATE_OPERATIONAL) {
            reject(n, LSVD_REJECT_NOT_OPERATIONAL); /* PDOs only when operational (CiA 301) */
            return false;
        }
        if (lsvd_codec_unpack(kind, &f, v) != 0) {
            n->bad_length += 1;
            reject(n, LSVD_REJECT_LENGTH);
            return false;
        }
        dropped = n->assembler.dropped;
        rc = lsvd_target_assembler_feed(&n->assembler, kind, v, &t);
        if (n->assembler.dropped != dropped) {
            reject(n, LSVD_REJECT_INCOMPLETE);
        }
        if (rc < 0) {
            n->invalid_targets += 1;
            reject(n, LSVD_REJECT_QUATERNION);
        } else if (rc == 1) {
            const uint8_t counter = (uint8_t)v[0];
            const uint8_t ahead = (uint8_t)(counter - n->last_counter);
            const bool new_stream =
                !n->have_counter || n->counter_age >= n->ctrl->config.target_timeout_cycles;
            int set;
            if (!new_stream && ahead == 0u) {
                reject(n, LSVD_REJECT_DUPLICATE);
                return false;
            }
            if (!new_stream && ahead >= 128u) {
                reject(n, LSVD_REJECT_STALE);
                return false;
            }
            /* in sequence: the stream advances, whatever the controller makes of the target */
            n->streams += new_stream ? 1u : 0u;
            n->have_counter = true;
            n->last_counter = counter;
            n->counter_age = 0u;
            n->targets_this_cycle += 1u;
            if (n->targets_this_cycle > n->targets_per_cycle_max) {
                n->targets_per_cycle_max = n->targets_this_cycle;
            }
            set = lsvd_controller_set_target(n->ctrl, &t);
            if (set == 0) {
                n->targets += 1;
                n->target_seen = true;
            } else {
                n->invalid_targets += 1;
                reject(n, set == LSVD_CTRL_ERR_TARGET_UNREACHABLE    ? LSVD_REJECT_UNREACHABLE
                          : set == LSVD_CTRL_ERR_TARGET_JUMP        ? LSVD_REJECT_JUMP
                          : set == LSVD_CTRL_ERR_TARGET_FEEDFORWARD ? LSVD_REJECT_FEEDFORWARD
                          : set == LSVD_CTRL_ERR_TARGET_TURN        ? LSVD_REJECT_TURN
                                                                    : LSVD_REJECT_INVALID);
            }
        }
        return false;
    }
    case LSVD_MSG_EMCY:
    case LSVD_MSG_HEARTBEAT:
    case LSVD_MSG_JOINT1:
    case LSVD_MSG_JOINT2:
    case LSVD_MSG_JOINT3:
    case LSVD_MSG_STATUS:
        /* our own transmit identifiers, sent by someone else */
        reject(n, LSVD_REJECT_ID_CONFLICT);
        return false;
    default:
        /* not ours: another node's traffic */
        n->unknown_frames += 1;
        reject(n, LSVD_REJECT_UNKNOWN_ID);
        return false;
    }
}

void can_node_idle(can_node *n, int timeout_ms)
{
    bus_poll(n->bus, timeout_ms);
    heartbeat_tick(n);
}

void can_node_before_call(void *ctx, lsvd_controller *ctrl, uint32_t cycle)
{
    can_node *n = (can_node *)ctx;
    struct can_frame f;
    int handled = 0;
    (void)ctrl;
    /* the stream ages with every cycle since the last (a stall included) */
    if (n->have_counter) {
        const uint32_t passed = cycle - n->cycle;
        n->counter_age = n->counter_age > UINT32_MAX - passed ? UINT32_MAX : n->counter_age + passed;
    }
    n->cycle = cycle;
    n->targets_this_cycle = 0u;
    /* realtime and fast modes: what arrived, up to the budget. Sync mode: sync_wait has handled
     * the frames up to this cycle's SYNC; what follows belongs to the next cycle. */
    if (!n->sync_mode) {
        bus_poll(n->bus, 0);
        while (handled < NODE_FRAMES_PER_CYCLE && bus_next(n->bus, &f)) {
            (void)handle_frame(n, &f);
            handled += 1;
        }
    }
    heartbeat_tick(n);
}

void can_node_stall(void *ctx, uint64_t periods)
{
    can_node *n = (can_node *)ctx;
    n->stalls += 1;
    send_emcy(n, LSVD_EMCY_STALL, 0, (uint16_t)(periods > 65535u ? 65535u : periods));
    bus_poll(n->bus, 0);
}

int can_node_sync_wait(void *ctx)
{
    can_node *n = (can_node *)ctx;
    struct can_frame f;
    const double start = monotonic_seconds();
    for (;;) {
        int handled = 0;
        while (handled < NODE_FRAMES_PER_CYCLE && bus_next(n->bus, &f)) {
            handled += 1;
            if (handle_frame(n, &f)) {
                return 1; /* frames after this SYNC belong to the next cycle */
            }
        }
        if (n->stop != NULL && *n->stop) {
            return 0;
        }
        if (n->sync_timeout_s > 0.0 && monotonic_seconds() - start > n->sync_timeout_s) {
            return 0;
        }
        can_node_idle(n, n->bus->count > 0 ? 0 : 5);
    }
}

static uint8_t state_of(const can_node *n, int code)
{
    if (code == SIM_STATUS_OVERRUN) {
        return LSVD_STATE_ABORTED;
    }
    if (n->nmt_state != LSVD_NMT_STATE_OPERATIONAL) {
        return LSVD_STATE_STOPPED;
    }
    if (!n->target_seen && n->ctrl->config.source == LSVD_TARGET_STREAM) {
        return LSVD_STATE_WAITING;
    }
    return code == LSVD_CTRL_OK ? LSVD_STATE_TRACKING : LSVD_STATE_HOLDING;
}

void can_node_after_call(void *ctx, const lsvd_controller *ctrl, const real_t next[6], int code,
                         double exec_us)
{
    can_node *n = (can_node *)ctx;
    const real_t counter = (real_t)(n->cycle & 0xFFu);
    if (code == SIM_STATUS_OVERRUN) {
        send_emcy(n, LSVD_EMCY_DEADLINE, 0, (uint16_t)(exec_us > 65535.0 ? 65535.0 : exec_us));
    } else if (code != n->last_fault) {
        const bool report = code != LSVD_CTRL_ERR_TARGET_TIMEOUT || n->target_seen;
        if (code == LSVD_CTRL_OK && n->last_fault != 0) {
            send_emcy(n, LSVD_EMCY_RESET, 0, 0u);
            n->last_fault = 0;
        } else if (code != LSVD_CTRL_OK && report) {
            send_emcy(n, lsvd_codec_emcy_for_fault(code), code, 0u);
            n->last_fault = code;
        }
    }
    if (n->nmt_state == LSVD_NMT_STATE_OPERATIONAL) {
        const real_t j1[3] = {counter, next[0], next[1]};
        const real_t j2[3] = {counter, next[2], next[3]};
        const real_t j3[3] = {counter, next[4], next[5]};
        const double e = exec_us < 0.0 ? 0.0 : (exec_us > 8191.875 ? 8191.875 : exec_us);
        const real_t status[8] = {counter,
                                  (real_t)(n->cycle & 0xFFFFu),
                                  (real_t)e,
                                  (real_t)(code < 0 ? 0 : code),
                                  (real_t)(ctrl->status.regions & 7),
                                  (real_t)n->last_reject,
                                  (real_t)state_of(n, code),
                                  (real_t)(ctrl->status.limited & 15u)};
        n->last_reject = 0u;
        send_kind(n, LSVD_MSG_JOINT1, j1);
        send_kind(n, LSVD_MSG_JOINT2, j2);
        send_kind(n, LSVD_MSG_JOINT3, j3);
        send_kind(n, LSVD_MSG_STATUS, status);
    }
    if (code == SIM_STATUS_OVERRUN) {
        n->nmt_state = LSVD_NMT_STATE_STOPPED;
        send_heartbeat(n);
    }
    bus_poll(n->bus, 0); /* push the frames out now */
    heartbeat_tick(n);
}
