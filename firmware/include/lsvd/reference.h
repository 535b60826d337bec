/*
 * lsvd/reference.h: the reference solvers the paper compares against, on a full 6x6 Jacobian.
 *
 *   lsvd_svd6()         one-sided (Hestenes) Jacobi SVD, at most LSVD_SVD_MAX_SWEEPS sweeps;
 *   lsvd_dlsi_inverse() the paper's DLSI with the exact sigma_min, eqs. (16)/(17):
 *                       qdot = sum_i sigma_i / (sigma_i^2 + lambda^2) v_i u_i^T xdot,
 *                       lambda^2 = 0 if sigma_min >= eps else eps^2 - sigma_min^2 (docs/errata.md#e6);
 *   lsvd_pinv_inverse() the SVD pseudo-inverse, singular values below 6 * machine eps * sigma_max
 *                       treated as zero (numpy.linalg.pinv's default tolerance).
 *
 * Return: 0, or LSVD_ERR_ARGUMENT for a NULL pointer or eps <= 0, or LSVD_REF_NOT_CONVERGED
 * when the sweep bound was reached (the result is still computed from the last sweep).
 *
 * Time: fixed bound of LSVD_SVD_MAX_SWEEPS x 15 rotations of 12-vectors (about 25,000 flops worst
 * case); typically 6 to 8 sweeps. Memory: two 6x6 matrices of stack.
 */
#ifndef LSVD_REFERENCE_H
#define LSVD_REFERENCE_H

#include "error.h"
#include "real.h"

#ifdef __cplusplus
extern "C" {
#endif

#define LSVD_SVD_MAX_SWEEPS 30
/* Errors (error.h): LSVD_ERR_ARGUMENT (NULL pointer, eps or lambda not > 0). */
#define LSVD_REF_NOT_CONVERGED (-3)

/* Matrices are flat row-major 6x6. A = W V^T with W = U diag(sigma): on return W holds the columns sigma_i u_i, V the right
 * singular vectors and sigma their norms (unsorted). */
int lsvd_svd6(const real_t A[36], real_t W[36], real_t V[36], real_t sigma[6]);

int lsvd_dlsi_inverse(const real_t J[36], real_t eps, const real_t xdot[6], real_t qdot[6]);
int lsvd_pinv_inverse(const real_t J[36], const real_t xdot[6], real_t qdot[6]);

#ifdef __cplusplus
}
#endif

#endif /* LSVD_REFERENCE_H */
