// Seeded random scenes (random_scene.hpp).
#include "armsim/random_scene.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "armsim/arm_model.hpp"
#include "armsim/collision_check.hpp"
#include "armsim/obstacles.hpp"

namespace armsim {
namespace {

// splitmix64: spreads (seed, index) over the generator's whole state, so
// neighbouring indices give unrelated streams.
uint64_t mix(uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

class Draw {
public:
    Draw(uint64_t seed, uint64_t index) : rng_(mix(mix(seed) ^ mix(index + 0x632BE59BD9B4E019ull))) {}
    /// Uniform in [0, 1): the top 53 bits, the same on every library.
    double unit() { return static_cast<double>(rng_() >> 11) * 0x1.0p-53; }
    double in(double lo, double hi) { return lo + (hi - lo) * unit(); }
    /// Uniform integer in [lo, hi] (lo <= hi; the tiny modulo bias is irrelevant here).
    int count(int lo, int hi) { return lo + static_cast<int>(rng_() % static_cast<uint64_t>(hi - lo + 1)); }

private:
    std::mt19937_64 rng_;
};

void require(bool ok, const std::string& field, const std::string& rule, double got) {
    if (!ok) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.17g", got);
        throw std::invalid_argument(field + ": " + rule + ", got " + buf);
    }
}

/// A centre in the shell around the base the options describe.
Vec3 draw_centre(Draw& d, const RandomSceneOptions& o) {
    const double r = d.in(o.reach_min_m, o.reach_max_m);
    const double phi = d.in(-kPi, kPi);
    return {r * std::cos(phi), r * std::sin(phi), d.in(o.z_min_m, o.z_max_m)};
}

nlohmann::json vec(const Vec3& v) { return nlohmann::json::array({v.x(), v.y(), v.z()}); }

double wrapped_diff(double a, double b) {
    double d = std::fmod(a - b + kPi, 2.0 * kPi);
    if (d < 0) d += 2.0 * kPi;
    return d - kPi;
}

}  // namespace

void validate(const RandomSceneOptions& o) {
    require(o.spheres_min >= 0, "spheres_min", "must be >= 0", o.spheres_min);
    require(o.spheres_max >= o.spheres_min, "spheres_max", "must be >= spheres_min", o.spheres_max);
    require(o.spheres_max <= 1000, "spheres_max", "must be <= 1000", o.spheres_max);
    require(o.boxes_min >= 0, "boxes_min", "must be >= 0", o.boxes_min);
    require(o.boxes_max >= o.boxes_min, "boxes_max", "must be >= boxes_min", o.boxes_max);
    require(o.boxes_max <= 1000, "boxes_max", "must be <= 1000", o.boxes_max);
    require(o.cloud_points >= 0 && o.cloud_points <= 100000, "cloud_points", "must be in [0, 100000]",
            o.cloud_points);
    auto finite_pos = [](double v) { return std::isfinite(v) && v > 0; };
    require(finite_pos(o.sphere_radius_min_m), "sphere_radius_min_m", "must be finite and > 0",
            o.sphere_radius_min_m);
    require(std::isfinite(o.sphere_radius_max_m) && o.sphere_radius_max_m >= o.sphere_radius_min_m,
            "sphere_radius_max_m", "must be finite and >= sphere_radius_min_m", o.sphere_radius_max_m);
    require(finite_pos(o.box_edge_min_m), "box_edge_min_m", "must be finite and > 0", o.box_edge_min_m);
    require(std::isfinite(o.box_edge_max_m) && o.box_edge_max_m >= o.box_edge_min_m, "box_edge_max_m",
            "must be finite and >= box_edge_min_m", o.box_edge_max_m);
    require(finite_pos(o.cloud_radius_m), "cloud_radius_m", "must be finite and > 0", o.cloud_radius_m);
    require(std::isfinite(o.reach_min_m) && o.reach_min_m >= 0, "reach_min_m", "must be finite and >= 0",
            o.reach_min_m);
    require(std::isfinite(o.reach_max_m) && o.reach_max_m >= o.reach_min_m, "reach_max_m",
            "must be finite and >= reach_min_m", o.reach_max_m);
    require(std::isfinite(o.z_min_m), "z_min_m", "must be finite", o.z_min_m);
    require(std::isfinite(o.z_max_m) && o.z_max_m >= o.z_min_m, "z_max_m", "must be finite and >= z_min_m",
            o.z_max_m);
    require(finite_pos(o.spacing_deg) && o.spacing_deg <= 30, "spacing_deg", "must be in (0, 30]",
            o.spacing_deg);
    require(finite_pos(o.e_ss_deg) && o.e_ss_deg <= 10, "e_ss_deg", "must be in (0, 10]", o.e_ss_deg);
    require(std::isfinite(o.endpoint_clearance_m) && o.endpoint_clearance_m >= 0, "endpoint_clearance_m",
            "must be finite and >= 0", o.endpoint_clearance_m);
    require(std::isfinite(o.min_separation_deg) && o.min_separation_deg >= 0 && o.min_separation_deg <= 180,
            "min_separation_deg", "must be in [0, 180]", o.min_separation_deg);
    require(o.endpoint_attempts >= 1 && o.endpoint_attempts <= 1000000, "endpoint_attempts",
            "must be in [1, 1000000]", o.endpoint_attempts);
    require(finite_pos(o.timeout_s) && o.timeout_s <= 3600, "timeout_s", "must be in (0, 3600]", o.timeout_s);
}

nlohmann::json random_scene(uint64_t seed, uint64_t index, const RandomSceneOptions& o) {
    validate(o);
    Draw d(seed, index);
    const ArmModel arm;
    // The base column (radius 0.04 m, 0.2 m below P0) and P0 itself stay
    // outside every obstacle: a scene that buries the base tests nothing.
    const double base_keep_out_m = 0.12;

    ObstacleSet obs;
    nlohmann::json elements = nlohmann::json::array();
    const int n_spheres = d.count(o.spheres_min, o.spheres_max);
    for (int k = 0; k < n_spheres; ++k) {
        Vec3 c = draw_centre(d, o);
        const double r = d.in(o.sphere_radius_min_m, o.sphere_radius_max_m);
        // Pull a sphere that would swallow the base out along its own bearing.
        const double horiz = std::hypot(c.x(), c.y());
        if (c.norm() < r + base_keep_out_m && horiz > 0) {
            const double need = std::sqrt(std::max(0.0, std::pow(r + base_keep_out_m, 2) - c.z() * c.z()));
            c.x() *= need / horiz;
            c.y() *= need / horiz;
        }
        obs.spheres.push_back({c, r});
        elements.push_back({{"type", "sphere"}, {"centre", vec(c)}, {"radius", r}});
    }
    const int n_boxes = d.count(o.boxes_min, o.boxes_max);
    for (int k = 0; k < n_boxes; ++k) {
        const Vec3 c = draw_centre(d, o);
        const Vec3 half{0.5 * d.in(o.box_edge_min_m, o.box_edge_max_m), 0.5 * d.in(o.box_edge_min_m, o.box_edge_max_m),
                        0.5 * d.in(o.box_edge_min_m, o.box_edge_max_m)};
        Box b{c - half, c + half};
        obs.boxes.push_back(b);
        elements.push_back({{"type", "box"}, {"min", vec(b.lo)}, {"max", vec(b.hi)}});
    }
    if (o.cloud_points > 0) {
        const Vec3 c = draw_centre(d, o);
        nlohmann::json pts = nlohmann::json::array();
        for (int k = 0; k < o.cloud_points; ++k) {
            // Uniform in the ball: direction from a normalised cube draw
            // (rejection), radius from the cube root.
            Vec3 u;
            do {
                u = {d.in(-1, 1), d.in(-1, 1), d.in(-1, 1)};
            } while (u.squaredNorm() > 1.0 || u.squaredNorm() < 1e-12);
            const Vec3 p = c + u.normalized() * (o.cloud_radius_m * std::cbrt(d.unit()));
            obs.points.push_back(p);
            pts.push_back(vec(p));
        }
        elements.push_back({{"type", "points"}, {"points", pts}});
    }

    ArmCheckOptions chk;
    chk.required_clearance_m = o.endpoint_clearance_m;
    chk.required_self_clearance_m = o.endpoint_clearance_m;
    const ArmChecker checker(arm, obs, chk);
    auto draw_clear = [&](JointVec* q) {
        for (int a = 0; a < o.endpoint_attempts; ++a) {
            const JointVec cand{d.in(arm.q_min[0], arm.q_max[0]), d.in(arm.q_min[1], arm.q_max[1]),
                                d.in(arm.q_min[2], arm.q_max[2])};
            if (checker.clearance(cand).min_m() >= o.endpoint_clearance_m) {
                *q = cand;
                return true;
            }
        }
        return false;
    };
    JointVec start, goal;
    bool ok = draw_clear(&start);
    for (int a = 0; ok && a < o.endpoint_attempts; ++a) {
        ok = draw_clear(&goal);
        if (!ok) break;
        const double sep = std::max({std::abs(wrapped_diff(goal[0], start[0])), std::abs(goal[1] - start[1]),
                                     std::abs(goal[2] - start[2])});
        if (sep * kDegPerRad >= o.min_separation_deg) break;
        ok = a + 1 < o.endpoint_attempts;
    }
    if (!ok) {
        throw std::runtime_error("random scene " + std::to_string(seed) + "/" + std::to_string(index) +
                                 ": no clear start and goal in " + std::to_string(o.endpoint_attempts) + " draws");
    }
    // Endpoints are written in degrees rounded to 1e-6 deg so that the file
    // form and the in-memory form of a scene are the same scene.
    auto deg = [](const JointVec& q) {
        nlohmann::json a = nlohmann::json::array();
        for (int j = 0; j < 3; ++j) a.push_back(std::round(q[j] * kDegPerRad * 1e6) / 1e6);
        return a;
    };
    const std::string name = "random_" + std::to_string(seed) + "_" + std::to_string(index);
    return {
        {"name", name},
        {"description", "Seeded random scene (armsim::random_scene): " + std::to_string(n_spheres) + " spheres, " +
                            std::to_string(n_boxes) + " boxes, " + std::to_string(o.cloud_points) + " cloud points."},
        {"seed", static_cast<uint64_t>(mix(seed ^ index) >> 1)},
        {"obstacles", elements},
        {"start", {{"joints_deg", deg(start)}}},
        {"goal", {{"joints_deg", deg(goal)}}},
        {"planner", {{"algorithm", "dijkstra"}, {"spacing_deg", o.spacing_deg}, {"map_method", "certified"},
                     {"shortcut", true}}},
        {"margin", {{"e_ss_deg", o.e_ss_deg}, {"e_s_counts", 1}, {"e_l_m", 1.3e-05}, {"r_theta_m", 0.003}}},
        {"link_radius_m", arm.link_radius},
        {"self_collision", {{"enabled", true}, {"base_column_radius_m", 0.04}, {"base_column_height_m", 0.2}}},
        {"sil", {{"tolerance_deg", o.e_ss_deg}, {"shaping", "lowpass"}, {"timeout_s", o.timeout_s}, {"events",
                  nlohmann::json::array()}}},
    };
}

}  // namespace armsim
