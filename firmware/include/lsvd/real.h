/*
 * lsvd/real.h: the scalar type of the firmware and the few maths primitives it uses.
 *
 * real_t is float by default (a single-precision FPU, as on a Cortex-M4F). Define LSVD_REAL_DOUBLE
 * to make it double. A build may also bring its own scalar type: a header it force-includes
 * (the compiler's -include) defines real_t, LSVD_R, LSVD_EPSILON, the primitives below and
 * LSVD_REAL_PROVIDED, and this header then defines none of them. That is how `make flops` runs the
 * shipped kernel with a counting type (C++) and counts its +, -, *, / and comparisons.
 *
 * Rules for code written against this header:
 *   - write literals as LSVD_R(0.5), never bare 0.5 (no double promotion in the float build);
 *   - use lsvd_sqrt/lsvd_sin/lsvd_cos/lsvd_atan2/lsvd_fabs/lsvd_floor/lsvd_copysign/lsvd_signbit,
 *     lsvd_exp (a configuration's default gains, not the cycle), not the <math.h> names
 *     (lsvd_signbit(x) is x's sign bit as a bool, with no comparison, for code that must not
 *     branch on a sign);
 *     lsvd_sincos for both of one angle in a control cycle (the path), lsvd_sincos6 for the
 *     joints' six (the kinematics);
 *   - LSVD_FLOP_STEP(n) marks the end of step n of the paper's algorithm (eqs. 8, 9, 10), and
 *     LSVD_FLOP_PHASE(n) the end of phase n of a control cycle (LSVD_PHASE_*); they
 *     compiles to nothing unless the flops are being counted.
 *
 * Time and memory: every primitive is a single FPU instruction or a libm call; no state.
 *
 * lsvd_sincos(x, &s, &c) (trig.c): s = sin x and c = cos x, from one reduction x = k pi/2 + r
 * and two minimax polynomials on [-pi/4, pi/4]; no branch on x, so random angles cost what
 * ordered ones do. Absolute error against the C library's sin and cos (tests/c/test_pose.c): at most
 * 2 LSVD_EPSILON for |x| < 1e5 (double) or 8192 (float); beyond, and for infinities and NaN, it
 * returns lsvd_sin and lsvd_cos. Time: fixed inside that range, no division (its instructions
 * on a Cortex-M4F, as lsvd_sincos6: docs/platforms.md); the quadrant is read from the rounded
 * multiple's bits, with no branch and no table. No state; pointers non-NULL, unchecked.
 *
 * lsvd_angle(s, c) (trig.c): atan2(s, c) for s >= 0, in [0, pi] (0 for s = c = 0), from +, -, *,
 * / and sqrt alone (two half-angle steps to within tan(pi/16), then atan's series), so that it is
 * bit for bit the same on every IEEE FPU, not a C library's; within a few units in the last
 * place of atan2 (tests/c/test_pose.c). The control cycle's angles use it (the rotation's
 * logarithm). Fixed time, no state.
 *
 * lsvd_sincos6(x, s, c) (trig.c): the same for six angles at once (a sample's joints), each lane
 * bit for bit lsvd_sincos of its angle. Written as loops without branches, so that a compiler
 * vectorises them where the FPU has vectors (on x86-64, angles 1-2 and 3-6 as a vector of two
 * floats and one of four, as the pose stores them; in double, three vectors of two); on a scalar
 * FPU it is six calls' work. A lane beyond the range, infinite or NaN is then taken again by
 * lsvd_sincos. Pointers non-NULL, unchecked; x, s and c not overlapping one another.
 */
#ifndef LSVD_REAL_H
#define LSVD_REAL_H

#if defined(LSVD_REAL_PROVIDED)
/* real_t and its primitives come from the force-included header */
#elif defined(LSVD_REAL_DOUBLE)
#include <math.h>
typedef double real_t;
#define LSVD_R(x)        (x)
#define LSVD_EPSILON     2.220446049250313e-16 /* DBL_EPSILON */
#define lsvd_sqrt        sqrt
#define lsvd_sin         sin
#define lsvd_cos         cos
#define lsvd_atan2       atan2
#define lsvd_exp         exp
#define lsvd_fabs        fabs
#define lsvd_floor       floor
#define lsvd_copysign    copysign
#define lsvd_signbit(x)  (signbit(x) != 0)
#define lsvd_isfinite(x) (isfinite(x))
#else
#include <math.h>
typedef float real_t;
#define LSVD_R(x)        (x##F)
#define LSVD_EPSILON     1.1920929e-07F /* FLT_EPSILON */
#define lsvd_sqrt        sqrtf
#define lsvd_sin         sinf
#define lsvd_cos         cosf
#define lsvd_atan2       atan2f
#define lsvd_exp         expf
#define lsvd_fabs        fabsf
#define lsvd_floor       floorf
#define lsvd_copysign    copysignf
#define lsvd_signbit(x)  (signbit(x) != 0)
#define lsvd_isfinite(x) (isfinite(x))
#endif

#if !defined(LSVD_REAL_PROVIDED)
void lsvd_sincos(real_t x, real_t *s, real_t *c);
void lsvd_sincos6(const real_t x[6], real_t s[6], real_t c[6]);
real_t lsvd_angle(real_t s, real_t c);
#endif

#ifndef LSVD_FLOP_STEP
#define LSVD_FLOP_STEP(step) ((void)0)
#endif
#ifndef LSVD_FLOP_PHASE
#define LSVD_FLOP_PHASE(phase) ((void)0)
#endif

/* Steps of the paper's Section 2, as marked by LSVD_FLOP_STEP. */
#define LSVD_STEP_VW 0 /* v_w = v - w x h (not counted by the paper's rules) */
#define LSVD_STEP_C1 1 /* eq. (8)  f1 = J11^+ v_w */
#define LSVD_STEP_C2 2 /* eq. (9)  f2 = w - J21 f1 */
#define LSVD_STEP_C3 3 /* eq. (10) f3 = J22^+ f2 */

/* Phases of a control cycle (lsvd_controller_step), as marked by LSVD_FLOP_PHASE. */
#define LSVD_PHASE_READING    0 /* the joint readings, their limits and braking zones */
#define LSVD_PHASE_KINEMATICS 1 /* the pose and the factors (pose.h) */
#define LSVD_PHASE_FORCE      2 /* the force reading and its guard (force.h) */
#define LSVD_PHASE_TARGET     3 /* the path or the streamed target */
#define LSVD_PHASE_TRACKING   4 /* the tracking error, the feedback xdot_d + K e, the force law */
#define LSVD_PHASE_SHAPING    5 /* the twist's speed and acceleration limits */
#define LSVD_PHASE_INVERSE    6 /* the inverse, v_w included */
#define LSVD_PHASE_JOINTS     7 /* the joints' speed, step and braking bounds */
#define LSVD_PHASE_TWIST      8 /* the step's own tool twist and its speed limits */
#define LSVD_PHASE_MOTION     9 /* the motion's acceleration limit (the blend) */
#define LSVD_PHASES           10

#endif /* LSVD_REAL_H */
