// The campaign verdict: counts and quantiles over the scene records.
#include <algorithm>
#include <cmath>
#include <map>

#include "armcampaign/campaign.hpp"

namespace armcampaign {
namespace {

bool flag(const nlohmann::json& r, const char* key) { return r.value(key, false); }

double tidy(double x) { return std::round(x * 1e9) / 1e9; }

}  // namespace

nlohmann::json quantiles(std::vector<double> v) {
    if (v.empty()) return nullptr;
    std::sort(v.begin(), v.end());
    nlohmann::json q = nlohmann::json::object();
    const std::pair<const char*, double> ps[] = {{"min", 0.0}, {"p05", 0.05}, {"p50", 0.5},
                                                 {"p95", 0.95}, {"max", 1.0}};
    for (const auto& [name, p] : ps) {
        const double x = p * static_cast<double>(v.size() - 1);
        const std::size_t lo = static_cast<std::size_t>(std::floor(x));
        const std::size_t hi = std::min(lo + 1, v.size() - 1);
        q[name] = tidy(v[lo] + (v[hi] - v[lo]) * (x - static_cast<double>(lo)));
    }
    double sum = 0.0;
    for (double x : v) sum += x;
    q["mean"] = tidy(sum / static_cast<double>(v.size()));
    q["n"] = v.size();
    return q;
}

std::vector<uint64_t> failing_runs(const std::vector<nlohmann::json>& records) {
    std::vector<uint64_t> out;
    for (const nlohmann::json& r : records)
        if (flag(r, "collision") || !flag(r, "reached_goal")) out.push_back(r.at("index").get<uint64_t>());
    return out;
}

nlohmann::json summarise(const nlohmann::json& settings, const std::vector<nlohmann::json>& records) {
    long solved = 0, no_path = 0, reached = 0, collisions = 0, timeouts = 0, errors = 0, tube = 0;
    bool tube_known = false;
    std::map<std::string, long> refused, statuses;
    std::vector<double> clearance, tracking, length, time_to_goal;
    for (const nlohmann::json& r : records) {
        const std::string status = r.value("status", "");
        const std::string plan = r.value("plan_status", "");
        ++statuses[status];
        if (plan == "solved") ++solved;
        else if (plan == "no_path") ++no_path;
        else if (!plan.empty() && plan != "not_planned") ++refused["planner: " + plan];
        if (r.value("rejected_plans", 0) > 0) ++refused["firmware: error " + std::to_string(r.value("last_error", 0))];
        if (status == "scene_error" || status == "error") ++errors;
        if (status == "timeout") ++timeouts;
        if (flag(r, "reached_goal")) ++reached, time_to_goal.push_back(r.at("sim_time_s").get<double>());
        if (flag(r, "collision")) ++collisions;
        if (r.contains("tube_breaches")) tube_known = true, tube += r["tube_breaches"].get<long>() > 0;
        if (r.contains("min_clearance_m")) {
            clearance.push_back(r["min_clearance_m"].get<double>());
            tracking.push_back(r["max_tracking_error_deg"].get<double>());
        }
        if (plan == "solved") length.push_back(r.at("path_length_rad").get<double>());
    }
    nlohmann::json j;
    j["settings"] = settings;
    j["counts"] = {{"scenes", records.size()},
                   {"solved", solved},
                   {"no_path", no_path},
                   {"refused", refused},
                   {"reached_goal", reached},
                   {"collisions", collisions},
                   {"tube_breaches", tube_known ? nlohmann::json(tube) : nlohmann::json(nullptr)},
                   {"timeouts", timeouts},
                   {"errors", errors},
                   {"by_status", statuses}};
    j["quantiles"] = {{"min_clearance_m", quantiles(clearance)},
                      {"max_tracking_error_deg", quantiles(tracking)},
                      {"path_length_rad", quantiles(length)},
                      {"time_to_goal_s", quantiles(time_to_goal)}};
    nlohmann::json fails = nlohmann::json::array();
    for (const nlohmann::json& r : records)
        if (flag(r, "collision") || !flag(r, "reached_goal"))
            fails.push_back({{"index", r["index"]}, {"name", r.value("name", "")}, {"status", r.value("status", "")},
                             {"collision", flag(r, "collision")}});
    j["failing_runs"] = fails;
    j["verdict"] = collisions > 0 ? "collision" : "no_collision";
    return j;
}

nlohmann::json summarise_timings(const std::vector<SceneTiming>& timings) {
    std::vector<double> plan, wall, rtf;
    for (const SceneTiming& t : timings) {
        plan.push_back(t.plan_time_ms);
        wall.push_back(t.wall_time_s);
        if (t.real_time_factor > 0) rtf.push_back(t.real_time_factor);
    }
    return {{"plan_time_ms", quantiles(plan)}, {"wall_time_s", quantiles(wall)}, {"real_time_factor", quantiles(rtf)}};
}

}  // namespace armcampaign
