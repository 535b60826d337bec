/* reference.c: Jacobi SVD, DLSI (eq. 16/17), the SVD pseudo-inverse, damped least squares with a
 * fixed or a KDL-scheduled lambda and singular-value filtering. See lsvd/reference.h. */
#include "lsvd/reference.h"

#include <stdbool.h>
#include <stddef.h>

#ifndef LSVD_PRODUCT /* the comparison solvers: none in the product build */

int lsvd_svd6(const real_t A[36], real_t W[36], real_t V[36], real_t sigma[6])
{
    int i;
    int j;
    int p;
    int q;
    int sweep;
    for (i = 0; i < 6; ++i) {
        for (j = 0; j < 6; ++j) {
            W[6 * i + j] = A[6 * i + j];
            V[6 * i + j] = (i == j) ? LSVD_R(1.0) : LSVD_R(0.0);
        }
    }
    int converged = 0;
    for (sweep = 0; sweep < LSVD_SVD_MAX_SWEEPS && !converged; ++sweep) {
        converged = 1;
        for (p = 0; p < 5; ++p) {
            for (q = p + 1; q < 6; ++q) {
                real_t alpha = LSVD_R(0.0);
                real_t beta = LSVD_R(0.0);
                real_t gamma = LSVD_R(0.0);
                for (i = 0; i < 6; ++i) {
                    alpha += W[6 * i + p] * W[6 * i + p];
                    beta += W[6 * i + q] * W[6 * i + q];
                    gamma += W[6 * i + p] * W[6 * i + q];
                }
                if (gamma == LSVD_R(0.0) ||
                    lsvd_fabs(gamma) <= LSVD_EPSILON * lsvd_sqrt(alpha * beta)) {
                    continue;
                }
                converged = 0;
                /* the rotation that makes columns p and q orthogonal */
                const real_t zeta = (beta - alpha) / (LSVD_R(2.0) * gamma);
                const real_t t = lsvd_copysign(LSVD_R(1.0), zeta) /
                                 (lsvd_fabs(zeta) + lsvd_sqrt(LSVD_R(1.0) + zeta * zeta));
                const real_t c = LSVD_R(1.0) / lsvd_sqrt(LSVD_R(1.0) + t * t);
                const real_t s = c * t;
                for (i = 0; i < 6; ++i) {
                    const real_t wp = W[6 * i + p];
                    const real_t wq = W[6 * i + q];
                    W[6 * i + p] = c * wp - s * wq;
                    W[6 * i + q] = s * wp + c * wq;
                    const real_t vp = V[6 * i + p];
                    const real_t vq = V[6 * i + q];
                    V[6 * i + p] = c * vp - s * vq;
                    V[6 * i + q] = s * vp + c * vq;
                }
            }
        }
    }
    for (j = 0; j < 6; ++j) {
        real_t n = LSVD_R(0.0);
        for (i = 0; i < 6; ++i) {
            n += W[6 * i + j] * W[6 * i + j];
        }
        sigma[j] = lsvd_sqrt(n);
    }
    return converged ? LSVD_OK : LSVD_NOT_CONVERGED;
}

/* qdot = sum_j V_j (W_j^T xdot) / (sigma_j^2 + lambda^2) over the kept columns; with W_j =
 * sigma_j u_j this is sum_j sigma_j / (sigma_j^2 + lambda^2) v_j u_j^T xdot, eq. (17). */
static void combine(const real_t W[36], const real_t V[36], const real_t sigma[6], real_t lambda_sq,
                    real_t cutoff, const real_t xdot[6], real_t qdot[6])
{
    int i;
    int j;
    for (i = 0; i < 6; ++i) {
        qdot[i] = LSVD_R(0.0);
    }
    for (j = 0; j < 6; ++j) {
        if (!(sigma[j] > cutoff)) {
            continue;
        }
        real_t proj = LSVD_R(0.0);
        for (i = 0; i < 6; ++i) {
            proj += W[6 * i + j] * xdot[i];
        }
        const real_t k = proj / (sigma[j] * sigma[j] + lambda_sq);
        for (i = 0; i < 6; ++i) {
            qdot[i] += k * V[6 * i + j];
        }
    }
}

/* As combine(), with a damping of its own per column: column j adds V_j (W_j^T xdot) /
 * (sigma_j^2 + lambda_sq[j]); an undamped one (lambda_sq[j] == 0) only when sigma_j > cutoff, a
 * damped one whenever sigma_j > 0 (a zero column adds nothing). */
static void combine_each(const real_t W[36], const real_t V[36], const real_t sigma[6],
                         const real_t lambda_sq[6], real_t cutoff, const real_t xdot[6],
                         real_t qdot[6])
{
    int i;
    int j;
    for (i = 0; i < 6; ++i) {
        qdot[i] = LSVD_R(0.0);
    }
    for (j = 0; j < 6; ++j) {
        const real_t keep = lambda_sq[j] > LSVD_R(0.0) ? LSVD_R(0.0) : cutoff;
        if (!(sigma[j] > keep)) {
            continue;
        }
        real_t proj = LSVD_R(0.0);
        for (i = 0; i < 6; ++i) {
            proj += W[6 * i + j] * xdot[i];
        }
        const real_t k = proj / (sigma[j] * sigma[j] + lambda_sq[j]);
        for (i = 0; i < 6; ++i) {
            qdot[i] += k * V[6 * i + j];
        }
    }
}

/* The damping of the schedule both KDL's solver and singular-value filtering use:
 * (1 - (sigma_min / eps)^2) lambda^2 for sigma_min < eps, else 0. */
