/*
 * lsvd/reference.h: the reference solvers the paper compares against, on a full 6x6 Jacobian.
 *
 *   lsvd_svd6()         one-sided (Hestenes) Jacobi SVD, at most LSVD_SVD_MAX_SWEEPS sweeps;
 *   lsvd_dlsi_inverse() the paper's DLSI with the exact sigma_min, eqs. (16)/(17):
 *                       qdot = sum_i sigma_i / (sigma_i^2 + lambda^2) v_i u_i^T xdot,
 *                       lambda^2 = 0 if sigma_min >= eps else eps^2 - sigma_min^2
 *                       (docs/errata.md#e6);
 *   lsvd_pinv_inverse() the SVD pseudo-inverse, singular values below 6 * machine eps * sigma_max
 *                       treated as zero (numpy.linalg.pinv's default tolerance);
 *   lsvd_wdls_inverse() textbook damped least squares with a fixed damping factor lambda on
 *                       every singular value:
 *                       qdot = (J^T J + lambda^2 I)^-1 J^T xdot
 *                            = sum_i sigma_i / (sigma_i^2 + lambda^2) v_i u_i^T xdot;
 *   lsvd_wdls_kdl_inverse()  Orocos KDL's ChainIkSolverVel_wdls (unit weights) as its users set
 *                       it, a threshold eps (setEps) and a largest damping lambda (setLambda):
 *                       every singular value below eps becomes sigma_i / (sigma_i^2 + l^2),
 *                       l^2 = (1 - (sigma_min / eps)^2) lambda^2, the others 1 / sigma_i; the
 *                       fixed-lambda form above is its limit for eps -> infinity;
 *   lsvd_svf_inverse()  singular-value filtering (Chiaverini, the paper's reference 8): the
 *                       smallest singular value alone is damped, with the same schedule,
 *                       sigma_min / (sigma_min^2 + l^2), l^2 = (1 - (sigma_min / eps)^2)
 *                       lambda_max^2 when sigma_min < eps; every other one is inverted, as the
 *                       pseudo-inverse does (those at or below its cut-off contribute nothing).
 *
 * With lambda (lambda_max) = eps the three damped forms share DLSI's damping at sigma_min,
 * l^2 = eps^2 - sigma_min^2, and differ in which singular values they damp: DLSI all six, KDL's
 * those below eps, singular-value filtering the smallest only.
 *
 * Return (error.h's rule): LSVD_OK, or the positive LSVD_NOT_CONVERGED when the sweep bound was
 * reached, a result computed from the last sweep, degraded but usable; the inverses also
 * LSVD_ERR_ARGUMENT for a NULL pointer or a parameter out of its range (each below).
 * lsvd_svd6() is a building block of the cycle: pointers non-NULL, unchecked.
 *
 * Time: fixed bound of LSVD_SVD_MAX_SWEEPS x 15 rotations of 12-vectors; a few sweeps in
 * practice, the last one rotating nothing. `make flops` counts each call on random
 * configurations of every preset, and how often the bound was reached
 * (docs/algorithm.md#calls), and the control cycle with DLSI (docs/algorithm.md#cycle).
 * Memory: two 6x6 matrices of stack.
 *
 * The product build (LSVD_PRODUCT, controller.h) has none of these functions: their declarations
 * and their code are left out, the constants stay.
 */
#ifndef LSVD_REFERENCE_H
#define LSVD_REFERENCE_H

#include "error.h"
#include "real.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_SVD_MAX_SWEEPS 30
/* The sweep bound reached: a positive flag of success (error.h), the result from the last sweep.
 * A bit above the region bits of lsvd.h (LSVD_REGION_*), so that a mask may carry both. */
#define LSVD_NOT_CONVERGED 8

#ifndef LSVD_PRODUCT

/*
 * One-sided Jacobi SVD of a 6x6 matrix: A = W V^T with W = U diag(sigma).
 *   A      in: flat row-major 6x6, finite; not modified.
 *   W      out: the columns sigma_i u_i.
 *   V      out: the right singular vectors v_i (columns, orthonormal).
 *   sigma  out: the norms of W's columns, the singular values (>= 0, unsorted).
 * Returns LSVD_OK when a sweep rotated no column pair (each |w_p . w_q| <= LSVD_EPSILON |w_p|
 * |w_q|), or LSVD_NOT_CONVERGED after LSVD_SVD_MAX_SWEEPS sweeps (W, V, sigma from the last).
 * Pointers non-NULL, unchecked.
 * Time: at most 30 sweeps of 15 rotations (see above). Memory: stack only, no state.
 */
int lsvd_svd6(const real_t A[36], real_t W[36], real_t V[36], real_t sigma[6]);

