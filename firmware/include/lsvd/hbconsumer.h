/*
 * lsvd/hbconsumer.h: the node's heartbeat consumer (CiA 301): the producers it watches (0x1016,
 * LSVD_HB_CONSUMERS entries), each with its time, and the heartbeat event when one falls silent.
 *
 * An entry is UNSIGNED32: bits 16-23 the producer's node id, bits 0-15 its consumer time in ms;
 * a time of 0 or a node id of 0 leaves the entry unused. As CiA 301 has it, watching a producer
 * starts with its first heartbeat (0x700 + its node id, one byte: its NMT state, a boot-up
 * included) after the entry was written; from then on each heartbeat restarts its time, and a
 * time that runs out without one is a heartbeat event: reported once, then the entry waits for
 * the producer's next heartbeat, which restarts the watch. The watch runs only while the node is
 * pre-operational or operational (as CANopenNode's): stopped or resetting, every entry waits
 * again for a first heartbeat. What an event means for the node (EMCY 0x8130, the error
 * behaviour of 0x1029, the motion stopped) is the caller's (node.h).
 *
 * Integration: the node (node.h) holds one lsvd_hb_consumer and calls these functions; pointers
 * non-NULL, unchecked (lsvd/service.h). Time: O(LSVD_HB_CONSUMERS) per call, no frame sent.
 * Memory: *consumer only.
 */
#ifndef LSVD_HBCONSUMER_H
#define LSVD_HBCONSUMER_H

#include <stdbool.h>
#include <stdint.h>

#include "codec.h"
#include "protocol.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_HB_SEEN 1 /* lsvd_hb_consumer_receive: a watched producer's heartbeat */

/* The state of an entry */
enum {
    LSVD_HB_UNUSED = 0,  /* time or node id 0 */
    LSVD_HB_WAITING = 1, /* for the producer's first heartbeat */
    LSVD_HB_ACTIVE = 2,  /* watched: its time runs from the last heartbeat */
    LSVD_HB_LOST = 3     /* its time ran out: reported; waits for its next heartbeat */
};

typedef struct {
    uint8_t node_id;                         /* the node's own: not a producer to watch */
    uint32_t entry[LSVD_HB_CONSUMERS];       /* 0x1016:1.. */
    uint8_t state[LSVD_HB_CONSUMERS];        /* LSVD_HB_* */
    uint64_t deadline_us[LSVD_HB_CONSUMERS]; /* ACTIVE: silent past then, the producer is lost */
    uint32_t events;                         /* heartbeat events, since power-on */
} lsvd_hb_consumer;

/* No entry, for node node_id, nothing counted. O(1). */
void lsvd_hb_consumer_init(lsvd_hb_consumer *consumer, uint8_t node_id);
/* Reset communication: every entry 0 (0x1016's power-on value). */
void lsvd_hb_consumer_reset(lsvd_hb_consumer *consumer);
/* Write entry sub (1..LSVD_HB_CONSUMERS; value within 0..0x007FFFFF, checked by the
 * dictionary): the entry waits for its producer's first heartbeat. Returns LSVD_OK, or
 * LSVD_ERR_ARGUMENT (nothing changed) for a used entry whose node id is the node's own or that of
 * another used entry (CiA 301: one entry per producer). */
int lsvd_hb_consumer_set(lsvd_hb_consumer *consumer, uint8_t sub, uint32_t value);
/* A frame at now_us (us, monotonic). Returns LSVD_HB_SEEN for a watched producer's heartbeat (one
 * byte; its time restarts), LSVD_ERR_LENGTH for a frame of a watched producer's heartbeat
 * identifier with another length (not used), LSVD_OK for any other frame (not the consumer's). */
int lsvd_hb_consumer_receive(lsvd_hb_consumer *consumer, const lsvd_can_frame *frame,
                             uint64_t now_us);
/* The watch at now_us; `watching`: the node is pre-operational or operational (else every used
 * entry waits again for a first heartbeat). The node ids of the producers lost since the last
 * call go to lost[] (room for LSVD_HB_CONSUMERS), each once, and are counted in events; *next_us
 * is lowered to the time until the next producer's time runs out (lsvd_next_due). Returns how
 * many were lost (0 .. LSVD_HB_CONSUMERS). */
int lsvd_hb_consumer_process(lsvd_hb_consumer *consumer, uint64_t now_us, bool watching,
                             uint8_t lost[LSVD_HB_CONSUMERS], uint32_t *next_us);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_HBCONSUMER_H */
