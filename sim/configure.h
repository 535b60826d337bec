/*
 * configure.h: the controller's configuration and the robot's start pose from the settings. The
 * configuration is the firmware's defaults for the robot preset (lsvd_controller_config_init)
 * with each setting that was given over them, checked by the firmware's one validation
 * (lsvd_controller_config_check) and refused in the options' terms.
 */
#ifndef SIM_CONFIGURE_H
#define SIM_CONFIGURE_H

#include "lsvd/controller.h"
#include "settings.h"

/* The configuration into *config; the method and rate in force into st, and the scenario's name
 * when none was given. 0, or SIM_EXIT_USAGE after saying what was wrong. */
int configure(settings *st, lsvd_controller_config *config);

/* Where the robot starts, in radians (metres for a prismatic joint): --q0-deg or the preset's
 * home pose, inside the joint limits. 0, or SIM_EXIT_USAGE after saying what was wrong. */
int initial_pose(const settings *st, const lsvd_robot *robot, double q0[6]);

#endif
