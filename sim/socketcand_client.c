/* socketcand_client.c: see socketcand_client.h. */
#define _DEFAULT_SOURCE
#include "socketcand_client.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include "cycles.h"
#include "socketcand.h"

/* where the link is: no connection, connect() under way, awaiting "< hi >", the "< ok >" to
 * "< open >", the "< ok >" to "< rawmode >", or frames both ways */
enum link_stage { LINK_DOWN, LINK_CONNECTING, LINK_HI, LINK_OPEN, LINK_RAWMODE, LINK_RAW };

#define TX_RETRY_MS 5 /* a send queue the socket did not take: tried again this soon */

typedef struct {
    struct sockaddr_in addr;
    char channel[64];
    int fd;
    enum link_stage stage;
    double since;          /* the connect() of this connection; off the bus: when the next is due */
    char in[SCC_RX_BYTES]; /* received, not yet parsed */
    size_t in_len;
    size_t in_pos;
    char cmd[LINE_MAX_CHARS + 1]; /* the command being assembled */
    size_t cmd_len;
    int discarding; /* inside an overlong command */
    char tx[SCC_TX_BYTES];
    size_t tx_len;
    char why[160];      /* why the last connection ended (or failed) */
    int connect_failed; /* the last connection ended before the server accepted it */
    socketcand_client_stats stats;
} client_link;

static void go_down(client_link *c, double now, const char *why)
{
    if (c->fd >= 0) {
        close(c->fd);
    }
    if (c->stage == LINK_RAW) {
        c->stats.disconnects += 1;
    } else if (c->stage != LINK_DOWN) {
        c->stats.failed_attempts += 1;
    }
    snprintf(c->why, sizeof c->why, "%s", why);
    c->connect_failed = c->stage == LINK_CONNECTING;
    c->fd = -1;
    c->stage = LINK_DOWN;
    c->since = now + SCC_RETRY_S;
    c->in_len = 0;
    c->in_pos = 0;
    c->cmd_len = 0;
    c->discarding = 0;
    c->tx_len = 0;
}

static void start_connect(client_link *c, double now)
{
    const int one = 1;
    c->fd = socket(AF_INET, SOCK_STREAM, 0);
    c->since = now;
    if (c->fd < 0) {
        c->stage = LINK_CONNECTING; /* counted as a failed attempt */
        go_down(c, now, strerror(errno));
        return;
    }
    fcntl(c->fd, F_SETFL, fcntl(c->fd, F_GETFL) | O_NONBLOCK);
    /* each frame goes out at once: no Nagle delay behind the previous one's ACK */
    setsockopt(c->fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
    setsockopt(c->fd, SOL_SOCKET, SO_KEEPALIVE, &one, sizeof one);
    c->stage = LINK_CONNECTING;
    if (connect(c->fd, (const struct sockaddr *)&c->addr, sizeof c->addr) == 0) {
        c->stage = LINK_HI;
    } else if (errno != EINPROGRESS) {
        go_down(c, now, strerror(errno));
    }
}

static void finish_connect(client_link *c, double now)
{
    int error = 0;
    socklen_t len = sizeof error;
    if (getsockopt(c->fd, SOL_SOCKET, SO_ERROR, &error, &len) != 0) {
        error = errno;
    }
    if (error != 0) {
        go_down(c, now, strerror(error));
    } else {
        c->stage = LINK_HI;
    }
}

/* Write what the socket takes now; keep the rest. */
static void flush(client_link *c, double now)
{
    ssize_t n;
    if (c->fd < 0 || c->stage == LINK_CONNECTING || c->tx_len == 0) {
        return;
    }
    n = send(c->fd, c->tx, c->tx_len, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
        if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
            go_down(c, now, strerror(errno));
        }
        return;
    }
    memmove(c->tx, c->tx + n, c->tx_len - (size_t)n);
    c->tx_len -= (size_t)n;
}

static int queue_text(client_link *c, const char *text, size_t len)
{
    if (c->tx_len + len > sizeof c->tx) {
        return -1;
    }
    memcpy(c->tx + c->tx_len, text, len);
    c->tx_len += len;
    return 0;
}

/* A hex number of 1..digits digits (nothing else: no sign, no 0x, no blanks), at most max. */
static int hex_token(const char *tok, size_t digits, unsigned long max, unsigned long *out)
{
    const size_t n = tok != NULL ? strlen(tok) : 0u;
    size_t i;
    if (n == 0 || n > digits) {
        return 0;
    }
    for (i = 0; i < n; ++i) {
        const char ch = tok[i];
        if (!((ch >= '0' && ch <= '9') || (ch >= 'a' && ch <= 'f') || (ch >= 'A' && ch <= 'F'))) {
            return 0;
        }
    }
    *out = strtoul(tok, NULL, 16);
    return *out <= max;
}

