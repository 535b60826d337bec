/*
 * lsvd/node.h: the controller's CANopen node (CiA 301), as a controller would ship it: NMT state
 * machine, heartbeat producer and consumer, EMCY, SYNC, the target stream (RPDO1-5), the joint
 * command, status and wrench (TPDO1-8), each PDO by its mapping (pdo.h), an object dictionary (od.h)
 * with an SDO server, the parameters it stores and restores (0x1010, 0x1011: a block the
 * integration keeps in its non-volatile memory), and the counters of every frame it did not use. No I/O and no clock of its own: frames come in through lsvd_node_receive(), go out
 * through two bounded queues read with lsvd_node_pop(), and time is passed in (microseconds of
 * any monotonic clock), as CANopenNode's *_process(..., time_us) and libcanard do. All state is
 * in one lsvd_node; no allocation.
 *
 * Structure, as CANopenNode's: one struct per CiA 301 service, each in its own file and header,
 * which lsvd_node holds and drives: lsvd_nmt (NMT and heartbeat producer, nmt.h),
 * lsvd_hb_consumer (the heartbeat consumer, hbconsumer.h), lsvd_emcy (emcy.h), lsvd_sync
 * (sync.h), lsvd_sdo_server (sdo.h), lsvd_rpdo and lsvd_tpdo (pdo.h). A
 * service's frames leave through the lsvd_frame_queue it is given (service.h); the dictionary
 * (od.h) is data, and the node binds its entries to the services' values (node_od.c). The
 * dependencies go one way: node -> services -> dictionary -> codec and controller. What is not
 * a CiA service stays here: the target stream's rule, the frames' reasons for refusal, the
 * controller's settings, the robot download (node_robot.c), the stored parameters
 * (node_store.c).
 *
 * The node's own traffic first: heartbeat, EMCY and PDOs wait in one queue
 * (LSVD_NODE_OUT_QUEUE frames), SDO answers in another (LSVD_NODE_SDO_QUEUE); lsvd_node_pop
 * empties the first before it takes from the second, each in the order queued. An SDO answer
 * that finds its queue full is dropped and counted (sdo_out.dropped), so no number of SDO
 * requests between two pops can take the place of a heartbeat, an EMCY or a PDO, on which a
 * master's view of the node depends. The model is a CAN controller, whose transmit mailboxes are
 * arbitrated by priority rather than served in one line, and CANopenNode, which keeps one
 * transmit buffer per service: a busy service fills its own buffer and no other's. An
 * integration that pops after each SDO request answers every one.
 *
 * When to call: lsvd_node_process reports the time until the node's next timed event (the next
 * heartbeat, the end of a reset, an SDO transfer's timeout), as CANopenNode's timerNext_us; a
 * loop that is idle sleeps until then or until a frame arrives, whichever is first, instead of
 * polling. Events counted in control cycles (the target stream's timeout, the EMCY rate limit)
 * need no timer: they come with the cycles. A frame can bring an event forward (an NMT reset, a
 * write of 0x1017, a segmented transfer begun): call lsvd_node_process after receiving.
 *
 * Integration, once per control cycle:
 *     while (a frame arrived)
 *         if (lsvd_node_receive(&node, &f, flags, now_us) == LSVD_NODE_SYNC) ...
 *     lsvd_node_cycle_begin(&node, cycle);
 *     code = next_path_point(...);               (the controller the node was given)
 *     lsvd_node_cycle_end(&node, next_angle, code, exec_ns);   or lsvd_node_overrun(...)
 *     next_us = period_us;
 *     lsvd_node_process(&node, now_us, &next_us); (heartbeat, SDO timeout; also when idle)
 *     while (lsvd_node_pop(&node, &f) == LSVD_NODE_FRAME) send f;   (also after each SDO request)
 * and while idle (sync mode, waiting for the SYNC):
 *     next_us = longest_wait_us;
 *     lsvd_node_process(&node, now_us, &next_us);  then pop and send, as above;
 *     wait for a frame at most next_us, then receive what came and process again.
 * After a stall of the loop: lsvd_node_stall(&node, periods) and lsvd_controller_missed(ctrl,
 * periods).
 *
 * Non-volatile memory, as CANopenNode's storage: the node does no I/O. At start, right after
 * lsvd_node_init and before the first cycle, the integration hands the node the block it read
 * from its non-volatile memory, if any: lsvd_node_restore_block. After each frame received (an
 * SDO write of "save" to 0x1010:1 or "load" to 0x1011:1), it asks whether a block is to be
 * written:
 *     if (lsvd_node_store_pending(&node) == LSVD_NODE_STORE) {
 *         len = lsvd_node_store_block(&node, buf, sizeof buf);  (LSVD_NODE_STORE_BYTES)
 *         lsvd_node_store_done(&node, write_nvm(buf, len));      (LSVD_OK when written)
 *     }
 * and gives the node no frame in between; the SDO answer waits for lsvd_node_store_done. The
 * block is LSVD_NODE_STORE_BYTES, little-endian: "LSVD", the version (u16), the size (u16), the
 * flags (u32: LSVD_NODE_STORE_PARAMETERS, _ROBOT), the count of values (u32), the layout (u32:
 * the CRC-32 of each stored entry's index (u16), sub (u8) and type (u16), in the table's
 * order), the values (u32 each, the entries' raw bits in that order), then the CRC-32 of all
 * before it (IEEE 802.3, zlib's crc32). Writing it so that a power cut leaves the old block or
 * the new one, never a mix, is the integration's (the simulator: a file written aside, synced,
 * renamed). Not thread-safe: one thread drives the node. The node holds pointers into itself
 * (its queues' storage): it works where lsvd_node_init put it, and a copy needs an init of its
 * own.
 *
 * Return values follow the error rule of error.h: every function that can fail returns int;
 * LSVD_OK (0) when done as asked; a negative LSVD_ERR_* when refused or failed; a positive value
 * is a success that carries something the caller must know, named in the function's contract
 * (LSVD_NODE_SYNC, LSVD_NODE_FRAME). Non-negative means the outputs are valid to use. The
 * functions check pointer arguments and return LSVD_ERR_ARGUMENT; a void function given NULL
 * does nothing. CiA 301 SDO abort codes and EMCY codes are data on the wire, never a return
 * value: lsvd_node_od_read/write give the abort code through an out parameter.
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
 *   - PDOs only when operational: targets (RPDO1-5) are taken then, joint command, status and
 *     the measured wrench (TPDO1-8) sent each cycle; their mappings change by CiA 301's procedure in
 *     pre-operational (pdo.h), and reset communication restores them. SDO in pre-operational and operational. A target's pose and
 *     twist are in the world frame (robot.h, frames: the robot's base frame placed by its
 *     mount), which lsvd_controller_set_target() turns into the robot's frame 0; the node sends
 *     joint values and codes only, no Cartesian quantity.
 *   - SYNC (0x080) with no data or one byte (the counter, CiA 301 with 0x1019): both run a cycle
 *     in sync mode (LSVD_NODE_SYNC). Another length runs none: counted (wrong_length) and
 *     answered with EMCY 0x8240 (detail: the length), once until a SYNC of a right length.
 *   - the robot (0x2300-0x230C, docs/canopen.md#downloading-a-robot): writes in pre-operational
 *     go to a staged set the node holds (lsvd_node_geometry), in the robot file's terms; "load"
 *     written to 0x2300:1 with the arm at rest checks the whole set as one robot and, only if it
 *     passes, gives it to the controller, which restarts from rest. The robot's joint limits are
 *     then the envelope of the settings (0x2101-0x2103) and the robot NMT reset node keeps (the
 *     arm on the bus is the committed one), and 0x1010 stores it (below); a refused commit
 *     leaves the robot in use as it was and says why in 0x2300:3. Reads give
 *     the staged set; on a node just started, and after reset node, it describes the robot in
 *     use.
 *   - store and restore (0x1010:1, 0x1011:1, CiA 301): the stored parameters are 0x1014, 0x1016,
 *     0x1017, 0x1019, 0x1029 (communication), the settings 0x2100-0x2103 and, once a robot
 *     download was committed, that robot (0x2301-0x230C): the entries LSVD_OD_STORED marks, not
 *     the PDO mappings (a master maps after each boot, and the DBC describes the defaults).
 *     "save" (LSVD_STORE_SAVE) stores them as they are, "load" (LSVD_STORE_LOAD) stores the
 *     defaults (a block without values); both only when not operational (0x08000022), any other
 *     value is refused with 0x08000020; the SDO answer comes when the integration has written
 *     the block (0x06060000 if it could not). What was last stored (or restored at start) is the
 *     node's power-on set: a power-on (lsvd_node_restore_block) takes all of it, NMT reset node
 *     its settings and communication objects (the robot in use stays, as above), reset
 *     communication its communication objects, each over the defaults. A block the node refuses (its size or magic,
 *     its checksum, another firmware's layout, or a value that the checks of an SDO write
 *     refuse) leaves the defaults in force: EMCY 0x5530 with the reason as detail
 *     (LSVD_NODE_STORE_BAD_*, else the index of the object refused), counted in 0x2200:15.
 *   - consumer heartbeat (0x1016, hbconsumer.h): a watched producer whose heartbeat stops for
 *     its time is a heartbeat event: EMCY 0x8130 (fault 0, detail: its node id), the motion
 *     stopped under control as on a target timeout (lsvd_controller_stop), the next target a new
 *     stream, and the error behaviour 0x1029:1: 0 (the default) pre-operational if operational,
 *     1 no change, 2 stopped; counted in 0x2200:16.
 *   - the target stream's counter rule, the EMCY codes and their rate limit: as documented in
 *     docs/safety.md and codec.h. A frame with one of the node's own transmit identifiers comes
 *     from another transmitter: refused (identifier_conflict), EMCY 0x8150.
 *
 * Memory: all state in one lsvd_node (its size: docs/api.md#sizes), plus the controller's.
 * Time: each call is bounded by its frame (the SDO server handles one request at a time) and the
 * table searches of od.h; a restore (at start, at a reset) goes through the stored entries; no
 * call loops on data otherwise.
 */
