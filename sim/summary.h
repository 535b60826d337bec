/*
 * summary.h: the simulator's report of a run: a few lines for a person (unless --quiet) and one
 * JSON object, always the last line of standard output, for programs (docs/simulator.md lists
 * its keys).
 */
#ifndef SIM_SUMMARY_H
#define SIM_SUMMARY_H

#include "bus.h"
#include "can_node.h"
#include "scheduler.h"
#include "settings.h"

void summary_text(const settings *st, const sim_schedule *sched, const sim_result *r);

/* error: what went wrong after the run (NULL: nothing); bus and node: only with --can */
void summary_json(const settings *st, const sim_schedule *sched, const sim_result *r,
                  const sim_bus *bus, const can_node *node, const char *error, int exit_status);

#endif
