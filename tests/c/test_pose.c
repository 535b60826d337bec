/* test_pose.c: the structured kinematics (lsvd/pose.h) against the product of exponentials
 * (lsvd/kinematics.h), the reference they replace: every preset and robots built to reach every
 * branch (a reversed elbow or quill, a tilted wrist, a turned tool off joint 6's axis, a bent
 * SCARA, a moved base, a structure that holds only to the checks' tolerance), at random
 * configurations and in every singular region; the tool twist against J qdot, and Jdot qdot
 * against the central difference of J along qdot. */
#include <math.h>
#include <string.h>

#include "check.h"
#include "lsvd/pose.h"
#include "lsvd/solve.h"

#if defined(LSVD_REAL_DOUBLE)
#define POSE_TOL 1e-12 /* m and dimensionless, for arms of about a metre */
#else
#define POSE_TOL 4e-5 /* float rounding of both chains */
#endif

static unsigned long seed = 12345u;

static double uniform(double lo, double hi)
{
    seed = seed * 1103515245u + 12345u;
    return lo + (hi - lo) * (double)((seed >> 8) & 0xFFFFFu) / (double)0xFFFFFu;
}

static double diff(const real_t *a, const real_t *b, int n)
{
    double m = 0.0;
    int i;
    for (i = 0; i < n; ++i) {
        const double d = fabs((double)a[i] - (double)b[i]);
        m = d > m ? d : m;
    }
    return m;
}

/* The largest difference between the two poses, every real of the factors included. */
static double pose_diff(const lsvd_pose *a, const lsvd_pose *b)
{
    const lsvd_factors *f = &a->factors;
    const lsvd_factors *g = &b->factors;
    const real_t fa[] = {f->c1, f->s1, f->J11_11, f->ca, f->sa, f->cb,
                         f->sb, f->ce, f->se,     f->c5, f->s5};
    const real_t ga[] = {g->c1, g->s1, g->J11_11, g->ca, g->sa, g->cb,
                         g->sb, g->ce, g->se,     g->c5, g->s5};
    double m = diff(fa, ga, 11);
    const double vectors[] = {diff(f->z3, g->z3, 3),
                              diff(f->z4, g->z4, 3),
                              diff(f->z5, g->z5, 3),
                              diff(f->h, g->h, 3),
                              diff(a->o4, b->o4, 3),
                              diff(a->o6, b->o6, 3),
                              diff(&a->tool[0][0], &b->tool[0][0], 9)};
    size_t k;
    for (k = 0; k < sizeof vectors / sizeof vectors[0]; ++k) {
        m = vectors[k] > m ? vectors[k] : m;
    }
    return m;
}

/* The largest difference of lsvd_pose_twist_given(given) from the twist [v0 + (w - w_other) x h;
 * w] that it should return. */
static double given_diff(const lsvd_robot *robot, const lsvd_pose *pose, const real_t qdot[6],
                         const real_t x[6], int given, const real_t v0[3], const real_t w[3],
                         const real_t w_other[3], const real_t h[3])
{
    real_t got[6];
    real_t want[6];
    real_t dw[3];
    int i;
    for (i = 0; i < 3; ++i) {
        dw[i] = w[i] - w_other[i];
    }
    for (i = 0; i < 3; ++i) {
        want[i] = v0[i] + (dw[(i + 1) % 3] * h[(i + 2) % 3] - dw[(i + 2) % 3] * h[(i + 1) % 3]);
        want[i + 3] = w[i];
    }
    lsvd_pose_twist_given(robot, pose, qdot, x, given, got);
    return diff(got, want, 6);
}

/* The largest difference of lsvd_pose_jdot_qdot at the pose from a central difference of the
 * generic Jacobian along qdot, d/dt J(q + qdot t) qdot at t = 0, relative to 1 + its size. */
