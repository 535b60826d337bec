/*
 * lsvd/codec.h: the CAN messages of firmware/lsvd.dbc, packed and unpacked without I/O.
 *
 * Identifiers follow the CANopen predefined connection set (CiA 301) for a node id: NMT 0x000,
 * SYNC 0x080, EMCY 0x080+N, heartbeat 0x700+N, and the PDOs in their default mapping
 * (host/lsvd/wire.py, docs/can.md): RPDO1-5 the Cartesian target (Target1..5), TPDO1-6 the
 * joint command with the status (JointCommand1..6), TPDO7-8 the measured wrench (Wrench1..2);
 * PDO1-4 on 0x180/0x200 ... 0x480/0x500+N, PDO5 to PDO8 on PDO1's to PDO4's identifiers of
 * node id N ^ 0x40. Every signal is a whole
 * little-endian CiA 301 integer (UNSIGNED8/16, INTEGER16/32) with a power-of-two scale, so a
 * value decoded here equals the one cantools decodes from the same frame. The message kinds, the
 * codes and the layouts are generated from the protocol's one description (protocol.h,
 * src/protocol_tables.h: `make protocol`). lsvd_codec_pack/unpack convert between a frame and the
 * message's signal values in DBC order; the node's PDOs follow their current mapping instead
 * (pdo.h), with the target assembler below, which joins the parts of one counter into an
 * lsvd_target, never parts of two targets.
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
#include "protocol.h"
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

/* The kind of a frame for node id `node` (1..127; with 0 the EMCY identifier is SYNC's), by its
 * identifier alone (length and data are not looked at): LSVD_MSG_UNKNOWN for any other
 * identifier or a NULL frame. O(LSVD_MSG_COUNT) compares, no state. */
lsvd_msg_kind lsvd_codec_classify(uint8_t node, const lsvd_can_frame *frame);
/* Number of signals of a kind (0..LSVD_CODEC_MAX_SIGNALS), or LSVD_ERR_ARGUMENT for a kind
 * outside LSVD_MSG_NMT..LSVD_MSG_JOINT6. O(1). */
int lsvd_codec_signal_count(lsvd_msg_kind kind);

/*
 * Pack a message: the identifier (plus node for the per-node messages), the length and data.
 *   kind    in: LSVD_MSG_NMT .. LSVD_MSG_JOINT6.       node  in: node id (unused by NMT, SYNC).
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

/* Joins the parts of one target (RPDOs with one counter) into an lsvd_target. All its state is
 * here: clear it with lsvd_target_assembler_init() before the first part. The objects of 0x2003
 * (sub 1 the counter, 2-4 x y z, 5-7 qx qy qz, 8-10 v, 11-13 w; raw integers) that no part
 * carries are 0 in the target. */
typedef struct {
    uint8_t counter;                      /* counter of the parts held */
    uint32_t parts;                       /* bit k: part k held */
    int32_t raw[LSVD_PDO_TARGET_OBJECTS]; /* 0x2003:1..13 of the target being joined */
    uint32_t dropped;                     /* incomplete targets dropped for a newer counter */
} lsvd_target_assembler;

/* Clear *a: no part held, dropped = 0; nothing for NULL. O(1). */
void lsvd_target_assembler_init(lsvd_target_assembler *a);
/*
 * One part of the target of `counter`: n objects, subs[k] (1..13 of 0x2003) with raw value
 * raw[k] (the counter's own sub 1 may be among them).
 *   part      in: which part (0..31), e.g. the RPDO's number - 1.
 *   required  in: the parts that complete a target (bit k: part k), non-zero.
 *   target    out: written only when 1 is returned (rotation from the normalised quaternion).
 * A part with a new counter starts a new target (the incomplete one is dropped and counted); a
 * part again with the same counter replaces its objects. Returns 1 when every required part of
 * one counter is in (a->raw then holds the target's objects), 0 while incomplete,
 * LSVD_ERR_QUATERNION (qx^2 + qy^2 + qz^2 > 1 beyond 4 steps; the assembly is reset) or
 * LSVD_ERR_ARGUMENT (NULL, part > 31, required 0, a sub outside 1..13; *a untouched).
 * Time: O(n + 13), one sqrt. Memory: state in *a only.
 */
int lsvd_target_assembler_put(lsvd_target_assembler *a, unsigned part, uint32_t required,
                              uint8_t counter, const uint8_t *subs, const int32_t *raw, unsigned n,
                              lsvd_target *target);
/*
 * The same for a frame's values in the default layout: kind LSVD_MSG_TARGET1 .. TARGET5 with
 * the lsvd_codec_signal_count(kind) values lsvd_codec_unpack() gave (counter first); the five
 * default parts complete a target. Returns as lsvd_target_assembler_put (LSVD_ERR_ARGUMENT also
 * for another kind). Time: O(1), one sqrt.
 */
int lsvd_target_assembler_feed(lsvd_target_assembler *a, lsvd_msg_kind kind, const real_t *values,
                               lsvd_target *target);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_CODEC_H */
