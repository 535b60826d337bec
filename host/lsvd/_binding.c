/*
 * _binding.c: the host side of the cffi extension modules lsvd._kernel_f32 / _kernel_f64.
 *
 * Compiled into each module with the firmware headers of its precision; converts numpy's float64
 * arrays to and from real_t and loops over a batch in C. Not part of the firmware.
 */
#include <stddef.h>

#include <string.h>

#include "lsvd/codec.h"
#include "lsvd/controller.h"
#include "lsvd/error.h"
#include "lsvd/ik.h"
#include "lsvd/kinematics.h"
#include "lsvd/lsvd.h"
#include "lsvd/node.h"
#include "lsvd/od.h"
#include "lsvd/pose.h"
#include "lsvd/reference.h"
#include "lsvd/robot.h"
#include "lsvd/solve.h"
#include "sincos_reduced.h"

static void to_real(const double *in, real_t *out, size_t n)
{
    size_t i;
    for (i = 0; i < n; ++i) {
        out[i] = (real_t)in[i];
    }
}

static void to_double(const real_t *in, double *out, size_t n)
{
    size_t i;
    for (i = 0; i < n; ++i) {
        out[i] = (double)in[i];
    }
}

int lsvdpy_real_size(void)
{
    return (int)sizeof(real_t);
}

/* LSVD_JOINT_ACCEL_TIME and LSVD_JOINT_JERK_TIME (robot.h), s: a joint's default acceleration
 * limit is its speed limit over the first, its default jerk limit its acceleration limit over
 * the second */
void lsvdpy_joint_rate_times(double *accel_time, double *jerk_time)
{
    *accel_time = (double)LSVD_JOINT_ACCEL_TIME;
    *jerk_time = (double)LSVD_JOINT_JERK_TIME;
}

int lsvdpy_robot_preset(lsvd_robot *robot, const char *name)
{
    return lsvd_robot_preset(robot, name);
}

/* a preset's home, degrees (metres for a prismatic joint), as lsvd_robot_preset_home gives it */
int lsvdpy_robot_preset_home(const char *name, double *q_home)
{
    real_t q[LSVD_JOINTS];
    const int rc = lsvd_robot_preset_home(name, q);
    if (rc == LSVD_OK) {
        to_double(q, q_home, LSVD_JOINTS);
    }
    return rc;
}

int lsvdpy_robot_pks(lsvd_robot *robot, double l1, double l2, double l3bar, double l5)
{
    return lsvd_robot_pks(robot, (real_t)l1, (real_t)l2, (real_t)l3bar, (real_t)l5);
}

int lsvdpy_robot_scara(lsvd_robot *robot, double d1, double l1, double l2, double l5)
{
    return lsvd_robot_scara(robot, (real_t)d1, (real_t)l1, (real_t)l2, (real_t)l5);
}

int lsvdpy_robot_from_dh(lsvd_robot *robot, const double *d, const double *a, const double *alpha,
                         const double *offset, int prismatic_mask, const double *base,
                         const double *tool)
{
    lsvd_dh_joint dh[LSVD_JOINTS];
    real_t b[16];
    real_t t[16];
    int i;
    for (i = 0; i < LSVD_JOINTS; ++i) {
        dh[i].d = (real_t)d[i];
        dh[i].a = (real_t)a[i];
        dh[i].alpha = (real_t)alpha[i];
        dh[i].offset = (real_t)offset[i];
        dh[i].prismatic = ((prismatic_mask >> i) & 1) != 0;
    }
    if (base != NULL) {
        to_real(base, b, 16);
    }
    if (tool != NULL) {
        to_real(tool, t, 16);
    }
    return lsvd_robot_from_dh(robot, dh, base != NULL ? b : NULL, tool != NULL ? t : NULL);
}

/* A robot from its joints in its base frame (lsvd_robot_from_joints): axes and points 18 values
 * each (joint by joint), the tool and the mount a row-major rotation (9) and a position (3);
 * mount_rotation, mount_position NULL: none */
int lsvdpy_robot_from_joints(lsvd_robot *robot, int structure, int prismatic_mask,
                             const double *axis, const double *point, const double *tool_rotation,
                             const double *tool_position, const double *mount_rotation,
                             const double *mount_position)
{
    real_t a[3 * LSVD_JOINTS];
    real_t p[3 * LSVD_JOINTS];
    real_t tr[9];
    real_t tp[3];
    real_t mr[9];
    real_t mp[3];
    to_real(axis, a, 3 * LSVD_JOINTS);
    to_real(point, p, 3 * LSVD_JOINTS);
    to_real(tool_rotation, tr, 9);
    to_real(tool_position, tp, 3);
    if (mount_rotation != NULL) {
        to_real(mount_rotation, mr, 9);
    }
    if (mount_position != NULL) {
        to_real(mount_position, mp, 3);
    }
    return lsvd_robot_from_joints(robot, (lsvd_structure)structure, (uint8_t)prismatic_mask, a, p,
                                  tr, tp, mount_rotation != NULL ? mr : NULL,
                                  mount_position != NULL ? mp : NULL);
}

