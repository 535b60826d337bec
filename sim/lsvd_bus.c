/*
 * lsvd_bus.c: lsvd-bus, a CAN bus without kernel CAN: a socketcand server (sim/socketcand.c, in
 * raw mode) with no node of its own, which relays every frame a client sends to every other
 * client, as a CAN bus carries every frame to every node but its sender. Several simulators
 * (lsvd-sim --can socketcand-client:HOST:PORT) and several python-can or canopen clients
 * (interface "socketcand") join it: a cell of arms on one bus.
 *
 * The server's bounds hold for every client (socketcand.h): bounded lines and queues, a rate
 * per client, non-blocking sockets, a slow reader dropped after SLOW_READER_S. Nothing else
 * runs here, so no client's frames wait for anything but the others' turn.
 *
 * Once listening it writes one JSON line on standard error, as lsvd-sim does (transports.h):
 *   {"ready":true,"transports":[{"kind":"socketcand","host":"127.0.0.1","port":40123,
 *    "channel":"vcan0"}]}
 * and at the end (SIGINT, SIGTERM, or --duration) one JSON line on standard output: the
 * server's counters, the frames the bus carried and their bits on a classic CAN bus (stuff
 * bits included), in all and in its busiest whole second from the start: the bus load at a bit
 * rate, on average and at its peak. Exit status: 0, 2 bad
 * arguments, 4 the server could not listen.
 */
#define _POSIX_C_SOURCE 200809L
#include <signal.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "bus.h"
#include "cycles.h"
#include "json.h"
#include "options.h"
#include "socketcand.h"

#define POLL_MS 100 /* the longest one poll waits: how soon a signal is seen */

typedef struct {
    const char *host, *channel;
    long long port, max_clients;
    double client_rate, duration;
    int quiet;
} bus_settings;

typedef struct {
    uint64_t frames;      /* put on the bus by a client (and relayed to the others) */
    uint64_t bits;        /* those frames' bits on a classic CAN bus, stuff bits and IFS included */
    uint64_t window_bits; /* the bits of the current second (from the start) */
    uint64_t peak_bits;   /* the bits of the busiest whole second so far */
    double window_end;    /* when the current second ends (monotonic s) */
    int clients_max;      /* the most clients in raw mode at once */
} bus_counts;

#define AT(field) offsetof(bus_settings, field)
#define NO_RANGE  0, 0, false
#define PLAIN     {0, 0}
static const sim_option options[] = {
    {NULL, "host", "HOST", OPT_STRING, AT(host), NO_RANGE, PLAIN,
     "the address to listen on (127.0.0.1; 0.0.0.0: every interface)"},
    {NULL, "port", "PORT", OPT_COUNT, AT(port), 0, 65535, false, PLAIN,
     "the TCP port (29536; 0: any free port, in the ready line)"},
    {NULL, "channel", "BUS", OPT_STRING, AT(channel), NO_RANGE, PLAIN,
     "the bus name clients open (vcan0)"},
    {NULL, "max-clients", "N", OPT_COUNT, AT(max_clients), 1, SOCKETCAND_MAX_CLIENTS, false, PLAIN,
     "clients at most (16; more are refused)"},
    {NULL, "client-rate", "F", OPT_NUMBER, AT(client_rate), 0, 1e6, true, PLAIN,
     "frames per second one client may send (10000; a faster one\nis slowed down)"},
    {NULL, "duration", "SECONDS", OPT_NUMBER, AT(duration), 0, 1e9, false, PLAIN,
     "end after this long (0: at SIGINT or SIGTERM)"},
    {NULL, "quiet", NULL, OPT_FLAG, AT(quiet), NO_RANGE, PLAIN,
     "only the ready line and the JSON summary"},
};
#define N_OPTIONS ((int)(sizeof options / sizeof options[0]))

static volatile sig_atomic_t stop_requested = 0;

static void on_signal(int sig)
{
    (void)sig;
    stop_requested = 1;
}

