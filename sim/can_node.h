/*
 * can_node.h: the simulator's CANopen node: the scheduler's hooks that connect the controller
 * to the bus (bus.h) through the firmware's codec (lsvd/codec.h).
 *
 * Before each call: the received frames are handled in order: NMT (start, stop, pre-operational,
 * reset node, for this node or all), the Cartesian target parts Target1..4 (only when
 * operational), assembled by counter and given to the controller when complete; in sync mode a
 * SYNC ends the frames of a cycle (can_node_sync_wait). After each call: when operational, the
 * joint command (JointCommand1..3) and Status of the cycle, with the cycle counter; an EMCY when the
 * controller's fault changes (target timeout only after a first target), an EMCY error reset
 * when it clears, and EMCY 0x6100 on a deadline overrun. The heartbeat goes out every
 * heartbeat_ms with the NMT state. Every frame that is not used is counted by reason
 * (LSVD_REJECT_*), the last reason goes out in the next Status, and a rejected target raises an
 * EMCY 0x8210 (invalid target, detail = the reason), at most once a second per reason so that a
 * flood cannot crowd the joint commands off the bus. The target counter must advance: a repeated
 * counter is a duplicate, one behind the last accepted (mod 256, by up to 127) is stale.
 */
#ifndef SIM_CAN_NODE_H
#define SIM_CAN_NODE_H

#include <signal.h>
#include <stdbool.h>
#include <stdint.h>

#include "bus.h"
#include "lsvd/codec.h"
#include "lsvd/controller.h"

typedef struct {
    sim_bus *bus;
    lsvd_controller *ctrl;
    uint8_t node;
    uint8_t nmt_state;
    double heartbeat_s;
    double next_heartbeat;
    lsvd_target_assembler assembler;
    bool target_seen;
    int last_fault;        /* the fault last reported by EMCY (0: none) */
    uint32_t cycle;
    volatile sig_atomic_t *stop;
    double sync_timeout_s; /* sync mode: give up after this long without a SYNC (0: never) */
    bool sync_mode;        /* frames are consumed by can_node_sync_wait, up to each SYNC */
    /* counters for the summary */
    uint64_t targets;      /* complete targets handed to the controller */
    uint64_t invalid_targets;
    uint64_t syncs;
    uint64_t nmt_commands;
    uint64_t emcy_sent;
    uint64_t unknown_frames;
    uint64_t bad_length;
    uint64_t rejected[LSVD_REJECT_COUNT]; /* per LSVD_REJECT_* reason */
    uint8_t last_reject;                  /* reported in the next Status */
    bool have_counter;                    /* a target counter has been accepted */
    uint8_t last_counter;
    uint32_t emcy_quiet_until[LSVD_REJECT_COUNT]; /* rate limit: one EMCY per reason a second */
} can_node;

/* Names of the LSVD_REJECT_* reasons, for the summary. */
const char *can_node_reject_name(unsigned reason);

void can_node_init(can_node *n, sim_bus *bus, lsvd_controller *ctrl, uint8_t node,
                   double heartbeat_ms);
/* Scheduler hooks (sim_schedule.before_call / after_call / sync_wait). */
void can_node_before_call(void *ctx, lsvd_controller *ctrl, uint32_t cycle);
void can_node_after_call(void *ctx, const lsvd_controller *ctrl, const real_t next[6], int code,
                         double exec_us);
int can_node_sync_wait(void *ctx);
/* Keep the heartbeat and the sockets going without running a cycle. */
void can_node_idle(can_node *n, int timeout_ms);

#endif
