/* pdo.c: RPDO1-4 (the target's parts), TPDO1-4 (joint command and Status) and their fixed
 * mapping. See lsvd/pdo.h. */
#include "lsvd/pdo.h"

#include <string.h>

/* Which object each signal of the PDO messages is, (index, sub) in signal order; in
 * lsvd_msg_kind order from Target1 on. A mapped entry of the dictionary names, the other way, the
 * (kind, signal) it is read from (od.c, in its low and high fields). */
static const struct {
    uint16_t index[LSVD_CODEC_MAX_SIGNALS];
    uint8_t sub[LSVD_CODEC_MAX_SIGNALS];
} pdo_objects[] = {
    {{0x2003u, 0x2003u, 0x2003u, 0x2003u}, {1u, 2u, 3u, 5u}},    /* Target1 */
    {{0x2003u, 0x2003u, 0x2003u, 0x2003u}, {1u, 4u, 6u, 7u}},    /* Target2 */
    {{0x2003u, 0x2003u, 0x2003u, 0x2003u}, {1u, 8u, 9u, 10u}},   /* Target3 */
    {{0x2003u, 0x2003u, 0x2003u, 0x2003u}, {1u, 11u, 12u, 13u}}, /* Target4 */
    {{0x2002u, 0x2001u, 0x2001u}, {1u, 1u, 2u}},                 /* Joint1 */
    {{0x2002u, 0x2001u, 0x2001u}, {1u, 3u, 4u}},                 /* Joint2 */
    {{0x2002u, 0x2001u, 0x2001u}, {1u, 5u, 6u}},                 /* Joint3 */
    {{0x2002u, 0x2002u, 0x2002u, 0x2002u, 0x2002u, 0x2002u, 0x2002u, 0x2002u},
     {1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u}}, /* Status */
};

void lsvd_rpdo_init(lsvd_rpdo *rpdo)
{
    memset(rpdo, 0, sizeof *rpdo);
    lsvd_target_assembler_init(&rpdo->assembler);
}

void lsvd_rpdo_reset(lsvd_rpdo *rpdo)
{
    lsvd_target_assembler_init(&rpdo->assembler);
}

int lsvd_rpdo_receive(lsvd_rpdo *rpdo, lsvd_msg_kind kind, const lsvd_can_frame *f,
                      lsvd_target *target, uint8_t *counter, bool *superseded)
{
    real_t v[LSVD_CODEC_MAX_SIGNALS];
    uint32_t dropped;
    int rc;
    if (lsvd_codec_unpack(kind, f, v) != LSVD_OK) {
        return LSVD_ERR_LENGTH; /* the kind is a Target's: only the length can be wrong */
    }
    *counter = (uint8_t)v[0];
    dropped = rpdo->assembler.dropped;
    if (rpdo->assembler.parts == 0u || *counter != rpdo->assembler.counter) {
        memset(rpdo->pending, 0, sizeof rpdo->pending);
    }
    rpdo->pending[kind - LSVD_MSG_TARGET1] = *f;
    rc = lsvd_target_assembler_feed(&rpdo->assembler, kind, v, target);
    *superseded = rpdo->assembler.dropped != dropped;
    if (rc == 1) {
        memcpy(rpdo->last, rpdo->pending, sizeof rpdo->last);
        return LSVD_RPDO_COMPLETE;
    }
    return rc;
}

int32_t lsvd_rpdo_raw(const lsvd_rpdo *rpdo, lsvd_msg_kind kind, int signal)
{
    int32_t raw = 0;
    (void)lsvd_codec_raw(kind, &rpdo->last[kind - LSVD_MSG_TARGET1], signal, &raw);
    return raw;
}

void lsvd_tpdo_init(lsvd_tpdo *tpdo, uint8_t node_id)
{
    memset(tpdo, 0, sizeof *tpdo);
    tpdo->node_id = node_id;
}

void lsvd_tpdo_send(lsvd_tpdo *tpdo, lsvd_msg_kind kind, const real_t *values,
                    lsvd_frame_queue *out)
{
    lsvd_can_frame f;
    if (lsvd_codec_pack(kind, tpdo->node_id, values, &f) == LSVD_OK) {
        lsvd_frame_queue_push(out, &f);
        tpdo->last[kind - LSVD_MSG_JOINT1] = f;
    }
}

int32_t lsvd_tpdo_raw(const lsvd_tpdo *tpdo, lsvd_msg_kind kind, int signal)
{
    int32_t raw = 0;
    (void)lsvd_codec_raw(kind, &tpdo->last[kind - LSVD_MSG_JOINT1], signal, &raw);
    return raw;
}

uint32_t lsvd_pdo_mapping(lsvd_msg_kind kind, int signal)
{
    const size_t k = (size_t)(kind - LSVD_MSG_TARGET1);
    uint8_t start = 0u;
    uint8_t length = 0u;
    bool is_signed = false;
    (void)lsvd_codec_signal_bits(kind, signal, &start, &length, &is_signed); /* the table's own */
    return (uint32_t)pdo_objects[k].index[signal] << 16 |
           (uint32_t)pdo_objects[k].sub[signal] << 8 | length;
}

uint32_t lsvd_pdo_cob_id(lsvd_msg_kind kind, uint8_t node_id)
{
    lsvd_can_frame f;
    const real_t zeros[LSVD_CODEC_MAX_SIGNALS] = {LSVD_R(0.0)};
    (void)lsvd_codec_pack(kind, node_id, zeros, &f); /* zeros fit every message */
    return f.id;
}
