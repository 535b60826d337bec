/*
 * test_store.c: C-level tests of the node's stored parameters (0x1010, 0x1011, node_store.c),
 * its heartbeat consumer (0x1016, hbconsumer.c), the error behaviour (0x1029) and the SYNC of a
 * wrong length, driven as an integration drives the node: frames in, time passed in, frames out,
 * the block written and read back. The block's checksum is checked against a CRC-32 of its own
 * (a table, zlib's polynomial), not the firmware's. Part of the test_kernel binary (check.h).
 */
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "check.h"
#include "lsvd/controller.h"
#include "lsvd/node.h"

static lsvd_controller ctrl;
static lsvd_node node;
static lsvd_can_frame out[64];
static int n_out;
static uint64_t now;

static void drain(void)
{
    n_out = 0;
    while (n_out < 64 && lsvd_node_pop(&node, &out[n_out]) == LSVD_NODE_FRAME) {
        ++n_out;
    }
}

static const lsvd_can_frame *sent(uint32_t id)
{
    int i;
    for (i = n_out - 1; i >= 0; --i) {
        if (out[i].id == id) {
            return &out[i];
        }
    }
    return NULL;
}

static uint32_t le32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static void set_le32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

/* The EMCY of this drain with this code: its detail, or -1 when none was sent. */
static long emcy_detail(uint16_t code)
{
    int i;
    for (i = n_out - 1; i >= 0; --i) {
        if (out[i].id == 0x081u && (uint16_t)(out[i].data[0] | out[i].data[1] << 8) == code) {
            return (long)(out[i].data[6] | out[i].data[7] << 8);
        }
    }
    return -1;
}

static int emcy_count(uint16_t code)
{
    int i;
    int k = 0;
    for (i = 0; i < n_out; ++i) {
        k += out[i].id == 0x081u && (uint16_t)(out[i].data[0] | out[i].data[1] << 8) == code;
    }
    return k;
}

static uint32_t process(uint64_t t)
{
    uint32_t next = UINT32_MAX;
    CHECK(lsvd_node_process(&node, t, &next) == LSVD_OK, "process");
    drain();
    return next;
}

static int rx(uint32_t id, uint8_t len, const uint8_t *data)
{
    lsvd_can_frame f;
    int rc;
    memset(&f, 0, sizeof f);
    f.id = id;
    f.len = len;
    if (data != NULL) {
        memcpy(f.data, data, len > 8 ? 8 : len);
    }
    rc = lsvd_node_receive(&node, &f, 0u, now);
    drain();
    return rc;
}

static void nmt(uint8_t cs)
{
    const uint8_t d[2] = {cs, 1u};
    (void)rx(0x000u, 2u, d);
}

/* An SDO request; the response's first byte (the command), or -1 when none came. */
static int sdo(uint8_t b0, uint16_t index, uint8_t sub, uint32_t payload)
{
    uint8_t d[8] = {b0, (uint8_t)index, (uint8_t)(index >> 8), sub, 0u, 0u, 0u, 0u};
    const lsvd_can_frame *r;
    set_le32(d + 4, payload);
    (void)rx(0x601u, 8u, d);
    r = sent(0x581u);
    return r != NULL ? r->data[0] : -1;
}

static uint32_t answer32(void)
{
    const lsvd_can_frame *r = sent(0x581u);
    return r == NULL ? 0u : le32(r->data + 4);
}

/* An expedited download: 0 when taken, the abort code, or 1 when no answer came (deferred). */
static uint32_t put(uint8_t b0, uint16_t index, uint8_t sub, uint32_t v)
{
    const int r = sdo(b0, index, sub, v);
    return r == 0x60 ? 0u : r == 0x80 ? answer32() : 1u;
}
static uint32_t put32(uint16_t index, uint8_t sub, uint32_t v)
{
    return put(0x23u, index, sub, v);
}
static uint32_t put16(uint16_t index, uint8_t sub, uint32_t v)
{
    return put(0x2Bu, index, sub, v);
}
static uint32_t put8(uint16_t index, uint8_t sub, uint32_t v)
{
    return put(0x2Fu, index, sub, v);
}
static uint32_t real_bits(float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    return u;
}
static uint32_t get(uint16_t index, uint8_t sub)
{
    return sdo(0x40u, index, sub, 0u) == 0x80 ? 0xDEADBEEFu : answer32();
}

