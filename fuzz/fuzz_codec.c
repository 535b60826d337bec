/* fuzz_codec.c: libFuzzer harness for the CAN frame decoding path of the firmware and the
 * simulator's node: a byte stream becomes frames (id, length, data) fed to the classifier, the
 * unpacker, the target assembler and the controller's target checks. Nothing may crash, hang or
 * make the controller command a non-finite angle. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "lsvd/codec.h"
#include "lsvd/controller.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static lsvd_controller ctrl;
    static int ready = 0;
    lsvd_target_assembler asm_;
    size_t i = 0;
    real_t q[6] = {0.0F, 2.0943951F, -1.0471976F, 0.0F, 0.0F, 0.0F};
    real_t force[6] = {0, 0, 0, 0, 0, 0};
    if (!ready) {
        lsvd_controller_config cfg;
        lsvd_controller_config_init(&cfg, "irb2000");
        cfg.source = LSVD_TARGET_STREAM;
        lsvd_controller_init(&ctrl, &cfg);
        ready = 1;
    }
    lsvd_target_assembler_init(&asm_);
    while (i + 3 <= size) {
        lsvd_can_frame f;
        real_t v[LSVD_CODEC_MAX_SIGNALS];
        lsvd_target t;
        lsvd_msg_kind kind;
        memset(&f, 0, sizeof f);
        f.id = ((uint32_t)data[i] << 8 | data[i + 1]) & 0x7FFu;
        f.len = (uint8_t)(data[i + 2] % 10u); /* lengths past 8 too */
        i += 3;
        memcpy(f.data, data + i, (size - i) < 8 ? (size - i) : 8);
        i += f.len > 8 ? 8 : f.len;
        kind = lsvd_codec_classify(1u, &f);
        if (kind == LSVD_MSG_UNKNOWN || lsvd_codec_unpack(kind, &f, v) != 0) {
            continue;
        }
        if (kind >= LSVD_MSG_TARGET1 && kind <= LSVD_MSG_TARGET5 &&
            lsvd_target_assembler_feed(&asm_, kind, v, &t) == 1) {
            real_t next[6];
            int k;
            (void)lsvd_controller_set_target(&ctrl, &t);
            (void)lsvd_controller_step(&ctrl, q, next, force);
            for (k = 0; k < 6; ++k) {
                if (!isfinite(next[k])) {
                    abort();
                }
            }
        }
    }
    return 0;
}
