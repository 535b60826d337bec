/*
 * lsvd/nmt.h: the node's NMT slave and heartbeat producer (CiA 301): the NMT state, the commands
 * of the NMT master, the boot-up, a reset's time off the bus, and the heartbeat every 0x1017 ms.
 *
 * The service changes its own state and sends its own frames (the heartbeat, into the queue
 * passed in); what a command means for the rest of the device (stop the motion, restart the
 * application) it returns to its caller, as CANopenNode's CO_NMT_process returns its reset
 * command. A reset takes LSVD_NODE_RESET_US: lsvd_nmt_process reports its end (LSVD_NMT_BOOT),
 * and the caller restarts its services and calls lsvd_nmt_boot, which sends the boot-up.
 *
 * Integration: the node (node.h) holds one lsvd_nmt and calls these functions; pointers non-NULL,
 * unchecked (lsvd/service.h). Time: O(1) per call, at most one frame queued. Memory: *nmt only.
 */
#ifndef LSVD_NMT_H
#define LSVD_NMT_H

#include <stdbool.h>
#include <stdint.h>

#include "codec.h"
#include "service.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_NODE_RESET_US 20000u /* a reset takes this long before the boot-up */

/* What lsvd_nmt_process reports beside LSVD_OK */
enum {
    LSVD_NMT_BOOT = 1,     /* the reset is over: boot now */
    LSVD_NMT_RESETTING = 2 /* a reset is under way: the node is off the bus */
};

typedef struct {
    uint8_t node_id;
    uint8_t state;              /* LSVD_NMT_STATE_* */
    uint16_t heartbeat_ms;      /* 0x1017; 0: no heartbeat */
    uint64_t next_heartbeat_us; /* when the next heartbeat is due */
    uint64_t boot_at_us;        /* a reset is under way: the boot-up then (0: none) */
    uint32_t commands;          /* NMT commands addressed to the node, since power-on */
} lsvd_nmt;

/* Cleared, for node_id, in the boot-up state, sending nothing until lsvd_nmt_boot. O(1). */
void lsvd_nmt_init(lsvd_nmt *nmt, uint8_t node_id);
/* The boot-up: the boot-up heartbeat (one byte 0), then pre-operational, with the heartbeat
 * period heartbeat_ms (0x1017's power-on value) and the next heartbeat one period from now_us. */
void lsvd_nmt_boot(lsvd_nmt *nmt, uint16_t heartbeat_ms, uint64_t now_us, lsvd_frame_queue *out);
/* An NMT command addressed to the node, at now_us: start, stop and pre-operational change the
 * state and send a heartbeat at once; reset node and reset communication begin a reset (the
 * boot-up LSVD_NODE_RESET_US later). Returns the command carried out (LSVD_NMT_START ..
 * LSVD_NMT_RESET_COMMUNICATION), or 0 for an unknown one, which changes nothing. */
unsigned lsvd_nmt_command(lsvd_nmt *nmt, unsigned command, uint64_t now_us, lsvd_frame_queue *out);
/* Enter `state` (LSVD_NMT_STATE_*) and tell the master at once with a heartbeat. */
void lsvd_nmt_enter(lsvd_nmt *nmt, uint8_t state, lsvd_frame_queue *out);
/* Whether a reset is under way (the node is off the bus). */
bool lsvd_nmt_resetting(const lsvd_nmt *nmt);
/* Write 0x1017 at now_us: the next heartbeat one new period from now. While operational a master
 * watches the heartbeat: it may then come more often, never less often or not at all. Returns
 * LSVD_OK, or LSVD_ERR_ARGUMENT (operational with a heartbeat: 0 or a longer period; unchanged). */
int lsvd_nmt_set_heartbeat(lsvd_nmt *nmt, uint16_t heartbeat_ms, uint64_t now_us);
/* The timers at now_us: the heartbeat when due, and the end of a reset. Lowers *next_us to the
 * time until the next of them (lsvd_next_due). Returns LSVD_NMT_BOOT when the reset is over (the
 * caller boots: lsvd_nmt_boot), LSVD_NMT_RESETTING while it is under way (nothing sent), else
 * LSVD_OK. */
int lsvd_nmt_process(lsvd_nmt *nmt, uint64_t now_us, lsvd_frame_queue *out, uint32_t *next_us);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_NMT_H */