static void start_node(void)
{
    lsvd_controller_config cfg;
    lsvd_controller_config_init(&cfg, "irb2000");
    cfg.source = LSVD_TARGET_STREAM;
    lsvd_controller_init(&ctrl, &cfg);
    now = 1000u;
    lsvd_node_init(&node, &ctrl, 1u, NULL, now);
    drain();
}

/* CRC-32 by a table (IEEE 802.3, reflected 0xEDB88320, zlib's crc32): the reference. */
static uint32_t reference_crc(const uint8_t *p, size_t n)
{
    uint32_t table[256];
    uint32_t crc = 0xFFFFFFFFu;
    uint32_t i;
    size_t k;
    for (i = 0u; i < 256u; ++i) {
        uint32_t c = i;
        int b;
        for (b = 0; b < 8; ++b) {
            c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        }
        table[i] = c;
    }
    for (k = 0u; k < n; ++k) {
        crc = table[(crc ^ p[k]) & 0xFFu] ^ (crc >> 8);
    }
    return crc ^ 0xFFFFFFFFu;
}

static void reseal(uint8_t *b)
{
    set_le32(b + LSVD_NODE_STORE_BYTES - 4u, reference_crc(b, LSVD_NODE_STORE_BYTES - 4u));
}

/* The place of (index, sub) among the stored values of a block, -1 when it is not stored. */
static long slot(uint16_t index, uint8_t sub)
{
    long k = 0;
    size_t i;
    for (i = 0u; i < lsvd_od_count(); ++i) {
        const lsvd_od_entry *e = lsvd_od_at(i);
        if (e->flags & LSVD_OD_STORED) {
            if (e->index == index && e->sub == sub) {
                return k;
            }
            ++k;
        }
    }
    return -1;
}

static uint8_t *value_at(uint8_t *b, uint16_t index, uint8_t sub)
{
    return b + LSVD_NODE_STORE_HEADER + 4u * (size_t)slot(index, sub);
}

/* "save" written, the block taken and written (result), the SDO answer's first byte. */
static int save(uint8_t *block, int result)
{
    const lsvd_can_frame *r;
    CHECK(put32(0x1010u, 1u, LSVD_STORE_SAVE) == 1u, "save: the answer waits");
    CHECK(lsvd_node_store_pending(&node) == LSVD_NODE_STORE, "a block to write");
    CHECK(lsvd_node_store_block(&node, block, LSVD_NODE_STORE_BYTES) == (int)LSVD_NODE_STORE_BYTES,
          "the block's length");
    CHECK(lsvd_node_store_done(&node, result) == LSVD_OK, "done");
    drain();
    r = sent(0x581u);
    return r != NULL ? r->data[0] : -1;
}

/* A node just started as the integration's (irb2000, stream) takes the block. */
static int power_on(const uint8_t *block, size_t len)
{
    int rc;
    start_node();
    rc = lsvd_node_restore_block(&node, block, len);
    drain();
    return rc;
}

