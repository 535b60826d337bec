/* fuzz_node.c: libFuzzer harness for the firmware's CANopen node (lsvd/node.h), driven directly,
 * without sockets. The input is a sequence of events: a frame (a selector that favours the
 * node's own identifiers: NMT, SYNC, RPDOs, SDO requests; or any of the 2048 identifiers), its flags, length and
 * data, or the end of a control cycle, or time passing, or an SDO download of a controller
 * setting (0x2100, 0x2101, 0x2102, 0x2103) with any value, or the integration's side of the
 * stored parameters: a store asked for written or not, a block restored (the node's own with any
 * of its values replaced, sealed with its CRC-32, or any bytes). Nothing may crash or hang, the out
 * queue stays bounded, every command stays finite, and the node's state stays a CiA 301 state
 * (boot-up only while a reset is under way). The motion invariants hold whatever was written: the
 * settings stay within the power-on envelope (lsvd_controller_config_check), every joint rate
 * within its speed limit and, from one cycle to the next, within its acceleration and jerk
 * limits (except where the tool's speed limits came first, LSVD_LIMIT_TOOL_FIRST, and the cycles
 * after it that start outside the limits, or after a setting changed), and the commanded tool
 * speed within its limit. lsvd_node_process leaves no event due and reports the next no further
 * than a heartbeat period away. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lsvd/controller.h"
#include "lsvd/node.h"

static const uint32_t ids[] = {0x000u, 0x080u, 0x201u, 0x301u, 0x401u, 0x501u, 0x241u,
                               0x601u, 0x581u, 0x181u, 0x1C1u, 0x701u, 0x081u, 0x602u};

/* One run's state: the node, its controller, the robot's angles, the clock and what the motion
 * invariants compare with. */
typedef struct {
    lsvd_controller *ctrl;
    lsvd_node *node;
    real_t q[6];
    uint64_t now;
    uint32_t cycle;
    real_t prev_change[6];
    uint32_t changes_seen;
    int outside; /* the previous cycle's change is not known, or was outside the limits */
} run;

/* A frame from the input at *i: a selector that favours the node's own identifiers, or any
 * 11-bit identifier; its length (mod 10, past 8 too), flags and data. */
static void frame_event(run *r, uint8_t op, uint8_t arg, const uint8_t *data, size_t size,
                        size_t *i)
{
    lsvd_can_frame f;
    uint8_t shape = arg; /* length (mod 10, past 8 too) and flags */
    memset(&f, 0, sizeof f);
    if (op < 0xC0u) {
        f.id = ids[op % (sizeof ids / sizeof ids[0])];
    } else {
        /* every 11-bit identifier: three bits from op, eight from arg, then a byte for the
         * length and flags */
        f.id = (((uint32_t)op & 0x07u) << 8 | arg) & 0x7FFu;
        shape = *i < size ? data[*i] : 0u;
        *i += 1u;
    }
    f.len = (uint8_t)(shape % 10u);
    if (*i < size) {
        memcpy(f.data, data + *i, size - *i < 8 ? size - *i : 8);
    }
    *i += f.len > 8 ? 8 : f.len;
    (void)lsvd_node_receive(r->node, &f, (shape >> 4) & 0x0Fu, r->now);
}

