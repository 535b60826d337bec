/* node_od.h: the node's binding of its object dictionary (od.h) to the values of its services
 * and its controller (node_od.c), for the node's SDO server (node.c). Not a public API. */
#ifndef LSVD_NODE_OD_H
#define LSVD_NODE_OD_H

#include "lsvd/node.h"

/* The dictionary of *node as an lsvd_od, checked against its NMT state of now. */
lsvd_od lsvd_node_od(lsvd_node *node);

#endif
