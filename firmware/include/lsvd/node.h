/*
 * lsvd/node.h: the controller's CANopen node (CiA 301), as a controller would ship it: NMT state
 * machine, heartbeat, EMCY, SYNC, the target stream (RPDO1-4), the joint command and status
 * (TPDO1-4), an object dictionary (od.h) with an SDO server, and the counters of every frame it
 * did not use. No I/O and no clock of its own: frames come in through lsvd_node_receive(), go out
 * through two bounded queues read with lsvd_node_pop(), and time is passed in (microseconds of
 * any monotonic clock), as CANopenNode's *_process(..., time_us) and libcanard do. All state is
 * in one lsvd_node; no allocation.
 *
 * The node's own traffic first: heartbeat, EMCY and PDOs wait in one queue
 * (LSVD_NODE_OUT_QUEUE frames), SDO answers in another (LSVD_NODE_SDO_QUEUE); lsvd_node_pop
 * empties the first before it takes from the second, each in the order queued. An SDO answer
 * that finds its queue full is dropped and counted (sdo_dropped), so no number of SDO requests
 * between two pops can take the place of a heartbeat, an EMCY or a PDO, on which a master's
 * view of the node depends. The model is a CAN controller, whose transmit mailboxes are
 * arbitrated by priority rather than served in one line, and CANopenNode, which keeps one
 * transmit buffer per service: a busy service fills its own buffer and no other's. An
 * integration that pops after each SDO request answers every one.
 *
 * Integration, once per control cycle:
 *     while (a frame arrived)
 *         if (lsvd_node_receive(&node, &f, flags, now_us) == LSVD_NODE_SYNC) ...
 *     lsvd_node_cycle_begin(&node, cycle);
 *     code = next_path_point(...);               (the controller the node was given)
 *     lsvd_node_cycle_end(&node, next_angle, code, exec_ns);   or lsvd_node_overrun(...)
 *     lsvd_node_process(&node, now_us);           (heartbeat, SDO timeout; also when idle)
 *     while (lsvd_node_pop(&node, &f)) send f;     (also after each SDO request: its answer)
 * and after a stall of the loop: lsvd_node_stall(&node, periods) and
 * lsvd_controller_missed(ctrl, periods). Not thread-safe: one thread drives the node.
 *
 * Behaviour (identifiers of the CiA 301 predefined connection set for node id N, 1..127):
 *   - boot-up: lsvd_node_init, NMT reset node (0x81) and reset communication (0x82) send the
 *     boot-up heartbeat (0x700+N, one byte 0), enter pre-operational, and send the next heartbeat
 *     one period later (0x1017). A reset takes LSVD_NODE_RESET_US, during which the node is off
 *     the bus (frames are refused as not_operational), as a device that reboots is; then
 *     lsvd_node_process sends the boot-up. (A master that listens for the boot-up only after
 *     sending the reset, as the canopen library does, would otherwise miss it.) Reset
 *     communication restores 0x1017 and 0x1019; reset node also restores the controller's
 *     settings (re-initialising it at once) and clears the error history. NMT start, stop and
 *     pre-operational answer at once with a heartbeat; stop and pre-operational also stop the
 *     controller's motion under control (lsvd_controller_stop: it decelerates within its joint
 *     and tool acceleration limits, then holds). Reset node re-initialises the controller at
 *     once: the commanded motion ends in that sample (a category 0 stop, docs/safety.md). NMT
 *     addressed to another node is ignored.
 *   - PDOs only when operational: targets (RPDO1-4) are taken then, joint command and status
 *     (TPDO1-4) sent each cycle. SDO in pre-operational and operational.
 *   - SYNC (0x080) with no data or one byte (the counter, CiA 301 with 0x1019): both run a cycle
 *     in sync mode (LSVD_NODE_SYNC).
 *   - the target stream's counter rule, the EMCY codes and their rate limit: as documented in
 *     docs/safety.md and codec.h. A frame with one of the node's own transmit identifiers comes
 *     from another transmitter: refused (identifier_conflict), EMCY 0x8150.
 *
 * Memory: all state in one lsvd_node (its size: docs/api.md#sizes), plus the controller's.
 * Time: each call is bounded by its frame (the SDO server handles one request at a time) and the
 * table searches of od.h; no call loops on data otherwise.
 */
