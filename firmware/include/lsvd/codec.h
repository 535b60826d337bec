/*
 * lsvd/codec.h: the CAN messages of firmware/lsvd.dbc, packed and unpacked without I/O.
 *
 * Identifiers follow the CANopen predefined connection set (CiA 301) for a node id: NMT 0x000,
 * SYNC 0x080, EMCY 0x080+N, RPDO1-4 0x200/0x300/0x400/0x500+N (the Cartesian target, Target1..4),
 * TPDO1-3 0x180/0x280/0x380+N (the joint command), TPDO4 0x480+N (the status), heartbeat 0x700+N.
 * Signals are little-endian integers with power-of-two scales, so a value decoded here equals the
 * one cantools decodes from the same frame. lsvd_codec_pack/unpack convert between a frame and the
 * message's signal values in DBC order; the target assembler joins Target1..4 of one counter into
 * an lsvd_target, never parts of two targets.
 *
 * Error codes (negative): LSVD_ERR_ARGUMENT (NULL, unknown kind), _ERR_RANGE (a value does not
 * fit its signal), _ERR_NOT_FINITE, _ERR_LENGTH (a frame whose length is not the message's),
 * _ERR_QUATERNION (x^2 + y^2 + z^2 > 1 beyond rounding).
 *
 * Time: O(signals) bit operations per frame (at most 64 bits); no allocation, no state but the
 * assembler's (in the lsvd_target_assembler passed). Nothing here checks a frame's identifier
 * against its kind: classify first, then unpack with the kind found.
 */
#ifndef LSVD_CODEC_H
#define LSVD_CODEC_H

#include <stdbool.h>
#include <stdint.h>

#include "error.h"
#include "real.h"
#include "target.h"

/* The node of the CAN link (node.h) uses this codec; the codec knows nothing of the node. */

