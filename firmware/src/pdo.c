/* pdo.c: RPDO1-5 (the target's parts), TPDO1-8 (joint command, status and wrench), their mappings and
 * the CiA 301 writes that change them. See lsvd/pdo.h. */
#include "lsvd/pdo.h"

#include <string.h>

#include "lsvd/od.h"
#include "protocol_tables.h"

/* A mappable object: its bits (the type's), whether it is received (0x2003) or sent, where its
 * value is (the sub - 1 of 0x2003; the place in lsvd_tpdo.value), its scale (physical = raw *
 * scale). */
typedef struct {
    uint16_t index;
    uint8_t sub;
    uint8_t bits;
    bool is_signed;
    bool rx;
    uint8_t slot;
    real_t scale;
} pdo_object;

/* A default PDO: identifier base + (node id ^ xor_id), its mapping. */
typedef struct {
    uint16_t base;
    uint8_t xor_id;
    uint8_t count;
    uint32_t entry[LSVD_PDO_MAX_ENTRIES];
} pdo_default;

#define OBJECT_COUNT                                                                               \
    (LSVD_PDO_JOINT_OBJECTS + LSVD_PDO_STATUS_OBJECTS + LSVD_PDO_TARGET_OBJECTS +                  \
     LSVD_PDO_WRENCH_OBJECTS)
/* the wrench's rows in the object table and its slots in lsvd_tpdo.value */
#define WRENCH_ROW  (LSVD_PDO_JOINT_OBJECTS + LSVD_PDO_STATUS_OBJECTS + LSVD_PDO_TARGET_OBJECTS)
#define WRENCH_SLOT (LSVD_PDO_JOINT_OBJECTS + LSVD_PDO_STATUS_OBJECTS)

static const pdo_object objects[OBJECT_COUNT] = {LSVD_PROTOCOL_PDO_OBJECTS};
static const pdo_default rpdo_defaults[LSVD_RPDO_COUNT] = {LSVD_PROTOCOL_RPDO_DEFAULTS};
static const pdo_default tpdo_defaults[LSVD_TPDO_COUNT] = {LSVD_PROTOCOL_TPDO_DEFAULTS};

/* The row of the object of a mapping entry, for its direction and with its type's bits, or -1. */
static int object_of(uint32_t entry, bool rx)
{
    int k;
    for (k = 0; k < (int)OBJECT_COUNT; ++k) {
        const pdo_object *o = &objects[k];
        if (o->rx == rx && entry == ((uint32_t)o->index << 16 | (uint32_t)o->sub << 8 | o->bits)) {
            return k;
        }
    }
    return -1;
}

/* The bytes of a mapping's entries 1..count (all mappable: written through write_entry). */
static unsigned mapped_bytes(const lsvd_pdo_map *m, uint8_t count)
{
    unsigned bits = 0u;
    unsigned k;
    for (k = 0u; k < count; ++k) {
        bits += m->entry[k] & 0xFFu;
    }
    return bits / 8u;
}

static void set_default(lsvd_pdo_map *m, const pdo_default *d, uint8_t node_id, bool rx)
{
    unsigned k;
    memset(m, 0, sizeof *m);
    m->cob_id = (uint32_t)d->base + (uint32_t)(node_id ^ d->xor_id);
    for (k = 0u; k < d->count; ++k) {
        m->entry[k] = d->entry[k];
        m->object[k] = (uint8_t)object_of(d->entry[k], rx); /* the defaults are mappable */
    }
    m->count = d->count;
    m->length = (uint8_t)mapped_bytes(m, m->count);
}

uint32_t lsvd_pdo_default_id(bool rx, unsigned p, uint8_t node_id)
{
    const pdo_default *d = rx ? &rpdo_defaults[p] : &tpdo_defaults[p];
    return (uint32_t)d->base + (uint32_t)(node_id ^ d->xor_id);
}

void lsvd_rpdo_reset(lsvd_rpdo *rpdo)
{
    unsigned p;
    for (p = 0u; p < LSVD_RPDO_COUNT; ++p) {
        set_default(&rpdo->map[p], &rpdo_defaults[p], rpdo->node_id, true);
    }
    rpdo->assembler.parts = 0u;
}

void lsvd_rpdo_init(lsvd_rpdo *rpdo, uint8_t node_id)
{
    memset(rpdo, 0, sizeof *rpdo);
    rpdo->node_id = node_id;
    lsvd_target_assembler_init(&rpdo->assembler);
    lsvd_rpdo_reset(rpdo);
}

static int find(const lsvd_pdo_map *maps, unsigned n, uint32_t id)
{
    unsigned p;
    for (p = 0u; p < n; ++p) {
        if (!(maps[p].cob_id & LSVD_PDO_NOT_VALID) && (maps[p].cob_id & 0x7FFu) == id) {
            return (int)p;
        }
    }
    return -1;
}

