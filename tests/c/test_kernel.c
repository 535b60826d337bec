/*
 * test_kernel.c: C-level tests of every branch of the firmware kernel, the robot constructors and
 * the reference solvers. Built with --coverage by `make ctest`; tests/test_c_kernel.py runs it and
 * reads gcov's branch report. Prints "N passed, M failed" and exits non-zero on a failure.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "lsvd/codec.h"
#include "lsvd/controller.h"
#include "lsvd/kinematics.h"
#include "lsvd/next_path_point.h"
#include "lsvd/pose.h"
#include "lsvd/lsvd.h"
#include "lsvd/reference.h"
#include "lsvd/robot.h"
#include "lsvd/solve.h"
#include "lsvd/servo.h"

#include "check.h"

int passed;
int failed;

#if defined(LSVD_REAL_DOUBLE)
#define TOL 1e-9
#else
#define TOL 2e-3
#endif

static const double PI = 3.14159265358979323846;

static double residual(const lsvd_robot *robot, const real_t q[6], const real_t xdot[6],
                       const real_t qdot[6])
{
    lsvd_frames fr;
    real_t J[36];
    double worst = 0.0;
    double scale = 0.0;
    int i;
    int j;
    lsvd_frames_eval(robot, q, &fr);
    lsvd_jacobian(robot, &fr, J);
    for (i = 0; i < 6; ++i) {
        double s = 0.0;
        for (j = 0; j < 6; ++j) {
            s += (double)J[6 * i + j] * (double)qdot[j];
        }
        const double d = fabs(s - (double)xdot[i]);
        worst = d > worst ? d : worst;
        scale = fabs((double)xdot[i]) > scale ? fabs((double)xdot[i]) : scale;
    }
    return worst / (scale > 0.0 ? scale : 1.0);
}

static int all_finite(const real_t v[6], double bound)
{
    int i;
    for (i = 0; i < 6; ++i) {
        if (!isfinite((double)v[i]) || fabs((double)v[i]) > bound) {
            return 0;
        }
    }
    return 1;
}

static void set_q(real_t q[6], double a, double b, double c, double d, double e, double f)
{
    q[0] = (real_t)a;
    q[1] = (real_t)b;
    q[2] = (real_t)c;
    q[3] = (real_t)d;
    q[4] = (real_t)e;
    q[5] = (real_t)f;
}

/* The region test's codes: each side of eps, the sign, the tie where eps > 1 + |c| puts both
 * 1 - c and 1 + c below it (the sign bit decides, -0 included), and NaN outside. */
static void test_region_of(void)
{
    const real_t eps = LSVD_R(0.04);
    CHECK(lsvd_region_of(LSVD_R(0.5), eps) == LSVD_OUTSIDE, "c = 0.5");
    CHECK(lsvd_region_of(LSVD_R(-0.5), eps) == LSVD_OUTSIDE, "c = -0.5");
    CHECK(lsvd_region_of(LSVD_R(0.95), eps) == LSVD_OUTSIDE, "c = 0.95: 1 - c above eps");
    CHECK(lsvd_region_of(LSVD_R(0.97), eps) == LSVD_NEAR_ZERO, "c = 0.97");
    CHECK(lsvd_region_of(LSVD_R(1.0), eps) == LSVD_NEAR_ZERO, "c = 1");
    CHECK(lsvd_region_of(LSVD_R(-0.97), eps) == LSVD_NEAR_PI, "c = -0.97");
    CHECK(lsvd_region_of(LSVD_R(-1.0), eps) == LSVD_NEAR_PI, "c = -1");
    CHECK(lsvd_region_of(LSVD_R(0.0), LSVD_R(1.5)) == LSVD_NEAR_ZERO, "c = 0, eps 1.5");
    CHECK(lsvd_region_of(LSVD_R(-0.0), LSVD_R(1.5)) == LSVD_NEAR_PI, "c = -0, eps 1.5");
    CHECK(lsvd_region_of(LSVD_R(-0.25), LSVD_R(1.5)) == LSVD_NEAR_PI, "c = -0.25, eps 1.5");
    CHECK(lsvd_region_of((real_t)NAN, eps) == LSVD_OUTSIDE, "c = NaN");
}

/* R = exp(angle [k]x) row-major (Rodrigues), k = (kx, ky, kz) normalised */
static void rotation_of(double angle, double kx, double ky, double kz, real_t R[9])
{
    const double n = sqrt(kx * kx + ky * ky + kz * kz);
    const double k[3] = {kx / n, ky / n, kz / n};
    const double K[3][3] = {{0.0, -k[2], k[1]}, {k[2], 0.0, -k[0]}, {-k[1], k[0], 0.0}};
    const double c = cos(angle);
    const double s = sin(angle);
    int r;
    int j;
    for (r = 0; r < 3; ++r) {
        for (j = 0; j < 3; ++j) {
            R[3 * r + j] = (real_t)((r == j ? c : 0.0) + s * K[r][j] + (1.0 - c) * k[r] * k[j]);
        }
    }
}

/* lsvd_rotation_log(R) against angle * k, to tol */
static int log_is(const real_t R[9], double angle, double kx, double ky, double kz, double tol)
{
    const double n = sqrt(kx * kx + ky * ky + kz * kz);
    const double want[3] = {angle * kx / n, angle * ky / n, angle * kz / n};
    real_t w[3];
    const real_t theta = lsvd_rotation_log(R, w);
    int i;
    if (fabs((double)theta - fabs(angle)) > tol) {
        return 0;
    }
    for (i = 0; i < 3; ++i) {
        if (fabs((double)w[i] - want[i]) > tol) {
            return 0;
        }
    }
    return 1;
}

/* Each way of lsvd_rotation_log (kinematics.h): the series at and near R = I, theta v / |v| to
 * pi/2, and beyond it the axis from each column of the symmetric part (m = 0, 1, 2 by each
 * order of the diagonal), its sign from v either way, and the half turns, whose k_m > 0. */
static void test_rotation_log(void)
{
    const double tol = sizeof(real_t) == sizeof(float) ? 2e-6 : 1e-13;
    const double pi = 3.14159265358979323846;
    real_t R[9];
    rotation_of(0.0, 0.0, 0.0, 1.0, R);
    CHECK(log_is(R, 0.0, 0.0, 0.0, 1.0, tol), "log I = 0");
    rotation_of(5e-5, 0.3, -0.2, 0.9, R);
    CHECK(log_is(R, 5e-5, 0.3, -0.2, 0.9, tol), "below the series bound");
    rotation_of(0.5, 0.0, 0.0, 1.0, R);
    CHECK(log_is(R, 0.5, 0.0, 0.0, 1.0, tol), "0.5 rad about z");
    rotation_of(1.5, -0.4, 0.5, 0.2, R);
    CHECK(log_is(R, 1.5, -0.4, 0.5, 0.2, tol), "1.5 rad, oblique");
    /* beyond pi/2: the largest diagonal entry (the axis's largest component) 0, 1 or 2 */
    rotation_of(2.5, 0.9, 0.3, -0.2, R);
    CHECK(log_is(R, 2.5, 0.9, 0.3, -0.2, tol), "2.5 rad, m = 0");
    rotation_of(2.5, -0.9, -0.3, 0.2, R);
    CHECK(log_is(R, 2.5, -0.9, -0.3, 0.2, tol), "2.5 rad, m = 0, k_m < 0");
    rotation_of(2.5, 0.2, 0.4, 0.9, R);
    CHECK(log_is(R, 2.5, 0.2, 0.4, 0.9, tol), "2.5 rad, m = 2 after 1");
    rotation_of(2.5, 0.3, 0.9, 0.4, R);
    CHECK(log_is(R, 2.5, 0.3, 0.9, 0.4, tol), "2.5 rad, m = 1");
    rotation_of(3.0, 0.4, 0.2, -0.9, R);
    CHECK(log_is(R, 3.0, 0.4, 0.2, -0.9, tol), "3 rad, m = 2 after 0, k_m < 0");
    /* half turns, exactly symmetric: v = 0, k_m > 0 */
    rotation_of(pi, 1.0, 0.0, 0.0, R);
    R[1] = R[3] = R[2] = R[6] = R[5] = R[7] = LSVD_R(0.0);
    CHECK(log_is(R, pi, 1.0, 0.0, 0.0, tol), "half turn about x");
    rotation_of(pi, 0.0, -1.0, 0.0, R);
    R[1] = R[3] = R[2] = R[6] = R[5] = R[7] = LSVD_R(0.0);
    CHECK(log_is(R, pi, 0.0, 1.0, 0.0, tol), "half turn about y, taken +y");
    rotation_of(pi, 0.0, 0.0, 1.0, R);
    R[1] = R[3] = R[2] = R[6] = R[5] = R[7] = LSVD_R(0.0);
    CHECK(log_is(R, pi, 0.0, 0.0, 1.0, tol), "half turn about z");
}

