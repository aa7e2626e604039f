#include "armsim/ndplan/scenario.hpp"

#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include "armsim/json_check.hpp"
#include "armsim/ndplan/cluster.hpp"
#include "armsim/ndplan/hull.hpp"

namespace armsim {
namespace nd {

using nlohmann::json;
namespace ck = jsonck;

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string idx(const std::string& field, size_t i) { return field + "[" + std::to_string(i) + "]"; }

std::string num(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
}

double element(const json& v, const std::string& where, const std::string& field, double lo, double hi,
               bool open_lo, const std::string& what) {
    if (!v.is_number()) ck::fail(where, field, what, v);
    const double x = v.get<double>();
    if (!std::isfinite(x) || (open_lo ? !(x > lo) : !(x >= lo)) || !(x <= hi)) ck::fail(where, field, what, v);
    return x;
}

// A number for every axis, or an array of n numbers.
Values per_axis(const json& doc, const std::string& where, const char* field, int n, double lo, double hi,
                bool open_lo, const std::string& what) {
    const auto it = doc.find(field);
    if (it == doc.end()) ck::fail(ck::join(where, field), "expected " + what + " or an array of " + std::to_string(n) + ", missing");
    Values out{};
    if (it->is_array()) {
        if (it->size() != static_cast<size_t>(n))
            ck::fail(where, field, "an array of " + std::to_string(n) + " numbers (one per axis)", *it);
        for (int a = 0; a < n; ++a) out[a] = element((*it)[a], where, idx(field, a), lo, hi, open_lo, what);
    } else {
        const double x = element(*it, where, field, lo, hi, open_lo, what);
        for (int a = 0; a < n; ++a) out[a] = x;
    }
    return out;
}

Values point_of(const json& v, const std::string& where, const std::string& field, int n) {
    if (!v.is_array() || v.size() != static_cast<size_t>(n))
        ck::fail(where, field, "an array of " + std::to_string(n) + " finite numbers", v);
    Values p{};
    for (int a = 0; a < n; ++a) p[a] = element(v[a], where, idx(field, a), -kInf, kInf, false, "a finite number");
    return p;
}

// An array of points; hull_check: they must make an n-D hull.
std::vector<double> point_set(const json& v, const std::string& where, const std::string& field, int n,
                              bool hull_check) {
    if (!v.is_array() || v.empty()) ck::fail(where, field, "a non-empty array of points", v);
    std::vector<double> pts;
    for (size_t j = 0; j < v.size(); ++j) {
        const Values p = point_of(v[j], where, idx(field, j), n);
        pts.insert(pts.end(), p.begin(), p.begin() + n);
    }
    if (hull_check) {
        try {
            check_hull_points(pts.data(), v.size(), n);
        } catch (const std::invalid_argument& e) {
            ck::fail(ck::join(where, field), e.what());
        }
    }
    return pts;
}

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1p-53; }

void read_obstacle(const json& o, const std::string& where, int n, int object, std::vector<ConvexPiece>* out) {
    ck::require_object(o, where);
    ck::reject_unknown_keys(o, where, {"points", "pieces", "cloud", "clusters"});
    const int kinds = ck::has(o, "points") + ck::has(o, "pieces") + ck::has(o, "cloud");
    if (kinds != 1) ck::fail(where, "needs exactly one of points, pieces or cloud");
    if (ck::has(o, "clusters") && !ck::has(o, "cloud")) ck::fail(ck::join(where, "clusters"), "only goes with cloud");
    if (ck::has(o, "points")) {
        out->push_back({point_set(o["points"], where, "points", n, true), object});
    } else if (ck::has(o, "pieces")) {
        const json& ps = o["pieces"];
        if (!ps.is_array() || ps.empty()) ck::fail(where, "pieces", "a non-empty array of point sets", ps);
        for (size_t i = 0; i < ps.size(); ++i) out->push_back({point_set(ps[i], where, idx("pieces", i), n, true), object});
    } else {
        const std::vector<double> cloud = point_set(o["cloud"], where, "cloud", n, false);
        const size_t k = cloud.size() / n;
        const long long m = ck::integer(o, where, "clusters", 1, static_cast<long long>(k),
                                        "an integer in [1, " + std::to_string(k) + "] (at most the points)");
        const auto parts = split_into_clusters(cloud.data(), k, n, static_cast<int>(m));
        for (size_t i = 0; i < parts.size(); ++i) {
            try {
                check_hull_points(parts[i].data(), parts[i].size() / n, n);
            } catch (const std::invalid_argument& e) {
                ck::fail(ck::join(where, "cloud"), "cluster " + std::to_string(i) + " of " +
                                                       std::to_string(parts.size()) + ": " + e.what() +
                                                       " (use fewer clusters)");
            }
            out->push_back({parts[i], object});
        }
    }
}

}  // namespace

