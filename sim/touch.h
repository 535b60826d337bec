/*
 * touch.h: the options of the tool's surroundings and of its force/torque sensor (--contact,
 * --contact-z, --contact-k, --ft-*, --tool-mass, --tool-com), turned into the objects of
 * contact.h and the configuration of ftsensor.h.
 *
 * --contact-z Z is the plane z = Z as the pure spring it always was: stiffness --contact-k, no
 * damping, no friction; it comes before the --contact objects and counts among them. An option not
 * given leaves ftsensor_config_init's default.
 *
 * Time: linear in the options' text. Memory: the caller's, no heap.
 *
 * Integration: touch_configure() after cli_parse() and before anything is opened or printed; its
 * results go into the plant (plant.h).
 */
#ifndef SIM_TOUCH_H
#define SIM_TOUCH_H

#include "contact.h"
#include "ftsensor.h"
#include "settings.h"

/* The options of *st into *env (from empty) and *config (from the defaults). Returns 0, or
 * SIM_EXIT_USAGE after saying on stderr which option and what was wrong. */
int touch_configure(const settings *st, contact_env *env, ftsensor_config *config);

#endif