/* Every region branch of both structures and both methods. */
static void test_branches(void)
{
    const real_t xdot[6] = {LSVD_R(0.05), LSVD_R(0.2),  LSVD_R(0.2),
                            LSVD_R(0.1),  LSVD_R(-0.3), LSVD_R(0.2)};
    lsvd_robot pks;
    lsvd_robot scara;
    real_t q[6];
    real_t qdot[6];
    int rc;
    CHECK(lsvd_robot_preset(&pks, "irb2000") == LSVD_OK, "irb2000 preset");
    CHECK(lsvd_robot_preset(&scara, "scara") == LSVD_OK, "scara preset");

    /* outside every region: exact */
    set_q(q, 0.3, 0.7, -1.2, 0.4, 1.1, -0.5);
    rc = lsvd_solve(&pks, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot);
    CHECK(rc == 0, "regions %d", rc);
    CHECK(residual(&pks, q, xdot, qdot) < TOL, "residual %g", residual(&pks, q, xdot, qdot));
    rc = lsvd_solve(&pks, q, xdot, LSVD_R(0.04), LSVD_METHOD_ELBOW_RESTRICTED, qdot);
    CHECK(rc == 0 && residual(&pks, q, xdot, qdot) < TOL, "restricted outside");

    /* wrist bent past 90 degrees (c5 < 0, outside the region): exact; J = J_w at h = 0 rows */
    set_q(q, 0.3, 0.7, -1.2, 0.4, 2.2, -0.5);
    rc = lsvd_solve(&pks, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot);
    CHECK(rc == 0 && residual(&pks, q, xdot, qdot) < TOL, "wrist beyond 90 deg");
    {
        lsvd_frames fr;
        real_t J[36];
        real_t Jw[36];
        int i;
        lsvd_frames_eval(&pks, q, &fr);
        lsvd_jacobian(&pks, &fr, J);
        lsvd_wrist_jacobian(&pks, &fr, Jw);
        for (i = 18; i < 36; ++i) {
            CHECK(J[i] == Jw[i], "angular rows of J and J_w agree at %d", i);
        }
        CHECK(Jw[3] == LSVD_R(0.0) && Jw[17] == LSVD_R(0.0), "J_w wrist linear block is zero");
    }

    /* the paper's start: shoulder and wrist singular */
    set_q(q, 0.0, 120.0 * PI / 180.0, -60.0 * PI / 180.0, 0.0, 0.0, 0.0);
    rc = lsvd_solve(&pks, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot);
    CHECK(rc == (LSVD_REGION_SHOULDER | LSVD_REGION_WRIST), "paper start regions %d", rc);
    CHECK(all_finite(qdot, 1e3), "paper start finite");

    /* elbow near 0 and near pi, wrist near pi */
    set_q(q, 0.1, 0.5, 0.05, 0.2, PI - 0.05, 0.1);
    rc = lsvd_solve(&pks, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot);
    CHECK(rc == (LSVD_REGION_ELBOW | LSVD_REGION_WRIST), "elbow0 wristpi %d", rc);
    CHECK(all_finite(qdot, 1e4), "elbow0 finite");
    rc = lsvd_solve(&pks, q, xdot, LSVD_R(0.04), LSVD_METHOD_ELBOW_RESTRICTED, qdot);
    CHECK(rc == LSVD_ERR_ELBOW_RESTRICTED && qdot[0] == LSVD_R(0.0), "restricted refuses %d", rc);
    set_q(q, 0.1, 0.5, PI - 0.05, 0.2, 0.7, 0.1);
    rc = lsvd_solve(&pks, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot);
    /* folded with l2 = l3bar: the wrist centre is near the shoulder axis too */
    CHECK(rc == (LSVD_REGION_ELBOW | LSVD_REGION_SHOULDER), "elbow pi %d", rc);
    CHECK(all_finite(qdot, 1e4), "elbow pi finite");

    /* just outside the elbow band (acos(1 - eps) = 0.284 rad): eq. (14), exact */
    set_q(q, 0.1, 0.5, -0.3, 0.2, 0.7, 0.1);
    lsvd_solve(&pks, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot);
    CHECK(residual(&pks, q, xdot, qdot) < TOL, "outside near elbow: exact");

    /* SCARA: outside, elbow near 0 and near pi, wrist */
    set_q(q, 0.3, 1.0, -0.1, 0.4, 1.0, 0.2);
    rc = lsvd_solve(&scara, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot);
    CHECK(rc == 0 && residual(&scara, q, xdot, qdot) < TOL, "scara exact rc=%d res=%g", rc,
          residual(&scara, q, xdot, qdot));
    set_q(q, 0.3, 0.02, -0.1, 0.4, 0.01, 0.2);
    rc = lsvd_solve(&scara, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot);
    CHECK(rc == (LSVD_REGION_ELBOW | LSVD_REGION_WRIST) && all_finite(qdot, 1e4), "scara e+w %d",
          rc);
    set_q(q, 0.3, PI - 0.02, -0.1, 0.4, 1.0, 0.2);
    rc = lsvd_solve(&scara, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot);
    CHECK(rc == LSVD_REGION_ELBOW && all_finite(qdot, 1e4), "scara elbow pi %d", rc);

    /* SCARA with the quill along -z (lift_sign -1): exact */
    {
        lsvd_robot down = scara;
        down.axis[2][2] = LSVD_R(-1.0);
        CHECK(lsvd_robot_finish(&down) == LSVD_OK && down.lift_sign == -1, "quill down");
        set_q(q, 0.3, 1.0, 0.1, 0.4, 1.0, 0.2);
        rc = lsvd_solve(&down, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot);
        CHECK(rc == 0 && residual(&down, q, xdot, qdot) < TOL, "quill down exact");
    }
    /* PKS with joint 3 antiparallel to joint 2 (fore_sign -1): exact in and near the elbow */
    {
        lsvd_robot flip = pks;
        flip.axis[2][0] = LSVD_R(-1.0);
        CHECK(lsvd_robot_finish(&flip) == LSVD_OK && flip.fore_sign == -1, "flipped elbow");
        set_q(q, 0.3, 0.7, 1.2, 0.4, 1.1, -0.5);
        rc = lsvd_solve(&flip, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot);
        CHECK(rc == 0 && residual(&flip, q, xdot, qdot) < TOL, "flipped exact %g",
              residual(&flip, q, xdot, qdot));
        set_q(q, 0.3, 0.7, 0.05, 0.4, 1.1, -0.5);
        rc = lsvd_solve(&flip, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot);
        CHECK(rc == LSVD_REGION_ELBOW && all_finite(qdot, 1e4), "flipped elbow region");
    }
    /* a lateral offset (PUMA-like): move the forearm sideways */
    {
        lsvd_robot side = pks;
        int i;
        for (i = 2; i < 6; ++i) {
            side.point[i][0] = LSVD_R(0.15);
        }
        side.tool_position[0] = LSVD_R(0.15);
        CHECK(lsvd_robot_finish(&side) == LSVD_OK && side.has_lateral_offset, "lateral offset");
        set_q(q, 0.3, 0.7, -1.2, 0.4, 1.1, -0.5);
        rc = lsvd_solve(&side, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot);
        CHECK(rc == 0 && residual(&side, q, xdot, qdot) < TOL, "lateral exact %g",
              residual(&side, q, xdot, qdot));
    }
}

static void test_arguments(void)
{
    lsvd_robot r;
    lsvd_params p;
    lsvd_factors f;
    real_t qdot[6];
    const real_t xdot[6] = {LSVD_R(1.0), LSVD_R(0.0), LSVD_R(0.0),
                            LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
    const real_t q[6] = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0),
                         LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
    memset(&f, 0, sizeof f);
    CHECK(lsvd_params_init(&p, LSVD_R(0.0)) == LSVD_ERR_ARGUMENT, "eps 0");
    CHECK(lsvd_params_init(NULL, LSVD_R(0.04)) == LSVD_ERR_ARGUMENT, "params NULL");
    CHECK(lsvd_params_init(&p, (real_t)NAN) == LSVD_ERR_ARGUMENT, "eps NaN");
    CHECK(lsvd_params_init(&p, LSVD_R(0.04)) == 0, "params ok");
    CHECK(lsvd_inverse(&r, NULL, LSVD_METHOD_LSVD, &f, xdot, qdot) == LSVD_ERR_ARGUMENT, "NULL p");
    CHECK(lsvd_inverse(&r, &p, LSVD_METHOD_LSVD, NULL, xdot, qdot) == LSVD_ERR_ARGUMENT, "NULL f");
    CHECK(lsvd_inverse(&r, &p, LSVD_METHOD_LSVD, &f, NULL, qdot) == LSVD_ERR_ARGUMENT, "NULL x");
    CHECK(lsvd_inverse(&r, &p, LSVD_METHOD_LSVD, &f, xdot, NULL) == LSVD_ERR_ARGUMENT, "NULL qdot");
    CHECK(lsvd_inverse(NULL, &p, LSVD_METHOD_LSVD, &f, xdot, qdot) == LSVD_ERR_ARGUMENT,
          "NULL robot");
    CHECK(lsvd_solve(NULL, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qdot) == LSVD_ERR_ARGUMENT,
          "solve NULL robot");
    CHECK(lsvd_robot_preset(&r, "irb2000") == 0, "preset");
    CHECK(lsvd_solve(&r, q, xdot, LSVD_R(-1.0), LSVD_METHOD_LSVD, qdot) == LSVD_ERR_ARGUMENT,
          "solve bad eps");
    CHECK(lsvd_dlsi_solve(NULL, q, xdot, LSVD_R(0.04), qdot) == LSVD_ERR_ARGUMENT, "dlsi NULL");
    CHECK(lsvd_pinv_solve(NULL, q, xdot, qdot) == LSVD_ERR_ARGUMENT, "pinv NULL");
    CHECK(lsvd_dlsi_inverse(NULL, LSVD_R(0.04), xdot, qdot) == LSVD_ERR_ARGUMENT, "dlsi J");
    CHECK(lsvd_pinv_inverse(NULL, xdot, qdot) == LSVD_ERR_ARGUMENT, "pinv J");
    CHECK(lsvd_dlsi_solve(&r, q, xdot, LSVD_R(0.0), qdot) == LSVD_ERR_ARGUMENT, "dlsi eps");
    /* the codec is integration API: a void function given NULL does nothing */
    lsvd_target_assembler_init(NULL);
    CHECK(lsvd_target_assembler_feed(NULL, LSVD_MSG_TARGET1, xdot, NULL) == LSVD_ERR_ARGUMENT,
          "assembler NULL");
}

/* Reference solvers: exact where J is regular, bounded where it is singular. */
static void test_reference(void)
{
    lsvd_robot r;
    real_t q[6];
    real_t qdot[6];
    real_t qlsvd[6];
    const real_t xdot[6] = {LSVD_R(0.05), LSVD_R(0.2),  LSVD_R(0.2),
                            LSVD_R(0.1),  LSVD_R(-0.3), LSVD_R(0.2)};
    int i;
    lsvd_robot_preset(&r, "irb2000");
    set_q(q, 0.3, 0.7, -1.2, 0.4, 1.1, -0.5);
    CHECK(lsvd_dlsi_solve(&r, q, xdot, LSVD_R(0.04), qdot) == 0, "dlsi converged");
    CHECK(residual(&r, q, xdot, qdot) < TOL, "dlsi exact outside");
    CHECK(lsvd_pinv_solve(&r, q, xdot, qdot) == 0, "pinv converged");
    CHECK(residual(&r, q, xdot, qdot) < TOL, "pinv exact outside");
    lsvd_solve(&r, q, xdot, LSVD_R(0.04), LSVD_METHOD_LSVD, qlsvd);
    for (i = 0; i < 6; ++i) {
        CHECK(fabs((double)(qlsvd[i] - qdot[i])) < 1e3 * TOL, "lsvd = pinv outside, joint %d", i);
    }
    set_q(q, 0.0, 120.0 * PI / 180.0, -60.0 * PI / 180.0, 0.0, 0.0, 0.0);
    lsvd_dlsi_solve(&r, q, xdot, LSVD_R(0.04), qdot);
    CHECK(all_finite(qdot, 1e3), "dlsi singular finite");
    lsvd_pinv_solve(&r, q, xdot, qdot);
    CHECK(all_finite(qdot, 1e6), "pinv singular finite");
    /* a zero matrix: nothing to rotate, everything below the cut-off */
    {
        real_t Z[36];
        memset(Z, 0, sizeof Z);
        CHECK(lsvd_pinv_inverse(Z, xdot, qdot) == 0 && qdot[0] == LSVD_R(0.0), "pinv of zero");
        CHECK(lsvd_dlsi_inverse(Z, LSVD_R(0.04), xdot, qdot) == 0 && qdot[0] == LSVD_R(0.0),
              "dlsi of zero");
    }
    /* a NaN entry rotates in every sweep: the sweep bound is reached, a positive flag above the
     * region bits, and the inverses pass it on as a success */
    {
        real_t A[36];
        real_t W[36];
        real_t V[36];
        real_t sigma[6];
        for (i = 0; i < 36; ++i) {
            A[i] = i % 7 == 0 ? LSVD_R(1.0) : LSVD_R(0.0);
        }
        A[1] = (real_t)NAN;
        CHECK(lsvd_svd6(A, W, V, sigma) == LSVD_NOT_CONVERGED, "svd6 at its sweep bound");
        CHECK(LSVD_NOT_CONVERGED > 0 &&
                  (LSVD_NOT_CONVERGED &
                   (LSVD_REGION_SHOULDER | LSVD_REGION_ELBOW | LSVD_REGION_WRIST)) == 0,
              "not converged: a positive bit apart from the regions");
        CHECK(lsvd_pinv_inverse(A, xdot, qdot) == LSVD_NOT_CONVERGED, "pinv passes it on");
        CHECK(lsvd_dlsi_inverse(A, LSVD_R(0.04), xdot, qdot) == LSVD_NOT_CONVERGED,
              "dlsi passes it on");
    }
}