/* Settings, communication objects, the block's format; the answer after the write. */
static void store_and_power_on(void)
{
    uint8_t b[LSVD_NODE_STORE_BYTES];
    uint8_t small[8];
    size_t i;
    unsigned count = 0u;
    for (i = 0u; i < lsvd_od_count(); ++i) {
        count += (lsvd_od_at(i)->flags & LSVD_OD_STORED) ? 1u : 0u;
    }
    CHECK(count == LSVD_NODE_STORED, "LSVD_NODE_STORED entries are stored");
    start_node();
    CHECK(get(0x1010u, 0u) == 1u && get(0x1010u, 1u) == 1u && get(0x1011u, 1u) == 1u,
          "0x1010 and 0x1011: stored on command");
    CHECK(lsvd_node_store_pending(&node) == LSVD_OK && lsvd_node_store_pending(NULL) < 0 &&
              lsvd_node_store_block(NULL, b, sizeof b) < 0 &&
              lsvd_node_store_block(&node, NULL, sizeof b) < 0 &&
              lsvd_node_store_block(&node, small, sizeof small) < 0 &&
              lsvd_node_store_done(&node, LSVD_OK) < 0 && lsvd_node_store_done(NULL, 0) < 0 &&
              lsvd_node_restore_block(NULL, b, sizeof b) < 0 &&
              lsvd_node_restore_block(&node, NULL, sizeof b) < 0,
          "nothing to write; NULL");
    CHECK(lsvd_node_store_block(&node, b, sizeof b) == (int)LSVD_NODE_STORE_BYTES &&
              memcmp(b, "LSVD", 4u) == 0 && le32(b + 8) == 0u,
          "nothing asked: the power-on set, the defaults' block");
    CHECK(put32(0x2100u, 3u, real_bits(10.0f)) == 0u && put16(0x1017u, 0u, 250u) == 0u &&
              put32(0x1016u, 1u, 0x007F03E8u) == 0u && put8(0x1029u, 1u, 2u) == 0u &&
              put32(0x1014u, 0u, 0x80000081u) == 0u && put8(0x1019u, 0u, 10u) == 0u &&
              put32(0x2101u, 1u, real_bits(1.5f)) == 0u,
          "settings and communication objects written");
    {
        const uint8_t save_bytes[4] = {'s', 'a', 'v', 'e'};
        uint32_t abort = 1u;
        CHECK(lsvd_node_od_write(&node, 0x1010u, 1u, save_bytes, 4u, &abort) == LSVD_OK &&
                  abort == 0u && lsvd_node_store_pending(&node) == LSVD_NODE_STORE &&
                  lsvd_node_store_done(&node, LSVD_OK) == LSVD_OK && (drain(), n_out == 0),
              "lsvd_node_od_write of save: taken, the block waits; no SDO answer to send");
    }
    CHECK(put32(0x1010u, 1u, 0x12345678u) == LSVD_SDO_ABORT_STORE &&
              put32(0x1011u, 1u, LSVD_STORE_SAVE) == LSVD_SDO_ABORT_STORE &&
              lsvd_node_store_pending(&node) == LSVD_OK,
          "a wrong signature: 0x08000020");
    CHECK(put32(0x1010u, 1u, LSVD_STORE_SAVE) == 1u && get(0x1000u, 0u) == 0xDEADBEEFu &&
              answer32() == LSVD_SDO_ABORT_STATE,
          "while the answer waits, another request: 0x08000022");
    CHECK(lsvd_node_store_block(&node, b, sizeof b) == (int)LSVD_NODE_STORE_BYTES &&
              lsvd_node_store_done(&node, LSVD_OK) == LSVD_OK,
          "written");
    drain();
    CHECK(sent(0x581u) && sent(0x581u)->data[0] == 0x60u && sent(0x581u)->data[1] == 0x10u &&
              sent(0x581u)->data[2] == 0x10u && sent(0x581u)->data[3] == 1u && node.stores == 2u &&
              lsvd_node_store_pending(&node) == LSVD_OK,
          "the answer comes with the write");
    CHECK(memcmp(b, "LSVD", 4u) == 0 && (b[4] | b[5] << 8) == (int)LSVD_NODE_STORE_VERSION &&
              (b[6] | b[7] << 8) == (int)LSVD_NODE_STORE_BYTES &&
              le32(b + 8) == LSVD_NODE_STORE_PARAMETERS && le32(b + 12) == LSVD_NODE_STORED &&
              le32(b + LSVD_NODE_STORE_BYTES - 4u) == reference_crc(b, LSVD_NODE_STORE_BYTES - 4u),
          "the header and the CRC-32");
    CHECK(le32(value_at(b, 0x2100u, 3u)) == real_bits(10.0f) &&
              le32(value_at(b, 0x1017u, 0u)) == 250u &&
              le32(value_at(b, 0x1016u, 1u)) == 0x007F03E8u &&
              le32(value_at(b, 0x1014u, 0u)) == 0x80000080u &&
              le32(value_at(b, 0x2302u, 1u)) == 0u && slot(0x1010u, 1u) < 0 &&
              slot(0x1400u, 1u) < 0,
          "the values: the COB-ID less the node id, no robot, no PDO mapping, no 0x1010");
    CHECK(power_on(b, sizeof b) == LSVD_OK && ctrl.config.gain == LSVD_R(10.0) &&
              node.nmt.heartbeat_ms == 250u && node.hb.entry[0] == 0x007F03E8u &&
              node.error_behaviour == 2u && node.emcy.cob_id == 0x80000081u &&
              node.sync.overflow == 10u && ctrl.config.robot.qdot_max[0] == LSVD_R(1.5) &&
              n_out == 0 && memcmp(node.stored, b, sizeof b) == 0,
          "a power-on takes the set: its power-on set");
    {
        lsvd_controller_config irb;
        lsvd_controller_config_init(&irb, "irb2000");
        CHECK(ctrl.config.eps == irb.eps && ctrl.config.target_jump_max == irb.target_jump_max,
              "the unchanged settings keep their exact values");
    }
    nmt(LSVD_NMT_START);
    CHECK(put32(0x1010u, 1u, LSVD_STORE_SAVE) == LSVD_SDO_ABORT_STATE &&
              put32(0x1011u, 1u, LSVD_STORE_LOAD) == LSVD_SDO_ABORT_STATE,
          "not while operational");
}