#ifdef __cplusplus
extern "C" {
#endif

/* A classic CAN frame, independent of any driver's frame type. */
typedef struct {
    uint32_t id; /* 11-bit identifier */
    uint8_t len; /* 0..8 */
    uint8_t data[8];
} lsvd_can_frame;

#define LSVD_CAN_NODE_DEFAULT  1u
#define LSVD_CODEC_MAX_SIGNALS 8

/* The messages of firmware/lsvd.dbc, in its order, each with its signals in DBC order (the order
 * of values[] below). Physical units: x, y, z m; qx, qy, qz the unit quaternion's vector part;
 * vx, vy, vz m/s; wx, wy, wz rad/s; q1..q6 rad; exec_time us; the others plain integers. */
typedef enum {
    LSVD_MSG_NMT = 0,   /* command, node */
    LSVD_MSG_SYNC,      /* (no signals) */
    LSVD_MSG_EMCY,      /* error_code, error_register, fault, cycle, detail */
    LSVD_MSG_HEARTBEAT, /* state */
    LSVD_MSG_TARGET1,   /* counter, x, y, qx */
    LSVD_MSG_TARGET2,   /* counter, z, qy, qz */
    LSVD_MSG_TARGET3,   /* counter, vx, vy, vz */
    LSVD_MSG_TARGET4,   /* counter, wx, wy, wz */
    LSVD_MSG_JOINT1,    /* counter, q1, q2 */
    LSVD_MSG_JOINT2,    /* counter, q3, q4 */
    LSVD_MSG_JOINT3,    /* counter, q5, q6 */
    LSVD_MSG_STATUS,    /* counter, cycle, exec_time (us), fault, regions, reject, state,
                               limited */
    LSVD_MSG_COUNT,
    LSVD_MSG_UNKNOWN = -1
} lsvd_msg_kind;

/* NMT commands and states (CiA 301) */
#define LSVD_NMT_START                 0x01u
#define LSVD_NMT_STOP                  0x02u
#define LSVD_NMT_PRE_OPERATIONAL       0x80u
#define LSVD_NMT_RESET_NODE            0x81u
#define LSVD_NMT_STATE_BOOT_UP         0x00u
#define LSVD_NMT_STATE_STOPPED         0x04u
#define LSVD_NMT_STATE_OPERATIONAL     0x05u
#define LSVD_NMT_STATE_PRE_OPERATIONAL 0x7Fu

/* EMCY error codes */
#define LSVD_EMCY_ERROR_RESET          0x0000u
#define LSVD_EMCY_DEADLINE_OVERRUN     0x6100u
#define LSVD_EMCY_LOOP_STALLED         0x6110u /* the control loop missed more periods than allowed */
#define LSVD_EMCY_IDENTIFIER_COLLISION 0x8150u /* another transmitter uses one of our identifiers */
#define LSVD_EMCY_TARGET_TIMEOUT       0x8130u
#define LSVD_EMCY_INVALID_TARGET       0x8210u
#define LSVD_EMCY_INVALID_INPUT        0xFF02u
#define LSVD_EMCY_JOINT_LIMIT          0xFF03u
#define LSVD_EMCY_SOLVER_REFUSED       0xFF05u
#define LSVD_EMCY_NUMERIC_FAULT        0xFF06u

/* Status.reject: why the last rejected frame was rejected */
#define LSVD_REJECT_NONE                0u
#define LSVD_REJECT_WRONG_LENGTH        1u  /* one of our identifiers with a wrong length */
#define LSVD_REJECT_NOT_OPERATIONAL     2u  /* a target while not operational */
#define LSVD_REJECT_STALE_COUNTER       3u  /* a target counter behind the stream's */
#define LSVD_REJECT_DUPLICATE_COUNTER   4u  /* the stream's last counter again */
#define LSVD_REJECT_INCOMPLETE_TARGET   5u  /* parts of a target superseded before completion */
#define LSVD_REJECT_INVALID_QUATERNION  6u  /* x^2 + y^2 + z^2 > 1 */
#define LSVD_REJECT_INVALID_TARGET      7u  /* non-finite target values */
#define LSVD_REJECT_UNREACHABLE         8u  /* target outside the robot's reach */
#define LSVD_REJECT_JUMP                9u  /* target farther than the jump bound from the tool */
#define LSVD_REJECT_NMT_OTHER_NODE      10u /* NMT for another node (ignored) */
#define LSVD_REJECT_UNKNOWN_IDENTIFIER  11u /* an identifier not of this protocol and node */
#define LSVD_REJECT_NOT_CLASSIC         12u /* extended, remote or error frame */
#define LSVD_REJECT_IDENTIFIER_CONFLICT 13u /* one of the node's own transmit identifiers */
#define LSVD_REJECT_FEEDFORWARD         14u /* feed-forward above the tool speed limits */
#define LSVD_REJECT_TURN                15u /* turned too far from the tool's orientation */
#define LSVD_REJECT_COUNT               16u

/* Status.state */
#define LSVD_STATE_WAITING  0u /* no target yet */
#define LSVD_STATE_TRACKING 1u
#define LSVD_STATE_HOLDING  2u /* a fault holds the robot */
#define LSVD_STATE_STOPPED  3u /* NMT not operational */
#define LSVD_STATE_ABORTED  4u /* deadline overrun */

/* The kind of a frame for node id `node` (1..127; with 0 the EMCY identifier is SYNC's), by its
 * identifier alone (length and data are not looked at): LSVD_MSG_UNKNOWN for any other
 * identifier or a NULL frame. O(LSVD_MSG_COUNT) compares, no state. */
lsvd_msg_kind lsvd_codec_classify(uint8_t node, const lsvd_can_frame *frame);
/* Number of signals of a kind (0..LSVD_CODEC_MAX_SIGNALS), or LSVD_ERR_ARGUMENT for a kind
 * outside LSVD_MSG_NMT..LSVD_MSG_STATUS. O(1). */
int lsvd_codec_signal_count(lsvd_msg_kind kind);

/*
 * Pack a message: the identifier (plus node for the per-node messages), the length and data.
 *   kind    in: LSVD_MSG_NMT .. LSVD_MSG_STATUS.       node  in: node id (unused by NMT, SYNC).
 *   values  in: lsvd_codec_signal_count(kind) physical values, DBC order (units above), finite;
 *           may be NULL for SYNC.                        frame out: cleared, then filled.
 * Values are rounded to the nearest step (half away from zero); within half a step outside the
 * signal's range they saturate. Returns 0, LSVD_ERR_ARGUMENT (NULL, unknown kind; frame
 * untouched), LSVD_ERR_NOT_FINITE or LSVD_ERR_RANGE (frame then partly written: do not send).
 * Time: O(bits of the message). Memory: stack only, no state.
 */
int lsvd_codec_pack(lsvd_msg_kind kind, uint8_t node, const real_t *values, lsvd_can_frame *frame);
/*
 * Unpack a frame of kind `kind` (its identifier is not checked) into values (out,
 * lsvd_codec_signal_count(kind) reals, physical units, DBC order; may be NULL for SYNC).
 * Every bit pattern decodes. Returns 0, LSVD_ERR_ARGUMENT (NULL, unknown kind) or
 * LSVD_ERR_LENGTH (frame->len is not the message's); values untouched on error.
 * Time: O(bits of the message). Memory: stack only, no state.
 */
int lsvd_codec_unpack(lsvd_msg_kind kind, const lsvd_can_frame *frame, real_t *values);

/* Where signal s (0 .. count - 1) of a kind sits: its first bit (Intel order), its length in
 * bits, whether it is signed. Returns 0 or LSVD_ERR_ARGUMENT (a bad kind or s, a NULL output;
 * outputs untouched). O(1), no state. */
int lsvd_codec_signal_bits(lsvd_msg_kind kind, int s, uint8_t *start, uint8_t *length,
                           bool *is_signed);
/* The raw integer of signal s in a frame (sign-extended), as a PDO-mapped object holds it;
 * frame->len is not checked. Returns 0 or LSVD_ERR_ARGUMENT (NULL, a bad kind or s; *raw
 * untouched). O(bits of the signal), no state. */
int lsvd_codec_raw(lsvd_msg_kind kind, const lsvd_can_frame *frame, int s, int32_t *raw);

/* Joins Target1..4 of one counter into an lsvd_target. All its state is here: clear it with
 * lsvd_target_assembler_init() before the first feed. */
typedef struct {
    uint8_t counter;     /* counter of the parts held */
    uint8_t parts;       /* bit k: Target(k+1) held */
    real_t values[4][4]; /* their signal values */
    uint32_t dropped;    /* incomplete targets dropped because a newer counter arrived */
} lsvd_target_assembler;

/* Clear *a: no part held, dropped = 0; nothing for NULL. O(1). */
void lsvd_target_assembler_init(lsvd_target_assembler *a);
/*
 * Feed the unpacked values of a Target1..4 frame.
 *   a       in/out: initialised.    kind  in: LSVD_MSG_TARGET1 .. LSVD_MSG_TARGET4.
 *   values  in: the 4 values lsvd_codec_unpack() gave for kind, counter first.
 *   target  out: written only when 1 is returned (rotation from the normalised quaternion).
 * A part with a new counter starts a new target (the incomplete one is dropped and counted); a
 * part again with the same counter replaces the one held. Returns 1 when all four parts of one
 * counter are in, 0 while incomplete, LSVD_ERR_QUATERNION (qx^2 + qy^2 + qz^2 > 1 beyond 4
 * steps; the assembly is reset) or LSVD_ERR_ARGUMENT (NULL, another kind; *a untouched).
 * Time: O(1), one sqrt. Memory: state in *a only.
 */
int lsvd_target_assembler_feed(lsvd_target_assembler *a, lsvd_msg_kind kind, const real_t *values,
                               lsvd_target *target);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_CODEC_H */