/* Each structure check refuses what it should, with its own code. */
static void test_robot_checks(void)
{
    lsvd_robot base;
    lsvd_robot r;
    const char *name;
    int i;
    real_t home[LSVD_JOINTS];
    int k;
    for (i = 0; (name = lsvd_robot_preset_name(i)) != NULL; ++i) {
        CHECK(lsvd_robot_preset(&r, name) == LSVD_OK, "preset %s", name);
        CHECK(lsvd_robot_preset_home(name, home) == LSVD_OK, "home of %s", name);
        for (k = 0; k < LSVD_JOINTS; ++k) {
            /* the home pose is inside the preset's limits */
            const real_t q = (r.prismatic >> k) & 1u ? home[k] : home[k] * LSVD_R(0.0174532925);
            CHECK(q >= r.q_min[k] && q <= r.q_max[k], "home of %s, joint %d", name, k + 1);
        }
    }
    CHECK(lsvd_robot_preset_home("irb2000", home) == LSVD_OK && home[1] == LSVD_R(120.0) &&
              home[2] == LSVD_R(-60.0),
          "the skeleton starts at the paper's q0");
    CHECK(lsvd_robot_preset_home("nope", home) == LSVD_ERR_ARGUMENT, "home: unknown preset");
    CHECK(lsvd_robot_preset_home("irb2000", NULL) == LSVD_ERR_ARGUMENT, "home: NULL");
    CHECK(lsvd_robot_preset_name(-1) == NULL, "preset index -1");
    CHECK(lsvd_robot_preset(&r, "nope") == LSVD_ERR_ARGUMENT, "unknown preset");
    CHECK(lsvd_robot_preset(NULL, "irb2000") == LSVD_ERR_ARGUMENT, "NULL preset");
    CHECK(lsvd_robot_finish(NULL) == LSVD_ERR_ARGUMENT, "finish NULL");
    CHECK(lsvd_robot_pks(&r, LSVD_R(0.5), LSVD_R(-1.0), LSVD_R(1.0), LSVD_R(0.1)) ==
              LSVD_ERR_ARGUMENT,
          "negative length");
    CHECK(lsvd_robot_scara(&r, LSVD_R(0.5), LSVD_R(0.3), LSVD_R(0.0), LSVD_R(0.1)) ==
              LSVD_ERR_ARGUMENT,
          "zero scara link");
    lsvd_robot_preset(&base, "irb2000");

    r = base;
    r.structure = (lsvd_structure)7;
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_ARGUMENT, "bad structure");
    r = base;
    r.axis[1][0] = LSVD_R(2.0);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_AXIS, "non-unit axis");
    r = base;
    r.point[3][0] = (real_t)NAN;
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_ARGUMENT, "NaN point");
    r = base;
    r.tool_position[1] = (real_t)INFINITY;
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_ARGUMENT, "Inf tool");
    r = base;
    r.q_min[2] = LSVD_R(1.0);
    r.q_max[2] = LSVD_R(0.0);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_LIMITS, "min > max");
    r = base;
    r.qdot_max[0] = LSVD_R(0.0);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_LIMITS, "zero speed");
    r = base;
    r.axis[0][0] = LSVD_R(1.0);
    r.axis[0][2] = LSVD_R(0.0);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_BASE_AXIS, "base axis");
    r = base;
    r.axis[1][0] = LSVD_R(0.0);
    r.axis[1][2] = LSVD_R(1.0);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_SHOULDER, "shoulder");
    r = base;
    r.axis[2][0] = LSVD_R(0.0);
    r.axis[2][1] = LSVD_R(1.0);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_ELBOW_PARALLEL, "elbow parallel");
    r = base;
    r.point[4][2] = r.point[4][2] + LSVD_R(0.1);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_WRIST_POINT, "wrist 4/5 miss");
    r = base;
    r.point[5][0] = r.point[5][0] + LSVD_R(0.1);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_WRIST_POINT, "wrist 6 miss");
    r = base;
    r.axis[4][0] = LSVD_R(0.0);
    r.axis[4][1] = LSVD_R(1.0);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_WRIST_ORTHO, "wrist ortho");
    r = base;
    r.prismatic = 0x08u;
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_PRISMATIC, "prismatic wrist");
    r = base;
    r.prismatic = 0x02u;
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_PRISMATIC, "prismatic pks arm");
    r = base;
    r.point[2][1] = r.point[1][1];
    r.point[2][2] = r.point[1][2];
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_LINK_LENGTH, "zero upper arm");

    lsvd_robot_preset(&base, "scara");
    r = base;
    r.prismatic = 0x00u;
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_PRISMATIC, "scara without prismatic");
    r = base;
    r.axis[1][2] = LSVD_R(-1.0);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_SCARA_AXES, "scara joint 2 down");
    r = base;
    r.axis[2][2] = LSVD_R(0.0);
    r.axis[2][0] = LSVD_R(1.0);
    CHECK(lsvd_robot_finish(&r) == LSVD_ERR_SCARA_AXES, "scara quill sideways");
    /* DH: NULL table, non-finite entries and transforms, and a base that keeps z vertical */
    {
        lsvd_dh_joint dh[6];
        real_t T[16];
        memset(dh, 0, sizeof dh);
        CHECK(lsvd_robot_from_dh(&r, NULL, NULL, NULL) == LSVD_ERR_ARGUMENT, "NULL dh");
        dh[3].d = (real_t)NAN;
        CHECK(lsvd_robot_from_dh(&r, dh, NULL, NULL) == LSVD_ERR_ARGUMENT, "NaN dh");
        memset(T, 0, sizeof T);
        T[0] = T[5] = T[10] = T[15] = LSVD_R(1.0);
        T[3] = (real_t)INFINITY;
        CHECK(lsvd_robot_from_dh(&r, dh, T, NULL) == LSVD_ERR_ARGUMENT, "Inf base");
        CHECK(lsvd_robot_from_dh(&r, dh, NULL, T) == LSVD_ERR_ARGUMENT, "Inf tool");
        CHECK(lsvd_robot_preset(&r, "puma560") == LSVD_OK && r.has_lateral_offset,
              "puma560 lateral");
        CHECK(lsvd_robot_preset(&r, "kr5") == LSVD_OK && !r.has_lateral_offset, "kr5");
    }
}