std::vector<ConvexPiece> table_b3_obstacles(const NdGrid& g, const Values& hi, const TableB3Spec& spec,
                                            const Values& growth, const Values& start, const Values& goal,
                                            int first_object) {
    const int n = g.dim;
    for (int a = 0; a < n; ++a)
        if (spec.spread > hi[a] - g.lo[a])
            throw std::invalid_argument("spread " + num(spec.spread) + " exceeds the range of axis " +
                                        std::to_string(a) + " (" + num(hi[a] - g.lo[a]) + ")");
    std::mt19937_64 rng(spec.seed);
    std::vector<ConvexPiece> out;
    for (int o = 0; o < spec.objects; ++o) {
        ConvexPiece pc;
        pc.object = first_object + o;
        for (int draw = 0;; ++draw) {
            if (draw == 10000)
                throw std::invalid_argument("object " + std::to_string(o) + " cannot be placed clear of start and goal");
            Values c{}, lo{}, up{};
            for (int a = 0; a < n; ++a) {
                c[a] = g.lo[a] + spec.spread / 2 + uniform01(rng) * (hi[a] - g.lo[a] - spec.spread);
                lo[a] = kInf;
                up[a] = -kInf;
            }
            pc.points.resize(static_cast<size_t>(spec.points) * n);
            for (int j = 0; j < spec.points; ++j)
                for (int a = 0; a < n; ++a) {
                    const double x = c[a] + (uniform01(rng) - 0.5) * spec.spread;
                    pc.points[static_cast<size_t>(j) * n + a] = x;
                    lo[a] = std::min(lo[a], x);
                    up[a] = std::max(up[a], x);
                }
            bool holds_start = true, holds_goal = true;
            for (int a = 0; a < n; ++a) {
                holds_start = holds_start && start[a] >= lo[a] - growth[a] && start[a] <= up[a] + growth[a];
                holds_goal = holds_goal && goal[a] >= lo[a] - growth[a] && goal[a] <= up[a] + growth[a];
            }
            if (!holds_start && !holds_goal) break;
        }
        out.push_back(std::move(pc));
    }
    return out;
}

Values scenario_growth(const NdScenario& sc) {
    Values r{};
    for (int a = 0; a < sc.grid.dim; ++a) r[a] = sc.grid.step[a] / 2 + sc.margin[a];
    return r;
}

