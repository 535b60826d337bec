/*
 * flops.cpp: counts the flops of the shipped kernel by executing it (`make flops`).
 *
 * The firmware's sources are compiled as C++ with flop_count.hpp force-included (-include), which
 * makes real_t its counting type. For every preset and method the kernel is run on
 * random configurations, biased towards the singular regions so that every branch is taken, and
 * the counts of each step (the paper's C1, C2, C3) are recorded per branch. The table is printed
 * beside the paper's figures (docs/paper.md, flop rules); then the whole control cycle per method
 * and per preset, per phase, its exact cycles, and the flops of each call of the API on every
 * preset; then, for each imported arm given (--arm), its cycle, kinematics and inverse (the
 * arm's robot file, as lsvd.tools.arm's text). The exit status is 1 if any count exceeds the paper's, else 3 if the worst whole
 * control cycle of a preset is above its goal (the goals: cycle_goal()). The last line of output
 * is one JSON object with every figure printed; lsvd.tools.flops (host/lsvd/tools/flops.py) writes the docs from it.
 */
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "arm.h"
#include "lsvd/controller.h"
#include "lsvd/ik.h"
#include "lsvd/pose.h"
#include "lsvd/kinematics.h"
#include "lsvd/lsvd.h"
#include "lsvd/path.h"
#include "lsvd/reference.h"
#include "lsvd/robot.h"
#include "lsvd/servo.h"
#include "lsvd/solve.h"

unsigned long long lsvd_flops = 0;
unsigned long long lsvd_flop_marks[4] = {0, 0, 0, 0};
unsigned long long lsvd_flop_phases[LSVD_PHASES];

namespace
{

struct Counts {
    unsigned long long vw = 0, c1 = 0, c2 = 0, c3 = 0, construction = 0, samples = 0;
    bool varies = false;
    unsigned long long total() const
    {
        return c1 + c2 + c3;
    }
};

uint64_t rng_state = 0x9E3779B97F4A7C15ull;
double uniform(double lo, double hi)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return lo + (hi - lo) * (double)(rng_state >> 11) / 9007199254740992.0;
}

const double PI = 3.14159265358979323846;

/* An angle near 0, near pi, or anywhere, with equal probability. */
double biased_angle()
{
    const double pick = uniform(0.0, 3.0);
    if (pick < 1.0)
        return uniform(-0.35, 0.35);
    if (pick < 2.0)
        return PI + uniform(-0.35, 0.35);
    return uniform(-PI, PI);
}

std::string region_label(int mask)
{
    if (mask == 0)
        return "none";
    std::string s;
    if (mask & LSVD_REGION_SHOULDER)
        s += "shoulder+";
    if (mask & LSVD_REGION_ELBOW)
        s += "elbow+";
    if (mask & LSVD_REGION_WRIST)
        s += "wrist+";
    s.pop_back();
    return s;
}

struct Paper {
    int c1, c2, c3;
    bool given; /* printed by the paper for this branch, or only bounded by its worst case */
};

/* The paper's figure for a branch (docs/paper.md, flop rules); lateral: +2 allowed for the coupling. */
Paper paper_figure(const lsvd_robot &robot, int mask)
{
    const bool elbow = mask & LSVD_REGION_ELBOW;
    const bool wrist = mask & LSVD_REGION_WRIST;
    Paper p;
    if (robot.structure == LSVD_PKS) {
        p.c1 = (elbow ? 25 : 19) + (robot.has_lateral_offset ? 2 : 0);
        p.c2 = 6;
        p.c3 = wrist ? 23 : 22;
        p.given = true;
    } else {
        p.c1 = 17; /* the paper gives SCARA's worst case only */
        p.c2 = 3;
        p.c3 = wrist ? 23 : 22;
        p.given = elbow && wrist;
    }
    return p;
}

} // namespace