/* next_path_point() on no controller, then on a bound one; init refusals. */
static void test_controller(void)
{
    static lsvd_controller ctrl;
    lsvd_controller_config cfg;
    vect6 cur = {LSVD_R(0.0), LSVD_R(2.0943951), LSVD_R(-1.0471976),
                 LSVD_R(0.0), LSVD_R(0.0),       LSVD_R(0.0)};
    vect6 next;
    vect6 force = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
    int i;
    int ok = 1;
    lsvd_controller_bind(NULL);
    CHECK(next_path_point(cur, next, force) == LSVD_CTRL_ERR_NOT_CONFIGURED, "unbound");
    CHECK(memcmp(cur, next, sizeof cur) == 0, "unbound holds");
    CHECK(lsvd_controller_step(NULL, NULL, next, force) == LSVD_CTRL_ERR_NOT_CONFIGURED &&
              next[0] == LSVD_R(0.0),
          "unbound, no angles");
    CHECK(lsvd_controller_step(NULL, cur, NULL, force) == LSVD_CTRL_ERR_INVALID_INPUT, "no out");
    CHECK(lsvd_controller_config_init(&cfg, "nope") != 0, "unknown preset");
    CHECK(lsvd_controller_config_init(NULL, "irb2000") != 0, "NULL config");
    CHECK(lsvd_controller_config_init(&cfg, "zebra0") == 0 &&
              fabs((double)cfg.step_max - 0.0174533) < 1e-6 &&
              fabs((double)cfg.path.omega - PI / 5.0) < 1e-6,
          "zebra0: 1 degree per step, the Zebra-0 path");
    CHECK(lsvd_controller_config_init(&cfg, "irb2000") == 0, "config");
    cfg.gain = LSVD_R(-1.0);
    CHECK(lsvd_controller_init(&ctrl, &cfg) == LSVD_ERR_SETTING_LOW, "bad gain");
    cfg.gain = LSVD_R(20.0);
    cfg.eps = LSVD_R(0.0);
    CHECK(lsvd_controller_init(&ctrl, &cfg) == LSVD_ERR_SETTING_LOW, "bad eps");
    cfg.eps = LSVD_R(0.04);
    cfg.method = (lsvd_ctrl_method)9;
    CHECK(lsvd_controller_init(&ctrl, &cfg) == LSVD_ERR_SETTING_HIGH, "bad method");
    cfg.method = LSVD_CTRL_LSVD;
    CHECK(lsvd_controller_init(&ctrl, &cfg) == 0, "init");
    lsvd_controller_bind(&ctrl);
    CHECK(lsvd_controller_bound() == &ctrl, "bound");
    for (i = 0; i < 140; ++i) {
        ok = ok && next_path_point(cur, next, force) == LSVD_CTRL_OK;
        memcpy(cur, next, sizeof cur);
    }
    CHECK(ok, "140 steps succeed");
    CHECK(ctrl.status.cycle == 140u && ctrl.status.pos_err < LSVD_R(0.02), "tracks: %g",
          (double)ctrl.status.pos_err);
    CHECK(lsvd_controller_set_target(NULL, NULL) == LSVD_CTRL_ERR_NOT_CONFIGURED, "ctrl NULL");
    CHECK(lsvd_controller_set_target(&ctrl, NULL) == LSVD_CTRL_ERR_INVALID_INPUT, "target NULL");
    /* a refused configuration leaves the running controller as it was */
    cfg.eps = LSVD_R(0.0);
    CHECK(lsvd_controller_init(&ctrl, &cfg) == LSVD_ERR_SETTING_LOW && ctrl.initialised &&
              ctrl.status.cycle == 140u && next_path_point(cur, next, force) == LSVD_CTRL_OK,
          "a refused eps keeps the controller running");
    cfg.eps = LSVD_R(0.04);
    cfg.target_timeout_cycles = 0u;
    CHECK(lsvd_controller_init(&ctrl, &cfg) == LSVD_ERR_SETTING_LOW && ctrl.status.cycle == 141u,
          "a zero target timeout is refused");
    cfg.target_timeout_cycles = 3u;
    {
        /* the one validation: each side of a range, a pair out of order, the envelope */
        lsvd_controller_config env = cfg;
        lsvd_controller_config c = cfg;
        lsvd_setting_range range;
        CHECK(lsvd_controller_config_check(&c, NULL, &range) == LSVD_OK, "defaults pass");
        c.gain = LSVD_R(1e30);
        CHECK(lsvd_controller_config_check(&c, NULL, &range) == LSVD_ERR_SETTING_HIGH &&
                  strcmp(range.name, "gain") == 0 && range.high == LSVD_R(1e4) &&
                  range.value == LSVD_R(1e30) && range.low_open,
              "gain 1e30: above (0, 1e4]");
        c = cfg;
        c.eps = LSVD_R(3.4e38);
        CHECK(lsvd_controller_config_check(&c, NULL, NULL) == LSVD_ERR_SETTING_HIGH, "eps 3.4e38");
        c = cfg;
        c.robot.qdot_max[0] = LSVD_R(-1.0);
        CHECK(lsvd_controller_config_check(&c, NULL, &range) == LSVD_ERR_SETTING_LOW &&
                  strcmp(range.name, "robot.qdot_max") == 0 && range.joint == 0,
              "a negative joint speed limit");
        c.robot.qdot_max[0] = LSVD_R(1e-30);
        CHECK(lsvd_controller_config_check(&c, NULL, NULL) == LSVD_ERR_SETTING_LOW,
              "a joint speed limit that freezes the arm");
        c = cfg;
        c.tool_accel_max = LSVD_R(1e-30);
        CHECK(lsvd_controller_config_check(&c, NULL, NULL) == LSVD_ERR_SETTING_LOW,
              "a tool acceleration limit that freezes the arm");
        c = cfg;
        c.servo_hard_stop = LSVD_R(10.0);
        CHECK(lsvd_controller_config_check(&c, NULL, &range) == LSVD_ERR_SETTING_ORDER,
              "servo hard stop below its lower threshold");
        {
            /* the second order: its order 1 or 2, its default gains' double pole, and with
             * order 2 the discrete error dynamics stable (kd dt < 2, kp dt^2 < 4 - 2 kd dt) */
            const double dt = 1.0 / (double)cfg.rate_hz;
            const double z = exp(-(double)cfg.gain * dt);
            c = cfg;
            CHECK(c.clik_order == 1u && fabs((double)c.kd * dt - (1.0 - z * z)) < 1e-5 &&
                      fabs((double)c.kp * dt * dt - (1.0 - z) * (1.0 - z)) < 1e-6,
                  "the default gains: the double pole at exp(-K dt)");
            c.clik_order = 0u;
            CHECK(lsvd_controller_config_check(&c, NULL, &range) == LSVD_ERR_SETTING_LOW &&
                      strcmp(range.name, "clik_order") == 0,
                  "CLIK order 0");
            c.clik_order = 3u;
            CHECK(lsvd_controller_config_check(&c, NULL, NULL) == LSVD_ERR_SETTING_HIGH,
                  "CLIK order 3");
            c.clik_order = 2u;
            CHECK(lsvd_controller_config_check(&c, NULL, NULL) == LSVD_OK, "CLIK order 2");
            c.kd = LSVD_R(2.0) * cfg.rate_hz;
            CHECK(lsvd_controller_config_check(&c, NULL, &range) == LSVD_ERR_SETTING_HIGH &&
                      strcmp(range.name, "kd") == 0,
                  "K_D dt = 2: unstable");
            c.kd = cfg.kd;
            c.kp = LSVD_R(4.0) * cfg.rate_hz * cfg.rate_hz;
            CHECK(lsvd_controller_config_check(&c, NULL, &range) == LSVD_ERR_SETTING_HIGH &&
                      strcmp(range.name, "kp") == 0 && range.high < c.kp,
                  "K_P dt^2 = 4: unstable");
            c.clik_order = 1u;
            CHECK(lsvd_controller_config_check(&c, NULL, NULL) == LSVD_OK,
                  "the first order does not read the second's gains");
        }
        c = cfg;
        c.target_timeout_cycles = 1000000u;
        CHECK(lsvd_controller_config_check(&c, NULL, &range) == LSVD_ERR_SETTING_HIGH &&
                  range.high == LSVD_R(14.0),
              "a timeout of 1e6 cycles: above 0.1 s");
        /* against an envelope: tighter passes, looser or off is refused */
        c = cfg;
        c.tool_speed_max = LSVD_R(0.5);
        c.robot.qdot_max[2] = LSVD_R(1.0);
        CHECK(lsvd_controller_config_check(&c, &env, NULL) == LSVD_OK, "tightened");
        c.tool_speed_max = LSVD_R(1.5);
        CHECK(lsvd_controller_config_check(&c, &env, &range) == LSVD_ERR_SETTING_HIGH &&
                  range.high == env.tool_speed_max,
              "a looser tool speed");
        c.tool_speed_max = LSVD_R(0.0);
        CHECK(lsvd_controller_config_check(&c, &env, &range) == LSVD_ERR_SETTING_LOW &&
                  range.low == LSVD_R(1e-3),
              "a limit turned off");
        CHECK(lsvd_controller_config_check(&c, NULL, NULL) == LSVD_OK,
              "off is allowed without an envelope");
        c = cfg;
        c.robot.qddot_max[5] = env.robot.qddot_max[5] * LSVD_R(2.0);
        CHECK(lsvd_controller_config_check(&c, &env, NULL) == LSVD_ERR_SETTING_HIGH,
              "a looser joint acceleration");
        c = cfg;
        c.target_timeout_cycles = 5u;
        CHECK(lsvd_controller_config_check(&c, &env, NULL) == LSVD_ERR_SETTING_HIGH,
              "a longer timeout than the envelope's");
        c.step_max = LSVD_R(0.01);
        c.target_timeout_cycles = 2u;
        CHECK(lsvd_controller_config_check(&c, &env, NULL) == LSVD_OK,
              "a step limit where the envelope has none; a shorter timeout");
        env.tool_speed_max = LSVD_R(20.0);
        c.tool_speed_max = LSVD_R(15.0);
        CHECK(lsvd_controller_config_check(&c, &env, &range) == LSVD_ERR_SETTING_HIGH &&
                  range.high == LSVD_R(10.0),
              "an envelope above the range: the range's end binds");
        c.tool_speed_max = LSVD_R(1.0);
        env.target_timeout_cycles = 20u;
        c.target_timeout_cycles = 14u;
        CHECK(lsvd_controller_config_check(&c, &env, NULL) == LSVD_OK,
              "an envelope's timeout above 0.1 s still stops at 0.1 s");
        c.target_timeout_cycles = 15u;
        CHECK(lsvd_controller_config_check(&c, &env, NULL) == LSVD_ERR_SETTING_HIGH, "15 > 14");
        c.rate_hz = LSVD_R(5.0);
        c.target_timeout_cycles = 1u;
        CHECK(lsvd_controller_config_check(&c, NULL, NULL) == LSVD_OK, "at 5 Hz one cycle");
        c.target_timeout_cycles = 2u;
        CHECK(lsvd_controller_config_check(&c, NULL, &range) == LSVD_ERR_SETTING_HIGH &&
                  range.high == LSVD_R(1.0),
              "at 5 Hz not two");
        c.rate_hz = (real_t)INFINITY;
        CHECK(lsvd_controller_config_check(&c, &env, NULL) == LSVD_ERR_ARGUMENT, "not finite");
        CHECK(lsvd_controller_config_check(NULL, &env, NULL) == LSVD_ERR_ARGUMENT, "NULL");
    }
    /* one code space: every code from the most negative error to the last fault has a text of
     * its own, but for -17, which no code takes (the sweep bound is the positive
     * LSVD_NOT_CONVERGED), and nothing outside it is named */
    CHECK(strcmp(lsvd_error_text(-17), "unknown code") == 0, "-17 is no code");
    for (i = LSVD_ERR_LAST; i < (int)LSVD_CTRL_FAULT_COUNT; ++i) {
        int j;
        if (i == -17) {
            continue;
        }
        CHECK(strcmp(lsvd_error_text(i), "unknown code") != 0, "text of code %d", i);
        for (j = LSVD_ERR_LAST; j < i; ++j) {
            CHECK(j == -17 || strcmp(lsvd_error_text(i), lsvd_error_text(j)) != 0, "codes %d, %d",
                  i, j);
        }
    }
    CHECK(strcmp(lsvd_error_text(LSVD_ERR_LAST - 1), "unknown code") == 0, "below the last");
    CHECK(strcmp(lsvd_error_text((int)LSVD_CTRL_FAULT_COUNT), "unknown code") == 0, "above");
    lsvd_controller_bind(NULL);
}

/* Every method of the controller (the local inverse and its elbow-restricted variant, DLSI,
 * pinv, WDLS, Servo) on the paper's path from a pose outside every region; the generic
 * kinematics' step against the structured one's; the steps that stop early. */
#if defined(LSVD_REAL_DOUBLE)
#define GENERIC_APART 1e-12 /* rad, after 280 samples of each (measured 9e-16; float 4e-7) */
#else
#define GENERIC_APART 1e-5
#endif

static void test_controller_methods(void)
{
    static lsvd_controller ctrl;
    static lsvd_controller generic;
    lsvd_controller_config cfg;
    const vect6 start = {LSVD_R(0.3), LSVD_R(1.9), LSVD_R(-1.2),
                         LSVD_R(0.2), LSVD_R(0.8), LSVD_R(0.1)};
    vect6 force = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
    vect6 q;
    vect6 qg;
    vect6 next;
    vect6 next_g;
    double apart = 0.0;
    int ok = 1;
    int m;
    int k;
    /* every method, and last WDLS with KDL's schedule (wdls_eps > 0) */
    for (m = 0; m <= (int)LSVD_CTRL_METHOD_COUNT; ++m) {
        double speed = 0.0;
        ok = 1;
        CHECK(lsvd_controller_config_init(&cfg, "irb2000") == 0, "config");
        cfg.method = m < (int)LSVD_CTRL_METHOD_COUNT ? (lsvd_ctrl_method)m : LSVD_CTRL_WDLS;
        cfg.wdls_eps = m < (int)LSVD_CTRL_METHOD_COUNT ? LSVD_R(0.0) : LSVD_R(0.04);
        CHECK(lsvd_controller_init(&ctrl, &cfg) == 0, "init method %d", m);
        memcpy(q, start, sizeof q);
        for (k = 0; k < 280; ++k) {
            const real_t *tw = ctrl.status.twist;
            ok = ok && lsvd_controller_step(&ctrl, q, next, force) == LSVD_CTRL_OK;
            speed = fmax(speed, sqrt((double)(tw[0] * tw[0] + tw[1] * tw[1] + tw[2] * tw[2])));
            memcpy(q, next, sizeof q);
        }
        CHECK(ok && ctrl.status.pos_err < LSVD_R(0.001) && ctrl.status.regions == 0 &&
                  speed <= (double)cfg.tool_speed_max,
              "method %d follows the path: error %g m, speed %g m/s", m,
              (double)ctrl.status.pos_err, speed);
    }

    /* the generic kinematics command what the structured ones do, to rounding */
    CHECK(lsvd_controller_config_init(&cfg, "irb2000") == 0, "config");
    CHECK(lsvd_controller_init(&ctrl, &cfg) == 0, "structured");
    cfg.generic_kinematics = true;
    CHECK(lsvd_controller_init(&generic, &cfg) == 0, "generic");
    memcpy(q, start, sizeof q);
    memcpy(qg, start, sizeof qg);
    ok = 1;
    for (k = 0; k < 280; ++k) {
        int j;
        ok = ok && lsvd_controller_step(&ctrl, q, next, force) == LSVD_CTRL_OK &&
             lsvd_controller_step(&generic, qg, next_g, force) == LSVD_CTRL_OK;
        for (j = 0; j < 6; ++j) {
            apart = fmax(apart, fabs((double)(next[j] - next_g[j])));
        }
        memcpy(q, next, sizeof q);
        memcpy(qg, next_g, sizeof qg);
    }
    CHECK(ok && apart < GENERIC_APART, "the generic kinematics' commands %g rad apart", apart);

    /* a step without current_force holds */
    memcpy(q, start, sizeof q);
    CHECK(lsvd_controller_step(&ctrl, q, next, NULL) == LSVD_CTRL_ERR_INVALID_INPUT &&
              memcmp(q, next, sizeof q) == 0,
          "no force: hold");

    /* a streamed target set before any sample measured the tool is checked at its first use:
     * 10 cm from the tool is refused then, and the robot holds until a new one */
    {
        lsvd_pose pose;
        lsvd_target t;
        int r;
        CHECK(lsvd_controller_config_init(&cfg, "irb2000") == 0, "config");
        cfg.source = LSVD_TARGET_STREAM;
        CHECK(lsvd_controller_init(&ctrl, &cfg) == 0, "stream");
        lsvd_pose_eval(&cfg.robot, start, cfg.eps, &pose);
        memset(&t, 0, sizeof t);
        for (r = 0; r < 3; ++r) {
            t.position[r] = pose.o6[r];
            memcpy(t.rotation[r], pose.tool[r], sizeof t.rotation[r]);
        }
        t.position[0] = t.position[0] + LSVD_R(0.1);
        CHECK(lsvd_controller_set_target(&ctrl, &t) == LSVD_CTRL_OK, "unchecked before a sample");
        CHECK(lsvd_controller_step(&ctrl, q, next, force) == LSVD_CTRL_ERR_TARGET_JUMP &&
                  memcmp(q, next, sizeof q) == 0,
              "refused at its first use");
        CHECK(lsvd_controller_step(&ctrl, q, next, force) == LSVD_CTRL_ERR_TARGET_TIMEOUT,
              "and dropped");
        /* a reading within the tolerance below a limit is at the limit */
        cfg.limit_tolerance = LSVD_R(0.01);
        CHECK(lsvd_controller_init(&ctrl, &cfg) == 0, "tolerance");
        q[2] = cfg.robot.q_min[2] - LSVD_R(0.005);
        CHECK(lsvd_controller_step(&ctrl, q, next, force) == LSVD_CTRL_ERR_TARGET_TIMEOUT &&
                  next[2] == cfg.robot.q_min[2],
              "clamped to the lower limit");
    }
}

