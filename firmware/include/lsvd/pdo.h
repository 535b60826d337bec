/*
 * lsvd/pdo.h: the node's PDOs (CiA 301) with their fixed mapping: RPDO1-4 (Target1..4, the four
 * parts of one Cartesian target) and TPDO1-4 (the joint command in three frames and the Status),
 * the messages of codec.h on the identifiers of the predefined connection set.
 *
 * The RPDOs join the parts of one counter into an lsvd_target and keep the frames of the last
 * complete target; what a target means (the stream's counter rule, the controller) is the
 * caller's (node.h). The TPDOs pack the values their caller gives into the queue passed in and
 * keep the last frame of each. Both give the raw value of a mapped object from those frames
 * (0x2001-0x2003), and the mapping and COB-ID objects describe them (0x1400-0x1A03).
 *
 * Integration: the node (node.h) holds one lsvd_rpdo and one lsvd_tpdo and calls these
 * functions while operational; pointers non-NULL, unchecked (lsvd/service.h). Time: O(bits of the
 * message) per frame (codec.h). Memory: *rpdo, *tpdo only.
 */
#ifndef LSVD_PDO_H
#define LSVD_PDO_H

#include <stdbool.h>
#include <stdint.h>

#include "codec.h"
#include "service.h"
#include "target.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_PDO_COUNT 4u /* RPDOs and TPDOs, each */

#define LSVD_RPDO_COMPLETE 1 /* lsvd_rpdo_receive: a complete target */

/* RPDO1-4: the parts of the target being joined, and the last complete target's frames. */
typedef struct {
    lsvd_target_assembler assembler;
    lsvd_can_frame pending[LSVD_PDO_COUNT]; /* the parts of the target being joined */
    lsvd_can_frame last[LSVD_PDO_COUNT];    /* the last complete target's frames (0x2003) */
} lsvd_rpdo;

/* TPDO1-4: the last frame of each (0x2001, 0x2002). */
typedef struct {
    uint8_t node_id;
    lsvd_can_frame last[LSVD_PDO_COUNT];
} lsvd_tpdo;

/* Cleared: no part held, no frame kept. O(1). */
void lsvd_rpdo_init(lsvd_rpdo *rpdo);
/* Reset communication: the parts being joined are dropped (the frames kept stay). */
void lsvd_rpdo_reset(lsvd_rpdo *rpdo);
/* One frame of kind LSVD_MSG_TARGET1..4. *counter: its counter (unless LSVD_ERR_LENGTH);
 * *superseded: whether it dropped the parts of an older, incomplete target. Returns
 * LSVD_RPDO_COMPLETE with the target in *target (its frames kept as the last), LSVD_OK while
 * parts are missing, LSVD_ERR_LENGTH (not the message's length: nothing taken) or
 * LSVD_ERR_QUATERNION (not a rotation: the parts held are dropped). */
int lsvd_rpdo_receive(lsvd_rpdo *rpdo, lsvd_msg_kind kind, const lsvd_can_frame *frame,
                      lsvd_target *target, uint8_t *counter, bool *superseded);
/* The raw value of signal `signal` of the last complete target's frame of `kind` (0 before). */
int32_t lsvd_rpdo_raw(const lsvd_rpdo *rpdo, lsvd_msg_kind kind, int signal);

/* Cleared, for node_id. O(1). */
void lsvd_tpdo_init(lsvd_tpdo *tpdo, uint8_t node_id);
/* Pack kind LSVD_MSG_JOINT1..3 or LSVD_MSG_STATUS with `values` (codec.h) into out, and keep
 * it; a value that does not fit its signal sends nothing (the frame kept stays the previous). */
void lsvd_tpdo_send(lsvd_tpdo *tpdo, lsvd_msg_kind kind, const real_t *values,
                    lsvd_frame_queue *out);
/* The raw value of signal `signal` of the last frame sent of `kind` (0 before). */
int32_t lsvd_tpdo_raw(const lsvd_tpdo *tpdo, lsvd_msg_kind kind, int signal);

/* The mapping entry (index << 16 | sub << 8 | bits, 0x1600-0x1A03) of signal `signal` of the
 * PDO of `kind` (LSVD_MSG_TARGET1 .. LSVD_MSG_STATUS). O(1), no state. */
uint32_t lsvd_pdo_mapping(lsvd_msg_kind kind, int signal);
/* The COB-ID of the PDO of `kind` for node_id (0x1400-0x1803 sub 1). O(1), no state. */
uint32_t lsvd_pdo_cob_id(lsvd_msg_kind kind, uint8_t node_id);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_PDO_H */
