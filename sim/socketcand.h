/*
 * socketcand.h: a socketcand server (raw mode, TCP, ASCII) that python-can's built-in
 * "socketcand" interface connects to, for kernels without SocketCAN. The server is the bus.
 *
 * What it does, as the real daemon (linux-can/socketcand) does and python-can 4.6 tolerates:
 * on connect it sends exactly "< hi >"; it answers "< open NAME >" and "< rawmode >" each with
 * exactly "< ok >", each in its own write, and holds the frames for that client until
 * HOLD_AFTER_RAWMODE_S after the raw-mode "< ok >" (queued, not dropped) so that python-can's
 * single recv() of the handshake reply sees nothing else. Frames go out as
 * "< frame ID SEC.USEC DATA >" (ID %03X, DATA one upper-case hex string, the space before ">"
 * kept when empty); "< send ID LEN B0 .. >" is parsed leniently (lower case, unpadded bytes);
 * "< echo >" is echoed; no "< error >" is ever sent in raw mode. Several clients share the bus:
 * each sees every frame but its own, with one exception: the node's SDO answer to a request from
 * one client goes to that client, and to the clients that have never sent the node an SDO
 * request (listeners such as can.logger see everything), not to the node's other SDO clients,
 * which would take it for the answer to their own request (the client of a received frame is
 * its source, bus.h, and the answer is sent with bus_answer()).
 *
 * Bounds, whatever the peers do (so that no peer can starve the control loop):
 *   - per poll, at most POLL_FRAMES frames are taken from all clients together (round robin), at
 *     most RX_BUFFER_BYTES are read from each client, and at most ACCEPTS_PER_POLL connections
 *     are accepted; what is not taken stays in the kernel (TCP flow control slows the sender);
 *   - each client may put at most client_rate frames a second on the bus (a token bucket with a
 *     burst of CLIENT_BURST), about what a 1 Mbit/s classic CAN bus carries: a faster sender is
 *     slowed down, not served at the others' expense;
 *   - a client frame with one of the node's own transmit identifiers (reserved_ids) is refused
 *     and counted (id_conflicts): on a real bus two transmitters of one identifier are an error;
 *   - each client's send queue holds at most TX_QUEUE_BYTES; frames relayed from other clients,
 *     and the SDO answers to them, use at most half of it, so they cannot crowd out the node's
 *     own frames; beyond, frames for that client alone are dropped and counted;
 *   - a client that has not finished the handshake within HANDSHAKE_TIMEOUT_S, that has begun a
 *     command (or sent anything but whitespace, or more than MAX_BLANKS blanks in a row) and not
 *     finished it within LINE_TIMEOUT_S, or
 *     whose send queue has stayed full for SLOW_READER_S, is closed (counted); TCP keep-alive
 *     finds peers that vanished; at most max_clients clients (others are accepted and closed at
 *     once, counted); a line longer than LINE_MAX_CHARS is dropped and counted, and a '<' always
 *     starts a new command, so a malformed or endless line never swallows the next one.
 * Nothing blocks: every socket is non-blocking and polled.
 */
#ifndef SIM_SOCKETCAND_H
#define SIM_SOCKETCAND_H

#include <stddef.h>
#include <stdint.h>

#include "bus.h"

#define SOCKETCAND_MAX_CLIENTS  16
#define SOCKETCAND_DEFAULT_PORT 29536
#define SOCKETCAND_CLIENT_RATE  10000.0 /* frames per second per client, by default */
#define LINE_MAX_CHARS          256
#define RX_BUFFER_BYTES         4096
#define TX_QUEUE_BYTES          65536
#define POLL_FRAMES             512
#define ACCEPTS_PER_POLL        64
#define CLIENT_BURST            64.0
#define HOLD_AFTER_RAWMODE_S    0.05
#define HANDSHAKE_TIMEOUT_S     5.0 /* a client that has not reached raw mode by then is closed */
#define LINE_TIMEOUT_S          2.0 /* a command begun and not finished by then: closed */
#define MAX_BLANKS              16u /* blanks between two commands; more start the line timeout */
#define SLOW_READER_S           5.0 /* a send queue full for that long: closed */
#define SOCKETCAND_MAX_RESERVED 16

typedef struct {
    const char *host;             /* an IPv4 address or a host name (localhost) */
    int port;                     /* 0: any free port */
    const char *channel;          /* the bus name clients open */
    int max_clients;              /* 1 .. SOCKETCAND_MAX_CLIENTS */
    double client_rate;           /* frames per second a client may send (> 0) */
    const uint32_t *reserved_ids; /* identifiers only the node transmits (NULL: none) */
    size_t n_reserved;            /* at most SOCKETCAND_MAX_RESERVED */
    uint32_t sdo_request_id;      /* the node's SDO requests (0x600 + id); 0: none */
} socketcand_config;

typedef struct {
    uint64_t accepted;
    uint64_t refused; /* over max_clients */
    uint64_t disconnected;
    uint64_t handshake_timeouts;
    uint64_t line_timeouts; /* a command begun and never finished (a trickle) */
    uint64_t slow_readers;  /* closed because they did not read their frames */
    uint64_t bad_lines;     /* malformed or unknown commands, overlong lines */
    uint64_t tx_dropped;    /* frames not queued for a client whose queue was full */
    uint64_t id_conflicts;  /* client frames with one of the node's own identifiers, refused */
    uint64_t throttled;     /* polls in which a client had more to send than its rate allowed */
    uint64_t frames_in;
    uint64_t frames_out;
} socketcand_stats;

/* Listen as configured. Returns 0 and fills *t, or -1 with a message in err; *bound_port
 * receives the port. */
int socketcand_open(bus_transport *t, const socketcand_config *config, int *bound_port, char *err,
                    size_t err_len);
const socketcand_stats *socketcand_get_stats(const bus_transport *t);
int socketcand_clients(const bus_transport *t);

#endif