#if defined(LSVD_REAL_DOUBLE)
#define JDOT_STEP 1e-5
#define JDOT_TOL  1e-7 /* the difference's truncation and rounding */
#else
#define JDOT_STEP 1e-2
#define JDOT_TOL  2e-3 /* float rounding over the step, and the step's truncation */
#endif
static double jdot_diff(const lsvd_robot *robot, const lsvd_pose *pose, const real_t q[6],
                        const real_t qdot[6])
{
    real_t got[6];
    real_t want[6];
    real_t Jp[36];
    real_t Jm[36];
    real_t qp[6];
    real_t qm[6];
    lsvd_frames fr;
    double size = 0.0;
    int i;
    int c;
    for (i = 0; i < 6; ++i) {
        qp[i] = q[i] + (real_t)JDOT_STEP * qdot[i];
        qm[i] = q[i] - (real_t)JDOT_STEP * qdot[i];
    }
    lsvd_frames_eval(robot, qp, &fr);
    lsvd_jacobian(robot, &fr, Jp);
    lsvd_frames_eval(robot, qm, &fr);
    lsvd_jacobian(robot, &fr, Jm);
    for (i = 0; i < 6; ++i) {
        double sum = 0.0;
        for (c = 0; c < 6; ++c) {
            sum += (double)(Jp[6 * i + c] - Jm[6 * i + c]) * (double)qdot[c];
        }
        want[i] = (real_t)(sum / (2.0 * JDOT_STEP));
        size = fabs(sum / (2.0 * JDOT_STEP)) > size ? fabs(sum / (2.0 * JDOT_STEP)) : size;
    }
    lsvd_pose_jdot_qdot(robot, pose, qdot, got);
    return diff(got, want, 6) / (1.0 + size);
}

/* Structured against generic at n configurations (a third pushed into the elbow and wrist
 * regions); the twist against J qdot. Returns the regions met (bit 0/1 elbow near 0/pi, 2/3 the
 * wrist). */
