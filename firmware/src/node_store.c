/* node_store.c: the node's stored parameters (0x1010, 0x1011): the block it hands the integration
 * to write to its non-volatile memory, and the checks and the restore of a block the integration
 * read, at power-on and at the resets. See lsvd/node.h (store and restore). */
#include <string.h>

#include "lsvd/node.h"
#include "node_od.h"
#include "od_fields.h"

#define CRC32_REFLECTED 0xEDB88320u /* IEEE 802.3, as zlib's crc32 */
#define SETTINGS_INDEX  0x2100u     /* the detail of settings refused as a whole */
#define COMMIT_INDEX    0x2300u     /* the detail of a stored robot refused as a whole */

static const uint8_t magic[4] = {'L', 'S', 'V', 'D'};

static uint32_t crc32_of(const uint8_t *p, size_t n, uint32_t crc)
{
    size_t i;
    unsigned b;
    for (i = 0u; i < n; ++i) {
        crc ^= p[i];
        for (b = 0u; b < 8u; ++b) {
            crc = (crc >> 1) ^ (CRC32_REFLECTED & (0u - (crc & 1u)));
        }
    }
    return crc;
}

static uint32_t crc32(const uint8_t *p, size_t n)
{
    return ~crc32_of(p, n, 0xFFFFFFFFu);
}

static void put16(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}

static void put32(uint8_t *p, uint32_t v)
{
    put16(p, v);
    put16(p + 2, v >> 16);
}

static uint32_t get16(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8;
}

static uint32_t get32(const uint8_t *p)
{
    return get16(p) | get16(p + 2) << 16;
}

static bool stored(const lsvd_od_entry *e)
{
    return (e->flags & LSVD_OD_STORED) != 0u;
}
/* The parts of the stored entries: the communication objects (below 0x2000), the settings
 * (0x2100-0x2103) and the robot download's (0x2301-0x230C). */
static bool robot_entry(const lsvd_od_entry *e)
{
    return e->field >= F_GEOM_COMMIT;
}
static bool setting_entry(const lsvd_od_entry *e)
{
    return e->index >= 0x2000u && e->field < F_GEOM_COMMIT;
}
static bool communication_entry(const lsvd_od_entry *e)
{
    return e->index < 0x2000u;
}

/* The layout: the CRC-32 of each stored entry's index, sub and type, in the table's order; a
 * firmware that stores other entries, or stores them otherwise, has another. */
static uint32_t layout(void)
{
    uint32_t crc = 0xFFFFFFFFu;
    size_t i;
    for (i = 0u; i < lsvd_od_count(); ++i) {
        const lsvd_od_entry *e = lsvd_od_at(i);
        if (stored(e)) {
            uint8_t id[5];
            put16(id, e->index);
            id[2] = e->sub;
            put16(id + 3, e->type);
            crc = crc32_of(id, sizeof id, crc);
        }
    }
    return ~crc;
}

/* The header of a block with `flags`, its values zero, and its checksum. */
static void begin(uint8_t *b, uint32_t flags)
{
    memset(b, 0, LSVD_NODE_STORE_BYTES);
    memcpy(b, magic, sizeof magic);
    put16(b + 4, LSVD_NODE_STORE_VERSION);
    put16(b + 6, LSVD_NODE_STORE_BYTES);
    put32(b + 8, flags);
    put32(b + 12, LSVD_NODE_STORED);
    put32(b + 16, layout());
}

static void seal(uint8_t *b)
{
    put32(b + LSVD_NODE_STORE_BYTES - 4u, crc32(b, LSVD_NODE_STORE_BYTES - 4u));
}

/* The block of the defaults ("load"): no values. */
static void defaults_block(uint8_t *b)
{
    begin(b, 0u);
    seal(b);
}

/* The block of the stored parameters as they are: the communication objects and the settings
 * as an SDO read gives them (a COB-ID less the node id, which the node adds back), and a robot
 * download in use as the set that describes it. */
static void current_block(lsvd_node *n, uint8_t *b)
{
    const lsvd_od od = lsvd_node_od(n);
    lsvd_node_geometry in_use;
    uint32_t k = 0u;
    size_t i;
    begin(b, LSVD_NODE_STORE_PARAMETERS | (n->robot_downloaded ? LSVD_NODE_STORE_ROBOT : 0u));
    lsvd_node_geometry_stage(&in_use, &n->defaults.robot);
    for (i = 0u; i < lsvd_od_count(); ++i) {
        const lsvd_od_entry *e = lsvd_od_at(i);
        uint32_t v;
        if (!stored(e)) {
            continue;
        }
        if (robot_entry(e)) {
            v = n->robot_downloaded ? lsvd_node_geometry_raw(&in_use, e) : 0u;
        } else {
            v = od.value(od.ctx, e) - ((e->flags & LSVD_OD_NODE_ID) ? n->node_id : 0u);
        }
        put32(b + LSVD_NODE_STORE_HEADER + 4u * k++, v);
    }
    seal(b);
}

