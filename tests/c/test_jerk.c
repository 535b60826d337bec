/* test_jerk.c: jerk-limited motion of one joint (lsvd/jerk.h) against its own simulation: the
 * stop law reaches rest without reversing, within its acceleration and jerk limits, and covers
 * at most lsvd_jerk_stop_distance; a joint driven by hostile commands within the bounds the
 * controller builds from jerk.h never leaves its speed and position limits nor its acceleration
 * and jerk limits, and stops under the law before its limits from wherever it is. */
#include <math.h>

#include <stdbool.h>

#include "check.h"
#include "lsvd/jerk.h"

static unsigned long seed = 4242u;

static double uniform(double lo, double hi)
{
    seed = seed * 1103515245u + 12345u;
    return lo + (hi - lo) * (double)((seed >> 8) & 0xFFFFFu) / (double)0xFFFFFu;
}

/* rounding slack of a comparison of x against limit at the precision */
#if defined(LSVD_REAL_DOUBLE)
#define SLACK 1e-9
#else
#define SLACK 1e-4
#endif

/* The stop law from (s, u) to rest: its samples, or -1 when it reversed, left its limits or took
 * more than max_samples; *covered the farthest it went in the direction of s. */
static int run_stop(real_t s, real_t u, real_t a, real_t d, int max_samples, double *covered)
{
    double position = 0.0;
    const double sign = s < LSVD_R(0.0) ? -1.0 : 1.0;
    /* a state whose ramp back cannot avoid reversing (jerk.h): u + d below the no-reversal
     * change d / 2 - sqrt(2 d |s|) (-|s| within d of rest), in the direction of s */
    const real_t m = (real_t)sign;
    const real_t keep =
        lsvd_fabs(s) <= d
            ? -lsvd_fabs(s)
            : LSVD_R(0.5) * d - lsvd_sqrt(LSVD_R(2.0) * d * lsvd_fabs(s) - LSVD_R(0.25) * d * d);
    const bool reverses_ok = m * u + d < keep;
    int n;
    *covered = 0.0;
    for (n = 0; n < max_samples; ++n) {
        const real_t c = lsvd_jerk_stop_change(s, u, a, d);
        const real_t next = s + c;
        if (s == LSVD_R(0.0) && u == LSVD_R(0.0)) {
            return c == LSVD_R(0.0) ? n : -1;
        }

        const double ulps = 8.0 * (double)LSVD_EPSILON * (fabs((double)s) + fabs((double)next));
        if (fabs((double)(c - u)) > (double)d * (1.0 + SLACK) + ulps ||
            fabs((double)c) > fmax((double)a, fabs((double)u)) * (1.0 + SLACK) + ulps ||
            (reverses_ok ? false : (double)next * sign < -(double)d * SLACK - ulps)) {
            return -1;
        }
        s = next;
        u = c;
        position += (double)s * sign;
        *covered = fmax(*covered, position);
    }
    return -1;
}

static void test_stop_law(void)
{
    int trial;
    int failures = 0;
    double worst = -1e30;
    for (trial = 0; trial < 4000; ++trial) {
        /* accelerations reached in 0.01..1 s, stops of up to 2000 samples */
        const real_t a = (real_t)(pow(10.0, uniform(-1.0, 3.0)) / (140.0 * 140.0));
        const real_t d = (real_t)((double)a / (140.0 * pow(10.0, uniform(-2.0, 0.0))));
        const real_t s_max =
            (real_t)fmin(pow(10.0, uniform(-3.0, 2.0)) / 140.0, 1000.0 * (double)a);
        const real_t s = (real_t)uniform(trial % 2 ? 0.0 : -(double)s_max, (double)s_max);
        /* the previous change anywhere within the limit; a state that cannot stop without
         * reversing (s small, u braking hard) is followed through the other side */
        const real_t u = (real_t)uniform(-(double)a, (double)a);
        double covered;
        const int n = run_stop(s, u, a, d, 20000, &covered);
        if (n < 0) {
            ++failures;
            continue;
        }
        if (s * u >= LSVD_R(0.0) || LSVD_R(2.0) * d * lsvd_fabs(s) >= u * u) {
            const real_t m = s < LSVD_R(0.0) ? LSVD_R(-1.0) : LSVD_R(1.0);
            const double bound = (double)lsvd_jerk_stop_distance(m * s, m * u, a, d);
            worst = fmax(worst, (covered - bound) / fmax(bound, (double)d));
        }
    }
    CHECK(failures == 0, "the stop law reaches rest within its limits: %d failures", failures);
    CHECK(worst <= SLACK, "its distance within lsvd_jerk_stop_distance: worst %g over", worst);
    CHECK(lsvd_jerk_stop_change(LSVD_R(0.0), LSVD_R(0.0), LSVD_R(1.0), LSVD_R(0.1)) ==
                  LSVD_R(0.0) &&
              lsvd_jerk_stop_distance(LSVD_R(-1.0), LSVD_R(0.0), LSVD_R(1.0), LSVD_R(0.1)) ==
                  LSVD_R(0.0),
          "at rest it stays; moving away covers nothing");
    /* from beyond its braking limit the change comes back by d; moving away while accelerating
     * back covers what the ramp brings, or nothing */
    CHECK(lsvd_jerk_stop_change(LSVD_R(10.0), LSVD_R(-2.0), LSVD_R(1.0), LSVD_R(0.1)) ==
              LSVD_R(-1.9),
          "back toward -a by d");
    CHECK(lsvd_jerk_stop_distance(LSVD_R(-1.0), LSVD_R(0.1), LSVD_R(1.0), LSVD_R(0.1)) ==
                  LSVD_R(0.0) &&
              lsvd_jerk_stop_distance(LSVD_R(-0.001), LSVD_R(0.5), LSVD_R(1.0), LSVD_R(0.1)) >
                  LSVD_R(0.0),
          "a joint moving away: the ramp's excursion");
    CHECK(lsvd_jerk_speed_change(LSVD_R(-0.5), LSVD_R(0.1)) == LSVD_R(-0.5) &&
              lsvd_jerk_speed_change(LSVD_R(0.05), LSVD_R(0.1)) == LSVD_R(0.05),
          "above the speed limit: back to it; within d of it: onto it");
}