int lsvd_rpdo_find(const lsvd_rpdo *rpdo, uint32_t id)
{
    return find(rpdo->map, LSVD_RPDO_COUNT, id);
}

/* The RPDOs that complete a target: enabled, mapping something. */
static uint32_t required_parts(const lsvd_rpdo *rpdo)
{
    uint32_t mask = 0u;
    unsigned p;
    for (p = 0u; p < LSVD_RPDO_COUNT; ++p) {
        if (!(rpdo->map[p].cob_id & LSVD_PDO_NOT_VALID) && rpdo->map[p].count > 0u) {
            mask |= 1u << p;
        }
    }
    return mask;
}

/* The little-endian integer of `bits` at data[offset], sign-extended when signed. */
static int32_t get_le(const uint8_t *data, unsigned offset, unsigned bits, bool is_signed)
{
    uint32_t u = 0u;
    unsigned i;
    int32_t v;
    for (i = 0u; i < bits / 8u; ++i) {
        u |= (uint32_t)data[offset + i] << (8u * i);
    }
    if (is_signed && bits < 32u && ((u >> (bits - 1u)) & 1u)) {
        u |= ~((1u << bits) - 1u); /* two's complement */
    }
    memcpy(&v, &u, sizeof v);
    return v;
}

int lsvd_rpdo_receive(lsvd_rpdo *rpdo, int p, const lsvd_can_frame *f, lsvd_target *target,
                      uint8_t *counter, bool *superseded)
{
    const lsvd_pdo_map *m = &rpdo->map[p];
    uint8_t subs[LSVD_PDO_MAX_ENTRIES];
    int32_t raw[LSVD_PDO_MAX_ENTRIES];
    unsigned offset = 0u;
    unsigned k;
    uint32_t dropped;
    int rc;
    if (m->count == 0u || f->len != m->length) {
        return LSVD_ERR_LENGTH;
    }
    *counter = 0u;
    for (k = 0u; k < m->count; ++k) {
        const pdo_object *o = &objects[m->object[k]];
        subs[k] = o->sub;
        raw[k] = get_le(f->data, offset, o->bits, o->is_signed);
        offset += o->bits / 8u;
        if (o->sub == 1u) {
            *counter = (uint8_t)raw[k];
        }
    }
    dropped = rpdo->assembler.dropped;
    rc = lsvd_target_assembler_put(&rpdo->assembler, (unsigned)p, required_parts(rpdo), *counter,
                                   subs, raw, m->count, target);
    *superseded = rpdo->assembler.dropped != dropped;
    if (rc == 1) {
        memcpy(rpdo->last, rpdo->assembler.raw, sizeof rpdo->last);
        return LSVD_RPDO_COMPLETE;
    }
    return rc;
}

void lsvd_tpdo_reset(lsvd_tpdo *tpdo)
{
    unsigned p;
    for (p = 0u; p < LSVD_TPDO_COUNT; ++p) {
        set_default(&tpdo->map[p], &tpdo_defaults[p], tpdo->node_id, false);
    }
}

void lsvd_tpdo_init(lsvd_tpdo *tpdo, uint8_t node_id)
{
    memset(tpdo, 0, sizeof *tpdo);
    tpdo->node_id = node_id;
    lsvd_tpdo_reset(tpdo);
}

int lsvd_tpdo_find(const lsvd_tpdo *tpdo, uint32_t id)
{
    return find(tpdo->map, LSVD_TPDO_COUNT, id);
}

/* Round half away from zero without libm's lround (not on every freestanding target). */
static int64_t round_to_int(real_t x)
{
    return (int64_t)(x >= LSVD_R(0.0) ? x + LSVD_R(0.5) : x - LSVD_R(0.5));
}

/* The frame of one TPDO from the objects' values. */
static void encode(const lsvd_tpdo *tpdo, const lsvd_pdo_map *m, lsvd_can_frame *f)
{
    unsigned offset = 0u;
    unsigned k;
    memset(f, 0, sizeof *f);
    f->id = m->cob_id & 0x7FFu;
    f->len = m->length;
    for (k = 0u; k < m->count; ++k) {
        const pdo_object *o = &objects[m->object[k]];
        uint32_t u;
        unsigned i;
        memcpy(&u, &tpdo->value[o->slot], sizeof u);
        for (i = 0u; i < o->bits / 8u; ++i) {
            f->data[offset + i] = (uint8_t)(u >> (8u * i));
        }
        offset += o->bits / 8u;
    }
}

/* The wrench's INTEGER16s: rounded, saturating at the type's range, 0 for a value not finite. */
static void wrench_values(lsvd_tpdo *tpdo, const real_t wrench[6])
{
    unsigned k;
    for (k = 0u; k < LSVD_PDO_WRENCH_OBJECTS; ++k) {
        const real_t scaled = wrench[k] / objects[WRENCH_ROW + k].scale;
        int32_t v = 0;
        if (lsvd_isfinite(scaled)) {
            v = scaled >= LSVD_R(32767.0)    ? 32767
                : scaled <= LSVD_R(-32768.0) ? -32768
                                             : (int32_t)round_to_int(scaled);
        }
        tpdo->value[WRENCH_SLOT + k] = v;
    }
}

