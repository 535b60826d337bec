/* test_ik.c: the closed-form inverse kinematics (lsvd/ik.h) against the product of
 * exponentials (lsvd/kinematics.h): every preset and robots built to reach every branch (a
 * reversed elbow, a tilted wrist (a full C), a turned tool off joint 6's axis (a full K), a
 * moved base, the SCARA's quill sliding down, a bent SCARA (the arm turned back), a structure
 * that holds only to the checks' tolerance (Newton's method)); the singular wrist's rule; the
 * error codes. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "lsvd/ik.h"
#include "lsvd/kinematics.h"

#if defined(LSVD_REAL_DOUBLE)
#define IK_TOL    1e-9 /* m and dimensionless, for arms of about a metre */
#define MISSED(n) 0    /* poses whose first solution is not the original */
#else
#define IK_TOL    5e-5        /* float rounding of the closed form and of the chain */
#define MISSED(n) ((n) / 100) /* q4, q6 of a nearly singular wrist round far in float */
#endif
#define PI 3.14159265358979323846

static unsigned long seed = 424242u;

static double uniform(double lo, double hi)
{
    seed = seed * 1103515245u + 12345u;
    return lo + (hi - lo) * (double)((seed >> 8) & 0xFFFFFu) / (double)0xFFFFFu;
}

/* The pose at q by the product of exponentials: row-major rotation, position */
static void pose_at(const lsvd_robot *r, const real_t q[6], real_t R[9], real_t p[3])
{
    lsvd_frames fr;
    int i;
    int j;
    lsvd_frames_eval(r, q, &fr);
    for (i = 0; i < 3; ++i) {
        for (j = 0; j < 3; ++j) {
            R[3 * i + j] = fr.tool[i][j];
        }
        p[i] = fr.o6[i];
    }
}

/* The largest difference of the pose at q from (R, p) */
static double pose_error(const lsvd_robot *r, const real_t q[6], const real_t R[9],
                         const real_t p[3])
{
    real_t Rq[9];
    real_t pq[3];
    double m = 0.0;
    int i;
    pose_at(r, q, Rq, pq);
    for (i = 0; i < 9; ++i) {
        const double d = fabs((double)Rq[i] - (double)R[i]);
        m = d > m ? d : m;
    }
    for (i = 0; i < 3; ++i) {
        const double d = fabs((double)pq[i] - (double)p[i]);
        m = d > m ? d : m;
    }
    return m;
}

/* |a - b| of joint j, up to 2 pi for a revolute joint */
static double joint_gap(const lsvd_robot *r, int j, real_t a, real_t b)
{
    double d = (double)a - (double)b;
    if (((r->prismatic >> j) & 1u) == 0u) {
        d = fmod(fabs(d) + PI, 2.0 * PI) - PI;
    }
    return fabs(d);
}

/* n random configurations within the limits: each one's pose solved near it. Checks every
 * solution's pose and limits, the nearest-first order and, for an exact robot, that every pose
 * is solved; returns the number of poses unsolved or whose original is not the first
 * solution. */
static int solve_random(const lsvd_robot *r, const char *label, int n)
{
    double worst = 0.0;
    int out_of_limits = 0;
    int unordered = 0;
    int missed = 0;
    int failed_calls = 0;
    int t;
    for (t = 0; t < n; ++t) {
        real_t q[6];
        real_t R[9];
        real_t p[3];
        lsvd_ik_solution s[LSVD_IK_MAX_SOLUTIONS];
        int count = -1;
        int i;
        int j;
        double first = 0.0;
        double before = 0.0;
        for (j = 0; j < 6; ++j) {
            q[j] = (real_t)uniform((double)r->q_min[j], (double)r->q_max[j]);
        }
        pose_at(r, q, R, p);
        if (lsvd_ik(r, R, p, q, s, &count) != LSVD_OK || count < 1 ||
            count > LSVD_IK_MAX_SOLUTIONS) {
            ++failed_calls;
            continue;
        }
        for (i = 0; i < count; ++i) {
            double d2 = 0.0;
            const double e = pose_error(r, s[i].q, R, p);
            worst = e > worst ? e : worst;
            for (j = 0; j < 6; ++j) {
                const double d = (double)s[i].q[j] - (double)q[j];
                out_of_limits += s[i].q[j] < r->q_min[j] || s[i].q[j] > r->q_max[j];
                d2 += d * d;
            }
            unordered += d2 < before;
            before = d2;
        }
        for (j = 0; j < 6; ++j) {
            const double g = joint_gap(r, j, s[0].q[j], q[j]);
            first = g > first ? g : first;
        }
        missed += first > 1e3 * IK_TOL;
    }
    CHECK(failed_calls == 0 || !r->structured.exact, "%s: every pose solved (%d not)", label,
          failed_calls);
    CHECK(worst <= IK_TOL, "%s: every solution reaches the pose to %g (%g)", label, IK_TOL, worst);
    CHECK(out_of_limits == 0, "%s: every solution within the limits (%d joints not)", label,
          out_of_limits);
    CHECK(unordered == 0, "%s: nearest q_near first (%d out of order)", label, unordered);
    return missed + failed_calls;
}

