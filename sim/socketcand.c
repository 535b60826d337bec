/* socketcand.c: see socketcand.h. */
#define _DEFAULT_SOURCE
#include "socketcand.h"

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
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include "cycles.h"

enum stage { STAGE_HI = 0, STAGE_OPEN = 1, STAGE_RAW = 2 };

#define TX_RETRY_S 0.005 /* a client's queue the socket did not take: tried again this soon */

typedef struct {
    int fd;
    enum stage stage;
    double hold_until;    /* monotonic seconds: frames wait until then */
    double connected_at;  /* for the handshake timeout */
    double pending_since; /* a command (or non-blank noise) begun and not finished; 0: none */
    unsigned blanks;      /* blank characters since the last command (a few separate commands) */
    double full_since;    /* the send queue has been full since; 0: it is not */
    double tokens;        /* frames this client may still send now */
    double refilled_at;
    char in[RX_BUFFER_BYTES]; /* received, not yet parsed */
    size_t in_len;
    size_t in_pos;
    char rx[LINE_MAX_CHARS + 1]; /* the command being assembled */
    size_t rx_len;
    int discarding; /* inside an overlong line */
    int eof;        /* the peer closed: drop once its buffered commands are taken */
    uint8_t tag;    /* 1..BUS_TAG_MAX, unique among the clients: the source of its frames */
    int sdo_client; /* it has sent the node an SDO request: it gets its own SDO answers only */
    char *tx;
    size_t tx_len;
} client;

typedef struct {
    int listen_fd;
    int max_clients;
    int next_client; /* round robin: who reads first in the next poll */
    uint8_t last_tag;
    uint32_t sdo_request_id; /* 0x600 + node id; 0: none */
    double client_rate;
    char channel[64];
    uint32_t reserved[SOCKETCAND_MAX_RESERVED];
    size_t n_reserved;
    client clients[SOCKETCAND_MAX_CLIENTS];
    socketcand_stats stats;
} server;

static void set_nonblocking(int fd)
{
    fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
}

static void drop_client(server *s, client *c)
{
    if (c->fd >= 0) {
        close(c->fd);
        s->stats.disconnected += 1;
    }
    c->fd = -1;
    c->blanks = 0u;
    c->tx_len = 0;
    c->rx_len = 0;
    c->in_len = 0;
    c->in_pos = 0;
}

/* Write what the socket takes now; keep the rest. */
static void flush_client(server *s, client *c)
{
    ssize_t n;
    if (c->fd < 0 || c->tx_len == 0) {
        return;
    }
    n = send(c->fd, c->tx, c->tx_len, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
        if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
            drop_client(s, c);
        }
        return;
    }
    memmove(c->tx, c->tx + n, c->tx_len - (size_t)n);
    c->tx_len -= (size_t)n;
}

/* A handshake reply: alone in its own write (nothing else is queued before raw mode). */
static void reply(server *s, client *c, const char *text)
{
    const size_t len = strlen(text);
    memcpy(c->tx + c->tx_len, text, len);
    c->tx_len += len;
    flush_client(s, c);
}

/* Queue a line for a client, within `room` bytes of its queue. */
static int queue_line(server *s, client *c, const char *line, size_t len, size_t room)
{
    if (c->tx_len + len > room) {
        s->stats.tx_dropped += 1;
        return -1;
    }
    memcpy(c->tx + c->tx_len, line, len);
    c->tx_len += len;
    return 0;
}

static int format_frame(const struct can_frame *f, char *out, size_t cap)
{
    struct timeval tv;
    char hex[17];
    int i;
    gettimeofday(&tv, NULL);
    for (i = 0; i < f->can_dlc && i < 8; ++i) {
        snprintf(hex + 2 * i, 3, "%02X", f->data[i]);
    }
    hex[2 * (f->can_dlc > 8 ? 8 : f->can_dlc)] = '\0';
    if (f->can_id & CAN_EFF_FLAG) {
        return snprintf(out, cap, "< frame %08X %ld.%06ld %s >", f->can_id & CAN_EFF_MASK,
                        (long)tv.tv_sec, (long)tv.tv_usec, hex);
    }
    return snprintf(out, cap, "< frame %03X %ld.%06ld %s >", f->can_id & CAN_SFF_MASK,
                    (long)tv.tv_sec, (long)tv.tv_usec, hex);
}