static unsigned compare(const lsvd_robot *robot, const char *label, int n)
{
    const lsvd_structure_constants *k = &robot->structured;
    const real_t eps = LSVD_R(0.04);
    double worst = 0.0;
    double worst_twist = 0.0;
    double worst_given = 0.0;
    double worst_jdot = 0.0;
    int given_none_same = 1;
    int same_regions = 1;
    int factors_same = 1;
    int split_same = 1;
    unsigned met = 0u;
    int t;
    for (t = 0; t < n; ++t) {
        real_t q[6];
        real_t qdot[6];
        real_t twist[6];
        real_t J[36];
        real_t Jq[6];
        lsvd_pose a;
        lsvd_pose b;
        lsvd_frames fr;
        int i;
        int c;
        for (i = 0; i < 6; ++i) {
            q[i] = (real_t)uniform(-3.0, 3.0);
            qdot[i] = (real_t)uniform(-1.0, 1.0);
        }
        if (robot->structure == LSVD_SCARA) {
            q[2] = (real_t)uniform(-0.2, 0.2);
        }
        if (t % 3 == 1) { /* the elbow angle near 0 or pi */
            const int joint = robot->structure == LSVD_PKS ? 2 : 1;
            const double target = (t % 2 ? 0.0 : 3.14159265358979) + uniform(-0.2, 0.2);
            const double q3 = target - (double)k->elbow_offset;
            q[joint] = (real_t)(robot->structure == LSVD_PKS && robot->fore_sign < 0 ? -q3 : q3);
        } else if (t % 3 == 2) { /* q5 - gamma near 0 or pi */
            q[4] = (real_t)((double)k->wrist_offset + (t % 2 ? 0.0 : 3.14159265358979) +
                            uniform(-0.2, 0.2));
        }
        memset(&a, 0, sizeof a);
        memset(&b, 0, sizeof b);
        lsvd_pose_eval(robot, q, eps, &a);
        lsvd_pose_eval_factors(robot, q, eps, &b); /* everything but the tool rotation */
        factors_same = factors_same && memcmp(&a.factors, &b.factors, sizeof a.factors) == 0 &&
                       memcmp(&a.plane, &b.plane, sizeof a.plane) == 0 &&
                       memcmp(a.o4, b.o4, sizeof a.o4) == 0 && memcmp(a.o6, b.o6, sizeof a.o6) == 0;
        {
            /* in two parts, as a batch takes it; a robot that is not exact reads no sine */
            real_t angle[6];
            real_t sn[6];
            real_t cs[6];
            lsvd_pose s;
            memset(&s, 0, sizeof s);
            lsvd_pose_angles(robot, q, angle);
            lsvd_sincos6(angle, sn, cs);
            if (!k->exact) {
                for (i = 0; i < 6; ++i) {
                    sn[i] = (real_t)NAN;
                    cs[i] = (real_t)NAN;
                }
            }
            lsvd_pose_eval_factors_sincos(robot, q, sn, cs, eps, &s);
            split_same = split_same && memcmp(&s.factors, &b.factors, sizeof s.factors) == 0 &&
                         memcmp(&s.plane, &b.plane, sizeof s.plane) == 0 &&
                         memcmp(s.o4, b.o4, sizeof s.o4) == 0 &&
                         memcmp(s.o6, b.o6, sizeof s.o6) == 0;
        }
        lsvd_pose_eval_generic(robot, q, eps, &b);
        {
            const double d = pose_diff(&a, &b);
            worst = d > worst ? d : worst;
        }
        same_regions = same_regions && a.factors.elbow == b.factors.elbow &&
                       a.factors.wrist == b.factors.wrist;
        met |= a.factors.elbow == LSVD_NEAR_ZERO ? 1u : a.factors.elbow == LSVD_NEAR_PI ? 2u : 0u;
        met |= a.factors.wrist == LSVD_NEAR_ZERO ? 4u : a.factors.wrist == LSVD_NEAR_PI ? 8u : 0u;
        lsvd_pose_twist(robot, &a, qdot, twist);
        lsvd_frames_eval(robot, q, &fr);
        lsvd_jacobian(robot, &fr, J);
        for (i = 0; i < 6; ++i) {
            Jq[i] = LSVD_R(0.0);
            for (c = 0; c < 6; ++c) {
                Jq[i] = Jq[i] + J[6 * i + c] * qdot[c];
            }
        }
        {
            const double d = diff(twist, Jq, 6);
            const double dj = jdot_diff(robot, &a, q, qdot);
            worst_twist = d > worst_twist ? d : worst_twist;
            worst_jdot = dj > worst_jdot ? dj : worst_jdot;
        }
        {
            /* one block given by a twist x: the other from J qdot, v moved by the difference
             * of the angular velocities about h = o6 - o4 (of the generic frames) */
            real_t x[6];
            real_t given[6];
            real_t h[3];
            double d;
            for (i = 0; i < 6; ++i) {
                x[i] = (real_t)uniform(-1.0, 1.0);
            }
            for (i = 0; i < 3; ++i) {
                h[i] = fr.o6[i] - fr.o4[i];
            }
            /* the angular block given: w = x's, v = J_v qdot + (w_x - J_w qdot) x h; the wrist
             * centre's given: w = J_w qdot, v = v_x + (J_w qdot - w_x) x h */
            d = given_diff(robot, &a, qdot, x, LSVD_TWIST_GIVEN_ANGULAR, Jq, &x[3], &Jq[3], h);
            worst_given = d > worst_given ? d : worst_given;
            d = given_diff(robot, &a, qdot, x, LSVD_TWIST_GIVEN_WRIST_CENTRE, x, &Jq[3], &x[3], h);
            worst_given = d > worst_given ? d : worst_given;
            /* none given: lsvd_pose_twist itself, x unread */
            lsvd_pose_twist_given(robot, &a, qdot, NULL, LSVD_TWIST_GIVEN_NONE, given);
            given_none_same = given_none_same && memcmp(given, twist, sizeof given) == 0;
        }
    }
    CHECK(worst <= POSE_TOL, "%s: structured kinematics within %g of the generic (%g)", label,
          POSE_TOL, worst);
    CHECK(worst_twist <= 4.0 * POSE_TOL, "%s: twist within %g of J qdot (%g)", label,
          4.0 * POSE_TOL, worst_twist);
    CHECK(worst_given <= 4.0 * POSE_TOL,
          "%s: twist with one block given within %g of J qdot's other block (%g)", label,
          4.0 * POSE_TOL, worst_given);
    CHECK(given_none_same, "%s: the twist given no block is lsvd_pose_twist's", label);
    CHECK(worst_jdot <= JDOT_TOL, "%s: Jdot qdot within %g of J's central difference (%g)", label,
          JDOT_TOL, worst_jdot);
    CHECK(same_regions, "%s: the same region codes", label);
    CHECK(factors_same, "%s: lsvd_pose_eval_factors is lsvd_pose_eval but the tool rotation",
          label);
    CHECK(split_same,
          "%s: lsvd_pose_angles, lsvd_sincos6, lsvd_pose_eval_factors_sincos is "
          "lsvd_pose_eval_factors",
          label);
    return met;
}

