/* sdo.c: the node's SDO server (CiA 301): expedited and segmented upload and download, one
 * transfer at a time; block transfers are answered "command specifier not valid". See
 * lsvd/node.h and lsvd/od.h. */
#include <string.h>

#include "node_internal.h"

enum { SDO_IDLE = 0, SDO_DOWNLOAD = 1, SDO_UPLOAD = 2 };

static void respond(lsvd_node *n, const uint8_t data[8])
{
    lsvd_can_frame f;
    f.id = 0x580u + n->node_id;
    f.len = 8u;
    memcpy(f.data, data, 8u);
    lsvd_node_send_sdo(n, &f);
}

static void respond_abort(lsvd_node *n, uint16_t index, uint8_t sub, uint32_t code)
{
    const uint8_t d[8] = {
        0x80u,         (uint8_t)index,       (uint8_t)(index >> 8), sub,
        (uint8_t)code, (uint8_t)(code >> 8), (uint8_t)(code >> 16), (uint8_t)(code >> 24)};
    n->sdo.state = SDO_IDLE;
    n->sdo_aborts += 1u;
    respond(n, d);
}

static void respond_header(lsvd_node *n, uint8_t command, uint16_t index, uint8_t sub,
                           const uint8_t payload[4])
{
    uint8_t d[8] = {command, (uint8_t)index, (uint8_t)(index >> 8), sub, 0u, 0u, 0u, 0u};
    if (payload != NULL) {
        memcpy(d + 4, payload, 4u);
    }
    respond(n, d);
}

/* A segmented transfer begins: its object, toggle 0, nothing moved yet, the timeout running. */
static void begin_transfer(lsvd_node *n, uint8_t state, uint16_t index, uint8_t sub)
{
    n->sdo.state = state;
    n->sdo.index = index;
    n->sdo.sub = sub;
    n->sdo.toggle = 0u;
    n->sdo.offset = 0u;
    n->sdo.deadline_us = n->now_us + LSVD_SDO_TIMEOUT_US;
}

static void initiate_download(lsvd_node *n, const uint8_t *d, uint16_t index, uint8_t sub)
{
    const bool expedited = (d[0] & 0x02u) != 0u;
    const bool sized = (d[0] & 0x01u) != 0u;
    uint32_t abort = 0u;
    const lsvd_od_entry *e = lsvd_od_find(index, sub, &abort);
    if (e == NULL) {
        respond_abort(n, index, sub, abort);
        return;
    }
    if (expedited) {
        const size_t size = sized ? 4u - ((d[0] >> 2) & 3u) : 4u;
        abort = lsvd_node_od_write(n, index, sub, d + 4, size);
        if (abort != 0u) {
            respond_abort(n, index, sub, abort);
        } else {
            n->sdo.state = SDO_IDLE;
            respond_header(n, 0x60u, index, sub, NULL);
        }
        return;
    }
    if (!(e->flags & LSVD_OD_WRITE)) {
        respond_abort(n, index, sub, LSVD_SDO_ABORT_READ_ONLY);
        return;
    }
    n->sdo.size =
        sized ? (uint32_t)d[4] | (uint32_t)d[5] << 8 | (uint32_t)d[6] << 16 | (uint32_t)d[7] << 24
              : 0u;
    if (n->sdo.size > LSVD_OD_MAX_BYTES) {
        respond_abort(n, index, sub, LSVD_SDO_ABORT_LENGTH);
        return;
    }
    begin_transfer(n, SDO_DOWNLOAD, index, sub);
    respond_header(n, 0x60u, index, sub, NULL);
}

static void download_segment(lsvd_node *n, const uint8_t *d)
{
    const uint8_t toggle = (uint8_t)((d[0] >> 4) & 1u);
    const uint32_t count = 7u - ((d[0] >> 1) & 7u);
    const bool last = (d[0] & 1u) != 0u;
    uint32_t abort;
    if (toggle != n->sdo.toggle) {
        respond_abort(n, n->sdo.index, n->sdo.sub, LSVD_SDO_ABORT_TOGGLE);
        return;
    }
    if (n->sdo.offset + count > LSVD_OD_MAX_BYTES) {
        respond_abort(n, n->sdo.index, n->sdo.sub, LSVD_SDO_ABORT_LENGTH);
        return;
    }
    memcpy(n->sdo.buffer + n->sdo.offset, d + 1, count);
    n->sdo.offset += count;
    n->sdo.toggle = (uint8_t)(toggle ^ 1u);
    n->sdo.deadline_us = n->now_us + LSVD_SDO_TIMEOUT_US;
    if (last) {
        if (n->sdo.size != 0u && n->sdo.offset != n->sdo.size) {
            respond_abort(n, n->sdo.index, n->sdo.sub, LSVD_SDO_ABORT_LENGTH);
            return;
        }
        abort = lsvd_node_od_write(n, n->sdo.index, n->sdo.sub, n->sdo.buffer, n->sdo.offset);
        if (abort != 0u) {
            respond_abort(n, n->sdo.index, n->sdo.sub, abort);
            return;
        }
        n->sdo.state = SDO_IDLE;
    }
    {
        const uint8_t r[8] = {
            (uint8_t)(0x20u | (uint8_t)(toggle << 4)), 0u, 0u, 0u, 0u, 0u, 0u, 0u};
        respond(n, r);
    }
}