/* To every raw-mode client except `from` (NULL: the node's own frame, which may use the whole
 * queue; a frame relayed from a client may use half of it). */
static void broadcast(server *s, const struct can_frame *f, const client *from)
{
    char line[96];
    const int len = format_frame(f, line, sizeof line);
    const size_t room = from == NULL ? TX_QUEUE_BYTES : TX_QUEUE_BYTES / 2;
    int i;
    for (i = 0; i < s->max_clients; ++i) {
        client *c = &s->clients[i];
        if (c->fd >= 0 && c->stage == STAGE_RAW && c != from) {
            if (queue_line(s, c, line, (size_t)len, room) == 0) {
                s->stats.frames_out += 1;
            }
        }
    }
}

static int hex_value(const char *tok, unsigned long max, unsigned long *out)
{
    char *end = NULL;
    unsigned long v;
    if (tok == NULL || *tok == '\0' || strlen(tok) > 8) {
        return 0;
    }
    errno = 0;
    v = strtoul(tok, &end, 16);
    if (errno != 0 || *end != '\0' || v > max) {
        return 0;
    }
    *out = v;
    return 1;
}

/* "send ID LEN B0 B1 ..." (the text between "<" and ">"), lenient about case and padding. */
static int parse_send(char *body, struct can_frame *f)
{
    char *save = NULL;
    char *tok = strtok_r(body, " \t", &save);
    unsigned long id;
    unsigned long len;
    unsigned long b;
    size_t id_digits;
    int i;
    if (tok == NULL || strcmp(tok, "send") != 0) {
        return 0;
    }
    tok = strtok_r(NULL, " \t", &save);
    if (tok == NULL) {
        return 0;
    }
    id_digits = strlen(tok);
    if (!hex_value(tok, 0x1FFFFFFFul, &id)) {
        return 0;
    }
    tok = strtok_r(NULL, " \t", &save);
    if (!hex_value(tok, 8ul, &len)) {
        return 0;
    }
    memset(f, 0, sizeof *f);
    f->can_id = (canid_t)id;
    if (id_digits > 3 || id > CAN_SFF_MASK) {
        f->can_id |= CAN_EFF_FLAG;
    }
    f->can_dlc = (uint8_t)len;
    for (i = 0; i < (int)len; ++i) {
        tok = strtok_r(NULL, " \t", &save);
        if (!hex_value(tok, 0xFFul, &b) || strlen(tok) > 2) {
            return 0;
        }
        f->data[i] = (uint8_t)b;
    }
    return strtok_r(NULL, " \t", &save) == NULL;
}

static int reserved(const server *s, const struct can_frame *f)
{
    size_t k;
    if (f->can_id & CAN_EFF_FLAG) {
        return 0;
    }
    for (k = 0; k < s->n_reserved; ++k) {
        if ((f->can_id & CAN_SFF_MASK) == s->reserved[k]) {
            return 1;
        }
    }
    return 0;
}

/* One command; returns 1 when it was a frame (it used a token). */
static int handle_command(server *s, client *c, char *body, sim_bus *bus)
{
    char name[96];
    struct can_frame f;
    while (*body == ' ') {
        ++body;
    }
    if (c->stage == STAGE_HI) {
        if (sscanf(body, "open %95s", name) == 1) {
            if (strcmp(name, s->channel) == 0) {
                c->stage = STAGE_OPEN;
                reply(s, c, "< ok >");
            } else {
                /* not in raw mode yet: the daemon's error reply, then the door */
                reply(s, c, "< error could not open bus >");
                drop_client(s, c);
            }
            return 0;
        }
    } else if (c->stage == STAGE_OPEN) {
        if (strncmp(body, "rawmode", 7) == 0) {
            c->stage = STAGE_RAW;
            reply(s, c, "< ok >");
            c->hold_until = monotonic_seconds() + HOLD_AFTER_RAWMODE_S;
            return 0;
        }
    } else {
        if (strncmp(body, "echo", 4) == 0 && (body[4] == '\0' || body[4] == ' ')) {
            queue_line(s, c, "< echo >", 8, TX_QUEUE_BYTES);
            return 0;
        }
        if (parse_send(body, &f)) {
            s->stats.frames_in += 1;
            if (reserved(s, &f)) {
                s->stats.id_conflicts += 1; /* the node's identifier: not on this bus */
                return 1;
            }
            if (s->sdo_request_id != 0u && f.can_id == s->sdo_request_id) {
                c->sdo_client = 1;
            }
            broadcast(s, &f, c);
            BUS_SOURCE_OF(&f) = c->tag; /* for the node's answer */
            bus_receive(bus, &f);
            return 1;
        }
    }
    s->stats.bad_lines += 1;
    return 0;
}