int lsvd_tpdo_cycle(lsvd_tpdo *tpdo, const real_t q[6], const uint32_t status[8],
                    const real_t wrench[6], lsvd_frame_queue *out)
{
    int32_t joints[LSVD_PDO_JOINT_OBJECTS];
    unsigned k;
    for (k = 0u; k < LSVD_PDO_JOINT_OBJECTS; ++k) {
        const real_t scaled = q[k] / objects[k].scale; /* 0x2001 comes first */
        if (!lsvd_isfinite(q[k])) {
            return LSVD_ERR_NOT_FINITE;
        }
        /* compare as reals first (a huge value must not overflow the conversion) */
        if (scaled < LSVD_R(-2147483648.0) || scaled >= LSVD_R(2147483647.0)) {
            return LSVD_ERR_RANGE;
        }
        joints[k] = (int32_t)round_to_int(scaled);
    }
    memcpy(tpdo->value, joints, sizeof joints);
    for (k = 0u; k < LSVD_PDO_STATUS_OBJECTS; ++k) {
        /* the status objects are UNSIGNED8 and UNSIGNED16: the low bits of their type */
        const uint32_t mask = (1u << objects[LSVD_PDO_JOINT_OBJECTS + k].bits) - 1u;
        tpdo->value[LSVD_PDO_JOINT_OBJECTS + k] = (int32_t)(status[k] & mask);
    }
    wrench_values(tpdo, wrench);
    for (k = 0u; k < LSVD_TPDO_COUNT; ++k) {
        const lsvd_pdo_map *m = &tpdo->map[k];
        if (!(m->cob_id & LSVD_PDO_NOT_VALID) && m->count > 0u) {
            lsvd_can_frame f;
            encode(tpdo, m, &f);
            lsvd_frame_queue_push(out, &f);
        }
    }
    return LSVD_OK;
}

int32_t lsvd_tpdo_value(const lsvd_tpdo *tpdo, uint16_t index, uint8_t sub)
{
    const unsigned first = index == 0x2001u   ? 0u
                           : index == 0x2002u ? LSVD_PDO_JOINT_OBJECTS
                                              : WRENCH_SLOT;
    return tpdo->value[first + sub - 1u];
}

uint32_t lsvd_pdo_write_cob_id(lsvd_pdo_map *map, uint32_t own_id, uint32_t cob_id)
{
    /* bit 30 (RTR) ignored; bit 29 would be an extended frame; the identifier is the PDO's */
    if ((cob_id & 0x20000000u) || (cob_id & 0x1FFFFFFFu) != own_id) {
        return LSVD_SDO_ABORT_RANGE;
    }
    map->cob_id = (cob_id & LSVD_PDO_NOT_VALID) | own_id;
    return 0u;
}

uint32_t lsvd_pdo_write_count(lsvd_pdo_map *map, bool rx, uint8_t count)
{
    bool counter = false;
    unsigned k;
    if (!(map->cob_id & LSVD_PDO_NOT_VALID)) {
        return LSVD_SDO_ABORT_STATE; /* disable the PDO first */
    }
    if (count > LSVD_PDO_MAX_ENTRIES) {
        return LSVD_SDO_ABORT_MAP_LENGTH;
    }
    for (k = 0u; k < count; ++k) {
        if (map->entry[k] == 0u) {
            return LSVD_SDO_ABORT_NO_MAP; /* an entry not written */
        }
        counter = counter || map->entry[k] == LSVD_PDO_COUNTER;
    }
    if (mapped_bytes(map, count) > 8u) {
        return LSVD_SDO_ABORT_MAP_LENGTH;
    }
    if (rx && count > 0u && !counter) {
        return LSVD_SDO_ABORT_INCOMPATIBLE; /* a target's part without its counter */
    }
    map->count = count;
    map->length = (uint8_t)mapped_bytes(map, count);
    return 0u;
}

uint32_t lsvd_pdo_write_entry(lsvd_pdo_map *map, bool rx, uint8_t sub, uint32_t value)
{
    int k;
    if (!(map->cob_id & LSVD_PDO_NOT_VALID) || map->count != 0u) {
        return LSVD_SDO_ABORT_STATE; /* disable the PDO and write 0 to sub 0 first */
    }
    if (value == 0u) {
        map->entry[sub - 1u] = 0u;
        return 0u;
    }
    k = object_of(value, rx);
    if (k < 0) {
        return LSVD_SDO_ABORT_NO_MAP;
    }
    map->entry[sub - 1u] = value;
    map->object[sub - 1u] = (uint8_t)k;
    return 0u;
}