/* The path's time is counted within its period (controller.h): the count is n mod the period
 * exactly, for a whole period, a fractional one and one just below a power of two (where a sum
 * past the period would round); what a controller commands does not depend on how many samples
 * it has run; and the periods it refuses, which leave a running controller as it was. */
/* A controller's path period in samples: one more than the count it wraps from (exact) */
static real_t period_of(const lsvd_controller *ctrl)
{
    return ctrl->path_wrap + LSVD_R(1.0);
}

static void test_path_period(void)
{
    static lsvd_controller fresh;
    static lsvd_controller old;
    static lsvd_controller before;
    lsvd_controller_config cfg;
    const double rate = 140.0;
    /* periods of 560 samples (the paper's path), 879.6 (omega 1 rad/s), and about 2048 - 2e-4 */
    const double omegas[3] = {PI / 2.0, 1.0, 2.0 * PI * rate / 2047.9998};
    const vect6 home = {LSVD_R(0.0), LSVD_R(2.0943951), LSVD_R(-1.0471976),
                        LSVD_R(0.0), LSVD_R(0.0),       LSVD_R(0.0)};
    vect6 q[2];
    vect6 next[2];
    vect6 force = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
    int same = 1;
    int i;
    int w;
    for (w = 0; w < 3; ++w) {
        int exact = 1;
        double period;
        CHECK(lsvd_controller_config_init(&cfg, "irb2000") == 0, "config");
        cfg.path.omega = (real_t)omegas[w];
        CHECK(lsvd_controller_init(&fresh, &cfg) == 0, "omega %g", omegas[w]);
        period = (double)period_of(&fresh);
        memcpy(q[0], home, sizeof q[0]);
        for (i = 0; i < (int)(5.0 * period) + 7; ++i) {
            const double want = fmod((double)i, period); /* the count before step i */
            exact = exact && (double)fresh.path_sample == want;
            (void)lsvd_controller_step(&fresh, q[0], next[0], force);
            memcpy(q[0], next[0], sizeof q[0]);
        }
        CHECK(exact && fresh.path_sample < period_of(&fresh),
              "the count is n mod %.9g exactly, over five periods", period);
    }
    CHECK(fabs((double)period_of(&fresh) - 2047.9998) < 1e-3 && period_of(&fresh) < LSVD_R(2048.0),
          "the third period is just below 2048: %.9g", (double)period_of(&fresh));

    /* the paper's path from the paper's pose, twice: once fresh, once as if 2^26 samples (133
     * hours) had gone by, where (cycle - 1) dt is a float a quarter of a second apart from its
     * neighbours; both command the same, sample for sample */
    CHECK(lsvd_controller_config_init(&cfg, "irb2000") == 0, "config");
    CHECK(lsvd_controller_init(&fresh, &cfg) == 0 && lsvd_controller_init(&old, &cfg) == 0,
          "two controllers");
    old.status.cycle = (1u << 26) - 1u;
    memcpy(q[0], home, sizeof q[0]);
    memcpy(q[1], home, sizeof q[1]);
    for (i = 0; i < 3 * 560 + 7; ++i) {
        const int rc_fresh = lsvd_controller_step(&fresh, q[0], next[0], force);
        const int rc_old = lsvd_controller_step(&old, q[1], next[1], force);
        same = same && rc_fresh == LSVD_CTRL_OK && rc_old == LSVD_CTRL_OK &&
               memcmp(next[0], next[1], sizeof next[0]) == 0;
        memcpy(q[0], next[0], sizeof q[0]);
        memcpy(q[1], next[1], sizeof q[1]);
    }
    CHECK(same, "the same commands after 2^26 samples");
    CHECK(period_of(&fresh) == LSVD_R(560.0) && fresh.path_sample == LSVD_R(7.0),
          "the path's count wraps at its period: %g of %g", (double)fresh.path_sample,
          (double)period_of(&fresh));
    CHECK(fresh.status.pos_err < LSVD_R(0.02), "and tracks: %g", (double)fresh.status.pos_err);

    /* a period of fewer than two samples, or of more than LSVD_PATH_PERIOD_MAX, is refused and
     * leaves the running controller as it was; a stream has no path to bound */
    memcpy(&before, &fresh, sizeof before);
    cfg.path.omega = (real_t)(PI * rate * 1.01);
    CHECK(lsvd_controller_init(&fresh, &cfg) == LSVD_ERR_ARGUMENT &&
              memcmp(&before, &fresh, sizeof before) == 0,
          "omega above half the sampling rate refused, the controller untouched");
    cfg.path.omega = (real_t)(2.0 * PI * rate / (double)LSVD_PATH_PERIOD_MAX * 0.99);
    CHECK(lsvd_controller_init(&fresh, &cfg) == LSVD_ERR_ARGUMENT &&
              memcmp(&before, &fresh, sizeof before) == 0,
          "a period above LSVD_PATH_PERIOD_MAX refused, the controller untouched");
    CHECK(lsvd_controller_step(&fresh, q[0], next[0], force) == LSVD_CTRL_OK, "it runs on");
    cfg.path.omega = (real_t)(PI * rate * 0.99);
    CHECK(lsvd_controller_init(&old, &cfg) == 0, "just below half the sampling rate");
    cfg.path.omega = (real_t)(2.0 * PI * rate / (double)LSVD_PATH_PERIOD_MAX * 1.01);
    CHECK(lsvd_controller_init(&old, &cfg) == 0, "just below LSVD_PATH_PERIOD_MAX");
    cfg.source = LSVD_TARGET_STREAM;
    cfg.path.omega = (real_t)(PI * rate * 4.0);
    CHECK(lsvd_controller_init(&old, &cfg) == 0, "a stream ignores the path");
}

/* The target checks and the Cartesian limits of a streaming controller (controller.h). */
static void test_stream_limits(void)
{
    static lsvd_controller ctrl;
    lsvd_controller_config cfg;
    lsvd_target t;
    /* a regular pose of the irb2000, outside every region */
    vect6 q = {LSVD_R(0.3), LSVD_R(1.0), LSVD_R(-1.2), LSVD_R(0.3), LSVD_R(0.8), LSVD_R(0.2)};
    vect6 next;
    vect6 force = {LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0), LSVD_R(0.0)};
    real_t v2 = LSVD_R(0.0);
    int i;
    int r;
    CHECK(lsvd_controller_config_init(&cfg, "irb2000") == 0, "config");
    CHECK(fabs((double)cfg.tool_accel_max - 10.0) < 1e-6 && cfg.tool_speed_max == LSVD_R(1.0),
          "defaults: 1 m/s, a_max = K v_max / 2");
    cfg.source = LSVD_TARGET_STREAM;
    cfg.tool_speed_max = LSVD_R(-1.0);
    CHECK(lsvd_controller_init(&ctrl, &cfg) == LSVD_ERR_SETTING_LOW, "negative limit");
    cfg.tool_speed_max = LSVD_R(0.2);
    cfg.tool_accel_max = LSVD_R(2.0);
    CHECK(lsvd_controller_init(&ctrl, &cfg) == 0, "init");
    lsvd_controller_missed(NULL, 3u);
    lsvd_controller_missed(&ctrl, 0u);
    /* a target before any sample: checked at its first use; 0.2 m away, it is dropped there */
    CHECK(lsvd_controller_step(&ctrl, q, next, force) == LSVD_CTRL_ERR_TARGET_TIMEOUT, "no target");
    memset(&t, 0, sizeof t);
    for (r = 0; r < 3; ++r) {
        t.position[r] = ctrl.status.position[r];
        t.rotation[r][0] = ctrl.tool_rotation[r][0];
        t.rotation[r][1] = ctrl.tool_rotation[r][1];
        t.rotation[r][2] = ctrl.tool_rotation[r][2];
    }
    t.velocity[0] = LSVD_R(0.3);
    CHECK(lsvd_controller_set_target(&ctrl, &t) == LSVD_CTRL_ERR_TARGET_FEEDFORWARD, "ff");
    t.velocity[0] = LSVD_R(0.0);
    t.velocity[4] = LSVD_R(3.5);
    CHECK(lsvd_controller_set_target(&ctrl, &t) == LSVD_CTRL_ERR_TARGET_FEEDFORWARD, "ff w");
    t.velocity[4] = LSVD_R(0.0);
    t.rotation[0][0] = t.rotation[0][0] * LSVD_R(1.1);
    CHECK(lsvd_controller_set_target(&ctrl, &t) == LSVD_CTRL_ERR_INVALID_TARGET, "not a rotation");
    t.rotation[0][0] = ctrl.tool_rotation[0][0];
    for (r = 0; r < 3; ++r) { /* a mirror image: orthonormal columns, det -1 */
        t.rotation[r][2] = -ctrl.tool_rotation[r][2];
    }
    cfg.target_turn_max = ctrl.config.target_turn_max;
    ctrl.config.target_turn_max = LSVD_R(0.0); /* not caught by the turn check either */
    CHECK(lsvd_controller_set_target(&ctrl, &t) == LSVD_CTRL_ERR_INVALID_TARGET, "a reflection");
    ctrl.config.target_turn_max = cfg.target_turn_max;
    for (r = 0; r < 3; ++r) {
        t.rotation[r][2] = ctrl.tool_rotation[r][2];
    }
    for (r = 0; r < 3; ++r) { /* a half turn about z: orthonormal, 180 degrees from the tool */
        t.rotation[r][0] = -ctrl.tool_rotation[r][0];
        t.rotation[r][1] = -ctrl.tool_rotation[r][1];
    }
    CHECK(lsvd_controller_set_target(&ctrl, &t) == LSVD_CTRL_ERR_TARGET_TURN, "turn");
    for (r = 0; r < 3; ++r) {
        t.rotation[r][0] = ctrl.tool_rotation[r][0];
        t.rotation[r][1] = ctrl.tool_rotation[r][1];
    }
    t.position[1] = t.position[1] + LSVD_R(0.06);
    CHECK(lsvd_controller_set_target(&ctrl, &t) == LSVD_CTRL_ERR_TARGET_JUMP, "jump");
    t.position[1] = t.position[1] - LSVD_R(0.02); /* 4 cm: accepted */
    CHECK(lsvd_controller_set_target(&ctrl, &t) == 0, "accepted");
    /* from rest: the command ramps up at a_max, never above v_max */
    for (i = 0; i < 40; ++i) {
        const real_t *tw = ctrl.status.twist;
        (void)lsvd_controller_set_target(&ctrl, &t);
        CHECK(lsvd_controller_step(&ctrl, q, next, force) == LSVD_CTRL_OK, "step %d", i);
        v2 = tw[0] * tw[0] + tw[1] * tw[1] + tw[2] * tw[2];
        if (i == 0) {
            CHECK(fabs(sqrt((double)v2) - 2.0 / 140.0) < 1e-4, "first step a_max dt: %g",
                  sqrt((double)v2));
        }
        CHECK(v2 <= LSVD_R(0.2) * LSVD_R(0.2) * LSVD_R(1.0001), "within v_max: %g",
              sqrt((double)v2));
        memcpy(q, next, sizeof q);
    }
    CHECK(ctrl.status.limited & LSVD_LIMIT_TOOL, "the tool limits shaped the command");
    /* a gap: the command restarts from zero */
    lsvd_controller_missed(&ctrl, 2u);
    (void)lsvd_controller_set_target(&ctrl, &t);
    CHECK(lsvd_controller_step(&ctrl, q, next, force) == LSVD_CTRL_OK, "after the gap");
    CHECK((double)ctrl.status.twist[1] < 2.0 / 140.0 * 1.001, "ramps again from zero");
    /* the clamped inverse at the shoulder and wrist singularity: J qdot still within v_max */
    {
        vect6 sing = {LSVD_R(0.0), LSVD_R(2.0943951), LSVD_R(-1.0471976),
                      LSVD_R(0.0), LSVD_R(0.0),       LSVD_R(0.0)};
        cfg.tool_accel_max = LSVD_R(0.0);
        cfg.tool_speed_max = LSVD_R(0.05);
        CHECK(lsvd_controller_init(&ctrl, &cfg) == 0, "init 2");
        (void)lsvd_controller_step(&ctrl, sing, next, force);
        for (r = 0; r < 3; ++r) {
            t.position[r] = ctrl.status.position[r];
            memcpy(t.rotation[r], ctrl.tool_rotation[r], sizeof t.rotation[r]);
        }
        t.position[0] = t.position[0] + LSVD_R(0.04); /* along z1: the shoulder's lost direction */
        CHECK(lsvd_controller_set_target(&ctrl, &t) == 0, "singular target");
        CHECK(lsvd_controller_step(&ctrl, sing, next, force) == LSVD_CTRL_OK, "singular step");
        v2 = ctrl.status.twist[0] * ctrl.status.twist[0] +
             ctrl.status.twist[1] * ctrl.status.twist[1] +
             ctrl.status.twist[2] * ctrl.status.twist[2];
        CHECK(v2 <= LSVD_R(0.05) * LSVD_R(0.05) * LSVD_R(1.0001) &&
                  (ctrl.status.limited & LSVD_LIMIT_TOOL),
              "scaled inside the regions: %g", sqrt((double)v2));
    }
    /* a reading within the tolerance outside a limit is at the limit */
    cfg.limit_tolerance = LSVD_R(0.01);
    CHECK(lsvd_controller_init(&ctrl, &cfg) == 0, "init 3");
    q[2] = cfg.robot.q_max[2] + LSVD_R(0.005);
    CHECK(lsvd_controller_step(&ctrl, q, next, force) == LSVD_CTRL_ERR_TARGET_TIMEOUT &&
              next[2] == cfg.robot.q_max[2],
          "clamped to the limit");
    q[2] = cfg.robot.q_max[2] + LSVD_R(0.02);
    CHECK(lsvd_controller_step(&ctrl, q, next, force) == LSVD_CTRL_ERR_JOINT_LIMIT, "beyond");
}

