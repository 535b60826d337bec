/* node_od.c: where each entry of the object dictionary (od.c) lives: in the node's services, its
 * identity and counters, the controller it drives and the robot download's staged set
 * (node_robot.c); and the node's checked access to it. See lsvd/node.h and lsvd/od.h. */
#include <string.h>

#include "lsvd/node.h"
#include "node_od.h"
#include "od_fields.h"

/* The REAL32 settings of 0x2400 (force.h: the sensor and its guard) and 0x2402 (the hybrid
 * law), by subindex. */
static real_t *force_setting(lsvd_controller_config *cfg, unsigned field, uint8_t sub)
{
    lsvd_force_config *f = &cfg->force;
    lsvd_hybrid_config *h = &cfg->hybrid;
    real_t *const force[11] = {&f->tool_mass,         &f->tool_com[0], &f->tool_com[1],
                               &f->tool_com[2],       &f->filter_hz,   &f->force_max,
                               &f->torque_max,        &f->rate_max,    &f->saturation_force,
                               &f->saturation_torque, &f->step_max};
    real_t *const hybrid[8] = {&h->setpoint[0],   &h->setpoint[1],   &h->setpoint[2],
                               &h->gain,          &h->stiffness_max, &h->approach_speed,
                               &h->contact_force, &h->release_force};
    return field == F_FORCE ? force[sub - 1u] : hybrid[sub - 3u];
}

static real_t *setting(lsvd_controller_config *cfg, unsigned field, uint8_t sub)
{
    switch (field) {
    case F_FORCE:
    case F_HYBRID:
        return force_setting(cfg, field, sub);
    case F_EPS:
        return &cfg->eps;
    case F_GAIN:
        return &cfg->gain;
    case F_JUMP:
        return &cfg->target_jump_max;
    case F_TURN:
        return &cfg->target_turn_max;
    case F_STEP:
        return &cfg->step_max;
    case F_TOOL_SPEED:
        return &cfg->tool_speed_max;
    case F_TOOL_ANGULAR_SPEED:
        return &cfg->tool_angular_speed_max;
    case F_TOOL_ACCEL:
        return &cfg->tool_accel_max;
    case F_TOOL_ANGULAR_ACCEL:
        return &cfg->tool_angular_accel_max;
    case F_WDLS_LAMBDA:
        return &cfg->wdls_lambda;
    case F_SERVO_LOWER:
        return &cfg->servo_lower;
    case F_SERVO_HARD_STOP:
        return &cfg->servo_hard_stop;
    case F_SERVO_LEAVING:
        return &cfg->servo_leaving;
    case F_WDLS_EPS:
        return &cfg->wdls_eps;
    case F_SVF_EPS:
        return &cfg->svf_eps;
    case F_SVF_LAMBDA_MAX:
        return &cfg->svf_lambda_max;
    case F_KP:
        return &cfg->kp;
    case F_KD:
        return &cfg->kd;
    case F_JOINT_SPEED:
        return &cfg->robot.qdot_max[sub - 1u];
    case F_JOINT_ACCEL:
        return &cfg->robot.qddot_max[sub - 1u];
    case F_JOINT_JERK:
        return &cfg->robot.qdddot_max[sub - 1u];
    default:
        return NULL;
    }
}

static const char *text_of(void *ctx, const lsvd_od_entry *e)
{
    const lsvd_node *n = (const lsvd_node *)ctx;
    const char *s = e->field == F_DEVICE_NAME ? n->identity.device_name
                    : e->field == F_HARDWARE  ? n->identity.hardware_version
                                              : n->identity.software_version;
    return s != NULL ? s : "";
}

/* Whether a PDO parameter's entry is an RPDO's (0x1400-0x17FF), and which PDO (0-based). */
static bool pdo_rx(const lsvd_od_entry *e)
{
    return e->index < 0x1800u;
}
static unsigned pdo_number(const lsvd_od_entry *e)
{
    return (unsigned)(e->index & 0xFFu);
}
/* The parameters of the PDO whose entry e is. */
static lsvd_pdo_map *pdo_map(const lsvd_node *n, const lsvd_od_entry *e)
{
    lsvd_node *m = (lsvd_node *)(uintptr_t)n;
    return pdo_rx(e) ? &m->rpdo.map[pdo_number(e)] : &m->tpdo.map[pdo_number(e)];
}

/* The communication objects (0x1000-0x1A05: the NMT, EMCY and SYNC services, the identity, the
 * PDOs' parameters) and the counts of sub 0. */
