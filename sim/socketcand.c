/* socketcand.c: see socketcand.h. */
#define _DEFAULT_SOURCE
#include "socketcand.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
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

typedef struct {
    int fd;
    enum stage stage;
    double hold_until;   /* monotonic seconds: frames wait until then */
    double connected_at; /* for the handshake timeout */
    char rx[LINE_MAX_CHARS + 1];
    size_t rx_len;
    int discarding;      /* inside an overlong line */
    char *tx;
    size_t tx_len;
} client;

typedef struct {
    int listen_fd;
    int max_clients;
    char channel[64];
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
    c->tx_len = 0;
    c->rx_len = 0;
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

static int queue_line(server *s, client *c, const char *line, size_t len)
{
    if (c->tx_len + len > TX_QUEUE_BYTES) {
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

/* To every raw-mode client except `except` (NULL: all). */
static void broadcast(server *s, const struct can_frame *f, const client *except)
{
    char line[96];
    const int len = format_frame(f, line, sizeof line);
    int i;
    for (i = 0; i < s->max_clients; ++i) {
        client *c = &s->clients[i];
        if (c->fd >= 0 && c->stage == STAGE_RAW && c != except) {
            if (queue_line(s, c, line, (size_t)len) == 0) {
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

static void handle_command(server *s, client *c, char *body, sim_bus *bus)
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
            return;
        }
    } else if (c->stage == STAGE_OPEN) {
        if (strncmp(body, "rawmode", 7) == 0) {
            c->stage = STAGE_RAW;
            reply(s, c, "< ok >");
            c->hold_until = monotonic_seconds() + HOLD_AFTER_RAWMODE_S;
            return;
        }
    } else {
        if (strncmp(body, "echo", 4) == 0 && (body[4] == '\0' || body[4] == ' ')) {
            queue_line(s, c, "< echo >", 8);
            return;
        }
        if (parse_send(body, &f)) {
            s->stats.frames_in += 1;
            broadcast(s, &f, c);
            bus_receive(bus, &f);
            return;
        }
    }
    s->stats.bad_lines += 1;
}

/* Split the received bytes into "< ... >" commands; everything else is noise. */
static void consume(server *s, client *c, const char *data, size_t n, sim_bus *bus)
{
    size_t i;
    for (i = 0; i < n && c->fd >= 0; ++i) {
        const char ch = data[i];
        if (c->discarding) {
            if (ch == '>') {
                c->discarding = 0;
            }
            continue;
        }
        if (c->rx_len == 0 && ch != '<') {
            if (ch != ' ' && ch != '\n' && ch != '\r' && ch != '\t') {
                s->stats.bad_lines += (ch == '>') ? 1u : 0u;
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
            handle_command(s, c, c->rx + 1, bus);
            c->rx_len = 0;
        }
    }
}

static void accept_clients(server *s)
{
    for (;;) {
        int i;
        int slot = -1;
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
            setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
            setsockopt(fd, SOL_SOCKET, SO_KEEPALIVE, &one, sizeof one);
        }
        s->clients[slot].connected_at = monotonic_seconds();
        s->stats.accepted += 1;
        s->clients[slot].fd = fd;
        s->clients[slot].stage = STAGE_HI;
        s->clients[slot].rx_len = 0;
        s->clients[slot].discarding = 0;
        s->clients[slot].tx_len = 0;
        reply(s, &s->clients[slot], "< hi >");
    }
}

static void scd_poll(bus_transport *t, sim_bus *bus, int timeout_ms)
{
    server *s = (server *)t->state;
    struct pollfd fds[SOCKETCAND_MAX_CLIENTS + 1];
    int map[SOCKETCAND_MAX_CLIENTS + 1];
    int n = 0;
    int i;
    const double now = monotonic_seconds();
    fds[n].fd = s->listen_fd;
    fds[n].events = POLLIN;
    map[n++] = -1;
    for (i = 0; i < s->max_clients; ++i) {
        if (s->clients[i].fd >= 0) {
            fds[n].fd = s->clients[i].fd;
            fds[n].events = POLLIN;
            map[n++] = i;
        }
    }
    if (poll(fds, (nfds_t)n, timeout_ms) > 0) {
        for (i = 0; i < n; ++i) {
            if (map[i] < 0) {
                if (fds[i].revents & POLLIN) {
                    accept_clients(s);
                }
                continue;
            }
            if (fds[i].revents & (POLLIN | POLLHUP | POLLERR)) {
                client *c = &s->clients[map[i]];
                char buf[4096];
                ssize_t got = 0;
                while (c->fd >= 0 && (got = recv(c->fd, buf, sizeof buf, MSG_DONTWAIT)) > 0) {
                    consume(s, c, buf, (size_t)got, bus);
                }
                if (c->fd >= 0 && (got == 0 || (got < 0 && errno != EAGAIN &&
                                                errno != EWOULDBLOCK && errno != EINTR))) {
                    drop_client(s, c);
                }
            }
        }
    }
    for (i = 0; i < s->max_clients; ++i) {
        client *c = &s->clients[i];
        if (c->fd >= 0 && c->stage != STAGE_RAW && now - c->connected_at > HANDSHAKE_TIMEOUT_S) {
            s->stats.handshake_timeouts += 1;
            drop_client(s, c);
            continue;
        }
        if (c->fd >= 0 && (c->stage != STAGE_RAW || now >= c->hold_until)) {
            flush_client(s, c);
        }
    }
}

static void scd_send(bus_transport *t, const struct can_frame *frame)
{
    server *s = (server *)t->state;
    int i;
    broadcast(s, frame, NULL);
    for (i = 0; i < s->max_clients; ++i) {
        client *c = &s->clients[i];
        if (c->fd >= 0 && c->stage == STAGE_RAW && monotonic_seconds() >= c->hold_until) {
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

int socketcand_open(bus_transport *t, const char *host, int port, const char *channel,
                    int max_clients, int *bound_port, char *err, size_t err_len)
{
    struct sockaddr_in addr;
    socklen_t alen = sizeof addr;
    server *s;
    int i;
    const int one = 1;
    if (max_clients < 1 || max_clients > SOCKETCAND_MAX_CLIENTS) {
        snprintf(err, err_len, "the number of clients must be 1..%d", SOCKETCAND_MAX_CLIENTS);
        return -1;
    }
    memset(&addr, 0, sizeof addr);
    addr.sin_family = AF_INET;
    addr.sin_port = htons((uint16_t)port);
    if (inet_pton(AF_INET, host, &addr.sin_addr) != 1) {
        snprintf(err, err_len, "'%s' is not an IPv4 address (e.g. 127.0.0.1)", host);
        return -1;
    }
    s = (server *)calloc(1, sizeof *s);
    if (s == NULL) {
        snprintf(err, err_len, "out of memory");
        return -1;
    }
    s->max_clients = max_clients;
    snprintf(s->channel, sizeof s->channel, "%s", channel);
    for (i = 0; i < SOCKETCAND_MAX_CLIENTS; ++i) {
        s->clients[i].fd = -1;
        s->clients[i].tx = (char *)malloc(TX_QUEUE_BYTES);
        if (s->clients[i].tx == NULL) {
            snprintf(err, err_len, "out of memory");
            return -1;
        }
    }
    s->listen_fd = socket(AF_INET, SOCK_STREAM, 0);
    if (s->listen_fd < 0) {
        snprintf(err, err_len, "socket: %s", strerror(errno));
        return -1;
    }
    setsockopt(s->listen_fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (bind(s->listen_fd, (struct sockaddr *)&addr, sizeof addr) < 0 ||
        listen(s->listen_fd, 16) < 0) {
        snprintf(err, err_len, "cannot listen on %s:%d: %s", host, port, strerror(errno));
        close(s->listen_fd);
        return -1;
    }
    set_nonblocking(s->listen_fd);
    getsockname(s->listen_fd, (struct sockaddr *)&addr, &alen);
    *bound_port = ntohs(addr.sin_port);
    t->name = "socketcand";
    t->state = s;
    t->poll = scd_poll;
    t->send = scd_send;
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
    snprintf(s.channel, sizeof s.channel, "vcan0");
    for (stage = STAGE_HI; stage <= STAGE_RAW; ++stage) {
        client *c = &s.clients[0];
        memset(c, 0, sizeof *c);
        c->fd = pair[0];
        c->tx = tx;
        c->stage = (enum stage)stage;
        consume(&s, c, (const char *)data, size, bus);
        if (c->fd < 0) {
            pair[0] = socket(AF_UNIX, SOCK_STREAM, 0); /* dropped: a fresh descriptor */
        }
    }
    close(pair[0]);
    close(pair[1]);
    return 0;
}
#endif
