/*
 * test_node.c: C-level tests of every branch of the CANopen node (node.c), its SDO server
 * (sdo.c) and object dictionary (od.c), driven as an integration drives them: frames in, time
 * passed in, frames out of the queue. Part of the test_kernel binary (check.h).
 */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "lsvd/controller.h"
#include "lsvd/kinematics.h"
#include "lsvd/node.h"

static lsvd_controller ctrl;
static lsvd_node node;
static lsvd_can_frame out[64];
static int n_out;
static uint64_t now;

static void drain(void)
{
    n_out = 0;
    while (n_out < 64 && lsvd_node_pop(&node, &out[n_out]) == LSVD_NODE_FRAME) {
        ++n_out;
    }
}

/* The last frame with this identifier since the last drain, or NULL. */
static const lsvd_can_frame *sent(uint32_t id)
{
    int i;
    for (i = n_out - 1; i >= 0; --i) {
        if (out[i].id == id) {
            return &out[i];
        }
    }
    return NULL;
}

/* The node's timers at time t, then what it queued; returns the time until its next event
 * (UINT32_MAX when none is due). */
static uint32_t process(uint64_t t)
{
    uint32_t next = UINT32_MAX;
    CHECK(lsvd_node_process(&node, t, &next) == LSVD_OK, "process");
    drain();
    return next;
}

static int rx(uint32_t id, uint8_t len, const uint8_t *data, uint32_t flags)
{
    lsvd_can_frame f;
    int rc;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    if (data != NULL) {
        memcpy(f.data, data, len > 8 ? 8 : len);
    }
    rc = lsvd_node_receive(&node, &f, flags, now);
    drain();
    return rc;
}

static void nmt(uint8_t cs, uint8_t target)
{
    const uint8_t d[2] = {cs, target};
    (void)rx(0x000u, 2u, d, 0u);
}

/* An SDO request; returns the response's first byte (the command), or -1. */
static int sdo(uint8_t b0, uint16_t index, uint8_t sub, uint32_t payload)
{
    const uint8_t d[8] = {b0,
                          (uint8_t)index,
                          (uint8_t)(index >> 8),
                          sub,
                          (uint8_t)payload,
                          (uint8_t)(payload >> 8),
                          (uint8_t)(payload >> 16),
                          (uint8_t)(payload >> 24)};
    const lsvd_can_frame *r;
    (void)rx(0x601u, 8u, d, 0u);
    r = sent(0x581u);
    return r != NULL ? r->data[0] : -1;
}

static uint32_t abort_code(void)
{
    const lsvd_can_frame *r = sent(0x581u);
    return r == NULL ? 0u
                     : (uint32_t)r->data[4] | (uint32_t)r->data[5] << 8 |
                           (uint32_t)r->data[6] << 16 | (uint32_t)r->data[7] << 24;
}

static uint32_t payload(void)
{
    return abort_code(); /* the same four bytes */
}

static uint32_t rejected(unsigned reason)
{
    return node.rejected[reason];
}

static void start_node(void)
{
    lsvd_controller_config cfg;
    lsvd_controller_config_init(&cfg, "irb2000");
    cfg.source = LSVD_TARGET_STREAM;
    lsvd_controller_init(&ctrl, &cfg);
    now = 1000u;
    lsvd_node_init(&node, &ctrl, 1u, NULL, now);
    drain();
}

/* The five Target frames of a target (the default mapping), through the firmware's codec. */
static void send_target(uint8_t counter, const real_t p[3], const real_t quat[3], const real_t v[6])
{
    const real_t t1[3] = {(real_t)counter, p[0], quat[0]};
    const real_t t2[3] = {(real_t)counter, p[1], quat[1]};
    const real_t t3[3] = {(real_t)counter, p[2], quat[2]};
    const real_t t4[4] = {(real_t)counter, v[0], v[1], v[2]};
    const real_t t5[4] = {(real_t)counter, v[3], v[4], v[5]};
    const real_t *parts[5] = {t1, t2, t3, t4, t5};
    int k;
    for (k = 0; k < 5; ++k) {
        lsvd_can_frame f;
        lsvd_codec_pack((lsvd_msg_kind)(LSVD_MSG_TARGET1 + k), 1u, parts[k], &f);
        (void)lsvd_node_receive(&node, &f, 0u, now);
    }
    drain();
}

static void cycle(uint32_t k, real_t q[6])
{
    const real_t force[6] = {LSVD_R(0.0)};
    real_t next[6];
    int code;
    lsvd_node_cycle_begin(&node, k);
    code = lsvd_controller_step(&ctrl, q, next, force);
    lsvd_node_cycle_end(&node, next, code, 1500u);
    drain();
}

static void test_boot_heartbeat_and_nmt(void)
{
    lsvd_node_identity id;
    uint8_t two[2] = {1u, 0u};
    lsvd_node_identity_init(NULL);
    lsvd_node_identity_init(&id);
    CHECK(lsvd_node_init(NULL, &ctrl, 1u, NULL, 0u) == LSVD_ERR_ARGUMENT, "NULL node");
    CHECK(lsvd_node_init(&node, NULL, 1u, NULL, 0u) == LSVD_ERR_ARGUMENT, "NULL ctrl");
    CHECK(lsvd_node_init(&node, &ctrl, 0u, NULL, 0u) == LSVD_ERR_ARGUMENT, "id 0");
    CHECK(lsvd_node_init(&node, &ctrl, 128u, NULL, 0u) == LSVD_ERR_ARGUMENT, "id 128");
    CHECK(lsvd_node_init(&node, &ctrl, 1u, &id, 0u) == 0, "with an identity");
    start_node();
    CHECK(n_out == 1 && out[0].id == 0x701u && out[0].len == 1u && out[0].data[0] == 0u, "boot-up");
    (void)process(now + 99000u);
    CHECK(n_out == 0, "no heartbeat before the period");
    (void)process(now + 100000u);
    CHECK(n_out == 1 && out[0].data[0] == LSVD_NMT_STATE_PRE_OPERATIONAL, "then pre-operational");
    {
        uint32_t next = 0u;
        CHECK(lsvd_node_process(NULL, now, &next) == LSVD_ERR_ARGUMENT &&
                  lsvd_node_process(&node, now, NULL) == LSVD_ERR_ARGUMENT,
              "process NULL");
    }
    nmt(LSVD_NMT_START, 5u);
    CHECK(rejected(LSVD_REJECT_NMT_OTHER_NODE) == 1u && n_out == 0, "NMT for node 5");
    nmt(LSVD_NMT_START, 1u);
    CHECK(sent(0x701u) && sent(0x701u)->data[0] == LSVD_NMT_STATE_OPERATIONAL, "started");
    nmt(LSVD_NMT_STOP, 0u);
    CHECK(sent(0x701u) && sent(0x701u)->data[0] == LSVD_NMT_STATE_STOPPED, "stopped (all)");
    nmt(LSVD_NMT_PRE_OPERATIONAL, 1u);
    CHECK(sent(0x701u) && sent(0x701u)->data[0] == LSVD_NMT_STATE_PRE_OPERATIONAL, "pre-op");
    ctrl.force_stop = LSVD_CTRL_ERR_FORCE_LIMIT; /* a latched force stop, the arm at rest */
    nmt(LSVD_NMT_START, 1u);
    CHECK(ctrl.force_stop == 0, "a start ends a latched force stop");
    nmt(LSVD_NMT_PRE_OPERATIONAL, 1u);
    nmt(0x55u, 1u);
    CHECK(n_out == 0 && node.nmt.state == LSVD_NMT_STATE_PRE_OPERATIONAL, "unknown command");
    (void)rx(0x000u, 1u, two, 0u);
    CHECK(node.bad_length == 1u && rejected(LSVD_REJECT_WRONG_LENGTH) == 1u, "short NMT");
    node.nmt.heartbeat_ms = 500u;
    nmt(LSVD_NMT_RESET_COMMUNICATION, 1u);
    CHECK(n_out == 0 && node.nmt.state == LSVD_NMT_STATE_BOOT_UP, "resetting: silent");
    nmt(LSVD_NMT_START, 1u);
    CHECK(n_out == 0 && rejected(LSVD_REJECT_NOT_OPERATIONAL) == 1u, "off the bus while resetting");
    (void)process(now + LSVD_NODE_RESET_US - 1u);
    CHECK(n_out == 0, "not yet");
    (void)process(now + LSVD_NODE_RESET_US);
    CHECK(n_out == 1 && out[0].data[0] == 0u && node.nmt.heartbeat_ms == 100u,
          "reset communication");
    now += LSVD_NODE_RESET_US;
    ctrl.config.gain = LSVD_R(7.0);
    node.emcy.error_count = 3u;
    nmt(LSVD_NMT_RESET_NODE, 0u);
    (void)process(now + LSVD_NODE_RESET_US);
    CHECK(n_out == 1 && out[0].data[0] == 0u && ctrl.config.gain == LSVD_R(20.0) &&
              node.emcy.error_count == 0u,
          "reset node restores the application");
    node.nmt.heartbeat_ms = 0u;
    (void)process(now + 10000000u);
    CHECK(n_out == 0, "no heartbeat with 0x1017 = 0");
}

static void test_frames(void)
{
    const uint8_t one[1] = {7u};
    const uint8_t d8[8] = {0};
    start_node();
    (void)rx(0x123u, 2u, d8, LSVD_FRAME_EXTENDED);
    (void)rx(0x123u, 9u, d8, 0u);
    CHECK(rejected(LSVD_REJECT_NOT_CLASSIC) == 2u, "extended, and a length past 8");
    CHECK(rx(0x080u, 0u, NULL, 0u) == LSVD_NODE_SYNC, "empty SYNC");
    CHECK(rx(0x080u, 1u, one, 0u) == LSVD_NODE_SYNC && node.sync.counter == 7u, "SYNC counter");
    CHECK(rx(0x080u, 2u, d8, 0u) == 0 && rejected(LSVD_REJECT_WRONG_LENGTH) == 1u, "SYNC of 2");
    CHECK(rx(0x7ABu, 8u, d8, 0u) == 0 && rejected(LSVD_REJECT_UNKNOWN_IDENTIFIER) == 1u,
          "unknown id");
    (void)rx(0x181u, 8u, d8, 0u);
    CHECK(rejected(LSVD_REJECT_IDENTIFIER_CONFLICT) == 1u && sent(0x081u) &&
              sent(0x081u)->data[0] == 0x50u && sent(0x081u)->data[1] == 0x81u,
          "our TPDO from someone else: EMCY 0x8150");
    (void)rx(0x581u, 8u, d8, 0u);
    CHECK(rejected(LSVD_REJECT_IDENTIFIER_CONFLICT) == 2u && sent(0x081u) == NULL, "rate-limited");
    CHECK(lsvd_node_receive(NULL, NULL, 0u, now) == LSVD_ERR_ARGUMENT, "NULL");
    CHECK(lsvd_node_receive(&node, NULL, 0u, now) == LSVD_ERR_ARGUMENT, "NULL frame");
    CHECK(strcmp(lsvd_node_reject_name(99u), "?") == 0 &&
              strcmp(lsvd_node_reject_name(LSVD_REJECT_TURN), "turn") == 0,
          "reject names");
    {
        uint32_t ids[12];
        CHECK(lsvd_node_transmit_ids(3u, NULL, 8u) == LSVD_ERR_ARGUMENT, "NULL ids");
        CHECK(lsvd_node_transmit_ids(0u, ids, 8u) == LSVD_ERR_ARGUMENT &&
                  lsvd_node_transmit_ids(128u, ids, 8u) == LSVD_ERR_ARGUMENT,
              "node ids 0 and 128");
        CHECK(lsvd_node_transmit_ids(3u, ids, 0u) == 0, "none of them");
        CHECK(lsvd_node_transmit_ids(3u, ids, 1u) == 1 && ids[0] == 0x83u, "one of them");
        CHECK(lsvd_node_transmit_ids(3u, ids, 2u) == 2 && ids[1] == 0x703u, "two of them");
        CHECK(lsvd_node_transmit_ids(3u, ids, 10u) == 10 && ids[7] == 0x2C3u && ids[8] == 0x3C3u &&
                  ids[9] == 0x4C3u,
              "the eight TPDOs");
        CHECK(lsvd_node_transmit_ids(3u, ids, 12u) == 11 && ids[6] == 0x1C3u && ids[10] == 0x583u,
              "all, with SDO");
    }
    {
        int i;
        lsvd_can_frame f;
        CHECK(lsvd_node_pop(NULL, &f) == LSVD_ERR_ARGUMENT &&
                  lsvd_node_pop(&node, NULL) == LSVD_ERR_ARGUMENT &&
                  lsvd_node_pop(&node, &f) == LSVD_OK,
              "pop NULL, and an empty queue");
        for (i = 0; i < (int)LSVD_NODE_OUT_QUEUE + 3; ++i) {
            nmt(LSVD_NMT_START, 1u);
            node.out.count = (uint8_t)(i < (int)LSVD_NODE_OUT_QUEUE ? i : (int)LSVD_NODE_OUT_QUEUE);
        }
        CHECK(node.out.dropped >= 1u, "a full out-queue drops and counts");
        node.out.count = 0u;
    }
}

