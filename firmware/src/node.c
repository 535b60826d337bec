/* node.c: the controller's CANopen node. See lsvd/node.h. */
#include "lsvd/node.h"

#include <stddef.h>
#include <string.h>

#include "node_internal.h"

static const char *const reject_names[LSVD_REJECT_COUNT] = {"none",
                                                            "wrong_length",
                                                            "not_operational",
                                                            "stale_counter",
                                                            "duplicate_counter",
                                                            "incomplete_target",
                                                            "invalid_quaternion",
                                                            "invalid_target",
                                                            "unreachable",
                                                            "jump",
                                                            "nmt_other_node",
                                                            "unknown_identifier",
                                                            "not_classic",
                                                            "identifier_conflict",
                                                            "feedforward",
                                                            "turn"};

const char *lsvd_node_reject_name(unsigned reason)
{
    return reason < LSVD_REJECT_COUNT ? reject_names[reason] : "?";
}

void lsvd_node_identity_init(lsvd_node_identity *id)
{
    if (id == NULL) {
        return;
    }
    memset(id, 0, sizeof *id);
    id->device_name = "lsvd controller";
    id->hardware_version = "";
    id->software_version = "lsvd 0.1.0";
    id->product_code = 0x4C535644u; /* 'LSVD' */
    id->revision = 0x00010000u;
    id->heartbeat_ms = 100u;
}

/* Append *f to a ring of cap frames that begins at head; false (nothing done) when it is full. */
static bool ring_push(lsvd_can_frame *ring, uint8_t cap, uint8_t head, uint8_t *count,
                      const lsvd_can_frame *f)
{
    if (*count == cap) {
        return false;
    }
    ring[(head + *count) % cap] = *f;
    *count = (uint8_t)(*count + 1u);
    return true;
}

/* Take the oldest frame of a ring into *f; false when it is empty. */
static bool ring_pop(const lsvd_can_frame *ring, uint8_t cap, uint8_t *head, uint8_t *count,
                     lsvd_can_frame *f)
{
    if (*count == 0u) {
        return false;
    }
    *f = ring[*head];
    *head = (uint8_t)((*head + 1u) % cap);
    *count = (uint8_t)(*count - 1u);
    return true;
}

void lsvd_node_send(lsvd_node *n, const lsvd_can_frame *f)
{
    if (!ring_push(n->out, LSVD_NODE_OUT_QUEUE, n->out_head, &n->out_count, f)) {
        n->out_dropped += 1u;
    }
}

void lsvd_node_send_sdo(lsvd_node *n, const lsvd_can_frame *f)
{
    if (!ring_push(n->sdo_out, LSVD_NODE_SDO_QUEUE, n->sdo_head, &n->sdo_count, f)) {
        n->sdo_dropped += 1u;
    }
}

bool lsvd_node_pop(lsvd_node *n, lsvd_can_frame *f)
{
    if (n == NULL || f == NULL) {
        return false;
    }
    /* the node's own traffic first: SDO answers never delay a heartbeat, an EMCY or a PDO */
    return ring_pop(n->out, LSVD_NODE_OUT_QUEUE, &n->out_head, &n->out_count, f) ||
           ring_pop(n->sdo_out, LSVD_NODE_SDO_QUEUE, &n->sdo_head, &n->sdo_count, f);
}

static void send_kind(lsvd_node *n, lsvd_msg_kind kind, const real_t *values)
{
    lsvd_can_frame f;
    if (lsvd_codec_pack(kind, n->node_id, values, &f) == 0) { /* a value off the wire: not sent */
        lsvd_node_send(n, &f);
        if (kind >= LSVD_MSG_JOINT1) { /* the TPDOs, the last kinds */
            n->last_tpdo[kind - LSVD_MSG_JOINT1] = f;
        }
    }
}

static void send_heartbeat(lsvd_node *n)
{
    const real_t state = (real_t)n->nmt_state;
    send_kind(n, LSVD_MSG_HEARTBEAT, &state);
}

