/* path.c: the paper's target paths. See lsvd/path.h. */
#include "lsvd/path.h"

#include <stddef.h>

#define PI_R LSVD_R(3.14159265358979323846)

void lsvd_path_paper(lsvd_path *path)
{
    path->velocity[0] = LSVD_R(0.05);
    path->velocity[1] = LSVD_R(0.2);
    path->velocity[2] = LSVD_R(0.2);
    path->omega = PI_R / LSVD_R(2.0);
    path->from_rest = false;
}

void lsvd_path_zebra(lsvd_path *path)
{
    path->velocity[0] = LSVD_R(0.01);
    path->velocity[1] = LSVD_R(0.05);
    path->velocity[2] = LSVD_R(0.05);
    path->omega = PI_R / LSVD_R(5.0);
    path->from_rest = false;
}

real_t lsvd_path_period(const lsvd_path *path, real_t dt)
{
    return LSVD_R(2.0) * PI_R / (path->omega * dt);
}

/* p and v at t, and a when a is not NULL (one sincos for all three) */
static void path_at(const lsvd_path *path, real_t t, const real_t p0[3], real_t p[3], real_t v[3],
                    real_t a[3])
{
    real_t sn;
    real_t cs;
    lsvd_sincos(path->omega * t, &sn, &cs);
    const real_t s = (path->from_rest ? LSVD_R(1.0) - cs : sn) / path->omega;
    const real_t c = path->from_rest ? sn : cs;
    int k;
    for (k = 0; k < 3; ++k) {
        p[k] = p0[k] + path->velocity[k] * s;
        v[k] = path->velocity[k] * c;
    }
    if (a != NULL) {
        /* dv/dt: d/dt cos = -omega sin, d/dt sin = omega cos */
        const real_t d = path->from_rest ? path->omega * cs : -(path->omega * sn);
        for (k = 0; k < 3; ++k) {
            a[k] = path->velocity[k] * d;
        }
    }
}

void lsvd_path_eval(const lsvd_path *path, real_t t, const real_t p0[3], real_t p[3], real_t v[3])
{
    path_at(path, t, p0, p, v, NULL);
}

void lsvd_path_eval_accel(const lsvd_path *path, real_t t, const real_t p0[3], real_t p[3],
                          real_t v[3], real_t a[3])
{
    path_at(path, t, p0, p, v, a);
}