/* SECS.USECS: digits, a point, digits. */
static int timestamp_token(const char *tok)
{
    const char *dot = tok != NULL ? strchr(tok, '.') : NULL;
    const char *p;
    if (dot == NULL || dot == tok || dot[1] == '\0') {
        return 0;
    }
    for (p = tok; *p != '\0'; ++p) {
        if (p != dot && (*p < '0' || *p > '9')) {
            return 0;
        }
    }
    return 1;
}

/* "frame ID SECS.USECS [DATA]" (the text between "<" and ">"); 1 and *f filled when well formed.
 * ID of up to 3 digits is a standard frame (at most 0x7FF), of more an extended one. */
static int parse_frame(char *body, struct can_frame *f)
{
    char *save = NULL;
    const char *tok = strtok_r(body, " \t", &save);
    const char *id_tok;
    const char *data;
    unsigned long id;
    unsigned long byte;
    size_t n;
    size_t i;
    if (tok == NULL || strcmp(tok, "frame") != 0) {
        return 0;
    }
    id_tok = strtok_r(NULL, " \t", &save);
    if (!hex_token(id_tok, 8u, CAN_EFF_MASK, &id) ||
        !timestamp_token(strtok_r(NULL, " \t", &save))) {
        return 0;
    }
    data = strtok_r(NULL, " \t", &save);
    n = data != NULL ? strlen(data) : 0u;
    if (n % 2u != 0u || n > 16u || strtok_r(NULL, " \t", &save) != NULL) {
        return 0;
    }
    memset(f, 0, sizeof *f);
    f->can_id = (canid_t)id;
    if (strlen(id_tok) > 3u || id > CAN_SFF_MASK) {
        f->can_id |= CAN_EFF_FLAG;
    }
    f->can_dlc = (uint8_t)(n / 2u);
    for (i = 0; i < n / 2u; ++i) {
        char pair[3] = {data[2 * i], data[2 * i + 1], '\0'};
        if (!hex_token(pair, 2u, 0xFFul, &byte)) {
            return 0;
        }
        f->data[i] = (uint8_t)byte;
    }
    return 1;
}

/* The command is `word` alone (blanks around it allowed). */
static int word_is(const char *body, const char *word)
{
    const size_t n = strlen(word);
    if (strncmp(body, word, n) != 0) {
        return 0;
    }
    for (body += n; *body == ' ' || *body == '\t'; ++body) {
    }
    return *body == '\0';
}

/* One command from the server; returns 1 when it was a frame put on the bus. During the
 * handshake (bus NULL while opening) each answer is checked and the next request sent. */
static int handle(client_link *c, char *body, sim_bus *bus, double now)
{
    char line[128];
    struct can_frame f;
    while (*body == ' ') {
        ++body;
    }
    if (c->stage == LINK_RAW) {
        if (parse_frame(body, &f)) {
            c->stats.frames_in += 1;
            bus_receive(bus, &f);
            return 1;
        }
        if (strncmp(body, "error", 5) == 0) {
            c->stats.error_frames += 1;
        } else {
            c->stats.bad_lines += 1;
        }
        return 0;
    }
    if (c->stage == LINK_HI && word_is(body, "hi")) {
        const int len = snprintf(line, sizeof line, "< open %s >", c->channel);
        (void)queue_text(c, line, (size_t)len);
        c->stage = LINK_OPEN;
    } else if (c->stage == LINK_OPEN && word_is(body, "ok")) {
        (void)queue_text(c, "< rawmode >", 11);
        c->stage = LINK_RAWMODE;
    } else if (c->stage == LINK_RAWMODE && word_is(body, "ok")) {
        c->stage = LINK_RAW;
        c->stats.connects += 1;
    } else {
        snprintf(line, sizeof line, "the server answered '< %.60s>' in the handshake", body);
        go_down(c, now, line);
        return 0;
    }
    flush(c, now);
    return 0;
}

/* Split the buffered bytes into "< ... >" commands (everything else is noise) until the buffer
 * is empty or `frames` frames were taken; while opening (bus NULL) it stops at raw mode, the
 * frames after it left for the first poll. Returns the frames taken. */