#ifndef LSVD_NODE_H
#define LSVD_NODE_H

#include <stdbool.h>
#include <stdint.h>

#include "codec.h"
#include "controller.h"
#include "emcy.h"
#include "error.h"
#include "hbconsumer.h"
#include "nmt.h"
#include "od.h"
#include "pdo.h"
#include "sdo.h"
#include "service.h"
#include "sync.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_NODE_SYNC  1 /* lsvd_node_receive: the frame was a SYNC, run a cycle */
#define LSVD_NODE_FRAME 1 /* lsvd_node_pop: a frame to send was copied */

/* Flags of a received frame (what lsvd_can_frame does not carry) */
#define LSVD_FRAME_EXTENDED 1u
#define LSVD_FRAME_REMOTE   2u
#define LSVD_FRAME_ERROR    4u
#define LSVD_FRAME_FD       8u

#define LSVD_NODE_STORE 1 /* lsvd_node_store_pending: a block waits to be written */

#define LSVD_NODE_OUT_QUEUE     32u               /* the node's own frames waiting to be sent */
#define LSVD_NODE_SDO_QUEUE     8u                /* SDO answers waiting to be sent */
#define LSVD_NODE_ERROR_HISTORY LSVD_EMCY_HISTORY /* entries of 0x1003 */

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

