/* contact.c: see contact.h. */
#include "contact.h"

#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void contact_env_init(contact_env *env)
{
    memset(env, 0, sizeof *env);
}

double contact_damping_default(double k)
{
    return 2.0 * sqrt(k * CONTACT_DAMPING_MASS);
}

/* A key of an object's text: its name, how many numbers it takes, where they go and their range
 * (lo < v when lo_open, else lo <= v; v <= hi). */
typedef struct {
    const char *name;
    int count;
    double *value;
    double lo, hi;
    bool lo_open;
    bool given;
} key_spec;

/* The numbers of one key at *p (count of them, comma-separated) into the key, p past them. 0, or
 * -1 with err. */
static int parse_numbers(key_spec *key, const char **p, char *err, size_t cap)
{
    int j;
    for (j = 0; j < key->count; ++j) {
        char *end = NULL;
        double v;
        errno = 0;
        v = strtod(*p, &end);
        if (end == *p || errno != 0 || !isfinite(v) || (j < key->count - 1 && *end != ',') ||
            (*end != ',' && *end != '\0')) {
            snprintf(err, cap, "%s needs %d finite number%s", key->name, key->count,
                     key->count > 1 ? "s, comma-separated" : "");
            return -1;
        }
        if ((key->lo_open ? !(v > key->lo) : !(v >= key->lo)) || !(v <= key->hi)) {
            snprintf(err, cap, "%s %g must be in %s%g, %g]", key->name, v, key->lo_open ? "(" : "[",
                     key->lo, key->hi);
            return -1;
        }
        key->value[j] = v;
        *p = end + (j < key->count - 1 ? 1 : 0);
    }
    return 0;
}

/* KEY=VALUE[,KEY=VALUE..] at p over keys[0 .. n - 1]. 0, or -1 with err. */
static int parse_keys(const char *p, key_spec *keys, int n, char *err, size_t cap)
{
    while (*p != '\0') {
        const char *eq = strchr(p, '=');
        key_spec *key = NULL;
        int i;
        for (i = 0; eq != NULL && i < n; ++i) {
            if (strlen(keys[i].name) == (size_t)(eq - p) &&
                strncmp(keys[i].name, p, (size_t)(eq - p)) == 0) {
                key = &keys[i];
            }
        }
        if (key == NULL) {
            snprintf(err, cap, "unknown key at '%.40s'", p);
            return -1;
        }
        if (key->given) {
            snprintf(err, cap, "%s given twice", key->name);
            return -1;
        }
        key->given = true;
        p = eq + 1;
        if (parse_numbers(key, &p, err, cap) != 0) {
            return -1;
        }
        if (*p == ',') {
            ++p;
            if (*p == '\0') {
                snprintf(err, cap, "%s", "a comma at the end");
                return -1;
            }
        }
    }
    return 0;
}

/* The keys every kind shares (k, c, mu, vs) after its own, into keys[first ..]; returns the count
 * of keys. */
static int common_keys(key_spec *keys, int first, contact_object *o)
{
    const key_spec common[4] = {
        {"k", 1, &o->k, 0.0, CONTACT_K_MAX, false, false},
        {"c", 1, &o->c, 0.0, CONTACT_C_MAX, false, false},
        {"mu", 1, &o->mu, 0.0, CONTACT_MU_MAX, false, false},
        {"vs", 1, &o->v_slip, 0.0, 1.0, true, false},
    };
    memcpy(&keys[first], common, sizeof common);
    return first + 4;
}

/* A plane's keys parsed into *o. 0, or -1 with err. */
static int parse_plane(const char *p, contact_object *o, char *err, size_t cap)
{
    double z = 0.0;
    double len;
    key_spec keys[7] = {
        {"z", 1, &z, -CONTACT_COORD_MAX, CONTACT_COORD_MAX, false, false},
        {"p", 3, o->point, -CONTACT_COORD_MAX, CONTACT_COORD_MAX, false, false},
        {"n", 3, o->normal, -1e300, 1e300, false, false},
    };
    const int n = common_keys(keys, 3, o);
    if (parse_keys(p, keys, n, err, cap) != 0) {
        return -1;
    }
    if (keys[0].given == (keys[1].given || keys[2].given) || keys[1].given != keys[2].given) {
        snprintf(err, cap, "%s", "a plane needs z=Z, or p=X,Y,Z and n=NX,NY,NZ");
        return -1;
    }
    if (keys[0].given) {
        o->point[0] = o->point[1] = 0.0;
        o->point[2] = z;
        o->normal[0] = o->normal[1] = 0.0;
        o->normal[2] = 1.0;
    }
    len = sqrt(o->normal[0] * o->normal[0] + o->normal[1] * o->normal[1] +
               o->normal[2] * o->normal[2]);
    if (!(len > 0.0) || !isfinite(len)) {
        snprintf(err, cap, "%s", "the normal n must have a finite length above 0");
        return -1;
    }
    o->normal[0] /= len;
    o->normal[1] /= len;
    o->normal[2] /= len;
    o->kind = CONTACT_PLANE;
    return 0;
}