/* Reset node and reset communication restore the power-on set; "load" the defaults. */
static void resets_and_load(void)
{
    uint8_t b[LSVD_NODE_STORE_BYTES];
    uint8_t d[LSVD_NODE_STORE_BYTES];
    start_node();
    CHECK(put32(0x2100u, 3u, real_bits(8.0f)) == 0u && put16(0x1017u, 0u, 300u) == 0u &&
              save(b, LSVD_OK) == 0x60,
          "stored");
    CHECK(put32(0x2100u, 3u, real_bits(5.0f)) == 0u && put16(0x1017u, 0u, 50u) == 0u,
          "changed, not stored");
    nmt(LSVD_NMT_RESET_COMMUNICATION);
    (void)process(now + LSVD_NODE_RESET_US);
    CHECK(node.nmt.heartbeat_ms == 300u && ctrl.config.gain == LSVD_R(5.0),
          "reset communication: the stored communication objects");
    now += LSVD_NODE_RESET_US;
    nmt(LSVD_NMT_RESET_NODE);
    CHECK(ctrl.config.gain == LSVD_R(20.0), "reset node: the defaults at once");
    (void)process(now + LSVD_NODE_RESET_US);
    CHECK(ctrl.config.gain == LSVD_R(8.0) && node.nmt.heartbeat_ms == 300u &&
              emcy_detail(LSVD_EMCY_STORED_PARAMETERS_REFUSED) < 0,
          "and the stored settings at the boot");
    now += LSVD_NODE_RESET_US;
    CHECK(put32(0x1011u, 1u, LSVD_STORE_LOAD) == 1u &&
              lsvd_node_store_block(&node, d, sizeof d) == (int)LSVD_NODE_STORE_BYTES &&
              le32(d + 8) == 0u && ctrl.config.gain == LSVD_R(8.0),
          "load: the defaults' block; nothing changes yet");
    CHECK(lsvd_node_store_done(&node, LSVD_OK) == LSVD_OK, "written");
    drain();
    CHECK(sent(0x581u) && sent(0x581u)->data[0] == 0x60u && sent(0x581u)->data[2] == 0x10u &&
              sent(0x581u)->data[1] == 0x11u,
          "0x1011 confirmed");
    nmt(LSVD_NMT_RESET_NODE);
    (void)process(now + LSVD_NODE_RESET_US);
    CHECK(ctrl.config.gain == LSVD_R(20.0) && node.nmt.heartbeat_ms == 100u,
          "after reset node: the defaults");
    CHECK(power_on(d, sizeof d) == LSVD_OK && ctrl.config.gain == LSVD_R(20.0) && n_out == 0,
          "a power-on with the defaults' block: the defaults, no EMCY");
    /* a write that fails: the power-on set stays */
    CHECK(put32(0x2100u, 3u, real_bits(9.0f)) == 0u && save(b, -1) == 0x80 &&
              answer32() == LSVD_SDO_ABORT_HARDWARE && node.store_failures == 1u &&
              le32(node.stored + 8) == 0u,
          "a block not written: 0x06060000, the power-on set unchanged");
}