namespace
{

/* The flops of lsvd_controller_step over 1120 cycles (8 s) of a preset's default path from its
 * home pose (joint 5 bent by wrist_bend_deg more), with one method and the structured or the
 * generic kinematics: the worst cycle, the mean, and the kinematics and factors alone at the
 * start (lsvd_pose_eval, or lsvd_pose_eval_generic); and the exact cycles among them, whose step
 * met no singular region and no limit. */
struct CycleCount {
    unsigned long long worst, construction;
    double mean;
    double phase_mean[LSVD_PHASES]; /* per phase (LSVD_PHASE_*): the mean and the largest */
    unsigned long long phase_max[LSVD_PHASES];
    int exact;                       /* the exact cycles: how many, */
    unsigned long long exact_median; /* their median (0 without any) */
    unsigned long long exact_max;    /* and the largest */
    /* the largest count up to the end of the joints phase: the cycle without the step's own
     * twist check and the motion's acceleration limit */
    unsigned long long through_joints;
};

/* The same count for a configuration of the controller, from home (rad, m); with press > 0 the
 * sensor reads a constant push of press N against the tool's z. */
CycleCount count_cycles_from(lsvd_controller_config cfg, const real_t home[6],
                             lsvd_ctrl_method method, bool generic, double wrist_bend_deg = 0.0,
                             double press = 0.0)
{
    static lsvd_controller ctrl;
    real_t q[6];
    real_t force[6];
    cfg.method = method;
    cfg.generic_kinematics = generic;
    lsvd_controller_init(&ctrl, &cfg);
    for (int j = 0; j < 6; ++j) {
        q[j] = home[j];
        if (j == 4)
            q[j] = q[j] + real_t(wrist_bend_deg * 0.017453292519943295);
        force[j] = real_t(0.0);
    }
    force[2] = real_t(-press);
    lsvd_pose pose;
    lsvd_flops = 0;
    if (generic) {
        lsvd_pose_eval_generic(&cfg.robot, q, cfg.eps, &pose);
    } else {
        lsvd_pose_eval(&cfg.robot, q, cfg.eps, &pose);
    }
    CycleCount c{0, lsvd_flops, 0.0, {}, {}, 0, 0, 0, 0};
    unsigned long long sum = 0;
    double phase_sum[LSVD_PHASES] = {};
    const int n = 1120;
    unsigned long long exact[n];
    for (int k = 0; k < n; ++k) {
        real_t next[6];
        lsvd_flops = 0;
        /* a mark a fault returned before stays unset: its phase gets none of the cycle's
         * flops, and what the fault path itself did goes to the last phase */
        for (unsigned long long &mark : lsvd_flop_phases)
            mark = ~0ull;
        lsvd_controller_step(&ctrl, q, next, force);
        c.worst = lsvd_flops > c.worst ? lsvd_flops : c.worst;
        if (ctrl.status.fault == LSVD_CTRL_OK && ctrl.status.regions == 0 &&
            ctrl.status.limited == 0u)
            exact[c.exact++] = lsvd_flops;
        sum += lsvd_flops;
        const unsigned long long joints = lsvd_flop_phases[LSVD_PHASE_JOINTS];
        if (joints != ~0ull && joints > c.through_joints)
            c.through_joints = joints;
        unsigned long long before = 0;
        for (int p = 0; p < LSVD_PHASES; ++p) {
            /* the last phase also takes what follows its mark (no flops: copies) */
            unsigned long long end = p == LSVD_PHASES - 1 ? lsvd_flops : lsvd_flop_phases[p];
            end = end == ~0ull ? before : end;
            phase_sum[p] += double(end - before);
            c.phase_max[p] = end - before > c.phase_max[p] ? end - before : c.phase_max[p];
            before = end;
        }
        for (int j = 0; j < 6; ++j)
            q[j] = next[j];
    }
    c.mean = (double)sum / n;
    if (c.exact > 0) {
        std::sort(exact, exact + c.exact);
        c.exact_median = exact[c.exact / 2];
        c.exact_max = exact[c.exact - 1];
    }
    for (int p = 0; p < LSVD_PHASES; ++p)
        c.phase_mean[p] = phase_sum[p] / n;
    return c;
}

/* The force-controlled cycle (force.h): the guard on, the tool's gravity removed, the tool's z
 * force-controlled at 10 N and in contact (the sensor reads that push). */
void force_controlled(lsvd_controller_config &cfg)
{
    cfg.force.tool_mass = real_t(1.0);
    cfg.force.tool_com[2] = real_t(0.05);
    cfg.force.force_max = real_t(100.0);
    cfg.force.torque_max = real_t(10.0);
    cfg.force.rate_max = real_t(1e4);
    cfg.hybrid.select = 4u;
    cfg.hybrid.setpoint[2] = real_t(10.0);
    cfg.hybrid.gain = real_t(1e-3);
    cfg.hybrid.stiffness_max = real_t(1e5);
    cfg.hybrid.approach_speed = real_t(0.01);
    cfg.hybrid.contact_force = real_t(2.0);
    cfg.hybrid.release_force = real_t(1.0);
    cfg.hybrid.release_cycles = 3u;
}

CycleCount count_cycles(const char *preset, lsvd_ctrl_method method, bool generic,
                        double wrist_bend_deg = 0.0, int clik_order = 1, bool force = false)
{
    lsvd_controller_config cfg;
    real_t home[6];
    lsvd_controller_config_init(&cfg, preset);
    cfg.clik_order = uint8_t(clik_order);
    if (force)
        force_controlled(cfg);
    lsvd_robot_preset_home(preset, home);
    for (int j = 0; j < 6; ++j) {
        const bool prismatic = (cfg.robot.prismatic >> j) & 1u;
        home[j] = prismatic ? home[j] : home[j] * real_t(0.017453292519943295);
    }
    return count_cycles_from(cfg, home, method, generic, wrist_bend_deg, force ? 10.0 : 0.0);
}

/* The goal of a preset's whole lsvd cycle: 300 flops for the paper's family (the PKS skeletons
 * and the SCARA), 350 for the industrial 6R arms (lateral and elbow offsets). */
unsigned long long cycle_goal(const char *preset)
{
    const bool industrial = std::strcmp(preset, "puma560") == 0 ||
                            std::strcmp(preset, "irb140") == 0 || std::strcmp(preset, "kr5") == 0;
    return industrial ? 350 : 300;
}

/* ", \"cycle_NAME_max\": N" with the dashes of NAME as underscores */
void json_cycle(std::string &json, const char *name, unsigned long long worst)
{
    char buf[96];
    std::snprintf(buf, sizeof buf, ", \"cycle_%s_max\": %llu", name, worst);
    std::string key(buf);
    for (char &ch : key)
        if (ch == '-')
            ch = '_';
    json += key;
}

} // namespace

/* Where the lsvd cycle's flops go, per preset: each phase's mean and its largest over the run. */
static void cycle_phases(std::string &json)
{
    static const char *names[LSVD_PHASES] = {"reading",  "kinematics", "force",   "target",
                                             "tracking", "shaping",    "inverse", "joints",
                                             "twist",    "motion"};
    std::printf("\nwhere the lsvd cycle's flops go (mean/largest per phase, same runs):\n");
    std::printf("phase %-10s", "robot");
    for (const char *name : names)
        std::printf(" %11s", name);
    std::printf("\n");
    for (int r = 0; lsvd_robot_preset_name(r) != nullptr; ++r) {
        const char *name = lsvd_robot_preset_name(r);
        const CycleCount c = count_cycles(name, LSVD_CTRL_LSVD, false);
        std::printf("phase %-10s", name);
        json += std::string(", \"phases_") + name + "\": [";
        for (int p = 0; p < LSVD_PHASES; ++p) {
            char cell[32];
            std::snprintf(cell, sizeof cell, "%.0f/%llu", c.phase_mean[p], c.phase_max[p]);
            std::printf(" %11s", cell);
            std::snprintf(cell, sizeof cell, "%s[%.3f, %llu]", p ? ", " : "", c.phase_mean[p],
                          c.phase_max[p]);
            json += cell;
        }
        json += "]";
        std::printf("\n");
    }
}

/* Flops of one whole control cycle (lsvd_controller_step: kinematics, Jacobian factors, error,
 * inverse, limits) on the paper's scenario, for each method: max and mean over 8 s. */