/* A box's keys parsed into *o. 0, or -1 with err. */
static int parse_box(const char *p, contact_object *o, char *err, size_t cap)
{
    key_spec keys[6] = {
        {"min", 3, o->lo, -CONTACT_COORD_MAX, CONTACT_COORD_MAX, false, false},
        {"max", 3, o->hi, -CONTACT_COORD_MAX, CONTACT_COORD_MAX, false, false},
    };
    const int n = common_keys(keys, 2, o);
    int i;
    if (parse_keys(p, keys, n, err, cap) != 0) {
        return -1;
    }
    if (!keys[0].given || !keys[1].given) {
        snprintf(err, cap, "%s", "a box needs min=X,Y,Z and max=X,Y,Z");
        return -1;
    }
    for (i = 0; i < 3; ++i) {
        if (!(o->lo[i] < o->hi[i])) {
            snprintf(err, cap, "min must be below max on every axis (axis %c: %g >= %g)", 'x' + i,
                     o->lo[i], o->hi[i]);
            return -1;
        }
    }
    o->kind = CONTACT_BOX;
    return 0;
}

int contact_parse(contact_env *env, const char *text, char *err, size_t cap)
{
    contact_object o;
    int rc;
    memset(&o, 0, sizeof o);
    o.k = CONTACT_K_DEFAULT;
    o.c = NAN; /* the default for the k in force */
    o.mu = CONTACT_MU_DEFAULT;
    o.v_slip = CONTACT_SLIP_DEFAULT;
    if (env->n >= CONTACT_MAX_OBJECTS) {
        snprintf(err, cap, "at most %d objects", CONTACT_MAX_OBJECTS);
        return -1;
    }
    if (strncmp(text, "plane:", 6) == 0) {
        rc = parse_plane(text + 6, &o, err, cap);
    } else if (strncmp(text, "box:", 4) == 0) {
        rc = parse_box(text + 4, &o, err, cap);
    } else {
        snprintf(err, cap, "%s", "an object is plane:... or box:...");
        return -1;
    }
    if (rc != 0) {
        return -1;
    }
    if (isnan(o.c)) {
        o.c = contact_damping_default(o.k);
    }
    env->objects[env->n++] = o;
    return 0;
}

int contact_add_plane(contact_env *env, double height, double k, double c, double mu)
{
    contact_object *o;
    if (env->n >= CONTACT_MAX_OBJECTS) {
        return -1;
    }
    o = &env->objects[env->n++];
    memset(o, 0, sizeof *o);
    o->kind = CONTACT_PLANE;
    o->point[2] = height;
    o->normal[2] = 1.0;
    o->k = k;
    o->c = c;
    o->mu = mu;
    o->v_slip = CONTACT_SLIP_DEFAULT;
    return 0;
}

/* The depth of p inside o along the outward normal n (written): > 0 inside, else <= 0. */
static double penetration(const contact_object *o, const double p[3], double n[3])
{
    double depth;
    int i;
    if (o->kind == CONTACT_PLANE) {
        for (i = 0; i < 3; ++i) {
            n[i] = o->normal[i];
        }
        return (o->point[0] - p[0]) * n[0] + (o->point[1] - p[1]) * n[1] +
               (o->point[2] - p[2]) * n[2];
    }
    /* a box: the nearest face, its distance and outward normal (the first of equal ones) */
    depth = INFINITY;
    n[0] = n[1] = n[2] = 0.0;
    for (i = 0; i < 3; ++i) {
        const double below = p[i] - o->lo[i]; /* to the face of normal -e_i */
        const double above = o->hi[i] - p[i]; /* to the face of normal +e_i */
        if (below < depth) {
            depth = below;
            n[0] = n[1] = n[2] = 0.0;
            n[i] = -1.0;
        }
        if (above < depth) {
            depth = above;
            n[0] = n[1] = n[2] = 0.0;
            n[i] = 1.0;
        }
    }
    return depth;
}

void contact_eval(const contact_env *env, const double p[3], const double v[3], contact_result *out)
{
    int m;
    int i;
    out->force[0] = out->force[1] = out->force[2] = 0.0;
    out->depth = 0.0;
    out->touching = 0;
    for (m = 0; m < env->n && m < CONTACT_MAX_OBJECTS; ++m) {
        const contact_object *o = &env->objects[m];
        double n[3];
        const double d = penetration(o, p, n);
        double vn;
        double vt[3];
        double speed;
        double normal;
        if (!(d > 0.0)) {
            continue;
        }
        out->touching += 1;
        out->depth = d > out->depth ? d : out->depth;
        vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2]; /* -d', the rate of separation */
        normal = o->k * d - o->c * vn;
        normal = normal > 0.0 ? normal : 0.0; /* pushes, never pulls */
        for (i = 0; i < 3; ++i) {
            vt[i] = v[i] - vn * n[i];
        }
        speed = sqrt(vt[0] * vt[0] + vt[1] * vt[1] + vt[2] * vt[2]);
        speed = speed > o->v_slip ? speed : o->v_slip;
        for (i = 0; i < 3; ++i) {
            out->force[i] += normal * n[i] - o->mu * normal * vt[i] / speed;
        }
    }
}
