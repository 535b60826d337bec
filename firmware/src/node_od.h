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

/* The robot the staged set *g describes, into *robot: the one function that builds it (the
 * commit's). Returns LSVD_OK, or the code of the refusal with the SDO abort code that says it in
 * *abort. O(1). */
int lsvd_node_geometry_robot(const lsvd_node_geometry *g, lsvd_robot *robot, uint32_t *abort);
/* The value of a stored entry of the robot download (0x2301:1-2, 0x2302-0x230C) in the set *g,
 * as the bits of its type. O(1). */
uint32_t lsvd_node_geometry_raw(const lsvd_node_geometry *g, const lsvd_od_entry *e);

/* The stored parameters (node_store.c). Pointers non-NULL, unchecked. */
/* Reset communication: the communication objects' values of power-on (the PDO mappings, 0x1014,
 * 0x1016, 0x1017, 0x1019, 0x1029), the next heartbeat a period from now. O(1). */
void lsvd_node_reset_communication(lsvd_node *node);
/* A node just started: its power-on set is the defaults' block. O(entries). */
void lsvd_node_store_init(lsvd_node *node);
/* 0x1010:1 or 0x1011:1 written with raw: for its signature (LSVD_STORE_SAVE, _LOAD) the block
 * waits to be written (lsvd_node_store_pending) and the answer with it: LSVD_OD_DEFERRED; another
 * value: LSVD_SDO_ABORT_STORE. O(1). */
uint32_t lsvd_node_store_request(lsvd_node *node, uint32_t signature, uint32_t raw);
/* What of the power-on set (node->stored) a reset applies over the defaults */
enum { LSVD_NODE_APPLY_SETTINGS = 1, LSVD_NODE_APPLY_COMMUNICATION = 2 };
/* NMT reset node (the settings, over the power-on configuration with the robot in use) or the
 * boot after a reset (the communication objects, over their defaults): a part the checks refuse
 * leaves the defaults of that part, with EMCY 0x5530 (counted in stored_refused). O(entries^2). */
void lsvd_node_apply_stored(lsvd_node *node, int part);

#endif
