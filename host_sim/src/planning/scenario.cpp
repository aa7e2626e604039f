#include "armsim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <stdexcept>

#include "armsim/json_check.hpp"
#include "armsim/obstacle_io.hpp"

#if __has_include("armsim/arm_model_json.hpp")
#include "armsim/arm_model_json.hpp"
#define ARMSIM_HAVE_ARM_JSON 1
#endif

namespace armsim {

namespace {

using nlohmann::json;

std::string num(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
}

// Validation with the file and the JSON path in every message.
struct Reader {
    std::string file;

    [[noreturn]] void fail(const std::string& field, const std::string& why) const {
        throw std::runtime_error(file + ": " + field + ": " + why);
    }

    void object(const json& o, const std::string& path, std::initializer_list<const char*> allowed) const {
        if (!o.is_object()) fail(path.empty() ? "(top level)" : path, "must be a JSON object");
        for (auto it = o.begin(); it != o.end(); ++it) {
            bool ok = false;
            for (const char* a : allowed) ok = ok || it.key() == a;
            if (!ok) fail(join(path, it.key()), "unknown key");
        }
    }
    static std::string join(const std::string& path, const std::string& key) {
        return path.empty() ? key : path + "." + key;
    }
    const json& need(const json& o, const std::string& path, const char* key) const {
        if (!o.contains(key)) fail(join(path, key), "missing (required)");
        return o.at(key);
    }
    double number(const json& v, const std::string& path) const {
        if (!v.is_number()) fail(path, "must be a number, got " + v.dump());
        const double x = v.get<double>();
        if (!std::isfinite(x)) fail(path, "must be finite, got " + num(x));
        return x;
    }
    double positive(const json& v, const std::string& path) const {
        const double x = number(v, path);
        if (!(x > 0)) fail(path, "must be > 0, got " + num(x));
        return x;
    }
    double non_negative(const json& v, const std::string& path) const {
        const double x = number(v, path);
        if (!(x >= 0)) fail(path, "must be >= 0, got " + num(x));
        return x;
    }
    bool boolean(const json& v, const std::string& path) const {
        if (!v.is_boolean()) fail(path, "must be true or false, got " + v.dump());
        return v.get<bool>();
    }
    std::string string(const json& v, const std::string& path) const {
        if (!v.is_string()) fail(path, "must be a string, got " + v.dump());
        return v.get<std::string>();
    }
    JointVec vec3(const json& v, const std::string& path) const {
        if (!v.is_array() || v.size() != 3) fail(path, "must be an array of 3 numbers, got " + v.dump());
        JointVec r;
        for (int i = 0; i < 3; ++i) r[i] = number(v[i], path + "[" + std::to_string(i) + "]");
        return r;
    }
    // A number or [a, s, e], each > 0.
    JointVec per_joint_positive(const json& v, const std::string& path) const {
        if (v.is_number()) return JointVec::Constant(positive(v, path));
        const JointVec r = vec3(v, path);
        for (int i = 0; i < 3; ++i)
            if (!(r[i] > 0)) fail(path + "[" + std::to_string(i) + "]", "must be > 0, got " + num(r[i]));
        return r;
    }
};

const char* kJointName[3] = {"alpha", "sigma", "eta"};

Endpoint read_endpoint(const Reader& rd, const json& v, const std::string& path, const ArmModel& arm) {
    rd.object(v, path, {"joints_deg", "position_m"});
    const bool j = v.contains("joints_deg"), p = v.contains("position_m");
    if (j == p) rd.fail(path, "needs exactly one of joints_deg or position_m");
    if (p) return Endpoint::position(rd.vec3(v["position_m"], path + ".position_m"));
    const JointVec d = rd.vec3(v["joints_deg"], path + ".joints_deg");
    for (int i = 0; i < 3; ++i) {
        const double lo = arm.q_min[i] * kDegPerRad, hi = arm.q_max[i] * kDegPerRad;
        if (d[i] < lo - 1e-9 || d[i] > hi + 1e-9)
            rd.fail(path + ".joints_deg[" + std::to_string(i) + "]",
                    std::string("must be within [") + num(lo) + ", " + num(hi) + "] deg (" + kJointName[i] +
                        " range), got " + num(d[i]));
    }
    return Endpoint::joints(d * kRadPerDeg);
}

// Parse obstacles through the geometry loader, then name the field the way
// the user wrote it (the loader thinks it is reading "obstacles[0]").
ObstacleSet event_obstacles(const Reader& rd, const json& elem, const std::string& path, const std::string& base_dir) {
    try {
        return obstacles_from_json(json::array({elem}), rd.file, base_dir);
    } catch (const std::runtime_error& e) {
        std::string m = e.what();
        const std::string key = "obstacles[0]";
        const size_t at = m.find(key);
        if (at != std::string::npos) m.replace(at, key.size(), path);
        throw std::runtime_error(m);
    }
}

}  // namespace

namespace {
Scenario scenario_from_json_unchecked(const json& doc, const std::string& file, const std::string& base_dir) {
    const Reader rd{file};
    rd.object(doc, "", {"name", "description", "seed", "arm", "obstacles", "start", "goal", "planner", "margin",
                        "link_radius_m", "self_collision", "sil"});
    Scenario sc;
    sc.file = file;
    sc.name = rd.string(rd.need(doc, "", "name"), "name");
    if (sc.name.empty()) rd.fail("name", "must not be empty");
    if (doc.contains("description")) sc.description = rd.string(doc["description"], "description");
    if (doc.contains("seed")) {
        const json& s = doc["seed"];
        if (!s.is_number_integer() || s.get<long long>() < 0) rd.fail("seed", "must be an integer >= 0, got " + s.dump());
        sc.seed = s.get<uint64_t>();
    }
    if (doc.contains("arm")) {
#ifdef ARMSIM_HAVE_ARM_JSON
        sc.arm = arm_model_from_json(doc["arm"], file + ": arm");
#else
        rd.fail("arm", "arm overrides are not supported by this build (no arm_model_json.hpp)");
#endif
    }

    // Planner block first: its joint ranges bound the start and goal.
    PlannerConfig& pc = sc.planner;
    pc.seed = sc.seed;
    pc.lazy_map = true;  // proven equal to the full map (tests/host_sim/test_lazy_map)
    sc.planning_arm = sc.arm;
    if (doc.contains("planner")) {
        const json& p = doc["planner"];
        const std::string P = "planner";
        rd.object(p, P, {"algorithm", "spacing_deg", "map_method", "map", "shortcut", "joint_weights", "timeout_s",
                         "max_expansions", "refine_depth", "link3_pieces", "lidar_spacing_m", "joint_ranges_deg",
                         "threads"});
        if (p.contains("algorithm")) {
            const std::string a = rd.string(p["algorithm"], P + ".algorithm");
            if (!planner_from_string(a, &pc.planner))
                rd.fail(P + ".algorithm", "must be one of dijkstra, astar, bfs, bellman_ford, got \"" + a + "\"");
        }
        if (p.contains("spacing_deg")) {
            pc.spacing_deg = rd.positive(p["spacing_deg"], P + ".spacing_deg");
            if (pc.spacing_deg < 0.1 || pc.spacing_deg > 30)
                rd.fail(P + ".spacing_deg", "must be within [0.1, 30] deg, got " + num(pc.spacing_deg));
        }
        if (p.contains("map_method")) {
            const std::string m = rd.string(p["map_method"], P + ".map_method");
            if (m == "certified") pc.method = MapMethod::kCertified;
            else if (m == "thesis_method2") pc.method = MapMethod::kThesisMethod2;
            else rd.fail(P + ".map_method", "must be \"certified\" or \"thesis_method2\", got \"" + m + "\"");
        }
        if (p.contains("map")) {
            const std::string m = rd.string(p["map"], P + ".map");
            if (m == "lazy") pc.lazy_map = true;
            else if (m == "full") pc.lazy_map = false;
            else rd.fail(P + ".map", "must be \"lazy\" or \"full\", got \"" + m + "\"");
        }
        if (p.contains("shortcut")) pc.shortcut = rd.boolean(p["shortcut"], P + ".shortcut");
        if (p.contains("joint_weights")) pc.weights = rd.per_joint_positive(p["joint_weights"], P + ".joint_weights");
        if (p.contains("timeout_s")) pc.limits.timeout_s = rd.positive(p["timeout_s"], P + ".timeout_s");
        if (p.contains("max_expansions")) {
            const json& v = p["max_expansions"];
            if (!v.is_number_integer() || v.get<long long>() < 0)
                rd.fail(P + ".max_expansions", "must be an integer >= 0 (0 = unlimited), got " + v.dump());
            pc.limits.max_expansions = v.get<uint64_t>();
        }
        if (p.contains("refine_depth")) {
            const json& v = p["refine_depth"];
            if (!v.is_number_integer() || v.get<int>() < 0 || v.get<int>() > 4)
                rd.fail(P + ".refine_depth", "must be an integer in [0, 4], got " + v.dump());
            pc.clearance.refine_depth = v.get<int>();
        }
        if (p.contains("link3_pieces")) {
            const json& v = p["link3_pieces"];
            if (!v.is_number_integer() || v.get<int>() < 1 || v.get<int>() > 16)
                rd.fail(P + ".link3_pieces", "must be an integer in [1, 16], got " + v.dump());
            pc.clearance.link3_pieces = v.get<int>();
        }
        if (p.contains("threads")) {
            const json& v = p["threads"];
            if (!v.is_number_integer() || v.get<int>() < 1 || v.get<int>() > 64)
                rd.fail(P + ".threads", "must be an integer in [1, 64], got " + v.dump());
            pc.threads = v.get<int>();
        }
        if (p.contains("lidar_spacing_m")) pc.lidar_spacing_m = rd.positive(p["lidar_spacing_m"], P + ".lidar_spacing_m");
        if (p.contains("joint_ranges_deg")) {
            const json& r = p["joint_ranges_deg"];
            const std::string R = P + ".joint_ranges_deg";
            rd.object(r, R, {"alpha", "sigma", "eta"});
            for (int i = 0; i < 3; ++i) {
                if (!r.contains(kJointName[i])) continue;
                const std::string F = R + "." + kJointName[i];
                const json& v = r[kJointName[i]];
                if (!v.is_array() || v.size() != 2) rd.fail(F, "must be [min, max] in degrees, got " + v.dump());
                const double lo = rd.number(v[0], F + "[0]"), hi = rd.number(v[1], F + "[1]");
                const double alo = sc.arm.q_min[i] * kDegPerRad, ahi = sc.arm.q_max[i] * kDegPerRad;
                if (!(lo < hi) || lo < alo - 1e-9 || hi > ahi + 1e-9)
                    rd.fail(F, "must satisfy " + num(alo) + " <= min < max <= " + num(ahi) + ", got [" + num(lo) +
                                   ", " + num(hi) + "]");
                sc.planning_arm.q_min[i] = lo * kRadPerDeg;
                sc.planning_arm.q_max[i] = hi * kRadPerDeg;
            }
        }
    }
    try {
        (void)JointGrid::make(sc.planning_arm, pc.spacing_deg);
    } catch (const std::invalid_argument& e) {
        rd.fail("planner.spacing_deg", e.what());
    }

    pc.clearance.link_radius_m = sc.arm.link_radius;
    if (doc.contains("link_radius_m")) pc.clearance.link_radius_m = rd.non_negative(doc["link_radius_m"], "link_radius_m");
    SafetyMargin& m = pc.clearance.margin;
    m.e_s_rad = 2 * kPi / sc.arm.encoder_counts_per_rev;  // one count
    if (doc.contains("margin")) {
        const json& g = doc["margin"];
        rd.object(g, "margin", {"e_ss_deg", "e_s_counts", "e_l_m", "r_theta_m"});
        if (g.contains("e_ss_deg")) m.e_ss_rad = rd.non_negative(g["e_ss_deg"], "margin.e_ss_deg") * kRadPerDeg;
        if (g.contains("e_s_counts"))
            m.e_s_rad = rd.non_negative(g["e_s_counts"], "margin.e_s_counts") * 2 * kPi / sc.arm.encoder_counts_per_rev;
        if (g.contains("e_l_m")) m.e_l_m = rd.non_negative(g["e_l_m"], "margin.e_l_m");
        if (g.contains("r_theta_m")) m.r_theta_m = rd.non_negative(g["r_theta_m"], "margin.r_theta_m");
        if (m.joint_rad() > 10 * kRadPerDeg) rd.fail("margin", "joint-space margin above 10 deg leaves no free space");
    }
    if (doc.contains("self_collision")) {
        const json& s = doc["self_collision"];
        rd.object(s, "self_collision", {"enabled", "base_column_radius_m", "base_column_height_m"});
        SelfCollisionSpec& sp = pc.clearance.self;
        if (s.contains("enabled")) sp.enabled = rd.boolean(s["enabled"], "self_collision.enabled");
        if (s.contains("base_column_radius_m"))
            sp.column_radius_m = rd.non_negative(s["base_column_radius_m"], "self_collision.base_column_radius_m");
        if (s.contains("base_column_height_m"))
            sp.column_height_m = rd.non_negative(s["base_column_height_m"], "self_collision.base_column_height_m");
    }

    const json& obs = rd.need(doc, "", "obstacles");
    if (!obs.is_array()) rd.fail("obstacles", "must be an array, got " + obs.dump());
    const ObstacleScene scene = obstacle_scene_from_json(obs, file, base_dir);
    sc.obstacles = scene.planner;
    sc.obstacles_truth = scene.truth;

    sc.start = read_endpoint(rd, rd.need(doc, "", "start"), "start", sc.planning_arm);
    sc.goal = read_endpoint(rd, rd.need(doc, "", "goal"), "goal", sc.planning_arm);

    if (doc.contains("sil")) {
        const json& s = doc["sil"];
        const std::string S = "sil";
        rd.object(s, S, {"tolerance_deg", "shaping", "lowpass_pole_rad_s", "max_joint_velocity_dps",
                         "max_joint_accel_dps2", "timeout_s", "events"});
        SilSpec& sil = sc.sil;
        if (s.contains("tolerance_deg")) sil.tolerance_deg = rd.positive(s["tolerance_deg"], S + ".tolerance_deg");
        if (s.contains("shaping")) {
            sil.shaping = rd.string(s["shaping"], S + ".shaping");
            if (sil.shaping != "lowpass" && sil.shaping != "linear" && sil.shaping != "step")
                rd.fail(S + ".shaping", "must be \"lowpass\", \"linear\" or \"step\", got \"" + sil.shaping + "\"");
        }
        if (s.contains("lowpass_pole_rad_s")) sil.lowpass_pole_rad_s = rd.positive(s["lowpass_pole_rad_s"], S + ".lowpass_pole_rad_s");
        if (s.contains("max_joint_velocity_dps"))
            sil.max_velocity_dps = rd.per_joint_positive(s["max_joint_velocity_dps"], S + ".max_joint_velocity_dps");
        if (s.contains("max_joint_accel_dps2"))
            sil.max_accel_dps2 = rd.per_joint_positive(s["max_joint_accel_dps2"], S + ".max_joint_accel_dps2");
        if (s.contains("timeout_s")) sil.timeout_s = rd.positive(s["timeout_s"], S + ".timeout_s");
        if (s.contains("events")) {
            const json& ev = s["events"];
            if (!ev.is_array()) rd.fail(S + ".events", "must be an array, got " + ev.dump());
            for (size_t i = 0; i < ev.size(); ++i) {
                const std::string E = S + ".events[" + std::to_string(i) + "]";
                const json& e = ev[i];
                rd.object(e, E, {"t_s", "add_sphere", "add_obstacle", "remove_obstacle", "set_goal", "torque_pulse"});
                SilEvent out;
                out.t_s = rd.non_negative(rd.need(e, E, "t_s"), E + ".t_s");
                const int n = static_cast<int>(e.contains("add_sphere")) + static_cast<int>(e.contains("add_obstacle")) +
                              static_cast<int>(e.contains("remove_obstacle")) + static_cast<int>(e.contains("set_goal")) +
                              static_cast<int>(e.contains("torque_pulse"));
                if (n != 1)
                    rd.fail(E, "needs exactly one action: add_sphere, add_obstacle, remove_obstacle, set_goal or "
                               "torque_pulse");
                if (e.contains("add_sphere")) {
                    json sp = e["add_sphere"];
                    if (!sp.is_object()) rd.fail(E + ".add_sphere", "must be {\"centre\": [x, y, z], \"radius\": r}");
                    if (sp.contains("type")) rd.fail(E + ".add_sphere.type", "unknown key (the type is implied)");
                    sp["type"] = "sphere";
                    out.add = event_obstacles(rd, sp, E + ".add_sphere", base_dir);
                } else if (e.contains("add_obstacle")) {
                    out.add = event_obstacles(rd, e["add_obstacle"], E + ".add_obstacle", base_dir);
                } else if (e.contains("torque_pulse")) {
                    const std::string T = E + ".torque_pulse";
                    const json& tp = e["torque_pulse"];
                    rd.object(tp, T, {"torque_nm", "duration_s"});
                    out.kind = SilEvent::Kind::kTorquePulse;
                    out.torque_nm = rd.vec3(rd.need(tp, T, "torque_nm"), T + ".torque_nm");
                    out.duration_s = rd.positive(rd.need(tp, T, "duration_s"), T + ".duration_s");
                } else if (e.contains("remove_obstacle")) {
                    out.kind = SilEvent::Kind::kRemoveObstacle;
                    const json& v = e["remove_obstacle"];
                    if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() >= static_cast<long long>(obs.size()))
                        rd.fail(E + ".remove_obstacle",
                                "must be an index into obstacles (0.." + std::to_string(static_cast<long long>(obs.size()) - 1) + "), got " + v.dump());
                    out.remove_index = v.get<int>();
                    // The element's own shapes (the set a removal takes out).
                    // A LIDAR scan is a view of other elements, not a thing
                    // that can go away by itself.
                    const json& el = obs[static_cast<size_t>(out.remove_index)];
                    if (el.is_object() && el.contains("lidar"))
                        rd.fail(E + ".remove_obstacle", "obstacles[" + std::to_string(out.remove_index) +
                                                            "] is a LIDAR scan; only a shape or an explicit point "
                                                            "cloud can be removed");
                    for (size_t j = 0; j < obs.size(); ++j) {
                        if (!obs[j].is_object() || !obs[j].contains("lidar") || !obs[j]["lidar"].is_object()) continue;
                        const json of = obs[j]["lidar"].value("of", json("all"));
                        bool seen = of == json("all") || of == json(out.remove_index);
                        if (of.is_array())
                            for (const auto& x : of) seen = seen || x == json(out.remove_index);
                        if (seen)
                            rd.fail(E + ".remove_obstacle",
                                    "obstacles[" + std::to_string(out.remove_index) + "] is seen by the LIDAR scan obstacles[" +
                                        std::to_string(j) + "]; removing it would need a new scan, which the SIL runner "
                                                            "does not simulate");
                    }
                    out.remove = obstacle_scene_from_json(json::array({el}), file, base_dir).truth;
                } else {
                    out.kind = SilEvent::Kind::kSetGoal;
                    out.goal = read_endpoint(rd, e["set_goal"], E + ".set_goal", sc.planning_arm);
                }
                sil.events.push_back(out);
            }
            std::stable_sort(sil.events.begin(), sil.events.end(),
                             [](const SilEvent& a, const SilEvent& b) { return a.t_s < b.t_s; });
        }
    }
    return sc;
}
}  // namespace

Scenario scenario_from_json(const json& doc, const std::string& file, const std::string& base_dir) {
    try {
        return scenario_from_json_unchecked(doc, file, base_dir);
    } catch (const json::exception& e) {
        throw std::runtime_error(file + ": " + e.what());  // a conversion the checks missed
    }
}

Scenario load_scenario(const std::string& path) {
    const json doc = jsonck::parse_file(path);
    const size_t slash = path.find_last_of('/');
    const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash);
    return scenario_from_json(doc, path, dir);
}

}  // namespace armsim