static int consume(client_link *c, sim_bus *bus, int frames, double now)
{
    int taken = 0;
    while (c->in_pos < c->in_len && c->fd >= 0 && taken < frames &&
           (bus != NULL || c->stage != LINK_RAW)) {
        const char ch = c->in[c->in_pos++];
        if (ch == '<') {
            /* a '<' always begins a command: whatever was pending before it is dropped */
            c->stats.bad_lines += (c->cmd_len > 0 && !c->discarding) ? 1u : 0u;
            c->discarding = 0;
            c->cmd_len = 0;
            c->cmd[c->cmd_len++] = ch;
        } else if (c->discarding) {
            c->discarding = ch != '>';
        } else if (c->cmd_len == 0) {
            c->stats.bad_lines += ch == '>' ? 1u : 0u; /* noise between commands */
        } else if (c->cmd_len >= LINE_MAX_CHARS) {
            c->stats.bad_lines += 1;
            c->cmd_len = 0;
            c->discarding = ch != '>';
        } else if (ch == '>') {
            c->cmd[c->cmd_len] = '\0';
            c->cmd_len = 0;
            taken += handle(c, c->cmd + 1, bus, now);
        } else {
            c->cmd[c->cmd_len++] = ch;
        }
    }
    if (c->in_pos == c->in_len) {
        c->in_pos = 0;
        c->in_len = 0;
    }
    return taken;
}

/* Read what fits in the receive buffer. */
static void read_some(client_link *c, double now)
{
    ssize_t got;
    if (c->in_pos > 0) {
        memmove(c->in, c->in + c->in_pos, c->in_len - c->in_pos);
        c->in_len -= c->in_pos;
        c->in_pos = 0;
    }
    if (c->in_len == sizeof c->in) {
        return;
    }
    got = recv(c->fd, c->in + c->in_len, sizeof c->in - c->in_len, MSG_DONTWAIT);
    if (got > 0) {
        c->in_len += (size_t)got;
    } else if (got == 0) {
        go_down(c, now, "the server closed the connection");
    } else if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
        go_down(c, now, strerror(errno));
    }
}

/* One turn of the link: (re)connect when due, wait at most timeout_ms for the server, read,
 * take at most BUS_POLL_FRAMES frames into bus (none while opening, bus NULL), send. */
static void step(client_link *c, sim_bus *bus, int timeout_ms)
{
    struct pollfd p;
    double now = monotonic_seconds();
    int wait = timeout_ms;
    int n;
    if (c->stage == LINK_DOWN && now >= c->since) {
        start_connect(c, now);
    }
    if (c->stage != LINK_DOWN && c->stage != LINK_RAW && now - c->since > SCC_HANDSHAKE_TIMEOUT_S) {
        go_down(c, now, "no handshake within the timeout");
    }
    if (c->in_pos < c->in_len) {
        wait = 0; /* commands already buffered: take them now */
    } else if (c->stage == LINK_DOWN) {
        const int due = (int)((c->since - now) * 1e3 + 0.999);
        wait = due < wait ? (due > 0 ? due : 0) : wait;
    } else if (c->tx_len > 0 && wait > TX_RETRY_MS) {
        wait = TX_RETRY_MS;
    }
    p.fd = c->fd;
    p.events = c->stage == LINK_CONNECTING ? POLLOUT : POLLIN;
    p.revents = 0;
    n = poll(&p, c->fd >= 0 ? 1u : 0u, wait);
    now = monotonic_seconds();
    if (c->stage == LINK_CONNECTING) {
        if (n > 0) {
            finish_connect(c, now);
        }
        return;
    }
    if (c->fd >= 0 && n > 0 && (p.revents & (POLLIN | POLLHUP | POLLERR))) {
        read_some(c, now);
    }
    if (c->fd >= 0) {
        (void)consume(c, bus, BUS_POLL_FRAMES, now);
    }
    flush(c, now);
}

static void scc_poll(bus_transport *t, sim_bus *bus, int timeout_ms)
{
    step((client_link *)t->state, bus, timeout_ms);
}

static void scc_send(bus_transport *t, const struct can_frame *f)
{
    client_link *c = (client_link *)t->state;
    char line[96];
    int len;
    int i;
    if (c->stage != LINK_RAW) {
        c->stats.tx_dropped += 1; /* off the bus */
        return;
    }
    if (f->can_id & CAN_EFF_FLAG) {
        len = snprintf(line, sizeof line, "< send %08X %u", (unsigned)(f->can_id & CAN_EFF_MASK),
                       (unsigned)(f->can_dlc > 8 ? 8 : f->can_dlc));
    } else {
        len = snprintf(line, sizeof line, "< send %03X %u", (unsigned)(f->can_id & CAN_SFF_MASK),
                       (unsigned)(f->can_dlc > 8 ? 8 : f->can_dlc));
    }
    for (i = 0; i < f->can_dlc && i < 8; ++i) {
        len += snprintf(line + len, sizeof line - (size_t)len, " %02X", f->data[i]);
    }
    len += snprintf(line + len, sizeof line - (size_t)len, " >");
    if (queue_text(c, line, (size_t)len) != 0) {
        c->stats.tx_dropped += 1; /* the queue is full: dropped, as by a busy controller */
        return;
    }
    c->stats.frames_out += 1;
    flush(c, monotonic_seconds());
}