/* x = R x about the point c, for the wrist's axes and points, or only the tool frame */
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

/* the tool frame (columns) turned by R */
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

/* the whole wrist (axes 4-6, their points, the tool) turned by R about the wrist centre */
static void turn_wrist(lsvd_robot *r, double R[3][3])
{
    real_t centre[3];
    int i;
    memcpy(centre, r->wrist_centre, sizeof centre);
    for (i = 3; i < 6; ++i) {
        rotate_about(r->axis[i], R, NULL);
        rotate_about(r->point[i], R, centre);
    }
    rotate_about(r->tool_position, R, centre);
    turn_tool(r, R);
}

/* lsvd_sincos against the C library's sin and cos, in double: random angles inside the reduction
 * range, the quadrant boundaries and their neighbours, and the library's own range beyond it. */
static void test_sincos(void)
{
    const double limit = sizeof(real_t) == sizeof(double) ? 1.0e5 : 8192.0;
    const double tol = 2.0 * (double)LSVD_EPSILON;
    static const double specials[] = {0.0,
                                      -0.0,
                                      1e-30,
                                      -1e-30,
                                      0.7853981633974483,
                                      -0.7853981633974483,
                                      1.5707963267948966,
                                      -1.5707963267948966,
                                      3.141592653589793,
                                      -3.141592653589793,
                                      4.71238898038469,
                                      6.283185307179586,
                                      100.0,
                                      -100.0,
                                      8191.0,
                                      -8191.0};
    double worst = 0.0;
    int i;
    for (i = 0; i < 200000 + (int)(sizeof specials / sizeof specials[0]); ++i) {
        const int n = (int)(sizeof specials / sizeof specials[0]);
        const double x =
            i < n        ? specials[i]
            : i % 4 == 0 ? uniform(-limit, limit)
            : i % 4 == 1 ? uniform(-8.0, 8.0)
                         /* either side of k pi/4, where the quadrant or the polynomial changes */
                         : (double)((i % 64) - 32) * 0.7853981633974483 +
                               uniform(-1e-6, 1e-6) * (double)(i % 4 - 2);
        const real_t xr = (real_t)x;
        real_t s;
        real_t c;
        double e;
        lsvd_sincos(xr, &s, &c);
        e = fabs((double)s - sin((double)xr));
        e = fabs((double)c - cos((double)xr)) > e ? fabs((double)c - cos((double)xr)) : e;
        worst = e > worst ? e : worst;
    }
    CHECK(worst <= tol, "lsvd_sincos within 2 epsilon of sin and cos (%g)", worst);
    {
        /* beyond the reduction range, infinities and NaN: the library's answers */
        const real_t beyond = (real_t)(limit * 3.0);
        const real_t inf = (real_t)HUGE_VAL;
        real_t s;
        real_t c;
        lsvd_sincos(beyond, &s, &c);
        CHECK(s == lsvd_sin(beyond) && c == lsvd_cos(beyond), "beyond the range: sin and cos");
        lsvd_sincos(-inf, &s, &c);
        CHECK(s != s && c != c, "sincos(-inf) is NaN");
        lsvd_sincos(inf - inf, &s, &c);
        CHECK(s != s && c != c, "sincos(NaN) is NaN");
    }
}

/* lsvd_angle: atan2(s, c) for s >= 0 within 4 epsilon (of pi, the largest angle) of the C
 * library's in double, over random and special arguments: both axes, the diagonal, tiny and huge
 * magnitudes, c of either sign; 0 for s = c = 0. */
