/* node.c: the controller's CANopen node: the services it holds (nmt.c, emcy.c, sync.c, sdo.c,
 * pdo.c), the frames dispatched to them, and the target stream it feeds the controller. See
 * lsvd/node.h. */
#include "lsvd/node.h"

#include <stddef.h>
#include <string.h>

#include "node_od.h"

#include "protocol_tables.h"

static const char *const reject_names[LSVD_REJECT_COUNT] = {LSVD_PROTOCOL_REJECT_NAMES};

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

int lsvd_node_pop(lsvd_node *n, lsvd_can_frame *f)
{
    if (n == NULL || f == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    /* the node's own traffic first: SDO answers never delay a heartbeat, an EMCY or a PDO */
    return lsvd_frame_queue_pop(&n->out, f) || lsvd_frame_queue_pop(&n->sdo_out, f)
               ? LSVD_NODE_FRAME
               : LSVD_OK;
}

static void send_emcy(lsvd_node *n, uint16_t code, int fault, uint16_t detail)
{
    lsvd_emcy_send(&n->emcy, code, fault, n->cycle, detail, &n->out);
}

static bool target_reason(unsigned reason)
{
    return (reason >= LSVD_REJECT_STALE_COUNTER && reason <= LSVD_REJECT_JUMP) ||
           reason == LSVD_REJECT_FEEDFORWARD || reason == LSVD_REJECT_TURN;
}

/* Another node's traffic on a shared bus: an NMT command to another node, a frame of an
 * identifier not ours. */
static bool others_traffic(unsigned reason)
{
    return reason == LSVD_REJECT_NMT_OTHER_NODE || reason == LSVD_REJECT_UNKNOWN_IDENTIFIER;
}

static void reject(lsvd_node *n, unsigned reason)
{
    n->rejected[reason] += 1u;
    /* the Status reports a refused frame of this node's before the other nodes' traffic, which
     * on a bus of several nodes comes every cycle and would hide it */
    if (n->last_reject == LSVD_REJECT_NONE || !others_traffic(reason)) {
        n->last_reject = (uint8_t)reason;
    }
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

/* A frame of one of our identifiers with the wrong length. */
static void wrong_length(lsvd_node *n)
{
    n->bad_length += 1u;
    reject(n, LSVD_REJECT_WRONG_LENGTH);
}

int lsvd_node_transmit_ids(uint8_t node_id, uint32_t *ids, size_t cap)
{
    size_t n = 0u;
    unsigned p;
    if (ids == NULL || node_id < 1u || node_id > 127u) {
        return LSVD_ERR_ARGUMENT;
    }
    if (n < cap) {
        ids[n++] = 0x080u + node_id; /* EMCY */
    }
    if (n < cap) {
        ids[n++] = 0x700u + node_id; /* heartbeat */
    }
    for (p = 0u; p < LSVD_TPDO_COUNT && n < cap; ++p) {
        ids[n++] = lsvd_pdo_default_id(false, p, node_id);
    }
    if (n < cap) {
        ids[n++] = 0x580u + node_id; /* SDO responses */
    }
    return (int)n;
}

/* Boot-up (CiA 301): the services restart their communication, then the boot-up heartbeat,
 * pre-operational, the next heartbeat a period on; then the power-on set over the defaults: its
 * communication objects, and after reset node its settings (node_store.c). */
static void boot(lsvd_node *n)
{
    lsvd_node_reset_communication(n);
    n->target_seen = false;
    n->have_counter = false;
    n->last_fault = 0;
    n->sync_length_reported = false;
    lsvd_sdo_server_reset(&n->sdo);
    lsvd_nmt_boot(&n->nmt, n->identity.heartbeat_ms, n->now_us, &n->out);
    if (n->resetting_node) {
        n->resetting_node = false;
        lsvd_node_apply_stored(n, LSVD_NODE_APPLY_SETTINGS);
    }
    lsvd_node_apply_stored(n, LSVD_NODE_APPLY_COMMUNICATION);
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
    lsvd_frame_queue_init(&n->out, n->out_frames, (uint8_t)LSVD_NODE_OUT_QUEUE);
    lsvd_frame_queue_init(&n->sdo_out, n->sdo_frames, (uint8_t)LSVD_NODE_SDO_QUEUE);
    lsvd_nmt_init(&n->nmt, node_id);
    lsvd_hb_consumer_init(&n->hb, node_id);
    lsvd_emcy_init(&n->emcy, node_id);
    lsvd_sync_init(&n->sync);
    lsvd_sdo_server_init(&n->sdo, node_id);
    lsvd_rpdo_init(&n->rpdo, node_id);
    lsvd_tpdo_init(&n->tpdo, node_id);
    lsvd_node_geometry_stage(&n->geometry, &ctrl->config.robot);
    lsvd_node_store_init(n);
    boot(n);
    return LSVD_OK;
}

/* An NMT command: the NMT service changes the state; what it means for the controller and the
 * stream is the node's. */
static void handle_nmt(lsvd_node *n, const lsvd_can_frame *f)
{
    real_t v[2];
    unsigned target;
    if (lsvd_codec_unpack(LSVD_MSG_NMT, f, v) != LSVD_OK) {
        wrong_length(n);
        return;
    }
    target = (unsigned)v[1];
    if (target != 0u && target != n->node_id) {
        reject(n, LSVD_REJECT_NMT_OTHER_NODE);
        return;
    }
    n->have_counter = false; /* whatever the command: the next target starts a new stream */
    switch (lsvd_nmt_command(&n->nmt, (unsigned)v[0], n->now_us, &n->out)) {
    case LSVD_NMT_STOP:
    case LSVD_NMT_PRE_OPERATIONAL:
        lsvd_controller_stop(n->ctrl); /* decelerate, then hold: no setting changes in motion */
        break;
    case LSVD_NMT_RESET_NODE:
        /* the application too: the controller's settings of power-on with the robot in use
         * (the last committed), its staged set describing it again, no error history; the
         * stored settings over them at the boot */
        (void)lsvd_controller_init(n->ctrl, &n->defaults);
        lsvd_node_geometry_stage(&n->geometry, &n->defaults.robot);
        lsvd_emcy_reset(&n->emcy);
        n->resetting_node = true;
        break;
    case LSVD_NMT_START:
        /* a master's start ends a latched force stop (at rest; still stopping, it stays) */
        (void)lsvd_controller_resume(n->ctrl);
        break;
    default:
        break; /* reset communication, an unknown command */
    }
}

/* A complete target, in sequence or not: the stream's counter rule (docs/safety.md), then the
 * controller. */
static void take_target(lsvd_node *n, uint8_t counter, const lsvd_target *t)
{
    const uint8_t ahead = (uint8_t)(counter - n->last_counter);
    const bool new_stream =
        !n->have_counter || n->counter_age >= n->ctrl->config.target_timeout_cycles;
    int set;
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
    set = lsvd_controller_set_target(n->ctrl, t);
    if (set == LSVD_CTRL_OK) {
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

static void handle_target(lsvd_node *n, int p, const lsvd_can_frame *f)
{
    lsvd_target t;
    uint8_t counter = 0u;
    bool superseded = false;
    int rc;
    if (n->nmt.state != LSVD_NMT_STATE_OPERATIONAL) {
        reject(n, LSVD_REJECT_NOT_OPERATIONAL); /* PDOs only when operational (CiA 301) */
        return;
    }
    rc = lsvd_rpdo_receive(&n->rpdo, p, f, &t, &counter, &superseded);
    if (rc == LSVD_ERR_LENGTH) {
        wrong_length(n);
        return;
    }
    if (superseded) {
        reject(n, LSVD_REJECT_INCOMPLETE_TARGET);
    }
    if (rc < 0) {
        n->invalid_targets += 1u;
        reject(n, LSVD_REJECT_INVALID_QUATERNION);
    } else if (rc == LSVD_RPDO_COMPLETE) {
        take_target(n, counter, &t);
    }
}

/* An SDO request: of length 8, and not while stopped (CiA 301). */
static void handle_sdo(lsvd_node *n, const lsvd_can_frame *f)
{
    if (f->len != 8u) {
        wrong_length(n);
    } else if (n->nmt.state == LSVD_NMT_STATE_STOPPED) {
        reject(n, LSVD_REJECT_NOT_OPERATIONAL);
    } else {
        const lsvd_od od = lsvd_node_od(n);
        lsvd_sdo_server_receive(&n->sdo, f, n->now_us, &od, &n->sdo_out);
    }
}

/* A SYNC: of length 0 or 1 it runs a cycle; another length is counted and, once until a SYNC of
 * a right length, answered with EMCY 0x8240 (CiA 301: unexpected SYNC data length). */
static int handle_sync(lsvd_node *n, const lsvd_can_frame *f)
{
    if (lsvd_sync_receive(&n->sync, f) == LSVD_SYNC_RECEIVED) {
        n->sync_length_reported = false;
        return LSVD_NODE_SYNC;
    }
    wrong_length(n);
    if (!n->sync_length_reported) {
        send_emcy(n, LSVD_EMCY_SYNC_LENGTH, 0, f->len);
        n->sync_length_reported = true;
    }
    return LSVD_OK;
}

/* A classic frame, by its identifier: an enabled RPDO's, one of the node's own transmit
 * identifiers (sent by someone else), NMT or SYNC. */
static int dispatch(lsvd_node *n, const lsvd_can_frame *f)
{
    const int rpdo = lsvd_rpdo_find(&n->rpdo, f->id);
    lsvd_msg_kind kind;
    int watched;
    if (rpdo >= 0) {
        handle_target(n, rpdo, f);
        return LSVD_OK;
    }
    if (lsvd_tpdo_find(&n->tpdo, f->id) >= 0 || f->id == 0x580u + n->node_id ||
        f->id == 0x080u + n->node_id || f->id == 0x700u + n->node_id) {
        reject(n, LSVD_REJECT_IDENTIFIER_CONFLICT); /* our own identifiers, sent by another */
        return LSVD_OK;
    }
    kind = lsvd_codec_classify(n->node_id, f);
    if (kind == LSVD_MSG_SYNC) {
        return handle_sync(n, f);
    }
    if (kind == LSVD_MSG_NMT) {
        handle_nmt(n, f);
        return LSVD_OK;
    }
    watched = lsvd_hb_consumer_receive(&n->hb, f, n->now_us);
    if (watched == LSVD_ERR_LENGTH) {
        wrong_length(n);
    }
    if (watched != LSVD_OK) {
        return LSVD_OK; /* a watched producer's heartbeat */
    }
    n->unknown_frames += 1u; /* not ours: another node's traffic, or a disabled PDO's */
    reject(n, LSVD_REJECT_UNKNOWN_IDENTIFIER);
    return LSVD_OK;
}

int lsvd_node_receive(lsvd_node *n, const lsvd_can_frame *f, uint32_t flags, uint64_t now_us)
{
    if (n == NULL || f == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    n->now_us = now_us;
    if (lsvd_nmt_resetting(&n->nmt)) {
        reject(n, LSVD_REJECT_NOT_OPERATIONAL); /* resetting: off the bus */
        return LSVD_OK;
    }
    if (flags != 0u || f->len > 8u) {
        n->unknown_frames += 1u;
        reject(n, LSVD_REJECT_NOT_CLASSIC);
        return LSVD_OK;
    }
    if (f->id == 0x600u + n->node_id) {
        handle_sdo(n, f);
        return LSVD_OK;
    }
    return dispatch(n, f);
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

static uint8_t status_state(const lsvd_node *n, int code)
{
    if (n->nmt.state != LSVD_NMT_STATE_OPERATIONAL) {
        return LSVD_STATE_STOPPED;
    }
    if (!n->target_seen && n->ctrl->config.source == LSVD_TARGET_STREAM) {
        return LSVD_STATE_WAITING;
    }
    return code == LSVD_CTRL_OK ? LSVD_STATE_TRACKING : LSVD_STATE_HOLDING;
}

int lsvd_node_status_state(const lsvd_node *n, int code)
{
    return n == NULL ? LSVD_ERR_ARGUMENT : (int)status_state(n, code);
}

static void note_exec(lsvd_node *n, uint32_t exec_ns)
{
    n->exec_ns_last = exec_ns;
    n->exec_ns_max = exec_ns > n->exec_ns_max ? exec_ns : n->exec_ns_max;
}

/* The joint command, the status and the wrench of this cycle (TPDO1-8, by their mappings). */
static void send_cycle(lsvd_node *n, const real_t q[6], int code, uint32_t exec_ns, uint8_t state)
{
    const uint32_t eighths = exec_ns / 125u > 65535u ? 65535u : exec_ns / 125u;
    const uint32_t status[LSVD_PDO_STATUS_OBJECTS] = {
        n->cycle & 0xFFu,                         /* 0x2002:1 counter */
        n->cycle & 0xFFFFu,                       /* 2 cycle */
        eighths,                                  /* 3 execution time, eighths of a us */
        (uint32_t)(code < 0 ? 0 : code),          /* 4 fault */
        (uint32_t)(n->ctrl->status.regions & 7),  /* 5 regions */
        n->last_reject,                           /* 6 reject */
        state,                                    /* 7 state */
        (uint32_t)(n->ctrl->status.limited & 15u) /* 8 limited */
    };
    n->last_reject = 0u;
    (void)lsvd_tpdo_cycle(&n->tpdo, q, status, n->ctrl->status.force,
                          &n->out); /* a joint beyond +-128: none sent */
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
            send_emcy(n, lsvd_emcy_of_fault(code), code, 0u);
            n->last_fault = code;
        }
    }
    if (n->nmt.state == LSVD_NMT_STATE_OPERATIONAL) {
        send_cycle(n, next_angle, code, exec_ns, status_state(n, code));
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
    if (n->nmt.state == LSVD_NMT_STATE_OPERATIONAL) {
        send_cycle(n, held_angle, 0, exec_ns, LSVD_STATE_ABORTED);
    }
    lsvd_nmt_enter(&n->nmt, LSVD_NMT_STATE_STOPPED, &n->out);
}

void lsvd_node_stall(lsvd_node *n, uint64_t periods)
{
    if (n == NULL) {
        return;
    }
    n->stalls += 1u;
    send_emcy(n, LSVD_EMCY_LOOP_STALLED, 0, (uint16_t)(periods > 65535u ? 65535u : periods));
}

/* A heartbeat event (a watched producer lost, its node id): EMCY 0x8130, the motion stopped under
 * control as on a target timeout, the next target a new stream, and the error behaviour of
 * 0x1029:1 (CiA 301: to pre-operational only from operational). */
static void heartbeat_event(lsvd_node *n, uint8_t producer)
{
    send_emcy(n, LSVD_EMCY_TIMEOUT, 0, producer);
    lsvd_controller_stop(n->ctrl);
    n->have_counter = false;
    if (n->error_behaviour == LSVD_ERROR_BEHAVIOUR_STOPPED) { /* never stopped here: not watched */
        lsvd_nmt_enter(&n->nmt, LSVD_NMT_STATE_STOPPED, &n->out);
    } else if (n->error_behaviour == LSVD_ERROR_BEHAVIOUR_PRE_OPERATIONAL &&
               n->nmt.state == LSVD_NMT_STATE_OPERATIONAL) {
        lsvd_nmt_enter(&n->nmt, LSVD_NMT_STATE_PRE_OPERATIONAL, &n->out);
    }
}

/* The heartbeat consumer's watch, while pre-operational or operational. */
static void watch_producers(lsvd_node *n, uint64_t now_us, uint32_t *next_us)
{
    uint8_t lost[LSVD_HB_CONSUMERS];
    const bool watching = n->nmt.state == LSVD_NMT_STATE_PRE_OPERATIONAL ||
                          n->nmt.state == LSVD_NMT_STATE_OPERATIONAL;
    const int count = lsvd_hb_consumer_process(&n->hb, now_us, watching, lost, next_us);
    int k;
    for (k = 0; k < count; ++k) {
        heartbeat_event(n, lost[k]);
    }
}

int lsvd_node_process(lsvd_node *n, uint64_t now_us, uint32_t *next_us)
{
    int rc;
    if (n == NULL || next_us == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    n->now_us = now_us;
    rc = lsvd_nmt_process(&n->nmt, now_us, &n->out, next_us);
    if (rc == LSVD_NMT_BOOT) {
        boot(n);
        rc = lsvd_nmt_process(&n->nmt, now_us, &n->out, next_us); /* the first heartbeat's time */
    }
    if (rc == LSVD_OK) { /* not while a reset keeps the node off the bus */
        lsvd_sdo_server_process(&n->sdo, now_us, &n->sdo_out, next_us);
        watch_producers(n, now_us, next_us);
    }
    return LSVD_OK;
}
