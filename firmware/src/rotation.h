/*
 * rotation.h: the products with the structured kinematics' constant rotations that pose.c (the
 * forward map) and ik.c (its inverse) share (internal, not installed).
 *
 * Matrices by columns (A[j] is column j). A constant rotation (robot.h, lsvd_constant_rotation)
 * that is a signed permutation moves and negates columns, no products; any other costs a full
 * 3x3 product (27 *, 18 +). static inline: each module its own copy, no call. Memory: no state.
 */
#ifndef LSVD_ROTATION_H
#define LSVD_ROTATION_H

#include "lsvd/robot.h"

/* out = A M for a constant rotation M */
static inline void rotation_times_constant(real_t A[3][3], const lsvd_constant_rotation *M,
                                           real_t out[3][3])
{
    int r;
    int j;
    if (M->is_permutation) {
        for (j = 0; j < 3; ++j) {
            const real_t *col = A[M->perm[j]];
            if (M->negate[j]) {
                for (r = 0; r < 3; ++r) {
                    out[j][r] = -col[r];
                }
            } else {
                for (r = 0; r < 3; ++r) {
                    out[j][r] = col[r];
                }
            }
        }
        return;
    }
    for (j = 0; j < 3; ++j) {
        for (r = 0; r < 3; ++r) {
            out[j][r] = A[0][r] * M->m[0][j] + A[1][r] * M->m[1][j] + A[2][r] * M->m[2][j];
        }
    }
}

/* A = Rz(t) by columns, from c = cos t and s = sin t: no flops */
static inline void rotation_z(real_t c, real_t s, real_t A[3][3])
{
    A[0][0] = c;
    A[0][1] = s;
    A[0][2] = LSVD_R(0.0);
    A[1][0] = -s;
    A[1][1] = c;
    A[1][2] = LSVD_R(0.0);
    A[2][0] = LSVD_R(0.0);
    A[2][1] = LSVD_R(0.0);
    A[2][2] = LSVD_R(1.0);
}

#endif /* LSVD_ROTATION_H */