/* The deferred answer's other ends: a segmented download, the client's abort, the timeout. */
static void deferred_answers(void)
{
    uint8_t b[LSVD_NODE_STORE_BYTES];
    const uint8_t seg[8] = {0x07u, 's', 'a', 'v', 'e', 0u, 0u, 0u}; /* last, 3 bytes unused */
    start_node();
    CHECK(sdo(0x21u, 0x1010u, 1u, 4u) == 0x60, "a segmented download of 0x1010:1 begins");
    (void)rx(0x601u, 8u, seg);
    CHECK(sent(0x581u) == NULL && lsvd_node_store_pending(&node) == LSVD_NODE_STORE,
          "its last segment waits");
    (void)lsvd_node_store_block(&node, b, sizeof b);
    (void)lsvd_node_store_done(&node, LSVD_OK);
    drain();
    CHECK(sent(0x581u) && sent(0x581u)->data[0] == 0x20u && sent(0x581u)->data[1] == 0u,
          "answered as a segment");
    CHECK(put32(0x1010u, 1u, LSVD_STORE_SAVE) == 1u && sdo(0x80u, 0x1010u, 1u, 0u) == -1,
          "the client aborts");
    CHECK(lsvd_node_store_done(&node, LSVD_OK) == LSVD_OK && (drain(), sent(0x581u) == NULL),
          "the store goes on, no answer");
    CHECK(put32(0x1010u, 1u, LSVD_STORE_SAVE) == 1u, "waits again");
    (void)process(now + LSVD_SDO_TIMEOUT_US);
    CHECK(sent(0x581u) == NULL, "not yet");
    (void)process(now + LSVD_SDO_TIMEOUT_US + 1u);
    CHECK(sent(0x581u) && answer32() == LSVD_SDO_ABORT_TIMEOUT, "0x05040000 once it is late");
    CHECK(lsvd_node_store_done(&node, LSVD_OK) == LSVD_OK && (drain(), sent(0x581u) == NULL),
          "a late write answers nothing");
}

/* A block refused at power-on: the defaults, EMCY 0x5530 with the reason. */
static void refused(uint8_t *b, size_t len, unsigned why, const char *what)
{
    const uint32_t before = 1u;
    CHECK(power_on(b, len) == LSVD_ERR_STORED && emcy_detail(0x5530u) == (long)why &&
              node.stored_refused == before && get(0x2200u, 15u) == 1u &&
              ctrl.config.gain == LSVD_R(20.0) && node.nmt.heartbeat_ms == 100u &&
              node.hb.entry[0] == 0u && le32(node.stored + 8) == 0u && !node.robot_downloaded,
          "%s: refused (0x%X), the defaults", what, why);
}

/* A valid block of the parameters: gain 10, heartbeat 250, a consumer of node 127. */
static void good_block(uint8_t *b)
{
    start_node();
    (void)put32(0x2100u, 3u, real_bits(10.0f));
    (void)put16(0x1017u, 0u, 250u);
    (void)put32(0x1016u, 1u, 0x007F03E8u);
    (void)save(b, LSVD_OK);
}

static void set_value(uint8_t *b, uint16_t index, uint8_t sub, uint32_t v)
{
    set_le32(value_at(b, index, sub), v);
    reseal(b);
}

static void refused_blocks(void)
{
    uint8_t b[LSVD_NODE_STORE_BYTES];
    uint8_t g[LSVD_NODE_STORE_BYTES];
    good_block(g);
    CHECK(power_on(g, sizeof g) == LSVD_OK, "the good block");
    refused(g, sizeof g - 1u, LSVD_NODE_STORE_BAD_SIZE, "one byte short");
    memcpy(b, g, sizeof b);
    b[0] = 'X';
    refused(b, sizeof b, LSVD_NODE_STORE_BAD_SIZE, "no magic");
    memcpy(b, g, sizeof b);
    b[LSVD_NODE_STORE_HEADER + 40u] ^= 0x10u;
    refused(b, sizeof b, LSVD_NODE_STORE_BAD_CHECKSUM, "a bit flipped");
    {
        static const size_t at[] = {4u, 6u, 12u, 16u};
        size_t k;
        for (k = 0u; k < 4u; ++k) {
            memcpy(b, g, sizeof b);
            b[at[k]] ^= 1u;
            reseal(b);
            refused(b, sizeof b, LSVD_NODE_STORE_BAD_LAYOUT, "version, size, count, layout");
        }
    }
    memcpy(b, g, sizeof b);
    set_le32(b + 8, 4u);
    reseal(b);
    refused(b, sizeof b, LSVD_NODE_STORE_BAD_LAYOUT, "an unknown flag");
    set_le32(b + 8, LSVD_NODE_STORE_ROBOT);
    reseal(b);
    refused(b, sizeof b, LSVD_NODE_STORE_BAD_LAYOUT, "a robot without parameters");
    memcpy(b, g, sizeof b);
    set_value(b, 0x1016u, 2u, 0x007F0100u);
    refused(b, sizeof b, 0x1016u, "two entries of one producer");
    memcpy(b, g, sizeof b);
    set_value(b, 0x1029u, 1u, 3u);
    refused(b, sizeof b, 0x1029u, "an error behaviour above 2");
    memcpy(b, g, sizeof b);
    set_value(b, 0x2100u, 3u, 0x7FC00000u);
    refused(b, sizeof b, 0x2100u, "a gain not finite");
    memcpy(b, g, sizeof b);
    set_value(b, 0x2103u, 2u, 0x7F800000u);
    refused(b, sizeof b, 0x2103u, "a jerk limit not finite");
    memcpy(b, g, sizeof b);
    set_value(b, 0x2101u, 1u, real_bits(50.0f));
    refused(b, sizeof b, 0x2100u, "a joint speed looser than the robot's: the settings");
    memcpy(b, g, sizeof b);
    set_value(b, 0x2100u, 13u, real_bits(40.0f));
    refused(b, sizeof b, 0x2100u, "the servo's lower threshold above its hard stop");
}

