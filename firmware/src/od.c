/* od.c: the object dictionary of the node, as data, and the checked access to its values through
 * an lsvd_od. See lsvd/od.h. */
#include "lsvd/od.h"

#include <string.h>

#include "lsvd/codec.h"
#include "od_fields.h"
#include "protocol_tables.h"

#define R        LSVD_OD_READ
#define RW       (LSVD_OD_READ | LSVD_OD_WRITE)
#define RO_CONST (LSVD_OD_READ | LSVD_OD_CONST)
#define SET      (LSVD_OD_READ | LSVD_OD_WRITE | LSVD_OD_PREOP)
#define STORED   LSVD_OD_STORED
#define SETS     (SET | STORED) /* a setting that 0x1010 stores */
#define TX_MAP   (LSVD_OD_READ | LSVD_OD_PDO)
#define RX_MAP   (LSVD_OD_READ | LSVD_OD_PDO | LSVD_OD_RXPDO)
#define V        LSVD_OD_VAR
#define A        LSVD_OD_ARRAY
#define REC      LSVD_OD_RECORD
#define U8       LSVD_OD_UNSIGNED8
#define U16      LSVD_OD_UNSIGNED16
#define U32      LSVD_OD_UNSIGNED32
#define I16      LSVD_OD_INTEGER16
#define I32      LSVD_OD_INTEGER32
#define F32      LSVD_OD_REAL32
#define STR      LSVD_OD_VISIBLE_STRING
#define ALL      0, 0xFFFFFFFFu

/* the entry's names, kept only where LSVD_OD_NAMES asks for them (od.h) */
#if LSVD_OD_NAMES
#define NAMES(object, name) , object, name
#else
#define NAMES(object, name)
#endif

/* a PDO's parameters (pdo.h), CiA 301's records: communication (sub 1 the COB-ID, sub 2 the
 * transmission type: event-driven, each control cycle) and mapping (sub 0 the count, subs 1-8
 * the entries) */
#define COM(index, what)                                                                           \
    {index,    0u,                                                                                 \
     REC,      U8,                                                                                 \
     RO_CONST, F_PDO_COM_COUNT,                                                                    \
     0,        2u NAMES(what, "Highest sub-index supported")},                                     \
        {index, 1u, REC, U32, SET | LSVD_OD_NODE_ID, F_PDO_COB, ALL NAMES(what, "COB-ID")},        \
    {                                                                                              \
        index, 2u, REC, U8, RO_CONST, F_PDO_TYPE, ALL NAMES(what, "Transmission type")             \
    }
#define MAPPING(index, what)                                                                       \
    {index, 0u,                                                                                    \
     REC,   U8,                                                                                    \
     SET,   F_PDO_MAP_COUNT,                                                                       \
     0,     LSVD_PDO_MAX_ENTRIES NAMES(what, "Number of mapped objects")}
