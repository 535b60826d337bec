/*
 * socketcand_client.h: the simulator as a client of a socketcand server (raw mode, TCP, ASCII),
 * so that several simulated nodes and several python-can clients share one bus: a bus server
 * (lsvd-bus, another lsvd-sim's socketcand server, or the real socketcand daemon) relays every
 * frame to every client but its sender.
 *
 * The protocol's client side, as python-can's socketcand interface speaks it: the server says
 * "< hi >", the client sends "< open CHANNEL >", the server "< ok >", the client "< rawmode >",
 * the server "< ok >"; then frames go both ways, "< send ID LEN B0 B1 .. >" from the client,
 * "< frame ID SECS.USECS DATA >" from the server (ID of 3 hex digits a standard frame, more an
 * extended one; DATA one hex string, empty for no data). "< error ... >" (an error frame of the
 * server's bus) is counted and not passed on; any other command is counted as a bad line.
 *
 * Bounds, whatever the server does (so that it cannot starve the control loop):
 *   - every socket operation is non-blocking; a poll waits at most the time it is given;
 *   - per poll at most BUS_POLL_FRAMES frames are taken and at most SCC_RX_BYTES read; what is
 *     left waits (TCP flow control slows the server);
 *   - a command longer than LINE_MAX_CHARS is dropped and counted, and a '<' always starts a new
 *     command, so a malformed or endless line never swallows the next one;
 *   - the send queue holds at most SCC_TX_BYTES; beyond, a frame is dropped and counted, as a
 *     full transmit queue of a CAN controller drops it.
 * Opening connects and completes the handshake within SCC_OPEN_TIMEOUT_S, before the control loop
 * runs; while nothing listens yet (a server started at the same time) it tries again every
 * SCC_OPEN_RETRY_MS. When the server closes the connection, or a handshake does not complete within
 * SCC_HANDSHAKE_TIMEOUT_S, the node is off the bus (its frames are dropped and counted) and the
 * client connects again every SCC_RETRY_S, from the poll, without blocking: the node rejoins
 * the bus when the server is back. Time: each poll and send is O(the bytes it moves); memory:
 * one client of fixed size, allocated at open.
 */
#ifndef SIM_SOCKETCAND_CLIENT_H
#define SIM_SOCKETCAND_CLIENT_H

#include <stddef.h>
#include <stdint.h>

#include "bus.h"

#define SCC_RX_BYTES            4096
#define SCC_TX_BYTES            16384
#define SCC_OPEN_TIMEOUT_S      5.0 /* the first connection and handshake, at open */
#define SCC_OPEN_RETRY_MS       100 /* at open, nothing listening: the next connect() */
#define SCC_HANDSHAKE_TIMEOUT_S 5.0 /* a later connection's, from its connect() */
#define SCC_RETRY_S             1.0 /* off the bus: the next connect() this much later */

typedef struct {
    const char *host;    /* an IPv4 address or a host name (localhost) */
    int port;            /* 1..65535 */
    const char *channel; /* the bus name to open (at most 63 characters) */
} socketcand_client_config;

typedef struct {
    uint64_t connects;        /* handshakes completed */
    uint64_t disconnects;     /* connections lost after their handshake */
    uint64_t failed_attempts; /* connections that did not reach raw mode */
    uint64_t bad_lines;       /* malformed, unknown or overlong commands */
    uint64_t error_frames;
    uint64_t tx_dropped; /* frames not sent: the queue was full, or the node off the bus */
    uint64_t frames_in;
    uint64_t frames_out;
} socketcand_client_stats;

/* Connect to the server of cfg and complete the handshake (within SCC_OPEN_TIMEOUT_S). Returns 0
 * and fills *t, or -1 with a message in err: "cannot resolve ..." for a host that does not
 * resolve, else why the server could not be joined. */
int socketcand_client_open(bus_transport *t, const socketcand_client_config *cfg, char *err,
                           size_t err_len);
const socketcand_client_stats *socketcand_client_get_stats(const bus_transport *t);

#endif