static int blank(char ch)
{
    return ch == ' ' || ch == '\n' || ch == '\r' || ch == '\t';
}

/* Split the buffered bytes into "< ... >" commands (everything else is noise) until the buffer
 * is empty or `frames` frames were taken; returns the frames taken. */
static int consume(server *s, client *c, sim_bus *bus, int frames, double now)
{
    int taken = 0;
    while (c->in_pos < c->in_len && c->fd >= 0 && taken < frames) {
        const char ch = c->in[c->in_pos++];
        if (ch == '<') {
            /* a '<' always begins a command: whatever was pending before it is dropped */
            if (c->rx_len > 0 || c->discarding) {
                s->stats.bad_lines += c->discarding ? 0u : 1u;
            }
            c->discarding = 0;
            c->rx_len = 0;
            c->rx[c->rx_len++] = ch;
            c->pending_since = c->pending_since > 0.0 ? c->pending_since : now;
            continue;
        }
        if (c->discarding) {
            c->discarding = ch != '>';
            if (!c->discarding) {
                c->pending_since = 0.0;
                c->blanks = 0u;
            }
            continue;
        }
        if (c->rx_len == 0) {
            /* noise, or more blanks than separate two commands: the line timeout runs */
            c->blanks += blank(ch) ? 1u : 0u;
            if (!blank(ch) || c->blanks > MAX_BLANKS) {
                s->stats.bad_lines += (ch == '>') ? 1u : 0u;
                c->pending_since = c->pending_since > 0.0 ? c->pending_since : now;
            }
            continue;
        }
        if (c->rx_len >= LINE_MAX_CHARS) {
            s->stats.bad_lines += 1;
            c->rx_len = 0;
            c->discarding = ch != '>';
            continue;
        }
        c->rx[c->rx_len++] = ch;
        if (ch == '>') {
            c->rx[c->rx_len - 1] = '\0';
            c->rx_len = 0;
            c->pending_since = 0.0;
            c->blanks = 0u;
            taken += handle_command(s, c, c->rx + 1, bus);
        }
    }
    if (c->in_pos == c->in_len) {
        c->in_pos = 0;
        c->in_len = 0;
    }
    return taken;
}

/* A tag no connected client has: the next after the last one given, so that an answer to a
 * client that has left does not reach the one that takes its slot. */
static uint8_t new_tag(server *s)
{
    for (;;) {
        int i;
        int used = 0;
        s->last_tag = (uint8_t)(s->last_tag % BUS_TAG_MAX + 1u);
        for (i = 0; i < s->max_clients; ++i) {
            used |= s->clients[i].fd >= 0 && s->clients[i].tag == s->last_tag;
        }
        if (!used) {
            return s->last_tag; /* found within max_clients + 1 tries */
        }
    }
}

static void accept_clients(server *s)
{
    int n;
    for (n = 0; n < ACCEPTS_PER_POLL; ++n) {
        int i;
        int slot = -1;
        client *c;
        const int fd = accept(s->listen_fd, NULL, NULL);
        if (fd < 0) {
            return;
        }
        for (i = 0; i < s->max_clients; ++i) {
            if (s->clients[i].fd < 0) {
                slot = i;
                break;
            }
        }
        if (slot < 0) {
            s->stats.refused += 1;
            close(fd);
            continue;
        }
        set_nonblocking(fd);
        {
            const int one = 1;
            const int sndbuf = 32768; /* frames wait in our bounded queue, not the kernel's */
            setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
            setsockopt(fd, SOL_SOCKET, SO_KEEPALIVE, &one, sizeof one);
            setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &sndbuf, sizeof sndbuf);
        }
        c = &s->clients[slot];
        c->fd = fd;
        c->stage = STAGE_HI;
        c->connected_at = monotonic_seconds();
        c->pending_since = 0.0;
        c->blanks = 0u;
        c->full_since = 0.0;
        c->tokens = CLIENT_BURST;
        c->refilled_at = c->connected_at;
        c->in_len = 0;
        c->in_pos = 0;
        c->rx_len = 0;
        c->discarding = 0;
        c->eof = 0;
        c->tx_len = 0;
        c->tag = new_tag(s);
        c->sdo_client = 0;
        s->stats.accepted += 1;
        reply(s, c, "< hi >");
    }
}