#define MAPPED(index, what, sub)                                                                   \
    {index, sub, REC, U32, SET, F_PDO_MAP, ALL NAMES(what, "Mapped object " #sub)}
/* a REAL32 of the robot download's staged set: geometry.value[base + sub - 1] */
#define GEOM(index, sub, base, what, name)                                                         \
    {index, sub, A, F32, SETS, F_GEOM_REAL, base, 0xFFFFFFFFu NAMES(what, name)}

static const lsvd_od_entry table[] = {
    {0x1000u, 0u, V, U32, RO_CONST, F_CONST_ZERO, ALL NAMES("Device type", "Device type")},
    {0x1001u, 0u, V, U8, R, F_ERROR_REGISTER, ALL NAMES("Error register", "Error register")},
    {0x1003u, 0u, A, U8, RW, F_ERROR_COUNT, 0,
     0u NAMES("Pre-defined error field", "Number of errors")},
    {0x1003u, 1u, A, U32, R, F_ERROR_ENTRY,
     ALL NAMES("Pre-defined error field", "Standard error 1")},
    {0x1003u, 2u, A, U32, R, F_ERROR_ENTRY,
     ALL NAMES("Pre-defined error field", "Standard error 2")},
    {0x1003u, 3u, A, U32, R, F_ERROR_ENTRY,
     ALL NAMES("Pre-defined error field", "Standard error 3")},
    {0x1003u, 4u, A, U32, R, F_ERROR_ENTRY,
     ALL NAMES("Pre-defined error field", "Standard error 4")},
    {0x1003u, 5u, A, U32, R, F_ERROR_ENTRY,
     ALL NAMES("Pre-defined error field", "Standard error 5")},
    {0x1003u, 6u, A, U32, R, F_ERROR_ENTRY,
     ALL NAMES("Pre-defined error field", "Standard error 6")},
    {0x1003u, 7u, A, U32, R, F_ERROR_ENTRY,
     ALL NAMES("Pre-defined error field", "Standard error 7")},
    {0x1003u, 8u, A, U32, R, F_ERROR_ENTRY,
     ALL NAMES("Pre-defined error field", "Standard error 8")},
    {0x1005u, 0u, V, U32, RO_CONST, F_COB_SYNC,
     ALL NAMES("COB-ID SYNC message", "COB-ID SYNC message")},
    {0x1008u, 0u, V, STR, RO_CONST, F_DEVICE_NAME,
     ALL NAMES("Manufacturer device name", "Manufacturer device name")},
    {0x1009u, 0u, V, STR, RO_CONST, F_HARDWARE,
     ALL NAMES("Manufacturer hardware version", "Manufacturer hardware version")},
    {0x100Au, 0u, V, STR, RO_CONST, F_SOFTWARE,
     ALL NAMES("Manufacturer software version", "Manufacturer software version")},
    LSVD_PROTOCOL_OD_STORE,
    {0x1014u, 0u, V, U32, SETS | LSVD_OD_NODE_ID, F_COB_EMCY,
     ALL NAMES("COB-ID EMCY", "COB-ID EMCY")},
    LSVD_PROTOCOL_OD_CONSUMER_HEARTBEAT,
    {0x1017u, 0u, V, U16, RW | STORED, F_HEARTBEAT, 0,
     65535u NAMES("Producer heartbeat time", "Producer heartbeat time")},
    {0x1018u, 0u, REC, U8, RO_CONST, F_IDENTITY_COUNT, 0,
     4u NAMES("Identity object", "Highest sub-index supported")},
    {0x1018u, 1u, REC, U32, RO_CONST, F_VENDOR, ALL NAMES("Identity object", "Vendor-ID")},
    {0x1018u, 2u, REC, U32, RO_CONST, F_PRODUCT, ALL NAMES("Identity object", "Product code")},
    {0x1018u, 3u, REC, U32, RO_CONST, F_REVISION, ALL NAMES("Identity object", "Revision number")},
    {0x1018u, 4u, REC, U32, RO_CONST, F_SERIAL, ALL NAMES("Identity object", "Serial number")},
    {0x1019u, 0u, V, U8, SETS, F_SYNC_OVERFLOW, 0,
     240u NAMES("Synchronous counter overflow value", "Synchronous counter overflow value")},
    LSVD_PROTOCOL_OD_ERROR_BEHAVIOUR,
    LSVD_PROTOCOL_OD_PDO_PARAMETERS,
    /* the process-data objects, as the PDOs carry them (raw integers, the units in the names) */
    LSVD_PROTOCOL_OD_PDO_OBJECTS,
    {0x2100u, 0u, REC, U8, RO_CONST, F_ARRAY_COUNT, 0,
     21u NAMES("Controller settings", "Highest sub-index supported")},
    {0x2100u, 1u, REC, U8, SETS, F_METHOD, 0,
     6u NAMES("Controller settings",
              "Method (0 lsvd, 1 lsvd elbow-restricted, 2 dlsi, 3 pinv, 4 wdls, 5 servo, 6 svf)")},
    {0x2100u, 2u, REC, F32, SETS, F_EPS,
     ALL NAMES("Controller settings", "Singular-region bound eps")},
    {0x2100u, 3u, REC, F32, SETS, F_GAIN, ALL NAMES("Controller settings", "Feedback gain K")},
    {0x2100u, 4u, REC, U32, SETS, F_TIMEOUT, 1,
     1000000u NAMES("Controller settings", "Target timeout (cycles)")},
    {0x2100u, 5u, REC, F32, SETS, F_JUMP,
     ALL NAMES("Controller settings", "Target jump bound (m)")},
    {0x2100u, 6u, REC, F32, SETS, F_TURN,
     ALL NAMES("Controller settings", "Target turn bound (rad)")},
    {0x2100u, 7u, REC, F32, SETS, F_STEP, ALL NAMES("Controller settings", "Step limit (rad)")},
    {0x2100u, 8u, REC, F32, SETS, F_TOOL_SPEED,
     ALL NAMES("Controller settings", "Tool speed limit (m/s)")},
    {0x2100u, 9u, REC, F32, SETS, F_TOOL_ANGULAR_SPEED,
     ALL NAMES("Controller settings", "Tool angular speed limit (rad/s)")},
    {0x2100u, 10u, REC, F32, SETS, F_TOOL_ACCEL,
     ALL NAMES("Controller settings", "Tool acceleration limit (m/s2)")},
    {0x2100u, 11u, REC, F32, SETS, F_TOOL_ANGULAR_ACCEL,
     ALL NAMES("Controller settings", "Tool angular acceleration limit (rad/s2)")},
    {0x2100u, 12u, REC, F32, SETS, F_WDLS_LAMBDA,
     ALL NAMES("Controller settings", "wdls damping factor lambda")},
    {0x2100u, 13u, REC, F32, SETS, F_SERVO_LOWER,
     ALL NAMES("Controller settings", "servo: condition number where scaling starts")},
    {0x2100u, 14u, REC, F32, SETS, F_SERVO_HARD_STOP,
     ALL NAMES("Controller settings", "servo: condition number where it halts")},
    {0x2100u, 15u, REC, F32, SETS, F_SERVO_LEAVING,
     ALL NAMES("Controller settings", "servo: leaving ramp over approaching ramp")},
    {0x2100u, 16u, REC, F32, SETS, F_WDLS_EPS,
     ALL NAMES("Controller settings", "wdls: KDL's threshold eps (0: lambda on every sigma)")},
    {0x2100u, 17u, REC, F32, SETS, F_SVF_EPS,
     ALL NAMES("Controller settings", "svf: bound eps on sigma_min")},
    {0x2100u, 18u, REC, F32, SETS, F_SVF_LAMBDA_MAX,
     ALL NAMES("Controller settings", "svf: damping lambda_max at sigma_min 0")},
    {0x2100u, 19u, REC, U8, SETS, F_CLIK_ORDER, 1,
     2u NAMES("Controller settings", "CLIK order: 1 first, 2 second-order of eq. 19")},
    {0x2100u, 20u, REC, F32, SETS, F_KP,
     ALL NAMES("Controller settings", "Second-order gain K_P (1/s2)")},
    {0x2100u, 21u, REC, F32, SETS, F_KD,
     ALL NAMES("Controller settings", "Second-order gain K_D (1/s)")},
    {0x2101u, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     6u NAMES("Joint speed limits", "Number of joints")},
    {0x2101u, 1u, A, F32, SETS, F_JOINT_SPEED, ALL NAMES("Joint speed limits", "Joint 1 (rad/s)")},
    {0x2101u, 2u, A, F32, SETS, F_JOINT_SPEED, ALL NAMES("Joint speed limits", "Joint 2 (rad/s)")},
    {0x2101u, 3u, A, F32, SETS, F_JOINT_SPEED,
     ALL NAMES("Joint speed limits", "Joint 3 (rad/s, m/s)")},
    {0x2101u, 4u, A, F32, SETS, F_JOINT_SPEED, ALL NAMES("Joint speed limits", "Joint 4 (rad/s)")},
    {0x2101u, 5u, A, F32, SETS, F_JOINT_SPEED, ALL NAMES("Joint speed limits", "Joint 5 (rad/s)")},
    {0x2101u, 6u, A, F32, SETS, F_JOINT_SPEED, ALL NAMES("Joint speed limits", "Joint 6 (rad/s)")},
    {0x2102u, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     6u NAMES("Joint acceleration limits", "Number of joints")},
    {0x2102u, 1u, A, F32, SETS, F_JOINT_ACCEL,
     ALL NAMES("Joint acceleration limits", "Joint 1 (rad/s2)")},
    {0x2102u, 2u, A, F32, SETS, F_JOINT_ACCEL,
     ALL NAMES("Joint acceleration limits", "Joint 2 (rad/s2)")},
    {0x2102u, 3u, A, F32, SETS, F_JOINT_ACCEL,
     ALL NAMES("Joint acceleration limits", "Joint 3 (rad/s2, m/s2)")},
    {0x2102u, 4u, A, F32, SETS, F_JOINT_ACCEL,
     ALL NAMES("Joint acceleration limits", "Joint 4 (rad/s2)")},
    {0x2102u, 5u, A, F32, SETS, F_JOINT_ACCEL,
     ALL NAMES("Joint acceleration limits", "Joint 5 (rad/s2)")},
    {0x2102u, 6u, A, F32, SETS, F_JOINT_ACCEL,
     ALL NAMES("Joint acceleration limits", "Joint 6 (rad/s2)")},
    {0x2103u, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     6u NAMES("Joint jerk limits", "Number of joints")},
    {0x2103u, 1u, A, F32, SETS, F_JOINT_JERK, ALL NAMES("Joint jerk limits", "Joint 1 (rad/s3)")},
    {0x2103u, 2u, A, F32, SETS, F_JOINT_JERK, ALL NAMES("Joint jerk limits", "Joint 2 (rad/s3)")},
    {0x2103u, 3u, A, F32, SETS, F_JOINT_JERK,
     ALL NAMES("Joint jerk limits", "Joint 3 (rad/s3, m/s3)")},
    {0x2103u, 4u, A, F32, SETS, F_JOINT_JERK, ALL NAMES("Joint jerk limits", "Joint 4 (rad/s3)")},
    {0x2103u, 5u, A, F32, SETS, F_JOINT_JERK, ALL NAMES("Joint jerk limits", "Joint 5 (rad/s3)")},
    {0x2103u, 6u, A, F32, SETS, F_JOINT_JERK, ALL NAMES("Joint jerk limits", "Joint 6 (rad/s3)")},
    /* diagnostics */
    {0x2200u, 0u, REC, U8, RO_CONST, F_ARRAY_COUNT, 0,
     16u NAMES("Diagnostics", "Highest sub-index supported")},
    {0x2200u, 1u, REC, U32, R, F_DIAG_CYCLES, ALL NAMES("Diagnostics", "Cycles")},
    {0x2200u, 2u, REC, U32, R, F_DIAG_EXEC_LAST,
     ALL NAMES("Diagnostics", "Last execution time (ns)")},
    {0x2200u, 3u, REC, U32, R, F_DIAG_EXEC_MAX,
     ALL NAMES("Diagnostics", "Worst execution time (ns)")},
    {0x2200u, 4u, REC, U8, R, F_DIAG_REGIONS, ALL NAMES("Diagnostics", "Active regions")},
    {0x2200u, 5u, REC, U8, R, F_DIAG_FAULT, ALL NAMES("Diagnostics", "Fault")},
    {0x2200u, 6u, REC, U32, R, F_DIAG_TARGETS, ALL NAMES("Diagnostics", "Targets accepted")},
    {0x2200u, 7u, REC, U32, R, F_DIAG_INVALID, ALL NAMES("Diagnostics", "Targets refused")},
    {0x2200u, 8u, REC, U32, R, F_DIAG_STREAMS, ALL NAMES("Diagnostics", "Target streams")},
    {0x2200u, 9u, REC, U32, R, F_DIAG_STALLS, ALL NAMES("Diagnostics", "Stalls of the loop")},
    {0x2200u, 10u, REC, U32, R, F_DIAG_EMCY, ALL NAMES("Diagnostics", "EMCY sent")},
    {0x2200u, 11u, REC, U32, R, F_DIAG_SDO_ABORTS, ALL NAMES("Diagnostics", "SDO aborts")},
    {0x2200u, 12u, REC, U32, R, F_DIAG_OUT_DROPPED, ALL NAMES("Diagnostics", "Frames not sent")},
    {0x2200u, 13u, REC, U32, R, F_DIAG_SETTINGS, ALL NAMES("Diagnostics", "Settings changes")},
    {0x2200u, 14u, REC, U32, R, F_DIAG_SDO_DROPPED,
     ALL NAMES("Diagnostics", "SDO answers not sent")},
    {0x2200u, 15u, REC, U32, R, F_DIAG_STORED_REFUSED,
     ALL NAMES("Diagnostics", "Stored parameter sets refused")},
    {0x2200u, 16u, REC, U32, R, F_DIAG_HB_EVENTS,
     ALL NAMES("Diagnostics", "Heartbeat events (a watched producer lost)")},
    LSVD_PROTOCOL_OD_REJECTED,
    /* the robot download (docs/canopen.md#downloading-a-robot): the staged set, written when not
     * operational, and its commit */
    {0x2300u, 0u, REC, U8, RO_CONST, F_ARRAY_COUNT, 0,
     4u NAMES("Robot download", "Highest sub-index supported")},
    {0x2300u, 1u, REC, U32, SET, F_GEOM_COMMIT,
     ALL NAMES("Robot download", "Commit (write 0x64616F6C, load)")},
    {0x2300u, 2u, REC, U8, R, F_GEOM_STATE,
     ALL NAMES("Robot download", "State (0 in use, 1 changed, 2 refused)")},
    {0x2300u, 3u, REC, I32, R, F_GEOM_REFUSAL,
     ALL NAMES("Robot download", "Last refusal (firmware error code)")},
    {0x2300u, 4u, REC, U32, R, F_GEOM_LOADS, ALL NAMES("Robot download", "Robots committed")},
    {0x2301u, 0u, REC, U8, RO_CONST, F_ARRAY_COUNT, 0,
     2u NAMES("Robot structure", "Highest sub-index supported")},
    {0x2301u, 1u, REC, U8, SETS, F_GEOM_STRUCTURE, 0,
     1u NAMES("Robot structure", "Structure (0 PKS, 1 SCARA)")},
    {0x2301u, 2u, REC, U8, SETS, F_GEOM_PRISMATIC, 0,
     63u NAMES("Robot structure", "Prismatic joints (bit i: joint i+1)")},
    {0x2302u, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     18u NAMES("Joint axes (base frame)", "Number of entries")},
    GEOM(0x2302u, 1u, GEOM_AXIS, "Joint axes (base frame)", "Joint 1 axis x"),
    GEOM(0x2302u, 2u, GEOM_AXIS, "Joint axes (base frame)", "Joint 1 axis y"),
    GEOM(0x2302u, 3u, GEOM_AXIS, "Joint axes (base frame)", "Joint 1 axis z"),
    GEOM(0x2302u, 4u, GEOM_AXIS, "Joint axes (base frame)", "Joint 2 axis x"),
    GEOM(0x2302u, 5u, GEOM_AXIS, "Joint axes (base frame)", "Joint 2 axis y"),
    GEOM(0x2302u, 6u, GEOM_AXIS, "Joint axes (base frame)", "Joint 2 axis z"),
    GEOM(0x2302u, 7u, GEOM_AXIS, "Joint axes (base frame)", "Joint 3 axis x"),
    GEOM(0x2302u, 8u, GEOM_AXIS, "Joint axes (base frame)", "Joint 3 axis y"),
    GEOM(0x2302u, 9u, GEOM_AXIS, "Joint axes (base frame)", "Joint 3 axis z"),
    GEOM(0x2302u, 10u, GEOM_AXIS, "Joint axes (base frame)", "Joint 4 axis x"),
    GEOM(0x2302u, 11u, GEOM_AXIS, "Joint axes (base frame)", "Joint 4 axis y"),
    GEOM(0x2302u, 12u, GEOM_AXIS, "Joint axes (base frame)", "Joint 4 axis z"),
    GEOM(0x2302u, 13u, GEOM_AXIS, "Joint axes (base frame)", "Joint 5 axis x"),
    GEOM(0x2302u, 14u, GEOM_AXIS, "Joint axes (base frame)", "Joint 5 axis y"),
    GEOM(0x2302u, 15u, GEOM_AXIS, "Joint axes (base frame)", "Joint 5 axis z"),
    GEOM(0x2302u, 16u, GEOM_AXIS, "Joint axes (base frame)", "Joint 6 axis x"),
    GEOM(0x2302u, 17u, GEOM_AXIS, "Joint axes (base frame)", "Joint 6 axis y"),
    GEOM(0x2302u, 18u, GEOM_AXIS, "Joint axes (base frame)", "Joint 6 axis z"),
    {0x2303u, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     18u NAMES("Joint points (base frame)", "Number of entries")},
    GEOM(0x2303u, 1u, GEOM_POINT, "Joint points (base frame)", "Joint 1 point x (m)"),
    GEOM(0x2303u, 2u, GEOM_POINT, "Joint points (base frame)", "Joint 1 point y (m)"),
    GEOM(0x2303u, 3u, GEOM_POINT, "Joint points (base frame)", "Joint 1 point z (m)"),
    GEOM(0x2303u, 4u, GEOM_POINT, "Joint points (base frame)", "Joint 2 point x (m)"),
    GEOM(0x2303u, 5u, GEOM_POINT, "Joint points (base frame)", "Joint 2 point y (m)"),
    GEOM(0x2303u, 6u, GEOM_POINT, "Joint points (base frame)", "Joint 2 point z (m)"),
    GEOM(0x2303u, 7u, GEOM_POINT, "Joint points (base frame)", "Joint 3 point x (m)"),
    GEOM(0x2303u, 8u, GEOM_POINT, "Joint points (base frame)", "Joint 3 point y (m)"),
    GEOM(0x2303u, 9u, GEOM_POINT, "Joint points (base frame)", "Joint 3 point z (m)"),
    GEOM(0x2303u, 10u, GEOM_POINT, "Joint points (base frame)", "Joint 4 point x (m)"),
    GEOM(0x2303u, 11u, GEOM_POINT, "Joint points (base frame)", "Joint 4 point y (m)"),
    GEOM(0x2303u, 12u, GEOM_POINT, "Joint points (base frame)", "Joint 4 point z (m)"),
    GEOM(0x2303u, 13u, GEOM_POINT, "Joint points (base frame)", "Joint 5 point x (m)"),
    GEOM(0x2303u, 14u, GEOM_POINT, "Joint points (base frame)", "Joint 5 point y (m)"),
    GEOM(0x2303u, 15u, GEOM_POINT, "Joint points (base frame)", "Joint 5 point z (m)"),
    GEOM(0x2303u, 16u, GEOM_POINT, "Joint points (base frame)", "Joint 6 point x (m)"),
    GEOM(0x2303u, 17u, GEOM_POINT, "Joint points (base frame)", "Joint 6 point y (m)"),
    GEOM(0x2303u, 18u, GEOM_POINT, "Joint points (base frame)", "Joint 6 point z (m)"),
    {0x2304u, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     9u NAMES("Tool rotation (TCP at zero joint values, base frame)", "Number of entries")},
    GEOM(0x2304u, 1u, GEOM_TOOL_ROT, "Tool rotation (TCP at zero joint values, base frame)",
         "Row 1 column 1"),
    GEOM(0x2304u, 2u, GEOM_TOOL_ROT, "Tool rotation (TCP at zero joint values, base frame)",
         "Row 1 column 2"),
    GEOM(0x2304u, 3u, GEOM_TOOL_ROT, "Tool rotation (TCP at zero joint values, base frame)",
         "Row 1 column 3"),
    GEOM(0x2304u, 4u, GEOM_TOOL_ROT, "Tool rotation (TCP at zero joint values, base frame)",
         "Row 2 column 1"),
    GEOM(0x2304u, 5u, GEOM_TOOL_ROT, "Tool rotation (TCP at zero joint values, base frame)",
         "Row 2 column 2"),
    GEOM(0x2304u, 6u, GEOM_TOOL_ROT, "Tool rotation (TCP at zero joint values, base frame)",
         "Row 2 column 3"),
    GEOM(0x2304u, 7u, GEOM_TOOL_ROT, "Tool rotation (TCP at zero joint values, base frame)",
         "Row 3 column 1"),
    GEOM(0x2304u, 8u, GEOM_TOOL_ROT, "Tool rotation (TCP at zero joint values, base frame)",
         "Row 3 column 2"),
    GEOM(0x2304u, 9u, GEOM_TOOL_ROT, "Tool rotation (TCP at zero joint values, base frame)",
         "Row 3 column 3"),
    {0x2305u, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     3u NAMES("Tool position (TCP at zero joint values, base frame)", "Number of entries")},
    GEOM(0x2305u, 1u, GEOM_TOOL_POS, "Tool position (TCP at zero joint values, base frame)",
         "x (m)"),
    GEOM(0x2305u, 2u, GEOM_TOOL_POS, "Tool position (TCP at zero joint values, base frame)",
         "y (m)"),
    GEOM(0x2305u, 3u, GEOM_TOOL_POS, "Tool position (TCP at zero joint values, base frame)",
         "z (m)"),
    {0x2306u, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     9u NAMES("Mount rotation (world from base)", "Number of entries")},
    GEOM(0x2306u, 1u, GEOM_MOUNT_ROT, "Mount rotation (world from base)", "Row 1 column 1"),
    GEOM(0x2306u, 2u, GEOM_MOUNT_ROT, "Mount rotation (world from base)", "Row 1 column 2"),
    GEOM(0x2306u, 3u, GEOM_MOUNT_ROT, "Mount rotation (world from base)", "Row 1 column 3"),
    GEOM(0x2306u, 4u, GEOM_MOUNT_ROT, "Mount rotation (world from base)", "Row 2 column 1"),
    GEOM(0x2306u, 5u, GEOM_MOUNT_ROT, "Mount rotation (world from base)", "Row 2 column 2"),
    GEOM(0x2306u, 6u, GEOM_MOUNT_ROT, "Mount rotation (world from base)", "Row 2 column 3"),
    GEOM(0x2306u, 7u, GEOM_MOUNT_ROT, "Mount rotation (world from base)", "Row 3 column 1"),
    GEOM(0x2306u, 8u, GEOM_MOUNT_ROT, "Mount rotation (world from base)", "Row 3 column 2"),
    GEOM(0x2306u, 9u, GEOM_MOUNT_ROT, "Mount rotation (world from base)", "Row 3 column 3"),
    {0x2307u, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     3u NAMES("Mount position (world from base)", "Number of entries")},
    GEOM(0x2307u, 1u, GEOM_MOUNT_POS, "Mount position (world from base)", "x (m)"),
    GEOM(0x2307u, 2u, GEOM_MOUNT_POS, "Mount position (world from base)", "y (m)"),
    GEOM(0x2307u, 3u, GEOM_MOUNT_POS, "Mount position (world from base)", "z (m)"),
    {0x2308u, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     6u NAMES("Joint lower limits", "Number of joints")},
    GEOM(0x2308u, 1u, GEOM_Q_MIN, "Joint lower limits", "Joint 1 (rad)"),
    GEOM(0x2308u, 2u, GEOM_Q_MIN, "Joint lower limits", "Joint 2 (rad)"),
    GEOM(0x2308u, 3u, GEOM_Q_MIN, "Joint lower limits", "Joint 3 (rad, m)"),
    GEOM(0x2308u, 4u, GEOM_Q_MIN, "Joint lower limits", "Joint 4 (rad)"),
    GEOM(0x2308u, 5u, GEOM_Q_MIN, "Joint lower limits", "Joint 5 (rad)"),
    GEOM(0x2308u, 6u, GEOM_Q_MIN, "Joint lower limits", "Joint 6 (rad)"),
    {0x2309u, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     6u NAMES("Joint upper limits", "Number of joints")},
    GEOM(0x2309u, 1u, GEOM_Q_MAX, "Joint upper limits", "Joint 1 (rad)"),
    GEOM(0x2309u, 2u, GEOM_Q_MAX, "Joint upper limits", "Joint 2 (rad)"),
    GEOM(0x2309u, 3u, GEOM_Q_MAX, "Joint upper limits", "Joint 3 (rad, m)"),
    GEOM(0x2309u, 4u, GEOM_Q_MAX, "Joint upper limits", "Joint 4 (rad)"),
    GEOM(0x2309u, 5u, GEOM_Q_MAX, "Joint upper limits", "Joint 5 (rad)"),
    GEOM(0x2309u, 6u, GEOM_Q_MAX, "Joint upper limits", "Joint 6 (rad)"),
    {0x230Au, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     6u NAMES("Robot joint speed limits", "Number of joints")},
    GEOM(0x230Au, 1u, GEOM_SPEED, "Robot joint speed limits", "Joint 1 (rad/s)"),
    GEOM(0x230Au, 2u, GEOM_SPEED, "Robot joint speed limits", "Joint 2 (rad/s)"),
    GEOM(0x230Au, 3u, GEOM_SPEED, "Robot joint speed limits", "Joint 3 (rad/s, m/s)"),
    GEOM(0x230Au, 4u, GEOM_SPEED, "Robot joint speed limits", "Joint 4 (rad/s)"),
    GEOM(0x230Au, 5u, GEOM_SPEED, "Robot joint speed limits", "Joint 5 (rad/s)"),
    GEOM(0x230Au, 6u, GEOM_SPEED, "Robot joint speed limits", "Joint 6 (rad/s)"),
    {0x230Bu, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     6u NAMES("Robot joint acceleration limits (0: speed over 0.1 s)", "Number of joints")},
    GEOM(0x230Bu, 1u, GEOM_ACCEL, "Robot joint acceleration limits (0: speed over 0.1 s)",
         "Joint 1 (rad/s2)"),
    GEOM(0x230Bu, 2u, GEOM_ACCEL, "Robot joint acceleration limits (0: speed over 0.1 s)",
         "Joint 2 (rad/s2)"),
    GEOM(0x230Bu, 3u, GEOM_ACCEL, "Robot joint acceleration limits (0: speed over 0.1 s)",
         "Joint 3 (rad/s2, m/s2)"),
    GEOM(0x230Bu, 4u, GEOM_ACCEL, "Robot joint acceleration limits (0: speed over 0.1 s)",
         "Joint 4 (rad/s2)"),
    GEOM(0x230Bu, 5u, GEOM_ACCEL, "Robot joint acceleration limits (0: speed over 0.1 s)",
         "Joint 5 (rad/s2)"),
    GEOM(0x230Bu, 6u, GEOM_ACCEL, "Robot joint acceleration limits (0: speed over 0.1 s)",
         "Joint 6 (rad/s2)"),
    {0x230Cu, 0u, A, U8, RO_CONST, F_ARRAY_COUNT, 0,
     6u NAMES("Robot joint jerk limits (0: acceleration over 0.01 s)", "Number of joints")},
    GEOM(0x230Cu, 1u, GEOM_JERK, "Robot joint jerk limits (0: acceleration over 0.01 s)",
         "Joint 1 (rad/s3)"),
    GEOM(0x230Cu, 2u, GEOM_JERK, "Robot joint jerk limits (0: acceleration over 0.01 s)",
         "Joint 2 (rad/s3)"),
    GEOM(0x230Cu, 3u, GEOM_JERK, "Robot joint jerk limits (0: acceleration over 0.01 s)",
         "Joint 3 (rad/s3, m/s3)"),
    GEOM(0x230Cu, 4u, GEOM_JERK, "Robot joint jerk limits (0: acceleration over 0.01 s)",
         "Joint 4 (rad/s3)"),
    GEOM(0x230Cu, 5u, GEOM_JERK, "Robot joint jerk limits (0: acceleration over 0.01 s)",
         "Joint 5 (rad/s3)"),
    GEOM(0x230Cu, 6u, GEOM_JERK, "Robot joint jerk limits (0: acceleration over 0.01 s)",
         "Joint 6 (rad/s3)"),
    /* the force sensor and its guard (force.h; 0 is off), the tare, and the hybrid law */
    {0x2400u, 0u, REC, U8, RO_CONST, F_ARRAY_COUNT, 0,
     12u NAMES("Force settings", "Highest sub-index supported")},
    {0x2400u, 1u, REC, F32, SETS, F_FORCE, ALL NAMES("Force settings", "Tool mass (kg)")},
    {0x2400u, 2u, REC, F32, SETS, F_FORCE,
     ALL NAMES("Force settings", "Tool centre of mass x (m)")},
    {0x2400u, 3u, REC, F32, SETS, F_FORCE,
     ALL NAMES("Force settings", "Tool centre of mass y (m)")},
    {0x2400u, 4u, REC, F32, SETS, F_FORCE,
     ALL NAMES("Force settings", "Tool centre of mass z (m)")},
    {0x2400u, 5u, REC, F32, SETS, F_FORCE, ALL NAMES("Force settings", "Filter cut-off (Hz)")},
    {0x2400u, 6u, REC, F32, SETS, F_FORCE, ALL NAMES("Force settings", "Force limit (N)")},
    {0x2400u, 7u, REC, F32, SETS, F_FORCE, ALL NAMES("Force settings", "Torque limit (N m)")},
    {0x2400u, 8u, REC, F32, SETS, F_FORCE, ALL NAMES("Force settings", "Force rate limit (N/s)")},
    {0x2400u, 9u, REC, F32, SETS, F_FORCE, ALL NAMES("Force settings", "Force saturation (N)")},
    {0x2400u, 10u, REC, F32, SETS, F_FORCE, ALL NAMES("Force settings", "Torque saturation (N m)")},
    {0x2400u, 11u, REC, F32, SETS, F_FORCE,
     ALL NAMES("Force settings", "Force jump per sample (N)")},
    {0x2400u, 12u, REC, U32, SETS, F_FORCE_FROZEN, 0,
     1000u NAMES("Force settings", "Frozen reading (samples)")},
    {0x2401u, 0u, V, U32, RW, F_FORCE_TARE, LSVD_FORCE_TARE,
     LSVD_FORCE_TARE NAMES("Force tare", "Force tare (write 0x65726174, tare)")},
    {0x2402u, 0u, REC, U8, RO_CONST, F_ARRAY_COUNT, 0,
     11u NAMES("Hybrid force control", "Highest sub-index supported")},
    {0x2402u, 1u, REC, U8, SETS, F_HYBRID_SELECT, 0,
     7u NAMES("Hybrid force control", "Force-controlled axes (bits x, y, z)")},
    {0x2402u, 2u, REC, U8, SETS, F_HYBRID_FRAME, 0,
     1u NAMES("Hybrid force control", "Task frame (0 tool, 1 world)")},
    {0x2402u, 3u, REC, F32, SETS, F_HYBRID, ALL NAMES("Hybrid force control", "Setpoint x (N)")},
    {0x2402u, 4u, REC, F32, SETS, F_HYBRID, ALL NAMES("Hybrid force control", "Setpoint y (N)")},
    {0x2402u, 5u, REC, F32, SETS, F_HYBRID, ALL NAMES("Hybrid force control", "Setpoint z (N)")},
    {0x2402u, 6u, REC, F32, SETS, F_HYBRID,
     ALL NAMES("Hybrid force control", "Admittance K_f (m/(N s))")},
    {0x2402u, 7u, REC, F32, SETS, F_HYBRID,
     ALL NAMES("Hybrid force control", "Largest surface stiffness (N/m)")},
    {0x2402u, 8u, REC, F32, SETS, F_HYBRID,
     ALL NAMES("Hybrid force control", "Approach speed (m/s)")},
    {0x2402u, 9u, REC, F32, SETS, F_HYBRID, ALL NAMES("Hybrid force control", "Contact force (N)")},
    {0x2402u, 10u, REC, F32, SETS, F_HYBRID,
     ALL NAMES("Hybrid force control", "Release force (N)")},
    {0x2402u, 11u, REC, U32, SETS, F_HYBRID_RELEASE, 0,
     1000u NAMES("Hybrid force control", "Release after (samples)")},
};

size_t lsvd_od_count(void)
{
    return sizeof table / sizeof table[0];
}

const lsvd_od_entry *lsvd_od_at(size_t i)
{
    return i < lsvd_od_count() ? &table[i] : NULL;
}

const lsvd_od_entry *lsvd_od_find(uint16_t index, uint8_t sub, uint32_t *abort)
{
    size_t i;
    bool index_seen = false;
    for (i = 0; i < lsvd_od_count(); ++i) {
        if (table[i].index == index) {
            index_seen = true;
            if (table[i].sub == sub) {
                return &table[i];
            }
        }
    }
    if (abort != NULL) {
        *abort = index_seen ? LSVD_SDO_ABORT_NO_SUBINDEX : LSVD_SDO_ABORT_NO_OBJECT;
    }
    return NULL;
}

size_t lsvd_od_type_size(uint16_t type)
{
    switch (type) {
    case LSVD_OD_BOOLEAN:
    case LSVD_OD_INTEGER8:
    case LSVD_OD_UNSIGNED8:
        return 1u;
    case LSVD_OD_INTEGER16:
    case LSVD_OD_UNSIGNED16:
        return 2u;
    case LSVD_OD_INTEGER32:
    case LSVD_OD_UNSIGNED32:
    case LSVD_OD_REAL32:
        return 4u;
    default:
        return 0u; /* strings: their length */
    }
}

static void put_le(uint8_t *data, uint32_t v, size_t n)
{
    size_t i;
    for (i = 0; i < n; ++i) {
        data[i] = (uint8_t)(v >> (8u * i));
    }
}

static uint32_t get_le(const uint8_t *data, size_t n)
{
    uint32_t v = 0u;
    size_t i;
    for (i = 0; i < n; ++i) {
        v |= (uint32_t)data[i] << (8u * i);
    }
    return v;
}

uint32_t lsvd_od_read(const lsvd_od *od, uint16_t index, uint8_t sub, uint8_t *data, size_t cap,
                      size_t *len)
{
    uint32_t abort = 0u;
    const lsvd_od_entry *e = lsvd_od_find(index, sub, &abort);
    size_t size;
    if (e == NULL) {
        return abort; /* every entry may be read: none is write-only */
    }
    if (e->type == LSVD_OD_VISIBLE_STRING) {
        const char *text = od->text(od->ctx, e);
        size = strlen(text);
        size = size > LSVD_OD_MAX_BYTES ? LSVD_OD_MAX_BYTES : size;
        if (size > cap) {
            return LSVD_SDO_ABORT_GENERAL;
        }
        memcpy(data, text, size);
    } else {
        size = lsvd_od_type_size(e->type);
        if (size > cap) {
            return LSVD_SDO_ABORT_GENERAL;
        }
        put_le(data, od->value(od->ctx, e), size);
    }
    *len = size;
    return 0u;
}

uint32_t lsvd_od_write(const lsvd_od *od, uint16_t index, uint8_t sub, const uint8_t *data,
                       size_t len)
{
    uint32_t abort = 0u;
    const lsvd_od_entry *e = lsvd_od_find(index, sub, &abort);
    uint32_t raw;
    if (e == NULL) {
        return abort;
    }
    if (e->flags & LSVD_OD_RXPDO) {
        return LSVD_SDO_ABORT_STATE; /* a target object: only its RPDO writes it */
    }
    if (!(e->flags & LSVD_OD_WRITE)) {
        return LSVD_SDO_ABORT_READ_ONLY;
    }
    if (len != lsvd_od_type_size(e->type)) {
        return LSVD_SDO_ABORT_LENGTH;
    }
    if ((e->flags & LSVD_OD_PREOP) && od->operational) {
        return LSVD_SDO_ABORT_STATE;
    }
    raw = get_le(data, len);
    if (e->type != LSVD_OD_REAL32 && (int64_t)raw < (int64_t)e->low) {
        return LSVD_SDO_ABORT_LOW;
    }
    if (e->type != LSVD_OD_REAL32 && raw > e->high) {
        return LSVD_SDO_ABORT_HIGH;
    }
    return od->store(od->ctx, e, raw);
}
