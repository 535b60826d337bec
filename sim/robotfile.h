/*
 * robotfile.h: the robot file (lsvd robot JSON, version 1) read into the simulator, and the
 * firmware's robot built from it. The file's schema is the project's shared one: name,
 * structure, six joints (type, axis, point, limits), the flange, tool and mount frames, all in
 * the robot's base frame at q = 0, lengths in m, angles in rad.
 *
 * The reader is a strict JSON parser (RFC 8259: objects, arrays, strings with every escape and
 * valid UTF-8, numbers by strtod, true, false, null), bounded: at most ROBOTFILE_SIZE_MAX bytes,
 * ROBOTFILE_VALUES_MAX values and ROBOTFILE_DEPTH_MAX levels of nesting; the whole file is read
 * into one heap buffer and the values into one heap array, both freed before it returns. Keys
 * the schema does not name are ignored (a newer writer's additions); a key it reads that appears
 * twice in one object is refused. Then every value the schema names is checked: its type, its
 * range, an axis of zero length, lower > upper, a speed, acceleration or jerk limit <= 0, a
 * rotation that is not orthonormal with determinant +1 (tolerance ROBOTFILE_ROTATION_TOL), six
 * joints, format "lsvd-robot", version 1.
 *
 * Integration: robotfile_load() (or robotfile_parse() on text in memory) fills a robotfile,
 * robotfile_build() makes the firmware's robot of it (lsvd_robot_finish() checks the structure),
 * robotfile_home() gives the pose a simulated robot starts in. Each refusal is one line of text,
 * without the file's name (the caller puts it in front): "line 14: expected ',' or '}'" for the
 * JSON, "joints[2].axis: zero length" for a value (the JSON path, joints counted from 0).
 * Nothing is half-applied: the outputs are written only on success.
 *
 * Time: O(file size) for the parse, one scan of an object's members per key read; O(1) for the
 * rest. Memory: on the heap, freed before returning: robotfile_load()'s buffer of
 * ROBOTFILE_SIZE_MAX + 2 for the text, and while parsing the strings decoded (no longer than the
 * text) and one tree node per value; the robotfile itself, plain data, wherever the caller keeps
 * it.
 */
#ifndef SIM_ROBOTFILE_H
#define SIM_ROBOTFILE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "lsvd/robot.h"

#define ROBOTFILE_VERSION      1          /* the version this reader reads */
#define ROBOTFILE_SIZE_MAX     (1L << 20) /* bytes of a file at most */
#define ROBOTFILE_VALUES_MAX   65536      /* JSON values in a file at most */
#define ROBOTFILE_DEPTH_MAX    32         /* nesting of arrays and objects at most */
#define ROBOTFILE_NAME_MAX     128        /* bytes of a name, its NUL included */
#define ROBOTFILE_ROTATION_TOL 1e-6       /* |R^T R - I| per entry, and |det R - 1| */
#define ROBOTFILE_LENGTH_MAX   1e3        /* m (rad for revolute limits): |coordinate| bound */
#define ROBOTFILE_RATE_MAX     1e9        /* speed, acceleration, jerk limits at most */
#define ROBOTFILE_ERROR_LEN    256        /* room for one refusal */

/* A rigid frame: rotation rows R[i][j] (its columns are the frame's axes), position in m. */
typedef struct {
    double rotation[3][3];
    double position[3];
} robotfile_frame;

/* Everything a robot file says that this reader reads, in its own units (SI, double). */
typedef struct {
    char name[ROBOTFILE_NAME_MAX];
    lsvd_structure structure;
    uint8_t prismatic; /* bit i: joints[i].type is "prismatic" */
    char joint_name[LSVD_JOINTS][ROBOTFILE_NAME_MAX];
    double axis[LSVD_JOINTS][3];  /* unit length (the file's direction, normalised) */
    double point[LSVD_JOINTS][3]; /* m */
    double lower[LSVD_JOINTS], upper[LSVD_JOINTS]; /* rad or m, lower <= upper */
    double velocity[LSVD_JOINTS];                  /* rad/s or m/s, > 0 */
    double acceleration[LSVD_JOINTS]; /* rad/s^2 or m/s^2, > 0; 0 when absent or null */
    double jerk[LSVD_JOINTS];         /* rad/s^3 or m/s^3, > 0; 0 when absent or null */
    robotfile_frame flange;           /* the tip link at q = 0 in the base frame */
    robotfile_frame tool;             /* the TCP in the flange frame */
    robotfile_frame mount;            /* the base frame in the world frame */
    bool has_home;                    /* the optional "home" key was given */
    double home[LSVD_JOINTS];         /* rad or m, within the limits (when has_home) */
} robotfile;

/*
 * Parse a robot file's text.
 *   text  in: len bytes, with text[len] == '\0' (a NUL inside ends nothing: it is refused).
 *   out   out: written only on success.
 *   err   out: cap bytes (ROBOTFILE_ERROR_LEN suffice), the refusal as one line, NUL-terminated.
 * Returns 0, or -1 after writing err: not JSON, too large or too deep, or a value the schema
 * refuses; -1 also when the heap is exhausted ("out of memory"). O(len).
 */
int robotfile_parse(const char *text, size_t len, robotfile *out, char *err, size_t cap);

/*
 * Read the file at path and parse it (robotfile_parse). Returns 0, or -1 after writing err (one
 * line: the file cannot be read, is larger than ROBOTFILE_SIZE_MAX, or its parse's refusal).
 */
int robotfile_load(const char *path, robotfile *out, char *err, size_t cap);

/*
 * The firmware's robot of a file, by lsvd_robot_from_joints(): structure, prismatic mask, axes
 * and points in the base frame (joint 1's axis in any direction), the tool as flange * tool (the
 * TCP at q = 0 in the base frame) and the mount (world <- base); then the limits, acceleration
 * and jerk limits not given by the firmware's defaults (robot.h: velocity /
 * LSVD_JOINT_ACCEL_TIME, acceleration / LSVD_JOINT_JERK_TIME), and lsvd_robot_finish().
 *   f      in: a robotfile that robotfile_parse() filled.
 *   robot  out: written only on success.
 * Returns 0, or -1 after writing err ("the firmware refuses the robot: " and
 * lsvd_error_text() of the constructor's or lsvd_robot_finish()'s code). O(1).
 */
int robotfile_build(const robotfile *f, lsvd_robot *robot, char *err, size_t cap);

/*
 * Where a simulated robot of this file starts, rad (m for a prismatic joint): the file's home
 * when given, else per joint 0 when 0 is within the joint's limits and the middle of the limits
 * otherwise; each within the limits robot holds (those of robotfile_build(f, robot), rounded
 * to real_t). O(1).
 */
void robotfile_home(const robotfile *f, const lsvd_robot *robot, double q[LSVD_JOINTS]);

#endif
