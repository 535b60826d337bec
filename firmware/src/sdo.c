/* sdo.c: the node's SDO server (CiA 301): expedited and segmented upload and download, one
 * transfer at a time; block transfers are answered "command specifier not valid". See
 * lsvd/sdo.h. */
#include "lsvd/sdo.h"

#include <stdbool.h>
#include <string.h>

enum { SDO_IDLE = 0, SDO_DOWNLOAD = 1, SDO_UPLOAD = 2, SDO_WAITING = 3 };

/* What a request is handled with: the server, the dictionary, the answers' queue, the time. */
typedef struct {
    lsvd_sdo_server *s;
    const lsvd_od *od;
    lsvd_frame_queue *out;
    uint64_t now_us;
} request;

static void respond(lsvd_sdo_server *s, lsvd_frame_queue *out, const uint8_t data[8])
{
    lsvd_can_frame f;
    f.id = 0x580u + s->node_id;
    f.len = 8u;
    memcpy(f.data, data, 8u);
    lsvd_frame_queue_push(out, &f);
}

static void respond_abort(lsvd_sdo_server *s, lsvd_frame_queue *out, uint16_t index, uint8_t sub,
                          uint32_t code)
{
    const uint8_t d[8] = {
        0x80u,         (uint8_t)index,       (uint8_t)(index >> 8), sub,
        (uint8_t)code, (uint8_t)(code >> 8), (uint8_t)(code >> 16), (uint8_t)(code >> 24)};
    s->state = SDO_IDLE;
    s->aborts += 1u;
    respond(s, out, d);
}

static void respond_header(const request *r, uint8_t command, uint16_t index, uint8_t sub,
                           const uint8_t payload[4])
{
    uint8_t d[8] = {command, (uint8_t)index, (uint8_t)(index >> 8), sub, 0u, 0u, 0u, 0u};
    if (payload != NULL) {
        memcpy(d + 4, payload, 4u);
    }
    respond(r->s, r->out, d);
}

/* A segmented transfer begins: its object, toggle 0, nothing moved yet, the timeout running. */
static void begin_transfer(const request *r, uint8_t state, uint16_t index, uint8_t sub)
{
    r->s->state = state;
    r->s->index = index;
    r->s->sub = sub;
    r->s->toggle = 0u;
    r->s->offset = 0u;
    r->s->deadline_us = r->now_us + LSVD_SDO_TIMEOUT_US;
}

/* A download's confirmation: 0x60 with the object (an initiate's), or a segment's 0x20 | toggle
 * (its data bytes 0). */
static void confirm(lsvd_sdo_server *s, lsvd_frame_queue *out, uint8_t command)
{
    uint8_t d[8] = {command, 0u, 0u, 0u, 0u, 0u, 0u, 0u};
    if (command == 0x60u) {
        d[1] = (uint8_t)s->index;
        d[2] = (uint8_t)(s->index >> 8);
        d[3] = s->sub;
    }
    s->state = SDO_IDLE;
    respond(s, out, d);
}

/* The dictionary's answer to a complete download of (index, sub): confirmed with `command`,
 * aborted, or held (LSVD_OD_DEFERRED) until lsvd_sdo_server_complete, its timeout running. */
static void downloaded(const request *r, uint16_t index, uint8_t sub, uint32_t abort,
                       uint8_t command)
{
    lsvd_sdo_server *s = r->s;
    s->index = index;
    s->sub = sub;
    if (abort == LSVD_OD_DEFERRED) {
        s->state = SDO_WAITING;
        s->confirm = command;
        s->deadline_us = r->now_us + LSVD_SDO_TIMEOUT_US;
    } else if (abort != 0u) {
        respond_abort(s, r->out, index, sub, abort);
    } else {
        confirm(s, r->out, command);
    }
}

