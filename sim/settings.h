/*
 * settings.h: everything the simulator's command line sets (cli.c parses it; summary.c reports
 * it). A setting of the controller not given is a NAN number, a negative count or a NULL string:
 * the firmware's default (lsvd_controller_config_init, lsvd_node_identity_init) then holds, and
 * configure() writes the ones in force into method, rate and scenario.
 */
#ifndef SIM_SETTINGS_H
#define SIM_SETTINGS_H

#include "bus.h"
#include "contact.h"

typedef struct {
    const char *robot, *method, *scenario, *clock, *log, *deadline_clock, *q0, *path_velocity;
    const char *robot_file; /* --robot-file's path, or NULL (then robot is a preset's name) */
    const char *nvm;        /* --nvm's file of the node's stored parameters, or NULL */
    const char *joint_speed, *joint_accel, *joint_jerk; /* six comma-separated limits, or NULL */
    const char *can[BUS_MAX_TRANSPORTS + 1];            /* NULL-terminated */
    const char *contact[CONTACT_MAX_OBJECTS + 1];       /* --contact's objects, NULL-terminated */
    /* the force sensor's options (touch.h), NULL: ftsensor_config_init's default */
    const char *ft_noise, *ft_bias, *tool_com, *ft_tool_point, *ft_range, *ft_fault;
    double tool_mass;  /* kg; NAN: the default */
    long long ft_seed; /* -1: the default */
    double duration, rate, deadline, eps, gain, step_deg, servo_tau, encoder_counts;
    double contact_z, contact_k, sync_timeout, target_jump, target_turn_deg;
    double tool_speed, tool_angular_speed, tool_accel, tool_angular_accel, rt_priority;
    double client_rate, wdls_lambda, servo_lower, servo_hard_stop, servo_leaving, path_omega;
    double wdls_eps, svf_eps, svf_lambda_max, kp, kd;
    double force_max, torque_max, force_rate_max, force_filter_hz; /* force.h */
    /* the hybrid law (force.h): its axes ("xyz", any of them), its frame ("tool", "world"), the
     * setpoint F_d (three numbers), NULL when not given; its numbers NAN, its count -1 */
    const char *force_axes, *force_frame, *force_setpoint;
    double force_gain, force_stiffness_max, approach_speed, contact_force, release_force;
    long long release_cycles;
    long long inject, inject_preempt, post_abort, node_id, max_clients, target_timeout;
    long long stall_max, heartbeat_ms, clik;      /* clik: the CLIK's order, 1 or 2 */
    int progress, quiet, path_from_rest, ft_tare; /* ft_tare: tare the first reading */
    int n_can;                                    /* transports given with --can */
} settings;

#endif
