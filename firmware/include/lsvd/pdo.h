/*
 * lsvd/pdo.h: the node's PDOs (CiA 301) and their mappings: RPDO1-5 carry the Cartesian target
 * (the objects of 0x2003), TPDO1-8 the joint command (0x2001), the status (0x2002) and the
 * measured wrench (0x2004). Every
 * object is an integer of a CiA 301 type (UNSIGNED8/16, INTEGER16/32) mapped whole, at a byte
 * boundary (granularity 8), so a standard master's PDO API encodes and decodes every frame.
 *
 * The mappings start as the default ones of the protocol's description (host/lsvd/wire.py,
 * generated into src/protocol_tables.h; docs/can.md) and are changed by the standard CiA 301
 * procedure, through the object dictionary (0x1400-0x1A05): set bit 31 of the PDO's COB-ID (sub
 * 1 of its communication parameter) to disable it, write 0 to sub 0 of its mapping, write the
 * entries (index << 16 | sub << 8 | bits), write their count to sub 0, clear bit 31. What the
 * firmware serves, and the abort code of the rest (the lsvd_pdo_write_* functions):
 *   - an RPDO maps objects of 0x2003 (1 counter, 2-4 x y z, 5-7 qx qy qz, 8-10 v, 11-13 w), a
 *     TPDO objects of 0x2001 (1-6 the joints), 0x2002 (1-8 the status) and 0x2004 (1-3 the
 *     force, 4-6 the torque), each with the bits
 *     of its type: anything else 0x06040041 (cannot be mapped);
 *   - at most LSVD_PDO_MAX_ENTRIES entries of at most 64 bits in all: 0x06040042 (length);
 *   - every RPDO that maps anything maps the counter 0x2003:1 (the target's parts are joined by
 *     it): 0x06040043 (general parameter incompatibility) otherwise;
 *   - a mapping is written only while its PDO is disabled, an entry only while sub 0 is 0:
 *     0x08000022 (state); a COB-ID whose identifier is not the PDO's own, or with bit 29 (an
 *     extended frame): 0x06090030 (value range). Bit 30 (RTR) is ignored: no PDO is requested
 *     by remote frames.
 * The node writes the parameters only when not operational (od.h's LSVD_OD_PREOP), and NMT reset
 * communication (and reset node) restores the defaults.
 *
 * A received RPDO decodes by its mapping: its length must be the mapped objects' bytes; its
 * objects go to the target assembler (codec.h), which completes a target when every enabled RPDO
 * that maps anything has arrived with one counter; the objects no enabled RPDO maps are 0 in it
 * (the feed-forward, say). A TPDO encodes the values of this cycle's objects by its mapping.
 *
 * Integration: the node (node.h) holds one lsvd_rpdo and one lsvd_tpdo and calls these functions
 * while operational; pointers non-NULL, unchecked (lsvd/service.h). Time: O(entries) per frame
 * and per parameter write (the object table's search is done when an entry is written), at most
 * LSVD_PDO_MAX_ENTRIES; O(LSVD_TPDO_COUNT * entries) per cycle. Memory: *rpdo, *tpdo only.
 */
#ifndef LSVD_PDO_H
#define LSVD_PDO_H

#include <stdbool.h>
#include <stdint.h>

#include "codec.h"
#include "protocol.h"
#include "service.h"
#include "target.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_RPDO_COMPLETE 1 /* lsvd_rpdo_receive: a complete target */

#define LSVD_PDO_NOT_VALID 0x80000000u /* COB-ID bit 31: the PDO is disabled */
#define LSVD_PDO_COUNTER   0x20030108u /* the mapping entry of the target's counter */

/* One PDO's communication and mapping parameters. */
typedef struct {
    uint32_t cob_id;                      /* bit 31: disabled; bits 0-10 the identifier */
    uint8_t count;                        /* mapped objects: sub 0 of the mapping */
    uint8_t length;                       /* their bytes: the frame's length */
    uint32_t entry[LSVD_PDO_MAX_ENTRIES]; /* index << 16 | sub << 8 | bits; 0: none */
    uint8_t object[LSVD_PDO_MAX_ENTRIES]; /* each entry's row of the object table */
} lsvd_pdo_map;

/* RPDO1-5: their mappings, the target being joined, the last complete target's objects. */
typedef struct {
    uint8_t node_id;
    lsvd_pdo_map map[LSVD_RPDO_COUNT];
    lsvd_target_assembler assembler;
    int32_t last[LSVD_PDO_TARGET_OBJECTS]; /* 0x2003:1..13 of the last complete target */
} lsvd_rpdo;