/* One joint of the controller's bounds (controller.c's reading loop, without the tool): the
 * step within the hard bounds [-S, S], then within the acceleration, jerk, speed and position
 * bounds of jerk.h; the command hostile, or the stop law from a random sample on. */
static int run_joint(int mode, int stop_at, real_t S, real_t a, real_t ab, real_t d, real_t q_min,
                     real_t q_max, real_t q)
{
    real_t s = LSVD_R(0.0);
    real_t u = LSVD_R(0.0);
    int k;
    for (k = 0; k < 3000; ++k) {
        real_t up = s + a < s + u + d ? s + a : s + u + d;
        real_t down = s - a > s + u - d ? s - a : s + u - d;
        real_t want;
        real_t step;
        real_t v = s + lsvd_jerk_speed_change(S - s, d);
        /* the speed and position bounds before the acceleration and jerk ones */
        up = v < up ? v : up;
        down = v < down ? v : down;
        v = s - lsvd_jerk_speed_change(S + s, d);
        down = v > down ? v : down;
        up = v > up ? v : up;
        v = lsvd_jerk_limit_step(q_max - q, s, u, up, ab, d);
        up = v < up ? v : up;
        down = v < down ? v : down;
        v = -lsvd_jerk_limit_step(q - q_min, -s, -u, -down, ab, d);
        down = v > down ? v : down;
        up = v > up ? v : up;
        up = up < S ? (up > -S ? up : -S) : S;
        down = down > -S ? (down < up ? down : up) : (-S < up ? -S : up);
        if (k >= stop_at) {
            want = s + lsvd_jerk_stop_change(s, u, a, d);
        } else if (mode == 0) {
            want = uniform(0.0, 1.0) < 0.5 ? LSVD_R(-10.0) * S : LSVD_R(10.0) * S;
        } else if (mode == 1) {
            want = (real_t)uniform(-2.0 * (double)S, 2.0 * (double)S);
        } else {
            want = (k / 200) % 2 ? S : -S;
        }
        step = want > up ? up : want < down ? down : want;
        /* the steps' own rounding: a jerk step is some 1e-4 of a full step at 140 Hz */
        const double ulps = 8.0 * (double)LSVD_EPSILON * (fabs((double)s) + fabs((double)step));
        if (fabs((double)(step - s - u)) > (double)d * (1.0 + SLACK) + ulps ||
            fabs((double)(step - s)) > (double)a * (1.0 + SLACK) + ulps ||
            fabs((double)step) > (double)S * (1.0 + SLACK) ||
            (double)(q + step) > (double)q_max + 1e-6 * (double)S ||
            (double)(q + step) < (double)q_min - 1e-6 * (double)S) {
            return k;
        }
        u = step - s;
        s = step;
        q = q + step;
    }
    return -1;
}

static void test_joint_bounds(void)
{
    int trial;
    int failures = 0;
    for (trial = 0; trial < 1500; ++trial) {
        const real_t a = (real_t)(pow(10.0, uniform(-1.0, 2.5)) / (140.0 * 140.0));
        const real_t d = (real_t)((double)a / (140.0 * pow(10.0, uniform(-2.0, 0.0))));
        const real_t S = (real_t)fmin(pow(10.0, uniform(-1.0, 1.0)) / 140.0, 300.0 * (double)a);
        const real_t ab = trial % 3 == 0 ? a : (real_t)((double)a * uniform(0.1, 1.0));
        const real_t q_min = (real_t)-uniform(0.01, 2.0);
        const real_t q_max = (real_t)uniform(0.01, 2.0);
        const real_t q = (real_t)uniform((double)q_min, (double)q_max);
        const int at =
            run_joint(trial % 3, 50 + (int)uniform(0.0, 2900.0), S, a, ab, d, q_min, q_max, q);
        if (at >= 0) {
            ++failures;
            if (failures <= 3) {
                printf("joint bounds trial %d failed at sample %d\n", trial, at);
            }
        }
    }
    CHECK(failures == 0, "hostile commands keep every limit and stop before the limits: %d",
          failures);
}

void test_jerk(void)
{
    test_stop_law();
    test_joint_bounds();
}
