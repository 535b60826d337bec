// kdl_bench.cpp: Orocos KDL's velocity IK solvers on the same robot geometry as the firmware.
//
// The KDL chain is built from the firmware's own robot model (the double build): one segment per
// joint whose joint has the robot's axis through its point at q = 0 (all in the base frame, so
// every segment's tip is the identity), the last segment ending at the tool frame at q = 0 --
// the product of exponentials of robot.h. Usage: kdl-bench ROBOT IN.bin OUT_PREFIX (see bench.c).
#include <kdl/chain.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>
#include <kdl/chainiksolvervel_wdls.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <vector>

extern "C" {
#include "cycles.h"
#include "lsvd/robot.h"
}

static KDL::Chain chain_of(const lsvd_robot &r)
{
    KDL::Chain chain;
    for (int i = 0; i < 6; ++i) {
        const KDL::Vector origin(r.point[i][0], r.point[i][1], r.point[i][2]);
        const KDL::Vector axis(r.axis[i][0], r.axis[i][1], r.axis[i][2]);
        const bool prismatic = (r.prismatic >> i) & 1u;
        KDL::Joint j("j", origin, axis, prismatic ? KDL::Joint::TransAxis : KDL::Joint::RotAxis);
        KDL::Frame tip = KDL::Frame::Identity();
        if (i == 5) {
            tip = KDL::Frame(
                KDL::Rotation(r.tool_rotation[0][0], r.tool_rotation[0][1], r.tool_rotation[0][2],
                              r.tool_rotation[1][0], r.tool_rotation[1][1], r.tool_rotation[1][2],
                              r.tool_rotation[2][0], r.tool_rotation[2][1], r.tool_rotation[2][2]),
                KDL::Vector(r.tool_position[0], r.tool_position[1], r.tool_position[2]));
        }
        chain.addSegment(KDL::Segment(j, tip));
    }
    return chain;
}

template <class Solver>
static void run(const char *name, Solver &solver, const std::vector<double> &in, size_t n,
                double hz, double overhead, const char *prefix, bool first)
{
    std::vector<double> ns(n), out(6 * n);
    KDL::JntArray q(6), qd(6);
    for (size_t k = 0; k < n; ++k) {
        for (int i = 0; i < 6; ++i)
            q(i) = in[12 * k + i];
        const double *x = &in[12 * k + 6];
        const KDL::Twist tw(KDL::Vector(x[0], x[1], x[2]), KDL::Vector(x[3], x[4], x[5]));
        const uint64_t c0 = cycles_now();
        solver.CartToJnt(q, tw, qd);
        const uint64_t c1 = cycles_now();
        ns[k] = std::max(0.0, double(c1 - c0) - overhead) * 1e9 / hz;
        for (int i = 0; i < 6; ++i)
            out[6 * k + i] = qd(i);
    }
    char path[512];
    std::snprintf(path, sizeof path, "%s.%s.bin", prefix, name);
    FILE *f = std::fopen(path, "wb");
    std::fwrite(out.data(), sizeof(double), out.size(), f);
    std::fclose(f);
    double sum = 0;
    for (double v : ns)
        sum += v;
    std::sort(ns.begin(), ns.end());
    std::printf("%s\"%s\": {\"ns_median\": %.2f, \"ns_p99\": %.2f, \"ns_max\": %.2f, "
                "\"ns_mean\": %.2f, \"n\": %zu}",
                first ? "" : ", ", name, ns[n / 2], ns[size_t(0.99 * double(n))], ns[n - 1],
                sum / double(n), n);
}

int main(int argc, char **argv)
{
    lsvd_robot robot;
    if (argc != 4 || lsvd_robot_preset(&robot, argv[1]) != 0) {
        std::fprintf(stderr, "usage: kdl-bench ROBOT IN.bin OUT_PREFIX\n");
        return 2;
    }
    FILE *f = std::fopen(argv[2], "rb");
    if (!f)
        return 2;
    std::fseek(f, 0, SEEK_END);
    const long size = std::ftell(f);
    std::fseek(f, 0, SEEK_SET);
    std::vector<double> in(size_t(size) / sizeof(double));
    if (std::fread(in.data(), 1, size_t(size), f) != size_t(size))
        return 2;
    std::fclose(f);
    const size_t n = in.size() / 12;
    const double hz = cycles_calibrate();
    std::vector<double> e(2001);
    for (double &v : e) {
        const uint64_t a = cycles_now();
        v = double(cycles_now() - a);
    }
    std::sort(e.begin(), e.end());
    KDL::Chain chain = chain_of(robot);
    KDL::ChainIkSolverVel_pinv pinv(chain);
    KDL::ChainIkSolverVel_wdls wdls(chain);
    // its defaults, eps 1e-5 and lambda 0, make it an undamped pseudo-inverse: set both as its
    // users do, to the values of make compare's wdls-kdl row (bench.c's wdls_kdl: the same)
    wdls.setEps(0.04);
    wdls.setLambda(0.04);
    std::printf("{\"solvers\": {");
    run("kdl_pinv", pinv, in, n, hz, e[1000], argv[3], true);
    run("kdl_wdls", wdls, in, n, hz, e[1000], argv[3], false);
    std::printf("}}\n");
    return 0;
}