/* TPDO1-8: their mappings and the values of the objects they send (0x2001:1..6, then
 * 0x2002:1..8, then 0x2004:1..6), of the last cycle sent. */
typedef struct {
    uint8_t node_id;
    lsvd_pdo_map map[LSVD_TPDO_COUNT];
    int32_t value[LSVD_PDO_JOINT_OBJECTS + LSVD_PDO_STATUS_OBJECTS + LSVD_PDO_WRENCH_OBJECTS];
} lsvd_tpdo;

/* Power-on: the default mappings and COB-IDs for node_id, nothing held. O(entries). */
void lsvd_rpdo_init(lsvd_rpdo *rpdo, uint8_t node_id);
/* Reset communication: the default mappings again, the parts being joined dropped (the last
 * complete target's objects stay). */
void lsvd_rpdo_reset(lsvd_rpdo *rpdo);
/* The RPDO (0 .. LSVD_RPDO_COUNT - 1) that receives identifier id, or -1: none enabled has it.
 * O(LSVD_RPDO_COUNT). */
int lsvd_rpdo_find(const lsvd_rpdo *rpdo, uint32_t id);
/* One frame of RPDO p (lsvd_rpdo_find's). *counter: its counter (unless LSVD_ERR_LENGTH);
 * *superseded: whether it dropped the parts of an older, incomplete target. Returns
 * LSVD_RPDO_COMPLETE with the target in *target (its objects kept as the last), LSVD_OK while
 * parts are missing, LSVD_ERR_LENGTH (not the mapped length, or an RPDO that maps nothing:
 * nothing taken) or LSVD_ERR_QUATERNION (not a rotation: the parts held are dropped). */
int lsvd_rpdo_receive(lsvd_rpdo *rpdo, int p, const lsvd_can_frame *frame, lsvd_target *target,
                      uint8_t *counter, bool *superseded);

/* Power-on and reset communication: the default mappings and COB-IDs for node_id, the values
 * 0. O(entries). */
void lsvd_tpdo_init(lsvd_tpdo *tpdo, uint8_t node_id);
void lsvd_tpdo_reset(lsvd_tpdo *tpdo);
/* The TPDO that sends identifier id, or -1: none enabled has it. O(LSVD_TPDO_COUNT). */
int lsvd_tpdo_find(const lsvd_tpdo *tpdo, uint32_t id);
/*
 * One cycle: the joint command q (rad, or m; scaled to 0x2001's integers, half away from zero)
 * and the status objects' integers (0x2002:1..8, each within its type) and the wrench (N, N m;
 * 0x2004's INTEGER16s, rounded half away from zero, saturating at the type's range, 0 for a
 * value not finite) become the objects' values (the status's, the low bits of their types), and
 * every enabled TPDO that maps anything
 * is queued on out, in TPDO order. Returns
 * LSVD_OK, or LSVD_ERR_NOT_FINITE / LSVD_ERR_RANGE (a joint that is not finite or does not fit
 * an INTEGER32: nothing sent, the values of the last cycle kept). Time: O(TPDOs * entries).
 */
int lsvd_tpdo_cycle(lsvd_tpdo *tpdo, const real_t q[6], const uint32_t status[8],
                    const real_t wrench[6], lsvd_frame_queue *out);
/* The value of a TPDO-mapped object of the last cycle sent: (index, sub) 0x2001:1..6,
 * 0x2002:1..8 or 0x2004:1..6 (unchecked: the dictionary's entries). O(1). */
int32_t lsvd_tpdo_value(const lsvd_tpdo *tpdo, uint16_t index, uint8_t sub);

/* The default identifier (COB-ID without bit 31) of RPDO (rx) or TPDO p (0-based) for node_id.
 * O(1). */
uint32_t lsvd_pdo_default_id(bool rx, unsigned p, uint8_t node_id);
/*
 * The CiA 301 writes of a PDO's parameters (rx: an RPDO's): each returns 0 when taken, else the
 * SDO abort code of the refusal (od.h's LSVD_SDO_ABORT_*; *map unchanged then), as the header
 * says. cob_id: the written COB-ID, own_id the PDO's identifier (lsvd_pdo_default_id). count:
 * sub 0 of the mapping. sub 1..LSVD_PDO_MAX_ENTRIES, value: an entry (0 clears it). O(entries).
 */
uint32_t lsvd_pdo_write_cob_id(lsvd_pdo_map *map, uint32_t own_id, uint32_t cob_id);
uint32_t lsvd_pdo_write_count(lsvd_pdo_map *map, bool rx, uint8_t count);
uint32_t lsvd_pdo_write_entry(lsvd_pdo_map *map, bool rx, uint8_t sub, uint32_t value);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_PDO_H */
