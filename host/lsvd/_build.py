"""The cffi extension modules ``lsvd._kernel_f32`` and ``lsvd._kernel_f64``: the firmware's C
sources (firmware/src) compiled at each precision with the binding (_binding.c), so the Python
API runs exactly the code a microcontroller would.

Two ways in: ``make build`` runs this file, which builds both in place (host/lsvd/); and
``pip install .`` builds them through setuptools' cffi integration (``cffi_modules`` in
setup.py names ``ffi_f32`` and ``ffi_f64`` below).
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import cffi

ROOT = Path(__file__).resolve().parents[2]
HERE = Path(__file__).resolve().parent

CDEF = """
typedef struct { ...; } lsvd_robot;
typedef struct { ...; } lsvd_controller;
typedef struct { ...; } lsvd_target_assembler;
typedef struct { ...; } lsvd_node;
typedef struct { ...; } lsvd_pose;
typedef struct { ...; } lsvd_frames;
typedef struct { ...; } lsvd_factors;
int lsvdpy_codec_pack(int kind, int node, const double *values, uint32_t *id, uint8_t *len,
                      uint8_t *data);
int lsvdpy_codec_unpack(int kind, uint32_t id, uint8_t len, const uint8_t *data, double *values);
int lsvdpy_codec_classify(int node, uint32_t id, uint8_t len);
int lsvdpy_codec_signal_count(int kind);
void lsvdpy_assembler_init(lsvd_target_assembler *a);
int lsvdpy_assembler_feed(lsvd_target_assembler *a, int kind, const double *values, double *out);
int lsvdpy_controller_init(lsvd_controller *ctrl, const lsvd_robot *robot, const char *preset,
                           int method, double eps, double gain, double rate_hz, double step_max,
                           int scenario, int timeout_cycles, const double *limits, int clik_order);
int lsvdpy_controller_defaults(const char *preset, double *out);
int lsvdpy_controller_force(lsvd_controller *ctrl, const double *v);
int lsvdpy_controller_tare(lsvd_controller *ctrl);
int lsvdpy_controller_resume(lsvd_controller *ctrl);
void lsvdpy_controller_force_status(const lsvd_controller *ctrl, double *out);
void lsvdpy_controller_missed(lsvd_controller *ctrl, uint32_t periods);
void lsvdpy_controller_stop(lsvd_controller *ctrl);
int lsvdpy_controller_at_rest(const lsvd_controller *ctrl);
int lsvdpy_controller_step(lsvd_controller *ctrl, const double *current, double *next,
                           const double *force);
void lsvdpy_controller_status(const lsvd_controller *ctrl, double *out);
int lsvdpy_controller_set_target(lsvd_controller *ctrl, const double *position,
                                 const double *rotation, const double *velocity);
size_t lsvdpy_od_count(void);
int lsvdpy_od_entry(size_t i, uint16_t *index, uint8_t *sub, uint8_t *object_type, uint16_t *type,
                    uint8_t *flags, int32_t *low, uint32_t *high, const char **object,
                    const char **name);
int lsvdpy_od_default(size_t i, uint8_t *data, size_t cap);
const char *lsvdpy_node_reject_name(unsigned reason);
unsigned lsvdpy_reject_count(void);
int lsvdpy_real_size(void);
void lsvdpy_joint_rate_times(double *accel_time, double *jerk_time);
int lsvdpy_robot_preset(lsvd_robot *robot, const char *name);
int lsvdpy_robot_preset_home(const char *name, double *q_home);
int lsvdpy_robot_pks(lsvd_robot *robot, double l1, double l2, double l3bar, double l5);
int lsvdpy_robot_scara(lsvd_robot *robot, double d1, double l1, double l2, double l5);
int lsvdpy_robot_from_dh(lsvd_robot *robot, const double *d, const double *a, const double *alpha,
                         const double *offset, int prismatic_mask, const double *base,
                         const double *tool);
int lsvdpy_robot_from_joints(lsvd_robot *robot, int structure, int prismatic_mask,
                             const double *axis, const double *point, const double *tool_rotation,
                             const double *tool_position, const double *mount_rotation,
                             const double *mount_position);
int lsvdpy_robot_mount(lsvd_robot *robot, const double *rotation, const double *position);
int lsvdpy_robot_set_limits(lsvd_robot *robot, const double *q_min, const double *q_max,
                            const double *qdot_max, const double *qddot_max,
                            const double *qdddot_max);
void lsvdpy_robot_limits(const lsvd_robot *robot, double *q_min, double *q_max, double *qdot_max,
                         double *qddot_max, double *qdddot_max);
void lsvdpy_robot_geometry(const lsvd_robot *robot, int *structure, int *prismatic, double *axis,
                           double *point, double *tool_rotation, double *tool_position,
                           int *structured, int *mounted, double *mount_rotation,
                           double *mount_position);
const char *lsvdpy_error_text(int code);
int lsvdpy_setting_range(unsigned index, unsigned sub, double *low, double *high, int *open,
                         int *off);
int lsvdpy_robot_structure(const lsvd_robot *robot);
void lsvdpy_forward(const lsvd_robot *robot, size_t n, const double *q, double *T);
void lsvdpy_jacobian(const lsvd_robot *robot, size_t n, const double *q, int which, double *out);
void lsvdpy_jdot_qdot(const lsvd_robot *robot, size_t n, const double *q, const double *qdot,
                      int generic, double *out);
void lsvdpy_solve(const lsvd_robot *robot, size_t n, const double *q, const double *xdot,
                  size_t xdot_stride, double eps, int method, double *qdot, int *status,
                  double *extra);
int lsvdpy_batch_avx2(int use);
void lsvdpy_rotation_log(size_t n, const double *R, double *w, double *theta);
void lsvdpy_ik(const lsvd_robot *robot, size_t n, const double *T, const double *q_near,
               size_t near_stride, double *q, int *flags, int *count, int *status);
"""


def builder(precision: str, relative: bool = False) -> cffi.FFI:
    """The FFI of one precision; `relative`: paths relative to the checkout (what setuptools
    wants in setup.py's directory), else absolute."""
    base = Path(".") if relative else ROOT
    # the object dictionary's names are for the EDS generator (lsvd.eds)
    define = [("LSVD_OD_NAMES", "1")]
    if precision == "f64":
        define.append(("LSVD_REAL_DOUBLE", "1"))
    sources = sorted((ROOT / "firmware" / "src").glob("*.c"))
    ffi = cffi.FFI()
    ffi.cdef(CDEF)
    ffi.set_source(
        f"lsvd._kernel_{precision}",
        '#include "_binding.c"',
        sources=[str(base / p.relative_to(ROOT)) for p in sources],
        include_dirs=[
            str(base / "firmware" / "include"),
            str(base / "firmware" / "src"),  # sincos_reduced.h, for the batch
            str(base / "host" / "lsvd"),
        ],
        define_macros=define,
        extra_compile_args=["-O2", "-std=c99", "-fvisibility=hidden"],
        libraries=["m"],
    )
    return ffi


# for setuptools (setup.py: cffi_modules)
ffi_f32 = builder("f32", relative=True)
ffi_f64 = builder("f64", relative=True)


def build(precision: str) -> Path:
    """Compile one module; returns the path of the shared object placed in host/lsvd/."""
    ffi = builder(precision)
    tmp = ROOT / "build" / f"cffi-{precision}"
    built = Path(ffi.compile(tmpdir=str(tmp), verbose=False))
    target = HERE / built.name
    shutil.copy2(built, target)
    return target


def main() -> int:
    for precision in ("f32", "f64"):
        print(f"built {build(precision).relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
