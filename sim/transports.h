/*
 * transports.h: the --can arguments opened as the bus's transports, and the ready line.
 *
 * "socketcand:HOST:PORT[:BUS]" serves socketcand (PORT 0: any free port),
 * "socketcand-client:HOST:PORT[:BUS]" joins the bus of a socketcand server as one of its clients
 * (lsvd-bus, another simulator's server, the socketcand daemon), "socketcan:IFNAME" opens a
 * SocketCAN interface. Every transport is opened before anything runs; once all are, one
 * JSON line goes to standard error, which programs starting the simulator wait for:
 *
 *   {"ready":true,"node_id":1,"transports":[{"kind":"socketcand","host":"127.0.0.1",
 *    "port":40123,"channel":"vcan0"},{"kind":"socketcan","channel":"vcan0"}]}
 *
 * (a socketcand-client transport: kind "socketcand-client", with the host and port it joined)
 */
#ifndef SIM_TRANSPORTS_H
#define SIM_TRANSPORTS_H

#include <stddef.h>

#include "bus.h"
#include "settings.h"

#define TRANSPORTS_OK      0
#define TRANSPORTS_USAGE   2 /* a malformed --can argument or an unknown host: message in err */
#define TRANSPORTS_RUNTIME 4 /* the transport could not be opened: message in err */

/* Opens st->can[0 .. st->n_can - 1] into bus (bus_init() done); prints a line per transport
 * unless st->quiet, then (with any) the ready line. On failure the transports opened so far stay in bus
 * (bus_close() closes them). */
int transports_open(const settings *st, sim_bus *bus, char *err, size_t err_len);

#endif