static void cycle_flops(std::string &json)
{
    const char *methods[5] = {"lsvd", "lsvd-elbow-restricted", "dlsi", "pinv", "svf"};
    const lsvd_ctrl_method which[5] = {LSVD_CTRL_LSVD, LSVD_CTRL_LSVD_ELBOW_RESTRICTED,
                                       LSVD_CTRL_DLSI, LSVD_CTRL_PINV, LSVD_CTRL_SVF};
    std::string rows;
    std::printf(
        "\nwhole control cycle (lsvd_controller_step), irb2000, paper scenario, 1120 cycles:\n");
    std::printf("%-22s %10s %10s\n", "method", "max", "mean");
    for (int m = 0; m < 5; ++m) {
        const CycleCount c = count_cycles("irb2000", which[m], false);
        std::printf("%-22s %10llu %10.0f\n", methods[m], c.worst, c.mean);
        json_cycle(json, methods[m], c.worst);
        char buf[128];
        std::snprintf(buf, sizeof buf, "%s{\"method\": \"%s\", \"max\": %llu, \"mean\": %.3f}",
                      m ? ", " : "", methods[m], c.worst, c.mean);
        rows += buf;
    }
    json += ", \"cycle_methods\": [" + rows + "]";
}

/* The lsvd cycle of every preset, on its own path from its home pose: the whole step with the
 * structured kinematics and with the generic ones, and the kinematics and factors alone, beside
 * its goal (cycle_goal()). Returns the presets above it, by name. */
static std::string cycle_per_robot(std::string &json)
{
    std::string above;
    std::printf(
        "\nwhole lsvd cycle per robot (its default path from its home pose, 1120 cycles):\n");
    std::printf("cycle %-10s %10s %10s %12s %12s %12s %14s %6s\n", "robot", "max", "mean",
                "kinematics", "generic max", "generic kin", "through joints", "goal");
    for (int r = 0; lsvd_robot_preset_name(r) != nullptr; ++r) {
        const char *name = lsvd_robot_preset_name(r);
        const unsigned long long goal = cycle_goal(name);
        const CycleCount c = count_cycles(name, LSVD_CTRL_LSVD, false);
        const CycleCount g = count_cycles(name, LSVD_CTRL_LSVD, true);
        std::printf("cycle %-10s %10llu %10.0f %12llu %12llu %12llu %14llu %6llu%s\n", name,
                    c.worst, c.mean, c.construction, g.worst, g.construction, c.through_joints,
                    goal, c.worst > goal ? "  above the goal" : "");
        json_cycle(json, name, c.worst);
        char buf[384];
        std::snprintf(buf, sizeof buf,
                      ", \"cycle_%s_kinematics\": %llu, \"cycle_%s_generic_max\": %llu, "
                      "\"cycle_%s_generic_kinematics\": %llu, \"cycle_%s_through_joints\": %llu, "
                      "\"cycle_%s_goal\": %llu, \"cycle_%s_mean\": %.3f",
                      name, c.construction, name, g.worst, name, g.construction, name,
                      c.through_joints, name, goal, name, c.mean);
        json += buf;
        if (c.worst > goal) {
            std::snprintf(buf, sizeof buf, "%s%s %llu > %llu", above.empty() ? "" : ", ", name,
                          c.worst, goal);
            above += buf;
        }
    }
    return above;
}

/* The second-order CLIK's cycle (clik_order 2, controller.h) beside the first order's: each
 * preset's default path from its home pose, and from the home with joint 5 bent 45 degrees
 * more (the lean run), worst and mean; and the first order's force-controlled cycle
 * (force_controlled) on the lean run. */
static void cycle_second_order(std::string &json)
{
    std::printf("\nthe second-order CLIK (clik_order 2) beside the first order, the same runs "
                "(worst/mean):\n");
    std::printf("clik2 %-10s %14s %14s %14s %14s %14s\n", "robot", "first", "second", "first lean",
                "second lean", "force lean");
    for (int r = 0; lsvd_robot_preset_name(r) != nullptr; ++r) {
        const char *name = lsvd_robot_preset_name(r);
        const CycleCount c[5] = {count_cycles(name, LSVD_CTRL_LSVD, false, 0.0, 1),
                                 count_cycles(name, LSVD_CTRL_LSVD, false, 0.0, 2),
                                 count_cycles(name, LSVD_CTRL_LSVD, false, 45.0, 1),
                                 count_cycles(name, LSVD_CTRL_LSVD, false, 45.0, 2),
                                 count_cycles(name, LSVD_CTRL_LSVD, false, 45.0, 1, true)};
        std::printf("clik2 %-10s", name);
        json += std::string(", \"clik2_") + name + "\": [";
        for (int k = 0; k < 5; ++k) {
            char cell[64];
            std::snprintf(cell, sizeof cell, "%llu/%.0f", c[k].worst, c[k].mean);
            std::printf(" %14s", cell);
            std::snprintf(cell, sizeof cell, "%s[%llu, %.3f]", k ? ", " : "", c[k].worst,
                          c[k].mean);
            json += cell;
        }
        json += "]";
        std::printf("\n");
    }
}

/* The lean cycle: each preset's default path from its home pose with joint 5 bent 45 degrees
 * more, so that the wrist leaves its singular region, and the cycles of it whose step was exact
 * (no singular region, no limit acting): what a cycle costs with nothing to clamp or to limit,
 * beside the goal it is not judged by. */
static void cycle_lean(std::string &json)
{
    std::printf("\nthe exact cycles (outside every region, no limit acting) of each default path "
                "from\nthe home pose with joint 5 bent 45 degrees more, 1120 cycles:\n");
    std::printf("lean  %-10s %8s %8s %8s %10s %6s\n", "robot", "exact", "median", "max", "path max",
                "goal");
    for (int r = 0; lsvd_robot_preset_name(r) != nullptr; ++r) {
        const char *name = lsvd_robot_preset_name(r);
        const CycleCount c = count_cycles(name, LSVD_CTRL_LSVD, false, 45.0);
        std::printf("lean  %-10s %8d %8llu %8llu %10llu %6llu\n", name, c.exact, c.exact_median,
                    c.exact_max, c.worst, cycle_goal(name));
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      ", \"lean_%s\": {\"exact\": %d, \"median\": %llu, \"max\": %llu, "
                      "\"path_max\": %llu}",
                      name, c.exact, c.exact_median, c.exact_max, c.worst);
        json += buf;
    }
}