/* The robot download (0x2300-0x230C): the staged set, in the robot file's terms (base frame, m,
 * rad), and what its commits did. */
#define LSVD_NODE_GEOMETRY_REALS   90u         /* the REAL32 values of 0x2302-0x230C */
#define LSVD_NODE_GEOMETRY_LOAD    0x64616F6Cu /* "load" (CiA 301's signature), to 0x2300:1 */
#define LSVD_NODE_GEOMETRY_IN_USE  0u          /* 0x2300:2: the staged set is the robot in use */
#define LSVD_NODE_GEOMETRY_CHANGED 1u          /* written since the robot in use was committed */
#define LSVD_NODE_GEOMETRY_REFUSED 2u          /* its last commit was refused (0x2300:3 says why) */

typedef struct {
    uint8_t structure; /* 0x2301:1: lsvd_structure */
    uint8_t prismatic; /* 0x2301:2: bit i set, joint i+1 is prismatic */
    uint8_t state;     /* 0x2300:2: LSVD_NODE_GEOMETRY_* */
    int32_t refusal;   /* 0x2300:3: the LSVD_ERR_* of the last refused commit, 0 for none */
    uint32_t loads;    /* 0x2300:4: robots committed since power-on */
    /* REAL32 bits, in the order of the objects: joint axes (0x2302, 6 x 3), points (0x2303,
     * m), tool rotation (0x2304, rows) and position (0x2305, m), mount rotation (0x2306) and
     * position (0x2307, m), lower and upper position limits (0x2308, 0x2309), speed (0x230A),
     * acceleration (0x230B, 0: the default) and jerk limits (0x230C, 0: the default) */
    uint32_t value[LSVD_NODE_GEOMETRY_REALS];
} lsvd_node_geometry;

