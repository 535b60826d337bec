/* node_internal.h: what node.c, od.c and sdo.c share inside the firmware (not a public API). */
#ifndef LSVD_NODE_INTERNAL_H
#define LSVD_NODE_INTERNAL_H

#include "lsvd/node.h"

/* node.c: queue one of the node's own frames (heartbeat, EMCY, PDOs) for lsvd_node_pop (dropped
 * and counted in out_dropped when its queue is full). */
void lsvd_node_send(lsvd_node *node, const lsvd_can_frame *frame);
/* node.c: queue an SDO answer, popped after the node's own frames (dropped and counted in
 * sdo_dropped when its queue is full). */
void lsvd_node_send_sdo(lsvd_node *node, const lsvd_can_frame *frame);
/* node.c: the heartbeat's next time after a change of 0x1017. */
void lsvd_node_heartbeat_changed(lsvd_node *node);

/* sdo.c: one request on 0x600 + node id, and the timeout of a segmented transfer. */
void lsvd_sdo_request(lsvd_node *node, const lsvd_can_frame *frame);
void lsvd_sdo_process(lsvd_node *node);

/* od.c: the mapping entry (index << 16 | sub << 8 | bits) of signal s of a PDO's message. */
uint32_t lsvd_od_pdo_mapping(lsvd_msg_kind kind, int s);

#endif
