/* transports.c: the --can arguments opened as transports, and the ready line. See transports.h. */
#define _POSIX_C_SOURCE 200809L
#include "transports.h"

#include <net/if.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json.h"
#include "lsvd/node.h"
#include "socketcan.h"
#include "socketcand.h"
#include "socketcand_client.h"

typedef struct {
    const char *kind;
    char host[64];
    char channel[64];
    int port;
} opened;

/* "PREFIX:HOST:PORT[:BUS]" (PREFIX socketcand or socketcand-client): 0, or -1 when
 * malformed. */
static int parse_socketcand(const char *arg, char host[64], int *port, char channel[64])
{
    const char *h = strchr(arg, ':') + 1;
    const char *colon = strchr(h, ':');
    const char *bus;
    char digits[8];
    size_t hl;
    size_t pl;
    size_t i;
    if (colon == NULL) {
        return -1;
    }
    hl = (size_t)(colon - h);
    bus = strchr(colon + 1, ':');
    pl = bus != NULL ? (size_t)(bus - colon - 1) : strlen(colon + 1);
    if (hl == 0 || hl >= 64 || pl == 0 || pl > 5) {
        return -1;
    }
    memcpy(host, h, hl);
    host[hl] = '\0';
    memcpy(digits, colon + 1, pl);
    digits[pl] = '\0';
    for (i = 0; i < pl; ++i) {
        if (digits[i] < '0' || digits[i] > '9') {
            return -1;
        }
    }
    *port = atoi(digits);
    if (*port > 65535) {
        return -1;
    }
    if (bus != NULL) {
        if (strlen(bus + 1) == 0 || strlen(bus + 1) >= 64) {
            return -1;
        }
        snprintf(channel, 64, "%s", bus + 1);
    } else {
        snprintf(channel, 64, "vcan0");
    }
    return 0;
}

static int open_socketcand(const settings *st, const char *arg, bus_transport *t, opened *o,
                           char *err, size_t err_len)
{
    uint32_t ids[SOCKETCAND_MAX_RESERVED];
    socketcand_config sc;
    if (parse_socketcand(arg, o->host, &o->port, o->channel) != 0) {
        snprintf(err, err_len,
                 "--can socketcand:HOST:PORT[:BUS] (PORT 0..65535, HOST and BUS at most 63 "
                 "characters), got '%s'",
                 arg);
        return TRANSPORTS_USAGE;
    }
    sc.host = o->host;
    sc.port = o->port;
    sc.channel = o->channel;
    sc.max_clients = (int)st->max_clients;
    sc.client_rate = st->client_rate;
    sc.reserved_ids = ids;
    sc.n_reserved = lsvd_node_transmit_ids((uint8_t)st->node_id, ids, SOCKETCAND_MAX_RESERVED);
    sc.sdo_request_id = 0x600u + (uint32_t)st->node_id;
    if (socketcand_open(t, &sc, &o->port, err, err_len) != 0) {
        /* a host that does not resolve is an argument error */
        return strstr(err, "resolve") != NULL ? TRANSPORTS_USAGE : TRANSPORTS_RUNTIME;
    }
    o->kind = "socketcand";
    if (!st->quiet) {
        fprintf(stderr, "lsvd-sim: socketcand serving bus '%s' on %s:%d (node %lld)\n", o->channel,
                o->host, o->port, st->node_id);
    }
    return TRANSPORTS_OK;
}

static int open_client(const settings *st, const char *arg, bus_transport *t, opened *o, char *err,
                       size_t err_len)
{
    socketcand_client_config sc;
    if (parse_socketcand(arg, o->host, &o->port, o->channel) != 0 || o->port == 0) {
        snprintf(err, err_len,
                 "--can socketcand-client:HOST:PORT[:BUS] (PORT 1..65535, HOST and BUS at most 63 "
                 "characters), got '%s'",
                 arg);
        return TRANSPORTS_USAGE;
    }
    sc.host = o->host;
    sc.port = o->port;
    sc.channel = o->channel;
    if (socketcand_client_open(t, &sc, err, err_len) != 0) {
        return strstr(err, "resolve") != NULL ? TRANSPORTS_USAGE : TRANSPORTS_RUNTIME;
    }
    o->kind = "socketcand-client";
    if (!st->quiet) {
        fprintf(stderr, "lsvd-sim: joined bus '%s' of the socketcand server %s:%d (node %lld)\n",
                o->channel, o->host, o->port, st->node_id);
    }
    return TRANSPORTS_OK;
}

static int open_socketcan(const settings *st, const char *arg, bus_transport *t, opened *o,
                          char *err, size_t err_len)
{
    const char *ifname = arg + strlen("socketcan:");
    if (*ifname == '\0' || strlen(ifname) >= IF_NAMESIZE) {
        snprintf(err, err_len, "--can socketcan:IFNAME (1..15 characters), got '%s'", arg);
        return TRANSPORTS_USAGE;
    }
    if (socketcan_open(t, ifname, err, err_len) != 0) {
        return TRANSPORTS_RUNTIME;
    }
    o->kind = "socketcan";
    snprintf(o->channel, sizeof o->channel, "%s", ifname);
    if (!st->quiet) {
        fprintf(stderr, "lsvd-sim: SocketCAN on %s (node %lld)\n", ifname, st->node_id);
    }
    return TRANSPORTS_OK;
}

static void ready_line(const settings *st, const opened *o, int n)
{
    json_writer w;
    int i;
    json_begin(&w, stderr);
    json_bool(&w, "ready", 1);
    json_uint(&w, "node_id", (uint64_t)st->node_id);
    json_array(&w, "transports");
    for (i = 0; i < n; ++i) {
        json_object(&w, NULL);
        json_str(&w, "kind", o[i].kind);
        if (strncmp(o[i].kind, "socketcand", 10) == 0) {
            json_str(&w, "host", o[i].host);
            json_int(&w, "port", o[i].port);
        }
        json_str(&w, "channel", o[i].channel);
        json_close(&w);
    }
    json_close_array(&w);
    json_end(&w);
    fflush(stderr);
}

int transports_open(const settings *st, sim_bus *bus, char *err, size_t err_len)
{
    opened o[BUS_MAX_TRANSPORTS];
    int i;
    for (i = 0; i < st->n_can; ++i) {
        bus_transport t;
        const char *arg = st->can[i];
        int rc;
        memset(&t, 0, sizeof t);
        memset(&o[i], 0, sizeof o[i]);
        if (strncmp(arg, "socketcand:", 11) == 0) {
            rc = open_socketcand(st, arg, &t, &o[i], err, err_len);
        } else if (strncmp(arg, "socketcand-client:", 18) == 0) {
            rc = open_client(st, arg, &t, &o[i], err, err_len);
        } else if (strncmp(arg, "socketcan:", 10) == 0) {
            rc = open_socketcan(st, arg, &t, &o[i], err, err_len);
        } else {
            snprintf(err, err_len,
                     "--can needs socketcand:HOST:PORT, socketcand-client:HOST:PORT or "
                     "socketcan:IFNAME, got '%s'",
                     arg);
            rc = TRANSPORTS_USAGE;
        }
        if (rc != TRANSPORTS_OK) {
            return rc;
        }
        bus_add(bus, &t);
    }
    if (st->n_can > 0) {
        ready_line(st, o, st->n_can);
    }
    return TRANSPORTS_OK;
}