/* The flops of one call of each function of the API: the smallest and the largest count over
 * CALL_SAMPLES configurations per preset, drawn as the kernel's are (biased into the singular
 * regions, from a seed of their own, so that the table does not depend on --samples), with
 * random joint rates and twists. */
namespace
{

const int CALL_SAMPLES = 1000;

struct Range {
    unsigned long long lo = ~0ull, hi = 0;
    void add(unsigned long long n)
    {
        lo = std::min(lo, n);
        hi = std::max(hi, n);
    }
};

/* A configuration as the kernel's table draws them: joints 3 and 5 (the SCARA: 2 and 5) near 0,
 * near pi or anywhere; the SCARA's quill within its range. */
void sample_q(const lsvd_robot &robot, real_t q[6])
{
    for (int j = 0; j < 6; ++j)
        q[j] = real_t(uniform(-PI, PI));
    q[2] = real_t(biased_angle());
    q[4] = real_t(biased_angle());
    if (robot.structure == LSVD_SCARA) {
        q[1] = real_t(biased_angle());
        q[2] = real_t(uniform(-0.2, 0.0));
    }
}

const char *const CALLS[] = {"lsvd_pose_eval",
                             "lsvd_pose_eval_factors",
                             "lsvd_pose_angles",
                             "lsvd_pose_eval_factors_sincos",
                             "lsvd_pose_eval_generic",
                             "lsvd_frames_eval",
                             "lsvd_factorise",
                             "lsvd_jacobian",
                             "lsvd_wrist_jacobian",
                             "lsvd_pose_twist",
                             "lsvd_pose_twist_given_angular",
                             "lsvd_pose_twist_given_wrist_centre",
                             "lsvd_pose_jdot_qdot",
                             "lsvd_inverse",
                             "lsvd_solve",
                             "lsvd_solve_generic",
                             "lsvd_svd6",
                             "lsvd_pinv_svd",
                             "lsvd_dlsi_inverse",
                             "lsvd_pinv_inverse",
                             "lsvd_wdls_inverse",
                             "lsvd_servo_inverse",
                             "lsvd_ik"};
const int N_CALLS = sizeof CALLS / sizeof CALLS[0];

/* lsvd_flops of one call */
#define LSVD_COUNT(range, call)                                                                    \
    do {                                                                                           \
        lsvd_flops = 0;                                                                            \
        call;                                                                                      \
        (range).add(lsvd_flops);                                                                   \
    } while (0)

std::string range_json(const Range &r)
{
    char buf[64];
    std::snprintf(buf, sizeof buf, "[%llu, %llu]", r.lo, r.hi);
    return buf;
}

std::string range_cell(const Range &r)
{
    char buf[64];
    if (r.lo == r.hi)
        std::snprintf(buf, sizeof buf, "%llu", r.lo);
    else
        std::snprintf(buf, sizeof buf, "%llu-%llu", r.lo, r.hi);
    return buf;
}

/* lsvd_rotation_log of random rotations, row-major: a random axis, an angle uniform over
 * [0, pi] (both of its ways, to pi/2 and beyond), one in eight below its series bound, one in
 * eight pi (a half turn, to rounding) */
void rotation_log_costs(std::map<std::string, Range> &any)
{
    for (int n = 0; n < CALL_SAMPLES; ++n) {
        double k[3];
        double norm = 0.0;
        for (double &x : k) {
            x = uniform(-1.0, 1.0);
            norm += x * x;
        }
        norm = std::sqrt(norm);
        const double pick = uniform(0.0, 8.0);
        const double angle = pick < 1.0 ? uniform(0.0, 1e-4) : pick < 2.0 ? PI : uniform(0.0, PI);
        const double c = std::cos(angle), s = std::sin(angle);
        for (double &x : k)
            x /= norm;
        /* Rodrigues: R = c I + s [k]x + (1 - c) k k^T */
        const double K[3][3] = {{0.0, -k[2], k[1]}, {k[2], 0.0, -k[0]}, {-k[1], k[0], 0.0}};
        real_t R[9], w[3];
        for (int r = 0; r < 3; ++r)
            for (int j = 0; j < 3; ++j)
                R[3 * r + j] = real_t((r == j ? c : 0.0) + s * K[r][j] + (1.0 - c) * k[r] * k[j]);
        LSVD_COUNT(any["lsvd_rotation_log"], lsvd_rotation_log(R, w));
    }
}

} // namespace