void lsvd_node_heartbeat_changed(lsvd_node *n)
{
    n->next_heartbeat_us = n->now_us + 1000u * (uint64_t)n->heartbeat_ms;
}

/* The EMCY code that reports a controller fault (LSVD_EMCY_ERROR_RESET for LSVD_CTRL_OK). */
/* the EMCY error code of each controller fault, indexed by the fault (controller.h) */
static const uint16_t emcy_of_fault[LSVD_CTRL_FAULT_COUNT] = {
    [LSVD_CTRL_OK] = LSVD_EMCY_ERROR_RESET,
    [LSVD_CTRL_ERR_NOT_CONFIGURED] = LSVD_EMCY_INVALID_INPUT,
    [LSVD_CTRL_ERR_INVALID_INPUT] = LSVD_EMCY_INVALID_INPUT,
    [LSVD_CTRL_ERR_JOINT_LIMIT] = LSVD_EMCY_JOINT_LIMIT,
    [LSVD_CTRL_ERR_TARGET_TIMEOUT] = LSVD_EMCY_TARGET_TIMEOUT,
    [LSVD_CTRL_ERR_SOLVER] = LSVD_EMCY_SOLVER_REFUSED,
    [LSVD_CTRL_ERR_NUMERIC] = LSVD_EMCY_NUMERIC_FAULT,
    [LSVD_CTRL_ERR_INVALID_TARGET] = LSVD_EMCY_INVALID_TARGET,
    [LSVD_CTRL_ERR_TARGET_UNREACHABLE] = LSVD_EMCY_INVALID_TARGET,
    [LSVD_CTRL_ERR_TARGET_JUMP] = LSVD_EMCY_INVALID_TARGET,
    [LSVD_CTRL_ERR_TARGET_FEEDFORWARD] = LSVD_EMCY_INVALID_TARGET,
    [LSVD_CTRL_ERR_TARGET_TURN] = LSVD_EMCY_INVALID_TARGET,
};

static uint16_t emcy_for_fault(int fault)
{
    return fault >= 0 && fault < LSVD_CTRL_FAULT_COUNT ? emcy_of_fault[fault]
                                                       : LSVD_EMCY_INVALID_INPUT;
}

static void send_emcy(lsvd_node *n, uint16_t code, int fault, uint16_t detail)
{
    /* error register: bit 0 generic, bit 4 communication, bit 7 manufacturer specific */
    const uint8_t reg = code == LSVD_EMCY_ERROR_RESET ? 0u
                        : (code & 0xF000u) == 0x8000u ? 0x11u
                        : code >= 0xFF00u             ? 0x81u
                                                      : 0x01u;
    const real_t v[5] = {(real_t)code, (real_t)reg, (real_t)fault, (real_t)(n->cycle & 0xFFFFu),
                         (real_t)detail};
    send_kind(n, LSVD_MSG_EMCY, v);
    n->emcy_sent += 1u;
    n->error_register = reg;
    if (code != LSVD_EMCY_ERROR_RESET) {
        /* 0x1003: newest first, the code in the low 16 bits, the detail in the high ones */
        memmove(&n->error_history[1], &n->error_history[0],
                (LSVD_NODE_ERROR_HISTORY - 1u) * sizeof n->error_history[0]);
        n->error_history[0] = (uint32_t)code | (uint32_t)detail << 16;
        n->error_count = (uint8_t)(n->error_count < LSVD_NODE_ERROR_HISTORY ? n->error_count + 1u
                                                                            : n->error_count);
    }
}

static bool target_reason(unsigned reason)
{
    return (reason >= LSVD_REJECT_STALE_COUNTER && reason <= LSVD_REJECT_JUMP) ||
           reason == LSVD_REJECT_FEEDFORWARD || reason == LSVD_REJECT_TURN;
}