/* The comparison methods: fixed-lambda DLS and the Servo-style scaling (reference.h, servo.h). */
static void test_comparison_methods(void)
{
    lsvd_robot r;
    real_t q[6];
    real_t qdot[6];
    real_t qpinv[6];
    real_t J[36];
    lsvd_frames fr;
    real_t scale = LSVD_R(-1.0);
    const real_t xdot[6] = {LSVD_R(0.05), LSVD_R(0.2),  LSVD_R(0.2),
                            LSVD_R(0.1),  LSVD_R(-0.3), LSVD_R(0.2)};
    real_t back[6];
    const real_t sigma_ramp[6] = {LSVD_R(1.0), LSVD_R(6.0), LSVD_R(2.0),
                                  LSVD_R(3.0), LSVD_R(4.0), LSVD_R(5.0)};
    const real_t sigma_zero[6] = {LSVD_R(1.0), LSVD_R(0.0), LSVD_R(2.0),
                                  LSVD_R(3.0), LSVD_R(4.0), LSVD_R(5.0)};
    double norm_x = 0.0;
    double norm_q = 0.0;
    real_t kappa;
    int i;
    lsvd_robot_preset(&r, "irb2000");
    for (i = 0; i < 6; ++i) {
        back[i] = -xdot[i];
        norm_x += (double)(xdot[i] * xdot[i]);
    }
    set_q(q, 0.3, 0.7, -1.2, 0.4, 1.1, -0.5);
    CHECK(lsvd_wdls_solve(&r, q, xdot, LSVD_R(1e-4), qdot) == 0 &&
              residual(&r, q, xdot, qdot) < 1e3 * TOL,
          "wdls with a tiny lambda: exact outside the regions");
    CHECK(lsvd_wdls_solve(NULL, q, xdot, LSVD_R(0.04), qdot) == LSVD_ERR_ARGUMENT, "wdls NULL");
    CHECK(lsvd_wdls_inverse(NULL, LSVD_R(0.04), xdot, qdot) == LSVD_ERR_ARGUMENT, "wdls J");
    CHECK(lsvd_wdls_solve(&r, q, xdot, LSVD_R(0.0), qdot) == LSVD_ERR_ARGUMENT, "wdls lambda 0");
    CHECK(lsvd_wdls_solve(&r, q, xdot, (real_t)INFINITY, qdot) == LSVD_ERR_ARGUMENT,
          "wdls lambda inf");
    CHECK(lsvd_pinv_svd(NULL, NULL, NULL, xdot, qdot) == LSVD_ERR_ARGUMENT, "pinv_svd NULL");
    /* at the paper's singular start: sigma / (sigma^2 + lambda^2) <= 1 / (2 lambda) */
    set_q(q, 0.0, 120.0 * PI / 180.0, -60.0 * PI / 180.0, 0.0, 0.0, 0.0);
    lsvd_wdls_solve(&r, q, xdot, LSVD_R(0.04), qdot);
    for (i = 0; i < 6; ++i) {
        norm_q += (double)(qdot[i] * qdot[i]);
    }
    CHECK(sqrt(norm_q) <= sqrt(norm_x) / (2.0 * 0.04) * 1.001, "wdls bounded by |x| / 2 lambda");
    CHECK(lsvd_servo_solve(&r, q, xdot, LSVD_SERVO_LOWER, LSVD_SERVO_HARD_STOP, LSVD_SERVO_LEAVING,
                           qdot, &scale) == 0 &&
              scale == LSVD_R(0.0) && qdot[0] == LSVD_R(0.0),
          "servo at an exact singularity: halted, whichever the direction");
    /* a regular pose: with thresholds around its condition number the two directions of a
     * command are scaled on ramps of different lengths */
    set_q(q, 0.3, 0.7, -1.2, 0.4, 1.1, -0.5);
    lsvd_frames_eval(&r, q, &fr);
    lsvd_jacobian(&r, &fr, J);
    {
        real_t W[36];
        real_t V[36];
        real_t sigma[6];
        real_t s1 = LSVD_R(-1.0);
        real_t s2 = LSVD_R(-1.0);
        const real_t two = LSVD_R(2.0);
        lsvd_svd6(J, W, V, sigma);
        kappa = lsvd_condition_number(sigma);
        CHECK(lsvd_servo_inverse(&r, q, J, xdot, kappa + LSVD_R(1.0), kappa + two, two, qdot,
                                 &s1) == 0 &&
                  s1 == LSVD_R(1.0),
              "servo below the lower threshold: unscaled");
        lsvd_pinv_inverse(J, xdot, qpinv);
        for (i = 0; i < 6; ++i) {
            CHECK(qdot[i] == qpinv[i], "servo unscaled = pinv, joint %d", i);
        }
        /* lower kappa/2, hard stop 2 kappa: towards 1 - (1/2)/(3/2) = 2/3, away (a ramp twice as
         * long, to 7/2 kappa) 1 - (1/2)/3 = 5/6 */
        lsvd_servo_inverse(&r, q, J, xdot, LSVD_R(0.5) * kappa, two * kappa, two, qdot, &s1);
        lsvd_servo_inverse(&r, q, J, back, LSVD_R(0.5) * kappa, two * kappa, two, qdot, &s2);
        CHECK(fabs((double)(s1 + s2) - 1.5) < 1e-4 && fabs((double)(s1 * s2) - 5.0 / 9.0) < 1e-4,
              "servo: 2/3 towards the singularity, 5/6 away: %g %g", (double)s1, (double)s2);
        lsvd_servo_inverse(&r, q, J, xdot, LSVD_R(0.25) * kappa, LSVD_R(0.5) * kappa, two, qdot,
                           &s1);
        lsvd_servo_inverse(&r, q, J, back, LSVD_R(0.25) * kappa, LSVD_R(0.5) * kappa, two, qdot,
                           &s2);
        CHECK(s1 == LSVD_R(0.0) && s2 == LSVD_R(0.0), "servo: halted above the hard stop");
    }
    CHECK(lsvd_servo_inverse(&r, q, J, xdot, LSVD_R(30.0), LSVD_R(17.0), LSVD_R(2.0), qdot,
                             &scale) == LSVD_ERR_ARGUMENT,
          "servo: hard stop below the lower threshold");
    CHECK(lsvd_servo_inverse(&r, q, J, xdot, LSVD_R(17.0), LSVD_R(30.0), LSVD_R(0.5), qdot,
                             &scale) == LSVD_ERR_ARGUMENT,
          "servo: a leaving ramp shorter than the approaching one");
    CHECK(lsvd_servo_inverse(NULL, q, J, xdot, LSVD_R(17.0), LSVD_R(30.0), LSVD_R(2.0), qdot,
                             &scale) == LSVD_ERR_ARGUMENT,
          "servo NULL");
    CHECK(lsvd_servo_solve(NULL, q, xdot, LSVD_R(17.0), LSVD_R(30.0), LSVD_R(2.0), qdot, &scale) ==
              LSVD_ERR_ARGUMENT,
          "servo_solve NULL");
    CHECK(lsvd_condition_number(sigma_ramp) == LSVD_R(6.0), "condition number");
    CHECK(lsvd_condition_number(sigma_zero) >= LSVD_R(1e30), "condition number of a zero sigma");
}

/* y = U diag(d) V^T x for the test's U and V (below), written out: the expected rates of an
 * inverse whose singular values become d, from the factors J was built from. */