/* lsvd_robot_mount: rotation row-major (9), position (3) */
int lsvdpy_robot_mount(lsvd_robot *robot, const double *rotation, const double *position)
{
    real_t r[9];
    real_t t[3];
    to_real(rotation, r, 9);
    to_real(position, t, 3);
    return lsvd_robot_mount(robot, r, t);
}

/* qdddot_max NULL: the firmware's default, the acceleration limits set over
 * LSVD_JOINT_JERK_TIME */
int lsvdpy_robot_set_limits(lsvd_robot *robot, const double *q_min, const double *q_max,
                            const double *qdot_max, const double *qddot_max,
                            const double *qdddot_max)
{
    int i;
    to_real(q_min, robot->q_min, LSVD_JOINTS);
    to_real(q_max, robot->q_max, LSVD_JOINTS);
    to_real(qdot_max, robot->qdot_max, LSVD_JOINTS);
    to_real(qddot_max, robot->qddot_max, LSVD_JOINTS);
    if (qdddot_max != NULL) {
        to_real(qdddot_max, robot->qdddot_max, LSVD_JOINTS);
    } else {
        for (i = 0; i < LSVD_JOINTS; ++i) {
            robot->qdddot_max[i] = robot->qddot_max[i] / LSVD_JOINT_JERK_TIME;
        }
    }
    return lsvd_robot_finish(robot);
}

void lsvdpy_robot_limits(const lsvd_robot *robot, double *q_min, double *q_max, double *qdot_max,
                         double *qddot_max, double *qdddot_max)
{
    to_double(robot->q_min, q_min, LSVD_JOINTS);
    to_double(robot->q_max, q_max, LSVD_JOINTS);
    to_double(robot->qdot_max, qdot_max, LSVD_JOINTS);
    to_double(robot->qddot_max, qddot_max, LSVD_JOINTS);
    to_double(robot->qdddot_max, qdddot_max, LSVD_JOINTS);
}

/* The geometry of a built robot: structure (lsvd_structure), the prismatic mask, the axes and
 * points (6 x 3, row-major), the tool rotation (3 x 3, rows) and position, all as held (frame
 * 0), whether it runs the structured kinematics and has a mount, and the mount (world <- 0). */
void lsvdpy_robot_geometry(const lsvd_robot *robot, int *structure, int *prismatic, double *axis,
                           double *point, double *tool_rotation, double *tool_position,
                           int *structured, int *mounted, double *mount_rotation,
                           double *mount_position)
{
    int i;
    *structure = (int)robot->structure;
    *prismatic = (int)robot->prismatic;
    *structured = robot->structured.exact ? 1 : 0;
    *mounted = robot->mounted ? 1 : 0;
    for (i = 0; i < LSVD_JOINTS; ++i) {
        to_double(robot->axis[i], axis + 3 * i, 3);
        to_double(robot->point[i], point + 3 * i, 3);
    }
    for (i = 0; i < 3; ++i) {
        to_double(robot->tool_rotation[i], tool_rotation + 3 * i, 3);
    }
    to_double(robot->tool_position, tool_position, 3);
    for (i = 0; i < 3; ++i) {
        to_double(robot->mount_rotation[i], mount_rotation + 3 * i, 3);
    }
    to_double(robot->mount_position, mount_position, 3);
}

/* 0 PKS, 1 SCARA (lsvd_structure) */
int lsvdpy_robot_structure(const lsvd_robot *robot)
{
    return (int)robot->structure;
}

/* the range of a REAL32 setting of the object dictionary (lsvd_node_setting_range) */
int lsvdpy_setting_range(unsigned index, unsigned sub, double *low, double *high, int *open,
                         int *off)
{
    real_t lo;
    real_t hi;
    bool o;
    bool f;
    const int rc = lsvd_node_setting_range((uint16_t)index, (uint8_t)sub, &lo, &hi, &o, &f);
    if (rc == LSVD_OK) {
        *low = (double)lo;
        *high = (double)hi;
        *open = o ? 1 : 0;
        *off = f ? 1 : 0;
    }
    return rc;
}

const char *lsvdpy_error_text(int code)
{
    return lsvd_error_text(code);
}

