/* bus.c: see bus.h. */
#include "bus.h"

#include <string.h>

#include "cycles.h"

void bus_init(sim_bus *bus)
{
    memset(bus, 0, sizeof *bus);
}

int bus_add(sim_bus *bus, const bus_transport *t)
{
    if (bus->n_transports >= BUS_MAX_TRANSPORTS) {
        return -1;
    }
    bus->transports[bus->n_transports++] = *t;
    return 0;
}

void bus_receive(sim_bus *bus, const struct can_frame *frame)
{
    bus->rx_frames += 1;
    if (bus->count == BUS_QUEUE) {
        bus->rx_dropped += 1;
        return;
    }
    {
        struct can_frame *f = &bus->queue[(bus->head + bus->count) % BUS_QUEUE];
        *f = *frame;
        if (BUS_SOURCE_OF(f) != 0) {
            BUS_SOURCE_OF(f) = (uint8_t)((BUS_SOURCE_OF(f) & BUS_TAG_MAX) | bus->polling << 7);
        }
    }
    bus->count += 1;
}

bool bus_next(sim_bus *bus, struct can_frame *frame)
{
    if (bus->count == 0) {
        return false;
    }
    *frame = bus->queue[bus->head];
    bus->head = (bus->head + 1) % BUS_QUEUE;
    bus->count -= 1;
    return true;
}

void bus_poll(sim_bus *bus, int timeout_ms)
{
    const double until = monotonic_seconds() + timeout_ms / 1e3;
    const uint64_t before = bus->rx_frames;
    int wait = timeout_ms;
    for (;;) {
        int i;
        for (i = 0; i < bus->n_transports; ++i) {
            const int slice =
                bus->n_transports > 1 && wait > BUS_WAIT_SLICE_MS ? BUS_WAIT_SLICE_MS : wait;
            bus->polling = i;
            bus->transports[i].poll(&bus->transports[i], bus, i == 0 ? slice : 0);
        }
        bus->polling = 0;
        if (bus->n_transports < 2 || bus->rx_frames != before) {
            return; /* one transport sleeps in its own poll; or a frame came */
        }
        wait = (int)((until - monotonic_seconds()) * 1e3 + 0.999);
        if (wait <= 0) {
            return;
        }
    }
}

void bus_send(sim_bus *bus, const struct can_frame *frame)
{
    int i;
    bus->tx_frames += 1;
    for (i = 0; i < bus->n_transports; ++i) {
        bus->transports[i].send(&bus->transports[i], frame);
    }
}

void bus_answer(sim_bus *bus, const struct can_frame *frame, uint8_t source)
{
    int i;
    bus->tx_frames += 1;
    for (i = 0; i < bus->n_transports; ++i) {
        bus_transport *t = &bus->transports[i];
        const unsigned tag = source != 0 && source >> 7 == i ? source & BUS_TAG_MAX : 0u;
        if (t->answer != NULL) {
            t->answer(t, frame, tag);
        } else {
            t->send(t, frame);
        }
    }
}

void bus_close(sim_bus *bus)
{
    int i;
    for (i = 0; i < bus->n_transports; ++i) {
        bus->transports[i].close(&bus->transports[i]);
    }
    bus->n_transports = 0;
}

void bus_to_codec(const struct can_frame *in, lsvd_can_frame *out)
{
    memset(out, 0, sizeof *out);
    out->id = in->can_id & CAN_SFF_MASK;
    out->len = in->can_dlc > 8 ? 8 : in->can_dlc;
    memcpy(out->data, in->data, out->len);
}

void bus_from_codec(const lsvd_can_frame *in, struct can_frame *out)
{
    memset(out, 0, sizeof *out);
    out->can_id = in->id & CAN_SFF_MASK;
    out->can_dlc = in->len;
    memcpy(out->data, in->data, in->len);
}