static void call_costs(std::string &json)
{
    const uint64_t saved = rng_state;
    rng_state = 0x2545F4914F6CDD1Dull;
    std::map<std::string, std::map<std::string, Range>> table;
    std::map<std::string, int> not_converged;
    std::vector<std::string> presets;
    const real_t eps(0.04);
    for (int r = 0; lsvd_robot_preset_name(r) != nullptr; ++r) {
        const char *name = lsvd_robot_preset_name(r);
        presets.push_back(name);
        lsvd_robot robot;
        lsvd_robot_preset(&robot, name);
        lsvd_params params;
        lsvd_params_init(&params, eps);
        std::map<std::string, Range> &row = table[name];
        int failed = 0;
        for (int n = 0; n < CALL_SAMPLES; ++n) {
            real_t q[6], qdot[6], xdot[6], out[6], twist[6], angle[6], sn[6], cs[6];
            real_t J[36], Jw[36], W[36], V[36], sigma[6], scale;
            sample_q(robot, q);
            for (int j = 0; j < 6; ++j) {
                qdot[j] = real_t(uniform(-1.0, 1.0));
                xdot[j] = real_t(uniform(-1.0, 1.0));
            }
            lsvd_pose pose, other;
            lsvd_frames frames;
            lsvd_factors factors;
            LSVD_COUNT(row["lsvd_pose_eval"], lsvd_pose_eval(&robot, q, eps, &pose));
            LSVD_COUNT(row["lsvd_pose_eval_factors"],
                       lsvd_pose_eval_factors(&robot, q, eps, &other));
            LSVD_COUNT(row["lsvd_pose_angles"], lsvd_pose_angles(&robot, q, angle));
            lsvd_sincos6(angle, sn, cs);
            LSVD_COUNT(row["lsvd_pose_eval_factors_sincos"],
                       lsvd_pose_eval_factors_sincos(&robot, q, sn, cs, eps, &other));
            LSVD_COUNT(row["lsvd_pose_eval_generic"],
                       lsvd_pose_eval_generic(&robot, q, eps, &other));
            LSVD_COUNT(row["lsvd_frames_eval"], lsvd_frames_eval(&robot, q, &frames));
            LSVD_COUNT(row["lsvd_factorise"], lsvd_factorise(&robot, &frames, eps, &factors));
            LSVD_COUNT(row["lsvd_jacobian"], lsvd_jacobian(&robot, &frames, J));
            LSVD_COUNT(row["lsvd_wrist_jacobian"], lsvd_wrist_jacobian(&robot, &frames, Jw));
            LSVD_COUNT(row["lsvd_pose_twist"], lsvd_pose_twist(&robot, &pose, qdot, twist));
            LSVD_COUNT(
                row["lsvd_pose_twist_given_angular"],
                lsvd_pose_twist_given(&robot, &pose, qdot, xdot, LSVD_TWIST_GIVEN_ANGULAR, twist));
            LSVD_COUNT(row["lsvd_pose_jdot_qdot"], lsvd_pose_jdot_qdot(&robot, &pose, qdot, twist));
            LSVD_COUNT(row["lsvd_pose_twist_given_wrist_centre"],
                       lsvd_pose_twist_given(&robot, &pose, qdot, xdot,
                                             LSVD_TWIST_GIVEN_WRIST_CENTRE, twist));
            LSVD_COUNT(row["lsvd_inverse"],
                       lsvd_inverse(&robot, &params, LSVD_METHOD_LSVD, &pose.factors, xdot, out));
            LSVD_COUNT(row["lsvd_solve"], lsvd_solve(&robot, q, xdot, eps, LSVD_METHOD_LSVD, out));
            LSVD_COUNT(row["lsvd_solve_generic"],
                       lsvd_solve_generic(&robot, q, xdot, eps, LSVD_METHOD_LSVD, out));
            {
                /* every solution of the configuration's own pose, ordered near it */
                lsvd_ik_solution solutions[LSVD_IK_MAX_SOLUTIONS];
                int count = 0;
                LSVD_COUNT(row["lsvd_ik"],
                           lsvd_ik(&robot, &pose.tool[0][0], pose.o6, q, solutions, &count));
            }
            lsvd_flops = 0;
            failed += lsvd_svd6(J, W, V, sigma) == LSVD_NOT_CONVERGED;
            row["lsvd_svd6"].add(lsvd_flops);
            LSVD_COUNT(row["lsvd_pinv_svd"], lsvd_pinv_svd(W, V, sigma, xdot, out));
            LSVD_COUNT(row["lsvd_dlsi_inverse"], lsvd_dlsi_inverse(J, eps, xdot, out));
            LSVD_COUNT(row["lsvd_pinv_inverse"], lsvd_pinv_inverse(J, xdot, out));
            LSVD_COUNT(row["lsvd_wdls_inverse"], lsvd_wdls_inverse(J, eps, xdot, out));
            LSVD_COUNT(row["lsvd_servo_inverse"],
                       lsvd_servo_inverse(&robot, q, J, xdot, LSVD_SERVO_LOWER,
                                          LSVD_SERVO_HARD_STOP, LSVD_SERVO_LEAVING, out, &scale));
        }
        not_converged[name] = failed;
    }
    /* the calls that do not depend on the robot */
    std::map<std::string, Range> any;
    lsvd_path path;
    lsvd_path_paper(&path);
    const real_t p0[3] = {real_t(0.5), real_t(0.0), real_t(0.8)};
    for (int n = 0; n < CALL_SAMPLES; ++n) {
        real_t p[3], v[3], a[3];
        const real_t t(uniform(0.0, 100.0));
        LSVD_COUNT(any["lsvd_path_eval"], lsvd_path_eval(&path, t, p0, p, v));
        LSVD_COUNT(any["lsvd_path_eval_accel"], lsvd_path_eval_accel(&path, t, p0, p, v, a));
        LSVD_COUNT(any["lsvd_path_period"], lsvd_path_period(&path, real_t(1.0 / 140.0)));
        LSVD_COUNT(any["lsvd_region_of"], lsvd_region_of(real_t(uniform(-1.0, 1.0)), eps));
        lsvd_params params;
        LSVD_COUNT(any["lsvd_params_init"], lsvd_params_init(&params, eps));
    }
    rotation_log_costs(any);
    rng_state = saved;

    std::printf("\nflops per call (smallest-largest over %d configurations per preset):\n",
                CALL_SAMPLES);
    std::printf("call  %-36s", "function");
    for (const std::string &name : presets)
        std::printf(" %11s", name.c_str());
    std::printf("\n");
    json += ", \"calls_samples\": " + std::to_string(CALL_SAMPLES) + ", \"calls\": {";
    for (int k = 0; k < N_CALLS; ++k) {
        std::printf("call  %-36s", CALLS[k]);
        json += std::string(k ? ", " : "") + "\"" + CALLS[k] + "\": {";
        for (size_t r = 0; r < presets.size(); ++r) {
            const Range &range = table[presets[r]][CALLS[k]];
            std::printf(" %11s", range_cell(range).c_str());
            json += std::string(r ? ", " : "") + "\"" + presets[r] + "\": " + range_json(range);
        }
        json += "}";
        std::printf("\n");
    }
    json += "}, \"calls_any_robot\": {";
    bool first = true;
    for (const auto &kv : any) {
        std::printf("call  %-36s %11s (any robot)\n", kv.first.c_str(),
                    range_cell(kv.second).c_str());
        json += std::string(first ? "" : ", ") + "\"" + kv.first + "\": " + range_json(kv.second);
        first = false;
    }
    json += "}, \"svd6_not_converged\": {";
    std::printf("call  %-36s", "(lsvd_svd6 at its sweep bound)");
    for (size_t r = 0; r < presets.size(); ++r) {
        std::printf(" %11d", not_converged[presets[r]]);
        json += std::string(r ? ", " : "") + "\"" + presets[r] +
                "\": " + std::to_string(not_converged[presets[r]]);
    }
    std::printf("\n");
    json += "}";
}

/* The imported arms (--arm FILE): each a robot file's robot, as lsvd.tools.arm's text gives it
 * (host/lsvd/tools/arm.py, data; firmware/tools/arm.h builds it). */