/* T: n x 4 x 4 homogeneous tool poses, world frame (the mount's) */
void lsvdpy_forward(const lsvd_robot *robot, size_t n, const double *q, double *T)
{
    size_t k;
    int r;
    int c;
    for (k = 0; k < n; ++k) {
        real_t qr[LSVD_JOINTS];
        lsvd_frames fr;
        double *t = T + 16 * k;
        to_real(q + 6 * k, qr, LSVD_JOINTS);
        lsvd_frames_eval(robot, qr, &fr);
        if (robot->mounted) {
            lsvd_rotation_to_world(robot, fr.tool);
            lsvd_point_to_world(robot, fr.o6, fr.o6);
        }
        for (r = 0; r < 3; ++r) {
            for (c = 0; c < 3; ++c) {
                t[4 * r + c] = (double)fr.tool[r][c];
            }
            t[4 * r + 3] = (double)fr.o6[r];
        }
        t[12] = t[13] = t[14] = 0.0;
        t[15] = 1.0;
    }
}

/* lsvd_rotation_log of n rotations R (n x 3 x 3 row-major): w (n x 3) and theta (n) */
void lsvdpy_rotation_log(size_t n, const double *R, double *w, double *theta)
{
    size_t k;
    for (k = 0; k < n; ++k) {
        real_t r[9];
        real_t out[3];
        to_real(R + 9 * k, r, 9);
        theta[k] = (double)lsvd_rotation_log(r, out);
        to_double(out, w + 3 * k, 3);
    }
}

/* lsvd_ik of n poses T (n x 4 x 4 row-major homogeneous; the last row is not read), each near
 * q_near's row (q_near NULL: none; near_stride 0: one row for all). Per pose: status (lsvd_ik's
 * code), count, and LSVD_IK_MAX_SOLUTIONS rows of q (n x 8 x 6) and flags (n x 8), those past
 * the count NaN and 0. */
void lsvdpy_ik(const lsvd_robot *robot, size_t n, const double *T, const double *q_near,
               size_t near_stride, double *q, int *flags, int *count, int *status)
{
    size_t k;
    for (k = 0; k < n; ++k) {
        const double *t = T + 16 * k;
        real_t rotation[9];
        real_t position[3];
        real_t near[LSVD_JOINTS];
        lsvd_ik_solution out[LSVD_IK_MAX_SOLUTIONS];
        int r;
        int c;
        for (r = 0; r < 3; ++r) {
            for (c = 0; c < 3; ++c) {
                rotation[3 * r + c] = (real_t)t[4 * r + c];
            }
            position[r] = (real_t)t[4 * r + 3];
        }
        if (q_near != NULL) {
            to_real(q_near + near_stride * k, near, LSVD_JOINTS);
        }
        status[k] =
            lsvd_ik(robot, rotation, position, q_near != NULL ? near : NULL, out, &count[k]);
        for (r = 0; r < LSVD_IK_MAX_SOLUTIONS; ++r) {
            for (c = 0; c < LSVD_JOINTS; ++c) {
                q[(LSVD_IK_MAX_SOLUTIONS * k + (size_t)r) * LSVD_JOINTS + (size_t)c] =
                    r < count[k] ? (double)out[r].q[c] : (double)NAN;
            }
            flags[LSVD_IK_MAX_SOLUTIONS * k + (size_t)r] = r < count[k] ? (int)out[r].flags : 0;
        }
    }
}

/* which: 0 end-effector Jacobian J, 1 wrist Jacobian J_w; out: n x 6 x 6, world frame
 * (blockdiag(M, M) J_0 for a mount M) */
void lsvdpy_jacobian(const lsvd_robot *robot, size_t n, const double *q, int which, double *out)
{
    size_t k;
    for (k = 0; k < n; ++k) {
        real_t qr[LSVD_JOINTS];
        real_t J[36];
        lsvd_frames fr;
        to_real(q + 6 * k, qr, LSVD_JOINTS);
        lsvd_frames_eval(robot, qr, &fr);
        if (which == 0) {
            lsvd_jacobian(robot, &fr, J);
        } else {
            lsvd_wrist_jacobian(robot, &fr, J);
        }
        if (robot->mounted) {
            lsvd_jacobian_to_world(robot, J, J);
        }
        to_double(J, out + 36 * k, 36);
    }
}

/* Jdot(q) qdot (pose.h's lsvd_pose_jdot_qdot) of n configurations: q and qdot n x 6, out n x 6
 * in the world frame; generic: the pose by the product of exponentials (the reference). */