static uint32_t communication_value(const lsvd_node *n, const lsvd_od_entry *e)
{
    switch (e->field) {
    case F_ERROR_REGISTER:
        return n->emcy.error_register;
    case F_ERROR_COUNT:
        return n->emcy.error_count;
    case F_ERROR_ENTRY:
        return e->sub <= n->emcy.error_count ? n->emcy.history[e->sub - 1u] : 0u;
    case F_COB_SYNC:
        return 0x80u;
    case F_STORE_SAVE: /* CiA 301: bit 0, the node stores on command */
    case F_STORE_LOAD: /* bit 0, it restores the defaults */
        return 1u;
    case F_COB_EMCY:
        return n->emcy.cob_id;
    case F_HB_CONSUMER:
        return n->hb.entry[e->sub - 1u];
    case F_HEARTBEAT:
        return n->nmt.heartbeat_ms;
    case F_IDENTITY_COUNT:
    case F_ARRAY_COUNT:
    case F_PDO_COM_COUNT:
        return e->high;
    case F_VENDOR:
        return n->identity.vendor_id;
    case F_PRODUCT:
        return n->identity.product_code;
    case F_REVISION:
        return n->identity.revision;
    case F_SERIAL:
        return n->identity.serial;
    case F_SYNC_OVERFLOW:
        return n->sync.overflow;
    case F_ERROR_BEHAVIOUR:
        return n->error_behaviour;
    case F_PDO_COB:
        return pdo_map(n, e)->cob_id;
    case F_PDO_TYPE:
        return 0xFEu; /* event-driven: each control cycle (manufacturer-specific) */
    case F_PDO_MAP_COUNT:
        return pdo_map(n, e)->count;
    case F_PDO_MAP:
        return pdo_map(n, e)->entry[e->sub - 1u];
    default:
        return 0u; /* F_CONST_ZERO */
    }
}

/* The manufacturer's objects (0x2001-0x2402): the PDOs' last values, the controller's settings,
 * the diagnostics (the robot download's, 0x2300-0x230C, are node_robot.c's). */
static uint32_t application_value(const lsvd_node *n, const lsvd_od_entry *e)
{
    const lsvd_controller_config *cfg = &n->ctrl->config;
    switch (e->field) {
    case F_JOINT:
    case F_STATUS:
    case F_TARGET:
    case F_WRENCH: {
        /* the mapped object's raw integer */
        const int32_t raw = e->field == F_TARGET ? n->rpdo.last[e->sub - 1u]
                                                 : lsvd_tpdo_value(&n->tpdo, e->index, e->sub);
        uint32_t u;
        memcpy(&u, &raw, sizeof u);
        return u;
    }
    case F_METHOD:
        return (uint32_t)cfg->method;
    case F_CLIK_ORDER:
        return (uint32_t)cfg->clik_order;
    case F_FORCE_FROZEN:
        return cfg->force.frozen_cycles;
    case F_HYBRID_SELECT:
        return cfg->hybrid.select;
    case F_HYBRID_FRAME:
        return cfg->hybrid.frame;
    case F_HYBRID_RELEASE:
        return cfg->hybrid.release_cycles;
    case F_FORCE_TARE:
        return LSVD_FORCE_TARE;
    case F_TIMEOUT:
        return cfg->target_timeout_cycles;
    case F_DIAG_CYCLES:
        return n->ctrl->status.cycle;
    case F_DIAG_EXEC_LAST:
        return n->exec_ns_last;
    case F_DIAG_EXEC_MAX:
        return n->exec_ns_max;
    case F_DIAG_REGIONS:
        return (uint32_t)n->ctrl->status.regions;
    case F_DIAG_FAULT:
        return (uint32_t)n->ctrl->status.fault;
    case F_DIAG_TARGETS:
        return n->targets;
    case F_DIAG_INVALID:
        return n->invalid_targets;
    case F_DIAG_STREAMS:
        return n->streams;
    case F_DIAG_STALLS:
        return n->stalls;
    case F_DIAG_EMCY:
        return n->emcy.sent;
    case F_DIAG_SDO_ABORTS:
        return n->sdo.aborts;
    case F_DIAG_OUT_DROPPED:
        return n->out.dropped;
    case F_DIAG_SETTINGS:
        return n->settings_changes;
    case F_DIAG_SDO_DROPPED:
        return n->sdo_out.dropped;
    case F_DIAG_STORED_REFUSED:
        return n->stored_refused;
    case F_DIAG_HB_EVENTS:
        return n->hb.events;
    default:
        return n->rejected[e->sub]; /* F_REJECTED */
    }
}

/* The value of an integer or real entry, as the bits of its type. */
static uint32_t value_of(void *ctx, const lsvd_od_entry *e)
{
    const lsvd_node *n = (const lsvd_node *)ctx;
    const real_t *r =
        setting((lsvd_controller_config *)(uintptr_t)&n->ctrl->config, e->field, e->sub);
    if (r != NULL) {
        return lsvd_real32_bits(*r);
    }
    if (e->field >= F_GEOM_COMMIT) {
        return lsvd_node_geometry_value(n, e);
    }
    return e->field < F_JOINT ? communication_value(n, e) : application_value(n, e);
}