namespace
{

struct ImportedArm {
    std::string label, name;
    lsvd_arm arm;
};

/* One line of the text: its key and n values (hexadecimal or decimal, strtod's forms), into
 * values. Returns "" or what is wrong. */
std::string read_values(std::istream &in, const char *key, real_t *values, int n)
{
    std::string line;
    std::getline(in, line);
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word != key)
        return std::string("expected the line '") + key + "', got '" + word + "'";
    for (int i = 0; i < n; ++i) {
        if (!(words >> word))
            return std::string(key) + ": needs " + std::to_string(n) + " values";
        char *end = nullptr;
        values[i] = real_t(std::strtod(word.c_str(), &end));
        if (*end != '\0')
            return std::string(key) + ": not a number: " + word;
    }
    return words >> word ? std::string(key) + ": more than " + std::to_string(n) + " values" : "";
}

/* An arm from the text at path. Returns "" or what is wrong. */
std::string read_arm(const char *path, ImportedArm &out)
{
    std::ifstream in(path);
    std::string line, word;
    if (!std::getline(in, line) || line != "lsvd-arm 1")
        return "not lsvd.tools.arm's text (its first line is not 'lsvd-arm 1')";
    int structure = -1, prismatic = -1;
    std::getline(in, line);
    std::istringstream(line) >> word >> out.label;
    std::getline(in, line);
    std::istringstream(line) >> word >> out.name;
    std::getline(in, line);
    std::istringstream(line) >> word >> structure;
    std::getline(in, line);
    std::istringstream(line) >> word >> prismatic;
    if (out.label.empty() || out.name.empty() || (structure != 0 && structure != 1) ||
        prismatic < 0 || prismatic > 63)
        return "the label, name, structure (0 or 1) or prismatic mask (0 to 63) is missing";
    lsvd_arm &a = out.arm;
    a.structure = structure == 0 ? LSVD_PKS : LSVD_SCARA;
    a.prismatic = uint8_t(prismatic);
    const struct {
        const char *key;
        real_t *values;
        int n;
    } lines[] = {{"axis", a.axis, 18},
                 {"point", a.point, 18},
                 {"tool_rotation", a.tool_rotation, 9},
                 {"tool_position", a.tool_position, 3},
                 {"mount_rotation", a.mount_rotation, 9},
                 {"mount_position", a.mount_position, 3},
                 {"lower", a.lower, 6},
                 {"upper", a.upper, 6},
                 {"velocity", a.velocity, 6},
                 {"acceleration", a.acceleration, 6},
                 {"jerk", a.jerk, 6},
                 {"home", a.home, 6}};
    for (const auto &l : lines) {
        const std::string wrong = read_values(in, l.key, l.values, l.n);
        if (!wrong.empty())
            return wrong;
    }
    a.label = nullptr; /* out.label and out.name name it: an ImportedArm moves in its vector */
    a.name = nullptr;
    return "";
}

/* The largest difference of a robot's mount rotation (world <- frame 0) from the identity. */
double mount_offset(const lsvd_robot &robot)
{
    double worst = 0.0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            worst = std::max(worst, std::fabs(robot.mount_rotation[i][j].v - (i == j ? 1.0 : 0.0)));
    return worst;
}

} // namespace

/* The lsvd cycle of each imported arm on the paper's path from its home, as cycle_per_robot()
 * counts a preset's (a robot that is not a preset takes irb2000's configuration, as the host's
 * does), and the flops of its kinematics and its inverse per call over CALL_SAMPLES
 * configurations, drawn as call_costs() draws them. Returns 0, or 2 when an arm is refused. */
static int arm_counts(const std::vector<ImportedArm> &arms, std::string &json)
{
    std::printf("\nimported arms: the lsvd cycle on the paper's path from the arm's home, 1120 "
                "cycles,\nand per call over %d configurations:\n",
                CALL_SAMPLES);
    std::printf("arm   %-16s %7s %8s %6s %8s %10s %11s %11s %12s %9s\n", "arm", "mounted", "max",
                "mean", "through", "kinematics", "generic max", "generic kin", "pose_eval",
                "inverse");
    json += ", \"arms\": [";
    const uint64_t saved = rng_state;
    for (size_t k = 0; k < arms.size(); ++k) {
        const ImportedArm &arm = arms[k];
        lsvd_controller_config cfg;
        lsvd_controller_config_init(&cfg, "irb2000");
        const int rc = lsvd_arm_robot(&cfg.robot, &arm.arm);
        if (rc != LSVD_OK) {
            std::fprintf(stderr, "lsvd-flops: arm %s is refused: code %d (error.h)\n",
                         arm.label.c_str(), rc);
            return 2;
        }
        lsvd_path_paper(&cfg.path);
        const CycleCount c = count_cycles_from(cfg, arm.arm.home, LSVD_CTRL_LSVD, false);
        const CycleCount g = count_cycles_from(cfg, arm.arm.home, LSVD_CTRL_LSVD, true);
        Range pose_eval, inverse;
        rng_state = 0x2545F4914F6CDD1Dull;
        const real_t eps(0.04);
        lsvd_params params;
        lsvd_params_init(&params, eps);
        for (int n = 0; n < CALL_SAMPLES; ++n) {
            real_t q[6], xdot[6], out[6];
            sample_q(cfg.robot, q);
            for (int j = 0; j < 6; ++j) {
                (void)uniform(-1.0, 1.0); /* the joint rates call_costs() draws */
                xdot[j] = real_t(uniform(-1.0, 1.0));
            }
            lsvd_pose pose;
            LSVD_COUNT(pose_eval, lsvd_pose_eval(&cfg.robot, q, eps, &pose));
            LSVD_COUNT(inverse, lsvd_inverse(&cfg.robot, &params, LSVD_METHOD_LSVD, &pose.factors,
                                             xdot, out));
        }
        std::printf("arm   %-16s %7s %8llu %6.0f %8llu %10llu %11llu %11llu %12s %9s\n",
                    arm.label.c_str(), cfg.robot.mounted ? "yes" : "no", c.worst, c.mean,
                    c.through_joints, c.construction, g.worst, g.construction,
                    range_cell(pose_eval).c_str(), range_cell(inverse).c_str());
        const lsvd_structure_constants &k5 = cfg.robot.structured;
        char buf[768];
        std::snprintf(buf, sizeof buf,
                      "%s{\"label\": \"%s\", \"name\": \"%s\", \"structured\": %s, "
                      "\"arm_to_wrist_permutation\": %s, \"wrist_to_tool_permutation\": %s, "
                      "\"mounted\": %s, \"mount_offset\": %.17g, \"max\": %llu, "
                      "\"mean\": %.3f, \"through_joints\": %llu, \"kinematics\": %llu, "
                      "\"generic_max\": %llu, \"generic_kinematics\": %llu, "
                      "\"pose_eval\": %s, \"inverse\": %s}",
                      k ? ", " : "", arm.label.c_str(), arm.name.c_str(),
                      k5.exact ? "true" : "false",
                      k5.arm_to_wrist.is_permutation ? "true" : "false",
                      k5.wrist_to_tool.is_permutation ? "true" : "false",
                      cfg.robot.mounted ? "true" : "false", mount_offset(cfg.robot), c.worst,
                      c.mean, c.through_joints, c.construction, g.worst, g.construction,
                      range_json(pose_eval).c_str(), range_json(inverse).c_str());
        json += buf;
        json.pop_back(); /* the phases, as cycle_phases() gives a preset's */
        json += ", \"phases\": [";
        for (int ph = 0; ph < LSVD_PHASES; ++ph) {
            std::snprintf(buf, sizeof buf, "%s[%.3f, %llu]", ph ? ", " : "", c.phase_mean[ph],
                          c.phase_max[ph]);
            json += buf;
        }
        json += "]}";
    }
    rng_state = saved;
    json += "]";
    return 0;
}

