/* od_fields.h: which value each entry of the dictionary is (lsvd_od_entry.field): the table's
 * (od.c) and the node's binding of it to its services (node_od.c). Not a public API. */
#ifndef LSVD_OD_FIELDS_H
#define LSVD_OD_FIELDS_H

/* Which value an entry is (the entry's subindex selects within the ranges marked "+ sub"). The
 * communication objects' fields come before F_JOINT, the manufacturer's from it on (node_od.c
 * reads the two groups apart). */
enum {
    F_CONST_ZERO,     /* 0x1000 device type: no standard profile */
    F_ERROR_REGISTER, /* 0x1001 */
    F_ERROR_COUNT,    /* 0x1003 sub 0: write 0 to clear */
    F_ERROR_ENTRY,    /* 0x1003 + sub */
    F_COB_SYNC,       /* 0x1005 */
    F_STORE_SAVE,     /* 0x1010:1, "save": reads the modes (1: on command) */
    F_STORE_LOAD,     /* 0x1011:1, "load": reads the modes (1: restores) */
    F_COB_EMCY,       /* 0x1014 */
    F_HB_CONSUMER,    /* 0x1016 + sub */
    F_DEVICE_NAME,
    F_HARDWARE,
    F_SOFTWARE,
    F_HEARTBEAT, /* 0x1017 */
    F_IDENTITY_COUNT,
    F_VENDOR,
    F_PRODUCT,
    F_REVISION,
    F_SERIAL,
    F_SYNC_OVERFLOW,   /* 0x1019 */
    F_ERROR_BEHAVIOUR, /* 0x1029:1 */
    F_PDO_COM_COUNT,   /* 0x14xx/0x18xx sub 0 */
    F_PDO_COB,         /* sub 1; the PDO in the entry's `low`: 0x100 for an RPDO + its number - 1 */
    F_PDO_TYPE,        /* sub 2 */
    F_PDO_MAP_COUNT,   /* 0x16xx/0x1Axx sub 0 */
    F_PDO_MAP,         /* + sub */
    F_ARRAY_COUNT,     /* sub 0 of an array or record: `high` */
    F_JOINT,           /* 0x2001 + sub: the joint command of the last cycle sent */
    F_STATUS,          /* 0x2002 + sub: the status of the last cycle sent */
    F_TARGET,          /* 0x2003 + sub: the last complete target's objects */
    F_WRENCH,          /* 0x2004 + sub: the wrench of the last cycle sent */
    F_METHOD,          /* 0x2100 settings */
    F_EPS,
    F_GAIN,
    F_TIMEOUT,
    F_JUMP,
    F_TURN,
    F_STEP,
    F_TOOL_SPEED,
    F_TOOL_ANGULAR_SPEED,
    F_TOOL_ACCEL,
    F_TOOL_ANGULAR_ACCEL,
    F_WDLS_LAMBDA,
    F_SERVO_LOWER,
    F_SERVO_HARD_STOP,
    F_SERVO_LEAVING,
    F_WDLS_EPS,
    F_SVF_EPS,
    F_SVF_LAMBDA_MAX,
    F_CLIK_ORDER,
    F_KP,
    F_KD,
    F_FORCE,          /* 0x2400 + sub: the force sensor's REAL32 settings (force.h) */
    F_FORCE_FROZEN,   /* 0x2400:12 */
    F_HYBRID,         /* 0x2402 + sub: the hybrid law's REAL32 settings */
    F_HYBRID_SELECT,  /* 0x2402:1 */
    F_HYBRID_FRAME,   /* 0x2402:2 */
    F_HYBRID_RELEASE, /* 0x2402:11 */
    F_FORCE_TARE,     /* 0x2401: write LSVD_FORCE_TARE, the tare */
    F_JOINT_SPEED,    /* 0x2101 + sub */
    F_JOINT_ACCEL,    /* 0x2102 + sub */
    F_JOINT_JERK,     /* 0x2103 + sub */
    F_DIAG_CYCLES,    /* 0x2200 diagnostics */
    F_DIAG_EXEC_LAST,
    F_DIAG_EXEC_MAX,
    F_DIAG_REGIONS,
    F_DIAG_FAULT,
    F_DIAG_TARGETS,
    F_DIAG_INVALID,
    F_DIAG_STREAMS,
    F_DIAG_STALLS,
    F_DIAG_EMCY,
    F_DIAG_SDO_ABORTS,
    F_DIAG_OUT_DROPPED,
    F_DIAG_SETTINGS, /* accepted changes of the controller's settings */
    F_DIAG_SDO_DROPPED,
    F_DIAG_STORED_REFUSED, /* stored parameter sets refused */
    F_DIAG_HB_EVENTS,      /* heartbeat events of the consumer */
    F_REJECTED,            /* 0x2201 + sub: the reject counter of that reason */
    F_GEOM_COMMIT,         /* 0x2300:1, the robot download's commit; the fields from it on are the
                         robot download's (node_robot.c) */
    F_GEOM_STATE,          /* 0x2300:2 */
    F_GEOM_REFUSAL,        /* 0x2300:3 */
    F_GEOM_LOADS,          /* 0x2300:4 */
    F_GEOM_STRUCTURE,      /* 0x2301:1 */
    F_GEOM_PRISMATIC,      /* 0x2301:2 */
    F_GEOM_REAL            /* 0x2302-0x230C + sub: geometry.value[low + sub - 1] (low: the GEOM_*
                         below) */
};

/* 0x2401's value: "tare", as 0x1010's "save" */
#define LSVD_FORCE_TARE 0x65726174u

/* Where each object of the robot download starts in lsvd_node_geometry.value */
#define GEOM_AXIS      0
#define GEOM_POINT     18
#define GEOM_TOOL_ROT  36
#define GEOM_TOOL_POS  45
#define GEOM_MOUNT_ROT 48
#define GEOM_MOUNT_POS 57
#define GEOM_Q_MIN     60
#define GEOM_Q_MAX     66
#define GEOM_SPEED     72
#define GEOM_ACCEL     78
#define GEOM_JERK      84

#endif
