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
 * Time: O(signals) bit operations per frame; no allocation, no state but the assembler's.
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
    uint32_t id;      /* 11-bit identifier */
    uint8_t len;      /* 0..8 */
    uint8_t data[8];
} lsvd_can_frame;

#define LSVD_CAN_NODE_DEFAULT 1u
#define LSVD_CODEC_MAX_SIGNALS 8

typedef enum {
    LSVD_MSG_NMT = 0,       /* command, node */
    LSVD_MSG_SYNC,          /* (no signals) */
    LSVD_MSG_EMCY,          /* error_code, error_register, fault, cycle, detail */
    LSVD_MSG_HEARTBEAT,     /* state */
    LSVD_MSG_TARGET1,       /* counter, x, y, qx */
    LSVD_MSG_TARGET2,       /* counter, z, qy, qz */
    LSVD_MSG_TARGET3,       /* counter, vx, vy, vz */
    LSVD_MSG_TARGET4,       /* counter, wx, wy, wz */
    LSVD_MSG_JOINT1,        /* counter, q1, q2 */
    LSVD_MSG_JOINT2,        /* counter, q3, q4 */
    LSVD_MSG_JOINT3,        /* counter, q5, q6 */
    LSVD_MSG_STATUS,        /* counter, cycle, exec_time (us), fault, regions, reject, state,
                               limited */
    LSVD_MSG_COUNT,
    LSVD_MSG_UNKNOWN = -1
} lsvd_msg_kind;

/* Errors: the negative LSVD_ERR_* of error.h (ARGUMENT, RANGE, NOT_FINITE, LENGTH, QUATERNION). */

/* NMT commands and states (CiA 301) */
#define LSVD_NMT_START 0x01u
#define LSVD_NMT_STOP 0x02u
#define LSVD_NMT_PREOPERATIONAL 0x80u
#define LSVD_NMT_RESET_NODE 0x81u
#define LSVD_NMT_STATE_BOOTUP 0x00u
#define LSVD_NMT_STATE_STOPPED 0x04u
#define LSVD_NMT_STATE_OPERATIONAL 0x05u
#define LSVD_NMT_STATE_PREOPERATIONAL 0x7Fu

/* EMCY error codes */
#define LSVD_EMCY_RESET 0x0000u
#define LSVD_EMCY_DEADLINE 0x6100u
#define LSVD_EMCY_STALL 0x6110u          /* the control loop missed more periods than allowed */
#define LSVD_EMCY_ID_COLLISION 0x8150u   /* another transmitter uses one of the node's identifiers */
#define LSVD_EMCY_TARGET_TIMEOUT 0x8130u
#define LSVD_EMCY_INVALID_TARGET 0x8210u
#define LSVD_EMCY_INVALID_INPUT 0xFF02u
#define LSVD_EMCY_JOINT_LIMIT 0xFF03u
#define LSVD_EMCY_SOLVER 0xFF05u
#define LSVD_EMCY_NUMERIC 0xFF06u

/* Status.reject: why the last rejected frame was rejected */
#define LSVD_REJECT_NONE 0u
#define LSVD_REJECT_LENGTH 1u          /* one of our identifiers with a wrong length */
#define LSVD_REJECT_NOT_OPERATIONAL 2u /* a target while not operational */
#define LSVD_REJECT_STALE 3u           /* a target counter behind the stream's (see can_node) */
#define LSVD_REJECT_DUPLICATE 4u       /* the stream's last counter again */
#define LSVD_REJECT_INCOMPLETE 5u      /* parts of a target superseded before completion */
#define LSVD_REJECT_QUATERNION 6u      /* x^2 + y^2 + z^2 > 1 */
#define LSVD_REJECT_INVALID 7u         /* non-finite target values */
#define LSVD_REJECT_UNREACHABLE 8u     /* target outside the robot's reach */
#define LSVD_REJECT_JUMP 9u            /* target farther than the jump bound from the tool */
#define LSVD_REJECT_OTHER_NODE 10u     /* NMT for another node (ignored) */
#define LSVD_REJECT_UNKNOWN_ID 11u     /* an identifier not of this protocol and node */
#define LSVD_REJECT_NOT_CLASSIC 12u    /* extended, remote or error frame */
#define LSVD_REJECT_ID_CONFLICT 13u    /* a frame with one of the node's own transmit identifiers */
#define LSVD_REJECT_FEEDFORWARD 14u    /* target feed-forward above the tool speed limits */
#define LSVD_REJECT_TURN 15u           /* target turned too far from the tool's orientation */
#define LSVD_REJECT_COUNT 16u

/* Status.state */
#define LSVD_STATE_WAITING 0u  /* no target yet */
#define LSVD_STATE_TRACKING 1u
#define LSVD_STATE_HOLDING 2u  /* a fault holds the robot */
#define LSVD_STATE_STOPPED 3u  /* NMT not operational */
#define LSVD_STATE_ABORTED 4u  /* deadline overrun */

/* The kind of a frame for this node (LSVD_MSG_UNKNOWN for anything else). */
lsvd_msg_kind lsvd_codec_classify(uint8_t node, const lsvd_can_frame *frame);
/* Number of signals of a kind, or a negative error. */
int lsvd_codec_signal_count(lsvd_msg_kind kind);

int lsvd_codec_pack(lsvd_msg_kind kind, uint8_t node, const real_t *values, lsvd_can_frame *frame);
int lsvd_codec_unpack(lsvd_msg_kind kind, const lsvd_can_frame *frame, real_t *values);

/* Where signal s of a kind sits: its first bit (Intel order), its length, whether it is signed.
 * Returns 0 or LSVD_ERR_ARGUMENT. */
int lsvd_codec_signal_bits(lsvd_msg_kind kind, int s, uint8_t *start, uint8_t *length,
                           bool *is_signed);
/* The raw integer of signal s in a frame (sign-extended), as a PDO-mapped object holds it. */
int lsvd_codec_raw(lsvd_msg_kind kind, const lsvd_can_frame *frame, int s, int32_t *raw);

typedef struct {
    uint8_t counter;        /* counter of the parts held */
    uint8_t parts;          /* bit k: Target(k+1) held */
    real_t values[4][4];    /* their signal values */
    uint32_t dropped;       /* incomplete targets dropped because a newer counter arrived */
} lsvd_target_assembler;

void lsvd_target_assembler_init(lsvd_target_assembler *a);
/* Feed the unpacked values of a Target1..4 frame. A part with a new counter starts a new target
 * (the incomplete one is dropped). Returns 1 with *target filled when all four parts of one
 * counter are in, 0 while incomplete, or a negative error (the assembly is reset). */
int lsvd_target_assembler_feed(lsvd_target_assembler *a, lsvd_msg_kind kind, const real_t *values,
                               lsvd_target *target);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_CODEC_H */
