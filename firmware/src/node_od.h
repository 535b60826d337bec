/* node_od.h: the node's binding of its object dictionary (od.h) to the values of its services
 * and its controller (node_od.c), and the robot download's staged set (node_robot.c), for the
 * node's SDO server (node.c). Not a public API. */
#ifndef LSVD_NODE_OD_H
#define LSVD_NODE_OD_H

#include <string.h>

#include "lsvd/node.h"

/* The dictionary of *node as an lsvd_od, checked against its NMT state of now. */
lsvd_od lsvd_node_od(lsvd_node *node);

/* The REAL32 bits of x (rounded to float), and the value of REAL32 bits. O(1). */
static inline uint32_t lsvd_real32_bits(real_t x)
{
    const float f = (float)x;
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}

static inline real_t lsvd_real32_value(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return (real_t)f;
}

/* The robot download (node_robot.c). Pointers non-NULL, unchecked. */
/* The staged set *g describes robot (finished), with the identity as its mount: in use, no
 * refusal; g->loads is left as it was. O(1). */
void lsvd_node_geometry_stage(lsvd_node_geometry *g, const lsvd_robot *robot);
/* The value of an entry of 0x2300-0x230C (its field F_GEOM_*), as the bits of its type. O(1). */
uint32_t lsvd_node_geometry_value(const lsvd_node *node, const lsvd_od_entry *e);
/* Store a checked write of an entry of 0x2300-0x230C (od.h's store): a staged value, or the
 * commit of the staged set. Returns 0 or the abort code of a refusal (node.h,
 * lsvd_node_od_write). O(1): the commit runs lsvd_robot_finish and lsvd_controller_init once. */
uint32_t lsvd_node_geometry_store(lsvd_node *node, const lsvd_od_entry *e, uint32_t raw);

#endif