#ifndef LSVD_NODE_H
#define LSVD_NODE_H

#include <stdbool.h>
#include <stdint.h>

#include "error.h"
#include "codec.h"
#include "controller.h"
#include "od.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_NODE_SYNC 1 /* lsvd_node_receive: the frame was a SYNC */

/* Flags of a received frame (what lsvd_can_frame does not carry) */
#define LSVD_FRAME_EXTENDED 1u
#define LSVD_FRAME_REMOTE   2u
#define LSVD_FRAME_ERROR    4u
#define LSVD_FRAME_FD       8u

#define LSVD_NODE_OUT_QUEUE     32u      /* the node's own frames waiting to be sent */
#define LSVD_NODE_SDO_QUEUE     8u       /* SDO answers waiting to be sent */
#define LSVD_NODE_ERROR_HISTORY 8u       /* entries of 0x1003 */
#define LSVD_SDO_TIMEOUT_US     1000000u /* a segmented transfer idle for 1 s is aborted */
#define LSVD_NODE_RESET_US      20000u   /* a reset takes this long before the boot-up */

#define LSVD_NMT_RESET_COMMUNICATION 0x82u

/* The identity objects and the power-on heartbeat of a node. The strings are kept by pointer:
 * they must outlive the node (NULL reads as an empty string). */
typedef struct {
    const char *device_name;      /* 0x1008, at most 31 characters */
    const char *hardware_version; /* 0x1009 */
    const char *software_version; /* 0x100A */
    uint32_t vendor_id;           /* 0x1018 */
    uint32_t product_code;
    uint32_t revision;
    uint32_t serial;
    uint16_t heartbeat_ms; /* the power-on value of 0x1017 */
} lsvd_node_identity;

/* Fill *id with the defaults: "lsvd controller", software "lsvd 0.1.0", 100 ms of heartbeat,
 * product code 'LSVD', revision 0x00010000, vendor id and serial 0. No effect on NULL. O(1). */
void lsvd_node_identity_init(lsvd_node_identity *id);

/* The SDO server's one transfer, inside lsvd_node (not for callers). */
typedef struct {
    uint8_t state; /* idle, downloading or uploading segments */
    uint8_t toggle;
    uint16_t index;
    uint8_t sub;
    uint8_t buffer[LSVD_OD_MAX_BYTES];
    uint32_t size;
    uint32_t offset;
    uint64_t deadline_us;
} lsvd_sdo_server;

/* A CANopen node: all of its state, and the controller it drives. Start it with
 * lsvd_node_init(); callers may read the counters and change nothing but through the functions
 * below. */
