#include "armsim/planner.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "armsim/collision_check.hpp"
#include "armsim/kinematics.hpp"
#include "armsim/lidar.hpp"

namespace armsim {

double joint_distance(const JointVec& a, const JointVec& b, const JointVec& w) {
    JointVec d = b - a;
    d[0] = wrap_angle(d[0]);
    return d.cwiseProduct(w).norm();
}

namespace {
MapOptions map_options(const PlannerConfig& cfg) {
    MapOptions mo;
    mo.spacing_deg = cfg.spacing_deg;
    mo.clearance = cfg.clearance;
    mo.threads = cfg.threads;
    mo.progress = cfg.progress;
    return mo;
}
}  // namespace

Planner::Planner(const ArmModel& arm, const ObstacleSet& obs, const PlannerConfig& cfg)
    : arm_(arm), cfg_(cfg), obs_(obs) {
    for (int j = 0; j < 3; ++j)
        if (!(cfg.weights[j] > 0)) throw std::invalid_argument("joint weights must be > 0");
    cert_ = std::make_unique<ClearanceCertifier>(arm, obs, cfg.clearance);
    const MapOptions mo = map_options(cfg);
    if (cfg.method == MapMethod::kCertified && cfg.lazy_map) {
        lazy_ = std::make_unique<LazyCSpaceMap>(arm, obs, mo);
    } else if (cfg.method == MapMethod::kCertified) {
        map_ = build_cspace_map(arm, obs, mo, &stats_);
        map_built_ = true;
    } else {
        // Method 2 works on points only: sample the shapes like the thesis's
        // simulated LIDAR, keep any given point cloud as it is.
        const auto t0 = std::chrono::steady_clock::now();
        ObstacleSet shapes = obs;
        shapes.points.clear();
        std::vector<Vec3> pts;
        if (!shapes.empty()) pts = lidar_sample(shapes, cfg.lidar_spacing_m, cfg.seed);
        pts.insert(pts.end(), obs.points.begin(), obs.points.end());
        map_ = build_cspace_map_method2(arm, pts, mo, &stats_);
        stats_.build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        map_built_ = true;
    }
}

namespace {
// Elements of x not in y and of y not in x, with multiplicity (sorted copies).
template <class T, class Less>
void sym_diff(std::vector<T> x, std::vector<T> y, const Less& less, std::vector<T>* out) {
    std::sort(x.begin(), x.end(), less);
    std::sort(y.begin(), y.end(), less);
    std::set_symmetric_difference(x.begin(), x.end(), y.begin(), y.end(), std::back_inserter(*out), less);
}
bool vec_less(const Vec3& a, const Vec3& b) {
    return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
}
}  // namespace

ObstacleSet obstacle_difference(const ObstacleSet& a, const ObstacleSet& b) {
    ObstacleSet d;
    sym_diff(a.spheres, b.spheres, [](const Sphere& x, const Sphere& y) {
        return vec_less(x.centre, y.centre) || (x.centre == y.centre && x.radius < y.radius);
    }, &d.spheres);
    sym_diff(a.boxes, b.boxes, [](const Box& x, const Box& y) {
        return vec_less(x.lo, y.lo) || (x.lo == y.lo && vec_less(x.hi, y.hi));
    }, &d.boxes);
    // Meshes as triangle soups: the distance is the smallest over triangles,
    // however they are grouped (obstacles_t carries all of them in one mesh).
    Mesh ta, tb, td;
    for (const Mesh& m : a.meshes) ta.triangles.insert(ta.triangles.end(), m.triangles.begin(), m.triangles.end());
    for (const Mesh& m : b.meshes) tb.triangles.insert(tb.triangles.end(), m.triangles.begin(), m.triangles.end());
    sym_diff(ta.triangles, tb.triangles, [](const Triangle& x, const Triangle& y) {
        if (!(x.a == y.a)) return vec_less(x.a, y.a);
        if (!(x.b == y.b)) return vec_less(x.b, y.b);
        return vec_less(x.c, y.c);
    }, &td.triangles);
    if (!td.triangles.empty()) d.meshes.push_back(std::move(td));
    sym_diff(a.points, b.points, vec_less, &d.points);
    return d;
}

Planner::Planner(Planner&& before, const ObstacleSet& now)
    : arm_(before.arm_), cfg_(before.cfg_), obs_(now) {
    cert_ = std::make_unique<ClearanceCertifier>(arm_, now, cfg_.clearance);
    if (before.lazy_) {
        lazy_ = std::make_unique<LazyCSpaceMap>(std::move(*before.lazy_), now, obstacle_difference(before.obs_, now));
        before.lazy_.reset();
    } else {
        *this = Planner(arm_, now, cfg_);
    }
}

const CSpaceMap& Planner::map() const {
    if (!map_built_) {
        map_ = build_cspace_map(arm_, obs_, map_options(cfg_), &stats_);
        map_built_ = true;
    }
    return map_;
}

MapStats Planner::map_stats() const {
    if (!lazy_ || map_built_) return stats_;
    MapStats m;
    m.nodes = lazy_->grid().size();
    m.free_nodes = lazy_->free_nodes();
    m.link3_evaluations = lazy_->link3_evaluations();
    m.bytes = lazy_->bytes();
    return m;
}

const JointGrid& Planner::grid() const { return lazy_ ? lazy_->grid() : map_.grid(); }

bool Planner::node_free(int ia, int is, int ie) const {
    return lazy_ ? lazy_->free(ia, is, ie) : map_.free(ia, is, ie);
}

bool Planner::endpoint_free(const JointVec& q) const {
    if (cfg_.method == MapMethod::kCertified) return cert_->certify_point(q);
    // Method 2 has no certificate: the thesis accepts an end point whose node
    // is not inside a grown region.
    int c[3];
    return map_.grid().nearest(q, c) && node_free(c[0], c[1], c[2]);
}

bool Planner::connect(const JointVec& q, size_t* node) const {
    const JointGrid& g = grid();
    int base[3];
    for (int j = 0; j < 3; ++j) {
        double v = q[j] - g.lo[j];
        if (j == 0 && g.wrap_alpha) v = wrap_angle(v - kPi) + kPi;
        base[j] = static_cast<int>(std::floor(v / g.spacing));
    }
    struct Cand {
        double d;
        size_t idx;
    };
    std::vector<Cand> cands;
    // The 4 x 4 x 4 nodes around q: the cell corners first, then one ring out.
    for (int da = -1; da <= 2; ++da)
        for (int ds = -1; ds <= 2; ++ds)
            for (int de = -1; de <= 2; ++de) {
                int a = base[0] + da;
                const int s = base[1] + ds, e = base[2] + de;
                if (g.wrap_alpha) a = (a % g.n[0] + g.n[0]) % g.n[0];
                if (a < 0 || a >= g.n[0] || s < 0 || s >= g.n[1] || e < 0 || e >= g.n[2]) continue;
                if (!node_free(a, s, e)) continue;
                const size_t idx = g.index(a, s, e);
                cands.push_back({joint_distance(q, g.node(idx), cfg_.weights), idx});
            }
    std::sort(cands.begin(), cands.end(),
              [](const Cand& x, const Cand& y) { return x.d < y.d || (x.d == y.d && x.idx < y.idx); });
    for (const Cand& c : cands) {
        if (cfg_.method != MapMethod::kCertified || cert_->certify_segment(q, g.node(c.idx), g.spacing)) {
            *node = c.idx;
            return true;
        }
    }
    return false;
}

namespace {
// The parts of ClearanceCertifier::certify_point, one at a time.
bool cspace_refine_ok1(const ClearanceCertifier& c, const JointVec& q, double h, int depth) {
    if (c.link1_ok(q[0], h)) return true;
    return depth > 0 && cspace_refine_ok1(c, JointVec(q[0] - 0.5 * h, q[1], q[2]), 0.5 * h, depth - 1) &&
           cspace_refine_ok1(c, JointVec(q[0] + 0.5 * h, q[1], q[2]), 0.5 * h, depth - 1);
}
bool cspace_refine_ok2(const ClearanceCertifier& c, const JointVec& q, double h, int depth) {
    if (c.link2_ok(q[0], q[1], h, h)) return true;
    if (depth <= 0) return false;
    for (int k = 0; k < 4; ++k)
        if (!cspace_refine_ok2(c, JointVec(q[0] + ((k & 1) ? 0.5 : -0.5) * h, q[1] + ((k & 2) ? 0.5 : -0.5) * h, q[2]),
                               0.5 * h, depth - 1))
            return false;
    return true;
}
bool cspace_refine_self(const ClearanceCertifier& c, const JointVec& q, double h, int depth) {
    if (c.self_ok(q[1], q[2], h, h)) return true;
    if (depth <= 0) return false;
    for (int k = 0; k < 4; ++k)
        if (!cspace_refine_self(c, JointVec(q[0], q[1] + ((k & 1) ? 0.5 : -0.5) * h, q[2] + ((k & 2) ? 0.5 : -0.5) * h),
                                0.5 * h, depth - 1))
            return false;
    return true;
}
}  // namespace

std::string Planner::why_blocked(const JointVec& q) const {
    // The pose itself, by the independent checker, obstacle by obstacle.
    ArmModel arm = arm_;
    arm.link_radius = cfg_.clearance.link_radius_m;
    ArmCheckOptions o;
    o.required_clearance_m = cfg_.clearance.margin.metric_m();
    o.base_column_radius_m = cfg_.clearance.self.column_radius_m;
    o.base_column_height_m = cfg_.clearance.self.column_height_m;
    o.self_collision = cfg_.clearance.self.enabled;
    std::string nearest;
    double best = std::numeric_limits<double>::infinity();
    int best_link = 0;
    const auto look = [&](const ObstacleSet& one, const std::string& name) {
        const Clearance c = ArmChecker(arm, one, o).clearance(q);
        if (c.obstacle_m < best) {
            best = c.obstacle_m;
            best_link = c.link;
            nearest = name;
        }
    };
    for (size_t i = 0; i < obs_.spheres.size(); ++i) {
        ObstacleSet one;
        one.spheres.push_back(obs_.spheres[i]);
        look(one, "sphere " + std::to_string(i));
    }
    for (size_t i = 0; i < obs_.boxes.size(); ++i) {
        ObstacleSet one;
        one.boxes.push_back(obs_.boxes[i]);
        look(one, "box " + std::to_string(i));
    }
    for (size_t i = 0; i < obs_.meshes.size(); ++i) {
        ObstacleSet one;
        one.meshes.push_back(obs_.meshes[i]);
        look(one, "mesh " + std::to_string(i));
    }
    if (!obs_.points.empty()) {
        ObstacleSet one;
        one.points = obs_.points;
        look(one, "the point cloud");
    }
    const Clearance self = ArmChecker(arm, ObstacleSet{}, o).clearance(q);
    std::ostringstream os;
    os.precision(3);
    const double need = o.required_clearance_m;
    if (best < need)
        return (os << "the pose itself is blocked: link " << best_link << " is " << best * 1e3 << " mm from "
                   << nearest << " (needs " << need * 1e3 << " mm)",
                os.str());
    if (self.self_m < 0)
        return "the pose itself is blocked: link 3 touches link 1 or the base column (self-collision)";
    // The pose is clear: name the certificate of the margin tube that fails.
    const ClearanceCertifier& c = *cert_;
    const double h = cfg_.clearance.margin.joint_rad();
    const int d = cfg_.clearance.refine_depth + 2;
    std::string part;
    if (!cspace_refine_ok1(c, q, h, d)) part = "link 1";
    else if (!cspace_refine_ok2(c, q, h, d)) part = "link 2";
    else if (!cspace_refine_self(c, q, h, d)) part = "link 3 against link 1 or the base column (self-collision)";
    else part = "link 3";
    os << "the pose itself is clear (nearest: " << nearest << ", " << best * 1e3 << " mm from link " << best_link
       << "), only its margin tube (+-" << h * kDegPerRad << " deg per joint) is blocked, on " << part;
    return os.str();
}

namespace {
bool same_dir(const JointVec& d0, const JointVec& d1) {
    // Collinear and same sense: the cross product vanishes and the dot is positive.
    return d0.cross(d1).norm() <= 1e-9 * d0.norm() * d1.norm() && d0.dot(d1) > 0;
}
JointVec diff(const JointVec& a, const JointVec& b) {
    JointVec d = b - a;
    d[0] = wrap_angle(d[0]);
    return d;
}
}  // namespace

std::vector<JointVec> Planner::make_waypoints(const std::vector<JointVec>& poly) const {
    // 1. Merge collinear runs of grid steps.
    std::vector<JointVec> m;
    for (const JointVec& p : poly) {
        if (!m.empty() && diff(m.back(), p).norm() < 1e-12) continue;
        // A merged segment must stay under half a turn in alpha, or "the short
        // way" between its ends would be the other way round the circle.
        if (m.size() >= 2 && same_dir(diff(m[m.size() - 2], m.back()), diff(m.back(), p)) &&
            std::fabs(diff(m[m.size() - 2], m.back())[0] + diff(m.back(), p)[0]) < 0.5 * kPi)
            m.back() = p;
        else m.push_back(p);
    }
    if (!cfg_.shortcut || cfg_.method != MapMethod::kCertified || m.size() <= 2) return m;
    // 2. Greedy shortcuts: from waypoint i jump to the farthest j whose straight
    // segment is certified.  Certification is not monotone in j, so j is found
    // by doubling then bisection between a certified and a failed index; every
    // accepted segment is certified, which is all the guarantee needs.
    const double step = grid().spacing;
    std::vector<JointVec> out{m[0]};
    size_t i = 0;
    const size_t last = m.size() - 1;
    while (i < last) {
        const size_t none = last + 1;
        size_t good = i + 1, bad = none, span = 2;
        while (i + span <= last && cert_->certify_segment(m[i], m[i + span], step)) {
            good = i + span;
            span *= 2;
        }
        if (i + span <= last) bad = i + span;
        else if (good != last) {
            if (cert_->certify_segment(m[i], m[last], step)) good = last;
            else bad = last;
        }
        while (bad != none && bad > good + 1) {
            const size_t mid = (good + bad) / 2;
            if (cert_->certify_segment(m[i], m[mid], step)) good = mid;
            else bad = mid;
        }
        out.push_back(m[good]);
        i = good;
    }
    return out;
}

PlanResult Planner::plan(const Endpoint& start, const Endpoint& goal, PlannerKind kind) const {
    const auto t0 = std::chrono::steady_clock::now();
    PlanResult r;
    auto finish = [&](PlanStatus s, const std::string& why) {
        r.status = s;
        r.detail = why;
        r.plan_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (lazy_) r.certified_nodes = lazy_->decided_nodes();
        return r;
    };
    auto candidates = [&](const Endpoint& e) {
        if (!e.is_position) {
            JointVec q = e.q;
            q[0] = wrap_angle(q[0]);
            return std::vector<JointVec>{q};
        }
        return inverse_kinematics(arm_, e.p);
    };
    const std::vector<JointVec> sc = candidates(start), gc = candidates(goal);
    if (sc.empty()) return finish(PlanStatus::kStartOutOfReach, "start position has no IK solution in the joint ranges");
    if (gc.empty()) return finish(PlanStatus::kGoalOutOfReach, "goal position has no IK solution in the joint ranges");
    std::vector<JointVec> sf, gf;
    for (const JointVec& q : sc)
        if (endpoint_free(q)) sf.push_back(q);
    if (sf.empty())
        return finish(PlanStatus::kStartInCollision,
                      "no start configuration (of " + std::to_string(sc.size()) + ") is clear by link radius + margin" +
                          (cfg_.method == MapMethod::kCertified ? ": " + why_blocked(sc.front()) : std::string()));
    for (const JointVec& q : gc)
        if (endpoint_free(q)) gf.push_back(q);
    if (gf.empty())
        return finish(PlanStatus::kGoalInCollision,
                      "no goal configuration (of " + std::to_string(gc.size()) + ") is clear by link radius + margin" +
                          (cfg_.method == MapMethod::kCertified ? ": " + why_blocked(gc.front()) : std::string()));

    struct Pair {
        double d;
        size_t i, j;
    };
    std::vector<Pair> pairs;
    for (size_t i = 0; i < sf.size(); ++i)
        for (size_t j = 0; j < gf.size(); ++j) pairs.push_back({joint_distance(sf[i], gf[j], cfg_.weights), i, j});
    std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) {
        return x.d < y.d || (x.d == y.d && (x.i < y.i || (x.i == y.i && x.j < y.j)));
    });

    PlanStatus first_fail = PlanStatus::kNoPath;
    std::string first_why;
    for (const Pair& pr : pairs) {
        const JointVec qs = sf[pr.i], qg = gf[pr.j];
        size_t ns, ng;
        PlanStatus st;
        std::string why;
        SearchResult sr;
        if (!connect(qs, &ns)) {
            st = PlanStatus::kNoPath;
            why = "start cannot be joined to a free grid node by a certified segment";
        } else if (!connect(qg, &ng)) {
            st = PlanStatus::kNoPath;
            why = "goal cannot be joined to a free grid node by a certified segment";
        } else {
            sr = lazy_ ? search_grid(*lazy_, ns, ng, kind, cfg_.weights, cfg_.limits)
                       : search_grid(map_, ns, ng, kind, cfg_.weights, cfg_.limits);
            r.expanded += sr.expanded;
            st = sr.status;
            why = st == PlanStatus::kSolved ? "" : (st == PlanStatus::kTimeout ? "search limit reached" : "start and goal are not connected in the free C-space");
        }
        if (st != PlanStatus::kSolved) {
            if (first_why.empty()) {
                first_fail = st;
                first_why = why;
            }
            if (st == PlanStatus::kTimeout) break;
            continue;
        }
        r.start_q = qs;
        r.goal_q = qg;
        r.grid_path.push_back(qs);
        for (size_t n : sr.nodes) r.grid_path.push_back(grid().node(n));
        r.grid_path.push_back(qg);
        r.grid_cost_rad = sr.cost_rad;
        r.search_bytes = sr.touched_bytes;
        r.waypoints = make_waypoints(r.grid_path);
        for (JointVec& w : r.waypoints) w[0] = wrap_angle(w[0]);
        for (size_t k = 1; k < r.waypoints.size(); ++k)
            r.path_length_rad += joint_distance(r.waypoints[k - 1], r.waypoints[k], cfg_.weights);
        std::ostringstream os;
        os << "start solution " << pr.i + 1 << "/" << sf.size() << ", goal solution " << pr.j + 1 << "/"
           << gf.size();
        return finish(PlanStatus::kSolved, os.str());
    }
    return finish(first_fail, first_why);
}