/* Why a block cannot be ours (LSVD_NODE_STORE_BAD_*), or 0. */
static uint32_t check(const uint8_t *b, size_t len)
{
    const uint32_t flags = len == LSVD_NODE_STORE_BYTES ? get32(b + 8) : 0u;
    if (len != LSVD_NODE_STORE_BYTES || memcmp(b, magic, sizeof magic) != 0) {
        return LSVD_NODE_STORE_BAD_SIZE;
    }
    if (get32(b + LSVD_NODE_STORE_BYTES - 4u) != crc32(b, LSVD_NODE_STORE_BYTES - 4u)) {
        return LSVD_NODE_STORE_BAD_CHECKSUM;
    }
    if (get16(b + 4) != LSVD_NODE_STORE_VERSION || get16(b + 6) != LSVD_NODE_STORE_BYTES ||
        get32(b + 12) != LSVD_NODE_STORED || get32(b + 16) != layout() ||
        (flags & ~(LSVD_NODE_STORE_PARAMETERS | LSVD_NODE_STORE_ROBOT)) != 0u ||
        flags == LSVD_NODE_STORE_ROBOT) {
        return LSVD_NODE_STORE_BAD_LAYOUT;
    }
    return 0u;
}

/* The values of the entries `part` selects, from block b, each written through the dictionary as
 * an SDO write of it is (its range, its service's checks). Returns 0, or the index of the object
 * whose value was refused. */
static uint32_t write_values(lsvd_node *n, const uint8_t *b, bool (*part)(const lsvd_od_entry *))
{
    const lsvd_od od = lsvd_node_od(n);
    uint32_t k = 0u;
    size_t i;
    for (i = 0u; i < lsvd_od_count(); ++i) {
        const lsvd_od_entry *e = lsvd_od_at(i);
        if (stored(e)) {
            const uint32_t v = get32(b + LSVD_NODE_STORE_HEADER + 4u * k++) +
                               ((e->flags & LSVD_OD_NODE_ID) ? n->node_id : 0u);
            uint8_t d[4];
            put32(d, v);
            if (part(e) && lsvd_od_write(&od, e->index, e->sub, d, lsvd_od_type_size(e->type))) {
                return e->index;
            }
        }
    }
    return 0u;
}

/* The settings of block b over the configuration *envelope, gathered and then checked as one
 * configuration within that envelope (lsvd_controller_config_check), as the controller takes
 * it. Returns 0, or the index of the object refused (0x2100 for the settings as a whole). */
static uint32_t apply_settings(lsvd_node *n, const uint8_t *b,
                               const lsvd_controller_config *envelope)
{
    lsvd_controller_config cfg = *envelope;
    uint32_t refused;
    int rc;
    n->restoring = &cfg;
    refused = write_values(n, b, setting_entry);
    n->restoring = NULL;
    if (refused != 0u) {
        return refused;
    }
    rc = lsvd_controller_config_check(&cfg, envelope, NULL);
    if (rc == LSVD_OK) {
        rc = lsvd_controller_init(n->ctrl, &cfg); /* it checks what the envelope's check did */
    }
    return rc == LSVD_OK ? 0u : SETTINGS_INDEX;
}

/* A stored robot download: its values staged as SDO writes stage them, the set built as a commit
 * builds it (lsvd_node_geometry_robot, lsvd_controller_config_check's ranges on its limits), the
 * settings over the configuration with it; only then is it the robot in use, the envelope. */
static uint32_t apply_robot(lsvd_node *n, const uint8_t *b)
{
    lsvd_controller_config envelope = n->defaults;
    uint32_t abort = 0u;
    uint32_t refused = write_values(n, b, robot_entry);
    if (refused != 0u) {
        return refused;
    }
    if (lsvd_node_geometry_robot(&n->geometry, &envelope.robot, &abort) != LSVD_OK ||
        lsvd_controller_config_check(&envelope, NULL, NULL) != LSVD_OK) {
        return COMMIT_INDEX;
    }
    refused = apply_settings(n, b, &envelope);
    if (refused == 0u) {
        n->defaults.robot = envelope.robot;
        n->robot_downloaded = true;
        n->geometry.state = LSVD_NODE_GEOMETRY_IN_USE;
    }
    return refused;
}

/* The defaults of a part: the controller's power-on configuration with the robot in use and the
 * staged set describing it; the communication objects' values of power-on. */
static void factory_settings(lsvd_node *n)
{
    (void)lsvd_controller_init(n->ctrl, &n->defaults); /* the configuration lsvd_node_init took */
    lsvd_node_geometry_stage(&n->geometry, &n->defaults.robot);
}