static void reject(lsvd_node *n, unsigned reason)
{
    n->rejected[reason] += 1u;
    n->last_reject = (uint8_t)reason;
    /* an operator must know about a refused target or a second transmitter of our identifiers;
     * once a second (140 cycles) per reason at most */
    if ((target_reason(reason) || reason == LSVD_REJECT_IDENTIFIER_CONFLICT) &&
        n->cycle >= n->emcy_quiet_until[reason]) {
        if (reason == LSVD_REJECT_IDENTIFIER_CONFLICT) {
            send_emcy(n, LSVD_EMCY_IDENTIFIER_COLLISION, 0, (uint16_t)reason);
        } else {
            send_emcy(n, LSVD_EMCY_INVALID_TARGET, LSVD_CTRL_ERR_INVALID_TARGET, (uint16_t)reason);
        }
        n->emcy_quiet_until[reason] = n->cycle + 140u;
    }
}

size_t lsvd_node_transmit_ids(uint8_t node_id, uint32_t *ids, size_t cap)
{
    static const lsvd_msg_kind kinds[] = {LSVD_MSG_EMCY,   LSVD_MSG_HEARTBEAT, LSVD_MSG_JOINT1,
                                          LSVD_MSG_JOINT2, LSVD_MSG_JOINT3,    LSVD_MSG_STATUS};
    const real_t zeros[LSVD_CODEC_MAX_SIGNALS] = {LSVD_R(0.0)};
    size_t k;
    size_t n = 0u;
    if (ids == NULL) {
        return 0u;
    }
    for (k = 0u; k < sizeof kinds / sizeof kinds[0] && n < cap; ++k) {
        lsvd_can_frame f;
        (void)lsvd_codec_pack(kinds[k], node_id, zeros, &f); /* zeros fit every message */
        ids[n++] = f.id;
    }
    if (n < cap) {
        ids[n++] = 0x580u + node_id; /* SDO responses */
    }
    return n;
}

/* Boot-up (CiA 301): the boot-up heartbeat, pre-operational, the next heartbeat a period on. */
static void boot(lsvd_node *n)
{
    lsvd_target_assembler_init(&n->assembler);
    n->target_seen = false;
    n->have_counter = false;
    n->last_fault = 0;
    n->sdo.state = 0u;
    n->heartbeat_ms = n->identity.heartbeat_ms;
    n->sync_overflow = 0u;
    n->nmt_state = LSVD_NMT_STATE_BOOT_UP;
    send_heartbeat(n);
    n->nmt_state = LSVD_NMT_STATE_PRE_OPERATIONAL;
    lsvd_node_heartbeat_changed(n);
}

int lsvd_node_init(lsvd_node *n, lsvd_controller *ctrl, uint8_t node_id,
                   const lsvd_node_identity *identity, uint64_t now_us)
{
    if (n == NULL || ctrl == NULL || node_id < 1u || node_id > 127u) {
        return LSVD_ERR_ARGUMENT;
    }
    memset(n, 0, sizeof *n);
    n->ctrl = ctrl;
    n->defaults = ctrl->config;
    if (identity != NULL) {
        n->identity = *identity;
    } else {
        lsvd_node_identity_init(&n->identity);
    }
    n->node_id = node_id;
    n->now_us = now_us;
    boot(n);
    return 0;
}

