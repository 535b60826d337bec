/*
 * bus.h: the simulator's CAN bus: a bounded queue of received frames and the transports that
 * carry frames to and from it. Inside the simulator a frame is Linux SocketCAN's struct can_frame
 * for every transport; the firmware's codec has its own frame type, converted at the boundary
 * (bus_to_codec, bus_from_codec).
 *
 * Nothing here blocks but the wait for a frame that bus_poll is asked for: transports are polled
 * with non-blocking sockets, and each takes at most BUS_POLL_FRAMES frames per poll. A full
 * receive queue drops the newest frame and counts it (rx_dropped).
 *
 * A received frame carries its source in struct can_frame's __pad (BUS_SOURCE_OF): the
 * transport and its own tag of the peer that sent it, where the transport can tell its peers
 * apart (socketcand's clients), else 0 (SocketCAN). bus_answer() sends an answer to that source:
 * each transport gives it to the peer that asked where it can, else to every peer.
 */
#ifndef SIM_BUS_H
#define SIM_BUS_H

#include <linux/can.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "lsvd/codec.h"

#define BUS_QUEUE          4096
#define BUS_POLL_FRAMES    512 /* frames a transport takes per poll at most */
#define BUS_FRAME_FD       1   /* in struct can_frame's __res0: it arrived as a CAN FD frame */
#define BUS_MAX_TRANSPORTS 2
#define BUS_WAIT_SLICE_MS  5   /* several transports: the longest each waits in its turn */
#define BUS_TAG_MAX        127 /* a transport's tags of its peers: 1..BUS_TAG_MAX, 0 for none */
/* The source of a received frame, in struct can_frame's __pad: 0 none (a transport that cannot
 * tell its peers apart), else the tag of the peer and, in the high bit, the transport's index. */
#define BUS_SOURCE_OF(frame) ((frame)->__pad)

struct bus_transport;
typedef struct sim_bus sim_bus;

typedef struct bus_transport {
    const char *name;
    void *state;
    /* read what arrived into bus_receive(); wait at most timeout_ms (0: do not wait) */
    void (*poll)(struct bus_transport *t, sim_bus *bus, int timeout_ms);
    /* send a frame from the simulator to every peer */
    void (*send)(struct bus_transport *t, const struct can_frame *frame);
    /* send the answer to a frame from the peer `tag` (this transport's tag, 0: none of its
     * peers asked): to that peer and those the transport's rules add; NULL: as send() */
    void (*answer)(struct bus_transport *t, const struct can_frame *frame, unsigned tag);
    void (*close)(struct bus_transport *t);
} bus_transport;

struct sim_bus {
    struct can_frame queue[BUS_QUEUE];
    size_t head;
    size_t count;
    bus_transport transports[BUS_MAX_TRANSPORTS];
    int n_transports;
    int polling; /* the transport in its poll: the source of the frames it receives */
    uint64_t rx_frames;
    uint64_t rx_dropped;
    uint64_t tx_frames;
};

void bus_init(sim_bus *bus);
int bus_add(sim_bus *bus, const bus_transport *t);
/* transports call this for every frame they receive, from their poll; __pad: the tag of the
 * peer that sent it (1..BUS_TAG_MAX), or 0 */
void bus_receive(sim_bus *bus, const struct can_frame *frame);
/* next received frame, or false */
bool bus_next(sim_bus *bus, struct can_frame *frame);
/* Take what the transports received; wait at most timeout_ms for a frame (0: do not wait). One
 * transport sleeps in its own poll; several take turns in slices of BUS_WAIT_SLICE_MS, so that
 * none waits for another's frames longer than a slice. */
void bus_poll(sim_bus *bus, int timeout_ms);
void bus_send(sim_bus *bus, const struct can_frame *frame);
/* The answer to a received frame whose BUS_SOURCE_OF was `source`: to the peer that sent it
 * where its transport can tell, and on the other transports to the peers their rules give it. */
void bus_answer(sim_bus *bus, const struct can_frame *frame, uint8_t source);
void bus_close(sim_bus *bus);

void bus_to_codec(const struct can_frame *in, lsvd_can_frame *out);
void bus_from_codec(const lsvd_can_frame *in, struct can_frame *out);

#endif