static void rotation(double angle, int axis, double R[3][3])
{
    const int a = (axis + 1) % 3;
    const int b = (axis + 2) % 3;
    memset(R, 0, 9 * sizeof R[0][0]);
    R[axis][axis] = 1.0;
    R[a][a] = cos(angle);
    R[a][b] = -sin(angle);
    R[b][a] = sin(angle);
    R[b][b] = cos(angle);
}

/* v = R v about the point c (or the origin for NULL) */
static void rotate_about(real_t v[3], double R[3][3], const real_t *c)
{
    double d[3];
    int i;
    for (i = 0; i < 3; ++i) {
        d[i] = (double)v[i] - (c != NULL ? (double)c[i] : 0.0);
    }
    for (i = 0; i < 3; ++i) {
        v[i] = (real_t)(R[i][0] * d[0] + R[i][1] * d[1] + R[i][2] * d[2] +
                        (c != NULL ? (double)c[i] : 0.0));
    }
}

static void turn_tool(lsvd_robot *r, double R[3][3])
{
    int c;
    for (c = 0; c < 3; ++c) {
        real_t col[3] = {r->tool_rotation[0][c], r->tool_rotation[1][c], r->tool_rotation[2][c]};
        rotate_about(col, R, NULL);
        r->tool_rotation[0][c] = col[0];
        r->tool_rotation[1][c] = col[1];
        r->tool_rotation[2][c] = col[2];
    }
}

/* The robots of the branches, each solved at random poses */
static void test_variants(void)
{
    lsvd_robot r;
    double R[3][3];
    real_t centre[3];
    int i;

    lsvd_robot_preset(&r, "zebra0");
    for (i = 0; i < 3; ++i) {
        r.axis[2][i] = -r.axis[1][i];
    }
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && r.fore_sign < 0, "reversed elbow");
    CHECK(solve_random(&r, "zebra0, joint 3 reversed", 500) <= MISSED(500),
          "reversed elbow: q first");

    lsvd_robot_preset(&r, "irb2000");
    rotation(0.5235987755982988, 0, R);
    memcpy(centre, r.wrist_centre, sizeof centre);
    for (i = 3; i < 6; ++i) {
        rotate_about(r.axis[i], R, NULL);
        rotate_about(r.point[i], R, centre);
    }
    rotate_about(r.tool_position, R, centre);
    turn_tool(&r, R);
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && !r.structured.arm_to_wrist.is_permutation,
          "tilted wrist");
    CHECK(solve_random(&r, "irb2000, wrist tilted", 500) <= MISSED(500), "tilted wrist: q first");

    lsvd_robot_preset(&r, "puma560");
    rotation(0.5235987755982988, 2, R);
    turn_tool(&r, R);
    r.tool_position[1] = r.tool_position[1] + LSVD_R(0.03);
    r.tool_position[2] = r.tool_position[2] + LSVD_R(0.02);
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && !r.structured.wrist_to_tool.is_permutation &&
              r.structured.tool_axis < 0,
          "turned tool off the axis");
    CHECK(solve_random(&r, "puma560, tool turned and offset", 500) <= MISSED(500),
          "turned tool: q first");

    lsvd_robot_preset(&r, "puma560");
    rotation(0.5235987755982988, 2, R);
    for (i = 0; i < 6; ++i) {
        rotate_about(r.axis[i], R, NULL);
        rotate_about(r.point[i], R, NULL);
        r.point[i][0] = r.point[i][0] + LSVD_R(0.2);
        r.point[i][1] = r.point[i][1] - LSVD_R(0.1);
        r.point[i][2] = r.point[i][2] + LSVD_R(0.3);
    }
    rotate_about(r.tool_position, R, NULL);
    r.tool_position[0] = r.tool_position[0] + LSVD_R(0.2);
    r.tool_position[1] = r.tool_position[1] - LSVD_R(0.1);
    r.tool_position[2] = r.tool_position[2] + LSVD_R(0.3);
    turn_tool(&r, R);
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && r.structured.has_lateral, "moved base");
    CHECK(solve_random(&r, "puma560, base moved and turned", 500) <= MISSED(500),
          "moved base: q first");

    lsvd_robot_preset(&r, "scara");
    r.axis[2][2] = -r.axis[2][2];
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && r.lift_sign < 0, "quill down");
    CHECK(solve_random(&r, "scara, quill down", 500) <= MISSED(500), "quill down: q first");
    lsvd_robot_preset(&r, "scara");
    for (i = 2; i < 6; ++i) {
        r.point[i][1] = r.point[i][1] + LSVD_R(0.1);
    }
    r.tool_position[1] = r.tool_position[1] + LSVD_R(0.1);
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && r.structured.turn_back, "bent SCARA");
    CHECK(solve_random(&r, "scara, links bent", 500) <= MISSED(500), "bent SCARA: q first");

    /* within the checks' 1e-4, not exact: Newton's method; the original may be lost within the
     * structure's band of a shoulder or elbow singularity (ik.h) */
    lsvd_robot_preset(&r, "irb2000");
    r.axis[1][2] = LSVD_R(5e-5);
    r.axis[1][0] = (real_t)sqrt(1.0 - 25e-10);
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && !r.structured.exact, "not exact");
    CHECK(solve_random(&r, "irb2000, not exact", 500) <= 5 + MISSED(500),
          "not exact: q first but near a fold");
}

