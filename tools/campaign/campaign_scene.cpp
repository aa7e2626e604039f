// One campaign scene: make it, plan it, run it in the single-process SIL,
// judge it with the independent checker (evaluate_run), and keep the
// deterministic figures apart from the wall-clock ones.
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>
#include <utility>

#include "armcampaign/campaign.hpp"
#include "armsil/plan_reply_t.hpp"
#include "armsim/collision_check.hpp"
#include "armsim/scenario.hpp"
#include "armsim/sil_batch.hpp"

namespace armcampaign {
namespace {

const char* plan_status_name(int8_t s) {
    using R = armsil::plan_reply_t;
    switch (s) {
        case R::STATUS_SOLVED: return "solved";
        case R::STATUS_NO_PATH: return "no_path";
        case R::STATUS_START_IN_COLLISION: return "start_in_collision";
        case R::STATUS_GOAL_IN_COLLISION: return "goal_in_collision";
        case R::STATUS_GOAL_OUT_OF_REACH: return "goal_out_of_reach";
        case R::STATUS_TIMEOUT: return "planner_timeout";
        case R::STATUS_BAD_REQUEST: return "bad_request";
        default: return "unknown_status";
    }
}

// JSON numbers are written with their shortest round-trip form; rounding to
// 1e-9 keeps a record short and makes the text independent of the last bit
// of a libm call.
double tidy(double x) {
    if (!std::isfinite(x)) return x;
    return std::round(x * 1e9) / 1e9;
}

// The injected bad plan: straight from the start into the configuration of a
// coarse joint grid (10 deg) that penetrates the true obstacles deepest.
// This bypasses the planner on purpose; the independent check must see it.
armsim::sil::PlanFn bad_plan_fn(const armsim::sil::SilSetup& setup) {
    const armsim::ArmChecker checker(setup.arm, setup.truth_obstacles, setup.check);
    armsim::JointVec worst = setup.start;
    double worst_m = std::numeric_limits<double>::infinity();
    const double step = 10.0 * armsim::kRadPerDeg;
    for (double a = setup.arm.q_min[0]; a <= setup.arm.q_max[0]; a += step)
        for (double s = setup.arm.q_min[1]; s <= setup.arm.q_max[1]; s += step)
            for (double e = setup.arm.q_min[2]; e <= setup.arm.q_max[2]; e += step) {
                const armsim::JointVec q(a, s, e);
                const double c = checker.clearance(q).obstacle_m;
                if (c < worst_m) worst_m = c, worst = q;
            }
    return [worst](const armsim::ObstacleSet&, const armsim::JointVec& from, const armsim::Endpoint&) {
        armsim::sil::PlanOutcome out;
        out.status = armsil::plan_reply_t::STATUS_SOLVED;
        out.message = "injected bad plan (planner bypassed)";
        out.waypoints = {from, worst};
        out.path_length_rad = (worst - from).norm();
        return out;
    };
}

}  // namespace

nlohmann::json scene_document(const CampaignOptions& opt, uint64_t index) {
    return armsim::random_scene(opt.seed, index, opt.scene);
}

SceneOutcome run_scene(const CampaignOptions& opt, uint64_t index, const std::string& run_dir) {
    SceneOutcome out;
    out.timing.index = index;
    nlohmann::json& r = out.record;
    r["index"] = index;
    r["name"] = "random_" + std::to_string(opt.seed) + "_" + std::to_string(index);
    nlohmann::json doc;
    try {
        doc = scene_document(opt, index);
    } catch (const std::exception& e) {
        r["status"] = "scene_error";
        r["error"] = e.what();
        return out;
    }
    try {
        armsim::Scenario sc = armsim::scenario_from_json(doc, r["name"].get<std::string>() + ".json", ".");
        sc.file.clear();  // generated, not read from a file: the setup gets the document's text below
        armsim::sil::SilOverrides ov;
        ov.plant_substep_s = opt.plant_substep_s;
        ov.plant_integrator = opt.plant_integrator;
        armsim::sil::PreparedRun run = armsim::sil::prepare_sil_run(sc, ov);
        const bool injected = opt.inject_bad_plan.count(index) != 0;
        const armsim::sil::PlanFn inner = injected ? bad_plan_fn(run.setup) : run.plan;
        // The first answer decides solved / no path / refused.
        bool first = true;
        armsim::sil::PlanOutcome initial;
        const armsim::sil::PlanFn plan = [&](const armsim::ObstacleSet& obs, const armsim::JointVec& q,
                                             const armsim::Endpoint& goal) {
            armsim::sil::PlanOutcome o = inner(obs, q, goal);
            if (first) initial = o, first = false;
            return o;
        };
        armsim::sil::SilOptions sopt;
        sopt.out_dir = run_dir;
        if (run.setup.file_text.empty()) run.setup.file_text = doc.dump(2) + "\n";
        armsim::sil::RunRecord rec;
        const armsim::sil::SilResult res = armsim::sil::run_sil_batch(run.setup, plan, sopt, &rec);

        r["status"] = res.status;
        r["plan_status"] = first ? "not_planned" : plan_status_name(initial.status);
        if (!first && initial.status != armsil::plan_reply_t::STATUS_SOLVED) r["plan_message"] = initial.message;
        if (injected) r["injected_bad_plan"] = true;
        r["reached_goal"] = res.reached_goal;
        r["collision"] = res.collision;
        r["min_clearance_m"] = tidy(res.min_clearance_m);
        r["max_tracking_error_deg"] = tidy(res.max_tracking_error_deg);
        r["max_path_deviation_deg"] = {tidy(res.max_path_deviation_deg[0]), tidy(res.max_path_deviation_deg[1]),
                                       tidy(res.max_path_deviation_deg[2])};
        r["tube_max_ratio"] = tidy(res.tube_max_ratio);
        r["tube_breaches"] = res.tube_breaches;
        r["firmware_tube_breaches"] = res.firmware_tube_breaches;
        r["path_length_rad"] = tidy(rec.plans.empty() ? 0.0 : rec.plans.front().path_length_rad);
        r["waypoints_total"] = res.waypoints_total;
        r["replans"] = res.replans;
        r["sim_time_s"] = tidy(res.sim_time_s);
        r["rejected_plans"] = res.rejected_plans;
        r["last_error"] = res.last_error;
        r["fault_flags"] = res.fault_flags;
        r["ticks"] = res.ticks;
        if (!res.error.empty()) r["error"] = res.error;
        out.timing.plan_time_ms = res.plan_time_ms + res.map_time_ms;
        out.timing.wall_time_s = res.wall_time_s;
        out.timing.real_time_factor = res.real_time_factor;
    } catch (const std::exception& e) {
        r["status"] = "error";
        r["error"] = r["name"].get<std::string>() + ": " + e.what();
    }
    return out;
}

nlohmann::json options_json(const CampaignOptions& opt, uint64_t scenes) {
    const armsim::RandomSceneOptions& s = opt.scene;
    nlohmann::json inj = nlohmann::json::array();
    for (uint64_t i : opt.inject_bad_plan) inj.push_back(i);
    return {{"seed", opt.seed},
            {"scenes", scenes},
            {"plant_substep_s", opt.plant_substep_s},
            {"plant_integrator", armsim::integrator_name(opt.plant_integrator)},
            {"inject_bad_plan", inj},
            {"scene",
             {{"spheres", {s.spheres_min, s.spheres_max}},
              {"sphere_radius_m", {s.sphere_radius_min_m, s.sphere_radius_max_m}},
              {"boxes", {s.boxes_min, s.boxes_max}},
              {"box_edge_m", {s.box_edge_min_m, s.box_edge_max_m}},
              {"cloud_points", s.cloud_points},
              {"cloud_radius_m", s.cloud_radius_m},
              {"spacing_deg", s.spacing_deg},
              {"timeout_s", s.timeout_s}}}};
}

CampaignOptions options_from_json(const nlohmann::json& j) {
    CampaignOptions o;
    o.seed = j.at("seed").get<uint64_t>();
    o.plant_substep_s = j.at("plant_substep_s").get<double>();
    // Campaigns from before the option ran the fixed substep.
    if (!armsim::parse_integrator(j.value("plant_integrator", std::string("fixed")), &o.plant_integrator))
        throw std::runtime_error("settings.plant_integrator: expected 'fixed' or 'long'");
    for (const auto& i : j.at("inject_bad_plan")) o.inject_bad_plan.insert(i.get<uint64_t>());
    const nlohmann::json& s = j.at("scene");
    armsim::RandomSceneOptions& r = o.scene;
    r.spheres_min = s.at("spheres")[0], r.spheres_max = s.at("spheres")[1];
    r.sphere_radius_min_m = s.at("sphere_radius_m")[0], r.sphere_radius_max_m = s.at("sphere_radius_m")[1];
    r.boxes_min = s.at("boxes")[0], r.boxes_max = s.at("boxes")[1];
    r.box_edge_min_m = s.at("box_edge_m")[0], r.box_edge_max_m = s.at("box_edge_m")[1];
    r.cloud_points = s.at("cloud_points");
    r.cloud_radius_m = s.at("cloud_radius_m");
    r.spacing_deg = s.at("spacing_deg");
    r.timeout_s = s.at("timeout_s");
    return o;
}

std::string record_line(const nlohmann::json& record) { return record.dump(); }

std::string timing_line(const SceneTiming& t) {
    return nlohmann::json{{"index", t.index},
                          {"plan_time_ms", t.plan_time_ms},
                          {"wall_time_s", t.wall_time_s},
                          {"real_time_factor", t.real_time_factor}}
        .dump();
}

SceneTiming timing_from_json(const nlohmann::json& j) {
    SceneTiming t;
    t.index = j.at("index").get<uint64_t>();
    t.plan_time_ms = j.at("plan_time_ms").get<double>();
    t.wall_time_s = j.at("wall_time_s").get<double>();
    t.real_time_factor = j.at("real_time_factor").get<double>();
    return t;
}

}  // namespace armcampaign