/* A setting's raw value into *cfg: a REAL32 that is finite (one whose bits are the value's
 * already is left as it is: a double build keeps its value exact), the method, the CLIK's
 * order, the timeout.
 * Returns 0, or LSVD_SDO_ABORT_RANGE (a non-finite REAL32; *cfg unchanged). */
static uint32_t put_setting(lsvd_controller_config *cfg, const lsvd_od_entry *e, uint32_t raw)
{
    real_t *r = setting(cfg, e->field, e->sub);
    if (r != NULL) {
        const real_t v = lsvd_real32_value(raw);
        if (!lsvd_isfinite(v)) {
            return LSVD_SDO_ABORT_RANGE;
        }
        if (lsvd_real32_bits(*r) != raw) {
            *r = v;
        }
    } else if (e->field == F_METHOD) {
        cfg->method = (lsvd_ctrl_method)raw;
    } else if (e->field == F_CLIK_ORDER) {
        cfg->clik_order = (uint8_t)raw; /* the entry's range, 1 .. 2, checked it */
    } else if (e->field == F_FORCE_FROZEN) {
        cfg->force.frozen_cycles = raw;
    } else if (e->field == F_HYBRID_SELECT) {
        cfg->hybrid.select = (uint8_t)raw; /* the entries' ranges checked these */
    } else if (e->field == F_HYBRID_FRAME) {
        cfg->hybrid.frame = (uint8_t)raw;
    } else if (e->field == F_HYBRID_RELEASE) {
        cfg->hybrid.release_cycles = raw;
    } else {
        cfg->target_timeout_cycles = raw;
    }
    return 0u;
}

/* The tare of a controller started again: its bias, its mean's count, a tare still pending (its
 * filter's coefficient is the new one's). */
static void copy_bias(lsvd_controller *ctrl, const lsvd_force_state *kept)
{
    memcpy(ctrl->force.bias, kept->bias, sizeof kept->bias);
    ctrl->force.tare_pending = kept->tare_pending;
    ctrl->force.tare_count = kept->tare_count;
}

/* A controller setting: the new configuration goes through lsvd_controller_config_check with
 * the power-on configuration as the envelope (a limit may tighten, never loosen), and only with
 * the arm at rest; each side of a refusal has its abort code. While the node applies a stored
 * set (node_store.c), the value only joins the configuration it gathers, checked as a whole. */
static uint32_t write_setting(lsvd_node *n, const lsvd_od_entry *e, uint32_t raw)
{
    lsvd_controller_config cfg = n->ctrl->config;
    int rc;
    if (n->restoring != NULL) {
        return put_setting(n->restoring, e, raw);
    }
    if (put_setting(&cfg, e, raw) != 0u) {
        return LSVD_SDO_ABORT_RANGE;
    }
    rc = lsvd_controller_config_check(&cfg, &n->defaults, NULL);
    if (rc == LSVD_OK && !lsvd_controller_at_rest(n->ctrl)) {
        return LSVD_SDO_ABORT_STATE; /* the arm is still stopping */
    }
    if (rc == LSVD_OK) {
        const lsvd_force_state force = n->ctrl->force; /* the tare survives a new setting */
        rc = lsvd_controller_init(n->ctrl, &cfg);      /* it checks what the envelope's check did */
        copy_bias(n->ctrl, &force); /* a refusal left the controller and so its bias as it was */
    }
    if (rc != LSVD_OK) {
        /* the written value is finite and the rest was valid: a side of a range, or a pair */
        return rc == LSVD_ERR_SETTING_LOW     ? LSVD_SDO_ABORT_LOW
               : rc == LSVD_ERR_SETTING_ORDER ? LSVD_SDO_ABORT_MAX_MIN
                                              : LSVD_SDO_ABORT_HIGH;
    }
    n->settings_changes += 1u;
    return 0u;
}

/* Store a checked value (od.h's store): the services' own objects, the robot download's, else a
 * controller setting. Returns 0 or the abort code of a refusal. */