/* Stage the robot in use with joint 1's speed limit `speed` and commit it: the abort code. */
static uint32_t commit_slower(float speed)
{
    const uint8_t load[4] = {'l', 'o', 'a', 'd'};
    uint32_t abort = 0u;
    CHECK(put32(0x230Au, 1u, real_bits(speed)) == 0u, "staged");
    (void)lsvd_node_od_write(&node, 0x2300u, 1u, load, 4u, &abort);
    return abort;
}

/* A committed robot is stored with the parameters and taken at power-on; what of it the checks
 * refuse leaves the integration's robot. */
static void stored_robot(void)
{
    uint8_t b[LSVD_NODE_STORE_BYTES];
    uint8_t r[LSVD_NODE_STORE_BYTES];
    start_node();
    CHECK(commit_slower(1.25f) == 0u && node.robot_downloaded && save(b, LSVD_OK) == 0x60 &&
              le32(b + 8) == (LSVD_NODE_STORE_PARAMETERS | LSVD_NODE_STORE_ROBOT) &&
              le32(value_at(b, 0x230Au, 1u)) == real_bits(1.25f),
          "a committed robot is in the block");
    CHECK(power_on(b, sizeof b) == LSVD_OK && node.robot_downloaded &&
              node.defaults.robot.qdot_max[0] == LSVD_R(1.25) &&
              ctrl.config.robot.qdot_max[0] == LSVD_R(1.25) &&
              node.geometry.state == LSVD_NODE_GEOMETRY_IN_USE,
          "a power-on takes it as the robot in use, the envelope");
    CHECK(put32(0x2101u, 1u, real_bits(1.5f)) == LSVD_SDO_ABORT_HIGH,
          "its limits are the envelope of the settings");
    memcpy(r, b, sizeof r);
    set_value(r, 0x2302u, 4u, 0x7FC00000u);
    refused(r, sizeof r, 0x2302u, "an axis not finite");
    memcpy(r, b, sizeof r);
    set_value(r, 0x2304u, 1u, real_bits(2.0f));
    refused(r, sizeof r, 0x2300u, "a tool rotation that is not one");
    memcpy(r, b, sizeof r);
    set_value(r, 0x230Au, 2u, real_bits(500.0f));
    refused(r, sizeof r, 0x2300u, "a speed limit above the controller's range");
    memcpy(r, b, sizeof r);
    set_value(r, 0x2101u, 1u, real_bits(1.5f));
    refused(r, sizeof r, 0x2100u, "a setting looser than the stored robot's limit");
    /* reset node keeps the robot in use; stored settings it refuses: the defaults */
    CHECK(power_on(b, sizeof b) == LSVD_OK && put32(0x2101u, 1u, real_bits(1.0f)) == 0u &&
              save(b, LSVD_OK) == 0x60 && commit_slower(0.5f) == 0u,
          "a joint speed of 1 stored, then a robot of 0.5 committed");
    nmt(LSVD_NMT_RESET_NODE);
    (void)process(now + LSVD_NODE_RESET_US);
    CHECK(emcy_detail(0x5530u) == 0x2100 && node.stored_refused == 1u &&
              ctrl.config.robot.qdot_max[0] == LSVD_R(0.5) &&
              node.defaults.robot.qdot_max[0] == LSVD_R(0.5),
          "reset node: the stored settings refused, the committed robot's limits");
    now += LSVD_NODE_RESET_US;
    /* communication objects of the power-on set that the checks refuse at a boot */
    set_le32(node.stored + LSVD_NODE_STORE_HEADER + 4u * (size_t)slot(0x1016u, 2u), 0x007F0100u);
    set_le32(node.stored + LSVD_NODE_STORE_HEADER + 4u * (size_t)slot(0x1016u, 1u), 0x007F0100u);
    nmt(LSVD_NMT_RESET_COMMUNICATION);
    (void)process(now + LSVD_NODE_RESET_US);
    CHECK(emcy_detail(0x5530u) == 0x1016 && node.hb.entry[0] == 0u && node.hb.entry[1] == 0u &&
              node.stored_refused == 2u,
          "reset communication: refused, the defaults");
}