/* The CRC-15 of CAN (polynomial 0x4599) over `n` bits, most significant first. */
static unsigned crc15(const unsigned char *bits, int n)
{
    unsigned crc = 0u;
    int i;
    for (i = 0; i < n; ++i) {
        const unsigned next = bits[i] ^ ((crc >> 14) & 1u);
        crc = (crc << 1) & 0x7FFFu;
        crc ^= next ? 0x4599u : 0u;
    }
    return crc;
}

static int put_bits(unsigned char *bits, int n, uint32_t value, int width)
{
    int k;
    for (k = width - 1; k >= 0; --k) {
        bits[n++] = (unsigned char)((value >> k) & 1u);
    }
    return n;
}

/* A data frame's bits on a classic CAN bus: from the start of frame to the CRC, with a stuff
 * bit after every five equal bits (ISO 11898-1), then the 13 fixed-form bits (CRC and ACK
 * delimiters, ACK slot, end of frame, intermission). */
static uint64_t frame_bits(const struct can_frame *f)
{
    unsigned char bits[160];
    const int dlc = f->can_dlc > 8 ? 8 : f->can_dlc;
    int n = 0;
    int i;
    int run = 0;
    int stuffed = 0;
    unsigned char last = 2u;
    bits[n++] = 0u; /* start of frame */
    if (f->can_id & CAN_EFF_FLAG) {
        const uint32_t id = f->can_id & CAN_EFF_MASK;
        n = put_bits(bits, n, id >> 18, 11);
        n = put_bits(bits, n, 3u, 2); /* SRR, IDE recessive */
        n = put_bits(bits, n, id & 0x3FFFFu, 18);
        n = put_bits(bits, n, 0u, 3); /* RTR, r1, r0 */
    } else {
        n = put_bits(bits, n, f->can_id & CAN_SFF_MASK, 11);
        n = put_bits(bits, n, 0u, 3); /* RTR, IDE, r0 */
    }
    n = put_bits(bits, n, (uint32_t)dlc, 4);
    for (i = 0; i < dlc; ++i) {
        n = put_bits(bits, n, f->data[i], 8);
    }
    n = put_bits(bits, n, crc15(bits, n), 15);
    for (i = 0; i < n; ++i) {
        run = bits[i] == last ? run + 1 : 1;
        last = bits[i];
        if (run == 5) {
            stuffed += 1; /* the stuff bit, of the other level, starts the next run */
            last = (unsigned char)(1u - last);
            run = 1;
        }
    }
    return (uint64_t)(n + stuffed + 13);
}

static void ready_line(const bus_settings *st, int port)
{
    json_writer w;
    json_begin(&w, stderr);
    json_bool(&w, "ready", 1);
    json_array(&w, "transports");
    json_object(&w, NULL);
    json_str(&w, "kind", "socketcand");
    json_str(&w, "host", st->host);
    json_int(&w, "port", port);
    json_str(&w, "channel", st->channel);
    json_close(&w);
    json_close_array(&w);
    json_end(&w);
    fflush(stderr);
}

static void summary(const bus_transport *t, const bus_counts *n, double seconds)
{
    const socketcand_stats *s = socketcand_get_stats(t);
    json_writer w;
    json_begin(&w, stdout);
    json_num(&w, "seconds", seconds);
    json_uint(&w, "frames", n->frames);
    json_uint(&w, "bits", n->bits);
    json_uint(&w, "busiest_second_bits", n->peak_bits);
    json_int(&w, "clients_max", n->clients_max);
    json_uint(&w, "clients_accepted", s->accepted);
    json_uint(&w, "clients_refused", s->refused);
    json_uint(&w, "clients_disconnected", s->disconnected);
    json_uint(&w, "handshake_timeouts", s->handshake_timeouts);
    json_uint(&w, "line_timeouts", s->line_timeouts);
    json_uint(&w, "slow_readers", s->slow_readers);
    json_uint(&w, "bad_lines", s->bad_lines);
    json_uint(&w, "client_tx_dropped", s->tx_dropped);
    json_uint(&w, "throttled_polls", s->throttled);
    json_uint(&w, "frames_out", s->frames_out);
    json_int(&w, "exit_status", 0);
    json_end(&w);
    fflush(stdout);
}