static void stops_stalls_overrun(real_t q[6], uint32_t c);

static void test_targets(void)
{
    real_t q[6] = {LSVD_R(0.3), LSVD_R(1.0), LSVD_R(-1.2), LSVD_R(0.3), LSVD_R(0.8), LSVD_R(0.2)};
    real_t p[3];
    real_t far[3];
    real_t quat[3] = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
    const real_t still[6] = {LSVD_R(0.0)};
    real_t fast[6] = {LSVD_R(2.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
    const uint8_t six[6] = {0};
    lsvd_frames fr;
    int k;
    uint32_t c = 0u;
    start_node();
    lsvd_frames_eval(&ctrl.config.robot, q, &fr);
    memcpy(p, fr.o6, sizeof p);
    {
        /* the tool's quaternion, x y z with w >= 0 (Shepperd is not needed near this pose) */
        const real_t w =
            LSVD_R(0.5) *
            (real_t)sqrt((double)(LSVD_R(1.0) + fr.tool[0][0] + fr.tool[1][1] + fr.tool[2][2]));
        quat[0] = (fr.tool[2][1] - fr.tool[1][2]) / (LSVD_R(4.0) * w);
        quat[1] = (fr.tool[0][2] - fr.tool[2][0]) / (LSVD_R(4.0) * w);
        quat[2] = (fr.tool[1][0] - fr.tool[0][1]) / (LSVD_R(4.0) * w);
    }
    send_target(1u, p, quat, still);
    CHECK(rejected(LSVD_REJECT_NOT_OPERATIONAL) == 5u, "targets only when operational");
    nmt(LSVD_NMT_START, 1u);
    CHECK(lsvd_node_status_state(&node, 4) == LSVD_STATE_WAITING, "waiting for a target");
    cycle(c++, q); /* a sample measures the tool */
    CHECK(sent(0x181u) && sent(0x2C1u) && sent(0x081u) == NULL, "PDOs, no EMCY before targets");
    (void)rx(0x201u, 6u, six, 0u);
    CHECK(rejected(LSVD_REJECT_WRONG_LENGTH) == 1u, "a short Target1");
    send_target(1u, p, quat, still);
    CHECK(node.targets == 1u && node.streams == 1u, "accepted: a stream begins");
    cycle(c++, q);
    CHECK(sent(0x381u) && sent(0x381u)->data[5] == 0u && sent(0x381u)->data[6] == 1u &&
              lsvd_node_status_state(&node, 0) == LSVD_STATE_TRACKING,
          "tracking");
    send_target(1u, p, quat, still);
    CHECK(rejected(LSVD_REJECT_DUPLICATE_COUNTER) == 1u, "duplicate");
    send_target(0u, p, quat, still);
    CHECK(rejected(LSVD_REJECT_STALE_COUNTER) == 1u, "stale");
    for (k = 0; k < 5; ++k) {
        cycle(c++, q);
    }
    CHECK(sent(0x081u) == NULL || node.last_fault == LSVD_CTRL_ERR_TARGET_TIMEOUT, "timeout EMCY");
    CHECK(lsvd_node_status_state(&node, 4) == LSVD_STATE_HOLDING, "holding");
    send_target(200u, p, quat, still);
    CHECK(node.streams == 2u && node.targets == 2u, "after the timeout any counter starts anew");
    cycle(c++, q);
    CHECK(sent(0x081u) && sent(0x081u)->data[0] == 0u && sent(0x081u)->data[1] == 0u,
          "error reset when targets return");
    far[0] = p[0] + LSVD_R(0.2);
    far[1] = p[1];
    far[2] = p[2];
    send_target(201u, far, quat, still);
    CHECK(rejected(LSVD_REJECT_JUMP) == 1u && sent(0x081u) && sent(0x081u)->data[1] == 0x82u,
          "a jump: EMCY 0x8210");
    {
        const uint8_t other[8] = {0};
        (void)rx(0x186u, 8u, other, 0u);                     /* node 6's TPDO1 on the same bus */
        (void)rx(0x000u, 2u, (const uint8_t[]){1u, 6u}, 0u); /* NMT start of node 6 */
        CHECK(node.last_reject == LSVD_REJECT_JUMP &&
                  rejected(LSVD_REJECT_UNKNOWN_IDENTIFIER) == 1u &&
                  rejected(LSVD_REJECT_NMT_OTHER_NODE) == 1u,
              "another node's traffic, counted, does not hide the jump from the Status");
    }
    send_target(202u, p, quat, fast);
    CHECK(rejected(LSVD_REJECT_FEEDFORWARD) == 1u, "feed-forward");
    far[0] = p[0] + LSVD_R(3.5); /* beyond the reach */
    send_target(203u, far, quat, still);
    CHECK(rejected(LSVD_REJECT_UNREACHABLE) == 1u, "unreachable");
    {
        real_t flip[3] = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
        real_t bad[3] = {LSVD_R(0.9), LSVD_R(0.9), LSVD_R(0.0)};
        flip[0] = quat[0] > LSVD_R(0.0) ? LSVD_R(-0.9) : LSVD_R(0.9); /* far from the tool's */
        send_target(204u, p, flip, still);
        CHECK(rejected(LSVD_REJECT_TURN) == 1u, "turned");
        send_target(205u, p, bad, still);
        CHECK(rejected(LSVD_REJECT_INVALID_QUATERNION) == 1u, "not a rotation");
    }
    {
        /* parts of 206 superseded by 207: incomplete */
        const real_t t1[3] = {LSVD_R(206.0), p[0], quat[0]};
        lsvd_can_frame f;
        lsvd_codec_pack(LSVD_MSG_TARGET1, 1u, t1, &f);
        (void)lsvd_node_receive(&node, &f, 0u, now);
        send_target(207u, p, quat, still);
        CHECK(rejected(LSVD_REJECT_INCOMPLETE_TARGET) == 1u && node.targets == 3u,
              "incomplete, then ok");
    }
    {
        /* a target made invalid by the controller's rotation check: the stream still advances */
        lsvd_target t;
        memset(&t, 0, sizeof t);
        CHECK(lsvd_controller_set_target(&ctrl, &t) == LSVD_CTRL_ERR_INVALID_TARGET, "zero R");
    }
    CHECK(node.targets_per_cycle_max >= 2u, "targets in one cycle counted");
    {
        /* an angle off the wire (+-128 rad) is not sent, nor is the cycle's status; a
         * joint-limit fault is EMCY 0xFF03 with the manufacturer bit of the error register */
        real_t off[6] = {LSVD_R(200.0), LSVD_R(0.0), LSVD_R(0.0),
                         LSVD_R(0.0),   LSVD_R(0.0), LSVD_R(0.0)};
        lsvd_node_cycle_end(&node, off, LSVD_CTRL_ERR_JOINT_LIMIT, 0u);
        drain();
        CHECK(sent(0x181u) == NULL && sent(0x281u) == NULL && sent(0x081u) &&
                  sent(0x081u)->data[1] == 0xFFu && node.emcy.error_register == 0x81u,
              "off the wire; EMCY 0xFF03");
        off[0] = LSVD_R(-200.0);
        lsvd_node_cycle_end(&node, off, LSVD_CTRL_ERR_JOINT_LIMIT, 0u);
        off[0] = (real_t)NAN;
        lsvd_node_cycle_end(&node, off, LSVD_CTRL_ERR_JOINT_LIMIT, 0u);
        drain();
        CHECK(sent(0x181u) == NULL && sent(0x2C1u) == NULL, "below it, or not finite: neither");
        node.counter_age = UINT32_MAX - 1u;
        lsvd_node_cycle_begin(&node, node.cycle + 10u);
        CHECK(node.counter_age == UINT32_MAX, "the stream's age saturates");
    }
    stops_stalls_overrun(q, c);
}

/* After test_targets: no PDOs when stopped, stalls, an overrun. */
static void stops_stalls_overrun(real_t q[6], uint32_t c)
{
    int k;
    lsvd_node_cycle_begin(NULL, 0u);
    lsvd_node_cycle_end(NULL, q, 0, 0u);
    lsvd_node_cycle_end(&node, NULL, 0, 0u);
    nmt(LSVD_NMT_STOP, 1u);
    cycle(c++, q);
    CHECK(sent(0x181u) == NULL && lsvd_node_status_state(&node, 0) == LSVD_STATE_STOPPED,
          "no PDOs when stopped");
    for (k = 0; k < 10; ++k) {
        lsvd_node_stall(&node, 70000u);
    }
    drain();
    CHECK(node.stalls == 10u && node.emcy.error_count == LSVD_NODE_ERROR_HISTORY &&
              (node.emcy.history[0] >> 16) == 65535u,
          "stalls: the history is full, the detail clamped");
    lsvd_node_stall(&node, 70u);
    drain();
    CHECK(node.stalls == 11u && (node.emcy.history[0] >> 16) == 70u,
          "a short stall: its periods are the detail");
    lsvd_node_stall(NULL, 1u);
    nmt(LSVD_NMT_START, 1u);
    lsvd_node_overrun(&node, q, 99000000u);
    drain();
    CHECK(sent(0x081u) && sent(0x081u)->data[0] == 0x00u && sent(0x081u)->data[1] == 0x61u &&
              sent(0x381u) && sent(0x381u)->data[6] == LSVD_STATE_ABORTED && sent(0x701u) &&
              sent(0x701u)->data[0] == LSVD_NMT_STATE_STOPPED,
          "overrun: EMCY 0x6100, Status aborted, stopped");
    lsvd_node_overrun(&node, q, 1000u);
    drain();
    CHECK(sent(0x381u) == NULL, "no Status once stopped");
    lsvd_node_overrun(NULL, q, 0u);
    lsvd_node_overrun(&node, NULL, 0u);
    (void)rx(0x080u, 0u, NULL, 0u);
}

/* Reads every entry of the dictionary through the SDO server (expedited or segmented). */
static void test_sdo_reads_every_entry(void)
{
    size_t i;
    int ok = 1;
    start_node();
    for (i = 0; i < lsvd_od_count(); ++i) {
        const lsvd_od_entry *e = lsvd_od_at(i);
        const int r = sdo(0x40u, e->index, e->sub, 0u);
        if (r == 0x41) {
            int t = 0;
            int last = 0;
            while (!last && ok) {
                const int s = sdo((uint8_t)(0x60u | (unsigned)(t << 4)), 0u, 0u, 0u);
                ok = s >= 0 && (s & 0xE0) == 0 && ((s >> 4) & 1) == t;
                last = s & 1;
                t ^= 1;
            }
        } else {
            ok = ok && (r & 0xE3) == 0x43;
        }
    }
    CHECK(ok, "every entry can be read");
    CHECK(lsvd_od_at(lsvd_od_count()) == NULL && lsvd_od_find(0x1000u, 9u, NULL) == NULL,
          "past the end");
    CHECK(lsvd_od_type_size(LSVD_OD_BOOLEAN) == 1u && lsvd_od_type_size(LSVD_OD_INTEGER8) == 1u &&
              lsvd_od_type_size(LSVD_OD_VISIBLE_STRING) == 0u,
          "type sizes");
    {
        uint8_t small[2];
        size_t len = 0;
        uint32_t abort = 0u;
        CHECK(lsvd_node_od_read(&node, 0x1000u, 0u, small, 1u, &len, &abort) == LSVD_ERR_ARGUMENT &&
                  abort == LSVD_SDO_ABORT_GENERAL,
              "too small a buffer");
        CHECK(lsvd_node_od_read(&node, 0x1008u, 0u, small, 1u, &len, &abort) == LSVD_ERR_ARGUMENT &&
                  abort == LSVD_SDO_ABORT_GENERAL,
              "too small for the name");
        node.identity.device_name = NULL;
        CHECK(lsvd_node_od_read(&node, 0x1008u, 0u, small, 2u, &len, &abort) == LSVD_OK &&
                  abort == 0u && len == 0u,
              "no name: empty");
        node.identity.device_name = "a device name longer than thirty-two characters";
        CHECK(sdo(0x40u, 0x1008u, 0u, 0u) == 0x41 && payload() == LSVD_OD_MAX_BYTES,
              "a long name is cut to 32 bytes");
        CHECK(sdo(0x80u, 0u, 0u, 0u) == -1 && node.sdo.state == 0u, "the client aborts: silence");
    }
}

/* Expedited transfers and the abort code of every refusal. */
static void sdo_refusals(void)
{
    start_node();
    CHECK(sdo(0x40u, 0x1000u, 0u, 0u) == 0x43 && payload() == 0u, "expedited upload u32");
    CHECK(sdo(0x40u, 0x1001u, 0u, 0u) == 0x4F, "u8: 3 bytes unused");
    CHECK(sdo(0x40u, 0x1017u, 0u, 0u) == 0x4B && payload() == 100u, "u16");
    CHECK(sdo(0x40u, 0x3000u, 0u, 0u) == 0x80 && abort_code() == LSVD_SDO_ABORT_NO_OBJECT,
          "no object");
    CHECK(sdo(0x40u, 0x1018u, 9u, 0u) == 0x80 && abort_code() == LSVD_SDO_ABORT_NO_SUBINDEX,
          "no subindex");
    CHECK(sdo(0x2Bu, 0x1017u, 0u, 50u) == 0x60 && node.nmt.heartbeat_ms == 50u, "0x1017 = 50");
    CHECK(sdo(0x23u, 0x1017u, 0u, 50u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LENGTH,
          "4 bytes for a u16");
    CHECK(sdo(0x22u, 0x1017u, 0u, 50u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LENGTH,
          "expedited without a size: 4 bytes");
    CHECK(sdo(0x23u, 0x1000u, 0u, 1u) == 0x80 && abort_code() == LSVD_SDO_ABORT_READ_ONLY,
          "read-only");
    CHECK(sdo(0x23u, 0x4000u, 0u, 1u) == 0x80 && abort_code() == LSVD_SDO_ABORT_NO_OBJECT,
          "download to nothing");
    CHECK(sdo(0x2Fu, 0x2100u, 1u, 9u) == 0x80 && abort_code() == LSVD_SDO_ABORT_HIGH, "method 9");
    CHECK(sdo(0x2Fu, 0x2100u, 1u, 7u) == 0x80 && abort_code() == LSVD_SDO_ABORT_HIGH, "method 7");
    CHECK(sdo(0x2Fu, 0x2100u, 1u, 6u) == 0x60 && ctrl.config.method == LSVD_CTRL_SVF, "method 6");
    CHECK(sdo(0x2Fu, 0x2100u, 1u, 2u) == 0x60 && ctrl.config.method == LSVD_CTRL_DLSI, "method 2");
    CHECK(sdo(0x23u, 0x2100u, 3u, 0x7FC00000u) == 0x80 && abort_code() == LSVD_SDO_ABORT_RANGE,
          "gain NaN");
    CHECK(sdo(0x23u, 0x2100u, 3u, 0xBF800000u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LOW,
          "gain -1: below its range");
    CHECK(sdo(0x23u, 0x2100u, 3u, 0x7149F2CAu) == 0x80 && abort_code() == LSVD_SDO_ABORT_HIGH,
          "gain 1e30: above its range");
    CHECK(sdo(0x23u, 0x2101u, 1u, 0xBF800000u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LOW &&
              ctrl.config.robot.qdot_max[0] > LSVD_R(0.0),
          "joint 1 speed -1: refused, the previous limit stays");
    CHECK(sdo(0x23u, 0x2101u, 1u, 0u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LOW,
          "joint 1 speed 0: a limit is never turned off");
    CHECK(sdo(0x23u, 0x2100u, 8u, 0u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LOW,
          "tool speed 0: never off from the bus");
    CHECK(sdo(0x23u, 0x2100u, 8u, 0x40000000u) == 0x80 && abort_code() == LSVD_SDO_ABORT_HIGH,
          "tool speed 2 m/s: looser than the power-on 1 m/s");
    CHECK(sdo(0x23u, 0x2100u, 14u, 0x40A00000u) == 0x80 && abort_code() == LSVD_SDO_ABORT_MAX_MIN,
          "servo hard stop 5 below the lower threshold 17");
    CHECK(sdo(0x23u, 0x2102u, 4u, 0x41200000u) == 0x60 &&
              ctrl.config.robot.qddot_max[3] == LSVD_R(10.0) && node.settings_changes >= 1u,
          "joint 4 acceleration 10 rad/s2: tightened, counted");
    {
        const uint32_t changes = node.settings_changes;
        CHECK(sdo(0x23u, 0x2103u, 4u, 0x42C80000u) == 0x60 &&
                  ctrl.config.robot.qdddot_max[3] == LSVD_R(100.0) &&
                  node.settings_changes == changes + 1u,
              "joint 4 jerk 100 rad/s3: tightened, counted");
        CHECK(sdo(0x23u, 0x2103u, 4u, 0u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LOW,
              "joint 4 jerk 0: a limit is never turned off");
        CHECK(sdo(0x23u, 0x2103u, 4u, 0x45BB8000u) == 0x80 && abort_code() == LSVD_SDO_ABORT_HIGH &&
                  ctrl.config.robot.qdddot_max[3] == LSVD_R(100.0),
              "joint 4 jerk 6000 rad/s3: looser than the power-on 4890, the value kept");
        CHECK(sdo(0x23u, 0x2103u, 1u, 0xBF800000u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LOW &&
                  ctrl.config.robot.qdddot_max[0] > LSVD_R(0.0),
              "joint 1 jerk -1: refused, the previous limit stays");
        CHECK(node.settings_changes == changes + 1u, "the refused writes are not counted");
    }
}

/* Accepted settings: each lands in the controller's configuration. */
static void sdo_settings(void)
{
    CHECK(sdo(0x23u, 0x2100u, 3u, 0x41200000u) == 0x60 && ctrl.config.gain == LSVD_R(10.0),
          "gain 10");
    CHECK(sdo(0x23u, 0x2101u, 2u, 0x40000000u) == 0x60 &&
              ctrl.config.robot.qdot_max[1] == LSVD_R(2.0),
          "joint 2 speed 2 rad/s");
    CHECK(sdo(0x23u, 0x2100u, 4u, 2u) == 0x60 && ctrl.config.target_timeout_cycles == 2u,
          "timeout 2");
    CHECK(sdo(0x23u, 0x2100u, 4u, 7u) == 0x80 && abort_code() == LSVD_SDO_ABORT_HIGH &&
              ctrl.config.target_timeout_cycles == 2u,
          "timeout 7: longer than the power-on 3");
    {
        /* every REAL32 setting of 0x2100 written in pre-operational takes effect: 0.03125 (an
         * exact float, 0x3D000000) lands in the configuration field behind it */
        const real_t *fields[] = {&ctrl.config.eps,
                                  &ctrl.config.gain,
                                  NULL,
                                  &ctrl.config.target_jump_max,
                                  &ctrl.config.target_turn_max,
                                  &ctrl.config.step_max,
                                  &ctrl.config.tool_speed_max,
                                  &ctrl.config.tool_angular_speed_max,
                                  &ctrl.config.tool_accel_max,
                                  &ctrl.config.tool_angular_accel_max,
                                  &ctrl.config.wdls_lambda,
                                  &ctrl.config.servo_lower};
        uint8_t sub;
        for (sub = 2u; sub <= 13u; ++sub) {
            if (sub == 4u) {
                continue; /* the timeout, an integer: above */
            }
            CHECK(sdo(0x23u, 0x2100u, sub, 0x3D000000u) == 0x60 &&
                      *fields[sub - 2u] == LSVD_R(0.03125),
                  "a REAL32 setting written in pre-operational takes effect");
        }
        {
            /* and the methods' settings of 16..18: wdls eps, svf eps, svf lambda_max */
            const real_t *more[] = {&ctrl.config.wdls_eps, &ctrl.config.svf_eps,
                                    &ctrl.config.svf_lambda_max};
            for (sub = 16u; sub <= 18u; ++sub) {
                CHECK(sdo(0x23u, 0x2100u, sub, 0x3D000000u) == 0x60 &&
                          *more[sub - 16u] == LSVD_R(0.03125),
                      "setting 0x2100:%u written in pre-operational takes effect", sub);
            }
            CHECK(sdo(0x23u, 0x2100u, 17u, 0u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LOW,
                  "svf eps 0: below its range");
            CHECK(sdo(0x23u, 0x2100u, 18u, 0x40000000u) == 0x80 &&
                      abort_code() == LSVD_SDO_ABORT_HIGH,
                  "svf lambda_max 2: above its range");
            CHECK(sdo(0x23u, 0x2100u, 16u, 0u) == 0x60 && ctrl.config.wdls_eps == LSVD_R(0.0),
                  "wdls eps 0: the fixed lambda again");
        }
        /* the CLIK's order and gains (19..21): the order 1 or 2; with 2 the check refuses a
         * K_D whose error dynamics are unstable at the rate (kd dt < 2) */
        CHECK(sdo(0x2Fu, 0x2100u, 19u, 3u) == 0x80 && abort_code() == LSVD_SDO_ABORT_HIGH,
              "CLIK order 3");
        CHECK(sdo(0x2Fu, 0x2100u, 19u, 0u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LOW,
              "CLIK order 0");
        CHECK(sdo(0x2Fu, 0x2100u, 19u, 2u) == 0x60 && ctrl.config.clik_order == 2u, "CLIK order 2");
        CHECK(sdo(0x23u, 0x2100u, 20u, 0x43960000u) == 0x60 && ctrl.config.kp == LSVD_R(300.0),
              "K_P 300");
        CHECK(sdo(0x23u, 0x2100u, 21u, 0x43960000u) == 0x80 &&
                  abort_code() == LSVD_SDO_ABORT_HIGH && ctrl.config.kd != LSVD_R(300.0),
              "K_D 300: unstable at 140 Hz");
        CHECK(sdo(0x23u, 0x2100u, 21u, 0x41F00000u) == 0x60 && ctrl.config.kd == LSVD_R(30.0),
              "K_D 30");
        CHECK(sdo(0x40u, 0x2100u, 19u, 0u) == 0x4F && payload() == 2u, "the order read back");
        CHECK(sdo(0x40u, 0x2100u, 21u, 0u) == 0x43 && payload() == 0x41F00000u, "K_D read back");
        CHECK(sdo(0x2Fu, 0x2100u, 19u, 1u) == 0x60 && ctrl.config.clik_order == 1u,
              "CLIK order 1 again");
        CHECK(ctrl.params.eps == LSVD_R(0.03125), "the new eps reaches the inverse's params");
        CHECK(sdo(0x23u, 0x2100u, 2u, 0xBF800000u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LOW &&
                  ctrl.initialised && ctrl.config.eps == LSVD_R(0.03125),
              "eps -1 refused: the controller keeps the old eps");
    }
    CHECK(sdo(0x23u, 0x2100u, 4u, 0u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LOW,
          "timeout 0: below the range");
    CHECK(sdo(0x2Fu, 0x1019u, 0u, 1u) == 0x80 && abort_code() == LSVD_SDO_ABORT_RANGE,
          "0x1019 = 1");
    CHECK(sdo(0x2Fu, 0x1019u, 0u, 5u) == 0x60 && node.sync.overflow == 5u, "0x1019 = 5");
    node.emcy.error_count = 2u;
    CHECK(sdo(0x2Fu, 0x1003u, 0u, 1u) == 0x80 && abort_code() == LSVD_SDO_ABORT_HIGH,
          "0x1003 takes only 0");
    CHECK(sdo(0x2Fu, 0x1003u, 0u, 0u) == 0x60 && node.emcy.error_count == 0u, "0x1003 cleared");
}

/* What the device state allows: settings at rest and not operational, the heartbeat's rule. */
static void sdo_state_rules(void)
{
    ctrl.status.qdot[2] = LSVD_R(0.5); /* the arm still stopping (test_stops: the real one) */
    CHECK(sdo(0x23u, 0x2100u, 3u, 0x41200000u) == 0x80 && abort_code() == LSVD_SDO_ABORT_STATE &&
              ctrl.config.gain != LSVD_R(10.0),
          "settings only with the arm at rest");
    ctrl.status.qdot[2] = LSVD_R(0.0);
    nmt(LSVD_NMT_START, 1u);
    CHECK(sdo(0x23u, 0x2100u, 3u, 0x41200000u) == 0x80 && abort_code() == LSVD_SDO_ABORT_STATE,
          "settings only when not operational");
    CHECK(sdo(0x2Bu, 0x1017u, 0u, 0u) == 0x80 && abort_code() == LSVD_SDO_ABORT_STATE &&
              sdo(0x2Bu, 0x1017u, 0u, 51u) == 0x80 && abort_code() == LSVD_SDO_ABORT_STATE &&
              node.nmt.heartbeat_ms == 50u,
          "operational: no heartbeat of 0, nor a longer period");
    CHECK(sdo(0x2Bu, 0x1017u, 0u, 50u) == 0x60 && sdo(0x2Bu, 0x1017u, 0u, 40u) == 0x60 &&
              node.nmt.heartbeat_ms == 40u,
          "operational: the same period, or a shorter one");
    node.nmt.heartbeat_ms = 0u;
    CHECK(sdo(0x2Bu, 0x1017u, 0u, 0u) == 0x60 && sdo(0x2Bu, 0x1017u, 0u, 200u) == 0x60 &&
              node.nmt.heartbeat_ms == 200u,
          "operational without a heartbeat: any period");
    CHECK(sdo(0xA0u, 0x1000u, 0u, 0u) == 0x80 && abort_code() == LSVD_SDO_ABORT_COMMAND,
          "block download");
    CHECK(sdo(0xE0u, 0x1000u, 0u, 0u) == 0x80 && abort_code() == LSVD_SDO_ABORT_COMMAND,
          "command 7");
    CHECK(sdo(0x00u, 0x1000u, 0u, 0u) == 0x80 && abort_code() == LSVD_SDO_ABORT_COMMAND,
          "a segment with no transfer");
    CHECK(sdo(0x60u, 0x1000u, 0u, 0u) == 0x80 && abort_code() == LSVD_SDO_ABORT_COMMAND,
          "an upload segment with no transfer");
    {
        const uint8_t seven[7] = {0x40u, 0u, 0x10u, 0u, 0u, 0u, 0u};
        (void)rx(0x601u, 7u, seven, 0u);
        CHECK(rejected(LSVD_REJECT_WRONG_LENGTH) == 1u && sent(0x581u) == NULL, "a short request");
    }
    nmt(LSVD_NMT_STOP, 1u);
    CHECK(sdo(0x40u, 0x1000u, 0u, 0u) == -1 && rejected(LSVD_REJECT_NOT_OPERATIONAL) == 1u,
          "no SDO when stopped");
    nmt(LSVD_NMT_PRE_OPERATIONAL, 1u);
    CHECK(sdo(0x2Bu, 0x1017u, 0u, 0u) == 0x60 && node.nmt.heartbeat_ms == 0u,
          "pre-operational: 0x1017 = 0 switches the heartbeat off");
}

/* Segmented transfers, their aborts and their timeout. */
static void sdo_segmented(void)
{
    /* segmented download of the gain: initiate with a size of 4, one last segment */
    CHECK(sdo(0x21u, 0x2100u, 3u, 4u) == 0x60 && node.sdo.state == 1u, "initiate segmented");
    CHECK(sdo(0x07u, 0x0000u, 0x00u, 0x41u) == 0x20 && ctrl.config.gain == LSVD_R(8.0),
          "one segment: 00 00 00 41 = 8.0");
    CHECK(sdo(0x21u, 0x2100u, 3u, 4u) == 0x60 && sdo(0x1Bu, 0u, 0u, 0u) == 0x80 &&
              abort_code() == LSVD_SDO_ABORT_TOGGLE,
          "toggle bit not alternated");
    CHECK(sdo(0x21u, 0x2100u, 3u, 4u) == 0x60 && sdo(0x01u, 0u, 0u, 0u) == 0x80 &&
              abort_code() == LSVD_SDO_ABORT_LENGTH,
          "7 bytes for a size of 4");
    CHECK(sdo(0x21u, 0x2100u, 3u, 0u) == 0x60 && sdo(0x00u, 0u, 0u, 0u) == 0x20 &&
              sdo(0x10u, 0u, 0u, 0u) == 0x30 && sdo(0x00u, 0u, 0u, 0u) == 0x20 &&
              sdo(0x10u, 0u, 0u, 0u) == 0x30 && sdo(0x00u, 0u, 0u, 0u) == 0x80 &&
              abort_code() == LSVD_SDO_ABORT_LENGTH,
          "segments past the buffer");
    CHECK(sdo(0x20u, 0x2100u, 3u, 0u) == 0x60 && sdo(0x07u, 0u, 0u, 0u) == 0x80 &&
              abort_code() == LSVD_SDO_ABORT_LOW,
          "no size given: the last segment's 4 bytes, gain 0");
    CHECK(sdo(0x21u, 0x2100u, 3u, 99u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LENGTH,
          "a size past the buffer");
    CHECK(sdo(0x21u, 0x1000u, 0u, 4u) == 0x80 && abort_code() == LSVD_SDO_ABORT_READ_ONLY,
          "segmented to read-only");
    CHECK(sdo(0x21u, 0x3000u, 0u, 4u) == 0x80 && abort_code() == LSVD_SDO_ABORT_NO_OBJECT,
          "segmented to nothing");
    /* segmented upload, then a wrong toggle, then a timeout */
    CHECK(sdo(0x40u, 0x1008u, 0u, 0u) == 0x41 && sdo(0x70u, 0u, 0u, 0u) == 0x80 &&
              abort_code() == LSVD_SDO_ABORT_TOGGLE,
          "upload segment toggle");
    CHECK(sdo(0x40u, 0x1008u, 0u, 0u) == 0x41, "upload again");
    (void)process(now + 500000u);
    CHECK(sent(0x581u) == NULL, "still within the SDO timeout");
    (void)process(now + 2000000u);
    CHECK(sent(0x581u) && sent(0x581u)->data[0] == 0x80u && abort_code() == LSVD_SDO_ABORT_TIMEOUT,
          "the SDO timeout");
}

/* The force settings (0x2400), the tare (0x2401) and the hybrid law (0x2402): each reaches the
 * configuration, the hybrid law only whole and within its stability bound, the tare only at
 * rest after a reading, and a new setting keeps the tare. */
static void sdo_force_settings(void)
{
    const double deg[6] = {10.0, 110.0, -70.0, 20.0, 40.0, 10.0};
    real_t q[6];
    real_t next[6];
    real_t f[6] = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(5.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
    int i;
    for (i = 0; i < 6; ++i) {
        q[i] = (real_t)(deg[i] * 0.017453292519943295);
    }
    CHECK(sdo(0x23u, 0x2400u, 1u, 0x3F800000u) == 0x60 &&
              ctrl.config.force.tool_mass == LSVD_R(1.0),
          "tool mass 1 kg");
    CHECK(sdo(0x23u, 0x2400u, 6u, 0x42C80000u) == 0x60 &&
              ctrl.config.force.force_max == LSVD_R(100.0),
          "force limit 100 N");
    CHECK(sdo(0x23u, 0x2400u, 12u, 1u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LOW,
          "frozen after 1 sample: below its range");
    CHECK(sdo(0x23u, 0x2400u, 12u, 5u) == 0x60 && ctrl.config.force.frozen_cycles == 5u,
          "frozen after 5");
    CHECK(sdo(0x40u, 0x2400u, 12u, 0u) == 0x43 && payload() == 5u, "frozen read back");
    CHECK(sdo(0x2Fu, 0x2402u, 1u, 4u) == 0x80 && abort_code() == LSVD_SDO_ABORT_LOW,
          "the hybrid law without its settings");
    {
        const uint32_t hybrid[6] = {0x41200000u, 0x3A83126Fu, 0x47C35000u,
                                    0x3C23D70Au, 0x40000000u, 0x3F000000u};
        uint8_t sub;
        for (sub = 5u; sub <= 10u; ++sub) {
            CHECK(sdo(0x23u, 0x2402u, sub, hybrid[sub - 5u]) == 0x60, "hybrid %u", sub);
        }
    }
    CHECK(sdo(0x23u, 0x2402u, 11u, 3u) == 0x60 && ctrl.config.hybrid.release_cycles == 3u,
          "release after 3");
    CHECK(sdo(0x2Fu, 0x2402u, 1u, 4u) == 0x60 && ctrl.config.hybrid.select == 4u, "z selected");
    CHECK(sdo(0x2Fu, 0x2402u, 2u, 1u) == 0x60 && ctrl.config.hybrid.frame == 1u, "world frame");
    CHECK(sdo(0x40u, 0x2402u, 1u, 0u) == 0x4F && payload() == 4u, "select read back");
    CHECK(sdo(0x40u, 0x2402u, 2u, 0u) == 0x4F && payload() == 1u, "frame read back");
    CHECK(sdo(0x40u, 0x2402u, 11u, 0u) == 0x43 && payload() == 3u, "release read back");
    CHECK(sdo(0x23u, 0x2402u, 6u, 0x3AC49BA6u) == 0x80 && abort_code() == LSVD_SDO_ABORT_HIGH,
          "K_f 1.5e-3 against 1e5 N/m at 140 Hz: unstable");
    CHECK(sdo(0x23u, 0x2401u, 0u, 1u) == 0x80, "the tare takes only \"tare\"");
    CHECK(sdo(0x23u, 0x2401u, 0u, 0x65726174u) == 0x60 && ctrl.force.tare_pending,
          "no reading to tare yet: the first one is");
    (void)lsvd_controller_step(&ctrl, q, next, f);
    CHECK(sdo(0x23u, 0x2401u, 0u, 0x65726174u) == 0x60 && ctrl.force.bias[2] != LSVD_R(0.0),
          "tared at rest");
    CHECK(sdo(0x40u, 0x2401u, 0u, 0u) == 0x43 && payload() == 0x65726174u, "tare reads back");
    ctrl.status.qdot[0] = LSVD_R(0.1); /* the arm moving */
    CHECK(sdo(0x23u, 0x2401u, 0u, 0x65726174u) == 0x80 && abort_code() == LSVD_SDO_ABORT_STATE,
          "no tare while moving");
    ctrl.status.qdot[0] = LSVD_R(0.0);
    {
        const real_t bias = ctrl.force.bias[2];
        CHECK(sdo(0x23u, 0x2400u, 5u, 0x41200000u) == 0x60 && ctrl.force.bias[2] == bias &&
                  ctrl.config.force.filter_hz == LSVD_R(10.0),
              "a new setting keeps the tare");
    }
    /* back to no force settings */
    CHECK(sdo(0x2Fu, 0x2402u, 1u, 0u) == 0x60 && sdo(0x2Fu, 0x2402u, 2u, 0u) == 0x60 &&
              sdo(0x23u, 0x2400u, 12u, 0u) == 0x60 && sdo(0x23u, 0x2400u, 6u, 0u) == 0x60 &&
              sdo(0x23u, 0x2400u, 5u, 0u) == 0x60 && sdo(0x23u, 0x2400u, 1u, 0u) == 0x60,
          "the force settings off again");
}

static void test_sdo_transfers_and_aborts(void)
{
    sdo_refusals();
    sdo_settings();
    sdo_force_settings();
    sdo_state_rules();
    sdo_segmented();
}

/* The services' shared base: the frame queue drops and counts what finds it full, and a timer
 * already due reports 0. */
static void test_service_base(void)
{
    lsvd_can_frame storage[2];
    lsvd_frame_queue q;
    lsvd_can_frame f;
    uint32_t next = 100u;
    int i;
    memset(&f, 0, sizeof f);
    lsvd_frame_queue_init(&q, storage, 2u);
    for (i = 0; i < 3; ++i) {
        f.id = (uint32_t)i;
        lsvd_frame_queue_push(&q, &f);
    }
    CHECK(q.count == 2u && q.dropped == 1u, "two frames kept, the third dropped and counted");
    CHECK(lsvd_frame_queue_pop(&q, &f) == 1 && f.id == 0u && lsvd_frame_queue_pop(&q, &f) == 1 &&
              f.id == 1u && lsvd_frame_queue_pop(&q, &f) == 0 && f.id == 1u,
          "oldest first, then empty");
    lsvd_next_due(&next, 500u, 400u);
    CHECK(next == 0u, "a timer due already: 0");
    lsvd_next_due(&next, 500u, 900u);
    CHECK(next == 0u, "a later one leaves the sooner");
}

/* The integration's access to the dictionary: an error code of error.h for every refusal, the
 * abort code the SDO server would answer beside it. */
static void test_od_access_api(void)
{
    const uint8_t minus_one[4] = {0x00u, 0x00u, 0x80u, 0xBFu}; /* REAL32 -1 */
    const uint8_t huge[4] = {0xCAu, 0xF2u, 0x49u, 0x71u};      /* REAL32 1e30 */
    const uint8_t five[4] = {0x00u, 0x00u, 0xA0u, 0x40u};      /* REAL32 5 */
    const uint8_t nan[4] = {0x00u, 0x00u, 0xC0u, 0x7Fu};
    const uint8_t ten[4] = {0x00u, 0x00u, 0x20u, 0x41u};
    const uint8_t one[1] = {1u};
    uint8_t data[8];
    size_t len = 0u;
    uint32_t abort = 0u;
    start_node();
    CHECK(lsvd_node_od_write(&node, 0x2100u, 3u, minus_one, 4u, &abort) == LSVD_ERR_SETTING_LOW &&
              abort == LSVD_SDO_ABORT_LOW,
          "gain -1: below its range");
    CHECK(lsvd_node_od_write(&node, 0x2100u, 3u, huge, 4u, &abort) == LSVD_ERR_SETTING_HIGH &&
              abort == LSVD_SDO_ABORT_HIGH,
          "gain 1e30: above its range");
    CHECK(lsvd_node_od_write(&node, 0x2100u, 14u, five, 4u, &abort) == LSVD_ERR_SETTING_ORDER &&
              abort == LSVD_SDO_ABORT_MAX_MIN,
          "servo hard stop below the lower threshold");
    CHECK(lsvd_node_od_write(&node, 0x2100u, 3u, one, 1u, &abort) == LSVD_ERR_LENGTH &&
              abort == LSVD_SDO_ABORT_LENGTH,
          "one byte for a REAL32");
    CHECK(lsvd_node_od_write(&node, 0x2100u, 3u, nan, 4u, &abort) == LSVD_ERR_RANGE &&
              abort == LSVD_SDO_ABORT_RANGE,
          "gain NaN");
    CHECK(lsvd_node_od_write(&node, 0x4000u, 0u, one, 1u, &abort) == LSVD_ERR_ARGUMENT &&
              abort == LSVD_SDO_ABORT_NO_OBJECT,
          "write to nothing");
    CHECK(lsvd_node_od_write(&node, 0x1000u, 0u, ten, 4u, &abort) == LSVD_ERR_ARGUMENT &&
              abort == LSVD_SDO_ABORT_READ_ONLY,
          "read-only");
    CHECK(lsvd_node_od_write(&node, 0x2100u, 3u, ten, 4u, &abort) == LSVD_OK && abort == 0u &&
              ctrl.config.gain == LSVD_R(10.0),
          "gain 10: written");
    CHECK(lsvd_node_od_read(&node, 0x2100u, 3u, data, sizeof data, &len, &abort) == LSVD_OK &&
              abort == 0u && len == 4u && memcmp(data, ten, 4u) == 0,
          "and read back");
    CHECK(lsvd_node_od_read(&node, 0x1018u, 9u, data, sizeof data, &len, &abort) ==
                  LSVD_ERR_ARGUMENT &&
              abort == LSVD_SDO_ABORT_NO_SUBINDEX,
          "read of no subindex");
    abort = 7u;
    CHECK(lsvd_node_od_write(NULL, 0x2100u, 3u, ten, 4u, &abort) == LSVD_ERR_ARGUMENT &&
              lsvd_node_od_write(&node, 0x2100u, 3u, NULL, 4u, &abort) == LSVD_ERR_ARGUMENT &&
              lsvd_node_od_write(&node, 0x2100u, 3u, ten, 4u, NULL) == LSVD_ERR_ARGUMENT &&
              lsvd_node_od_read(NULL, 0x1000u, 0u, data, 8u, &len, &abort) == LSVD_ERR_ARGUMENT &&
              lsvd_node_od_read(&node, 0x1000u, 0u, NULL, 8u, &len, &abort) == LSVD_ERR_ARGUMENT &&
              lsvd_node_od_read(&node, 0x1000u, 0u, data, 8u, NULL, &abort) == LSVD_ERR_ARGUMENT &&
              lsvd_node_od_read(&node, 0x1000u, 0u, data, 8u, &len, NULL) == LSVD_ERR_ARGUMENT &&
              abort == 7u,
          "NULL pointers: refused, nothing written");
    CHECK(lsvd_node_status_state(NULL, 0) == LSVD_ERR_ARGUMENT, "status state of NULL");
}

/* lsvd_node_process tells when the node next needs it: the value is the time until the next
 * heartbeat, the end of a reset or an SDO transfer's timeout, and at that time the frame is due;
 * a moment earlier it is not. */
static void test_timers(void)
{
    uint32_t next;
    uint64_t t;
    start_node(); /* at now: the boot-up, the next heartbeat 100 ms later */
    next = process(now);
    CHECK(next == 100000u && n_out == 0, "the first heartbeat is one period away");
    next = process(now + 40000u);
    CHECK(next == 60000u && n_out == 0, "and a little nearer later");
    t = now + 100000u - 1u;
    CHECK(process(t) == 1u && n_out == 0, "not due a microsecond before");
    next = process(t + 1u);
    CHECK(n_out == 1 && out[0].id == 0x701u && next == 100000u,
          "at the time reported: the heartbeat, and the next one a period on");
    t += 1u;
    {
        uint32_t sooner = 5u;
        CHECK(lsvd_node_process(&node, t + 10u, &sooner) == LSVD_OK && sooner == 5u,
              "a caller's shorter wait stays as it is");
        drain();
    }
    CHECK(sdo(0x2Bu, 0x1017u, 0u, 50u) == 0x60, "0x1017 = 50");
    CHECK(process(now) == 50000u, "a new period counts from its write");
    CHECK(sdo(0x2Bu, 0x1017u, 0u, 0u) == 0x60 && process(now) == UINT32_MAX && n_out == 0,
          "no heartbeat: nothing is due");
    /* a segmented upload (0x1008) begun at now: its timeout is the one event */
    CHECK(sdo(0x40u, 0x1008u, 0u, 0u) == 0x41, "a segmented upload begins");
    next = process(now + 300000u);
    CHECK(next == LSVD_SDO_TIMEOUT_US + 1u - 300000u && n_out == 0,
          "the transfer's timeout is reported");
    CHECK(process(now + LSVD_SDO_TIMEOUT_US) == 1u && sent(0x581u) == NULL,
          "idle for exactly the timeout: not yet");
    next = process(now + LSVD_SDO_TIMEOUT_US + 1u);
    CHECK(sent(0x581u) && abort_code() == LSVD_SDO_ABORT_TIMEOUT && next == UINT32_MAX,
          "at the time reported: the abort, and then nothing is due");
    /* with a heartbeat and a transfer, the sooner of the two */
    CHECK(sdo(0x2Bu, 0x1017u, 0u, 2000u) == 0x60 && sdo(0x40u, 0x1008u, 0u, 0u) == 0x41 &&
              process(now) == LSVD_SDO_TIMEOUT_US + 1u,
          "the timeout before a heartbeat two seconds away");
    /* a reset: its end, then the boot-up and the heartbeat's period from there */
    nmt(LSVD_NMT_RESET_COMMUNICATION, 1u);
    next = process(now + 1000u);
    CHECK(next == LSVD_NODE_RESET_US - 1000u && n_out == 0, "the end of the reset is reported");
    CHECK(process(now + LSVD_NODE_RESET_US - 1u) == 1u && n_out == 0, "still off the bus");
    next = process(now + LSVD_NODE_RESET_US);
    CHECK(n_out == 1 && out[0].id == 0x701u && out[0].data[0] == 0u && next == 100000u,
          "at its end: the boot-up, the power-on period, the transfer gone");
}

/* The node's own traffic first: SDO requests with no pop in between fill the SDO answers' queue
 * and no more; the EMCY, PDOs and heartbeat queued after them still go out, and first. */
static void test_own_traffic_first(void)
{
    const real_t q[6] = {LSVD_R(0.0), LSVD_R(2.0), LSVD_R(-1.0),
                         LSVD_R(0.0), LSVD_R(0.3), LSVD_R(0.0)};
    static const uint32_t own[10] = {0x081u, 0x181u, 0x281u, 0x381u, 0x481u,
                                     0x1C1u, 0x2C1u, 0x3C1u, 0x4C1u, 0x701u};
    lsvd_can_frame req;
    int i;
    int in_order = 1;
    start_node();
    nmt(LSVD_NMT_START, 1u);
    memset(&req, 0, sizeof req);
    req.id = 0x601u;
    req.len = 8u;
    req.data[0] = 0x40u; /* upload 0x1000 */
    req.data[2] = 0x10u;
    for (i = 0; i < 100; ++i) {
        (void)lsvd_node_receive(&node, &req, 0u, now);
    }
    CHECK(node.sdo_out.count == LSVD_NODE_SDO_QUEUE &&
              node.sdo_out.dropped == 100u - LSVD_NODE_SDO_QUEUE && node.out.dropped == 0u &&
              node.sdo.requests == 100u,
          "100 requests: 8 answers queued, 92 dropped and counted");
    lsvd_node_stall(&node, 80u);
    lsvd_node_cycle_begin(&node, 1u);
    lsvd_node_cycle_end(&node, q, LSVD_CTRL_OK, 1500u);
    (void)process(now + 100000u);
    for (i = 0; i < n_out; ++i) {
        in_order = in_order && out[i].id == (i < 10 ? own[i] : 0x581u);
    }
    CHECK(n_out == 10 + (int)LSVD_NODE_SDO_QUEUE && in_order && node.out.dropped == 0u,
          "the EMCY, the eight PDOs and the heartbeat first, then the eight answers");
    CHECK(sdo(0x40u, 0x2200u, 14u, 0u) == 0x43 && payload() == 92u &&
              sdo(0x40u, 0x2200u, 12u, 0u) == 0x43 && payload() == 0u,
          "0x2200:14 SDO answers not sent, 0x2200:12 frames not sent");
    CHECK(sdo(0x40u, 0x2200u, 0u, 0u) == 0x4F && payload() == 16u, "0x2200 up to sub 16");
}

/* An expedited SDO download of a 4-byte or 1-byte value; the abort code (0: taken). */
static uint32_t put32(uint16_t index, uint8_t sub, uint32_t v)
{
    return sdo(0x23u, index, sub, v) == 0x60 ? 0u : abort_code();
}
static uint32_t put8(uint16_t index, uint8_t sub, uint8_t v)
{
    return sdo(0x2Fu, index, sub, v) == 0x60 ? 0u : abort_code();
}

/* The PDO mappings by CiA 301's procedure (pdo.h): what the firmware serves, what it refuses, the
 * frames of a new mapping; the COB-ID EMCY. */
/* The wrench's INTEGER16s (0x2004): rounded, saturating at the type's ends, 0 for NaN. */
static void test_wrench_values(void)
{
    const real_t q[6] = {LSVD_R(0.0)};
    const uint32_t status[8] = {0u};
    const real_t wrench[6] = {(real_t)NAN, LSVD_R(1e6),   LSVD_R(-1e6),
                              LSVD_R(0.5), LSVD_R(-0.25), LSVD_R(1.0)};
    lsvd_can_frame storage[16];
    lsvd_frame_queue queue;
    lsvd_tpdo tpdo;
    lsvd_frame_queue_init(&queue, storage, 16u);
    lsvd_tpdo_init(&tpdo, 1u);
    CHECK(lsvd_tpdo_cycle(&tpdo, q, status, wrench, &queue) == LSVD_OK, "a cycle");
    CHECK(lsvd_tpdo_value(&tpdo, 0x2004u, 1u) == 0 &&
              lsvd_tpdo_value(&tpdo, 0x2004u, 2u) == 32767 &&
              lsvd_tpdo_value(&tpdo, 0x2004u, 3u) == -32768,
          "NaN is 0, beyond the range saturates");
    CHECK(lsvd_tpdo_value(&tpdo, 0x2004u, 4u) == 512 &&
              lsvd_tpdo_value(&tpdo, 0x2004u, 5u) == -256 &&
              lsvd_tpdo_value(&tpdo, 0x2004u, 6u) == 1024,
          "torques in 2^-10 N m");
}

static void test_pdo_mappings(void)
{
    const real_t q[6] = {LSVD_R(0.5), LSVD_R(-1.0), LSVD_R(0.25),
                         LSVD_R(0.0), LSVD_R(0.3),  LSVD_R(-0.125)};
    const uint8_t five[7] = {9u, 0u, 0u, 0u, 0u, 0u, 0u};
    lsvd_pdo_map m;
    start_node();
    CHECK(put8(0x1A00u, 0u, 0u) == LSVD_SDO_ABORT_STATE, "the mapping of an enabled PDO");
    CHECK(put32(0x1800u, 1u, 0x80000181u) == 0u && sdo(0x40u, 0x1800u, 1u, 0u) == 0x43 &&
              payload() == 0x80000181u,
          "disabled");
    CHECK(put32(0x1A00u, 1u, 0x20010120u) == LSVD_SDO_ABORT_STATE, "an entry while sub 0 is 3");
    CHECK(put8(0x1A00u, 0u, 0u) == 0u, "sub 0 = 0");
    CHECK(put32(0x1A00u, 1u, 0x20030220u) == LSVD_SDO_ABORT_NO_MAP &&
              put32(0x1A00u, 1u, 0x20010110u) == LSVD_SDO_ABORT_NO_MAP &&
              put32(0x1A00u, 1u, 0x21000320u) == LSVD_SDO_ABORT_NO_MAP,
          "a target object, a wrong length, a setting: cannot be mapped");
    CHECK(put32(0x1A00u, 1u, 0x20010120u) == 0u && put32(0x1A00u, 2u, 0x20010220u) == 0u &&
              put32(0x1A00u, 3u, 0x20010320u) == 0u &&
              put8(0x1A00u, 0u, 3u) == LSVD_SDO_ABORT_MAP_LENGTH,
          "three INTEGER32s are 12 bytes");
    CHECK(put32(0x1A00u, 2u, 0u) == 0u && put8(0x1A00u, 0u, 2u) == LSVD_SDO_ABORT_NO_MAP,
          "an entry cleared cannot be counted");
    CHECK(put8(0x1A00u, 0u, 9u) == LSVD_SDO_ABORT_HIGH, "more than 8 entries");
    CHECK(put8(0x1A00u, 0u, 1u) == 0u && put32(0x1800u, 1u, 0x181u) == 0u, "q1 alone, enabled");
    CHECK(put32(0x1800u, 1u, 0x185u) == LSVD_SDO_ABORT_RANGE &&
              put32(0x1800u, 1u, 0xA0000181u) == LSVD_SDO_ABORT_RANGE &&
              put32(0x1800u, 1u, 0x40000181u) == 0u,
          "another identifier, an extended frame: refused; bit 30 ignored");
    CHECK(put32(0x1801u, 1u, 0x80000281u) == 0u && put8(0x1A02u, 0u, 0u) == LSVD_SDO_ABORT_STATE &&
              put32(0x1A02u, 1u, 0x20010120u) == LSVD_SDO_ABORT_STATE,
          "TPDO2 disabled; TPDO3 is not");
    CHECK(put32(0x1805u, 1u, 0x800002C1u) == 0u && put8(0x1A05u, 0u, 0u) == 0u &&
              put32(0x1805u, 1u, 0x2C1u) == 0u,
          "TPDO6 enabled with nothing mapped");
    /* RPDO4 and RPDO5 disabled, RPDO1 without the counter refused */
    CHECK(put32(0x1403u, 1u, 0x80000501u) == 0u && put32(0x1404u, 1u, 0x80000241u) == 0u,
          "RPDO4, RPDO5 disabled");
    CHECK(put32(0x1400u, 1u, 0x80000201u) == 0u && put8(0x1600u, 0u, 0u) == 0u &&
              put32(0x1600u, 1u, 0x20010120u) == LSVD_SDO_ABORT_NO_MAP &&
              put32(0x1600u, 1u, 0x20030220u) == 0u &&
              put8(0x1600u, 0u, 2u) == LSVD_SDO_ABORT_INCOMPATIBLE,
          "an RPDO maps neither a joint nor anything without the counter");
    CHECK(put32(0x1600u, 1u, 0x20030108u) == 0u && put8(0x1600u, 0u, 3u) == 0u &&
              put8(0x1600u, 0u, 0u) == 0u && put32(0x1400u, 1u, 0x201u) == 0u,
          "RPDO1 enabled with nothing mapped");
    CHECK(sdo(0x23u, 0x2003u, 2u, 5u) == 0x80 && abort_code() == LSVD_SDO_ABORT_STATE,
          "a target object is not written by SDO");
    CHECK(put32(0x1014u, 0u, 0x85u) == LSVD_SDO_ABORT_RANGE &&
              put32(0x1014u, 0u, 0x80000081u) == 0u && sdo(0x40u, 0x1014u, 0u, 0u) == 0x43 &&
              payload() == 0x80000081u,
          "0x1014: bit 31 alone");
    nmt(LSVD_NMT_START, 1u);
    CHECK(put8(0x1600u, 0u, 0u) == LSVD_SDO_ABORT_STATE, "not while operational");
    (void)rx(0x201u, 0u, NULL, 0u);
    CHECK(rejected(LSVD_REJECT_WRONG_LENGTH) == 1u, "an RPDO that maps nothing");
    (void)rx(0x501u, 7u, five, 0u);
    CHECK(rejected(LSVD_REJECT_UNKNOWN_IDENTIFIER) == 1u, "a disabled RPDO's frame");
    {
        /* a target from RPDO2 and RPDO3 alone: x 0 (no RPDO maps it), y and z, no feed-forward */
        uint8_t d[7] = {4u, 0u, 0u, 0xE0u, 0xFFu, 0x00u, 0x40u}; /* y = -2^-3 m, qy = 0.5 */
        (void)rx(0x301u, 7u, d, 0u);
        d[3] = 0u; /* z = 1 m, qz = 0 */
        d[4] = 1u;
        d[5] = 0u;
        d[6] = 0u;
        (void)rx(0x401u, 7u, d, 0u);
        CHECK(node.rpdo.last[0] == 4 && node.rpdo.last[1] == 0 && node.rpdo.last[2] == -2097152 &&
                  node.rpdo.last[3] == 16777216 && node.rpdo.last[5] == 16384 &&
                  node.rpdo.last[7] == 0,
              "joined from two RPDOs, the rest 0");
    }
    lsvd_node_cycle_begin(&node, 2u);
    lsvd_node_cycle_end(&node, q, LSVD_CTRL_OK, 1500u);
    drain();
    CHECK(sent(0x181u) && sent(0x181u)->len == 4u && sent(0x181u)->data[3] == 0x00u &&
              sent(0x181u)->data[2] == 0x80u && sent(0x281u) == NULL && sent(0x381u) &&
              sent(0x081u) == NULL,
          "TPDO1 sends q1 alone, TPDO2 nothing; no EMCY while 0x1014 disables it");
    CHECK(sdo(0x40u, 0x2001u, 1u, 0u) == 0x43 && payload() == 0x00800000u &&
              sdo(0x40u, 0x2002u, 2u, 0u) == 0x4B && payload() == 2u,
          "0x2001:1 and 0x2002:2 by SDO: the cycle's");
    CHECK(sent(0x2C1u) == NULL, "TPDO6, which maps nothing, is not sent");
    (void)rx(0x1C1u, 6u, five, 0u);
    (void)rx(0x281u, 7u, five, 0u);
    (void)rx(0x701u, 1u, five, 0u);
    (void)rx(0x081u, 5u, five, 0u);
    CHECK(rejected(LSVD_REJECT_IDENTIFIER_CONFLICT) == 3u &&
              rejected(LSVD_REJECT_UNKNOWN_IDENTIFIER) == 2u,
          "our TPDO5, heartbeat and EMCY from another; a disabled TPDO's identifier is not ours");
    nmt(0x82u, 1u); /* reset communication: the defaults */
    (void)process(now + LSVD_NODE_RESET_US);
    CHECK(node.tpdo.map[0].count == 3u && node.tpdo.map[1].cob_id == 0x281u &&
              node.rpdo.map[3].cob_id == 0x501u && node.emcy.cob_id == 0x81u,
          "reset communication restores the PDOs and 0x1014");
    /* the API's own refusals, which the dictionary's range keeps from the bus */
    memset(&m, 0, sizeof m);
    m.cob_id = LSVD_PDO_NOT_VALID;
    CHECK(lsvd_pdo_write_count(&m, false, 9u) == LSVD_SDO_ABORT_MAP_LENGTH, "9 entries");
    CHECK(lsvd_pdo_write_entry(&m, false, 1u, 0x20020108u) == 0u &&
              lsvd_pdo_write_count(&m, false, 1u) == 0u && m.length == 1u,
          "the counter alone: one byte");
    CHECK(lsvd_emcy_set_cob_id(&node.emcy, 0x20000081u) == LSVD_ERR_RANGE, "EMCY extended");
}

/* A node whose controller follows its own path: no target to wait for. */
static void test_path_source(void)
{
    lsvd_controller_config cfg;
    lsvd_controller_config_init(&cfg, "irb2000");
    lsvd_controller_init(&ctrl, &cfg);
    lsvd_node_init(&node, &ctrl, 1u, NULL, 0u);
    drain();
    nmt(LSVD_NMT_START, 1u);
    CHECK(lsvd_node_status_state(&node, 0) == LSVD_STATE_TRACKING, "a path: tracking");
}

/* What no frame can produce but the API allows: a fault code outside the controller's range, a
 * negative code, a refusal the node has no reason for; and the EMCY history read back by SDO. */
static void test_defensive_paths(void)
{
    real_t q[6] = {LSVD_R(0.0), LSVD_R(2.0944), LSVD_R(-1.0472),
                   LSVD_R(0.0), LSVD_R(0.3),    LSVD_R(0.0)};
    const real_t p[3] = {LSVD_R(0.0), LSVD_R(0.9), LSVD_R(0.5)};
    const real_t quat[3] = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
    const real_t v[6] = {LSVD_R(0.0)};
    const lsvd_can_frame *f;
    uint32_t before;
    start_node();
    nmt(LSVD_NMT_START, 1u);
    lsvd_node_cycle_begin(&node, 1u);
    lsvd_node_cycle_end(&node, q, LSVD_CTRL_FAULT_COUNT + 3, 1500u);
    drain();
    f = sent(0x081u);
    CHECK(f != NULL &&
              ((uint32_t)f->data[0] | (uint32_t)f->data[1] << 8) == LSVD_EMCY_INVALID_INPUT,
          "a fault code past the controller's range: EMCY invalid input");
    lsvd_node_cycle_begin(&node, 2u);
    lsvd_node_cycle_end(&node, q, -7, 1500u);
    drain();
    f = sent(0x381u);
    CHECK(f != NULL && node.last_fault == -7, "a negative code: Status still sent");
    CHECK(sdo(0x40u, 0x1003u, 0u, 0u) == 0x4F && payload() == node.emcy.error_count &&
              node.emcy.error_count == 2u,
          "0x1003 sub 0: two entries");
    CHECK(sdo(0x40u, 0x1003u, 1u, 0u) == 0x43 && payload() == LSVD_EMCY_INVALID_INPUT,
          "0x1003 sub 1: the newest entry");
    CHECK(sdo(0x40u, 0x1003u, 2u, 0u) == 0x43 && payload() == LSVD_EMCY_INVALID_INPUT,
          "0x1003 sub 2: the older entry");
    /* a controller that refuses for a reason the node has no name for: counted as invalid */
    ctrl.initialised = false;
    before = rejected(LSVD_REJECT_INVALID_TARGET);
    send_target(1u, p, quat, v);
    CHECK(rejected(LSVD_REJECT_INVALID_TARGET) == before + 1u,
          "an unnamed refusal counts as invalid");
    ctrl.initialised = true;
}

/* The robot download (0x2300-0x230C), through the node's access API: a REAL32 written, its
 * abort code (0: taken). */
static uint32_t put_real(uint16_t index, uint8_t sub, real_t x)
{
    const float f = (float)x;
    uint8_t d[4];
    uint32_t u;
    uint32_t abort = 0u;
    int i;
    memcpy(&u, &f, sizeof u);
    for (i = 0; i < 4; ++i) {
        d[i] = (uint8_t)(u >> (8 * i));
    }
    (void)lsvd_node_od_write(&node, index, sub, d, 4u, &abort);
    return abort;
}

static uint32_t put_u8(uint16_t index, uint8_t sub, uint8_t v)
{
    uint32_t abort = 0u;
    (void)lsvd_node_od_write(&node, index, sub, &v, 1u, &abort);
    return abort;
}

/* The value of an entry of at most 4 bytes, little-endian. */
static uint32_t get_raw(uint16_t index, uint8_t sub)
{
    uint8_t d[4] = {0u, 0u, 0u, 0u};
    size_t len = 0u;
    uint32_t abort = 0u;
    CHECK(lsvd_node_od_read(&node, index, sub, d, sizeof d, &len, &abort) == LSVD_OK,
          "0x%04X:%u read", index, sub);
    return (uint32_t)d[0] | (uint32_t)d[1] << 8 | (uint32_t)d[2] << 16 | (uint32_t)d[3] << 24;
}

static real_t get_real(uint16_t index, uint8_t sub)
{
    const uint32_t u = get_raw(index, sub);
    float f;
    memcpy(&f, &u, sizeof f);
    return (real_t)f;
}

/* Stage robot r entry by entry as a robot file gives it (identity mount; acceleration and jerk
 * limits 0, the firmware's default, when rates_default): the number of writes refused. */
static int stage_robot(const lsvd_robot *r, bool rates_default)
{
    int refused = 0;
    uint8_t i;
    uint8_t k;
    refused += put_u8(0x2301u, 1u, (uint8_t)r->structure) != 0u;
    refused += put_u8(0x2301u, 2u, r->prismatic) != 0u;
    for (i = 0u; i < 6u; ++i) {
        for (k = 0u; k < 3u; ++k) {
            refused += put_real(0x2302u, (uint8_t)(3u * i + k + 1u), r->axis[i][k]) != 0u;
            refused += put_real(0x2303u, (uint8_t)(3u * i + k + 1u), r->point[i][k]) != 0u;
        }
        refused += put_real(0x2308u, (uint8_t)(i + 1u), r->q_min[i]) != 0u;
        refused += put_real(0x2309u, (uint8_t)(i + 1u), r->q_max[i]) != 0u;
        refused += put_real(0x230Au, (uint8_t)(i + 1u), r->qdot_max[i]) != 0u;
        refused += put_real(0x230Bu, (uint8_t)(i + 1u),
                            rates_default ? LSVD_R(0.0) : r->qddot_max[i]) != 0u;
        refused += put_real(0x230Cu, (uint8_t)(i + 1u),
                            rates_default ? LSVD_R(0.0) : r->qdddot_max[i]) != 0u;
    }
    for (i = 0u; i < 3u; ++i) {
        for (k = 0u; k < 3u; ++k) {
            refused += put_real(0x2304u, (uint8_t)(3u * i + k + 1u), r->tool_rotation[i][k]) != 0u;
            refused += put_real(0x2306u, (uint8_t)(3u * i + k + 1u),
                                i == k ? LSVD_R(1.0) : LSVD_R(0.0)) != 0u;
        }
        refused += put_real(0x2305u, (uint8_t)(i + 1u), r->tool_position[i]) != 0u;
        refused += put_real(0x2307u, (uint8_t)(i + 1u), LSVD_R(0.0)) != 0u;
    }
    return refused;
}

static uint32_t commit_robot(void)
{
    const uint8_t load[4] = {'l', 'o', 'a', 'd'};
    uint32_t abort = 0u;
    (void)lsvd_node_od_write(&node, 0x2300u, 1u, load, 4u, &abort);
    return abort;
}

/* The controller's robot is r's, to float (the staged values are REAL32). */
static bool runs(const lsvd_robot *r)
{
    const lsvd_robot *c = &ctrl.config.robot;
    bool same = c->structure == r->structure && c->prismatic == r->prismatic;
    int i;
    int k;
    for (i = 0; i < 6; ++i) {
        for (k = 0; k < 3; ++k) {
            same = same && fabs((double)(c->axis[i][k] - r->axis[i][k])) < 1e-6 &&
                   fabs((double)(c->point[i][k] - r->point[i][k])) < 1e-6;
        }
        same = same && fabs((double)(c->qdot_max[i] - r->qdot_max[i])) < 1e-6 &&
               fabs((double)(c->q_max[i] - r->q_max[i])) < 1e-6;
    }
    return same && fabs((double)(c->tool_position[1] - r->tool_position[1])) < 1e-6;
}

/* A node just started reads its robot; a staged set changes nothing until its commit, which
 * gives the controller the robot, restarts it from rest and makes the robot's limits the
 * envelope; reset node keeps it. */
static void robot_download_commit(void)
{
    lsvd_robot irb;
    lsvd_robot kr5;
    uint32_t changes;
    lsvd_robot_preset(&irb, "irb2000");
    lsvd_robot_preset(&kr5, "kr5");
    start_node();
    CHECK(get_raw(0x2300u, 2u) == LSVD_NODE_GEOMETRY_IN_USE && get_raw(0x2300u, 4u) == 0u &&
              get_raw(0x2300u, 3u) == 0u && get_raw(0x2300u, 1u) == 0u,
          "a node just started: its staged set is the robot in use");
    CHECK(get_real(0x2303u, 6u) == (real_t)(float)irb.point[1][2] &&
              get_real(0x2304u, 6u) == (real_t)(float)irb.tool_rotation[1][2] &&
              get_real(0x2306u, 5u) == LSVD_R(1.0) && get_real(0x2306u, 2u) == LSVD_R(0.0) &&
              get_real(0x230Bu, 1u) == (real_t)(float)irb.qddot_max[0],
          "the staged set reads the irb2000: a point, the tool, the identity mount, the limits");
    changes = node.settings_changes;
    CHECK(stage_robot(&kr5, true) == 0 && get_raw(0x2300u, 2u) == LSVD_NODE_GEOMETRY_CHANGED &&
              runs(&irb),
          "the kr5 staged: the controller still runs the irb2000");
    CHECK(put_u8(0x2301u, 1u, 2u) == LSVD_SDO_ABORT_HIGH &&
              put_u8(0x2301u, 2u, 64u) == LSVD_SDO_ABORT_HIGH,
          "a structure 2, a prismatic mask of 7 bits: above the entries' ranges");
    CHECK(put_real(0x2302u, 1u, (real_t)NAN) == LSVD_SDO_ABORT_RANGE, "a NaN axis");
    {
        const uint8_t save[4] = {'s', 'a', 'v', 'e'};
        uint32_t abort = 0u;
        CHECK(lsvd_node_od_write(&node, 0x2300u, 1u, save, 4u, &abort) == LSVD_ERR_RANGE &&
                  abort == LSVD_SDO_ABORT_RANGE && runs(&irb),
              "a commit signature other than \"load\": refused, nothing changed");
    }
    ctrl.status.qdot[4] = LSVD_R(0.25); /* the arm still stopping */
    CHECK(commit_robot() == LSVD_SDO_ABORT_STATE && runs(&irb) &&
              get_raw(0x2300u, 2u) == LSVD_NODE_GEOMETRY_CHANGED,
          "a commit only with the arm at rest: not a refusal of the set");
    ctrl.status.qdot[4] = LSVD_R(0.0);
    CHECK(commit_robot() == 0u && runs(&kr5) && get_raw(0x2300u, 2u) == 0u &&
              get_raw(0x2300u, 4u) == 1u && node.settings_changes == changes + 1u,
          "committed: the controller runs the kr5, counted");
    CHECK(ctrl.initialised && !ctrl.have_target && !ctrl.started &&
              get_real(0x2101u, 1u) == (real_t)(float)kr5.qdot_max[0] &&
              fabs((double)(get_real(0x2102u, 3u) - kr5.qdot_max[2] / LSVD_JOINT_ACCEL_TIME)) <
                  1e-4 &&
              memcmp(&node.defaults.robot, &ctrl.config.robot, sizeof(lsvd_robot)) == 0,
          "restarted from rest; the limits are the kr5's (acceleration 0: the default) and the "
          "envelope's");
    CHECK(put_real(0x2101u, 1u, kr5.qdot_max[0] + LSVD_R(0.5)) == LSVD_SDO_ABORT_HIGH &&
              put_real(0x2101u, 1u, kr5.qdot_max[0] - LSVD_R(0.5)) == 0u,
          "a joint speed above the new robot's: refused; below it: taken");
    nmt(LSVD_NMT_RESET_NODE, 1u);
    now += LSVD_NODE_RESET_US;
    (void)process(now);
    CHECK(runs(&kr5) && get_raw(0x2300u, 2u) == 0u && get_raw(0x2300u, 4u) == 1u &&
              fabs((double)(get_real(0x230Bu, 3u) - kr5.qdot_max[2] / LSVD_JOINT_ACCEL_TIME)) <
                  1e-4,
          "reset node: the robot committed stays, the staged set describes it again");
    CHECK(commit_robot() == 0u && runs(&kr5) && get_raw(0x2300u, 4u) == 2u,
          "the staged set with its own rates committed again");
    lsvd_robot_preset(&irb, "scara");
    CHECK(stage_robot(&irb, false) == 0 && commit_robot() == 0u && runs(&irb),
          "a SCARA, its rates given");
}

/* Every refusal of a commit: its abort code, its firmware code in 0x2300:3, the robot in use
 * kept. */
static void robot_download_refusals(void)
{
    lsvd_robot kr5;
    lsvd_robot bad;
    static const struct {
        uint16_t index;
        uint8_t sub;
        real_t value;
        uint32_t abort;
        int32_t code;
    } cases[] = {
        {0x2302u, 3u, LSVD_R(0.0), LSVD_SDO_ABORT_RANGE, LSVD_ERR_AXIS}, /* joint 1: zero */
        {0x2309u, 2u, LSVD_R(-4.0), LSVD_SDO_ABORT_MAX_MIN, LSVD_ERR_LIMITS},
        {0x230Au, 2u, LSVD_R(-1.0), LSVD_SDO_ABORT_LOW, LSVD_ERR_LIMITS},
        {0x230Bu, 2u, LSVD_R(-1.0), LSVD_SDO_ABORT_LOW, LSVD_ERR_LIMITS},
        {0x230Au, 2u, LSVD_R(1000.0), LSVD_SDO_ABORT_HIGH, LSVD_ERR_SETTING_HIGH},
        {0x230Au, 2u, LSVD_R(1e-4), LSVD_SDO_ABORT_LOW, LSVD_ERR_SETTING_LOW},
        {0x2304u, 1u, LSVD_R(2.0), LSVD_SDO_ABORT_RANGE, LSVD_ERR_QUATERNION},
        {0x2306u, 9u, LSVD_R(0.5), LSVD_SDO_ABORT_RANGE, LSVD_ERR_MOUNT},
    };
    size_t c;
    int i;
    lsvd_robot_preset(&kr5, "kr5");
    start_node();
    CHECK(stage_robot(&kr5, true) == 0 && commit_robot() == 0u, "the kr5 in use");
    for (c = 0u; c < sizeof cases / sizeof cases[0]; ++c) {
        const uint16_t index = cases[c].index;
        const uint8_t sub = cases[c].sub;
        const real_t was = get_real(index, sub);
        const uint32_t loads = get_raw(0x2300u, 4u);
        CHECK(put_real(index, sub, cases[c].value) == 0u && commit_robot() == cases[c].abort &&
                  (int32_t)get_raw(0x2300u, 3u) == cases[c].code &&
                  get_raw(0x2300u, 2u) == LSVD_NODE_GEOMETRY_REFUSED && runs(&kr5) &&
                  get_raw(0x2300u, 4u) == loads,
              "0x%04X:%u refused with 0x%08X, code %d", index, sub, (unsigned)cases[c].abort,
              (int)cases[c].code);
        CHECK(put_real(index, sub, was) == 0u && commit_robot() == 0u && get_raw(0x2300u, 3u) == 0u,
              "0x%04X:%u as it was: committed", index, sub);
    }
    /* joint 2 parallel to joint 1 */
    bad = kr5;
    for (i = 0; i < 3; ++i) {
        bad.axis[1][i] = kr5.axis[0][i];
    }
    CHECK(stage_robot(&bad, true) == 0 && commit_robot() == LSVD_SDO_ABORT_RANGE &&
              (int32_t)get_raw(0x2300u, 3u) == LSVD_ERR_SHOULDER && runs(&kr5),
          "joint 2 parallel to joint 1: LSVD_ERR_SHOULDER");
    /* a reflection: row 3 of the tool rotation negated */
    bad = kr5;
    for (i = 0; i < 3; ++i) {
        bad.tool_rotation[2][i] = -kr5.tool_rotation[2][i];
    }
    CHECK(stage_robot(&bad, true) == 0 && commit_robot() == LSVD_SDO_ABORT_RANGE &&
              (int32_t)get_raw(0x2300u, 3u) == LSVD_ERR_QUATERNION && runs(&kr5),
          "a reflection as the tool rotation");
    /* a ceiling mount, Rx(pi), 3 m up: the controller's robot is the kr5 placed so */
    CHECK(stage_robot(&kr5, true) == 0 && put_real(0x2306u, 5u, LSVD_R(-1.0)) == 0u &&
              put_real(0x2306u, 9u, LSVD_R(-1.0)) == 0u &&
              put_real(0x2307u, 3u, LSVD_R(3.0)) == 0u && commit_robot() == 0u && runs(&kr5) &&
              ctrl.config.robot.mounted && ctrl.config.robot.mount_rotation[1][1] == LSVD_R(-1.0) &&
              ctrl.config.robot.mount_rotation[2][2] == LSVD_R(-1.0) &&
              ctrl.config.robot.mount_position[2] == LSVD_R(3.0),
          "a ceiling mount: committed, the robot in use mounted so");
    CHECK(get_real(0x2306u, 5u) == LSVD_R(-1.0) && get_real(0x2307u, 3u) == LSVD_R(3.0),
          "the staged set reads the mount in use");
    CHECK(stage_robot(&kr5, true) == 0 && commit_robot() == 0u && runs(&kr5) &&
              !ctrl.config.robot.mounted,
          "the floor again");
    nmt(LSVD_NMT_START, 1u);
    CHECK(put_real(0x2306u, 5u, LSVD_R(1.0)) == LSVD_SDO_ABORT_STATE &&
              commit_robot() == LSVD_SDO_ABORT_STATE && runs(&kr5),
          "operational: no write, no commit");
}

static void test_robot_download(void)
{
    robot_download_commit();
    robot_download_refusals();
}

/* The ranges of the REAL32 settings (lsvd_node_setting_range, lsvd_controller_setting_range):
 * the table config_check.c checks against, by entry and by offset; what is not a setting. */
static void test_setting_ranges(void)
{
    real_t low = LSVD_R(-1.0);
    real_t high = LSVD_R(-1.0);
    bool open = false;
    bool off = true;
    CHECK(lsvd_node_setting_range(0x2100u, 3u, &low, &high, &open, &off) == LSVD_OK &&
              low == LSVD_R(0.0) && high == LSVD_R(1e4) && open && !off,
          "the gain: (0, 1e4]");
    CHECK(lsvd_node_setting_range(0x2100u, 8u, &low, &high, &open, &off) == LSVD_OK &&
              low == LSVD_R(1e-3) && high == LSVD_R(10.0) && !open && off,
          "the tool speed limit: [1e-3, 10] or 0 (off)");
    CHECK(lsvd_node_setting_range(0x2100u, 16u, &low, &high, &open, &off) == LSVD_OK && !open &&
              !off,
          "wdls eps: a closed range");
    CHECK(lsvd_node_setting_range(0x2102u, 4u, &low, &high, &open, &off) == LSVD_OK &&
              low == LSVD_R(1e-2) && high == LSVD_R(1e5) && !open && !off,
          "joint 4's acceleration limit: always on");
    CHECK(lsvd_node_setting_range(0x1017u, 0u, &low, &high, &open, &off) == LSVD_ERR_ARGUMENT &&
              lsvd_node_setting_range(0x2100u, 4u, &low, &high, &open, &off) == LSVD_ERR_ARGUMENT &&
              lsvd_node_setting_range(0x6000u, 1u, &low, &high, &open, &off) == LSVD_ERR_ARGUMENT,
          "not a REAL32 setting: the heartbeat, the timeout (cycles), no such entry");
    CHECK(lsvd_controller_setting_range(offsetof(lsvd_controller_config, gain), NULL, &high, &open,
                                        &off) == LSVD_ERR_ARGUMENT &&
              lsvd_controller_setting_range(offsetof(lsvd_controller_config, gain), &low, NULL,
                                            &open, &off) == LSVD_ERR_ARGUMENT &&
              lsvd_controller_setting_range(offsetof(lsvd_controller_config, gain), &low, &high,
                                            NULL, &off) == LSVD_ERR_ARGUMENT &&
              lsvd_controller_setting_range(offsetof(lsvd_controller_config, gain), &low, &high,
                                            &open, NULL) == LSVD_ERR_ARGUMENT,
          "NULL outputs refused");
    CHECK(lsvd_controller_setting_range(offsetof(lsvd_controller_config, robot) +
                                            offsetof(lsvd_robot, qdot_max) + 1u,
                                        &low, &high, &open, &off) == LSVD_ERR_ARGUMENT &&
              lsvd_controller_setting_range(offsetof(lsvd_controller_config, method), &low, &high,
                                            &open, &off) == LSVD_ERR_ARGUMENT,
          "an offset inside a joint limit, or of a setting that is not real: refused");
}

void test_node(void)
{
    test_setting_ranges();
    test_path_source();
    test_boot_heartbeat_and_nmt();
    test_frames();
    test_targets();
    test_sdo_reads_every_entry();
    test_sdo_transfers_and_aborts();
    test_own_traffic_first();
    test_defensive_paths();
    test_od_access_api();
    test_timers();
    test_service_base();
    test_robot_download();
    test_pdo_mappings();
    test_wrench_values();
}