/* The consumer heartbeat's entries and its watch. */
static void consumer_entries(void)
{
    start_node();
    CHECK(get(0x1016u, 0u) == LSVD_HB_CONSUMERS && get(0x1016u, 1u) == 0u &&
              get(0x1029u, 0u) == 1u && get(0x1029u, 1u) == 0u,
          "0x1016 of 4 entries, 0x1029 pre-operational");
    CHECK(put32(0x1016u, 1u, 0x000103E8u) == LSVD_SDO_ABORT_INCOMPATIBLE,
          "its own node id: 0x06040043");
    CHECK(put32(0x1016u, 1u, 0x007F0064u) == 0u &&
              put32(0x1016u, 2u, 0x007F00C8u) == LSVD_SDO_ABORT_INCOMPATIBLE &&
              put32(0x1016u, 1u, 0x007F00C8u) == 0u && get(0x1016u, 1u) == 0x007F00C8u,
          "one entry per producer; the entry itself rewritten");
    CHECK(put32(0x1016u, 2u, 0x00800064u) == LSVD_SDO_ABORT_HIGH &&
              put32(0x1016u, 2u, 0x00000064u) == 0u && put32(0x1016u, 3u, 0x007E0000u) == 0u &&
              put32(0x1016u, 4u, 0x007F0000u) == 0u && node.hb.state[1] == LSVD_HB_UNUSED &&
              node.hb.state[2] == LSVD_HB_UNUSED,
          "node id 128 too high; node id 0 or time 0: unused (and no conflict)");
    CHECK(put8(0x1029u, 1u, 3u) == LSVD_SDO_ABORT_HIGH && put8(0x1029u, 1u, 1u) == 0u,
          "0x1029:1 is 0..2");
    nmt(LSVD_NMT_START);
    CHECK(put32(0x1016u, 3u, 0x007E0064u) == 0u && put8(0x1029u, 1u, 0u) == 0u,
          "both written while operational too");
}

static void heartbeat(uint8_t producer, uint8_t state)
{
    (void)rx(0x700u + producer, 1u, &state);
}

/* A producer watched: from its first heartbeat, lost once its time runs out, then again. */
static void consumer_watch(void)
{
    const uint8_t two[2] = {5u, 5u};
    start_node();
    CHECK(put32(0x1016u, 1u, 0x007F0064u) == 0u && put32(0x1016u, 2u, 0x007D0064u) == 0u &&
              put16(0x1017u, 0u, 0u) == 0u,
          "node 127 and 125, 100 ms; no heartbeat of its own, whose time would come first");
    (void)process(now + 10000000u);
    CHECK(emcy_detail(0x8130u) < 0 && node.hb.events == 0u, "no event before the first");
    now += 10000000u;
    heartbeat(0x7Fu, 0u); /* a boot-up counts */
    CHECK(node.hb.state[0] == LSVD_HB_ACTIVE && node.hb.state[1] == LSVD_HB_WAITING,
          "watched from its first heartbeat");
    CHECK(process(now) == 100001u, "due when 100 ms have passed without one");
    (void)process(now + 100000u);
    CHECK(emcy_detail(0x8130u) < 0, "not at 100 ms");
    (void)process(now + 100001u);
    CHECK(emcy_detail(0x8130u) == 0x7F && out[0].data[3] == 0u && node.hb.events == 1u &&
              node.nmt.state == LSVD_NMT_STATE_PRE_OPERATIONAL && get(0x2200u, 16u) == 1u,
          "lost: EMCY 0x8130 (fault 0, its node id); pre-operational stays");
    (void)process(now + 300000u);
    CHECK(emcy_detail(0x8130u) < 0, "reported once");
    now += 300000u;
    (void)rx(0x77Fu, 2u, two);
    CHECK(node.rejected[LSVD_REJECT_WRONG_LENGTH] == 1u && node.hb.state[0] == LSVD_HB_LOST,
          "a watched producer's frame of 2 bytes: a wrong length");
    (void)rx(0x77Eu, 1u, two);
    CHECK(node.rejected[LSVD_REJECT_UNKNOWN_IDENTIFIER] == 1u, "a producer not watched");
    heartbeat(0x7Fu, 5u);
    heartbeat(0x7Du, 5u);
    CHECK(node.hb.state[0] == LSVD_HB_ACTIVE && node.hb.state[1] == LSVD_HB_ACTIVE,
          "its heartbeat again: watched again");
    nmt(LSVD_NMT_STOP);
    (void)process(now + 500000u);
    CHECK(emcy_detail(0x8130u) < 0 && node.hb.state[0] == LSVD_HB_WAITING,
          "stopped: not watched; waiting for a first heartbeat again");
    now += 500000u;
    nmt(LSVD_NMT_PRE_OPERATIONAL);
    heartbeat(0x7Fu, 5u);
    heartbeat(0x7Du, 5u);
    (void)process(now + 100001u);
    CHECK(emcy_count(0x8130u) == 2 && node.hb.events == 3u, "both lost in one call");
}