static void initiate_download(const request *r, const uint8_t *d, uint16_t index, uint8_t sub)
{
    lsvd_sdo_server *s = r->s;
    const bool expedited = (d[0] & 0x02u) != 0u;
    const bool sized = (d[0] & 0x01u) != 0u;
    uint32_t abort = 0u;
    const lsvd_od_entry *e = lsvd_od_find(index, sub, &abort);
    if (e == NULL) {
        respond_abort(s, r->out, index, sub, abort);
        return;
    }
    if (expedited) {
        const size_t size = sized ? 4u - ((d[0] >> 2) & 3u) : 4u;
        downloaded(r, index, sub, lsvd_od_write(r->od, index, sub, d + 4, size), 0x60u);
        return;
    }
    if (!(e->flags & LSVD_OD_WRITE)) {
        respond_abort(s, r->out, index, sub, LSVD_SDO_ABORT_READ_ONLY);
        return;
    }
    s->size =
        sized ? (uint32_t)d[4] | (uint32_t)d[5] << 8 | (uint32_t)d[6] << 16 | (uint32_t)d[7] << 24
              : 0u;
    if (s->size > LSVD_OD_MAX_BYTES) {
        respond_abort(s, r->out, index, sub, LSVD_SDO_ABORT_LENGTH);
        return;
    }
    begin_transfer(r, SDO_DOWNLOAD, index, sub);
    respond_header(r, 0x60u, index, sub, NULL);
}

static void download_segment(const request *r, const uint8_t *d)
{
    lsvd_sdo_server *s = r->s;
    const uint8_t toggle = (uint8_t)((d[0] >> 4) & 1u);
    const uint32_t count = 7u - ((d[0] >> 1) & 7u);
    const bool last = (d[0] & 1u) != 0u;
    if (toggle != s->toggle) {
        respond_abort(s, r->out, s->index, s->sub, LSVD_SDO_ABORT_TOGGLE);
        return;
    }
    if (s->offset + count > LSVD_OD_MAX_BYTES) {
        respond_abort(s, r->out, s->index, s->sub, LSVD_SDO_ABORT_LENGTH);
        return;
    }
    memcpy(s->buffer + s->offset, d + 1, count);
    s->offset += count;
    s->toggle = (uint8_t)(toggle ^ 1u);
    s->deadline_us = r->now_us + LSVD_SDO_TIMEOUT_US;
    if (!last) {
        const uint8_t a[8] = {
            (uint8_t)(0x20u | (uint8_t)(toggle << 4)), 0u, 0u, 0u, 0u, 0u, 0u, 0u};
        respond(s, r->out, a);
        return;
    }
    if (s->size != 0u && s->offset != s->size) {
        respond_abort(s, r->out, s->index, s->sub, LSVD_SDO_ABORT_LENGTH);
        return;
    }
    downloaded(r, s->index, s->sub, lsvd_od_write(r->od, s->index, s->sub, s->buffer, s->offset),
               (uint8_t)(0x20u | (uint8_t)(toggle << 4)));
}

static void initiate_upload(const request *r, uint16_t index, uint8_t sub)
{
    lsvd_sdo_server *s = r->s;
    size_t len = 0u;
    const uint32_t abort = lsvd_od_read(r->od, index, sub, s->buffer, sizeof s->buffer, &len);
    if (abort != 0u) {
        respond_abort(s, r->out, index, sub, abort);
        return;
    }
    if (len <= 4u) {
        uint8_t payload[4] = {0u, 0u, 0u, 0u};
        memcpy(payload, s->buffer, len);
        s->state = SDO_IDLE;
        respond_header(r, (uint8_t)(0x43u | (uint8_t)((4u - len) << 2)), index, sub, payload);
        return;
    }
    {
        const uint8_t size[4] = {(uint8_t)len, (uint8_t)(len >> 8), 0u, 0u};
        s->size = (uint32_t)len;
        begin_transfer(r, SDO_UPLOAD, index, sub);
        respond_header(r, 0x41u, index, sub, size);
    }
}

