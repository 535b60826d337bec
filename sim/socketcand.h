/*
 * socketcand.h: a socketcand server (raw mode, TCP, ASCII) that python-can's built-in
 * "socketcand" interface connects to, for kernels without SocketCAN.
 *
 * What it does, as the real daemon (linux-can/socketcand) does and python-can 4.6 tolerates:
 * on connect it sends exactly "< hi >"; it answers "< open NAME >" and "< rawmode >" each with
 * exactly "< ok >", each in its own write, and holds the frames for that client until
 * HOLD_AFTER_RAWMODE_S after the raw-mode "< ok >" (queued, not dropped) so that python-can's
 * single recv() of the handshake reply sees nothing else. Frames go out as
 * "< frame ID SEC.USEC DATA >" (ID %03X, DATA one upper-case hex string, the space before ">"
 * kept when empty); "< send ID LEN B0 .. >" is parsed leniently (lower case, unpadded bytes);
 * "< echo >" is echoed; no "< error >" is ever sent in raw mode. Several clients share the bus:
 * each sees every frame but its own.
 *
 * Bounds: at most max_clients clients (others are accepted and closed at once, counted); a client
 * that has not finished the handshake within HANDSHAKE_TIMEOUT_S is closed (half-open or mute
 * connections), and TCP keep-alive finds peers that vanished; a line
 * longer than LINE_MAX_CHARS is dropped and counted; each client's send queue holds at most
 * TX_QUEUE_BYTES, beyond which frames for that client only are dropped and counted. Nothing
 * blocks: every socket is non-blocking and polled.
 */
#ifndef SIM_SOCKETCAND_H
#define SIM_SOCKETCAND_H

#include <stdint.h>

#include "bus.h"

#define SOCKETCAND_MAX_CLIENTS 16
#define SOCKETCAND_DEFAULT_PORT 29536
#define LINE_MAX_CHARS 256
#define TX_QUEUE_BYTES 65536
#define HOLD_AFTER_RAWMODE_S 0.05
#define HANDSHAKE_TIMEOUT_S 5.0 /* a client that has not reached raw mode by then is closed */

typedef struct {
    uint64_t accepted;
    uint64_t refused;       /* over max_clients */
    uint64_t disconnected;
    uint64_t handshake_timeouts;
    uint64_t bad_lines;     /* malformed or unknown commands, overlong lines */
    uint64_t tx_dropped;    /* frames not queued for a client whose queue was full */
    uint64_t frames_in;
    uint64_t frames_out;
} socketcand_stats;

/* Listen on host:port (port 0: any free port) serving the bus "channel". Returns 0 and fills *t,
 * or -1 with a message in err. *bound_port receives the port. */
int socketcand_open(bus_transport *t, const char *host, int port, const char *channel,
                    int max_clients, int *bound_port, char *err, size_t err_len);
const socketcand_stats *socketcand_get_stats(const bus_transport *t);
int socketcand_clients(const bus_transport *t);

#endif