void lsvdpy_jdot_qdot(const lsvd_robot *robot, size_t n, const double *q, const double *qdot,
                      int generic, double *out)
{
    size_t k;
    for (k = 0; k < n; ++k) {
        real_t qr[LSVD_JOINTS];
        real_t qd[LSVD_JOINTS];
        real_t a[6];
        lsvd_pose pose;
        to_real(q + 6 * k, qr, LSVD_JOINTS);
        to_real(qdot + 6 * k, qd, LSVD_JOINTS);
        if (generic) {
            lsvd_pose_eval_generic(robot, qr, LSVD_R(0.04), &pose);
        } else {
            lsvd_pose_eval(robot, qr, LSVD_R(0.04), &pose);
        }
        lsvd_pose_jdot_qdot(robot, &pose, qd, a);
        if (robot->mounted) {
            lsvd_twist_to_world(robot, a, a);
        }
        to_double(a, out + 6 * k, 6);
    }
}

/* The batch's sines and cosines: SOLVE_BLOCK configurations' angles in one loop of the
 * firmware's sincos_reduced, which a compiler vectorises across them (lanes bit for bit
 * lsvd_sincos's: no operation is contracted or reordered, -std=c99 keeps -ffp-contract=off).
 * Where the CPU has AVX2 the same loop is compiled for it (four doubles, eight floats a vector;
 * 10 against 22 ns a configuration in double here) and chosen at run time; otherwise SSE2's (two
 * doubles, four floats). */
#define SOLVE_BLOCK  8
#define BLOCK_ANGLES (6 * SOLVE_BLOCK)

/* One block's loop, defined for each instruction set it is compiled for */
#define SINCOS_BLOCK_LOOP(name, attributes)                                                        \
    attributes static void name(const real_t x[restrict BLOCK_ANGLES],                             \
                                real_t s[restrict BLOCK_ANGLES], real_t c[restrict BLOCK_ANGLES])  \
    {                                                                                              \
        int j;                                                                                     \
        for (j = 0; j < BLOCK_ANGLES; ++j) {                                                       \
            sincos_reduced(x[j], &s[j], &c[j]);                                                    \
        }                                                                                          \
    }

SINCOS_BLOCK_LOOP(sincos_block_base, )
#if defined(__GNUC__) && defined(__x86_64__)
#define HAVE_SINCOS_AVX2 1
SINCOS_BLOCK_LOOP(sincos_block_avx2, __attribute__((target("avx2"))))
#endif

/* Whether the batch takes the AVX2 loop: -1 not known yet, then 0 or 1 (set once from the CPU,
 * to the same value by any thread that races to it; tests set it) */
static int batch_avx2 = -1;

/* use < 0: the CPU's choice; 0: the SSE2 loop (tests compare both); 1: AVX2 where the CPU has
 * it. Returns whether AVX2 is now used. */
int lsvdpy_batch_avx2(int use)
{
#if defined(HAVE_SINCOS_AVX2)
    __builtin_cpu_init();
    batch_avx2 = use != 0 && __builtin_cpu_supports("avx2") ? 1 : 0;
#else
    (void)use;
    batch_avx2 = 0;
#endif
    return batch_avx2;
}

/* lsvd_sincos of each of a block's angles (x, s and c not overlapping) */
static void sincos_block(const real_t *restrict x, real_t *restrict s, real_t *restrict c)
{
#if defined(HAVE_SINCOS_AVX2)
    if (batch_avx2 < 0) {
        (void)lsvdpy_batch_avx2(-1);
    }
    if (batch_avx2) {
        sincos_block_avx2(x, s, c);
    } else {
        sincos_block_base(x, s, c);
    }
#else
    sincos_block_base(x, s, c);
#endif
    sincos_far_again(x, s, c, BLOCK_ANGLES);
}

/* n reals of q as real_t: q itself where real_t is double, else converted into buf */
static const real_t *rows_as_real(const double *q, real_t *buf, size_t n)
{
#if defined(LSVD_REAL_DOUBLE)
    (void)buf;
    (void)n;
    return q;
#else
    to_real(q, buf, n);
    return buf;
#endif
}

/* lsvd_inverse at one row's pose: its status, its joint rates written. xdot in the world frame,
 * turned into frame 0 for a mounted robot as lsvd_solve does. */
static int inverse_row(const lsvd_robot *robot, const lsvd_params *params, lsvd_method method,
                       const lsvd_pose *pose, const double *xdot, double *qdot)
{
#if defined(LSVD_REAL_DOUBLE)
    /* real_t is double: the rows themselves */
    real_t x0[6];
    if (robot->mounted) {
        lsvd_twist_from_world(robot, xdot, x0);
        return lsvd_inverse(robot, params, method, &pose->factors, x0, qdot);
    }
    return lsvd_inverse(robot, params, method, &pose->factors, xdot, qdot);
#else
    real_t xr[6];
    real_t out[6];
    int rc;
    to_real(xdot, xr, 6);
    if (robot->mounted) {
        lsvd_twist_from_world(robot, xr, xr);
    }
    rc = lsvd_inverse(robot, params, method, &pose->factors, xr, out);
    to_double(out, qdot, 6);
    return rc;
#endif
}