static void handle_nmt(lsvd_node *n, const real_t *v)
{
    const unsigned cs = (unsigned)v[0];
    const unsigned target = (unsigned)v[1];
    if (target != 0u && target != n->node_id) {
        reject(n, LSVD_REJECT_NMT_OTHER_NODE);
        return;
    }
    n->nmt_commands += 1u;
    n->have_counter = false; /* whatever the command: the next target starts a new stream */
    switch (cs) {
    case LSVD_NMT_START:
        n->nmt_state = LSVD_NMT_STATE_OPERATIONAL;
        break;
    case LSVD_NMT_STOP:
        n->nmt_state = LSVD_NMT_STATE_STOPPED;
        lsvd_controller_stop(n->ctrl); /* decelerate, then hold: no setting changes in motion */
        break;
    case LSVD_NMT_PRE_OPERATIONAL:
        n->nmt_state = LSVD_NMT_STATE_PRE_OPERATIONAL;
        lsvd_controller_stop(n->ctrl);
        break;
    case LSVD_NMT_RESET_NODE:
        /* the application too: the controller's settings of power-on, no error history */
        (void)lsvd_controller_init(n->ctrl, &n->defaults);
        n->error_count = 0u;
        n->error_register = 0u;
        n->nmt_state = LSVD_NMT_STATE_BOOT_UP;
        n->boot_at_us = n->now_us + LSVD_NODE_RESET_US;
        return;
    case LSVD_NMT_RESET_COMMUNICATION:
        n->nmt_state = LSVD_NMT_STATE_BOOT_UP;
        n->boot_at_us = n->now_us + LSVD_NODE_RESET_US;
        return;
    default:
        return;
    }
    send_heartbeat(n); /* tell the master at once */
}

static void handle_target(lsvd_node *n, lsvd_msg_kind kind, const lsvd_can_frame *f)
{
    real_t v[LSVD_CODEC_MAX_SIGNALS];
    lsvd_target t;
    int rc;
    uint32_t dropped;
    if (n->nmt_state != LSVD_NMT_STATE_OPERATIONAL) {
        reject(n, LSVD_REJECT_NOT_OPERATIONAL); /* PDOs only when operational (CiA 301) */
        return;
    }
    if (lsvd_codec_unpack(kind, f, v) != 0) {
        n->bad_length += 1u;
        reject(n, LSVD_REJECT_WRONG_LENGTH);
        return;
    }
    dropped = n->assembler.dropped;
    if (n->assembler.parts == 0u || (uint8_t)v[0] != n->assembler.counter) {
        memset(n->pending_rpdo, 0, sizeof n->pending_rpdo);
    }
    n->pending_rpdo[kind - LSVD_MSG_TARGET1] = *f;
    rc = lsvd_target_assembler_feed(&n->assembler, kind, v, &t);
    if (n->assembler.dropped != dropped) {
        reject(n, LSVD_REJECT_INCOMPLETE_TARGET);
    }
    if (rc < 0) {
        n->invalid_targets += 1u;
        reject(n, LSVD_REJECT_INVALID_QUATERNION);
    } else if (rc == 1) {
        const uint8_t counter = (uint8_t)v[0];
        const uint8_t ahead = (uint8_t)(counter - n->last_counter);
        const bool new_stream =
            !n->have_counter || n->counter_age >= n->ctrl->config.target_timeout_cycles;
        int set;
        memcpy(n->last_rpdo, n->pending_rpdo, sizeof n->last_rpdo);
        if (!new_stream && ahead == 0u) {
            reject(n, LSVD_REJECT_DUPLICATE_COUNTER);
            return;
        }
        if (!new_stream && ahead >= 128u) {
            reject(n, LSVD_REJECT_STALE_COUNTER);
            return;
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
            n->targets += 1u;
            n->target_seen = true;
        } else {
            n->invalid_targets += 1u;
            reject(n, set == LSVD_CTRL_ERR_TARGET_UNREACHABLE   ? LSVD_REJECT_UNREACHABLE
                      : set == LSVD_CTRL_ERR_TARGET_JUMP        ? LSVD_REJECT_JUMP
                      : set == LSVD_CTRL_ERR_TARGET_FEEDFORWARD ? LSVD_REJECT_FEEDFORWARD
                      : set == LSVD_CTRL_ERR_TARGET_TURN        ? LSVD_REJECT_TURN
                                                                : LSVD_REJECT_INVALID_TARGET);
        }
    }
}

