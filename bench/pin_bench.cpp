// pin_bench.cpp: Pinocchio's kinematics with an LU solve against the firmware's lsvd_solve(), on
// one real arm read from its URDF, in one process.
//
// Both sides solve J(q) qdot = xdot for the same configurations and tool twists (IN.bin, as
// bench.c: N records of 12 doubles, q then xdot = [v; w] of the tip frame's origin in the base
// frame). Pinocchio (double) reads the URDF with urdfdom, computes the tip frame's Jacobian in
// LOCAL_WORLD_ALIGNED ([v; w] at the frame's origin, base axes) and solves with Eigen's
// partial-pivot LU of the 6x6 matrix, fixed-size and allocation-free. The firmware (its double
// build) runs lsvd_solve() (solve.h: the structured kinematics and the local SVD inverse) on the
// robot lsvd_robot_from_joints() builds from ROBOT.bin, the importer's reading of the same URDF
// (host/lsvd/tools/arm_bench.py writes it: the 62 doubles of a "joints" lsvd.Robot's params, the
// structure, the prismatic mask, 18 axis and 18 point values, the tool's rotation and position,
// the mount's). Outside the singular regions both give J^-1 xdot.
//
//   pin-bench URDF TIP ROBOT.bin IN.bin EPS OUT_PREFIX
//
// prints one JSON line and writes OUT_PREFIX.NAME.bin, each row's joint rates (N x 6 doubles).
// The cycle counter (its overhead subtracted) times BLOCK consecutive calls, on consecutive
// records, per sample, and a sample's time per call is its BLOCK-th: a virtual machine's counter
// may advance in steps of tens of cycles (the JSON's counter_resolution_cycles, the smallest
// positive difference of two readings), about as long as a lsvd_solve() call, which one call per
// sample would round to a step. N must be a multiple of BLOCK. Rows:
//   lsvd_from_q          lsvd_solve(robot, q, xdot, EPS, LSVD_METHOD_LSVD)
//   pin_frame_jacobian   computeFrameJacobian() (the placements up to the frame, its Jacobian),
//                        then the LU solve
//   pin_joint_jacobians  computeJointJacobians() (forward kinematics and every joint's
//                        Jacobian), getFrameJacobian(), then the LU solve
// Then the three in chunks of PAIR_CHUNK configurations, one chunk of each in turn (the order
// rotating from group to group): a group lasts a few milliseconds, so its chunks ran at one speed
// of this shared machine, and each Pinocchio row's speed ratio is the median (p10, p90) over the
// groups of its chunk's median over lsvd's.
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <Eigen/LU>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

extern "C" {
#include "cycles.h"
#include "lsvd/robot.h"
#include "lsvd/solve.h"
}