/* The local inverse of n configurations, with its parameters derived once for the batch: each
 * row exactly lsvd_solve's (lsvd_pose_eval_factors then lsvd_inverse). Whole blocks of
 * SOLVE_BLOCK configurations take their sines and cosines together; the rows after the last
 * whole block (a single configuration among them), one at a time. */
static void solve_local(const lsvd_robot *robot, const lsvd_params *params, size_t n,
                        const double *q, const double *xdot, size_t xdot_stride, lsvd_method method,
                        double *qdot, int *status)
{
    size_t k = 0;
    for (; n - k >= SOLVE_BLOCK; k += SOLVE_BLOCK) {
        real_t buf[BLOCK_ANGLES];
        const real_t *qr = rows_as_real(q + 6 * k, buf, BLOCK_ANGLES);
        real_t angle[BLOCK_ANGLES];
        real_t sn[BLOCK_ANGLES];
        real_t cs[BLOCK_ANGLES];
        size_t i;
        for (i = 0; i < SOLVE_BLOCK; ++i) {
            lsvd_pose_angles(robot, qr + 6 * i, angle + 6 * i);
        }
        sincos_block(angle, sn, cs);
        for (i = 0; i < SOLVE_BLOCK; ++i) {
            const size_t row = k + i;
            lsvd_pose pose;
            lsvd_pose_eval_factors_sincos(robot, qr + 6 * i, sn + 6 * i, cs + 6 * i, params->eps,
                                          &pose);
            status[row] =
                inverse_row(robot, params, method, &pose, xdot + xdot_stride * row, qdot + 6 * row);
        }
    }
    for (; k < n; ++k) {
        real_t buf[LSVD_JOINTS];
        lsvd_pose pose;
        lsvd_pose_eval_factors(robot, rows_as_real(q + 6 * k, buf, LSVD_JOINTS), params->eps,
                               &pose);
        status[k] = inverse_row(robot, params, method, &pose, xdot + xdot_stride * k, qdot + 6 * k);
    }
}

/* method: 0 lsvd, 1 lsvd-elbow-restricted, 2 dlsi, 3 pinv, 4 wdls (eps: lambda; extra[0]: KDL's
 * threshold, 0 for a fixed lambda), 5 servo (extra: its three thresholds, then one scale per row,
 * written), 6 svf (eps: the bound; extra[0]: lambda_max). status: region mask or error code. */
void lsvdpy_solve(const lsvd_robot *robot, size_t n, const double *q, const double *xdot,
                  size_t xdot_stride, double eps, int method, double *qdot, int *status,
                  double *extra)
{
    size_t k;
    lsvd_params params;
    if (method <= 1 && lsvd_params_init(&params, (real_t)eps) == LSVD_OK) {
        solve_local(robot, &params, n, q, xdot, xdot_stride, (lsvd_method)method, qdot, status);
        return;
    }
    for (k = 0; k < n; ++k) {
        real_t qr[LSVD_JOINTS];
        real_t xr[6];
        real_t out[6];
        to_real(q + 6 * k, qr, LSVD_JOINTS);
        to_real(xdot + xdot_stride * k, xr, 6);
        if (method == 2) {
            status[k] = lsvd_dlsi_solve(robot, qr, xr, (real_t)eps, out);
        } else if (method == 3) {
            status[k] = lsvd_pinv_solve(robot, qr, xr, out);
        } else if (method == 4 && extra[0] > 0.0) {
            status[k] = lsvd_wdls_kdl_solve(robot, qr, xr, (real_t)eps, (real_t)extra[0], out);
        } else if (method == 4) {
            status[k] = lsvd_wdls_solve(robot, qr, xr, (real_t)eps, out); /* eps: lambda */
        } else if (method == 6) {
            status[k] = lsvd_svf_solve(robot, qr, xr, (real_t)eps, (real_t)extra[0], out);
        } else if (method == 5) {
            real_t scale = LSVD_R(1.0);
            status[k] = lsvd_servo_solve(robot, qr, xr, (real_t)extra[0], (real_t)extra[1],
                                         (real_t)extra[2], out, &scale);
            extra[3 + k] = (double)scale;
        } else {
            status[k] = lsvd_solve(robot, qr, xr, (real_t)eps, (lsvd_method)method, out);
        }
        to_double(out, qdot + 6 * k, 6);
    }
}

/* The configuration's fields that lsvdpy_controller_init takes from its limits and
 * lsvdpy_controller_defaults reads, in this order (host/lsvd/controller.py: LIMIT_FIELDS, then
 * METHOD_PARAMETERS) */