/* The singular wrist keeps q_near's q4 (0 without), one solution per arm; the unreachable, the
 * limits and the bad arguments give their codes and no solution. */
static void test_edges(void)
{
    lsvd_robot r;
    lsvd_ik_solution s[LSVD_IK_MAX_SOLUTIONS];
    real_t q[6] = {LSVD_R(0.4), LSVD_R(1.2), LSVD_R(-1.0), LSVD_R(0.7), LSVD_R(0.0), LSVD_R(0.3)};
    real_t near[6];
    real_t R[9];
    real_t p[3];
    int count = -1;
    int i;
    int singular = 0;
    lsvd_robot_preset(&r, "kr5");
    pose_at(&r, q, R, p);
    memcpy(near, q, sizeof near);
    near[3] = LSVD_R(-1.1);
    CHECK(lsvd_ik(&r, R, p, near, s, &count) == LSVD_OK && count >= 1, "singular wrist: solved");
    for (i = 0; i < count; ++i) {
        if ((s[i].flags & LSVD_IK_WRIST_SINGULAR) != 0u) {
            ++singular;
            CHECK(fabs((double)(s[i].q[3] - near[3])) < 1e3 * IK_TOL &&
                      (s[i].flags & LSVD_IK_WRIST_FLIP) == 0u &&
                      pose_error(&r, s[i].q, R, p) <= IK_TOL,
                  "singular wrist: q4 from q_near, no flip, the pose");
        }
    }
    CHECK(singular >= 1, "singular wrist: flagged");
    CHECK(lsvd_ik(&r, R, p, NULL, s, &count) == LSVD_OK, "singular wrist without q_near");
    for (i = 0; i < count; ++i) {
        CHECK((s[i].flags & LSVD_IK_WRIST_SINGULAR) == 0u || fabs((double)s[i].q[3]) < 1e-6,
              "singular wrist without q_near: q4 = 0");
    }

    p[0] = p[0] + LSVD_R(3.0);
    CHECK(lsvd_ik(&r, R, p, q, s, &count) == LSVD_ERR_IK_UNREACHABLE && count == 0,
          "beyond reach: unreachable");
    p[0] = p[0] - LSVD_R(3.0);
    CHECK(lsvd_ik(NULL, R, p, q, s, &count) == LSVD_ERR_ARGUMENT && count == 0, "NULL robot");
    CHECK(lsvd_ik(&r, R, p, q, s, NULL) == LSVD_ERR_ARGUMENT, "NULL count");
    CHECK(lsvd_ik(&r, R, p, q, NULL, &count) == LSVD_ERR_ARGUMENT && count == 0, "NULL out");
    near[2] = (real_t)NAN;
    CHECK(lsvd_ik(&r, R, p, near, s, &count) == LSVD_ERR_ARGUMENT, "non-finite q_near");
    R[4] = R[4] * LSVD_R(1.01);
    CHECK(lsvd_ik(&r, R, p, q, s, &count) == LSVD_ERR_QUATERNION && count == 0, "not a rotation");
    R[4] = R[4] / LSVD_R(1.01);
    for (i = 0; i < 3; ++i) {
        R[3 * i + 2] = -R[3 * i + 2];
    }
    CHECK(lsvd_ik(&r, R, p, q, s, &count) == LSVD_ERR_QUATERNION, "a reflection");

    lsvd_robot_preset(&r, "scara");
    q[2] = LSVD_R(-0.1);
    pose_at(&r, q, R, p);
    p[2] = p[2] + LSVD_R(0.5);
    CHECK(lsvd_ik(&r, R, p, q, s, &count) == LSVD_ERR_IK_LIMITS && count == 0,
          "the quill beyond its stroke: the limits");
    CHECK(strcmp(lsvd_error_text(LSVD_ERR_IK_LIMITS), "unknown code") != 0 &&
              strcmp(lsvd_error_text(LSVD_ERR_IK_UNREACHABLE), "unknown code") != 0,
          "the codes' texts");
}