/* The block of the stored parameters (store and restore, above) */
#define LSVD_NODE_STORED           162u /* the entries LSVD_OD_STORED marks (a C test counts) */
#define LSVD_NODE_STORE_VERSION    1u
#define LSVD_NODE_STORE_HEADER     20u
#define LSVD_NODE_STORE_BYTES      (LSVD_NODE_STORE_HEADER + 4u * LSVD_NODE_STORED + 4u)
#define LSVD_NODE_STORE_PARAMETERS 1u /* flags: the values hold a set (without: the defaults) */
#define LSVD_NODE_STORE_ROBOT      2u /* flags: ... and a committed robot download */
/* Why a block was refused (EMCY 0x5530's detail; an object's index says which value) */
#define LSVD_NODE_STORE_BAD_SIZE     1u /* its length is not LSVD_NODE_STORE_BYTES, or no magic */
#define LSVD_NODE_STORE_BAD_CHECKSUM 2u /* the CRC-32 does not match: the memory is corrupt */
#define LSVD_NODE_STORE_BAD_LAYOUT   3u /* another version, count, layout or flags: not ours */

/* A CANopen node: its services, the target stream it feeds the controller, and the counters of
 * what it did not use. Start it with lsvd_node_init(); callers may read the counters and change
 * nothing but through the functions below. */
typedef struct {
    lsvd_controller *ctrl;
    lsvd_controller_config defaults; /* the power-on configuration with the robot in use (a
                                        committed robot replaces its robot): the envelope of the
                                        settings, restored by NMT reset node */
    lsvd_node_identity identity;
    uint8_t node_id;
    uint64_t now_us; /* the time of the last call that gave one */
    /* the CiA 301 services */
    lsvd_nmt nmt;             /* NMT state, heartbeat producer: 0x1017 */
    lsvd_hb_consumer hb;      /* heartbeat consumer: 0x1016 */
    lsvd_emcy emcy;           /* EMCY producer: 0x1001, 0x1003 */
    lsvd_sync sync;           /* SYNC consumer: 0x1005, 0x1019 */
    lsvd_sdo_server sdo;      /* SDO server */
    lsvd_rpdo rpdo;           /* RPDO1-5: the target's parts (0x2003) */
    lsvd_tpdo tpdo;           /* TPDO1-8: joint command, status, wrench (0x2001/2/4) */
    lsvd_frame_queue out;     /* the node's own traffic: heartbeat, EMCY, PDOs */
    lsvd_frame_queue sdo_out; /* SDO answers, popped after the own traffic */
    /* the target stream (docs/safety.md) */
    bool target_seen;
    int last_fault; /* the fault last reported by EMCY (0: none) */
    uint32_t cycle;
    bool have_counter;
    uint8_t last_counter;
    uint32_t counter_age;
    uint32_t targets_this_cycle;
    uint32_t targets_per_cycle_max;
    /* counters, since power-on (the services count their own) */
    uint32_t targets;
    uint32_t invalid_targets;
    uint32_t streams;
    uint32_t unknown_frames;
    uint32_t bad_length;
    uint32_t stalls;
    uint32_t settings_changes;   /* accepted writes of the controller's settings and robot
                                  commits (0x2200:13) */
    lsvd_node_geometry geometry; /* the robot download's staged set (0x2300-0x230C) */
    /* the stored parameters (0x1010, 0x1011) and the communication error's behaviour */
    uint8_t error_behaviour;           /* 0x1029:1: LSVD_ERROR_BEHAVIOUR_* */
    bool sync_length_reported;         /* EMCY 0x8240 sent since the last SYNC of a right length */
    bool resetting_node;               /* the reset under way is NMT reset node's */
    bool robot_downloaded;             /* defaults.robot is a committed download (it is stored) */
    uint32_t store_request;            /* LSVD_STORE_SAVE or _LOAD waiting to be written, or 0 */
    uint32_t stores;                   /* blocks written, since power-on */
    uint32_t store_failures;           /* blocks the integration could not write */
    uint32_t stored_refused;           /* blocks refused (0x2200:15) */
    lsvd_controller_config *restoring; /* while a block is applied: where its settings gather */
    uint8_t stored[LSVD_NODE_STORE_BYTES]; /* the power-on set: the block last written or
                                              restored, the defaults' at power-on */
    uint32_t rejected[LSVD_REJECT_COUNT];
    uint8_t last_reject; /* reported in the next Status */
    uint32_t emcy_quiet_until[LSVD_REJECT_COUNT];
    /* diagnostics */
    uint32_t exec_ns_last;
    uint32_t exec_ns_max;
    /* the queues' storage */
    lsvd_can_frame out_frames[LSVD_NODE_OUT_QUEUE];
    lsvd_can_frame sdo_frames[LSVD_NODE_SDO_QUEUE];
} lsvd_node;

