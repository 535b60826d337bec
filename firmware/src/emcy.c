/* emcy.c: the EMCY producer, the error register and the error history. See lsvd/emcy.h. */
#include "lsvd/emcy.h"

#include <string.h>

#include "lsvd/controller.h"

/* the EMCY error code of each controller fault, indexed by the fault (controller.h) */
static const uint16_t emcy_of_fault[LSVD_CTRL_FAULT_COUNT] = {
    [LSVD_CTRL_OK] = LSVD_EMCY_ERROR_RESET,
    [LSVD_CTRL_ERR_NOT_CONFIGURED] = LSVD_EMCY_INVALID_INPUT,
    [LSVD_CTRL_ERR_INVALID_INPUT] = LSVD_EMCY_INVALID_INPUT,
    [LSVD_CTRL_ERR_JOINT_LIMIT] = LSVD_EMCY_JOINT_LIMIT,
    [LSVD_CTRL_ERR_TARGET_TIMEOUT] = LSVD_EMCY_TIMEOUT,
    [LSVD_CTRL_ERR_SOLVER] = LSVD_EMCY_SOLVER_REFUSED,
    [LSVD_CTRL_ERR_NUMERIC] = LSVD_EMCY_NUMERIC_FAULT,
    [LSVD_CTRL_ERR_INVALID_TARGET] = LSVD_EMCY_INVALID_TARGET,
    [LSVD_CTRL_ERR_TARGET_UNREACHABLE] = LSVD_EMCY_INVALID_TARGET,
    [LSVD_CTRL_ERR_TARGET_JUMP] = LSVD_EMCY_INVALID_TARGET,
    [LSVD_CTRL_ERR_TARGET_FEEDFORWARD] = LSVD_EMCY_INVALID_TARGET,
    [LSVD_CTRL_ERR_TARGET_TURN] = LSVD_EMCY_INVALID_TARGET,
    [LSVD_CTRL_ERR_FORCE_LIMIT] = LSVD_EMCY_FORCE_LIMIT,
    [LSVD_CTRL_ERR_FORCE_SENSOR] = LSVD_EMCY_FORCE_SENSOR,
};

uint16_t lsvd_emcy_of_fault(int fault)
{
    return fault >= 0 && fault < LSVD_CTRL_FAULT_COUNT ? emcy_of_fault[fault]
                                                       : LSVD_EMCY_INVALID_INPUT;
}

void lsvd_emcy_init(lsvd_emcy *emcy, uint8_t node_id)
{
    memset(emcy, 0, sizeof *emcy);
    emcy->node_id = node_id;
    lsvd_emcy_reset_communication(emcy);
}

void lsvd_emcy_reset_communication(lsvd_emcy *emcy)
{
    emcy->cob_id = 0x80u + emcy->node_id;
}

int lsvd_emcy_set_cob_id(lsvd_emcy *emcy, uint32_t cob_id)
{
    if ((cob_id & 0x3FFFFFFFu) != 0x80u + emcy->node_id) {
        return LSVD_ERR_RANGE;
    }
    emcy->cob_id = (cob_id & 0x80000000u) | (0x80u + emcy->node_id);
    return LSVD_OK;
}

void lsvd_emcy_send(lsvd_emcy *emcy, uint16_t code, int fault, uint32_t cycle, uint16_t detail,
                    lsvd_frame_queue *out)
{
    /* error register: bit 0 generic, bit 4 communication, bit 7 manufacturer specific */
    const uint8_t reg = code == LSVD_EMCY_ERROR_RESET ? 0u
                        : (code & 0xF000u) == 0x8000u ? 0x11u
                        : code >= 0xFF00u             ? 0x81u
                                                      : 0x01u;
    const real_t v[5] = {(real_t)code, (real_t)reg, (real_t)fault, (real_t)(cycle & 0xFFFFu),
                         (real_t)detail};
    lsvd_can_frame f;
    if (!(emcy->cob_id & 0x80000000u) &&
        lsvd_codec_pack(LSVD_MSG_EMCY, emcy->node_id, v, &f) == LSVD_OK) {
        lsvd_frame_queue_push(out, &f);
    }
    emcy->sent += 1u;
    emcy->error_register = reg;
    if (code != LSVD_EMCY_ERROR_RESET) {
        /* 0x1003: newest first, the code in the low 16 bits, the detail in the high ones */
        memmove(&emcy->history[1], &emcy->history[0],
                (LSVD_EMCY_HISTORY - 1u) * sizeof emcy->history[0]);
        emcy->history[0] = (uint32_t)code | (uint32_t)detail << 16;
        emcy->error_count = (uint8_t)(emcy->error_count < LSVD_EMCY_HISTORY ? emcy->error_count + 1u
                                                                            : emcy->error_count);
    }
}

void lsvd_emcy_clear_history(lsvd_emcy *emcy)
{
    emcy->error_count = 0u;
}

void lsvd_emcy_reset(lsvd_emcy *emcy)
{
    emcy->error_count = 0u;
    emcy->error_register = 0u;
}