int lsvd_node_receive(lsvd_node *n, const lsvd_can_frame *f, uint32_t flags, uint64_t now_us)
{
    real_t v[LSVD_CODEC_MAX_SIGNALS];
    lsvd_msg_kind kind;
    if (n == NULL || f == NULL) {
        return 0;
    }
    n->now_us = now_us;
    if (n->boot_at_us != 0u) {
        reject(n, LSVD_REJECT_NOT_OPERATIONAL); /* resetting: off the bus */
        return 0;
    }
    if (flags != 0u || f->len > 8u) {
        n->unknown_frames += 1u;
        reject(n, LSVD_REJECT_NOT_CLASSIC);
        return 0;
    }
    if (f->id == 0x600u + n->node_id) {
        if (f->len != 8u) {
            n->bad_length += 1u;
            reject(n, LSVD_REJECT_WRONG_LENGTH);
        } else if (n->nmt_state == LSVD_NMT_STATE_STOPPED) {
            reject(n, LSVD_REJECT_NOT_OPERATIONAL); /* no SDO when stopped (CiA 301) */
        } else {
            lsvd_sdo_request(n, f);
        }
        return 0;
    }
    if (f->id == 0x580u + n->node_id) {
        reject(n, LSVD_REJECT_IDENTIFIER_CONFLICT); /* our SDO responses, sent by someone else */
        return 0;
    }
    kind = lsvd_codec_classify(n->node_id, f);
    switch (kind) {
    case LSVD_MSG_SYNC:
        /* CiA 301: no data, or one byte, the counter (with 0x1019) */
        if (f->len > 1u) {
            n->bad_length += 1u;
            reject(n, LSVD_REJECT_WRONG_LENGTH);
            return 0;
        }
        n->sync_counter = f->len == 1u ? f->data[0] : 0u;
        n->syncs += 1u;
        return LSVD_NODE_SYNC;
    case LSVD_MSG_NMT:
        if (lsvd_codec_unpack(kind, f, v) == 0) {
            handle_nmt(n, v);
        } else {
            n->bad_length += 1u;
            reject(n, LSVD_REJECT_WRONG_LENGTH);
        }
        return 0;
    case LSVD_MSG_TARGET1:
    case LSVD_MSG_TARGET2:
    case LSVD_MSG_TARGET3:
    case LSVD_MSG_TARGET4:
        handle_target(n, kind, f);
        return 0;
    case LSVD_MSG_EMCY:
    case LSVD_MSG_HEARTBEAT:
    case LSVD_MSG_JOINT1:
    case LSVD_MSG_JOINT2:
    case LSVD_MSG_JOINT3:
    case LSVD_MSG_STATUS:
        reject(
            n,
            LSVD_REJECT_IDENTIFIER_CONFLICT); /* our own transmit identifiers, sent by someone else */
        return 0;
    default:
        n->unknown_frames += 1u; /* not ours: another node's traffic */
        reject(n, LSVD_REJECT_UNKNOWN_IDENTIFIER);
        return 0;
    }
}

void lsvd_node_cycle_begin(lsvd_node *n, uint32_t cycle)
{
    if (n == NULL) {
        return;
    }
    /* the stream ages with every cycle since the last (a stall included) */
    if (n->have_counter) {
        const uint32_t passed = cycle - n->cycle;
        n->counter_age =
            n->counter_age > UINT32_MAX - passed ? UINT32_MAX : n->counter_age + passed;
    }
    n->cycle = cycle;
    n->targets_this_cycle = 0u;
}

uint8_t lsvd_node_status_state(const lsvd_node *n, int code)
{
    if (n->nmt_state != LSVD_NMT_STATE_OPERATIONAL) {
        return LSVD_STATE_STOPPED;
    }
    if (!n->target_seen && n->ctrl->config.source == LSVD_TARGET_STREAM) {
        return LSVD_STATE_WAITING;
    }
    return code == LSVD_CTRL_OK ? LSVD_STATE_TRACKING : LSVD_STATE_HOLDING;
}

static void note_exec(lsvd_node *n, uint32_t exec_ns)
{
    n->exec_ns_last = exec_ns;
    n->exec_ns_max = exec_ns > n->exec_ns_max ? exec_ns : n->exec_ns_max;
}

