/*
 * lsvd/od.h: the node's CANopen object dictionary (CiA 301): one table of entries, the single
 * source from which the SDO server answers and the EDS (firmware/lsvd.eds) is generated
 * (host/lsvd/eds.py; a test checks the shipped file against this table), and the access to the
 * values it describes.
 *
 * Each entry is one (index, subindex) with its CiA 301 data type, its access, whether it may be
 * mapped into a PDO, whether it may be written only when the node is not operational, and the
 * range of an integer value. The dictionary is data: it holds no value. An lsvd_od names where
 * the values live, as three functions and their context (CANopenNode's OD extensions, one for
 * the whole table): the node's (node.h) reads and stores them in its services and in the
 * controller it drives. lsvd_od_read and lsvd_od_write check an access against the entry (its
 * existence, access, length, the device state, an integer's range) and convert between the
 * values and the little-endian bytes of an SDO transfer; the store function checks what only the
 * value's owner knows (node.h, lsvd_node_od_write: a controller setting within the power-on
 * envelope, with the arm at rest).
 *
 * Abort codes: lsvd_od_find, lsvd_od_read and lsvd_od_write give the CiA 301 SDO abort code
 * (LSVD_SDO_ABORT_*, 0 on success) that an SDO server puts on the bus. They are the interface
 * between the node's own files (its SDO server, node.h's access functions); an integration uses
 * lsvd_node_od_read/lsvd_node_od_write (node.h), which follow the error rule of error.h.
 * Their pointers non-NULL, unchecked.
 * Time: a linear search of the table per access; no allocation. Memory: the table is static
 * const; every value lives where the lsvd_od's functions keep it.
 */
#ifndef LSVD_OD_H
#define LSVD_OD_H

#include <stdbool.h>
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
#define LSVD_OD_RXPDO   0x40u /* written by an RPDO (a target object): never by SDO */
#define LSVD_OD_STORED  0x80u /* a parameter that 0x1010 stores (node.h, store and restore) */

/* Object types of the EDS */
#define LSVD_OD_VAR    0x7u
#define LSVD_OD_ARRAY  0x8u
#define LSVD_OD_RECORD 0x9u

/* SDO abort codes (CiA 301) */
#define LSVD_SDO_ABORT_TOGGLE       0x05030000u /* toggle bit not alternated */
#define LSVD_SDO_ABORT_TIMEOUT      0x05040000u /* SDO protocol timed out */
#define LSVD_SDO_ABORT_COMMAND      0x05040001u /* command specifier not valid or unknown */
#define LSVD_SDO_ABORT_ACCESS       0x06010000u /* unsupported access to an object */
#define LSVD_SDO_ABORT_WRITE_ONLY   0x06010001u /* attempt to read a write-only object */
#define LSVD_SDO_ABORT_READ_ONLY    0x06010002u /* attempt to write a read-only object */
#define LSVD_SDO_ABORT_NO_OBJECT    0x06020000u /* object does not exist */
#define LSVD_SDO_ABORT_NO_MAP       0x06040041u /* object cannot be mapped to the PDO */
#define LSVD_SDO_ABORT_MAP_LENGTH   0x06040042u /* the mapped objects would exceed the PDO */
#define LSVD_SDO_ABORT_INCOMPATIBLE 0x06040043u /* general parameter incompatibility */
#define LSVD_SDO_ABORT_HARDWARE     0x06060000u /* access failed due to a hardware error */
#define LSVD_SDO_ABORT_LENGTH       0x06070010u /* data type does not match, length mismatch */
#define LSVD_SDO_ABORT_NO_SUBINDEX  0x06090011u /* subindex does not exist */
#define LSVD_SDO_ABORT_RANGE        0x06090030u /* value range of parameter exceeded */
#define LSVD_SDO_ABORT_HIGH         0x06090031u /* value of parameter written too high */
#define LSVD_SDO_ABORT_LOW          0x06090032u /* value of parameter written too low */
#define LSVD_SDO_ABORT_MAX_MIN      0x06090036u /* maximum value is less than minimum value */
#define LSVD_SDO_ABORT_GENERAL      0x08000000u /* general error */
#define LSVD_SDO_ABORT_STORE        0x08000020u /* data cannot be transferred or stored */
#define LSVD_SDO_ABORT_STATE        0x08000022u /* not in the present device state */

#define LSVD_OD_MAX_BYTES 32u /* the longest value (a VISIBLE_STRING) */

/* What a store function returns for a write it took but answers later (not an abort code, whose
 * values all have high bits): the SDO server holds the answer until its owner completes it
 * (sdo.h, lsvd_sdo_server_complete), as the node does for 0x1010 and 0x1011 (node.h). */
#define LSVD_OD_DEFERRED 1u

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
    uint8_t field;       /* which value (firmware/src/od_fields.h) */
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

/* Where the values of the dictionary live: the functions that give and take them, with their
 * context, and the device state the access is checked against. */
typedef struct {
    /* the value of an integer or REAL32 entry, as the bits of its type */
    uint32_t (*value)(void *ctx, const lsvd_od_entry *entry);
    /* the text of a VISIBLE_STRING entry, NUL-terminated, never NULL */
    const char *(*text)(void *ctx, const lsvd_od_entry *entry);
    /* store a writable entry's checked raw value: 0, the abort code of a refusal (nothing
     * changed then), or LSVD_OD_DEFERRED (taken; its answer comes later) */
    uint32_t (*store)(void *ctx, const lsvd_od_entry *entry, uint32_t raw);
    void *ctx;
    bool operational; /* entries with LSVD_OD_PREOP are refused (LSVD_SDO_ABORT_STATE) */
} lsvd_od;

/* Read (index, sub): the value's little-endian bytes into data (at most cap; a string cut at
 * LSVD_OD_MAX_BYTES), its size in *len. Returns 0, or the abort code NO_OBJECT, NO_SUBINDEX or
 * GENERAL (cap too small); data and *len untouched then. O(entries). */
uint32_t lsvd_od_read(const lsvd_od *od, uint16_t index, uint8_t sub, uint8_t *data, size_t cap,
                      size_t *len);
/* Write (index, sub) with len bytes, exactly the type's size. Returns 0, or the abort code
 * NO_OBJECT, NO_SUBINDEX, READ_ONLY, LENGTH, STATE (LSVD_OD_PREOP while operational; an
 * LSVD_OD_RXPDO object, which only its RPDO writes), LOW or
 * HIGH (an integer outside the entry's range), or the store function's (LSVD_OD_DEFERRED
 * included). O(entries). */
uint32_t lsvd_od_write(const lsvd_od *od, uint16_t index, uint8_t sub, const uint8_t *data,
                       size_t len);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_OD_H */
