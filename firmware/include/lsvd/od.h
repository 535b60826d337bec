/*
 * lsvd/od.h: the node's CANopen object dictionary (CiA 301): one table of entries, the single
 * source from which the SDO server answers and the EDS (firmware/lsvd.eds) is generated
 * (host/lsvd/eds.py; a test checks the shipped file against this table).
 *
 * Each entry is one (index, subindex) with its CiA 301 data type, its access, whether it may be
 * mapped into a PDO, whether it may be written only when the node is not operational, and the
 * range of an integer value. The values live in the node (lsvd_node, node.h) and in the
 * controller it drives; lsvd_od_read/lsvd_od_write convert between them and the little-endian
 * bytes of an SDO transfer. Writes to the controller's settings re-initialise the controller with
 * the new configuration, which lsvd_controller_init checks (a refused value is "out of range").
 * A re-initialisation restarts the controller (path start, target and status are lost); a
 * refused value, eps included, leaves the running controller as it was (lsvd_controller_init
 * checks everything before it writes anything). Every setting goes through
 * lsvd_controller_config_check() with the node's power-on configuration as the envelope: a bus
 * client may tighten a safety limit, never loosen it or turn it off; and a setting changes only
 * with the arm at rest (lsvd_controller_at_rest), else LSVD_SDO_ABORT_STATE.
 *
 * Error codes are the CiA 301 SDO abort codes (LSVD_SDO_ABORT_*), 0 on success.
 * Time: a linear search of the table (165 entries) per access; no allocation. Memory: the table
 * is static const; every value lives in the lsvd_node and its controller.
 */
#ifndef LSVD_OD_H
#define LSVD_OD_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* CiA 301 data types */
#define LSVD_OD_BOOLEAN        0x0001u
#define LSVD_OD_INTEGER8       0x0002u
#define LSVD_OD_INTEGER16      0x0003u
#define LSVD_OD_INTEGER32      0x0004u
#define LSVD_OD_UNSIGNED8      0x0005u
#define LSVD_OD_UNSIGNED16     0x0006u
#define LSVD_OD_UNSIGNED32     0x0007u
#define LSVD_OD_REAL32         0x0008u
#define LSVD_OD_VISIBLE_STRING 0x0009u

/* Entry flags */
#define LSVD_OD_READ    0x01u /* may be read */
#define LSVD_OD_WRITE   0x02u /* may be written */
#define LSVD_OD_PDO     0x04u /* may be mapped into a PDO */
#define LSVD_OD_PREOP   0x08u /* written only when not operational */
#define LSVD_OD_NODE_ID 0x10u /* its default is $NODEID + the value (a COB-ID) */
#define LSVD_OD_CONST   0x20u /* never changes */

/* Object types of the EDS */
#define LSVD_OD_VAR    0x7u
#define LSVD_OD_ARRAY  0x8u
#define LSVD_OD_RECORD 0x9u

/* SDO abort codes (CiA 301) */
#define LSVD_SDO_ABORT_TOGGLE      0x05030000u /* toggle bit not alternated */
#define LSVD_SDO_ABORT_TIMEOUT     0x05040000u /* SDO protocol timed out */
#define LSVD_SDO_ABORT_COMMAND     0x05040001u /* command specifier not valid or unknown */
#define LSVD_SDO_ABORT_ACCESS      0x06010000u /* unsupported access to an object */
#define LSVD_SDO_ABORT_WRITE_ONLY  0x06010001u /* attempt to read a write-only object */
#define LSVD_SDO_ABORT_READ_ONLY   0x06010002u /* attempt to write a read-only object */
#define LSVD_SDO_ABORT_NO_OBJECT   0x06020000u /* object does not exist */
#define LSVD_SDO_ABORT_LENGTH      0x06070010u /* data type does not match, length mismatch */
#define LSVD_SDO_ABORT_NO_SUBINDEX 0x06090011u /* subindex does not exist */
#define LSVD_SDO_ABORT_RANGE       0x06090030u /* value range of parameter exceeded */
#define LSVD_SDO_ABORT_HIGH        0x06090031u /* value of parameter written too high */
#define LSVD_SDO_ABORT_LOW         0x06090032u /* value of parameter written too low */
#define LSVD_SDO_ABORT_MAX_MIN     0x06090036u /* maximum value is less than minimum value */
#define LSVD_SDO_ABORT_GENERAL     0x08000000u /* general error */
#define LSVD_SDO_ABORT_STATE       0x08000022u /* not in the present device state */

#define LSVD_OD_MAX_BYTES 32u /* the longest value (a VISIBLE_STRING) */

/* LSVD_OD_NAMES: 1 keeps every entry's names, which the EDS generator on the host reads (the
 * Python package's build defines it); 0, the default, leaves them out of a firmware build, which
 * never sends them (the code size per module on a Cortex-M4F:
 * docs/benchmarks.md#cortex-m4f-build-make-cross). */
#ifndef LSVD_OD_NAMES
#define LSVD_OD_NAMES 0
#endif

/* One (index, subindex) of the dictionary: an entry of the static const table of od.c. */
typedef struct {
    uint16_t index;
    uint8_t sub;
    uint8_t object_type; /* LSVD_OD_VAR / _ARRAY / _RECORD: of the object the entry belongs to */
    uint16_t type;       /* LSVD_OD_* data type */
    uint8_t flags;       /* LSVD_OD_READ | ... */
    uint8_t field;       /* which value (od.c) */
    int32_t low;         /* integers: the accepted range of a write, low .. high */
    uint32_t high;
#if LSVD_OD_NAMES
    const char *object; /* the object's name (ParameterName of the index) */
    const char *name;   /* the entry's name (of the subindex; the object's for a VAR) */
#endif
} lsvd_od_entry;

/* The table, in index order: the number of its entries. O(1), no state. */
size_t lsvd_od_count(void);
/* Entry i (0 .. lsvd_od_count() - 1), static storage; NULL past the end. O(1), no state. */
const lsvd_od_entry *lsvd_od_at(size_t i);
/* The entry of (index, sub), or NULL; then *abort (if abort is not NULL) is
 * LSVD_SDO_ABORT_NO_SUBINDEX when the index exists, else LSVD_SDO_ABORT_NO_OBJECT; on success
 * *abort is untouched. O(entries): a linear search, no state. */
const lsvd_od_entry *lsvd_od_find(uint16_t index, uint8_t sub, uint32_t *abort);
/* The size in bytes of a value of a CiA 301 data type (LSVD_OD_BOOLEAN .. LSVD_OD_REAL32): 1, 2
 * or 4; 0 for LSVD_OD_VISIBLE_STRING (a string's size is its current length, which only the
 * value knows) and any other type. O(1), no state. */
size_t lsvd_od_type_size(uint16_t type);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_OD_H */