/* Read what fits in the client's buffer and take frames within its tokens and `budget`. */
static int serve_client(server *s, client *c, sim_bus *bus, int budget, double now)
{
    int allowed;
    int taken;
    ssize_t got = 0;
    c->tokens += (now - c->refilled_at) * s->client_rate;
    c->tokens = c->tokens > CLIENT_BURST ? CLIENT_BURST : c->tokens;
    c->refilled_at = now;
    if (c->in_pos > 0) {
        memmove(c->in, c->in + c->in_pos, c->in_len - c->in_pos);
        c->in_len -= c->in_pos;
        c->in_pos = 0;
    }
    if (c->in_len < sizeof c->in && !c->eof) {
        got = recv(c->fd, c->in + c->in_len, sizeof c->in - c->in_len, MSG_DONTWAIT);
        if (got > 0) {
            c->in_len += (size_t)got;
        } else if (got == 0) {
            c->eof = 1;
        } else if (errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
            drop_client(s, c);
            return 0;
        }
    }
    allowed = (int)c->tokens < budget ? (int)c->tokens : budget;
    taken = consume(s, c, bus, allowed, now);
    c->tokens -= taken;
    if (c->in_pos < c->in_len) {
        s->stats.throttled += 1; /* more waits than its rate allows: it waits */
    }
    return taken;
}

/* The per-client timeouts of socketcand.h. */
static void check_client(server *s, client *c, double now)
{
    if (c->fd < 0) {
        return;
    }
    if (c->eof && c->in_pos == c->in_len) {
        flush_client(s, c);
        drop_client(s, c);
        return;
    }
    if (c->stage != STAGE_RAW && now - c->connected_at > HANDSHAKE_TIMEOUT_S) {
        s->stats.handshake_timeouts += 1;
        drop_client(s, c);
        return;
    }
    /* a begun command with nothing left unread: the client itself has not finished it */
    if (c->pending_since > 0.0 && c->in_pos == c->in_len &&
        now - c->pending_since > LINE_TIMEOUT_S) {
        s->stats.line_timeouts += 1;
        drop_client(s, c);
        return;
    }
    if (c->tx_len + 128u > TX_QUEUE_BYTES / 2) {
        c->full_since = c->full_since > 0.0 ? c->full_since : now;
        if (now - c->full_since > SLOW_READER_S) {
            s->stats.slow_readers += 1;
            drop_client(s, c);
            return;
        }
    } else {
        c->full_since = 0.0;
    }
    if (c->stage != STAGE_RAW || now >= c->hold_until) {
        flush_client(s, c);
    }
}

/* The longest a poll may sleep: until the first of the server's own timers (a client's frames
 * held after raw mode, its queue waiting for room in its socket, the token its buffered commands
 * wait for), at most timeout_ms. The timeouts that close a client wait for the next poll. */
static int wait_ms(const server *s, double now, int timeout_ms)
{
    double wait = timeout_ms / 1e3;
    int i;
    for (i = 0; i < s->max_clients; ++i) {
        const client *c = &s->clients[i];
        double until = wait;
        if (c->fd < 0) {
            continue;
        }
        if (c->tx_len > 0) {
            until = now < c->hold_until ? c->hold_until - now : TX_RETRY_S;
        }
        if (c->in_pos < c->in_len) {
            const double tokens = c->tokens + (now - c->refilled_at) * s->client_rate;
            const double refill = (1.0 - tokens) / s->client_rate;
            until = refill < until ? refill : until;
        }
        wait = until < wait ? until : wait;
    }
    return wait <= 0.0 ? 0 : (int)(wait * 1e3 + 0.999);
}