#define CONFIG_FIELDS 16

static void config_fields(lsvd_controller_config *cfg, real_t *fields[CONFIG_FIELDS])
{
    fields[0] = &cfg->target_jump_max;
    fields[1] = &cfg->target_turn_max;
    fields[2] = &cfg->tool_speed_max;
    fields[3] = &cfg->tool_angular_speed_max;
    fields[4] = &cfg->tool_accel_max;
    fields[5] = &cfg->tool_angular_accel_max;
    fields[6] = &cfg->limit_tolerance;
    fields[7] = &cfg->wdls_lambda;
    fields[8] = &cfg->servo_lower;
    fields[9] = &cfg->servo_hard_stop;
    fields[10] = &cfg->servo_leaving;
    fields[11] = &cfg->wdls_eps;
    fields[12] = &cfg->svf_eps;
    fields[13] = &cfg->svf_lambda_max;
    fields[14] = &cfg->kp;
    fields[15] = &cfg->kd;
}

/* lsvd_controller_config_init for preset, or for "irb2000" when preset is not a preset's name
 * (a custom robot: the defaults that are not the robot's own) */
static int config_defaults(lsvd_controller_config *cfg, const char *preset)
{
    if (lsvd_controller_config_init(cfg, preset) == 0) {
        return 0;
    }
    return lsvd_controller_config_init(cfg, "irb2000");
}

/* The defaults of config_defaults(preset), in double: out[0] method, [1] eps, [2] gain,
 * [3] rate_hz, [4] step_max, [5] target_timeout_cycles, then [6 ..] the CONFIG_FIELDS in their
 * order, then clik_order (23 values). Returns 0 or the error of lsvd_controller_config_init. */
int lsvdpy_controller_defaults(const char *preset, double *out)
{
    real_t *fields[CONFIG_FIELDS];
    int k;
    lsvd_controller_config cfg;
    int rc = config_defaults(&cfg, preset);
    if (rc != 0) {
        return rc;
    }
    out[0] = (double)cfg.method;
    out[1] = (double)cfg.eps;
    out[2] = (double)cfg.gain;
    out[3] = (double)cfg.rate_hz;
    out[4] = (double)cfg.step_max;
    out[5] = (double)cfg.target_timeout_cycles;
    config_fields(&cfg, fields);
    for (k = 0; k < CONFIG_FIELDS; ++k) {
        out[6 + k] = (double)*fields[k];
    }
    out[6 + CONFIG_FIELDS] = (double)cfg.clik_order;
    return 0;
}

/* Controller: scenario 0 paper path, 1 Zebra-0 path, 2 streamed targets; step_max < 0 keeps the
 * preset's default (1 degree for zebra0). limits (NaN: the preset's default): the CONFIG_FIELDS
 * in their order; kp and kd default to lsvd_clik_gains_default of the gain and rate given.
 * clik_order 0 keeps the default (1). */
int lsvdpy_controller_init(lsvd_controller *ctrl, const lsvd_robot *robot, const char *preset,
                           int method, double eps, double gain, double rate_hz, double step_max,
                           int scenario, int timeout_cycles, const double *limits, int clik_order)
{
    real_t *fields[CONFIG_FIELDS];
    int k;
    lsvd_controller_config cfg;
    int rc = config_defaults(&cfg, preset);
    if (rc != 0) {
        return rc;
    }
    cfg.robot = *robot;
    cfg.method = (lsvd_ctrl_method)method;
    cfg.eps = (real_t)eps;
    cfg.gain = (real_t)gain;
    cfg.rate_hz = (real_t)rate_hz;
    if (cfg.gain > LSVD_R(0.0) && cfg.rate_hz > LSVD_R(0.0)) { /* else config_check refuses them */
        lsvd_clik_gains_default(cfg.gain, cfg.rate_hz, &cfg.kp, &cfg.kd);
    }
    if (clik_order > 0) {
        cfg.clik_order = (uint8_t)(clik_order > 255 ? 255 : clik_order);
    }
    if (step_max >= 0.0) {
        cfg.step_max = (real_t)step_max;
    }
    if (scenario == 0) {
        lsvd_path_paper(&cfg.path);
    } else if (scenario == 1) {
        lsvd_path_zebra(&cfg.path);
    } else {
        cfg.source = LSVD_TARGET_STREAM;
    }
    if (timeout_cycles > 0) {
        cfg.target_timeout_cycles = (uint32_t)timeout_cycles;
    }
    config_fields(&cfg, fields);
    for (k = 0; k < CONFIG_FIELDS; ++k) {
        if (!isnan(limits[k])) {
            *fields[k] = (real_t)limits[k];
        }
    }
    return lsvd_controller_init(ctrl, &cfg);
}

