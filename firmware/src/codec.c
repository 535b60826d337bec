/* codec.c: the CAN messages of firmware/lsvd.dbc. See lsvd/codec.h. */
#include "lsvd/codec.h"

#include <stddef.h>
#include <string.h>

typedef struct {
    uint8_t start;  /* bit position of the least significant bit (Intel order) */
    uint8_t length; /* bits */
    bool is_signed;
    real_t scale; /* physical = raw * scale (a power of two) */
} signal_def;

typedef struct {
    uint16_t base; /* identifier; + node id unless it is a broadcast */
    bool per_node;
    uint8_t dlc;
    uint8_t count;
    signal_def sig[LSVD_CODEC_MAX_SIGNALS];
} message_def;

#define U(start, len) {start, len, false, LSVD_R(1.0)}
#define POS           LSVD_R(7.62939453125e-06)      /* 2^-17 m */
#define QUAT          LSVD_R(3.0517578125e-05)       /* 2^-15 */
#define VEL           LSVD_R(0.0001220703125)        /* 2^-13 m/s */
#define OMEGA         LSVD_R(0.0009765625)           /* 2^-10 rad/s */
#define JOINT         LSVD_R(5.9604644775390625e-08) /* 2^-24 rad */

/* In LSVD_MSG_* order; must match firmware/lsvd.dbc (tests/test_codec.py checks with cantools). */
static const message_def messages[LSVD_MSG_COUNT] = {
    {0x000u, false, 2u, 2u, {U(0, 8), U(8, 8)}},
    {0x080u, false, 0u, 0u, {U(0, 0)}},
    {0x080u, true, 8u, 5u, {U(0, 16), U(16, 8), U(24, 8), U(32, 16), U(48, 16)}},
    {0x700u, true, 1u, 1u, {U(0, 8)}},
    {0x200u,
     true,
     8u,
     4u,
     {U(0, 8), {8, 20, true, POS}, {28, 20, true, POS}, {48, 16, true, QUAT}}},
    {0x300u,
     true,
     8u,
     4u,
     {U(0, 8), {8, 20, true, POS}, {28, 16, true, QUAT}, {44, 16, true, QUAT}}},
    {0x400u, true, 8u, 4u, {U(0, 8), {8, 16, true, VEL}, {24, 16, true, VEL}, {40, 16, true, VEL}}},
    {0x500u,
     true,
     8u,
     4u,
     {U(0, 8), {8, 16, true, OMEGA}, {24, 16, true, OMEGA}, {40, 16, true, OMEGA}}},
    {0x180u, true, 8u, 3u, {U(0, 8), {8, 28, true, JOINT}, {36, 28, true, JOINT}}},
    {0x280u, true, 8u, 3u, {U(0, 8), {8, 28, true, JOINT}, {36, 28, true, JOINT}}},
    {0x380u, true, 8u, 3u, {U(0, 8), {8, 28, true, JOINT}, {36, 28, true, JOINT}}},
    {0x480u,
     true,
     8u,
     8u,
     {U(0, 8),
      U(8, 16),
      {24, 16, false, LSVD_R(0.125)},
      U(40, 8),
      U(48, 3),
      U(51, 5),
      U(56, 4),
      U(60, 4)}},
};

static uint32_t identifier(const message_def *m, uint8_t node)
{
    return (uint32_t)m->base + (m->per_node ? node : 0u);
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

int lsvd_codec_signal_bits(lsvd_msg_kind kind, int s, uint8_t *start, uint8_t *length,
                           bool *is_signed)
{
    if ((int)kind < 0 || (int)kind >= (int)LSVD_MSG_COUNT || s < 0 ||
        s >= (int)messages[kind].count || start == NULL || length == NULL || is_signed == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    *start = messages[kind].sig[s].start;
    *length = messages[kind].sig[s].length;
    *is_signed = messages[kind].sig[s].is_signed;
    return 0;
}

int lsvd_codec_raw(lsvd_msg_kind kind, const lsvd_can_frame *frame, int s, int32_t *raw)
{
    uint8_t start;
    uint8_t length;
    bool is_signed;
    uint32_t bits;
    if (frame == NULL || raw == NULL ||
        lsvd_codec_signal_bits(kind, s, &start, &length, &is_signed) != 0) {
        return LSVD_ERR_ARGUMENT;
    }
    bits = get_bits(frame->data, start, length);
    if (is_signed && length < 32u && ((bits >> (length - 1u)) & 1u)) {
        bits |= ~((1u << length) - 1u); /* two's complement */
    }
    memcpy(raw, &bits, sizeof *raw);
    return 0;
}

void lsvd_target_assembler_init(lsvd_target_assembler *a)
{
    if (a != NULL) {
        memset(a, 0, sizeof *a);
    }
}

int lsvd_target_assembler_feed(lsvd_target_assembler *a, lsvd_msg_kind kind, const real_t *values,
                               lsvd_target *target)
{
    const int part = (int)kind - (int)LSVD_MSG_TARGET1;
    uint8_t counter;
    int i;
    if (a == NULL || values == NULL || target == NULL || part < 0 || part > 3) {
        return LSVD_ERR_ARGUMENT;
    }
    counter = (uint8_t)values[0];
    if (a->parts != 0u && counter != a->counter) {
        a->parts = 0u; /* a new target: drop the incomplete one */
        a->dropped = a->dropped + 1u;
    }
    a->counter = counter;
    a->parts = (uint8_t)(a->parts | (1u << part));
    for (i = 0; i < 4; ++i) {
        a->values[part][i] = values[i];
    }
    if (a->parts != 0x0Fu) {
        return 0;
    }
    a->parts = 0u;
    {
        const real_t *p1 = a->values[0];
        const real_t *p2 = a->values[1];
        const real_t x = p1[3];
        const real_t y = p2[2];
        const real_t z = p2[3];
        const real_t n = x * x + y * y + z * z;
        real_t w;
        if (n > LSVD_R(1.0) + LSVD_R(4.0) * QUAT) {
            return LSVD_ERR_QUATERNION;
        }
        w = n < LSVD_R(1.0) ? lsvd_sqrt(LSVD_R(1.0) - n) : LSVD_R(0.0);
        target->position[0] = p1[1];
        target->position[1] = p1[2];
        target->position[2] = p2[1];
        /* rotation of the unit quaternion (w, x, y, z), normalised against the 16-bit rounding */
        {
            const real_t s = LSVD_R(2.0) / (w * w + n);
            target->rotation[0][0] = LSVD_R(1.0) - s * (y * y + z * z);
            target->rotation[0][1] = s * (x * y - w * z);
            target->rotation[0][2] = s * (x * z + w * y);
            target->rotation[1][0] = s * (x * y + w * z);
            target->rotation[1][1] = LSVD_R(1.0) - s * (x * x + z * z);
            target->rotation[1][2] = s * (y * z - w * x);
            target->rotation[2][0] = s * (x * z - w * y);
            target->rotation[2][1] = s * (y * z + w * x);
            target->rotation[2][2] = LSVD_R(1.0) - s * (x * x + y * y);
        }
        for (i = 0; i < 3; ++i) {
            target->velocity[i] = a->values[2][i + 1];
            target->velocity[i + 3] = a->values[3][i + 1];
        }
    }
    return 1;
}