namespace
{

constexpr size_t PAIR_CHUNK = 2000;
constexpr size_t BLOCK = 16; // calls per timed sample; PAIR_CHUNK is a multiple
constexpr int ROWS = 3;
const char *const NAMES[ROWS] = {"lsvd_from_q", "pin_frame_jacobian", "pin_joint_jacobians"};

using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

struct Timer {
    double hz = 1.0;
    double overhead = 0.0;
    double resolution = 0.0; // the smallest positive difference of two readings, cycles
    double ns(uint64_t c) const
    {
        return std::max(0.0, double(c) - overhead) * 1e9 / hz;
    }
};

struct Pinocchio {
    pinocchio::Model model;
    pinocchio::Data data;
    pinocchio::FrameIndex frame = 0;
    Mat6 J = Mat6::Zero();
    Eigen::PartialPivLU<Mat6> lu{6};
};

struct Arm {
    lsvd_robot robot;
    double eps;
    Pinocchio pin;
};

// One row's call on one record (q, then xdot): qd, the joint rates, which the callers keep (and
// the rows write out), so that the compiler cannot drop the work.
void solve(Arm &arm, int row, const double *rec, double *qd)
{
    if (row == 0) {
        lsvd_solve(&arm.robot, rec, rec + 6, arm.eps, LSVD_METHOD_LSVD, qd);
        return;
    }
    Pinocchio &p = arm.pin;
    const Eigen::Map<const Vec6> q(rec);
    const Eigen::Map<const Vec6> x(rec + 6);
    if (row == 1) {
        pinocchio::computeFrameJacobian(p.model, p.data, q, p.frame, pinocchio::LOCAL_WORLD_ALIGNED,
                                        p.J);
    } else {
        pinocchio::computeJointJacobians(p.model, p.data, q);
        pinocchio::getFrameJacobian(p.model, p.data, p.frame, pinocchio::LOCAL_WORLD_ALIGNED, p.J);
    }
    p.lu.compute(p.J);
    Eigen::Map<Vec6> out(qd);
    out = p.lu.solve(x);
}

double pct(std::vector<double> v, double p)
{
    std::sort(v.begin(), v.end());
    size_t k = size_t(p * double(v.size()));
    return v[std::min(k, v.size() - 1)];
}

// The calls of records [k, k + BLOCK) on one row, timed as one sample: ns per call. out, 6 x
// BLOCK joint rates.
double time_block(Arm &arm, int row, const double *rec, const Timer &t, double *out)
{
    const uint64_t c0 = cycles_now();
    for (size_t i = 0; i < BLOCK; ++i) {
        solve(arm, row, rec + 12 * i, out + 6 * i);
    }
    return t.ns(cycles_now() - c0) / double(BLOCK);
}

// Every record through one row, BLOCK calls a sample; its joint rates to out (N x 6).
void time_row(Arm &arm, int row, const std::vector<double> &in, size_t n, const Timer &t,
              std::vector<double> &out, bool first)
{
    std::vector<double> ns(n / BLOCK);
    double sum = 0.0;
    for (size_t b = 0; b < ns.size(); ++b) {
        ns[b] = time_block(arm, row, &in[12 * BLOCK * b], t, &out[6 * BLOCK * b]);
        sum += ns[b];
    }
    std::printf("%s\"%s\": {\"ns_median\": %.2f, \"ns_p99\": %.2f, \"ns_max\": %.2f, "
                "\"ns_mean\": %.2f, \"samples\": %zu, \"n\": %zu}",
                first ? "" : ", ", NAMES[row], pct(ns, 0.5), pct(ns, 0.99), pct(ns, 1.0),
                sum / double(ns.size()), ns.size(), ns.size() * BLOCK);
}

// The rows in groups of one chunk each (see the header); prints ", \"pairs\": {...}".
void time_groups(Arm &arm, const std::vector<double> &in, size_t n, const Timer &t)
{
    const size_t groups = n / PAIR_CHUNK;
    std::vector<double> ratio[ROWS];
    std::vector<double> ns(PAIR_CHUNK / BLOCK);
    double qd[6 * BLOCK];
    for (size_t g = 0; g < groups; ++g) {
        double p50[ROWS];
        for (int turn = 0; turn < ROWS; ++turn) {
            const int row = int((g + size_t(turn)) % ROWS);
            for (size_t b = 0; b < ns.size(); ++b) {
                ns[b] = time_block(arm, row, &in[12 * (g * PAIR_CHUNK + b * BLOCK)], t, qd);
            }
            p50[row] = pct(ns, 0.5);
        }
        for (int row = 1; row < ROWS; ++row) {
            ratio[row].push_back(p50[0] > 0.0 ? p50[row] / p50[0] : 0.0);
        }
    }
    std::printf(", \"pairs\": {\"chunk\": %zu, \"groups\": %zu", PAIR_CHUNK, groups);
    for (int row = 1; row < ROWS && groups > 0; ++row) {
        std::printf(", \"%s\": {\"ratio\": %.4f, \"ratio_p10\": %.4f, \"ratio_p90\": %.4f}",
                    NAMES[row], pct(ratio[row], 0.5), pct(ratio[row], 0.1), pct(ratio[row], 0.9));
    }
    std::printf("}");
}

bool read_doubles(const char *path, std::vector<double> &out)
{
    FILE *f = std::fopen(path, "rb");
    if (f == nullptr) {
        return false;
    }
    std::fseek(f, 0, SEEK_END);
    const long size = std::ftell(f);
    std::fseek(f, 0, SEEK_SET);
    out.resize(size_t(size) / sizeof(double));
    const bool ok = std::fread(out.data(), sizeof(double), out.size(), f) == out.size();
    std::fclose(f);
    return ok;
}

// The firmware's robot from ROBOT.bin's 62 values (see the header); 0 or the firmware's code.
int build_robot(const std::vector<double> &p, lsvd_robot *robot)
{
    if (p.size() != 62) {
        return LSVD_ERR_ARGUMENT;
    }
    return lsvd_robot_from_joints(robot, lsvd_structure(int(p[0])), uint8_t(int(p[1])), &p[2],
                                  &p[20], &p[38], &p[47], &p[50], &p[59]);
}

Timer calibrate()
{
    Timer t;
    t.hz = cycles_calibrate();
    std::vector<double> e(2001);
    for (double &v : e) {
        const uint64_t a = cycles_now();
        v = double(cycles_now() - a);
    }
    t.overhead = pct(e, 0.5);
    for (const double v : e) {
        if (v > 0.0 && (t.resolution == 0.0 || v < t.resolution)) {
            t.resolution = v;
        }
    }
    return t;
}

} // namespace