static void scc_close(bus_transport *t)
{
    client_link *c = (client_link *)t->state;
    if (c != NULL) {
        if (c->fd >= 0) {
            flush(c, monotonic_seconds());
            close(c->fd);
        }
        free(c);
        t->state = NULL;
    }
}

int socketcand_client_open(bus_transport *t, const socketcand_client_config *cfg, char *err,
                           size_t err_len)
{
    struct addrinfo hints;
    struct addrinfo *found = NULL;
    client_link *c;
    double deadline;
    int rc;
    if (cfg->port < 1 || cfg->port > 65535 || strlen(cfg->channel) >= 64) {
        snprintf(err, err_len,
                 "socketcand client: port 1..65535, a bus name of at most 63 "
                 "characters");
        return -1;
    }
    memset(&hints, 0, sizeof hints);
    hints.ai_family = AF_INET;
    hints.ai_socktype = SOCK_STREAM;
    rc = getaddrinfo(cfg->host, NULL, &hints, &found);
    if (rc != 0 || found == NULL) {
        snprintf(err, err_len, "cannot resolve '%s' as an IPv4 address (%s); e.g. 127.0.0.1",
                 cfg->host, gai_strerror(rc));
        return -1;
    }
    c = (client_link *)calloc(1, sizeof *c);
    if (c == NULL) {
        freeaddrinfo(found);
        snprintf(err, err_len, "out of memory");
        return -1;
    }
    memcpy(&c->addr, found->ai_addr, sizeof c->addr);
    freeaddrinfo(found);
    c->addr.sin_port = htons((uint16_t)cfg->port);
    snprintf(c->channel, sizeof c->channel, "%s", cfg->channel);
    c->fd = -1;
    start_connect(c, monotonic_seconds());
    deadline = monotonic_seconds() + SCC_OPEN_TIMEOUT_S;
    while (c->stage != LINK_RAW && monotonic_seconds() < deadline) {
        if (c->stage == LINK_DOWN) {
            if (!c->connect_failed) {
                break; /* the server answered, and not as it should: no use trying again */
            }
            (void)poll(NULL, 0u, SCC_OPEN_RETRY_MS); /* nothing listens yet: the server starts */
            start_connect(c, monotonic_seconds());
        } else {
            step(c, NULL, 50);
        }
    }
    if (c->stage != LINK_RAW) {
        snprintf(err, err_len, "cannot join the socketcand server at %s:%d, bus '%s': %s",
                 cfg->host, cfg->port, cfg->channel,
                 c->stage == LINK_DOWN ? c->why : "no handshake within the timeout");
        if (c->fd >= 0) {
            close(c->fd);
        }
        free(c);
        return -1;
    }
    t->name = "socketcand-client";
    t->state = c;
    t->poll = scc_poll;
    t->send = scc_send;
    t->answer = NULL; /* the server relays to every client: an answer goes to all */
    t->close = scc_close;
    return 0;
}

const socketcand_client_stats *socketcand_client_get_stats(const bus_transport *t)
{
    return &((const client_link *)t->state)->stats;
}

#ifdef SOCKETCAND_CLIENT_FUZZ
/* Fuzzing entry (fuzz/fuzz_socketcand_client.c): the bytes as the server's, parsed at every stage
 * of the handshake (hi, open, raw mode awaited, raw mode), the frames into a real bus queue, the
 * client's own lines to a socketpair nobody reads. */
int socketcand_client_fuzz_input(const uint8_t *data, size_t size, sim_bus *bus)
{
    static client_link c;
    int pair[2];
    int stage;
    if (socketpair(AF_UNIX, SOCK_STREAM, 0, pair) != 0) {
        return 0;
    }
    fcntl(pair[0], F_SETFL, fcntl(pair[0], F_GETFL) | O_NONBLOCK);
    fcntl(pair[1], F_SETFL, fcntl(pair[1], F_GETFL) | O_NONBLOCK);
    for (stage = LINK_HI; stage <= LINK_RAW; ++stage) {
        size_t off = 0;
        memset(&c, 0, sizeof c);
        c.fd = pair[0];
        c.stage = (enum link_stage)stage;
        snprintf(c.channel, sizeof c.channel, "vcan0");
        while (off < size && c.fd >= 0) {
            const size_t chunk = size - off < sizeof c.in ? size - off : sizeof c.in;
            memcpy(c.in, data + off, chunk);
            c.in_len = chunk;
            c.in_pos = 0;
            off += chunk;
            while (c.fd >= 0 && c.in_pos < c.in_len) {
                (void)consume(&c, bus, BUS_POLL_FRAMES, 1.0);
            }
        }
        if (c.fd < 0) {
            pair[0] = socket(AF_UNIX, SOCK_STREAM, 0); /* closed by go_down: a fresh descriptor */
        }
    }
    close(pair[0]);
    close(pair[1]);
    return 0;
}
#endif