/* One control cycle (or an overrun for op 0xEF), and the motion invariants. */
static void cycle_event(run *r, uint8_t op, uint8_t arg)
{
    lsvd_controller *ctrl = r->ctrl;
    const real_t force[6] = {0, 0, 0, 0, 0, 0};
    real_t prev_qdot[6];
    real_t next[6];
    uint32_t prev_cycle;
    int k;
    int code;
    lsvd_node_cycle_begin(r->node, r->cycle);
    memcpy(prev_qdot, ctrl->status.qdot, sizeof prev_qdot);
    prev_cycle = ctrl->status.cycle;
    code = lsvd_controller_step(ctrl, r->q, next, force);
    {
        const int first = (ctrl->status.limited & LSVD_LIMIT_TOOL_FIRST) != 0u;
        const int measured = ctrl->status.cycle == prev_cycle + 1u && !first && !r->outside &&
                             r->node->settings_changes == r->changes_seen;
        r->outside = first || ctrl->status.cycle != prev_cycle + 1u;
        for (k = 0; k < 6; ++k) {
            const real_t rate = ctrl->config.robot.qddot_max[k] * ctrl->dt;
            const real_t jerk = ctrl->config.robot.qdddot_max[k] * ctrl->dt * ctrl->dt;
            const real_t change = ctrl->status.qdot[k] - prev_qdot[k];
            /* the rates' own rounding: a jerk step is some 1e-4 of a full step */
            const real_t ulps =
                8.0F * LSVD_EPSILON * (fabsf(ctrl->status.qdot[k]) + fabsf(prev_qdot[k]));
            if (!isfinite(next[k]) ||
                fabsf(ctrl->status.qdot[k]) > ctrl->config.robot.qdot_max[k] * 1.00001F ||
                (measured && (fabsf(change) > rate * 1.0001F + ulps ||
                              fabsf(change - r->prev_change[k]) > jerk * 1.001F + ulps))) {
                abort();
            }
            r->outside = r->outside || fabsf(change) > rate * 1.0001F + ulps;
            r->prev_change[k] = change;
        }
        r->changes_seen = r->node->settings_changes;
    }
    if (lsvd_controller_config_check(&ctrl->config, &r->node->defaults, NULL) != LSVD_OK ||
        (ctrl->config.tool_speed_max > 0.0F &&
         ctrl->status.twist[0] * ctrl->status.twist[0] +
                 ctrl->status.twist[1] * ctrl->status.twist[1] +
                 ctrl->status.twist[2] * ctrl->status.twist[2] >
             ctrl->config.tool_speed_max * ctrl->config.tool_speed_max * 1.0001F)) {
        abort();
    }
    if (op == 0xEFu) {
        lsvd_node_overrun(r->node, r->q, arg * 1000u);
    } else {
        lsvd_node_cycle_end(r->node, next, code, arg * 100u);
        memcpy(r->q, next, sizeof r->q);
    }
    r->cycle += 1u;
}

/* An expedited SDO download of setting `arg` (0x2100:1..15, 0x2101:1..6, 0x2102:1..6,
 * 0x2103:1..6) with the next four bytes of the input as its value. */
static void setting_event(run *r, uint8_t arg, const uint8_t *data, size_t size, size_t *i)
{
    static const uint16_t objects[] = {0x2100u, 0x2101u, 0x2102u, 0x2103u};
    const unsigned k = arg % 33u;
    const uint16_t index = objects[k < 15u ? 0u : (k - 15u) / 6u + 1u];
    const uint8_t sub = (uint8_t)(k < 15u ? k + 1u : (k - 15u) % 6u + 1u);
    lsvd_can_frame f;
    memset(&f, 0, sizeof f);
    f.id = 0x601u;
    f.len = 8u;
    f.data[0] = index == 0x2100u && sub == 1u ? 0x2Fu : 0x23u;
    f.data[1] = (uint8_t)index;
    f.data[2] = (uint8_t)(index >> 8);
    f.data[3] = sub;
    if (*i < size) {
        memcpy(f.data + 4, data + *i, size - *i < 4 ? size - *i : 4);
    }
    *i += 4u;
    (void)lsvd_node_receive(r->node, &f, 0u, r->now);
}

/* The integration's side of a store ("save" or "load" by SDO, 0x1010:1, 0x1011:1): the block
 * written (arg bit 0) or not. */
static void store_event(run *r, uint8_t arg)
{
    uint8_t b[LSVD_NODE_STORE_BYTES];
    if (lsvd_node_store_pending(r->node) == LSVD_NODE_STORE) {
        if (lsvd_node_store_block(r->node, b, sizeof b) != (int)LSVD_NODE_STORE_BYTES) {
            abort();
        }
        (void)lsvd_node_store_done(r->node, (arg & 1u) ? LSVD_OK : LSVD_ERR_ARGUMENT);
    }
}

static uint32_t crc32_of(const uint8_t *p, size_t n)
{
    uint32_t crc = 0xFFFFFFFFu;
    size_t k;
    int b;
    for (k = 0; k < n; ++k) {
        crc ^= p[k];
        for (b = 0; b < 8; ++b) {
            crc = (crc & 1u) ? (crc >> 1) ^ 0xEDB88320u : crc >> 1;
        }
    }
    return ~crc;
}

/* A block restored: the node's parameters as they are ("save" asked for through
 * lsvd_node_od_write, refused while operational: then its power-on set), arg & 0x3F of its
 * values replaced from the input (a slot byte and four value bytes each) and sealed with its
 * CRC-32 (arg bit 6: not sealed, the bytes as they are). The node takes the set or refuses it
 * whole: the invariants of the next cycles hold whatever it took. */