static void initiate_upload(lsvd_node *n, uint16_t index, uint8_t sub)
{
    size_t len = 0u;
    const uint32_t abort =
        lsvd_node_od_read(n, index, sub, n->sdo.buffer, sizeof n->sdo.buffer, &len);
    if (abort != 0u) {
        respond_abort(n, index, sub, abort);
        return;
    }
    if (len <= 4u) {
        uint8_t payload[4] = {0u, 0u, 0u, 0u};
        memcpy(payload, n->sdo.buffer, len);
        n->sdo.state = SDO_IDLE;
        respond_header(n, (uint8_t)(0x43u | (uint8_t)((4u - len) << 2)), index, sub, payload);
        return;
    }
    {
        const uint8_t size[4] = {(uint8_t)len, (uint8_t)(len >> 8), 0u, 0u};
        n->sdo.size = (uint32_t)len;
        begin_transfer(n, SDO_UPLOAD, index, sub);
        respond_header(n, 0x41u, index, sub, size);
    }
}

static void upload_segment(lsvd_node *n, const uint8_t *d)
{
    const uint8_t toggle = (uint8_t)((d[0] >> 4) & 1u);
    const uint32_t left = n->sdo.size - n->sdo.offset;
    const uint32_t count = left < 7u ? left : 7u;
    uint8_t r[8] = {0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u};
    if (toggle != n->sdo.toggle) {
        respond_abort(n, n->sdo.index, n->sdo.sub, LSVD_SDO_ABORT_TOGGLE);
        return;
    }
    memcpy(r + 1, n->sdo.buffer + n->sdo.offset, count);
    n->sdo.offset += count;
    r[0] = (uint8_t)((uint8_t)(toggle << 4) | (uint8_t)((7u - count) << 1));
    if (n->sdo.offset == n->sdo.size) {
        r[0] = (uint8_t)(r[0] | 1u);
        n->sdo.state = SDO_IDLE;
    }
    n->sdo.toggle = (uint8_t)(toggle ^ 1u);
    n->sdo.deadline_us = n->now_us + LSVD_SDO_TIMEOUT_US;
    respond(n, r);
}

void lsvd_sdo_request(lsvd_node *n, const lsvd_can_frame *f)
{
    const uint8_t *d = f->data;
    const unsigned ccs = d[0] >> 5;
    const uint16_t index = (uint16_t)(d[1] | (uint16_t)(d[2] << 8));
    const uint8_t sub = d[3];
    n->sdo_requests += 1u;
    switch (ccs) {
    case 1u:
        initiate_download(n, d, index, sub);
        break;
    case 2u:
        initiate_upload(n, index, sub);
        break;
    case 0u: /* a segment carries data where an initiate has the index: none to quote */
        if (n->sdo.state == SDO_DOWNLOAD) {
            download_segment(n, d);
        } else {
            respond_abort(n, 0u, 0u, LSVD_SDO_ABORT_COMMAND);
        }
        break;
    case 3u:
        if (n->sdo.state == SDO_UPLOAD) {
            upload_segment(n, d);
        } else {
            respond_abort(n, 0u, 0u, LSVD_SDO_ABORT_COMMAND);
        }
        break;
    case 4u:
        n->sdo.state = SDO_IDLE; /* the client aborted: no answer */
        break;
    default:
        respond_abort(n, index, sub, LSVD_SDO_ABORT_COMMAND); /* block transfers and beyond */
        break;
    }
}

void lsvd_sdo_process(lsvd_node *n)
{
    if (n->sdo.state != SDO_IDLE && n->now_us > n->sdo.deadline_us) {
        respond_abort(n, n->sdo.index, n->sdo.sub, LSVD_SDO_ABORT_TIMEOUT);
    }
}