void lsvd_node_reset_communication(lsvd_node *n)
{
    lsvd_rpdo_reset(&n->rpdo);
    lsvd_tpdo_reset(&n->tpdo);
    lsvd_emcy_reset_communication(&n->emcy);
    lsvd_sync_reset(&n->sync);
    lsvd_hb_consumer_reset(&n->hb);
    n->error_behaviour = LSVD_ERROR_BEHAVIOUR_PRE_OPERATIONAL;
    n->nmt.heartbeat_ms = n->identity.heartbeat_ms;
    n->nmt.next_heartbeat_us = n->now_us + 1000u * (uint64_t)n->nmt.heartbeat_ms;
}

/* A block refused: the EMCY that says why, counted. */
static void refuse(lsvd_node *n, uint32_t why)
{
    n->stored_refused += 1u;
    lsvd_emcy_send(&n->emcy, LSVD_EMCY_STORED_PARAMETERS_REFUSED, 0, n->cycle, (uint16_t)why,
                   &n->out);
}

int lsvd_node_restore_block(lsvd_node *n, const uint8_t *b, size_t len)
{
    uint32_t why;
    if (n == NULL || b == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    why = check(b, len);
    if (why == 0u && (get32(b + 8) & LSVD_NODE_STORE_PARAMETERS) != 0u) {
        lsvd_node_reset_communication(n);
        factory_settings(n);
        why = write_values(n, b, communication_entry);
        if (why == 0u) {
            why = (get32(b + 8) & LSVD_NODE_STORE_ROBOT) != 0u ? apply_robot(n, b)
                                                               : apply_settings(n, b, &n->defaults);
        }
        if (why != 0u) {
            lsvd_node_reset_communication(n);
            factory_settings(n);
        }
    }
    if (why != 0u) {
        refuse(n, why);
        return LSVD_ERR_STORED;
    }
    memcpy(n->stored, b, LSVD_NODE_STORE_BYTES);
    return LSVD_OK;
}

void lsvd_node_apply_stored(lsvd_node *n, int part)
{
    uint32_t why;
    if ((get32(n->stored + 8) & LSVD_NODE_STORE_PARAMETERS) == 0u) {
        return; /* the defaults' block: nothing over the defaults */
    }
    if (part == LSVD_NODE_APPLY_SETTINGS) {
        why = apply_settings(n, n->stored, &n->defaults);
        if (why != 0u) {
            factory_settings(n);
        }
    } else {
        why = write_values(n, n->stored, communication_entry);
        if (why != 0u) {
            lsvd_node_reset_communication(n);
        }
    }
    if (why != 0u) {
        refuse(n, why);
    }
}

uint32_t lsvd_node_store_request(lsvd_node *n, uint32_t signature, uint32_t raw)
{
    if (raw != signature) {
        return LSVD_SDO_ABORT_STORE; /* CiA 301: a wrong signature is not stored */
    }
    n->store_request = signature;
    return LSVD_OD_DEFERRED;
}

int lsvd_node_store_pending(const lsvd_node *n)
{
    if (n == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    return n->store_request != 0u ? LSVD_NODE_STORE : LSVD_OK;
}

int lsvd_node_store_block(lsvd_node *n, uint8_t *buf, size_t cap)
{
    if (n == NULL || buf == NULL || cap < LSVD_NODE_STORE_BYTES) {
        return LSVD_ERR_ARGUMENT;
    }
    if (n->store_request == LSVD_STORE_SAVE) {
        current_block(n, buf);
    } else if (n->store_request == LSVD_STORE_LOAD) {
        defaults_block(buf);
    } else {
        memcpy(buf, n->stored, LSVD_NODE_STORE_BYTES);
    }
    return (int)LSVD_NODE_STORE_BYTES;
}

int lsvd_node_store_done(lsvd_node *n, int result)
{
    if (n == NULL || n->store_request == 0u) {
        return LSVD_ERR_ARGUMENT;
    }
    if (result == LSVD_OK) {
        /* what was written is the power-on set now */
        if (n->store_request == LSVD_STORE_SAVE) {
            current_block(n, n->stored);
        } else {
            defaults_block(n->stored);
        }
        n->stores += 1u;
        lsvd_sdo_server_complete(&n->sdo, 0u, &n->sdo_out);
    } else {
        n->store_failures += 1u;
        lsvd_sdo_server_complete(&n->sdo, LSVD_SDO_ABORT_HARDWARE, &n->sdo_out);
    }
    n->store_request = 0u;
    return LSVD_OK;
}

void lsvd_node_store_init(lsvd_node *n)
{
    defaults_block(n->stored);
}