/* The PKS's other singular poses: the wrist centre on joint 1's axis (q1 from q_near), the
 * equal links folded onto joint 2's axis (q2 from q_near), a wrist centre nearer joint 1's axis
 * than the lateral offset; and a robot that is not exact at its elbow's fold, where Newton's
 * method may not converge: what it returns reaches the pose. */
static void test_singular_arms(void)
{
    lsvd_robot r;
    lsvd_ik_solution s[LSVD_IK_MAX_SOLUTIONS];
    /* irb2000's home: the wrist centre above joint 1 */
    real_t q[6] = {LSVD_R(0.0),         (real_t)(2.0 * PI / 3.0),
                   (real_t)(-PI / 3.0), LSVD_R(0.3),
                   LSVD_R(0.5),         LSVD_R(0.2)};
    real_t near[6];
    real_t R[9];
    real_t p[3];
    int count = -1;
    int i;
    int ok = 1;
    lsvd_robot_preset(&r, "irb2000");
    pose_at(&r, q, R, p);
    memcpy(near, q, sizeof near);
    near[0] = LSVD_R(0.6);
    CHECK(lsvd_ik(&r, R, p, near, s, &count) == LSVD_OK && count >= 1, "on joint 1's axis");
    for (i = 0; i < count; ++i) {
        ok = ok && (s[i].flags & LSVD_IK_SHOULDER_SINGULAR) != 0u &&
             fabs((double)(s[i].q[0] - near[0])) < 1e3 * IK_TOL &&
             pose_error(&r, s[i].q, R, p) <= IK_TOL;
    }
    CHECK(ok, "on joint 1's axis: q1 from q_near, the pose");

    lsvd_robot_pks(&r, LSVD_R(0.75), LSVD_R(0.85), LSVD_R(0.85), LSVD_R(0.1));
    q[0] = LSVD_R(0.3);
    q[1] = LSVD_R(0.5);
    q[2] = (real_t)PI;
    pose_at(&r, q, R, p);
    memcpy(near, q, sizeof near);
    near[1] = LSVD_R(-0.4);
    CHECK(lsvd_ik(&r, R, p, near, s, &count) == LSVD_OK && count >= 1, "folded onto joint 2");
    for (i = 0, ok = 1; i < count; ++i) {
        ok = ok && (s[i].flags & LSVD_IK_ELBOW_SINGULAR) != 0u &&
             fabs((double)(s[i].q[1] - near[1])) < 1e3 * IK_TOL &&
             pose_error(&r, s[i].q, R, p) <= IK_TOL;
    }
    CHECK(ok, "folded onto joint 2: q2 from q_near, the pose");

    lsvd_robot_preset(&r, "puma560");
    pose_at(&r, q, R, p);
    p[0] = LSVD_R(0.01);
    p[1] = LSVD_R(0.02);
    CHECK(lsvd_ik(&r, R, p, q, s, &count) == LSVD_ERR_IK_UNREACHABLE && count == 0,
          "nearer joint 1's axis than the lateral offset");
    R[0] = (real_t)NAN;
    CHECK(lsvd_ik(&r, R, p, q, s, &count) == LSVD_ERR_ARGUMENT, "a non-finite rotation");

    lsvd_robot_pks(&r, LSVD_R(0.75), LSVD_R(0.85), LSVD_R(0.85), LSVD_R(0.1));
    r.axis[1][2] = LSVD_R(5e-5);
    r.axis[1][0] = (real_t)sqrt(1.0 - 25e-10);
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && !r.structured.exact, "not exact, all of +-pi");
    for (i = 0, ok = 1; i < 40; ++i) {
        int j;
        int rc;
        q[2] = (real_t)(1e-5 * (double)(i - 20)); /* the elbow stretched, and either side */
        pose_at(&r, q, R, p);
        rc = lsvd_ik(&r, R, p, q, s, &count);
        ok = ok && (rc == LSVD_OK || rc == LSVD_ERR_IK_UNREACHABLE);
        for (j = 0; j < count; ++j) {
            ok = ok && pose_error(&r, s[j].q, R, p) <= IK_TOL &&
                 (s[j].flags & LSVD_IK_REFINED) != 0u;
        }
    }
    CHECK(ok, "not exact, at the elbow's fold: what is returned reaches the pose");
}

void test_ik(void)
{
    lsvd_robot r;
    int p;
    for (p = 0; lsvd_robot_preset_name(p) != NULL; ++p) {
        const char *name = lsvd_robot_preset_name(p);
        lsvd_robot_preset(&r, name);
        CHECK(solve_random(&r, name, 2000) <= MISSED(2000), "%s: the original configuration first",
              name);
    }
    test_variants();
    test_edges();
    test_singular_arms();
}