/* The error behaviour with the motion: a target stream stopped as on its timeout. */
static void error_behaviour(uint8_t behaviour, uint8_t state_after)
{
    real_t q[6] = {LSVD_R(0.0), LSVD_R(2.0944), LSVD_R(-1.0472),
                   LSVD_R(0.0), LSVD_R(0.3),    LSVD_R(0.0)};
    const real_t force[6] = {LSVD_R(0.0)};
    real_t next[6];
    lsvd_target t;
    int code;
    start_node();
    CHECK(put32(0x1016u, 1u, 0x007F0064u) == 0u && put8(0x1029u, 1u, behaviour) == 0u, "set");
    nmt(LSVD_NMT_START);
    heartbeat(0x7Fu, 5u);
    lsvd_node_cycle_begin(&node, 1u);
    (void)lsvd_controller_step(&ctrl, q, next, force);
    memset(&t, 0, sizeof t);
    memcpy(t.position, ctrl.status.position, sizeof t.position);
    t.position[1] += LSVD_R(0.02);
    memcpy(t.rotation, ctrl.tool_rotation, sizeof t.rotation);
    CHECK(lsvd_controller_set_target(&ctrl, &t) == LSVD_CTRL_OK, "a target 2 cm away");
    memcpy(q, next, sizeof q);
    code = lsvd_controller_step(&ctrl, q, next, force);
    CHECK(code == LSVD_CTRL_OK && !lsvd_controller_at_rest(&ctrl), "moving");
    node.have_counter = true;
    (void)process(now + 100001u);
    CHECK(emcy_detail(0x8130u) == 0x7F && node.nmt.state == state_after && !node.have_counter,
          "behaviour %u: EMCY 0x8130, NMT state %u", behaviour, state_after);
    memcpy(q, next, sizeof q);
    code = lsvd_controller_step(&ctrl, q, next, force);
    CHECK(code == LSVD_CTRL_ERR_TARGET_TIMEOUT, "the motion stops as on a target timeout");
}

/* A SYNC of another length than 0 or 1: EMCY 0x8240 once, until a right one. */
static void sync_length(void)
{
    const uint8_t d8[8] = {0};
    start_node();
    CHECK(rx(0x080u, 2u, d8) == LSVD_OK && emcy_detail(0x8240u) == 2, "DLC 2: EMCY 0x8240");
    CHECK(rx(0x080u, 8u, d8) == LSVD_OK && emcy_detail(0x8240u) < 0 &&
              node.rejected[LSVD_REJECT_WRONG_LENGTH] == 2u,
          "DLC 8 right after: counted, not reported again");
    CHECK(rx(0x080u, 0u, NULL) == LSVD_NODE_SYNC, "a right one");
    CHECK(rx(0x080u, 8u, d8) == LSVD_OK && emcy_detail(0x8240u) == 8, "DLC 8: reported");
}

void test_store(void)
{
    store_and_power_on();
    resets_and_load();
    deferred_answers();
    refused_blocks();
    stored_robot();
    consumer_entries();
    consumer_watch();
    error_behaviour(LSVD_ERROR_BEHAVIOUR_PRE_OPERATIONAL, LSVD_NMT_STATE_PRE_OPERATIONAL);
    error_behaviour(LSVD_ERROR_BEHAVIOUR_NO_CHANGE, LSVD_NMT_STATE_OPERATIONAL);
    error_behaviour(LSVD_ERROR_BEHAVIOUR_STOPPED, LSVD_NMT_STATE_STOPPED);
    sync_length();
}