static void scd_poll(bus_transport *t, sim_bus *bus, int timeout_ms)
{
    server *s = (server *)t->state;
    struct pollfd fds[SOCKETCAND_MAX_CLIENTS + 1];
    int n = 0;
    int i;
    int budget = POLL_FRAMES;
    int ready = 0;
    double now = monotonic_seconds();
    fds[n].fd = s->listen_fd;
    fds[n].events = POLLIN;
    n++;
    for (i = 0; i < s->max_clients; ++i) {
        const client *c = &s->clients[i];
        const double tokens = c->tokens + (now - c->refilled_at) * s->client_rate;
        if (c->fd < 0) {
            continue;
        }
        if (c->in_pos < c->in_len && tokens >= 1.0) {
            ready = 1; /* buffered commands it may send now: do not sleep */
        }
        if (c->in_len < sizeof c->in && !c->eof) {
            fds[n].fd = c->fd; /* room in its buffer: wake up when it sends */
            fds[n].events = POLLIN;
            n++;
        }
    }
    if (poll(fds, (nfds_t)n, ready ? 0 : wait_ms(s, now, timeout_ms)) > 0 &&
        (fds[0].revents & POLLIN)) {
        accept_clients(s);
    }
    now = monotonic_seconds();
    /* round robin, so that no client is always served first */
    for (i = 0; i < s->max_clients && budget > 0; ++i) {
        client *c = &s->clients[(s->next_client + i) % s->max_clients];
        if (c->fd >= 0) {
            budget -= serve_client(s, c, bus, budget, now);
        }
    }
    s->next_client = (s->next_client + 1) % s->max_clients;
    for (i = 0; i < s->max_clients; ++i) {
        check_client(s, &s->clients[i], now);
    }
}

static void scd_send(bus_transport *t, const struct can_frame *frame)
{
    server *s = (server *)t->state;
    const double now = monotonic_seconds();
    int i;
    broadcast(s, frame, NULL);
    for (i = 0; i < s->max_clients; ++i) {
        client *c = &s->clients[i];
        if (c->fd >= 0 && c->stage == STAGE_RAW && now >= c->hold_until) {
            flush_client(s, c);
        }
    }
}

/* The node's SDO answer to a request from client `tag`: to that client, and to every client that
 * has never sent the node an SDO request (a listener such as candump sees all the traffic), for
 * which it is another client's traffic: half the queue, as a relayed frame. SDO clients do not
 * get each other's answers: a client takes the first answer after its request for its own. */
static void scd_answer(bus_transport *t, const struct can_frame *frame, unsigned tag)
{
    server *s = (server *)t->state;
    const double now = monotonic_seconds();
    char line[96];
    const int len = format_frame(frame, line, sizeof line);
    int i;
    for (i = 0; i < s->max_clients; ++i) {
        client *c = &s->clients[i];
        const int asked = tag != 0u && c->tag == tag;
        const size_t room = asked ? TX_QUEUE_BYTES : TX_QUEUE_BYTES / 2;
        if (c->fd < 0 || c->stage != STAGE_RAW || (c->sdo_client && !asked)) {
            continue;
        }
        if (queue_line(s, c, line, (size_t)len, room) == 0) {
            s->stats.frames_out += 1;
        }
        if (now >= c->hold_until) {
            flush_client(s, c);
        }
    }
}

static void scd_close(bus_transport *t)
{
    server *s = (server *)t->state;
    int i;
    if (s == NULL) {
        return;
    }
    for (i = 0; i < SOCKETCAND_MAX_CLIENTS; ++i) {
        if (s->clients[i].fd >= 0) {
            flush_client(s, &s->clients[i]);
            close(s->clients[i].fd);
        }
        free(s->clients[i].tx);
    }
    close(s->listen_fd);
    free(s);
    t->state = NULL;
}

static void free_server(server *s)
{
    int i;
    for (i = 0; i < SOCKETCAND_MAX_CLIENTS; ++i) {
        free(s->clients[i].tx);
    }
    free(s);
}

