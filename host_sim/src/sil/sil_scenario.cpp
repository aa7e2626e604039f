#include "armsim/sil_scenario.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "armfw/tracker.h"
#include "armsil/plan_reply_t.hpp"
#include "armsim/json_check.hpp"
#include "armsim/kinematics.hpp"
#include "armsim/plant.hpp"
#include "armsim/planner.hpp"
#include "armsim/sil_protocol.hpp"

namespace armsim::sil {

namespace {

std::string read_file(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    if (!f) throw std::runtime_error(path + ": cannot read");
    std::ostringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

std::string dir_of(const std::string& path) {
    const size_t slash = path.rfind('/');
    return slash == std::string::npos ? "." : path.substr(0, slash);
}

int8_t reply_status(PlanStatus s) {
    switch (s) {
        case PlanStatus::kSolved: return armsil::plan_reply_t::STATUS_SOLVED;
        case PlanStatus::kNoPath: return armsil::plan_reply_t::STATUS_NO_PATH;
        case PlanStatus::kStartInCollision: return armsil::plan_reply_t::STATUS_START_IN_COLLISION;
        case PlanStatus::kGoalInCollision: return armsil::plan_reply_t::STATUS_GOAL_IN_COLLISION;
        case PlanStatus::kGoalOutOfReach: return armsil::plan_reply_t::STATUS_GOAL_OUT_OF_REACH;
        case PlanStatus::kTimeout: return armsil::plan_reply_t::STATUS_TIMEOUT;
        case PlanStatus::kStartOutOfReach: break;
    }
    return armsil::plan_reply_t::STATUS_BAD_REQUEST;
}

bool in_ranges(const ArmModel& arm, const JointVec& q) {
    for (int j = 0; j < 3; ++j) {
        if (!std::isfinite(q[j]) || q[j] < arm.q_min[j] - 1e-9 || q[j] > arm.q_max[j] + 1e-9) {
            return false;
        }
    }
    return true;
}

// The plant needs one configuration before anything is planned.  For a
// position start, use the one the planner itself resolves (so the plan the
// planner node makes from these joints is the plan of the scenario); if the
// planner cannot resolve it, fall back to the first IK solution and let the
// planner node report why it cannot plan.
PlanOutcome outcome_of(const PlanResult& r, double map_ms, double plan_ms) {
    PlanOutcome out;
    out.status = reply_status(r.status);
    out.message = std::string(to_string(r.status)) + (r.detail.empty() ? "" : ": " + r.detail);
    if (r.status == PlanStatus::kSolved) out.waypoints = r.waypoints;
    out.map_time_ms = map_ms;
    out.plan_time_ms = plan_ms;
    out.expanded_nodes = static_cast<int32_t>(std::min<uint64_t>(r.expanded, INT32_MAX));
    out.path_length_rad = r.path_length_rad;
    return out;
}

bool same_endpoint(const Endpoint& a, const Endpoint& b) {
    return a.is_position == b.is_position && (a.is_position ? a.p == b.p : a.q == b.q);
}

double ms_between(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
}

JointVec resolve_start(const Scenario& sc, PlanOutcome* first_plan) {
    if (!sc.start.is_position) return sc.start.q;
    using clock = std::chrono::steady_clock;
    const auto t0 = clock::now();
    const Planner planner(sc.planning_arm, sc.obstacles, sc.planner);
    const auto t1 = clock::now();
    const PlanResult r = planner.plan(sc.start, sc.goal);
    const auto t2 = clock::now();
    if (r.status != PlanStatus::kStartInCollision && r.status != PlanStatus::kStartOutOfReach &&
        in_ranges(sc.arm, r.start_q)) {
        if (first_plan) *first_plan = outcome_of(r, ms_between(t0, t1), ms_between(t1, t2));
        return r.start_q;
    }
    const auto sols = inverse_kinematics(sc.arm, sc.start.p);
    if (!sols.empty()) return sols.front();
    throw std::runtime_error(sc.file + ": start.position_m: out of the arm's reach");
}

// The firmware's own limits (tracker.h), on the Q16.16 values the plan_t
// will carry: a value it would refuse fails here, before anything runs, and
// not 10 s into the run as a refused plan.
void check_firmware_limits(const std::string& file, const SilSetup& s, const std::string& tol_field) {
    auto deg = [](double q16) { return q16 / kQ16One * kDegPerRad; };
    auto fail = [&](const std::string& field, double got, double lo_q16, double hi_q16, const char* name) {
        char b[240];
        std::snprintf(b, sizeof b, "%s: %s: %g is outside the firmware's range [%.6g, %.6g] (%s)", file.c_str(),
                      field.c_str(), got, deg(lo_q16), deg(hi_q16), name);
        throw std::runtime_error(b);
    };
    const int32_t tol = to_q16(s.tolerance_rad);
    if (tol < 1 || tol > TRACKER_TOL_MAX)
        fail(tol_field, s.tolerance_rad * kDegPerRad, 1, TRACKER_TOL_MAX, "deg, TRACKER_TOL_MAX; Q16.16 > 0");
    for (int j = 0; j < 3; ++j) {
        const std::string idx = "[" + std::to_string(j) + "]";
        const int32_t v = to_q16(s.max_velocity[j]);
        if (v < TRACKER_VEL_MIN || v > TRACKER_VEL_MAX)
            fail("sil.max_joint_velocity_dps" + idx, s.max_velocity[j] * kDegPerRad, TRACKER_VEL_MIN,
                 TRACKER_VEL_MAX, "deg/s, TRACKER_VEL_MIN/MAX");
        const int32_t a = to_q16(s.max_accel[j]);
        if (a < TRACKER_ACC_MIN || a > TRACKER_ACC_MAX)
            fail("sil.max_joint_accel_dps2" + idx, s.max_accel[j] * kDegPerRad, TRACKER_ACC_MIN, TRACKER_ACC_MAX,
                 "deg/s^2, TRACKER_ACC_MIN/MAX");
    }
}

}  // namespace

Scenario load_scenario_with_seed(const std::string& path, std::optional<uint64_t> seed) {
    if (!seed) return load_scenario(path);
    nlohmann::json doc = jsonck::parse_file(path);
    if (!doc.is_object()) throw std::runtime_error(path + ": expected a JSON object");
    doc["seed"] = *seed;
    return scenario_from_json(doc, path, dir_of(path));
}

SilSetup sil_setup_from_scenario(const Scenario& sc, const SilOverrides& ov) {
    SilSetup s;
    s.name = sc.name;
    s.file = sc.file;
    if (!sc.file.empty()) s.file_text = read_file(sc.file);
    s.arm = sc.arm;
    s.planner_obstacles = sc.obstacles;
    s.truth_obstacles = sc.obstacles_truth;
    s.seed = ov.seed.value_or(sc.seed);

    const SilSpec& sil = sc.sil;
    double tol = sil.tolerance_deg;
    if (ov.tolerance_deg) {
        if (!(*ov.tolerance_deg > 0.0) || *ov.tolerance_deg > 90.0) {
            throw std::runtime_error(sc.file + ": --tolerance: expected degrees in (0, 90], got " +
                                     std::to_string(*ov.tolerance_deg));
        }
        tol = *ov.tolerance_deg;
    }
    s.tolerance_rad = tol * kRadPerDeg;
    // The tube the plans carry is the margin the planner certified.
    s.tube_rad = JointVec::Constant(sc.planner.clearance.margin.joint_rad());
    if (sil.shaping == "lowpass") {
        s.shaping = Shaping::kLowpass;
    } else if (sil.shaping == "linear") {
        s.shaping = Shaping::kLinear;
    } else if (sil.shaping == "step") {
        s.shaping = Shaping::kStep;
    } else {
        throw std::runtime_error(sc.file + ": sil.shaping: expected lowpass, linear or step, got " +
                                 sil.shaping);
    }
    // The firmware's filter pole is a compile-time constant (tracker.h);
    // plan_t cannot carry another one.
    if (std::fabs(sil.lowpass_pole_rad_s - ARM_SHAPING_POLE_PER_S) > 1e-6) {
        throw std::runtime_error(sc.file + ": sil.lowpass_pole_rad_s: the firmware's low-pass pole is " +
                                 std::to_string(ARM_SHAPING_POLE_PER_S) +
                                 " 1/s (ARM_SHAPING_POLE_PER_S); got " +
                                 std::to_string(sil.lowpass_pole_rad_s));
    }
    s.max_velocity = sil.max_velocity_dps * kRadPerDeg;
    s.max_accel = sil.max_accel_dps2 * kRadPerDeg;
    check_firmware_limits(sc.file, s, ov.tolerance_deg ? "--tolerance" : "sil.tolerance_deg");
    s.timeout_s = sil.timeout_s;
    if (ov.timeout_s) {
        if (!(*ov.timeout_s > 0.0)) {
            throw std::runtime_error(sc.file + ": --timeout: expected seconds > 0, got " +
                                     std::to_string(*ov.timeout_s));
        }
        s.timeout_s = *ov.timeout_s;
    }
    if (ov.plant_substep_s) {
        if (!(*ov.plant_substep_s >= SilSetup::kMinPlantSubstepS) || *ov.plant_substep_s > s.tick_s()) {
            char b[160];
            std::snprintf(b, sizeof b, "expected seconds in [%g, %g] (the control tick), got %g",
                          SilSetup::kMinPlantSubstepS, s.tick_s(), *ov.plant_substep_s);
            throw std::runtime_error(sc.file + ": --plant-substep: " + b);
        }
        s.plant_substep_s = *ov.plant_substep_s;
    }
    if (ov.plant_integrator) s.plant_integrator = *ov.plant_integrator;
    ObstacleSet planner_view = s.planner_obstacles, truth = s.truth_obstacles;
    for (size_t i = 0; i < sil.events.size(); ++i) {
        const auto& ev = sil.events[i];
        const std::string where = sc.file + ": sil.events[" + std::to_string(i) + "]";
        if (ev.kind == armsim::SilEvent::Kind::kTorquePulse) {
            s.disturbances.push_back(TorquePulse{ev.t_s, ev.duration_s, ev.torque_nm});
            continue;
        }
        SilEvent e;
        e.t_s = ev.t_s;
        std::ostringstream d;
        d << "t = " << ev.t_s << " s: ";
        if (ev.kind == armsim::SilEvent::Kind::kAddObstacles) {
            e.add = ev.add;
            append_obstacles(planner_view, e.add);
            append_obstacles(truth, e.add);
            d << "add " << ev.add.spheres.size() << " sphere(s), " << ev.add.boxes.size() << " box(es), "
              << ev.add.meshes.size() << " mesh(es), " << ev.add.points.size() << " point(s)";
        } else if (ev.kind == armsim::SilEvent::Kind::kRemoveObstacle) {
            e.remove = ev.remove;
            // Both views must hold the shapes now (an earlier event may have
            // removed them already): the planner forgets exactly what the
            // world loses.
            if (!remove_obstacles(planner_view, e.remove) || !remove_obstacles(truth, e.remove)) {
                throw std::runtime_error(where + ".remove_obstacle: obstacles[" + std::to_string(ev.remove_index) +
                                         "] is not there to remove at t = " + std::to_string(ev.t_s) +
                                         " s (removed already?)");
            }
            d << "remove obstacles[" << ev.remove_index << "]";
        } else {
            e.set_goal = true;
            e.goal = ev.goal;
            if (ev.goal.is_position) {
                d << "set goal to position (" << ev.goal.p.x() << ", " << ev.goal.p.y() << ", " << ev.goal.p.z()
                  << ") m";
            } else {
                d << "set goal to joints (" << ev.goal.q[0] * kDegPerRad << ", " << ev.goal.q[1] * kDegPerRad
                  << ", " << ev.goal.q[2] * kDegPerRad << ") deg";
            }
        }
        e.description = d.str();
        s.events.push_back(std::move(e));
    }

    s.check.required_clearance_m = 0.0;
    s.check.self_collision = sc.planner.clearance.self.enabled;
    s.check.base_column_radius_m = sc.planner.clearance.self.column_radius_m;
    s.check.base_column_height_m = sc.planner.clearance.self.column_height_m;
    s.arm.link_radius = sc.planner.clearance.link_radius_m;

    s.goal = sc.goal;
    s.start = resolve_start(sc, nullptr);
    return s;
}

namespace {
SilSetup setup_without_start(const Scenario& sc, const SilOverrides& ov) {
    Scenario joints = sc;
    joints.start = Endpoint::joints(JointVec::Zero());  // resolved by the caller
    return sil_setup_from_scenario(joints, ov);
}
}  // namespace

PreparedRun prepare_sil_run(const Scenario& sc, const SilOverrides& ov) {
    PreparedRun p;
    p.setup = setup_without_start(sc, ov);
    auto first = std::make_shared<PlanOutcome>();
    p.setup.start = resolve_start(sc, first.get());
    const bool have_first = sc.start.is_position && !first->waypoints.empty();
    const PlanFn fresh = scenario_plan_fn(sc);
    const JointVec start = p.setup.start;
    // The first plan (the scenario's own obstacles, start and goal) is
    // recognised by its exact inputs; every other query is planned afresh.
    const ObstacleSet obs0 = sc.obstacles;
    const Endpoint goal0 = sc.goal;
    p.plan = [fresh, first, have_first, start, obs0, goal0](const ObstacleSet& obs, const JointVec& q,
                                                           const Endpoint& goal) {
        if (have_first && (q - start).norm() == 0.0 && same_endpoint(goal, goal0) && obs == obs0)
            return *first;
        return fresh(obs, q, goal);
    };
    return p;
}

PlanFn scenario_plan_fn(const Scenario& sc) {
    const ArmModel arm = sc.planning_arm;
    const PlannerConfig cfg = sc.planner;
    // A new planner per plan: on the lazy map a re-plan certifies only what
    // its own search reaches (docs/planner.md, re-planning).
    return [arm, cfg](const ObstacleSet& obs, const JointVec& start, const Endpoint& goal) {
        using clock = std::chrono::steady_clock;
        const auto t0 = clock::now();
        const Planner planner(arm, obs, cfg);
        const auto t1 = clock::now();
        const PlanResult r = planner.plan(Endpoint::joints(start), goal);
        const auto t2 = clock::now();
        return outcome_of(r, ms_between(t0, t1), ms_between(t1, t2));
    };
}

namespace {
class ArmPlant : public PlantModel {
public:
    ArmPlant(const SilSetup& setup, const PlantOptions& opt) : plant_(setup.arm, opt) {
        plant_.reset(setup.start);
    }
    void step(const JointVec& volts, double dt) override { plant_.step_voltage(volts, dt); }
    std::array<int32_t, 3> encoder_counts() override { return plant_.encoder_counts(); }
    JointVec q() const override { return plant_.state().q; }
    void set_disturbance(const JointVec& torque_nm) override { plant_.set_disturbance(torque_nm); }

private:
    Plant plant_;
};
}  // namespace

std::unique_ptr<PlantModel> make_arm_plant(const SilSetup& setup) {
    PlantOptions opt;
    opt.encoder.seed = setup.seed;
    opt.substep_s = setup.plant_substep_s;
    opt.integrator = setup.plant_integrator;
    return std::make_unique<ArmPlant>(setup, opt);
}

}  // namespace armsim::sil