static void test_angle(void)
{
    static const double specials[][2] = {{0.0, 1.0},    {0.0, -1.0},  {1.0, 0.0},    {1.0, 1.0},
                                         {1.0, -1.0},   {1e-30, 1.0}, {1e-30, -1.0}, {1.0, 1e-30},
                                         {1.0, -1e-30}, {3e30, 1e30}, {0.5, -2.0}};
    const int n = (int)(sizeof specials / sizeof specials[0]);
    const double tol = 4.0 * (double)LSVD_EPSILON * 3.141592653589793;
    double worst = 0.0;
    int i;
    for (i = 0; i < 200000 + n; ++i) {
        const double s = i < n ? specials[i][0] : fabs(uniform(-2.0, 2.0));
        const double c = i < n ? specials[i][1] : uniform(-2.0, 2.0) * (i % 3 == 0 ? 1e-3 : 1.0);
        const real_t sr = (real_t)s;
        const real_t cr = (real_t)c;
        const double e = fabs((double)lsvd_angle(sr, cr) - atan2((double)sr, (double)cr));
        worst = e > worst ? e : worst;
    }
    CHECK(worst <= tol, "lsvd_angle within 4 epsilon pi of atan2 (%g)", worst);
    CHECK(lsvd_angle(LSVD_R(0.0), LSVD_R(0.0)) == LSVD_R(0.0), "lsvd_angle(0, 0) is 0");
}

/* lsvd_sincos6: each lane exactly lsvd_sincos of its angle (the same reduction and polynomials,
 * vectorised), random sets of six, and sets with one angle beyond the range, infinite or NaN
 * among ordinary ones (those lanes go to the library, the others are unchanged). */
static void test_sincos6(void)
{
    const double limit = sizeof(real_t) == sizeof(double) ? 1.0e5 : 8192.0;
    const real_t odd[3] = {(real_t)(limit * 3.0), (real_t)HUGE_VAL,
                           (real_t)HUGE_VAL - (real_t)HUGE_VAL};
    int mismatches = 0;
    int i;
    for (i = 0; i < 20000; ++i) {
        real_t x[6];
        real_t s[6];
        real_t c[6];
        int j;
        for (j = 0; j < 6; ++j) {
            x[j] = (real_t)(i % 3 == 0 ? uniform(-limit, limit) : uniform(-8.0, 8.0));
        }
        if (i % 5 == 4) {
            x[i % 6] = odd[i % 3];
        }
        lsvd_sincos6(x, s, c);
        for (j = 0; j < 6; ++j) {
            real_t s1;
            real_t c1;
            lsvd_sincos(x[j], &s1, &c1);
            /* NaN lanes compare unequal to themselves: equal as NaN */
            if (!((s[j] == s1 || (s[j] != s[j] && s1 != s1)) &&
                  (c[j] == c1 || (c[j] != c[j] && c1 != c1)))) {
                ++mismatches;
            }
        }
    }
    CHECK(mismatches == 0, "lsvd_sincos6 is lsvd_sincos lane by lane (%d lanes differ)",
          mismatches);
}