/* The command line: --samples N into *samples, each --arm FILE read into arms. Returns -1 to go
 * on, or the exit status (0 after --help, 2 for a bad argument or an arm's file refused). */
static int parse_arguments(int argc, char **argv, long *samples, std::vector<ImportedArm> &arms)
{
    for (int i = 1; i < argc; ++i) {
        if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
            std::printf(
                "usage: lsvd-flops [--samples N] [--arm FILE]...\n\n"
                "Counts the flops of the local SVD inverse by executing the firmware source\n"
                "with a counting real_t, per preset, method and singular-region branch, and\n"
                "prints them beside the paper's figures; then the whole control cycle of\n"
                "every preset against its goal (300 flops, 350 on the industrial arms), per\n"
                "phase, and its exact cycles (no singular region, no limit acting) on the\n"
                "default path with the wrist bent out of its singular region. Each --arm\n"
                "FILE (an imported arm, as `python -m lsvd.tools.arm data` writes it) is\n"
                "counted beside them: its cycle on the paper's path from its home, its\n"
                "kinematics and its inverse per call.\n"
                "Exit status: 0 within both; 1 a count exceeds the paper's; 2 a bad\n"
                "argument; 3 a preset's worst cycle is above its goal. The last line is a\n"
                "JSON object.\n");
            return 0;
        }
        if (std::strcmp(argv[i], "--arm") == 0 && i + 1 < argc) {
            arms.emplace_back();
            const std::string wrong = read_arm(argv[++i], arms.back());
            if (!wrong.empty()) {
                std::fprintf(stderr, "lsvd-flops: %s: %s\n", argv[i], wrong.c_str());
                return 2;
            }
            continue;
        }
        if (std::strcmp(argv[i], "--samples") == 0 && i + 1 < argc) {
            *samples = std::strtol(argv[++i], nullptr, 10);
            if (*samples < 1000) {
                std::fprintf(stderr, "lsvd-flops: --samples must be at least 1000\n");
                return 2;
            }
            continue;
        }
        std::fprintf(stderr, "lsvd-flops: unknown argument '%s' (try --help)\n", argv[i]);
        return 2;
    }
    return -1;
}

/* The inverse of method m on `samples` random configurations of a robot: the largest count of each
 * singular-region branch (by its region mask), C1, C2, C3, v_w and the construction apart. */
static std::map<int, Counts> sample_branches(const lsvd_robot &robot, const lsvd_params &params,
                                             int m, long samples)
{
    std::map<int, Counts> table;
    for (long n = 0; n < samples; ++n) {
        real_t q[6];
        for (int j = 0; j < 6; ++j)
            q[j] = real_t(uniform(-PI, PI));
        q[2] = real_t(biased_angle());
        q[4] = real_t(biased_angle());
        if (robot.structure == LSVD_SCARA) {
            q[1] = real_t(biased_angle());
            q[2] = real_t(uniform(-0.2, 0.0));
        }
        real_t xdot[6];
        for (int j = 0; j < 6; ++j)
            xdot[j] = real_t(uniform(-1.0, 1.0));
        lsvd_pose pose;
        lsvd_flops = 0;
        lsvd_pose_eval(&robot, q, params.eps, &pose);
        const unsigned long long construction = lsvd_flops;
        const lsvd_factors &factors = pose.factors;
        real_t qdot[6];
        lsvd_flops = 0;
        const int mask = lsvd_inverse(&robot, &params, (lsvd_method)m, &factors, xdot, qdot);
        if (mask < 0)
            continue; /* restricted variant inside the elbow region */
        Counts now;
        now.vw = lsvd_flop_marks[LSVD_STEP_VW];
        now.c1 = lsvd_flop_marks[LSVD_STEP_C1] - lsvd_flop_marks[LSVD_STEP_VW];
        now.c2 = lsvd_flop_marks[LSVD_STEP_C2] - lsvd_flop_marks[LSVD_STEP_C1];
        now.c3 = lsvd_flop_marks[LSVD_STEP_C3] - lsvd_flop_marks[LSVD_STEP_C2];
        now.construction = construction;
        Counts &c = table[mask];
        if (c.samples > 0 && (c.c1 != now.c1 || c.c2 != now.c2 || c.c3 != now.c3))
            c.varies = true;
        if (now.total() >= c.total()) {
            const unsigned long long s = c.samples;
            const bool v = c.varies;
            c = now;
            c.samples = s;
            c.varies = v;
        }
        c.samples += 1;
    }
    return table;
}

/* The kernel's flops per preset, method and singular-region branch against the paper's, printed
 * and appended to json. Returns 0, 1 when a count exceeds the paper's, or 2 when a preset fails
 * to build. */