int main(int argc, char **argv)
{
    if (argc != 7) {
        std::fprintf(stderr, "usage: pin-bench URDF TIP ROBOT.bin IN.bin EPS OUT_PREFIX\n");
        return 2;
    }
    static Arm arm;
    std::vector<double> params;
    std::vector<double> in;
    if (!read_doubles(argv[3], params) || build_robot(params, &arm.robot) != 0 ||
        !read_doubles(argv[4], in)) {
        std::fprintf(stderr, "pin-bench: cannot read %s or %s, or the firmware refused the robot\n",
                     argv[3], argv[4]);
        return 2;
    }
    arm.eps = std::atof(argv[5]);
    pinocchio::urdf::buildModel(argv[1], arm.pin.model);
    arm.pin.data = pinocchio::Data(arm.pin.model);
    arm.pin.frame = arm.pin.model.getFrameId(argv[2]);
    if (arm.pin.model.nq != 6 || arm.pin.model.nv != 6 ||
        arm.pin.frame >= arm.pin.model.frames.size()) {
        std::fprintf(stderr, "pin-bench: %s has no frame %s or not six one-value joints\n", argv[1],
                     argv[2]);
        return 2;
    }
    const size_t n = in.size() / 12;
    if (n == 0 || n % BLOCK != 0) {
        std::fprintf(stderr, "pin-bench: %zu records, not a positive multiple of %zu\n", n, BLOCK);
        return 2;
    }
    const Timer t = calibrate();
    std::vector<double> out(6 * n);
    std::printf("{\"n\": %zu, \"block\": %zu, \"counter_hz\": %.0f, \"overhead_cycles\": %.1f, "
                "\"counter_resolution_cycles\": %.1f, \"solvers\": {",
                n, BLOCK, t.hz, t.overhead, t.resolution);
    for (int row = 0; row < ROWS; ++row) {
        time_row(arm, row, in, n, t, out, row == 0);
        const std::string path = std::string(argv[6]) + "." + NAMES[row] + ".bin";
        FILE *f = std::fopen(path.c_str(), "wb");
        if (f == nullptr || std::fwrite(out.data(), sizeof(double), out.size(), f) != out.size()) {
            std::fprintf(stderr, "pin-bench: cannot write %s\n", path.c_str());
            return 2;
        }
        std::fclose(f);
    }
    std::printf("}");
    time_groups(arm, in, n, t);
    std::printf("}\n");
    return 0;
}