static void householder(const double a[6], const double x[6], double y[6])
{
    double aa = 0.0;
    double ax = 0.0;
    int i;
    for (i = 0; i < 6; ++i) {
        aa += a[i] * a[i];
        ax += a[i] * x[i];
    }
    for (i = 0; i < 6; ++i) {
        y[i] = x[i] - 2.0 * ax / aa * a[i];
    }
}

/* Singular-value filtering and KDL's WDLS schedule against their formulas on a Jacobian built
 * from known factors, J = U diag(sigma) V^T with U, V Householder reflections (independent of
 * the Jacobi SVD): the expected rates are V diag(f(sigma)) U^T xdot. Two singular values below
 * eps tell the two apart: filtering damps the smallest only, KDL's both (with the damping of
 * the smallest); above eps both are the exact inverse. */
static void test_filtering(void)
{
    const double a_u[6] = {1.0, -2.0, 0.5, 3.0, -1.0, 0.25};
    const double a_v[6] = {-0.5, 1.0, 2.0, -1.5, 0.75, 1.0};
    const double sig[2][6] = {{1.2, 0.02, 0.9, 0.01, 0.5, 0.3}, {1.2, 0.2, 0.9, 0.1, 0.5, 0.3}};
    const double eps = 0.04;
    const double lam = 0.05;
    const real_t xdot[6] = {LSVD_R(0.05), LSVD_R(0.2),  LSVD_R(0.2),
                            LSVD_R(0.1),  LSVD_R(-0.3), LSVD_R(0.2)};
    double x[6];
    int c;
    int i;
    int j;
    for (i = 0; i < 6; ++i) {
        x[i] = (double)xdot[i];
    }
    for (c = 0; c < 2; ++c) {
        real_t J[36];
        real_t got_svf[6];
        real_t got_kdl[6];
        double ut_x[6];
        double y_svf[6];
        double y_kdl[6];
        double want_svf[6];
        double want_kdl[6];
        double smin = sig[c][0];
        double worst = 0.0;
        double scale = 0.0;
        /* column j of J: U (sigma_j V^T e_j), U and V symmetric */
        for (j = 0; j < 6; ++j) {
            double e[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
            double v_row[6];
            double col[6];
            e[j] = 1.0;
            householder(a_v, e, v_row); /* V^T e_j = V e_j: row j of V */
            for (i = 0; i < 6; ++i) {
                v_row[i] *= sig[c][i];
            }
            householder(a_u, v_row, col);
            for (i = 0; i < 6; ++i) {
                J[6 * i + j] = (real_t)col[i];
            }
        }
        for (i = 0; i < 6; ++i) {
            smin = sig[c][i] < smin ? sig[c][i] : smin;
        }
        householder(a_u, x, ut_x);
        for (i = 0; i < 6; ++i) {
            const double s = sig[c][i];
            const double l2 = smin < eps ? (1.0 - (smin / eps) * (smin / eps)) * lam * lam : 0.0;
            y_svf[i] = ut_x[i] * (s == smin ? s / (s * s + l2) : 1.0 / s);
            y_kdl[i] = ut_x[i] * (s < eps ? s / (s * s + l2) : 1.0 / s);
        }
        householder(a_v, y_svf, want_svf);
        householder(a_v, y_kdl, want_kdl);
        CHECK(lsvd_svf_inverse(J, (real_t)eps, (real_t)lam, xdot, got_svf) == 0 &&
                  lsvd_wdls_kdl_inverse(J, (real_t)lam, (real_t)eps, xdot, got_kdl) == 0,
              "filtering converged, case %d", c);
        for (i = 0; i < 6; ++i) {
            worst = fmax(worst, fabs((double)got_svf[i] - want_svf[i]));
            worst = fmax(worst, fabs((double)got_kdl[i] - want_kdl[i]));
            scale = fmax(scale, fmax(fabs(want_svf[i]), fabs(want_kdl[i])));
        }
        CHECK(worst <= TOL * scale, "svf and kdl wdls = their formulas, case %d: %g of %g", c,
              worst, scale);
        if (c == 0) {
            double apart = 0.0;
            for (i = 0; i < 6; ++i) {
                apart = fmax(apart, fabs(want_svf[i] - want_kdl[i]));
            }
            CHECK(apart > 1.0, "two singular values below eps: svf and kdl differ (%g)", apart);
        }
    }
    {
        lsvd_robot r;
        real_t q[6];
        real_t qdot[6];
        lsvd_robot_preset(&r, "irb2000");
        set_q(q, 0.3, 0.7, -1.2, 0.4, 1.1, -0.5);
        CHECK(lsvd_svf_solve(&r, q, xdot, LSVD_R(0.04), LSVD_R(0.04), qdot) == 0 &&
                  residual(&r, q, xdot, qdot) < TOL,
              "svf exact outside");
        CHECK(lsvd_wdls_kdl_solve(&r, q, xdot, LSVD_R(0.04), LSVD_R(0.04), qdot) == 0 &&
                  residual(&r, q, xdot, qdot) < TOL,
              "kdl wdls exact outside");
        CHECK(lsvd_svf_solve(NULL, q, xdot, LSVD_R(0.04), LSVD_R(0.04), qdot) == LSVD_ERR_ARGUMENT,
              "svf NULL");
        CHECK(lsvd_svf_inverse(NULL, LSVD_R(0.04), LSVD_R(0.04), xdot, qdot) == LSVD_ERR_ARGUMENT,
              "svf J");
        CHECK(lsvd_svf_solve(&r, q, xdot, LSVD_R(0.0), LSVD_R(0.04), qdot) == LSVD_ERR_ARGUMENT,
              "svf eps 0");
        CHECK(lsvd_svf_solve(&r, q, xdot, LSVD_R(0.04), (real_t)INFINITY, qdot) ==
                  LSVD_ERR_ARGUMENT,
              "svf lambda_max inf");
        CHECK(lsvd_wdls_kdl_solve(NULL, q, xdot, LSVD_R(0.04), LSVD_R(0.04), qdot) ==
                  LSVD_ERR_ARGUMENT,
              "kdl wdls NULL");
        CHECK(lsvd_wdls_kdl_inverse(NULL, LSVD_R(0.04), LSVD_R(0.04), xdot, qdot) ==
                  LSVD_ERR_ARGUMENT,
              "kdl wdls J");
        CHECK(lsvd_wdls_kdl_solve(&r, q, xdot, LSVD_R(0.0), LSVD_R(0.04), qdot) ==
                  LSVD_ERR_ARGUMENT,
              "kdl wdls lambda 0");
        CHECK(lsvd_wdls_kdl_solve(&r, q, xdot, LSVD_R(0.04), (real_t)NAN, qdot) ==
                  LSVD_ERR_ARGUMENT,
              "kdl wdls eps NaN");
        /* the paper's start, exactly singular (one singular value 0): both stay finite */
        set_q(q, 0.0, 120.0 * PI / 180.0, -60.0 * PI / 180.0, 0.0, 0.0, 0.0);
        lsvd_svf_solve(&r, q, xdot, LSVD_R(0.04), LSVD_R(0.04), qdot);
        CHECK(all_finite(qdot, 1e7), "svf singular finite");
        lsvd_wdls_kdl_solve(&r, q, xdot, LSVD_R(0.04), LSVD_R(0.04), qdot);
        CHECK(all_finite(qdot, 1e3), "kdl wdls singular finite");
    }
    {
        real_t Z[36];
        real_t qdot[6];
        memset(Z, 0, sizeof Z);
        CHECK(lsvd_svf_inverse(Z, LSVD_R(0.04), LSVD_R(0.04), xdot, qdot) == 0 &&
                  qdot[0] == LSVD_R(0.0),
              "svf of zero");
        CHECK(lsvd_wdls_kdl_inverse(Z, LSVD_R(0.04), LSVD_R(0.04), xdot, qdot) == 0 &&
                  qdot[0] == LSVD_R(0.0),
              "kdl wdls of zero");
    }
}

/* A small deterministic generator for the hostile streams below. */
static real_t uniform(uint32_t *state)
{
    *state = *state * 1664525u + 1013904223u;
    return (real_t)((double)(*state >> 8) / 16777216.0);
}

/* Random targets 4 cm from the measured tool every cycle, from the preset's home pose (singular
 * for the skeletons), with tight tool limits: every joint's rate changes by at most
 * qddot_max dt per sample and that change by at most qdddot_max dt^2, whatever the method,
 * except in a sample where the tool's speed limits came first (LSVD_LIMIT_TOOL_FIRST, counted
 * in *tool_first) and the samples after it that start outside the limits (their changes come
 * back at the jerk limit); accel_scale multiplies the joint acceleration and jerk limits. Returns the
 * worst ratio of either to its limit. */
static double hostile_stream(const char *preset, lsvd_ctrl_method method, real_t accel_scale,
                             uint32_t seed, uint8_t *limited_seen, int *tool_first)
{
    lsvd_controller_config cfg;
    lsvd_controller ctrl;
    lsvd_target t;
    real_t home[6];
    vect6 q;
    vect6 next;
    const vect6 force = {0};
    real_t prev[6] = {0};
    double prev_change[6] = {0};
    double worst = 0.0;
    bool after_first = false;
    int n;
    int i;
    (void)lsvd_controller_config_init(&cfg, preset);
    (void)lsvd_robot_preset_home(preset, home);
    cfg.source = LSVD_TARGET_STREAM;
    cfg.method = method;
    cfg.tool_speed_max = LSVD_R(0.5);
    cfg.tool_angular_speed_max = LSVD_R(2.0);
    for (i = 0; i < 6; ++i) {
        cfg.robot.qddot_max[i] = (real_t)fmin(1e5, (double)(cfg.robot.qddot_max[i] * accel_scale));
        cfg.robot.qdddot_max[i] =
            (real_t)fmin(1e7, (double)(cfg.robot.qdddot_max[i] * accel_scale));
        q[i] = ((cfg.robot.prismatic >> i) & 1u) != 0u ? home[i]
                                                       : home[i] * LSVD_R(0.017453292519943295);
    }
    if (lsvd_controller_init(&ctrl, &cfg) != 0) {
        return 1e9;
    }
    (void)lsvd_controller_step(&ctrl, q, next, force); /* measures the tool: a timeout */
    for (n = 0; n < 300; ++n) {
        real_t d[3];
        real_t norm;
        int k;
        for (k = 0; k < 3; ++k) {
            d[k] = uniform(&seed) - LSVD_R(0.5);
        }
        norm = lsvd_sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) + LSVD_R(1e-6);
        memset(&t, 0, sizeof t);
        for (k = 0; k < 3; ++k) {
            t.position[k] = ctrl.status.position[k] + LSVD_R(0.04) * d[k] / norm;
        }
        memcpy(t.rotation, ctrl.tool_rotation, sizeof t.rotation);
        (void)lsvd_controller_set_target(&ctrl, &t);
        (void)lsvd_controller_step(&ctrl, q, next, force);
        *limited_seen = (uint8_t)(*limited_seen | ctrl.status.limited);
        *tool_first += (ctrl.status.limited & LSVD_LIMIT_TOOL_FIRST) != 0u;
        /* measured unless the tool speed came first in this sample, or the sample starts
         * outside the limits (after one that did: its change comes back at the jerk limit) */
        {
            bool measured = (ctrl.status.limited & LSVD_LIMIT_TOOL_FIRST) == 0u && !after_first;
            after_first = false;
            for (i = 0; i < 6; ++i) {
                const double change = (double)(ctrl.status.qdot[i] - prev[i]);
                const double rate = (double)(cfg.robot.qddot_max[i] / cfg.rate_hz);
                const double accel = fabs(change) / rate;
                const double jerk = fabs(change - prev_change[i]) /
                                    (double)(cfg.robot.qdddot_max[i] / cfg.rate_hz / cfg.rate_hz);
                if (measured) {
                    worst = accel > worst ? accel : worst;
                    worst = jerk > worst ? jerk : worst;
                }
                after_first = after_first || accel > 1.0001 ||
                              (ctrl.status.limited & LSVD_LIMIT_TOOL_FIRST) != 0u;
                prev_change[i] = change;
                prev[i] = ctrl.status.qdot[i];
                q[i] = next[i];
            }
        }
    }
    return worst;
}