/* The force settings of an initialised controller (force.h), in FORCE_FIELDS' order
 * (host/lsvd/controller.py): tool_mass, tool_com[3], filter_hz, force_max, torque_max, rate_max,
 * saturation_force, saturation_torque, step_max, frozen_cycles, then the hybrid law's select,
 * frame, setpoint[3], gain, stiffness_max, approach_speed, contact_force, release_force,
 * release_cycles (23 values). The controller starts again from them (lsvd_controller_init):
 * returns its code; a refusal leaves it as it was. */
int lsvdpy_controller_force(lsvd_controller *ctrl, const double *v)
{
    lsvd_controller_config cfg = ctrl->config;
    lsvd_force_config *f = &cfg.force;
    lsvd_hybrid_config *h = &cfg.hybrid;
    int k;
    f->tool_mass = (real_t)v[0];
    for (k = 0; k < 3; ++k) {
        f->tool_com[k] = (real_t)v[1 + k];
        h->setpoint[k] = (real_t)v[14 + k];
    }
    f->filter_hz = (real_t)v[4];
    f->force_max = (real_t)v[5];
    f->torque_max = (real_t)v[6];
    f->rate_max = (real_t)v[7];
    f->saturation_force = (real_t)v[8];
    f->saturation_torque = (real_t)v[9];
    f->step_max = (real_t)v[10];
    f->frozen_cycles = (uint32_t)v[11];
    h->select = (uint8_t)v[12];
    h->frame = (uint8_t)v[13];
    h->gain = (real_t)v[17];
    h->stiffness_max = (real_t)v[18];
    h->approach_speed = (real_t)v[19];
    h->contact_force = (real_t)v[20];
    h->release_force = (real_t)v[21];
    h->release_cycles = (uint32_t)v[22];
    return lsvd_controller_init(ctrl, &cfg);
}

int lsvdpy_controller_tare(lsvd_controller *ctrl)
{
    return lsvd_controller_tare(ctrl);
}

int lsvdpy_controller_resume(lsvd_controller *ctrl)
{
    return lsvd_controller_resume(ctrl);
}

/* out: the compensated (filtered) wrench, sensor frame, then contact (7) */
void lsvdpy_controller_force_status(const lsvd_controller *ctrl, double *out)
{
    to_double(ctrl->status.force, out, 6);
    out[6] = ctrl->status.contact ? 1.0 : 0.0;
}

void lsvdpy_controller_missed(lsvd_controller *ctrl, uint32_t periods)
{
    lsvd_controller_missed(ctrl, periods);
}

void lsvdpy_controller_stop(lsvd_controller *ctrl)
{
    lsvd_controller_stop(ctrl);
}

int lsvdpy_controller_at_rest(const lsvd_controller *ctrl)
{
    return lsvd_controller_at_rest(ctrl) ? 1 : 0;
}

int lsvdpy_controller_step(lsvd_controller *ctrl, const double *current, double *next,
                           const double *force)
{
    real_t c[6];
    real_t n[6];
    real_t f[6];
    int rc;
    to_real(current, c, 6);
    to_real(force, f, 6);
    rc = lsvd_controller_step(ctrl, c, n, f);
    to_double(n, next, 6);
    return rc;
}

/* out: cycle, fault, regions, limited, t, pos_err, ori_err, x, y, z, qd1..qd6, twist (22) */
void lsvdpy_controller_status(const lsvd_controller *ctrl, double *out)
{
    const lsvd_controller_status *s = &ctrl->status;
    int i;
    out[0] = (double)s->cycle;
    out[1] = (double)s->fault;
    out[2] = (double)s->regions;
    out[3] = (double)s->limited;
    out[4] = (double)s->t;
    out[5] = (double)s->pos_err;
    out[6] = (double)s->ori_err;
    for (i = 0; i < 3; ++i) {
        out[7 + i] = (double)s->position[i];
    }
    for (i = 0; i < 6; ++i) {
        out[10 + i] = (double)s->qdot[i];
        out[16 + i] = (double)s->twist[i];
    }
    out[22] = (double)s->scale;
}

int lsvdpy_controller_set_target(lsvd_controller *ctrl, const double *position,
                                 const double *rotation, const double *velocity)
{
    lsvd_target t;
    int r;
    int c;
    for (r = 0; r < 3; ++r) {
        t.position[r] = (real_t)position[r];
        for (c = 0; c < 3; ++c) {
            t.rotation[r][c] = (real_t)rotation[3 * r + c];
        }
    }
    to_real(velocity, t.velocity, 6);
    return lsvd_controller_set_target(ctrl, &t);
}

