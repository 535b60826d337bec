/* summary.c: the run's report, for people and for programs. See summary.h. */
#include "summary.h"

#include <stdio.h>
#include <string.h>

#include "cycles.h"
#include "json.h"
#include "lsvd/controller.h"
#include "lsvd/error.h"
#include "socketcand.h"
#include "socketcand_client.h"
#include "stats.h"

#define DEG (3.14159265358979323846 / 180.0)

void summary_text(const settings *st, const sim_schedule *sched, const sim_result *r)
{
    int i;
    printf("lsvd-sim: %s, %s, %s path, %s clock, %.0f Hz, deadline %.0f us\n", st->robot,
           st->method, st->scenario, st->clock, st->rate, st->deadline);
    printf("  cycles %llu, exec p50 %.2f us, p99 %.2f us, max %.2f us (%llu %s cycles at "
           "%.3f GHz)\n",
           (unsigned long long)r->cycles, stats_percentile(&r->exec, 0.5),
           stats_percentile(&r->exec, 0.99), r->exec.max, (unsigned long long)r->exec_cycles_max,
           cycles_source(), r->counter_hz * 1e-9);
    printf("  tracking: pos_err max %.4f m, final %.6f m; ori_err max %.4f rad; commanded tool "
           "speed max %.3f m/s, %.3f rad/s\n",
           r->pos_err_max, r->pos_err_final, r->ori_err_max, r->tool_speed_max_seen,
           r->tool_angular_speed_max_seen);
    if (r->preempted_calls > 0) {
        printf("  %llu calls overran but met the deadline when replayed from the same state: "
               "the host preempted them\n",
               (unsigned long long)r->preempted_calls);
    }
    if (sched->mode == SIM_CLOCK_REALTIME) {
        printf("  period mean %.2f us, min %.2f us, max %.2f us, missed %llu (longest gap %llu, "
               "%llu stalls over %u)\n",
               stats_mean(&r->period), r->period.min, r->period.max,
               (unsigned long long)r->missed_periods, (unsigned long long)r->longest_gap_periods,
               (unsigned long long)r->stalls, (unsigned)sched->stall_periods_max);
    }
    if (r->aborted) {
        printf("  ABORTED: call %lld at t = %.4f s took %llu cycles (%.1f us) > %.0f us; "
               "robot stopped\n",
               (long long)r->abort_cycle, r->abort_time, (unsigned long long)r->abort_exec_cycles,
               1e6 * (double)r->abort_exec_cycles / r->counter_hz, st->deadline);
    }
    for (i = 1; i < (int)LSVD_CTRL_FAULT_COUNT; ++i) {
        if (r->faults[i] > 0) {
            printf("  fault %d (%s): %llu cycles\n", i, lsvd_error_text(i),
                   (unsigned long long)r->faults[i]);
        }
    }
}

static void json_can(json_writer *w, const sim_bus *bus, const can_node *cn)
{
    const lsvd_node *node = &cn->node;
    unsigned k;
    int i;
    json_object(w, "can");
    json_uint(w, "node_id", node->node_id);
    json_uint(w, "rx_frames", bus->rx_frames);
    json_uint(w, "rx_dropped", bus->rx_dropped);
    json_uint(w, "tx_frames", bus->tx_frames);
    json_uint(w, "targets", node->targets);
    json_uint(w, "invalid_targets", node->invalid_targets);
    json_uint(w, "streams", node->streams);
    json_uint(w, "targets_per_cycle_max", node->targets_per_cycle_max);
    json_uint(w, "syncs", node->sync.received);
    json_uint(w, "nmt_commands", node->nmt.commands);
    json_uint(w, "emcy_sent", node->emcy.sent);
    json_uint(w, "unknown_frames", node->unknown_frames);
    json_uint(w, "bad_length", node->bad_length);
    json_uint(w, "sdo_requests", node->sdo.requests);
    json_uint(w, "sdo_aborts", node->sdo.aborts);
    json_uint(w, "node_out_dropped", node->out.dropped);
    json_uint(w, "node_sdo_dropped", node->sdo_out.dropped);
    json_uint(w, "heartbeat_events", node->hb.events);
    if (cn->nvm_path != NULL) {
        json_object(w, "nvm");
        json_str(w, "path", cn->nvm_path);
        json_str(w, "restore", cn->restored);
        json_uint(w, "stores", node->stores);
        json_uint(w, "store_failures", node->store_failures);
        json_uint(w, "refused", node->stored_refused);
        json_close(w);
    }
    json_object(w, "rejected");
    for (k = 1; k < LSVD_REJECT_COUNT; ++k) {
        if (node->rejected[k] > 0) {
            json_uint(w, lsvd_node_reject_name(k), node->rejected[k]);
        }
    }
    json_close(w);
    for (i = 0; i < bus->n_transports; ++i) {
        if (strcmp(bus->transports[i].name, "socketcand") == 0) {
            const socketcand_stats *st = socketcand_get_stats(&bus->transports[i]);
            json_uint(w, "clients_accepted", st->accepted);
            json_uint(w, "clients_refused", st->refused);
            json_uint(w, "clients_disconnected", st->disconnected);
            json_uint(w, "handshake_timeouts", st->handshake_timeouts);
            json_uint(w, "line_timeouts", st->line_timeouts);
            json_uint(w, "slow_readers", st->slow_readers);
            json_uint(w, "bad_lines", st->bad_lines);
            json_uint(w, "client_tx_dropped", st->tx_dropped);
            json_uint(w, "id_conflicts", st->id_conflicts);
            json_uint(w, "throttled_polls", st->throttled);
            json_uint(w, "socketcand_frames_in", st->frames_in);
        } else if (strcmp(bus->transports[i].name, "socketcand-client") == 0) {
            const socketcand_client_stats *cs = socketcand_client_get_stats(&bus->transports[i]);
            json_uint(w, "join_connects", cs->connects);
            json_uint(w, "join_disconnects", cs->disconnects);
            json_uint(w, "join_failed_attempts", cs->failed_attempts);
            json_uint(w, "join_bad_lines", cs->bad_lines);
            json_uint(w, "join_error_frames", cs->error_frames);
            json_uint(w, "join_tx_dropped", cs->tx_dropped);
            json_uint(w, "join_frames_in", cs->frames_in);
            json_uint(w, "join_frames_out", cs->frames_out);
        }
    }
    json_close(w);
}