// ------------------------------------------------------------- output ---

namespace {
void write_atomic(const std::string& path, const std::string& text) {
    const std::string tmp = path + ".tmp." + std::to_string(::getpid());
    {
        std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
        if (!f) throw std::runtime_error(path + ": cannot open for writing");
        f << text;
        f.flush();
        if (!f) {
            std::remove(tmp.c_str());
            throw std::runtime_error(path + ": write failed");
        }
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw std::runtime_error(path + ": rename failed");
    }
}

std::string fmt(double v) {
    char b[32];
    std::snprintf(b, sizeof b, "%.6f", v);
    return b;
}
}  // namespace

void write_waypoints_csv(const std::string& path, const std::vector<JointVec>& wps) {
    std::string s = "index,alpha_deg,sigma_deg,eta_deg\n";
    for (size_t i = 0; i < wps.size(); ++i)
        s += std::to_string(i) + "," + fmt(wps[i][0] * kDegPerRad) + "," + fmt(wps[i][1] * kDegPerRad) + "," +
             fmt(wps[i][2] * kDegPerRad) + "\n";
    write_atomic(path, s);
}

void write_waypoints_json(const std::string& path, const std::string& name, const PlannerConfig& cfg,
                          const PlanResult& r) {
    // Written by hand (not json::dump) so the numbers have a fixed format and
    // the same plan always gives the same bytes.
    std::string s = "{\n";
    s += "  \"scenario\": " + nlohmann::json(name).dump() + ",\n";
    s += "  \"status\": \"" + std::string(to_string(r.status)) + "\",\n";
    s += "  \"planner\": \"" + std::string(to_string(cfg.planner)) + "\",\n";
    s += "  \"map_method\": \"" +
         std::string(cfg.method == MapMethod::kCertified ? "certified" : "thesis_method2") + "\",\n";
    s += "  \"spacing_deg\": " + fmt(cfg.spacing_deg) + ",\n";
    s += "  \"path_length_rad\": " + fmt(r.path_length_rad) + ",\n";
    s += "  \"waypoints_deg\": [";
    for (size_t i = 0; i < r.waypoints.size(); ++i) {
        const JointVec& w = r.waypoints[i];
        s += std::string(i ? ",\n    " : "\n    ") + "[" + fmt(w[0] * kDegPerRad) + ", " +
             fmt(w[1] * kDegPerRad) + ", " + fmt(w[2] * kDegPerRad) + "]";
    }
    s += "\n  ]\n}\n";
    write_atomic(path, s);
}

}  // namespace armsim
