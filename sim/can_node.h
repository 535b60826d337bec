/*
 * can_node.h: glue between the simulator's bus (bus.h: the transports) and the firmware's
 * CANopen node (lsvd/node.h), as the scheduler's hooks (scheduler.h). All of the node's logic is
 * in the firmware; this file converts frames, passes the clock in, and bounds the work per cycle:
 * at most NODE_FRAMES_PER_CYCLE received frames are handled per cycle, the rest wait in the bus
 * queue, so a flood costs the loop a bounded time. In sync mode the frames are consumed by
 * can_node_sync_wait, up to each SYNC. Each SDO request is answered as soon as it is handled,
 * with bus_answer() to the peer that sent it (its source, bus.h), so the node's SDO queue never
 * holds more than the one answer.
 *
 * Non-volatile memory (--nvm, nvm.h): at start the node takes the block the file holds
 * (can_node_restore; no file: the defaults); a block the node asks to store ("save" or "load"
 * written by SDO) is written to the file as soon as the request is handled, before its SDO
 * answer goes out, which says whether it was written (without a file: 0x06060000).
 *
 * Between cycles nothing polls: can_node_idle sleeps in the transports' poll until a frame
 * arrives or the node's next timed event is due (lsvd_node_process's next_us), whichever is
 * first. In sync mode the wait for the SYNC is such a sleep, until the sync timeout at most and
 * NODE_WAIT_MAX_MS at a time, so that the stop flag is looked at when no event is due.
 */
#ifndef SIM_CAN_NODE_H
#define SIM_CAN_NODE_H

#include <signal.h>
#include <stdbool.h>
#include <stdint.h>

#include "bus.h"
#include "lsvd/controller.h"
#include "lsvd/node.h"

#define NODE_FRAMES_PER_CYCLE 512
#define NODE_WAIT_MAX_MS      100 /* sync mode: the longest sleep between looks at the stop flag */

typedef struct {
    sim_bus *bus;
    lsvd_node node;
    volatile sig_atomic_t *stop;
    double sync_timeout_s; /* sync mode: give up after this long without a SYNC (0: never) */
    bool sync_mode;        /* frames are consumed by can_node_sync_wait, up to each SYNC */
    uint8_t sdo_source;    /* the source (bus.h) of the last SDO request: its answers go there */
    const char *nvm_path;  /* --nvm: the file of the stored parameters, or NULL */
    const char *restored;  /* what can_node_restore found: "none", "restored" or "refused" */
} can_node;

/* Returns 0, or LSVD_ERR_ARGUMENT for a node id outside 1..127. */
int can_node_init(can_node *n, sim_bus *bus, lsvd_controller *ctrl, uint8_t node_id,
                  const lsvd_node_identity *identity);
/* The stored parameters of the file at path (the node started, before the first cycle): taken,
 * refused (the node's EMCY 0x5530 and the defaults; a line on stderr says why) or, without a
 * file, the defaults. Later stores go to the file. */
void can_node_restore(can_node *n, const char *path);
/* Scheduler hooks (sim_schedule.before_call / after_call / sync_wait / on_stall). */
void can_node_before_call(void *ctx, lsvd_controller *ctrl, uint32_t cycle);
void can_node_after_call(void *ctx, const lsvd_controller *ctrl, const real_t next[6], int code,
                         double exec_us);
int can_node_sync_wait(void *ctx);
void can_node_stall(void *ctx, uint64_t periods);
/* Keep the heartbeat and the sockets going without running a cycle: the node's timers, then a
 * sleep until a frame arrives, the node's next event is due or timeout_ms passed (0: no sleep),
 * then the timers again. The frames received wait in the bus queue. */
void can_node_idle(can_node *n, int timeout_ms);

#endif