void summary_json(const settings *st, const sim_schedule *sched, const sim_result *r,
                  const sim_bus *bus, const can_node *node, const char *error, int exit_status)
{
    json_writer w;
    int m;
    int i;
    json_begin(&w, stdout);
    json_str(&w, "robot", st->robot);
    json_str(&w, "method", st->method);
    json_int(&w, "clik_order", st->clik);
    json_str(&w, "scenario", st->scenario);
    json_str(&w, "clock", st->clock);
    json_uint(&w, "cycles", r->cycles);
    json_bool(&w, "aborted", r->aborted);
    json_int(&w, "abort_cycle", (long long)r->abort_cycle);
    json_str(&w, "exit_reason", r->exit_reason);
    json_int(&w, "exit_status", exit_status);
    json_str(&w, "error", error != NULL ? error : "");
    json_fixed(&w, "exec_us_p50", stats_percentile(&r->exec, 0.5), 3);
    json_fixed(&w, "exec_us_p99", stats_percentile(&r->exec, 0.99), 3);
    json_fixed(&w, "exec_us_max", r->exec.max, 3);
    json_fixed(&w, "exec_us_mean", stats_mean(&r->exec), 3);
    json_uint(&w, "exec_cycles_max", r->exec_cycles_max);
    json_str(&w, "counter", cycles_source());
    json_fixed(&w, "counter_hz", r->counter_hz, 0);
    json_fixed(&w, "deadline_us", st->deadline, 1);
    json_fixed(&w, "rate_hz", st->rate, 3);
    json_fixed(&w, "period_us_mean", stats_mean(&r->period), 3);
    json_fixed(&w, "period_us_min", r->period.min, 3);
    json_fixed(&w, "period_us_max", r->period.max, 3);
    json_fixed(&w, "period_err_us_p50", stats_percentile(&r->period_err, 0.5), 3);
    json_fixed(&w, "period_err_us_p99", stats_percentile(&r->period_err, 0.99), 3);
    json_fixed(&w, "period_err_us_max", r->period_err.max, 3);
    json_uint(&w, "missed_periods", r->missed_periods);
    json_uint(&w, "longest_gap_periods", r->longest_gap_periods);
    json_uint(&w, "stalls", r->stalls);
    json_uint(&w, "stall_periods_max", sched->stall_periods_max);
    json_uint(&w, "preempted_calls", r->preempted_calls);
    json_array(&w, "regions_seen");
    for (m = 0; m < 8; ++m) {
        if (r->regions_seen & (1u << m)) {
            json_int(&w, NULL, m);
        }
    }
    json_close_array(&w);
    json_num(&w, "pos_err_max", r->pos_err_max);
    json_num(&w, "pos_err_final", r->pos_err_final);
    json_num(&w, "ori_err_max", r->ori_err_max);
    json_num(&w, "ori_err_final", r->ori_err_final);
    json_num(&w, "step_max_deg", r->step_max_seen / DEG);
    json_num(&w, "tool_speed_max_seen", r->tool_speed_max_seen);
    json_num(&w, "tool_angular_speed_max_seen", r->tool_angular_speed_max_seen);
    json_uint(&w, "limited_cycles", r->limited_cycles);
    json_uint(&w, "scaled_cycles", r->scaled_cycles);
    json_uint(&w, "halted_cycles", r->halted_cycles);
    json_object(&w, "faults");
    for (i = 1; i < (int)LSVD_CTRL_FAULT_COUNT; ++i) {
        if (r->faults[i] > 0) {
            char k[12];
            snprintf(k, sizeof k, "%d", i);
            json_uint(&w, k, r->faults[i]);
        }
    }
    json_close(&w);
    json_array(&w, "final_q");
    for (i = 0; i < 6; ++i) {
        json_num(&w, NULL, r->final_q[i]);
    }
    json_close_array(&w);
    json_num(&w, "contact_force_max", r->contact_force_max);
    json_num(&w, "contact_depth_max", r->contact_depth_max);
    json_uint(&w, "contact_cycles", r->contact_cycles);
    if (st->n_can > 0) {
        json_can(&w, bus, node);
    }
    json_end(&w);
}
