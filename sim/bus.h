/*
 * bus.h: the simulator's CAN bus: a bounded queue of received frames and the transports that
 * carry frames to and from it. Inside the simulator a frame is Linux SocketCAN's struct can_frame
 * for every transport; the firmware's codec has its own frame type, converted at the boundary
 * (bus_to_codec, bus_from_codec).
 *
 * Nothing here blocks: transports are polled with non-blocking sockets, and each takes at most
 * BUS_POLL_FRAMES frames per poll. A full receive queue drops the newest frame and counts it
 * (rx_dropped).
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

struct bus_transport;
typedef struct sim_bus sim_bus;

typedef struct bus_transport {
    const char *name;
    void *state;
    /* read what arrived into bus_receive(); wait at most timeout_ms (0: do not wait) */
    void (*poll)(struct bus_transport *t, sim_bus *bus, int timeout_ms);
    /* send a frame from the simulator to every peer */
    void (*send)(struct bus_transport *t, const struct can_frame *frame);
    void (*close)(struct bus_transport *t);
} bus_transport;

struct sim_bus {
    struct can_frame queue[BUS_QUEUE];
    size_t head;
    size_t count;
    bus_transport transports[BUS_MAX_TRANSPORTS];
    int n_transports;
    uint64_t rx_frames;
    uint64_t rx_dropped;
    uint64_t tx_frames;
};

void bus_init(sim_bus *bus);
int bus_add(sim_bus *bus, const bus_transport *t);
/* transports call this for every frame they receive */
void bus_receive(sim_bus *bus, const struct can_frame *frame);
/* next received frame, or false */
bool bus_next(sim_bus *bus, struct can_frame *frame);
void bus_poll(sim_bus *bus, int timeout_ms);
void bus_send(sim_bus *bus, const struct can_frame *frame);
void bus_close(sim_bus *bus);

void bus_to_codec(const struct can_frame *in, lsvd_can_frame *out);
void bus_from_codec(const lsvd_can_frame *in, struct can_frame *out);

#endif