/*
 * Start the node and queue its boot-up heartbeat (0x700 + node_id, one byte 0); the node is
 * then pre-operational and sends the next heartbeat one period later.
 *   node      out: cleared, then set.
 *   ctrl      in, kept: initialised and outliving the node; its configuration becomes the one
 *             NMT reset node restores, its robot the staged set of the robot download.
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
 * Returns LSVD_NODE_SYNC for a SYNC of length 0 or 1 (run a cycle in sync mode), LSVD_OK for
 * any other frame (used, or counted as not used), or LSVD_ERR_ARGUMENT (node or frame NULL;
 * nothing done). Time: bounded by the frame (one SDO request; a complete target runs
 * lsvd_controller_set_target()). Memory: state in *node and the controller.
 */
int lsvd_node_receive(lsvd_node *node, const lsvd_can_frame *frame, uint32_t flags,
                      uint64_t now_us);

/* Before the controller's call of cycle `cycle` (counted from 0, the loop's own count): the
 * target stream ages by the cycles since the previous call, a stall included. No effect on
 * NULL. O(1). */
void lsvd_node_cycle_begin(lsvd_node *node, uint32_t cycle);
/* After it, with the command next_angle (rad) and the return code the controller gave and the
 * call's execution time exec_ns (ns): an EMCY when the fault changed (0x0000 when it cleared; a
 * target timeout only once a target was seen) and, when operational, the enabled TPDOs by their
 * mappings (joint command, status and the controller's status.force, exec_time saturating at
 * 65535 eighths of a us; none when a joint does not fit the wire's INTEGER32). No effect if
 * node or next_angle is NULL. O(LSVD_TPDO_COUNT * LSVD_PDO_MAX_ENTRIES): at most 9 frames
 * queued. */
void lsvd_node_cycle_end(lsvd_node *node, const real_t next_angle[6], int code, uint32_t exec_ns);
/* Instead of cycle_end when the call overran its deadline and the loop aborts: EMCY 0x6100
 * (detail: exec_ns in us, saturating), Status "aborted" with the angles the robot holds (rad)
 * when operational, then NMT stopped and a heartbeat; the node stays stopped until an NMT
 * command. No effect if node or held_angle is NULL. O(1): at most 6 frames queued. */
void lsvd_node_overrun(lsvd_node *node, const real_t held_angle[6], uint32_t exec_ns);
/* The loop missed `periods` periods in a row (a stall): EMCY 0x6110 (detail: periods, saturating
 * at 65535), counted in stalls; not rate-limited. No effect on NULL. O(1). */
void lsvd_node_stall(lsvd_node *node, uint64_t periods);
/*
 * The node's timers at now_us (us, monotonic): the heartbeat (every 0x1017 ms, none for 0), the
 * SDO server's timeout (LSVD_SDO_TIMEOUT_US) and the end of a reset (then the boot-up). Call it
 * every cycle, while idle, and after receiving frames.
 *   next_us  in/out: in, the longest the caller would wait anyway; out, lowered to the time
 *            from now_us until the node's next timed event, if that comes sooner (left as it
 *            was when none is due: no heartbeat, no transfer, no reset). Calling again at
 *            now_us + *next_us finds the event due.
 * Returns LSVD_OK, or LSVD_ERR_ARGUMENT (node or next_us NULL; nothing done). O(1): at most
 * two frames queued.
 */