static uint32_t store(void *ctx, const lsvd_od_entry *e, uint32_t raw)
{
    lsvd_node *n = (lsvd_node *)ctx;
    if (e->field >= F_GEOM_COMMIT) {
        return lsvd_node_geometry_store(n, e, raw);
    }
    switch (e->field) {
    case F_ERROR_COUNT: /* only 0 (the entry's range): clear the history */
        lsvd_emcy_clear_history(&n->emcy);
        return 0u;
    case F_HEARTBEAT: /* a master watches an operational node's heartbeat (nmt.h) */
        return lsvd_nmt_set_heartbeat(&n->nmt, (uint16_t)raw, n->now_us) == LSVD_OK
                   ? 0u
                   : LSVD_SDO_ABORT_STATE;
    case F_SYNC_OVERFLOW:
        return lsvd_sync_set_overflow(&n->sync, (uint8_t)raw) == LSVD_OK ? 0u
                                                                         : LSVD_SDO_ABORT_RANGE;
    case F_COB_EMCY: /* bit 31 disables the EMCY; the identifier stays 0x80 + node id */
        return lsvd_emcy_set_cob_id(&n->emcy, raw) == LSVD_OK ? 0u : LSVD_SDO_ABORT_RANGE;
    case F_HB_CONSUMER: /* CiA 301: one entry per producer, and not the node itself */
        return lsvd_hb_consumer_set(&n->hb, e->sub, raw) == LSVD_OK ? 0u
                                                                    : LSVD_SDO_ABORT_INCOMPATIBLE;
    case F_FORCE_TARE: /* only "tare" (the entry's range); at rest, or at the first reading */
        return lsvd_controller_tare(n->ctrl) == LSVD_OK ? 0u : LSVD_SDO_ABORT_STATE;
    case F_ERROR_BEHAVIOUR: /* 0 .. 2 (the entry's range) */
        n->error_behaviour = (uint8_t)raw;
        return 0u;
    case F_STORE_SAVE:
    case F_STORE_LOAD:
        return lsvd_node_store_request(
            n, e->field == F_STORE_SAVE ? LSVD_STORE_SAVE : LSVD_STORE_LOAD, raw);
    case F_PDO_COB:
        return lsvd_pdo_write_cob_id(
            pdo_map(n, e), lsvd_pdo_default_id(pdo_rx(e), pdo_number(e), n->node_id), raw);
    case F_PDO_MAP_COUNT:
        return lsvd_pdo_write_count(pdo_map(n, e), pdo_rx(e), (uint8_t)raw);
    case F_PDO_MAP:
        return lsvd_pdo_write_entry(pdo_map(n, e), pdo_rx(e), e->sub, raw);
    default:
        return write_setting(n, e, raw);
    }
}

lsvd_od lsvd_node_od(lsvd_node *n)
{
    lsvd_od od;
    od.value = value_of;
    od.text = text_of;
    od.store = store;
    od.ctx = n;
    od.operational = n->nmt.state == LSVD_NMT_STATE_OPERATIONAL;
    return od;
}

/* The error code (error.h) of a refusal of the dictionary, by its abort code. */
static int od_error(uint32_t abort)
{
    switch (abort) {
    case 0u:
        return LSVD_OK;
    case LSVD_SDO_ABORT_LOW:
        return LSVD_ERR_SETTING_LOW;
    case LSVD_SDO_ABORT_HIGH:
        return LSVD_ERR_SETTING_HIGH;
    case LSVD_SDO_ABORT_MAX_MIN:
        return LSVD_ERR_SETTING_ORDER;
    case LSVD_SDO_ABORT_LENGTH:
        return LSVD_ERR_LENGTH;
    case LSVD_SDO_ABORT_RANGE:
        return LSVD_ERR_RANGE;
    default:
        return LSVD_ERR_ARGUMENT; /* no such entry, read-only, not now, too small a buffer */
    }
}

int lsvd_node_od_read(lsvd_node *n, uint16_t index, uint8_t sub, uint8_t *data, size_t cap,
                      size_t *len, uint32_t *abort)
{
    lsvd_od od;
    if (n == NULL || data == NULL || len == NULL || abort == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    od = lsvd_node_od(n);
    *abort = lsvd_od_read(&od, index, sub, data, cap, len);
    return od_error(*abort);
}

int lsvd_node_setting_range(uint16_t index, uint8_t sub, real_t *low, real_t *high, bool *open,
                            bool *off)
{
    lsvd_controller_config cfg;
    uint32_t abort = 0u;
    const lsvd_od_entry *e = lsvd_od_find(index, sub, &abort);
    const real_t *r = e != NULL ? setting(&cfg, e->field, e->sub) : NULL;
    if (r == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    return lsvd_controller_setting_range((size_t)((const char *)r - (const char *)&cfg), low, high,
                                         open, off);
}

int lsvd_node_od_write(lsvd_node *n, uint16_t index, uint8_t sub, const uint8_t *data, size_t len,
                       uint32_t *abort)
{
    lsvd_od od;
    if (n == NULL || data == NULL || abort == NULL) {
        return LSVD_ERR_ARGUMENT;
    }
    od = lsvd_node_od(n);
    *abort = lsvd_od_write(&od, index, sub, data, len);
    if (*abort == LSVD_OD_DEFERRED) {
        *abort = 0u; /* a store of the parameters: it waits for the integration (node.h) */
    }
    return od_error(*abort);
}
