/* codec.c: the CAN messages of firmware/lsvd.dbc. See lsvd/codec.h. */
#include "lsvd/codec.h"

#include <stddef.h>
#include <string.h>

#include "protocol_tables.h"

typedef struct {
    uint8_t start;  /* bit position of the least significant bit (Intel order) */
    uint8_t length; /* bits */
    bool is_signed;
    real_t scale; /* physical = raw * scale (a power of two) */
} signal_def;

typedef struct {
    uint16_t base; /* identifier; + node id (^ xor_id) unless it is a broadcast */
    bool per_node;
    uint8_t xor_id; /* PDO5 and PDO6: PDO1's and PDO2's identifiers of node id ^ 0x40 */
    uint8_t dlc;
    uint8_t count;
    signal_def sig[LSVD_CODEC_MAX_SIGNALS];
} message_def;

#define U(start, len)                {start, len, false, LSVD_R(1.0)}
#define S(start, len, signed, scale) {start, len, signed, scale}

/* In LSVD_MSG_* order, generated with firmware/lsvd.dbc from one description (tests/test_codec.py
 * checks the two with cantools). */
static const message_def messages[LSVD_MSG_COUNT] = {LSVD_PROTOCOL_MESSAGES};
/* physical = raw * scale of each object of 0x2003 (sub - 1) */
static const real_t target_scale[LSVD_PDO_TARGET_OBJECTS] = {LSVD_PROTOCOL_TARGET_SCALES};
/* the 0x2003 sub of each signal of Target1..5 */
static const uint8_t target_subs[LSVD_RPDO_COUNT][4] = {LSVD_PROTOCOL_TARGET_SUBS};

static uint32_t identifier(const message_def *m, uint8_t node)
{
    return (uint32_t)m->base + (m->per_node ? (uint32_t)(node ^ m->xor_id) : 0u);
}

lsvd_msg_kind lsvd_codec_classify(uint8_t node, const lsvd_can_frame *frame)
{
    int k;
    if (frame == NULL) {
        return LSVD_MSG_UNKNOWN;
    }
    for (k = 0; k < (int)LSVD_MSG_COUNT; ++k) {
        if (identifier(&messages[k], node) == frame->id) {
            return (lsvd_msg_kind)k;
        }
    }
    return LSVD_MSG_UNKNOWN;
}

int lsvd_codec_signal_count(lsvd_msg_kind kind)
{
    if ((int)kind < 0 || (int)kind >= (int)LSVD_MSG_COUNT) {
        return LSVD_ERR_ARGUMENT;
    }
    return messages[kind].count;
}

static void put_bits(uint8_t *data, unsigned start, unsigned length, uint32_t raw)
{
    unsigned i;
    for (i = 0; i < length; ++i) {
        const unsigned bit = start + i;
        if ((raw >> i) & 1u) {
            data[bit / 8u] = (uint8_t)(data[bit / 8u] | (1u << (bit % 8u)));
        }
    }
}

static uint32_t get_bits(const uint8_t *data, unsigned start, unsigned length)
{
    uint32_t raw = 0u;
    unsigned i;
    for (i = 0; i < length; ++i) {
        const unsigned bit = start + i;
        raw |= (uint32_t)((data[bit / 8u] >> (bit % 8u)) & 1u) << i;
    }
    return raw;
}

/* Round half away from zero without libm's lround (not on every freestanding target). */
static int64_t round_to_int(real_t x)
{
    return (int64_t)(x >= LSVD_R(0.0) ? x + LSVD_R(0.5) : x - LSVD_R(0.5));
}

/* The message of a kind, or NULL when the arguments do not fit it. */
static const message_def *message_of(lsvd_msg_kind kind, const void *values, const void *frame)
{
    if (frame == NULL || (int)kind < 0 || (int)kind >= (int)LSVD_MSG_COUNT ||
        (values == NULL && messages[kind].count > 0u)) {
        return NULL;
    }
    return &messages[kind];
}