typedef struct {
    lsvd_controller *ctrl;
    lsvd_controller_config defaults; /* restored by NMT reset node */
    lsvd_node_identity identity;
    uint8_t node_id;
    uint8_t nmt_state;
    uint16_t heartbeat_ms; /* 0x1017 */
    uint8_t sync_overflow; /* 0x1019 */
    uint8_t sync_counter;  /* of the last SYNC that carried one */
    uint64_t now_us;
    uint64_t next_heartbeat_us;
    uint64_t boot_at_us; /* a reset is under way: the boot-up then (0: none) */
    lsvd_target_assembler assembler;
    bool target_seen;
    int last_fault; /* the fault last reported by EMCY (0: none) */
    uint32_t cycle;
    /* the target stream (docs/safety.md) */
    bool have_counter;
    uint8_t last_counter;
    uint32_t counter_age;
    uint32_t targets_this_cycle;
    uint32_t targets_per_cycle_max;
    /* counters, since power-on */
    uint32_t targets;
    uint32_t invalid_targets;
    uint32_t streams;
    uint32_t syncs;
    uint32_t nmt_commands;
    uint32_t emcy_sent;
    uint32_t unknown_frames;
    uint32_t bad_length;
    uint32_t stalls;
    uint32_t sdo_requests;
    uint32_t sdo_aborts;
    uint32_t out_dropped; /* own frames (heartbeat, EMCY, PDOs) the out-queue had no room for */
    uint32_t sdo_dropped; /* SDO answers the SDO queue had no room for */
    uint32_t settings_changes; /* accepted writes of the controller's settings (0x2200:13) */
    uint32_t rejected[LSVD_REJECT_COUNT];
    uint8_t last_reject; /* reported in the next Status */
    uint32_t emcy_quiet_until[LSVD_REJECT_COUNT];
    /* diagnostics */
    uint32_t exec_ns_last;
    uint32_t exec_ns_max;
    uint8_t error_register;                          /* 0x1001 */
    uint8_t error_count;                             /* 0x1003 sub 0 */
    uint32_t error_history[LSVD_NODE_ERROR_HISTORY]; /* newest first */
    lsvd_sdo_server sdo;
    lsvd_can_frame pending_rpdo[4]; /* the parts of the target being assembled */
    lsvd_can_frame last_rpdo[4];    /* the last complete target's frames (0x2003) */
    lsvd_can_frame last_tpdo[4];    /* the last joint command and Status (0x2001, 0x2002) */
    lsvd_can_frame out[LSVD_NODE_OUT_QUEUE]; /* the node's own traffic */
    uint8_t out_head;
    uint8_t out_count;
    lsvd_can_frame sdo_out[LSVD_NODE_SDO_QUEUE]; /* SDO answers, sent after the own traffic */
    uint8_t sdo_head;
    uint8_t sdo_count;
} lsvd_node;

/*
 * Start the node and queue its boot-up heartbeat (0x700 + node_id, one byte 0); the node is
 * then pre-operational and sends the next heartbeat one period later.
 *   node      out: cleared, then set.
 *   ctrl      in, kept: initialised and outliving the node; its configuration becomes the one
 *             NMT reset node restores.
 *   node_id   in: 1..127.
 *   identity  in, copied (its strings by pointer), or NULL for lsvd_node_identity_init's.
 *   now_us    in: the monotonic clock, us.
 * Returns LSVD_OK, or LSVD_ERR_ARGUMENT (node or ctrl NULL, node_id outside 1..127; node
 * untouched). O(1).
 */
int lsvd_node_init(lsvd_node *node, lsvd_controller *ctrl, uint8_t node_id,
                   const lsvd_node_identity *identity, uint64_t now_us);

/*
 * One received frame, at now_us (us, monotonic). flags: LSVD_FRAME_*; any flag set, or a length
 * above 8, refuses the frame as not_classic. A frame not used is counted by reason (rejected[],
 * the next Status's reject); a refused target or an identifier conflict also raises an EMCY, at
 * most one per reason every 140 cycles.
 * Returns LSVD_NODE_SYNC for a SYNC of length 0 or 1 (run a cycle in sync mode), else 0;
 * node or frame NULL: 0, nothing done. Time: bounded by the frame (one SDO request; a complete
 * target runs lsvd_controller_set_target()). Memory: state in *node and the controller.
 */
int lsvd_node_receive(lsvd_node *node, const lsvd_can_frame *frame, uint32_t flags,
                      uint64_t now_us);

/* Before the controller's call of cycle `cycle` (counted from 0, the loop's own count): the
 * target stream ages by the cycles since the previous call, a stall included. No effect on
 * NULL. O(1). */
void lsvd_node_cycle_begin(lsvd_node *node, uint32_t cycle);
/* After it, with the command next_angle (rad) and the return code the controller gave and the
 * call's execution time exec_ns (ns): an EMCY when the fault changed (0x0000 when it cleared; a
 * target timeout only once a target was seen) and, when operational, TPDO1-3 (joint command)
 * and TPDO4 (Status, exec_time saturating at 8191.875 us). No effect if node or next_angle is
 * NULL. O(1): at most 5 frames queued. */
void lsvd_node_cycle_end(lsvd_node *node, const real_t next_angle[6], int code, uint32_t exec_ns);
/* Instead of cycle_end when the call overran its deadline and the loop aborts: EMCY 0x6100
 * (detail: exec_ns in us, saturating), Status "aborted" with the angles the robot holds (rad)
 * when operational, then NMT stopped and a heartbeat; the node stays stopped until an NMT
 * command. No effect if node or held_angle is NULL. O(1): at most 6 frames queued. */