int socketcand_open(bus_transport *t, const socketcand_config *cfg, int *bound_port, char *err,
                    size_t err_len)
{
    struct sockaddr_in addr;
    struct addrinfo hints;
    struct addrinfo *found = NULL;
    socklen_t alen = sizeof addr;
    server *s;
    int i;
    int rc;
    const int one = 1;
    if (cfg->max_clients < 1 || cfg->max_clients > SOCKETCAND_MAX_CLIENTS) {
        snprintf(err, err_len, "the number of clients must be 1..%d", SOCKETCAND_MAX_CLIENTS);
        return -1;
    }
    if (cfg->port < 0 || cfg->port > 65535 || !(cfg->client_rate > 0.0) ||
        cfg->n_reserved > SOCKETCAND_MAX_RESERVED || strlen(cfg->channel) >= 64) {
        snprintf(err, err_len,
                 "socketcand: port 0..65535, a client rate > 0, a bus name of at "
                 "most 63 characters");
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
    memcpy(&addr, found->ai_addr, sizeof addr);
    freeaddrinfo(found);
    addr.sin_port = htons((uint16_t)cfg->port);
    s = (server *)calloc(1, sizeof *s);
    if (s == NULL) {
        snprintf(err, err_len, "out of memory");
        return -1;
    }
    s->max_clients = cfg->max_clients;
    s->client_rate = cfg->client_rate;
    snprintf(s->channel, sizeof s->channel, "%s", cfg->channel);
    if (cfg->n_reserved > 0u) { /* none: reserved_ids may be NULL */
        memcpy(s->reserved, cfg->reserved_ids, cfg->n_reserved * sizeof s->reserved[0]);
    }
    s->n_reserved = cfg->n_reserved;
    s->sdo_request_id = cfg->sdo_request_id;
    for (i = 0; i < SOCKETCAND_MAX_CLIENTS; ++i) {
        s->clients[i].fd = -1;
        s->clients[i].tx = (char *)malloc(TX_QUEUE_BYTES);
        if (s->clients[i].tx == NULL) {
            snprintf(err, err_len, "out of memory");
            free_server(s);
            return -1;
        }
    }
    s->listen_fd = socket(AF_INET, SOCK_STREAM, 0);
    if (s->listen_fd < 0) {
        snprintf(err, err_len, "socket: %s", strerror(errno));
        free_server(s);
        return -1;
    }
    setsockopt(s->listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (bind(s->listen_fd, (struct sockaddr *)&addr, sizeof addr) < 0 ||
        listen(s->listen_fd, SOMAXCONN) < 0) {
        snprintf(err, err_len, "cannot listen on %s:%d: %s", cfg->host, cfg->port, strerror(errno));
        close(s->listen_fd);
        free_server(s);
        return -1;
    }
    set_nonblocking(s->listen_fd);
    getsockname(s->listen_fd, (struct sockaddr *)&addr, &alen);
    *bound_port = ntohs(addr.sin_port);
    t->name = "socketcand";
    t->state = s;
    t->poll = scd_poll;
    t->send = scd_send;
    t->answer = scd_answer;
    t->close = scd_close;
    return 0;
}

const socketcand_stats *socketcand_get_stats(const bus_transport *t)
{
    return &((const server *)t->state)->stats;
}

int socketcand_clients(const bus_transport *t)
{
    const server *s = (const server *)t->state;
    int i;
    int n = 0;
    for (i = 0; i < s->max_clients; ++i) {
        n += s->clients[i].fd >= 0 && s->clients[i].stage == STAGE_RAW;
    }
    return n;
}

#ifdef SOCKETCAND_FUZZ
/* Fuzzing entry (fuzz/fuzz_socketcand.c): feed bytes to a client at each handshake stage over a
 * socketpair, and let the server parse them. */
int socketcand_fuzz_input(const uint8_t *data, size_t size, sim_bus *bus)
{
    static server s;
    static char tx[TX_QUEUE_BYTES];
    int pair[2];
    int stage;
    if (socketpair(AF_UNIX, SOCK_STREAM, 0, pair) != 0) {
        return 0;
    }
    set_nonblocking(pair[0]);
    set_nonblocking(pair[1]);
    memset(&s, 0, sizeof s);
    s.max_clients = 1;
    s.reserved[0] = 0x181u;
    s.n_reserved = 1u;
    snprintf(s.channel, sizeof s.channel, "vcan0");
    for (stage = STAGE_HI; stage <= STAGE_RAW; ++stage) {
        client *c = &s.clients[0];
        size_t off = 0;
        memset(c, 0, sizeof *c);
        c->fd = pair[0];
        c->tx = tx;
        c->stage = (enum stage)stage;
        while (off < size && c->fd >= 0) {
            const size_t chunk = size - off < sizeof c->in ? size - off : sizeof c->in;
            memcpy(c->in, data + off, chunk);
            c->in_len = chunk;
            c->in_pos = 0;
            off += chunk;
            while (c->fd >= 0 && c->in_len > 0) {
                (void)consume(&s, c, bus, POLL_FRAMES, 1.0);
            }
        }
        if (c->fd < 0) {
            pair[0] = socket(AF_UNIX, SOCK_STREAM, 0); /* dropped: a fresh descriptor */
        }
    }
    close(pair[0]);
    close(pair[1]);
    return 0;
}
#endif