int lsvd_node_process(lsvd_node *node, uint64_t now_us, uint32_t *next_us);

/*
 * The block the integration read from its non-volatile memory, at start (after lsvd_node_init,
 * before the first cycle). The node checks it whole: its size and magic, its checksum, its
 * version, count, layout and flags, then each value through the checks an SDO write of it gets
 * (the robot as a commit, the settings as one configuration within the envelope of
 * lsvd_controller_config_check, the communication objects one by one), over the integration's
 * defaults; only if everything passes does it take the set, which becomes its power-on set.
 *   block  in: len bytes (a block of the defaults, from "load", takes nothing).
 * Returns LSVD_OK; LSVD_ERR_STORED for a block refused (the defaults in force, EMCY 0x5530 with
 * the reason as detail, counted in stored_refused); LSVD_ERR_ARGUMENT for node or block NULL
 * (nothing done). O(entries^2): each value through the dictionary's search.
 */
int lsvd_node_restore_block(lsvd_node *node, const uint8_t *block, size_t len);
/* Whether a block waits to be written ("save" or "load" written by SDO): LSVD_NODE_STORE, or
 * LSVD_OK when none; LSVD_ERR_ARGUMENT for NULL. O(1). */
int lsvd_node_store_pending(const lsvd_node *node);
/* The block to write, into buf (at least LSVD_NODE_STORE_BYTES): after "save" the stored
 * parameters as they are now, after "load" the defaults' block, with nothing waiting the
 * power-on set. Returns LSVD_NODE_STORE_BYTES (the length written), or LSVD_ERR_ARGUMENT (NULL,
 * cap too small; buf untouched). O(entries). */
int lsvd_node_store_block(lsvd_node *node, uint8_t *buf, size_t cap);
/* The integration wrote the block (result LSVD_OK: it becomes the power-on set; the SDO write
 * is confirmed) or could not (any other value: the SDO write is aborted with 0x06060000, counted
 * in store_failures). Returns LSVD_OK, or LSVD_ERR_ARGUMENT (NULL, or no block waiting).
 * O(entries). */
int lsvd_node_store_done(lsvd_node *node, int result);

/* The next frame to send, copied to *frame: the oldest of the node's own traffic (heartbeat,
 * EMCY, PDOs), else the oldest SDO answer. Returns LSVD_NODE_FRAME when it copied one, LSVD_OK
 * when there is none (*frame untouched), or LSVD_ERR_ARGUMENT (node or frame NULL). The own
 * traffic's queue holds LSVD_NODE_OUT_QUEUE frames, the SDO answers' LSVD_NODE_SDO_QUEUE; a
 * frame that found its queue full was dropped and counted in out.dropped or sdo_out.dropped.
 * O(1). */
int lsvd_node_pop(lsvd_node *node, lsvd_can_frame *frame);

/* The Status state (LSVD_STATE_*, non-negative) of a step's return code: STOPPED when not
 * operational, WAITING before a streaming controller's first accepted target, else TRACKING
 * for LSVD_CTRL_OK and HOLDING for a fault (never ABORTED: lsvd_node_overrun sends that); or
 * LSVD_ERR_ARGUMENT for a NULL node. O(1), no side effect. */
int lsvd_node_status_state(const lsvd_node *node, int code);

/* SDO-level access to the dictionary, as the server does it (for integration and tests). Both
 * return LSVD_OK; LSVD_ERR_ARGUMENT for a NULL pointer (nothing done, *abort untouched); or,
 * when the dictionary refuses, a negative code with the CiA 301 abort code the SDO server would
 * answer (LSVD_SDO_ABORT_*, od.h) in *abort (0 on success): LSVD_ERR_SETTING_LOW (LOW),
 * LSVD_ERR_SETTING_HIGH (HIGH), LSVD_ERR_SETTING_ORDER (MAX_MIN), LSVD_ERR_LENGTH (LENGTH),
 * LSVD_ERR_RANGE (RANGE), else LSVD_ERR_ARGUMENT (NO_OBJECT, NO_SUBINDEX, READ_ONLY, STATE,
 * GENERAL). O(entries) for the table search.
 * Read: the value's little-endian bytes into data (at most cap; strings cut at
 * LSVD_OD_MAX_BYTES), its size in *len. Refused with NO_OBJECT, NO_SUBINDEX or GENERAL (cap too
 * small); data and *len untouched then. */