static void test_joint_accel_and_stops(void)
{
    static const char *const presets[] = {"irb2000", "scara", "puma560", "irb140"};
    lsvd_controller_config cfg;
    lsvd_controller ctrl;
    lsvd_target t;
    vect6 q = {LSVD_R(0.17), LSVD_R(1.75), LSVD_R(-1.05), LSVD_R(0.17), LSVD_R(0.7), 0};
    vect6 next;
    const vect6 force = {0};
    real_t prev[6];
    uint8_t seen = 0u;
    int tool_first = 0;
    double worst = 0.0;
    double worst_stop = 0.0;
    double tool_accel = 0.0;
    bool ok = true;
    int p;
    int m;
    int n;
    int i;
    for (p = 0; p < 4; ++p) {
        for (m = 0; m < LSVD_CTRL_METHOD_COUNT; ++m) {
            const double w = hostile_stream(presets[p], (lsvd_ctrl_method)m, LSVD_R(1.0),
                                            7u + (uint32_t)m, &seen, &tool_first);
            worst = w > worst ? w : worst;
        }
        /* fast joints: the Cartesian limits alone bind, as without joint limits */
        CHECK(hostile_stream(presets[p], LSVD_CTRL_LSVD, LSVD_R(1e3), 99u, &seen, &tool_first) <
                  1e9,
              "%s with fast joints runs", presets[p]);
    }
    printf("hostile streams: %d of %d samples with the tool speed first\n", tool_first,
           4 * (LSVD_CTRL_METHOD_COUNT + 1) * 300);
    CHECK(worst <= 1.0001, "joint accelerations and jerks within their limits in every method: %g",
          worst);
    CHECK(tool_first < 4 * (LSVD_CTRL_METHOD_COUNT + 1) * 300 / 100,
          "the tool speed limits come first in under 1%% of the samples: %d", tool_first);
    CHECK((seen & LSVD_LIMIT_ACCEL) != 0u && (seen & LSVD_LIMIT_TOOL) != 0u,
          "the joint and tool limits both bound some steps");
    CHECK(lsvd_controller_at_rest(NULL), "NULL is at rest");
    lsvd_controller_stop(NULL);
    /* a controlled stop: moving at the tool's speed limit, then the target times out */
    (void)lsvd_controller_config_init(&cfg, "irb2000");
    cfg.source = LSVD_TARGET_STREAM;
    cfg.target_timeout_cycles = 1u;
    CHECK(lsvd_controller_init(&ctrl, &cfg) == 0 && lsvd_controller_at_rest(&ctrl), "at rest");
    (void)lsvd_controller_step(&ctrl, q, next, force);
    for (n = 0; n < 60; ++n) {
        memset(&t, 0, sizeof t);
        memcpy(t.position, ctrl.status.position, sizeof t.position);
        t.position[1] = t.position[1] + LSVD_R(0.03);
        memcpy(t.rotation, ctrl.tool_rotation, sizeof t.rotation);
        ok = ok && lsvd_controller_set_target(&ctrl, &t) == 0 &&
             lsvd_controller_step(&ctrl, q, next, force) == LSVD_CTRL_OK;
        memcpy(q, next, sizeof q);
    }
    CHECK(ok && !lsvd_controller_at_rest(&ctrl), "moving");
    memcpy(prev, ctrl.status.qdot, sizeof prev);
    {
        real_t prev_change[6];
        real_t prev_twist[6];
        for (i = 0; i < 6; ++i) {
            prev_change[i] = ctrl.step_change[i] / ctrl.dt;
        }
        memcpy(prev_twist, ctrl.status.twist, sizeof prev_twist);
        lsvd_controller_stop(&ctrl);
        for (n = 0; n < 100 && !lsvd_controller_at_rest(&ctrl); ++n) {
            real_t dv[3];
            ok = ok && lsvd_controller_step(&ctrl, q, next, force) == LSVD_CTRL_ERR_TARGET_TIMEOUT;
            for (i = 0; i < 6; ++i) {
                const real_t change = ctrl.status.qdot[i] - prev[i];
                const double accel =
                    (double)(lsvd_fabs(change) / (cfg.robot.qddot_max[i] / cfg.rate_hz));
                const double jerk = (double)(lsvd_fabs(change - prev_change[i]) /
                                             (cfg.robot.qdddot_max[i] / cfg.rate_hz / cfg.rate_hz));
                worst_stop = accel > worst_stop ? accel : worst_stop;
                worst_stop = jerk > worst_stop ? jerk : worst_stop;
                ok = ok && ctrl.status.qdot[i] * prev[i] >= LSVD_R(0.0); /* no reversal */
                prev_change[i] = change;
                prev[i] = ctrl.status.qdot[i];
            }
            for (i = 0; i < 3; ++i) {
                dv[i] = ctrl.status.twist[i] - prev_twist[i];
            }
            tool_accel =
                fmax(tool_accel, sqrt((double)(dv[0] * dv[0] + dv[1] * dv[1] + dv[2] * dv[2])) *
                                     (double)cfg.rate_hz / (double)cfg.tool_accel_max);
            memcpy(prev_twist, ctrl.status.twist, sizeof prev_twist);
            memcpy(q, next, sizeof q);
        }
        printf("controlled stop: %d samples, worst joint %g, tool %g of the limits\n", n,
               worst_stop, tool_accel);
    }
    CHECK(ok && lsvd_controller_at_rest(&ctrl) && worst_stop <= 1.0001 && tool_accel <= 1.01,
          "the stop decelerates within the joint and tool limits to rest: %g, %g", worst_stop,
          tool_accel);
    /* the elbow-restricted variant in the elbow region: a solver fault, stopped under control */
    (void)lsvd_controller_config_init(&cfg, "zebra0");
    cfg.method = LSVD_CTRL_LSVD_ELBOW_RESTRICTED;
    cfg.source = LSVD_TARGET_STREAM;
    CHECK(lsvd_controller_init(&ctrl, &cfg) == 0, "elbow-restricted zebra0");
    {
        vect6 elbow = {0, LSVD_R(1.0), LSVD_R(0.01), 0, LSVD_R(0.7), 0};
        (void)lsvd_controller_step(&ctrl, elbow, next, force);
        memset(&t, 0, sizeof t);
        memcpy(t.position, ctrl.status.position, sizeof t.position);
        memcpy(t.rotation, ctrl.tool_rotation, sizeof t.rotation);
        (void)lsvd_controller_set_target(&ctrl, &t);
        CHECK(lsvd_controller_step(&ctrl, elbow, next, force) == LSVD_CTRL_ERR_SOLVER &&
                  memcmp(next, elbow, sizeof next) == 0,
              "a solver fault at rest holds");
    }
}

/* The second-order CLIK (clik_order 2): the paper's path from another pose, every step
 * accepted and tracked; streamed targets' feed-forward acceleration, the backward difference of
 * their velocities over the cycles between them, 0 after a gap, unchanged for a second target
 * in one cycle. */
static int all_finite6(const real_t v[6])
{
    int i;
    for (i = 0; i < 6; ++i) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

static void test_second_order(void)
{
    static lsvd_controller ctrl;
    lsvd_controller_config cfg;
    lsvd_target t;
    vect6 cur = {LSVD_R(0.1), LSVD_R(1.9), LSVD_R(-1.2), LSVD_R(0.2), LSVD_R(0.5), LSVD_R(0.1)};
    vect6 next;
    const vect6 force = {LSVD_R(0.0)};
    int i;
    int ok = 1;
    CHECK(lsvd_controller_config_init(&cfg, "irb2000") == 0, "config");
    cfg.clik_order = 2u;
    CHECK(lsvd_controller_init(&ctrl, &cfg) == 0, "init, second order");
    for (i = 0; i < 560; ++i) {
        ok = ok && lsvd_controller_step(&ctrl, cur, next, force) == LSVD_CTRL_OK;
        memcpy(cur, next, sizeof cur);
    }
    CHECK(ok && ctrl.status.pos_err < LSVD_R(1e-3), "the path tracked: %g",
          (double)ctrl.status.pos_err);
    cfg.source = LSVD_TARGET_STREAM;
    CHECK(lsvd_controller_init(&ctrl, &cfg) == 0, "init, streamed");
    CHECK(lsvd_controller_step(&ctrl, cur, next, force) == LSVD_CTRL_ERR_TARGET_TIMEOUT,
          "no target yet");
    memset(&t, 0, sizeof t);
    memcpy(t.position, ctrl.status.position, sizeof t.position);
    for (i = 0; i < 3; ++i) {
        memcpy(t.rotation[i], ctrl.tool_rotation[i], sizeof t.rotation[i]);
    }
    t.velocity[0] = LSVD_R(0.1);
    CHECK(lsvd_controller_set_target(&ctrl, &t) == 0 && ctrl.target_accel[0] == LSVD_R(0.0),
          "the first target: no acceleration");
    CHECK(lsvd_controller_step(&ctrl, cur, next, force) == LSVD_CTRL_OK, "a step");
    memcpy(cur, next, sizeof cur);
    CHECK(lsvd_controller_step(&ctrl, cur, next, force) == LSVD_CTRL_OK, "a second step");
    memcpy(cur, next, sizeof cur);
    t.velocity[0] = LSVD_R(0.2);
    CHECK(lsvd_controller_set_target(&ctrl, &t) == 0 &&
              fabs((double)ctrl.target_accel[0] - 0.1 * 140.0 / 2.0) < 1e-3,
          "two cycles later: the difference over 2 dt (%g)", (double)ctrl.target_accel[0]);
    t.velocity[0] = LSVD_R(0.3);
    CHECK(lsvd_controller_set_target(&ctrl, &t) == 0 &&
              fabs((double)ctrl.target_accel[0] - 7.0) < 1e-3,
          "a second target in the same cycle: unchanged");
    CHECK(lsvd_controller_step(&ctrl, cur, next, force) == LSVD_CTRL_OK && all_finite6(next),
          "a step with the acceleration");
    lsvd_controller_missed(&ctrl, 1u);
    CHECK(lsvd_controller_set_target(&ctrl, &t) == 0 && ctrl.target_accel[0] == LSVD_R(0.0),
          "after a gap: no acceleration");
}

int main(void)
{
    test_jerk();
    test_second_order();
    test_joint_accel_and_stops();
    test_comparison_methods();
    test_filtering();
    test_controller();
    test_path_period();
    test_controller_methods();
    test_stream_limits();
    test_node();
    test_store();
    test_force();
    test_pose();
    test_ik();
    test_branches();
    test_region_of();
    test_rotation_log();
    test_arguments();
    test_reference();
    test_robot_checks();
    test_mount();
    printf("%d passed, %d failed\n", passed, failed);
    return failed == 0 ? 0 : 1;
}
