/*
 * contact.h: the simulated robot's surroundings, planes and axis-aligned boxes in the world frame
 * that push back on the tool point where it penetrates them.
 *
 * An object has a normal stiffness k (N/m), a normal damping c (N s/m), a Coulomb friction
 * coefficient mu and a slip speed v_s (m/s). Where the tool point p moving at v is inside an object
 * by a depth d along the object's outward unit normal n (a plane through p0: d = (p0 - p) . n; a
 * box: the least distance from p to a face, n that face's outward normal), the normal force is
 *
 *     N = max(0, k d + c d'),   d' = -v . n, the rate of penetration,
 *
 * so a contact pushes and never pulls (one that separates faster than k d / c pushes nothing), and
 * the friction opposes the sliding velocity v_t = v - (v . n) n, regularised below v_s:
 *
 *     F_t = -mu N v_t / max(|v_t|, v_s),
 *
 * viscous below the slip speed, Coulomb's mu N at and above it, never more than mu N. The contact
 * force is F = N n + F_t, at the tool point; the forces of several objects add. Outside every
 * object F = 0. Defaults: a stiff table, k = CONTACT_K_DEFAULT, damped critically for a tool of
 * CONTACT_DAMPING_MASS on that spring (c = 2 sqrt(k m)), mu = CONTACT_MU_DEFAULT, v_s =
 * CONTACT_SLIP_DEFAULT.
 *
 * Time: constant per object, at most CONTACT_MAX_OBJECTS of them. Memory: the caller's
 * contact_env (a fixed array), no heap, no state between calls.
 *
 * Integration: contact_env_init(), then contact_parse() per --contact text (or contact_add_plane),
 * then contact_eval() each sample with the tool point and its velocity in the world frame (the
 * plant: sim/plant.h); the result's force goes to the force sensor (sim/ftsensor.h).
 */
#ifndef SIM_CONTACT_H
#define SIM_CONTACT_H

#include <stddef.h>

#define CONTACT_MAX_OBJECTS  8    /* --contact given at most this many times */
#define CONTACT_K_DEFAULT    5e4  /* N/m: a stiff table */
#define CONTACT_DAMPING_MASS 1.0  /* kg: the default damping is critical for this mass */
#define CONTACT_MU_DEFAULT   0.3  /* Coulomb friction coefficient */
#define CONTACT_SLIP_DEFAULT 1e-3 /* m/s: the friction is viscous below this sliding speed */
#define CONTACT_COORD_MAX    1e3  /* m: the largest coordinate of a point, a box's corners */
#define CONTACT_K_MAX        1e9  /* N/m */
#define CONTACT_C_MAX        1e7  /* N s/m */
#define CONTACT_MU_MAX       10.0 /* friction coefficients up to it */
#define CONTACT_ERROR_LEN    160  /* room for contact_parse's message */

typedef enum { CONTACT_PLANE, CONTACT_BOX } contact_kind;

typedef struct {
    contact_kind kind;
    double point[3];  /* plane: a point on it, m */
    double normal[3]; /* plane: its outward unit normal (out of the solid, into free space) */
    double lo[3];     /* box: the corner of least coordinates, m */
    double hi[3];     /* box: the corner of largest coordinates, m; hi > lo on every axis */
    double k;         /* normal stiffness, N/m, >= 0 */
    double c;         /* normal damping, N s/m, >= 0 */
    double mu;        /* Coulomb friction coefficient, >= 0 */
    double v_slip;    /* slip speed of the regularised friction, m/s, > 0 */
} contact_object;

typedef struct {
    contact_object objects[CONTACT_MAX_OBJECTS];
    int n; /* objects in use, 0 .. CONTACT_MAX_OBJECTS */
} contact_env;

/* One sample's contact, in the world frame. */
typedef struct {
    double force[3]; /* F, the sum over the objects, N (0 outside every object) */
    double depth;    /* the deepest penetration of the tool point into an object, m (0: none) */
    int touching;    /* objects the tool point is inside */
} contact_result;

/* No objects. */
void contact_env_init(contact_env *env);

/* The default damping of a stiffness k (N/m, >= 0): 2 sqrt(k CONTACT_DAMPING_MASS), N s/m. */
double contact_damping_default(double k);

/*
 * One object from its text, added to env:
 *   plane:z=Z[,k=K][,c=C][,mu=MU][,vs=VS]           the horizontal plane z = Z, solid below
 *   plane:p=X,Y,Z,n=NX,NY,NZ[,k=..][,c=..][,mu=..][,vs=..]  the plane through p, normal n (any
 *                                                   length but zero; normalised), solid behind it
 *   box:min=X,Y,Z,max=X,Y,Z[,k=..][,c=..][,mu=..][,vs=..]  the solid box between the corners
 * in m, N/m, N s/m and m/s; keys in any order, each at most once; c not given: the default for
 * the object's k. Returns 0, or -1 with err (cap bytes) saying what was wrong, env unchanged:
 * an unknown kind or key, a key twice or missing, a value that is not a finite number, out of
 * its range (coordinates within CONTACT_COORD_MAX, 0 <= k <= CONTACT_K_MAX, 0 <= c <=
 * CONTACT_C_MAX, 0 <= mu <= CONTACT_MU_MAX, 0 < vs <= 1), a zero normal, a box with min >= max
 * on an axis, or env full (CONTACT_MAX_OBJECTS).
 */
int contact_parse(contact_env *env, const char *text, char *err, size_t cap);

/* The horizontal plane z = height (m), solid below, stiffness k (N/m), damping c (N s/m), friction
 * mu, added to env. Returns 0, or -1 when env is full. */
int contact_add_plane(contact_env *env, double height, double k, double c, double mu);

/*
 * The contact force on the tool point p (m) moving at v (m/s), both in the world frame, into *out:
 * the force law above summed over env's objects. Every field of *out written. No checks; p and v
 * finite. Time: constant per object. Memory: stack only.
 */
void contact_eval(const contact_env *env, const double p[3], const double v[3],
                  contact_result *out);

#endif