/* The object dictionary (for the EDS generator, lsvd.eds), with its names */
#if !LSVD_OD_NAMES
#error "the Python package's build defines LSVD_OD_NAMES=1 (host/lsvd/_build.py)"
#endif
size_t lsvdpy_od_count(void)
{
    return lsvd_od_count();
}

int lsvdpy_od_entry(size_t i, uint16_t *index, uint8_t *sub, uint8_t *object_type, uint16_t *type,
                    uint8_t *flags, int32_t *low, uint32_t *high, const char **object,
                    const char **name)
{
    const lsvd_od_entry *e = lsvd_od_at(i);
    if (e == NULL) {
        return -1;
    }
    *index = e->index;
    *sub = e->sub;
    *object_type = e->object_type;
    *type = e->type;
    *flags = e->flags;
    *low = e->low;
    *high = e->high;
    *object = e->object;
    *name = e->name;
    return 0;
}

/* The value of entry i on a node just started (node id 1, the irb2000's controller defaults,
 * the default identity): the EDS's DefaultValue. Returns its length, or -1. */
int lsvdpy_od_default(size_t i, uint8_t *data, size_t cap)
{
    static lsvd_controller ctrl;
    static lsvd_node node;
    lsvd_controller_config cfg;
    const lsvd_od_entry *e = lsvd_od_at(i);
    size_t len = 0;
    uint32_t abort = 0u;
    if (e == NULL || lsvd_controller_config_init(&cfg, "irb2000") != 0) {
        return -1;
    }
    cfg.source = LSVD_TARGET_STREAM;
    if (lsvd_controller_init(&ctrl, &cfg) != 0 || lsvd_node_init(&node, &ctrl, 1u, NULL, 0u) != 0) {
        return -1;
    }
    if (lsvd_node_od_read(&node, e->index, e->sub, data, cap, &len, &abort) != LSVD_OK) {
        return -1;
    }
    return (int)len;
}

const char *lsvdpy_node_reject_name(unsigned reason)
{
    return lsvd_node_reject_name(reason);
}
unsigned lsvdpy_reject_count(void)
{
    return LSVD_REJECT_COUNT;
}

/* CAN codec */
int lsvdpy_codec_pack(int kind, int node, const double *values, uint32_t *id, uint8_t *len,
                      uint8_t *data)
{
    real_t v[LSVD_CODEC_MAX_SIGNALS];
    lsvd_can_frame f;
    int n = lsvd_codec_signal_count((lsvd_msg_kind)kind);
    int rc;
    if (n < 0) {
        return n;
    }
    to_real(values, v, (size_t)n);
    rc = lsvd_codec_pack((lsvd_msg_kind)kind, (uint8_t)node, v, &f);
    *id = f.id;
    *len = f.len;
    memcpy(data, f.data, 8);
    return rc;
}

int lsvdpy_codec_unpack(int kind, uint32_t id, uint8_t len, const uint8_t *data, double *values)
{
    real_t v[LSVD_CODEC_MAX_SIGNALS];
    lsvd_can_frame f;
    int n = lsvd_codec_signal_count((lsvd_msg_kind)kind);
    int rc;
    if (n < 0) {
        return n;
    }
    f.id = id;
    f.len = len;
    memcpy(f.data, data, 8);
    rc = lsvd_codec_unpack((lsvd_msg_kind)kind, &f, v);
    if (rc == 0) {
        to_double(v, values, (size_t)n);
    }
    return rc;
}

int lsvdpy_codec_classify(int node, uint32_t id, uint8_t len)
{
    lsvd_can_frame f;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    return (int)lsvd_codec_classify((uint8_t)node, &f);
}

int lsvdpy_codec_signal_count(int kind)
{
    return lsvd_codec_signal_count((lsvd_msg_kind)kind);
}

void lsvdpy_assembler_init(lsvd_target_assembler *a)
{
    lsvd_target_assembler_init(a);
}

/* out: position 3, rotation 9 (row-major), velocity 6 */
int lsvdpy_assembler_feed(lsvd_target_assembler *a, int kind, const double *values, double *out)
{
    real_t v[LSVD_CODEC_MAX_SIGNALS];
    lsvd_target t;
    const int n = lsvd_codec_signal_count((lsvd_msg_kind)kind);
    int rc;
    int r;
    if (n < 0) {
        return n;
    }
    to_real(values, v, (size_t)n);
    rc = lsvd_target_assembler_feed(a, (lsvd_msg_kind)kind, v, &t);
    if (rc == 1) {
        to_double(t.position, out, 3);
        for (r = 0; r < 3; ++r) {
            to_double(t.rotation[r], out + 3 + 3 * r, 3);
        }
        to_double(t.velocity, out + 12, 6);
    }
    return rc;
}