void test_pose(void)
{
    lsvd_robot r;
    double R[3][3];
    int p;
    int i;
    unsigned met = 0u;
    test_sincos();
    test_sincos6();
    test_angle();
    for (p = 0; lsvd_robot_preset_name(p) != NULL; ++p) {
        lsvd_robot_preset(&r, lsvd_robot_preset_name(p));
        CHECK(r.structured.exact, "%s: the structure is exact", lsvd_robot_preset_name(p));
        CHECK(r.structured.arm_to_wrist.is_permutation &&
                  r.structured.wrist_to_tool.is_permutation && r.structured.tool_axis >= 0,
              "%s: twists of 0, 90 and 180 degrees, the tool on joint 6's axis",
              lsvd_robot_preset_name(p));
        met |= compare(&r, lsvd_robot_preset_name(p), 3000);
    }
    CHECK(met == 15u, "every region met on the presets (%u)", met);
    {
        /* lsvd_solve (structured) and lsvd_solve_generic give the same joint rates */
        const real_t q[6] = {LSVD_R(0.3), LSVD_R(1.9), LSVD_R(-0.9),
                             LSVD_R(0.4), LSVD_R(0.6), LSVD_R(-0.2)};
        const real_t x[6] = {LSVD_R(0.1), LSVD_R(-0.2), LSVD_R(0.05),
                             LSVD_R(0.3), LSVD_R(0.0),  LSVD_R(-0.1)};
        real_t a[6];
        real_t b[6];
        lsvd_robot_preset(&r, "irb2000");
        CHECK(lsvd_solve(&r, q, x, LSVD_R(0.04), LSVD_METHOD_LSVD, a) ==
                      lsvd_solve_generic(&r, q, x, LSVD_R(0.04), LSVD_METHOD_LSVD, b) &&
                  diff(a, b, 6) <= 100.0 * POSE_TOL,
              "lsvd_solve and lsvd_solve_generic agree (%g)", diff(a, b, 6));
    }

    /* joint 3 about -z1: the elbow angle runs against q3 */
    lsvd_robot_preset(&r, "irb2000");
    for (i = 0; i < 3; ++i) {
        r.axis[2][i] = -r.axis[1][i];
    }
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && r.fore_sign < 0 && r.structured.exact,
          "reversed elbow");
    (void)compare(&r, "irb2000, joint 3 reversed", 1500);

    /* the wrist tilted by 30 degrees: C is no permutation, even turned back */
    lsvd_robot_preset(&r, "irb2000");
    rotation(0.5235987755982988, 0, R);
    turn_wrist(&r, R);
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && r.structured.exact &&
              !r.structured.arm_to_wrist.is_permutation && !r.structured.turn_back,
          "tilted wrist: a full C");
    (void)compare(&r, "irb2000, wrist tilted", 1500);

    /* the tool turned by 30 degrees about its z and moved off joint 6's axis: a full K, h from
     * the whole frame */
    lsvd_robot_preset(&r, "puma560");
    rotation(0.5235987755982988, 2, R);
    turn_tool(&r, R);
    r.tool_position[1] = r.tool_position[1] + LSVD_R(0.03);
    r.tool_position[2] = r.tool_position[2] + LSVD_R(0.02);
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && r.structured.exact &&
              !r.structured.wrist_to_tool.is_permutation && r.structured.tool_axis < 0,
          "turned tool off the axis: a full K (%d %d %d)", r.structured.exact,
          r.structured.wrist_to_tool.is_permutation, r.structured.tool_axis);
    (void)compare(&r, "puma560, tool turned and offset", 1500);

    /* the base moved and turned about z0: joint 1's axis off the origin, z1 at 30 degrees */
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
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && r.structured.exact && r.structured.has_lateral,
          "moved base");
    (void)compare(&r, "puma560, base moved and turned", 1500);

    /* the SCARA's quill sliding down, and a SCARA whose links are bent at q = 0 */
    lsvd_robot_preset(&r, "scara");
    r.axis[2][2] = -r.axis[2][2];
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && r.lift_sign < 0 && r.structured.exact, "quill down");
    (void)compare(&r, "scara, quill down", 1500);
    lsvd_robot_preset(&r, "scara");
    for (i = 2; i < 6; ++i) {
        r.point[i][1] = r.point[i][1] + LSVD_R(0.1);
    }
    r.tool_position[1] = r.tool_position[1] + LSVD_R(0.1);
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && r.structured.exact && r.structured.turn_back,
          "bent SCARA: the arm turns by b less the forearm's angle");
    (void)compare(&r, "scara, links bent", 1500);

    /* a structure within the checks' 1e-4 but not exact: the generic kinematics, bit for bit */
    lsvd_robot_preset(&r, "irb2000");
    r.axis[1][2] = LSVD_R(2e-5);
    r.axis[1][0] = (real_t)sqrt(1.0 - 4e-10);
    CHECK(lsvd_robot_finish(&r) == LSVD_OK && !r.structured.exact, "not exact");
    {
        const real_t q[6] = {LSVD_R(0.3), LSVD_R(1.9), LSVD_R(-0.9),
                             LSVD_R(0.4), LSVD_R(0.6), LSVD_R(-0.2)};
        lsvd_pose a;
        lsvd_pose b;
        lsvd_pose_eval(&r, q, LSVD_R(0.04), &a);
        lsvd_pose_eval_generic(&r, q, LSVD_R(0.04), &b);
        CHECK(pose_diff(&a, &b) == 0.0 && a.factors.elbow == b.factors.elbow &&
                  a.factors.wrist == b.factors.wrist,
              "not exact: the generic kinematics");
    }
}