int lsvd_node_od_read(lsvd_node *node, uint16_t index, uint8_t sub, uint8_t *data, size_t cap,
                      size_t *len, uint32_t *abort);
/* Write: len bytes, exactly the type's size. Refused with NO_OBJECT, NO_SUBINDEX, READ_ONLY,
 * LENGTH, STATE (while operational: a controller setting, 0x1019, an entry of the robot
 * 0x2300-0x230C, or a heartbeat period 0x1017 of 0 or longer than the one running, since a
 * master watches it then; a setting or a robot commit while the arm is not at rest), HIGH or
 * LOW (an integer outside the entry's range; a setting outside the range of
 * lsvd_controller_config_check() with the power-on configuration as the envelope: a limit that
 * would loosen or turn off), MAX_MIN (servo_hard_stop not above servo_lower) or RANGE (1 for
 * 0x1019, a non-finite REAL32, a commit signature other than "load"). An accepted setting
 * re-initialises the controller and counts in settings_changes; a refused one leaves it as it
 * was (od.h). A robot commit (0x2300:1 = LSVD_NODE_GEOMETRY_LOAD) that the staged set fails
 * keeps the robot in use, puts the firmware's code in geometry.refusal (0x2300:3) and aborts
 * with RANGE (a rotation not proper: LSVD_ERR_QUATERNION; a structure the robot's checks
 * refuse: its LSVD_ERR_AXIS .. _PRISMATIC; a mount that is not a rotation: LSVD_ERR_MOUNT),
 * MAX_MIN (a lower position limit above the upper one: LSVD_ERR_LIMITS), LOW (a speed,
 * acceleration or jerk limit < 0, a speed of 0: LSVD_ERR_LIMITS; below the range of
 * lsvd_controller_config_check(): LSVD_ERR_SETTING_LOW) or HIGH (above it:
 * LSVD_ERR_SETTING_HIGH); this function then returns the code of the abort as above
 * (LSVD_ERR_RANGE, ...). An accepted commit re-initialises the controller with the robot, makes it the envelope's and
 * counts in settings_changes and geometry.loads. "save" to 0x1010:1 or "load" to 0x1011:1
 * returns LSVD_OK: the block then waits to be written (lsvd_node_store_pending); another value
 * is refused with LSVD_SDO_ABORT_STORE (LSVD_ERR_ARGUMENT). */
int lsvd_node_od_write(lsvd_node *node, uint16_t index, uint8_t sub, const uint8_t *data,
                       size_t len, uint32_t *abort);

/* The range a REAL32 setting of the object dictionary accepts (0x2100's reals, 0x2101-0x2103),
 * as lsvd_controller_setting_range() gives it for the field the entry writes: what the EDS's
 * LowLimit and HighLimit say. Returns LSVD_OK, or LSVD_ERR_ARGUMENT for a NULL output or an
 * entry that is not such a setting. O(entries), no state. */
int lsvd_node_setting_range(uint16_t index, uint8_t sub, real_t *low, real_t *high, bool *open,
                            bool *off);

/* Name of an LSVD_REJECT_* reason (the DBC's value table of Status.reject, in snake case): a
 * static string, "?" for reason >= LSVD_REJECT_COUNT, never NULL. O(1). */
const char *lsvd_node_reject_name(unsigned reason);
/* The identifiers the node node_id transmits, in this order: EMCY, heartbeat, TPDO1-8 (their
 * default identifiers) and the SDO response (11 in all). Writes at most cap of them to ids; returns how many were
 * written (non-negative), or LSVD_ERR_ARGUMENT (ids NULL, node_id outside 1..127). O(1), no
 * state. */
int lsvd_node_transmit_ids(uint8_t node_id, uint32_t *ids, size_t cap);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_NODE_H */