static int kernel_branches(long samples, std::string &json)
{
    const char *methods[2] = {"lsvd", "lsvd-elbow-restricted"};
    bool exceeded = false;
    std::printf("%-10s %-22s %-22s %4s %4s %4s %6s   %-13s %5s %6s %8s\n", "robot", "method",
                "regions", "C1", "C2", "C3", "total", "paper C1/C2/C3", "total", "v_w*", "constr*");
    std::map<std::string, unsigned long long> worst;
    unsigned long long pks_outside = 0, scara_outside = 0;
    std::string branches; /* every row printed, as JSON objects */
    for (int r = 0; lsvd_robot_preset_name(r) != nullptr; ++r) {
        const char *name = lsvd_robot_preset_name(r);
        lsvd_robot robot;
        if (lsvd_robot_preset(&robot, name) != LSVD_OK) {
            std::fprintf(stderr, "lsvd-flops: preset %s failed to build\n", name);
            return 2;
        }
        lsvd_params params;
        lsvd_params_init(&params, real_t(0.04));
        for (int m = 0; m < 2; ++m) {
            const std::map<int, Counts> table = sample_branches(robot, params, m, samples);
            unsigned long long w = 0;
            for (const auto &row : table) {
                const Counts &c = row.second;
                const Paper p = paper_figure(robot, row.first);
                const int ptotal = p.c1 + p.c2 + p.c3;
                const bool over = (int)c.c1 > p.c1 || (int)c.c2 > p.c2 || (int)c.c3 > p.c3 ||
                                  (int)c.total() > ptotal;
                exceeded = exceeded || over;
                char paper[32];
                if (robot.has_lateral_offset) {
                    std::snprintf(paper, sizeof paper, "%d+2/%d/%d", p.c1 - 2, p.c2, p.c3);
                } else {
                    std::snprintf(paper, sizeof paper, "%s%d/%d/%d", p.given ? "" : "<=", p.c1,
                                  p.c2, p.c3);
                }
                std::printf(
                    "%-10s %-22s %-22s %4llu %4llu %4llu %6llu   %-13s %5d %6llu %8llu%s%s\n", name,
                    methods[m], region_label(row.first).c_str(), c.c1, c.c2, c.c3, c.total(), paper,
                    ptotal, c.vw, c.construction, over ? "  EXCEEDS THE PAPER" : "",
                    c.varies ? "  (count varies within branch)" : "");
                char row_json[512];
                std::snprintf(
                    row_json, sizeof row_json,
                    "%s{\"robot\": \"%s\", \"method\": \"%s\", \"regions\": \"%s\", "
                    "\"c\": [%llu, %llu, %llu], \"total\": %llu, \"paper\": [%d, %d, %d], "
                    "\"paper_total\": %d, \"paper_given\": %s, \"lateral\": %s, "
                    "\"vw\": %llu, \"construction\": %llu, \"varies\": %s}",
                    branches.empty() ? "" : ", ", name, methods[m], region_label(row.first).c_str(),
                    c.c1, c.c2, c.c3, c.total(), p.c1, p.c2, p.c3, ptotal,
                    p.given ? "true" : "false", robot.has_lateral_offset ? "true" : "false", c.vw,
                    c.construction, c.varies ? "true" : "false");
                branches += row_json;
                if (c.total() > w)
                    w = c.total();
                if (m == 0 && row.first == 0) {
                    if (std::strcmp(name, "irb2000") == 0)
                        pks_outside = c.total();
                    if (std::strcmp(name, "scara") == 0)
                        scara_outside = c.total();
                }
            }
            worst[std::string(name) + (m == 0 ? "_worst" : "_elbow_restricted")] = w;
        }
    }
    std::printf(
        "\n* v_w = v - w x h and the construction of the factors (kinematics, encoder-level\n"
        "  elbow/wrist tests) are excluded from the paper's count (docs/paper.md, flop rules).\n"
        "  A '<=' paper figure is bounded by the paper's worst case only; '+2' is the allowance\n"
        "  for the lateral-offset coupling (industrial 6R arms such as the PUMA 560).\n");
    if (exceeded)
        std::printf("FAIL: a count exceeds the paper's figure\n");
    char buf[128];
    std::snprintf(
        buf, sizeof buf,
        "\"pks_worst\": %llu, \"pks_elbow_restricted\": %llu, \"pks_outside_regions\": %llu, "
        "\"scara_worst\": %llu, \"scara_outside_regions\": %llu",
        worst["irb2000_worst"], worst["irb2000_elbow_restricted"], pks_outside,
        worst["scara_worst"], scara_outside);
    json += buf;
    std::snprintf(buf, sizeof buf, ", \"samples\": %ld", samples);
    json += buf;
    json += ", \"branches\": [" + branches + "]";
    for (const auto &kv : worst) {
        if (json.find("\"" + kv.first + "\"") != std::string::npos)
            continue;
        std::snprintf(buf, sizeof buf, ", \"%s\": %llu", kv.first.c_str(), kv.second);
        json += buf;
    }
    return exceeded ? 1 : 0;
}

int main(int argc, char **argv)
{
    long samples = 200000;
    std::vector<ImportedArm> arms;
    const int parsed = parse_arguments(argc, argv, &samples, arms);
    if (parsed >= 0) {
        return parsed;
    }
    std::string json = "{";
    const int branches = kernel_branches(samples, json);
    if (branches == 2) {
        return 2;
    }
    const bool exceeded = branches == 1;
    char buf[128];
    cycle_flops(json);
    const std::string above = cycle_per_robot(json);
    cycle_phases(json);
    cycle_lean(json);
    cycle_second_order(json);
    call_costs(json);
    if (!arms.empty() && arm_counts(arms, json) != 0)
        return 2;
    std::snprintf(buf, sizeof buf, ", \"exceeds_paper\": %s, \"cycle_above_goal\": %s}",
                  exceeded ? "true" : "false", above.empty() ? "false" : "true");
    json += buf;
    if (!above.empty())
        std::printf("FAIL: the worst whole cycle is above its goal: %s\n", above.c_str());
    std::printf("%s\n", json.c_str());
    return exceeded ? 1 : above.empty() ? 0 : 3;
}