void lsvd_node_overrun(lsvd_node *node, const real_t held_angle[6], uint32_t exec_ns);
/* The loop missed `periods` periods in a row (a stall): EMCY 0x6110 (detail: periods, saturating
 * at 65535), counted in stalls; not rate-limited. No effect on NULL. O(1). */
void lsvd_node_stall(lsvd_node *node, uint64_t periods);
/* Heartbeat (every 0x1017 ms, none for 0), the SDO timeout (LSVD_SDO_TIMEOUT_US) and the end of
 * a reset (then the boot-up), at now_us (us, monotonic); call every cycle and while idle. No
 * effect on NULL. O(1). */
void lsvd_node_process(lsvd_node *node, uint64_t now_us);

/* The next frame to send, copied to *frame: the oldest of the node's own traffic (heartbeat,
 * EMCY, PDOs), else the oldest SDO answer; false when there is none or an argument is NULL. The
 * own traffic's queue holds LSVD_NODE_OUT_QUEUE frames, the SDO answers' LSVD_NODE_SDO_QUEUE; a
 * frame that found its queue full was dropped and counted in out_dropped or sdo_dropped. O(1). */
bool lsvd_node_pop(lsvd_node *node, lsvd_can_frame *frame);

/* The Status state (LSVD_STATE_*) of a step's return code: STOPPED when not operational,
 * WAITING before a streaming controller's first accepted target, else TRACKING for
 * LSVD_CTRL_OK and HOLDING for a fault (never ABORTED: lsvd_node_overrun sends that). node not
 * NULL (not checked). O(1), no side effect. */
uint8_t lsvd_node_status_state(const lsvd_node *node, int code);

/* SDO-level access to the dictionary, as the server does it (for integration and tests); node
 * and the buffers not NULL (not checked). Both return 0 or a CiA 301 abort code
 * (LSVD_SDO_ABORT_*, od.h) and take O(entries) for the table search.
 * Read: the value's little-endian bytes into data (at most cap; strings cut at
 * LSVD_OD_MAX_BYTES), its size in *len. Aborts NO_OBJECT, NO_SUBINDEX or GENERAL (cap too
 * small); data and *len untouched then. */
uint32_t lsvd_node_od_read(lsvd_node *node, uint16_t index, uint8_t sub, uint8_t *data, size_t cap,
                           size_t *len);
/* Write: len bytes, exactly the type's size. Aborts NO_OBJECT, NO_SUBINDEX, READ_ONLY, LENGTH,
 * STATE (while operational: a controller setting, 0x1019, or a heartbeat period 0x1017 of 0 or
 * longer than the one running, since a master watches it then; a setting while the arm is not at
 * rest), HIGH or LOW (an integer outside the entry's range; a setting outside the range of
 * lsvd_controller_config_check() with the power-on configuration as the envelope: a limit that
 * would loosen or turn off), MAX_MIN (servo_hard_stop not above servo_lower) or RANGE (1 for
 * 0x1019, a non-finite REAL32). An accepted setting re-initialises the controller and counts in
 * settings_changes; a refused one leaves it as it was (od.h). */
uint32_t lsvd_node_od_write(lsvd_node *node, uint16_t index, uint8_t sub, const uint8_t *data,
                            size_t len);

/* Name of an LSVD_REJECT_* reason (the DBC's value table of Status.reject, in snake case): a
 * static string, "?" for reason >= LSVD_REJECT_COUNT, never NULL. O(1). */
const char *lsvd_node_reject_name(unsigned reason);
/* The identifiers the node node_id transmits, in this order: EMCY, heartbeat, TPDO1-3, TPDO4
 * and the SDO response (7 in all). Writes at most cap of them to ids; returns how many were
 * written (0 for a NULL ids). O(1), no state. */
size_t lsvd_node_transmit_ids(uint8_t node_id, uint32_t *ids, size_t cap);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_NODE_H */