/* The joint command (TPDO1-3) and Status (TPDO4) of this cycle. */
static void send_cycle(lsvd_node *n, const real_t q[6], int code, uint32_t exec_ns, uint8_t state)
{
    const real_t counter = (real_t)(n->cycle & 0xFFu);
    const real_t j1[3] = {counter, q[0], q[1]};
    const real_t j2[3] = {counter, q[2], q[3]};
    const real_t j3[3] = {counter, q[4], q[5]};
    const uint32_t eighths = exec_ns / 125u > 65535u ? 65535u : exec_ns / 125u;
    const real_t status[8] = {counter,
                              (real_t)(n->cycle & 0xFFFFu),
                              LSVD_R(0.125) * (real_t)eighths,
                              (real_t)(code < 0 ? 0 : code),
                              (real_t)(n->ctrl->status.regions & 7),
                              (real_t)n->last_reject,
                              (real_t)state,
                              (real_t)(n->ctrl->status.limited & 15u)};
    n->last_reject = 0u;
    send_kind(n, LSVD_MSG_JOINT1, j1);
    send_kind(n, LSVD_MSG_JOINT2, j2);
    send_kind(n, LSVD_MSG_JOINT3, j3);
    send_kind(n, LSVD_MSG_STATUS, status);
}

void lsvd_node_cycle_end(lsvd_node *n, const real_t next_angle[6], int code, uint32_t exec_ns)
{
    if (n == NULL || next_angle == NULL) {
        return;
    }
    note_exec(n, exec_ns);
    if (code != n->last_fault) {
        /* a target timeout is news only once there was a target */
        const bool report = code != LSVD_CTRL_ERR_TARGET_TIMEOUT || n->target_seen;
        if (code == LSVD_CTRL_OK) { /* the fault cleared */
            send_emcy(n, LSVD_EMCY_ERROR_RESET, 0, 0u);
            n->last_fault = 0;
        } else if (report) {
            send_emcy(n, emcy_for_fault(code), code, 0u);
            n->last_fault = code;
        }
    }
    if (n->nmt_state == LSVD_NMT_STATE_OPERATIONAL) {
        send_cycle(n, next_angle, code, exec_ns, lsvd_node_status_state(n, code));
    }
}

void lsvd_node_overrun(lsvd_node *n, const real_t held_angle[6], uint32_t exec_ns)
{
    const uint32_t us = exec_ns / 1000u;
    if (n == NULL || held_angle == NULL) {
        return;
    }
    note_exec(n, exec_ns);
    send_emcy(n, LSVD_EMCY_DEADLINE_OVERRUN, 0, (uint16_t)(us > 65535u ? 65535u : us));
    if (n->nmt_state == LSVD_NMT_STATE_OPERATIONAL) {
        send_cycle(n, held_angle, 0, exec_ns, LSVD_STATE_ABORTED);
    }
    n->nmt_state = LSVD_NMT_STATE_STOPPED;
    send_heartbeat(n);
}

void lsvd_node_stall(lsvd_node *n, uint64_t periods)
{
    if (n == NULL) {
        return;
    }
    n->stalls += 1u;
    send_emcy(n, LSVD_EMCY_LOOP_STALLED, 0, (uint16_t)(periods > 65535u ? 65535u : periods));
}

void lsvd_node_process(lsvd_node *n, uint64_t now_us)
{
    if (n == NULL) {
        return;
    }
    n->now_us = now_us;
    if (n->boot_at_us != 0u) {
        if (now_us >= n->boot_at_us) {
            n->boot_at_us = 0u;
            boot(n);
        }
        return;
    }
    if (n->heartbeat_ms > 0u && now_us >= n->next_heartbeat_us) {
        send_heartbeat(n);
        lsvd_node_heartbeat_changed(n);
    }
    lsvd_sdo_process(n);
}