/*
 * DLSI with the exact sigma_min, eqs. (16)/(17) (see above).
 *   J     in: end-effector Jacobian (lsvd_jacobian()), flat row-major 6x6, finite.
 *   eps   in: bound on sigma_min, > 0 (the region bound, 0.04).
 *   xdot  in: [v; w] of the tool point in J's frame (frame 0 for lsvd_jacobian()), m/s, rad/s.
 *   qdot  out: joint rates, rad/s (m/s for a prismatic joint).
 * Returns LSVD_OK, LSVD_NOT_CONVERGED (qdot computed from the last sweep all the same), or
 * LSVD_ERR_ARGUMENT for a NULL pointer or eps not > 0 (NaN included), qdot untouched.
 * Time: lsvd_svd6() plus lsvd_pinv_svd()'s share (docs/algorithm.md#calls). Memory: W, V,
 * sigma on the stack, no state.
 */
int lsvd_dlsi_inverse(const real_t J[36], real_t eps, const real_t xdot[6], real_t qdot[6]);

/*
 * SVD pseudo-inverse qdot = J^+ xdot: singular values at or below 6 LSVD_EPSILON sigma_max
 * contribute nothing. Arguments and units as lsvd_dlsi_inverse() (no eps). Returns LSVD_OK,
 * LSVD_NOT_CONVERGED (qdot computed all the same) or LSVD_ERR_ARGUMENT for a NULL pointer
 * (qdot untouched). Time and memory as lsvd_dlsi_inverse().
 */
int lsvd_pinv_inverse(const real_t J[36], const real_t xdot[6], real_t qdot[6]);

/*
 * The pseudo-inverse of lsvd_pinv_inverse() from an SVD already computed by lsvd_svd6() (W, V,
 * sigma in), for a caller that also needs the singular values. Returns LSVD_OK, or
 * LSVD_ERR_ARGUMENT for a NULL pointer (qdot untouched). Time: fixed (docs/algorithm.md#calls).
 * Memory: no state.
 */
int lsvd_pinv_svd(const real_t W[36], const real_t V[36], const real_t sigma[6],
                  const real_t xdot[6], real_t qdot[6]);

/*
 * Fixed-lambda damped least squares (see above): the damping acts at every configuration, so
 * it tracks with an error outside the singular regions too (unlike DLSI's, which is 0 there).
 *   lambda  in: the damping factor, finite and > 0 (the controller's default is 0.04, the
 *           region bound eps, so that both damp alike at the singularity).
 * Other arguments as lsvd_dlsi_inverse(). Returns LSVD_OK, LSVD_NOT_CONVERGED (qdot computed
 * all the same) or LSVD_ERR_ARGUMENT (a NULL pointer, lambda not finite and > 0; qdot
 * untouched).
 * Time and memory as lsvd_dlsi_inverse().
 */
int lsvd_wdls_inverse(const real_t J[36], real_t lambda, const real_t xdot[6], real_t qdot[6]);

/*
 * KDL's ChainIkSolverVel_wdls schedule (see above).
 *   lambda  in: the largest damping factor (KDL's setLambda), finite and > 0.
 *   eps     in: the threshold below which a singular value is damped (KDL's setEps), finite
 *           and > 0.
 * Other arguments as lsvd_dlsi_inverse(). Returns LSVD_OK, LSVD_NOT_CONVERGED (qdot computed
 * all the same) or LSVD_ERR_ARGUMENT (a NULL pointer, lambda or eps not finite and > 0; qdot
 * untouched). Time and memory as lsvd_dlsi_inverse() (its flops: docs/algorithm.md#calls).
 */
int lsvd_wdls_kdl_inverse(const real_t J[36], real_t lambda, real_t eps, const real_t xdot[6],
                          real_t qdot[6]);

/*
 * Singular-value filtering (see above): exact outside sigma_min < eps; inside, only the
 * direction of the smallest singular value is damped, so the error stays in that direction
 * while the others are tracked exactly. A second small singular value (two singularities at
 * once) is not damped.
 *   eps         in: the region bound on sigma_min, finite and > 0.
 *   lambda_max  in: the damping at sigma_min = 0, finite and > 0.
 * Other arguments as lsvd_dlsi_inverse(). Returns LSVD_OK, LSVD_NOT_CONVERGED (qdot computed
 * all the same) or LSVD_ERR_ARGUMENT (a NULL pointer, eps or lambda_max not finite and > 0; qdot
 * untouched). Time and memory as lsvd_dlsi_inverse() (its flops: docs/algorithm.md#calls).
 */
int lsvd_svf_inverse(const real_t J[36], real_t eps, real_t lambda_max, const real_t xdot[6],
                     real_t qdot[6]);

#endif /* LSVD_PRODUCT */

#ifdef __cplusplus
}
#endif

#endif /* LSVD_REFERENCE_H */