int lsvd_codec_pack(lsvd_msg_kind kind, uint8_t node, const real_t *values, lsvd_can_frame *frame)
{
    const message_def *m = message_of(kind, values, frame);
    int s;
    if (m == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    memset(frame, 0, sizeof *frame);
    frame->id = identifier(m, node);
    frame->len = m->dlc;
    for (s = 0; s < (int)m->count; ++s) {
        const signal_def *sig = &m->sig[s];
        const real_t scaled = values[s] / sig->scale;
        const int64_t lo = sig->is_signed ? -((int64_t)1 << (sig->length - 1u)) : 0;
        const int64_t hi = sig->is_signed ? ((int64_t)1 << (sig->length - 1u)) - 1
                                          : ((int64_t)1 << sig->length) - 1;
        int64_t raw;
        if (!lsvd_isfinite(values[s])) {
            return LSVD_ERR_NOT_FINITE;
        }
        /* compare as reals first (a huge value must not overflow the conversion) */
        if (scaled < (real_t)lo - LSVD_R(0.5) || scaled > (real_t)hi + LSVD_R(0.5)) {
            return LSVD_ERR_RANGE;
        }
        raw = round_to_int(scaled);
        raw = raw < lo ? lo : (raw > hi ? hi : raw);
        /* the low `length` bits of the two's complement */
        put_bits(frame->data, sig->start, sig->length,
                 (uint32_t)((uint64_t)raw & (((uint64_t)1 << sig->length) - 1u)));
    }
    return 0;
}

int lsvd_codec_unpack(lsvd_msg_kind kind, const lsvd_can_frame *frame, real_t *values)
{
    const message_def *m = message_of(kind, values, frame);
    int s;
    if (m == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    if (frame->len != m->dlc) {
        return LSVD_ERR_LENGTH;
    }
    for (s = 0; s < (int)m->count; ++s) {
        const signal_def *sig = &m->sig[s];
        const uint32_t raw = get_bits(frame->data, sig->start, sig->length);
        int64_t value = (int64_t)raw;
        if (sig->is_signed && ((raw >> (sig->length - 1u)) & 1u)) {
            value -= (int64_t)1 << sig->length; /* two's complement */
        }
        values[s] = (real_t)value * sig->scale;
    }
    return 0;
}

void lsvd_target_assembler_init(lsvd_target_assembler *a)
{
    if (a != NULL) {
        memset(a, 0, sizeof *a);
    }
}

/* The target of a complete assembly's objects: scaled, the rotation of the unit quaternion
 * (w >= 0 implied), normalised against the 16-bit rounding. */
static int target_of(const int32_t raw[LSVD_PDO_TARGET_OBJECTS], lsvd_target *target)
{
    real_t v[LSVD_PDO_TARGET_OBJECTS];
    real_t x, y, z, n, w, s;
    int i;
    for (i = 0; i < (int)LSVD_PDO_TARGET_OBJECTS; ++i) {
        v[i] = (real_t)raw[i] * target_scale[i];
    }
    x = v[4];
    y = v[5];
    z = v[6];
    n = x * x + y * y + z * z;
    if (n > LSVD_R(1.0) + LSVD_R(4.0) * target_scale[4]) {
        return LSVD_ERR_QUATERNION;
    }
    w = n < LSVD_R(1.0) ? lsvd_sqrt(LSVD_R(1.0) - n) : LSVD_R(0.0);
    for (i = 0; i < 3; ++i) {
        target->position[i] = v[1 + i];
        target->velocity[i] = v[7 + i];
        target->velocity[i + 3] = v[10 + i];
    }
    s = LSVD_R(2.0) / (w * w + n);
    target->rotation[0][0] = LSVD_R(1.0) - s * (y * y + z * z);
    target->rotation[0][1] = s * (x * y - w * z);
    target->rotation[0][2] = s * (x * z + w * y);
    target->rotation[1][0] = s * (x * y + w * z);
    target->rotation[1][1] = LSVD_R(1.0) - s * (x * x + z * z);
    target->rotation[1][2] = s * (y * z - w * x);
    target->rotation[2][0] = s * (x * z - w * y);
    target->rotation[2][1] = s * (y * z + w * x);
    target->rotation[2][2] = LSVD_R(1.0) - s * (x * x + y * y);
    return 1;
}

int lsvd_target_assembler_put(lsvd_target_assembler *a, unsigned part, uint32_t required,
                              uint8_t counter, const uint8_t *subs, const int32_t *raw, unsigned n,
                              lsvd_target *target)
{
    unsigned k;
    int rc;
    if (a == NULL || subs == NULL || (raw == NULL && n > 0u) || target == NULL || part > 31u ||
        required == 0u) {
        return LSVD_ERR_ARGUMENT;
    }
    for (k = 0u; k < n; ++k) {
        if (subs[k] < 1u || subs[k] > LSVD_PDO_TARGET_OBJECTS) {
            return LSVD_ERR_ARGUMENT;
        }
    }
    if (a->parts != 0u && counter != a->counter) {
        a->parts = 0u; /* a new target: drop the incomplete one */
        a->dropped = a->dropped + 1u;
    }
    if (a->parts == 0u) {
        memset(a->raw, 0, sizeof a->raw); /* objects no part carries are 0 */
    }
    a->counter = counter;
    a->parts |= 1u << part;
    for (k = 0u; k < n; ++k) {
        a->raw[subs[k] - 1u] = raw[k];
    }
    a->raw[0] = counter;
    if ((a->parts & required) != required) {
        return 0;
    }
    a->parts = 0u;
    rc = target_of(a->raw, target);
    return rc;
}

int lsvd_target_assembler_feed(lsvd_target_assembler *a, lsvd_msg_kind kind, const real_t *values,
                               lsvd_target *target)
{
    const int part = (int)kind - (int)LSVD_MSG_TARGET1;
    int32_t raw[LSVD_CODEC_MAX_SIGNALS];
    int s;
    if (a == NULL || values == NULL || part < 0 || part >= (int)LSVD_RPDO_COUNT) {
        return LSVD_ERR_ARGUMENT;
    }
    for (s = 0; s < (int)messages[kind].count; ++s) {
        raw[s] = (int32_t)round_to_int(values[s] / messages[kind].sig[s].scale);
    }
    return lsvd_target_assembler_put(a, (unsigned)part, (1u << LSVD_RPDO_COUNT) - 1u,
                                     (uint8_t)values[0], target_subs[part], raw,
                                     messages[kind].count, target);
}