NdScenario nd_scenario_from_json(const json& doc, const std::string& file, const uint64_t* seed_override) {
    const std::string top = file + ":";
    ck::require_object(doc, top);
    ck::reject_unknown_keys(doc, top,
                            {"name", "description", "dimension", "lo", "hi", "step", "wrap", "weights", "margin",
                             "max_axes", "planner", "occupancy", "start", "goal", "obstacles", "generator", "limits"});
    NdScenario sc;
    sc.name = ck::has(doc, "name") ? ck::string(doc, top, "name") : file;
    const int n = static_cast<int>(ck::integer(doc, top, "dimension", kMinDim, kMaxDim, "an integer in [2, 9]"));
    const Values lo = per_axis(doc, top, "lo", n, -kInf, kInf, false, "a finite number");
    sc.hi = per_axis(doc, top, "hi", n, -kInf, kInf, false, "a finite number");
    for (int a = 0; a < n; ++a)
        if (!(sc.hi[a] > lo[a])) {
            const json& h = doc["hi"];
            ck::fail(top, h.is_array() ? idx("hi", a) : "hi", "a number > lo (" + num(lo[a]) + ")", h.is_array() ? h[a] : h);
        }
    const Values step = per_axis(doc, top, "step", n, 0, kInf, true, "a number > 0");
    std::array<bool, kMaxDim> wrap{};
    if (ck::has(doc, "wrap")) {
        const json& w = doc["wrap"];
        if (w.is_boolean()) {
            for (int a = 0; a < n; ++a) wrap[a] = w.get<bool>();
        } else {
            if (!w.is_array() || w.size() != static_cast<size_t>(n))
                ck::fail(top, "wrap", "true, false or an array of " + std::to_string(n) + " of them", w);
            for (int a = 0; a < n; ++a) {
                if (!w[a].is_boolean()) ck::fail(top, idx("wrap", a), "true or false", w[a]);
                wrap[a] = w[a].get<bool>();
            }
        }
    }
    try {
        sc.grid = NdGrid::make(n, lo.data(), sc.hi.data(), step.data(), wrap.data());
    } catch (const std::invalid_argument& e) {
        ck::fail(ck::join(top, "step"), e.what());
    }
    if (ck::has(doc, "margin")) sc.margin = per_axis(doc, top, "margin", n, 0, kInf, false, "a number >= 0");
    if (ck::has(doc, "weights")) sc.search.weights = per_axis(doc, top, "weights", n, 0, kInf, true, "a number > 0");
    sc.search.max_axes = ck::has(doc, "max_axes")
                             ? static_cast<int>(ck::integer(doc, top, "max_axes", 1, n,
                                                            "an integer in [1, " + std::to_string(n) + "] (the dimension)"))
                             : 0;
    if (ck::has(doc, "planner")) {
        const std::string p = ck::string(doc, top, "planner");
        if (!planner_from_string(p, &sc.search.planner) ||
            (sc.search.planner != PlannerKind::kAStar && sc.search.planner != PlannerKind::kDijkstra))
            ck::fail(top, "planner", "\"astar\" or \"dijkstra\"", doc["planner"]);
    }
    if (ck::has(doc, "occupancy")) {
        if (!occupancy_from_string(ck::string(doc, top, "occupancy"), &sc.occupancy))
            ck::fail(top, "occupancy", "\"auto\", \"halfspace\" or \"lp\"", doc["occupancy"]);
    }
    for (const char* f : {"start", "goal"}) {
        if (!ck::has(doc, f)) ck::fail(ck::join(top, f), "expected an array of " + std::to_string(n) + " numbers, missing");
        const Values p = point_of(doc[f], top, f, n);
        for (int a = 0; a < n; ++a)
            if (!wrap[a] && (p[a] < lo[a] || p[a] > sc.hi[a]))
                ck::fail(top, idx(f, a), "a number within the axis range [" + num(lo[a]) + ", " + num(sc.hi[a]) + "]",
                         doc[f][a]);
        (f[0] == 's' ? sc.start : sc.goal) = p;
    }
    if (ck::has(doc, "limits")) {
        const std::string w = top + " limits";
        const json& l = doc["limits"];
        ck::require_object(l, w);
        ck::reject_unknown_keys(l, w, {"timeout_s", "max_expansions"});
        if (ck::has(l, "timeout_s")) sc.search.limits.timeout_s = ck::number(l, w, "timeout_s", 0, kInf, "a number >= 0 (s)");
        if (ck::has(l, "max_expansions"))
            sc.search.limits.max_expansions = static_cast<uint64_t>(
                ck::integer(l, w, "max_expansions", 0, std::numeric_limits<long long>::max(), "an integer >= 0"));
    }
    if (ck::has(doc, "obstacles")) {
        const json& obs = doc["obstacles"];
        if (!obs.is_array()) ck::fail(top, "obstacles", "an array of obstacles", obs);
        for (size_t i = 0; i < obs.size(); ++i)
            read_obstacle(obs[i], top + " " + idx("obstacles", i), n, sc.objects++, &sc.pieces);
    }
    if (ck::has(doc, "generator")) {
        const std::string w = top + " generator";
        const json& g = doc["generator"];
        ck::require_object(g, w);
        ck::reject_unknown_keys(g, w, {"objects", "points", "spread", "seed"});
        TableB3Spec& s = sc.generator;
        if (ck::has(g, "objects")) s.objects = static_cast<int>(ck::integer(g, w, "objects", 0, 100000, "an integer in [0, 100000]"));
        if (ck::has(g, "points"))
            s.points = static_cast<int>(ck::integer(g, w, "points", n + 1, 100000,
                                                    "an integer in [" + std::to_string(n + 1) + ", 100000] (n + 1 at least)"));
        if (ck::has(g, "spread")) s.spread = ck::number_above(g, w, "spread", 0, kInf, "a number > 0");
        if (ck::has(g, "seed"))
            s.seed = static_cast<uint64_t>(ck::integer(g, w, "seed", 0, std::numeric_limits<long long>::max(), "an integer >= 0"));
        if (seed_override) s.seed = *seed_override;
        sc.generated = true;
        try {
            auto gen = table_b3_obstacles(sc.grid, sc.hi, s, scenario_growth(sc), sc.start, sc.goal, sc.objects);
            sc.objects += s.objects;
            sc.pieces.insert(sc.pieces.end(), gen.begin(), gen.end());
        } catch (const std::invalid_argument& e) {
            ck::fail(w, e.what());
        }
    }
    return sc;
}

NdScenario load_nd_scenario(const std::string& path, const uint64_t* seed_override) {
    std::ifstream f(path);
    if (!f) throw std::runtime_error(path + ": cannot open scenario file");
    json doc;
    try {
        doc = json::parse(f);
    } catch (const json::exception& e) {  // parse_error, and out_of_range for 1e999
        throw std::runtime_error(path + ": not valid JSON: " + e.what());
    }
    return nd_scenario_from_json(doc, path, seed_override);
}

}  // namespace nd
}  // namespace armsim