static void usage(void)
{
    static const char *const texts[1] = {""}; /* the help texts name their defaults */
    printf("usage: lsvd-bus [options]\n\n"
           "A CAN bus over TCP: a socketcand server with no node, relaying every frame a client\n"
           "sends to every other client. lsvd-sim joins it with --can\n"
           "socketcand-client:HOST:PORT, python-can with interface=\"socketcand\".\n\n");
    options_usage(stdout, options, N_OPTIONS, texts);
    printf("  -h, --help               this text\n\n"
           "exit status: 0 ended (SIGINT, SIGTERM or --duration), 2 bad arguments, 4 the\n"
           "server could not listen\n");
}

/* Serve until a signal or the duration: every frame the clients put on the bus is counted, and
 * the bits of each second from the start, for the busiest. */
static void serve(bus_transport *t, sim_bus *bus, double until, bus_counts *n)
{
    struct can_frame f;
    n->window_end = monotonic_seconds() + 1.0;
    while (!stop_requested && monotonic_seconds() < until) {
        const int clients = socketcand_clients(t);
        const int left_ms = (int)((n->window_end - monotonic_seconds()) * 1e3) + 1;
        t->poll(t, bus, left_ms < POLL_MS ? (left_ms > 0 ? left_ms : 0) : POLL_MS);
        while (bus_next(bus, &f)) {
            const uint64_t bits = frame_bits(&f);
            n->frames += 1;
            n->bits += bits;
            n->window_bits += bits;
        }
        while (monotonic_seconds() >= n->window_end) {
            n->peak_bits = n->window_bits > n->peak_bits ? n->window_bits : n->peak_bits;
            n->window_bits = 0u;
            n->window_end += 1.0;
        }
        n->clients_max = clients > n->clients_max ? clients : n->clients_max;
    }
}

int main(int argc, char **argv)
{
    static sim_bus bus;
    bus_settings st = {"127.0.0.1",
                       "vcan0",
                       SOCKETCAND_DEFAULT_PORT,
                       SOCKETCAND_MAX_CLIENTS,
                       SOCKETCAND_CLIENT_RATE,
                       0.0,
                       0};
    socketcand_config sc;
    bus_transport t;
    bus_counts n;
    struct sigaction sa;
    char err[320];
    int port = 0;
    double start;
    const int rc = options_parse("lsvd-bus", options, N_OPTIONS, &st, argc, argv);
    if (rc != 0) {
        if (rc == 1) {
            usage();
        }
        return rc == 1 ? 0 : 2;
    }
    memset(&n, 0, sizeof n);
    memset(&sc, 0, sizeof sc);
    sc.host = st.host;
    sc.port = (int)st.port;
    sc.channel = st.channel;
    sc.max_clients = (int)st.max_clients;
    sc.client_rate = st.client_rate;
    bus_init(&bus);
    memset(&t, 0, sizeof t);
    if (socketcand_open(&t, &sc, &port, err, sizeof err) != 0) {
        fprintf(stderr, "lsvd-bus: %s\n", err);
        return strstr(err, "resolve") != NULL ? 2 : 4;
    }
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sa.sa_handler = SIG_IGN;
    sigaction(SIGPIPE, &sa, NULL);
    if (!st.quiet) {
        fprintf(stderr, "lsvd-bus: bus '%s' on %s:%d, every frame to every other client\n",
                st.channel, st.host, port);
    }
    ready_line(&st, port);
    start = monotonic_seconds();
    serve(&t, &bus, st.duration > 0.0 ? start + st.duration : 1e300, &n);
    summary(&t, &n, monotonic_seconds() - start);
    t.close(&t);
    return 0;
}