static void upload_segment(const request *r, const uint8_t *d)
{
    lsvd_sdo_server *s = r->s;
    const uint8_t toggle = (uint8_t)((d[0] >> 4) & 1u);
    const uint32_t left = s->size - s->offset;
    const uint32_t count = left < 7u ? left : 7u;
    uint8_t a[8] = {0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u};
    if (toggle != s->toggle) {
        respond_abort(s, r->out, s->index, s->sub, LSVD_SDO_ABORT_TOGGLE);
        return;
    }
    memcpy(a + 1, s->buffer + s->offset, count);
    s->offset += count;
    a[0] = (uint8_t)((uint8_t)(toggle << 4) | (uint8_t)((7u - count) << 1));
    if (s->offset == s->size) {
        a[0] = (uint8_t)(a[0] | 1u);
        s->state = SDO_IDLE;
    }
    s->toggle = (uint8_t)(toggle ^ 1u);
    s->deadline_us = r->now_us + LSVD_SDO_TIMEOUT_US;
    respond(s, r->out, a);
}

void lsvd_sdo_server_init(lsvd_sdo_server *server, uint8_t node_id)
{
    memset(server, 0, sizeof *server);
    server->node_id = node_id;
}

void lsvd_sdo_server_reset(lsvd_sdo_server *server)
{
    server->state = SDO_IDLE;
}

void lsvd_sdo_server_receive(lsvd_sdo_server *server, const lsvd_can_frame *frame, uint64_t now_us,
                             const lsvd_od *od, lsvd_frame_queue *out)
{
    const request r = {server, od, out, now_us};
    const uint8_t *d = frame->data;
    const unsigned ccs = d[0] >> 5;
    const uint16_t index = (uint16_t)(d[1] | (uint16_t)(d[2] << 8));
    const uint8_t sub = d[3];
    server->requests += 1u;
    if (server->state == SDO_WAITING && ccs != 4u) {
        /* one transfer at a time: the stored parameters' answer is still to come */
        const uint8_t busy[8] = {0x80u,
                                 (uint8_t)index,
                                 (uint8_t)(index >> 8),
                                 sub,
                                 (uint8_t)LSVD_SDO_ABORT_STATE,
                                 (uint8_t)(LSVD_SDO_ABORT_STATE >> 8),
                                 (uint8_t)(LSVD_SDO_ABORT_STATE >> 16),
                                 (uint8_t)(LSVD_SDO_ABORT_STATE >> 24)};
        server->aborts += 1u;
        respond(server, out, busy);
        return;
    }
    switch (ccs) {
    case 1u:
        initiate_download(&r, d, index, sub);
        break;
    case 2u:
        initiate_upload(&r, index, sub);
        break;
    case 0u: /* a segment carries data where an initiate has the index: none to quote */
        if (server->state == SDO_DOWNLOAD) {
            download_segment(&r, d);
        } else {
            respond_abort(server, out, 0u, 0u, LSVD_SDO_ABORT_COMMAND);
        }
        break;
    case 3u:
        if (server->state == SDO_UPLOAD) {
            upload_segment(&r, d);
        } else {
            respond_abort(server, out, 0u, 0u, LSVD_SDO_ABORT_COMMAND);
        }
        break;
    case 4u:
        server->state = SDO_IDLE; /* the client aborted: no answer */
        break;
    default:
        respond_abort(server, out, index, sub, LSVD_SDO_ABORT_COMMAND); /* block transfers */
        break;
    }
}

void lsvd_sdo_server_complete(lsvd_sdo_server *server, uint32_t abort, lsvd_frame_queue *out)
{
    if (server->state != SDO_WAITING) {
        return;
    }
    if (abort != 0u) {
        respond_abort(server, out, server->index, server->sub, abort);
    } else {
        confirm(server, out, server->confirm);
    }
}

void lsvd_sdo_server_process(lsvd_sdo_server *server, uint64_t now_us, lsvd_frame_queue *out,
                             uint32_t *next_us)
{
    if (server->state == SDO_IDLE) {
        return;
    }
    if (now_us > server->deadline_us) {
        respond_abort(server, out, server->index, server->sub, LSVD_SDO_ABORT_TIMEOUT);
        return;
    }
    lsvd_next_due(next_us, now_us, server->deadline_us + 1u); /* idle for longer than the timeout */
}