static void restore_event(run *r, uint8_t arg, const uint8_t *data, size_t size, size_t *i)
{
    static const uint8_t save[4] = {'s', 'a', 'v', 'e'};
    uint8_t b[LSVD_NODE_STORE_BYTES];
    uint32_t abort_code = 0u;
    unsigned k;
    (void)lsvd_node_od_write(r->node, 0x1010u, 1u, save, sizeof save, &abort_code);
    (void)lsvd_node_store_block(r->node, b, sizeof b);
    if (lsvd_node_store_pending(r->node) == LSVD_NODE_STORE) {
        (void)lsvd_node_store_done(r->node, LSVD_OK);
    }
    for (k = 0u; k < (arg & 0x3Fu) && *i + 5u <= size; ++k, *i += 5u) {
        const size_t at = LSVD_NODE_STORE_HEADER + 4u * (data[*i] % LSVD_NODE_STORED);
        memcpy(b + at, data + *i + 1u, 4u);
    }
    if (!(arg & 0x40u)) {
        const uint32_t crc = crc32_of(b, LSVD_NODE_STORE_BYTES - 4u);
        for (k = 0u; k < 4u; ++k) {
            b[LSVD_NODE_STORE_BYTES - 4u + k] = (uint8_t)(crc >> (8u * k));
        }
    }
    (void)lsvd_node_restore_block(r->node, b, sizeof b);
    r->outside = 1; /* the settings may have changed: the next cycle's change is not compared */
}

/* Time passes (up to 5 s: heartbeats and SDO timeouts): every event due is handled, and the next
 * is no further than its period. */
static void time_event(run *r, uint8_t arg)
{
    uint32_t next = UINT32_MAX;
    r->now += (uint64_t)arg * 20000u;
    if (lsvd_node_process(r->node, r->now, &next) != LSVD_OK || next == 0u ||
        (r->node->nmt.heartbeat_ms > 0u && !lsvd_nmt_resetting(&r->node->nmt) &&
         next > 1000u * (uint32_t)r->node->nmt.heartbeat_ms)) {
        abort();
    }
}

/* The bounds that hold after every event: the queues, the NMT state (boot-up only while a reset
 * is under way). */
static void check_node(const lsvd_node *node)
{
    if (node->out.count > LSVD_NODE_OUT_QUEUE || node->sdo_out.count > LSVD_NODE_SDO_QUEUE ||
        (node->nmt.state != LSVD_NMT_STATE_OPERATIONAL &&
         node->nmt.state != LSVD_NMT_STATE_STOPPED &&
         node->nmt.state != LSVD_NMT_STATE_PRE_OPERATIONAL &&
         !(node->nmt.state == LSVD_NMT_STATE_BOOT_UP && lsvd_nmt_resetting(&node->nmt)))) {
        abort();
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static lsvd_controller ctrl;
    static lsvd_node node;
    const real_t q0[6] = {0.3F, 1.0F, -1.2F, 0.3F, 0.8F, 0.2F};
    lsvd_controller_config cfg;
    run r;
    size_t i = 0;
    memset(&r, 0, sizeof r);
    lsvd_controller_config_init(&cfg, "irb2000");
    cfg.source = LSVD_TARGET_STREAM;
    lsvd_controller_init(&ctrl, &cfg);
    lsvd_node_init(&node, &ctrl, 1u, NULL, 0u);
    r.ctrl = &ctrl;
    r.node = &node;
    memcpy(r.q, q0, sizeof r.q);
    r.changes_seen = node.settings_changes;
    r.outside = 1;
    while (i + 2 <= size) {
        const uint8_t op = data[i];
        const uint8_t arg = data[i + 1];
        i += 2;
        if (op < 0xE0u) {
            frame_event(&r, op, arg, data, size, &i);
        } else if (op < 0xF0u) {
            cycle_event(&r, op, arg);
        } else if (op == 0xF0u) {
            lsvd_node_stall(&node, arg);
        } else if (op < 0xF8u) {
            setting_event(&r, arg, data, size, &i);
        } else if (op == 0xFDu) {
            store_event(&r, arg);
        } else if (op == 0xFEu) {
            restore_event(&r, arg, data, size, &i);
        } else {
            time_event(&r, arg);
        }
        check_node(&node);
        if ((op & 7u) == 0u) { /* the integration drains the queue now and then */
            lsvd_can_frame f;
            while (lsvd_node_pop(&node, &f) == LSVD_NODE_FRAME) {
                if (f.len > 8u) {
                    abort();
                }
            }
        }
    }
    return 0;
}