static real_t scheduled(real_t smin, real_t eps, real_t lambda)
{
    const real_t r = smin / eps;
    return smin < eps ? (LSVD_R(1.0) - r * r) * lambda * lambda : LSVD_R(0.0);
}

static bool positive_finite(real_t x)
{
    return x > LSVD_R(0.0) && lsvd_isfinite(x);
}

static real_t smallest(const real_t sigma[6])
{
    real_t m = sigma[0];
    int j;
    for (j = 1; j < 6; ++j) {
        if (sigma[j] < m) {
            m = sigma[j];
        }
    }
    return m;
}

static real_t largest(const real_t sigma[6])
{
    real_t m = sigma[0];
    int j;
    for (j = 1; j < 6; ++j) {
        if (sigma[j] > m) {
            m = sigma[j];
        }
    }
    return m;
}

int lsvd_dlsi_inverse(const real_t J[36], real_t eps, const real_t xdot[6], real_t qdot[6])
{
    real_t W[36];
    real_t V[36];
    real_t sigma[6];
    if (J == NULL || xdot == NULL || qdot == NULL || !(eps > LSVD_R(0.0))) {
        return LSVD_ERR_ARGUMENT;
    }
    const int rc = lsvd_svd6(J, W, V, sigma);
    const real_t smin = smallest(sigma);
    /* eq. (16): lambda^2 = 0 if sigma_min >= eps, else eps^2 - sigma_min^2 */
    const real_t lambda_sq = smin >= eps ? LSVD_R(0.0) : eps * eps - smin * smin;
    /* with lambda > 0 a zero singular value contributes nothing; without, none is below eps */
    combine(W, V, sigma, lambda_sq, LSVD_R(0.0), xdot, qdot);
    return rc;
}

int lsvd_pinv_inverse(const real_t J[36], const real_t xdot[6], real_t qdot[6])
{
    real_t W[36];
    real_t V[36];
    real_t sigma[6];
    if (J == NULL || xdot == NULL || qdot == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    const int rc = lsvd_svd6(J, W, V, sigma);
    (void)lsvd_pinv_svd(W, V, sigma, xdot, qdot);
    return rc;
}

int lsvd_wdls_inverse(const real_t J[36], real_t lambda, const real_t xdot[6], real_t qdot[6])
{
    real_t W[36];
    real_t V[36];
    real_t sigma[6];
    if (J == NULL || xdot == NULL || qdot == NULL || !(lambda > LSVD_R(0.0)) ||
        !lsvd_isfinite(lambda)) {
        return LSVD_ERR_ARGUMENT;
    }
    const int rc = lsvd_svd6(J, W, V, sigma);
    /* lambda > 0: every singular value contributes sigma / (sigma^2 + lambda^2), bounded */
    combine(W, V, sigma, lambda * lambda, LSVD_R(0.0), xdot, qdot);
    return rc;
}

int lsvd_wdls_kdl_inverse(const real_t J[36], real_t lambda, real_t eps, const real_t xdot[6],
                          real_t qdot[6])
{
    real_t W[36];
    real_t V[36];
    real_t sigma[6];
    real_t lambda_sq[6];
    int j;
    if (J == NULL || xdot == NULL || qdot == NULL || !positive_finite(lambda) ||
        !positive_finite(eps)) {
        return LSVD_ERR_ARGUMENT;
    }
    const int rc = lsvd_svd6(J, W, V, sigma);
    /* KDL: one damping, from sigma_min, for every singular value below eps; the others exact */
    const real_t damping = scheduled(smallest(sigma), eps, lambda);
    for (j = 0; j < 6; ++j) {
        lambda_sq[j] = sigma[j] < eps ? damping : LSVD_R(0.0);
    }
    /* undamped columns are at least eps > 0: no cut-off needed */
    combine_each(W, V, sigma, lambda_sq, LSVD_R(0.0), xdot, qdot);
    return rc;
}

int lsvd_svf_inverse(const real_t J[36], real_t eps, real_t lambda_max, const real_t xdot[6],
                     real_t qdot[6])
{
    real_t W[36];
    real_t V[36];
    real_t sigma[6];
    real_t lambda_sq[6];
    int j;
    int jmin = 0;
    if (J == NULL || xdot == NULL || qdot == NULL || !positive_finite(eps) ||
        !positive_finite(lambda_max)) {
        return LSVD_ERR_ARGUMENT;
    }
    const int rc = lsvd_svd6(J, W, V, sigma);
    for (j = 0; j < 6; ++j) {
        lambda_sq[j] = LSVD_R(0.0);
        jmin = sigma[j] < sigma[jmin] ? j : jmin;
    }
    /* the smallest singular value alone is damped; the others as the pseudo-inverse has them */
    lambda_sq[jmin] = scheduled(sigma[jmin], eps, lambda_max);
    combine_each(W, V, sigma, lambda_sq, LSVD_R(6.0) * LSVD_EPSILON * largest(sigma), xdot, qdot);
    return rc;
}

int lsvd_pinv_svd(const real_t W[36], const real_t V[36], const real_t sigma[6],
                  const real_t xdot[6], real_t qdot[6])
{
    if (W == NULL || V == NULL || sigma == NULL || xdot == NULL || qdot == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    combine(W, V, sigma, LSVD_R(0.0), LSVD_R(6.0) * LSVD_EPSILON * largest(sigma), xdot, qdot);
    return LSVD_OK;
}

#endif /* LSVD_PRODUCT */
