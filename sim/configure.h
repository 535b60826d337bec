/*
 * configure.h: the controller's configuration and the robot's start pose from the settings. The
 * configuration is the firmware's defaults for the robot preset (lsvd_controller_config_init),
 * or for the robot of a robot file (--robot-file, robotfile.h), with each setting that was given
 * over them, checked by the firmware's one validation (lsvd_controller_config_check) and refused
 * in the options' terms.
 */
#ifndef SIM_CONFIGURE_H
#define SIM_CONFIGURE_H

#include "lsvd/controller.h"
#include "robotfile.h"
#include "settings.h"

/* The configuration into *config; the method and rate in force into st, the robot's name (the
 * preset's, or the robot file's, which *file then holds and st->robot points into), and the
 * scenario's name when none was given. 0, or SIM_EXIT_USAGE after saying what was wrong (a robot
 * file's refusal in one line). */
int configure(settings *st, robotfile *file, lsvd_controller_config *config);

/* Where the robot starts, in radians (metres for a prismatic joint): --q0-deg, the preset's
 * home pose or the robot file's (robotfile_home), inside the joint limits. file: what
 * configure() loaded. 0, or SIM_EXIT_USAGE after saying what was wrong. */
int initial_pose(const settings *st, const robotfile *file, const lsvd_robot *robot, double q0[6]);

#endif
