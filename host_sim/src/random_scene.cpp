#include "armsim/random_scene.hpp"

#include <cmath>
#include <string>

namespace armsim {

namespace {

// splitmix64 (as the SIL port picker): deterministic, explicitly seeded.
struct Rng {
    uint64_t s;
    uint64_t next() {
        uint64_t z = (s += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    // Uniform in [lo, hi], rounded to `step` so the document is short and exact.
    double uniform(double lo, double hi, double step) {
        const double u = static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0);
        return std::round((lo + (hi - lo) * u) / step) * step;
    }
};

constexpr double kPi = 3.14159265358979323846;

}  // namespace

nlohmann::json random_sphere_scene(uint64_t seed) {
    Rng rng{seed * 0x2545F4914F6CDD1Dull + 1};
    nlohmann::json obs = nlohmann::json::array();
    const int n = 1 + static_cast<int>(rng.next() % 6);
    for (int i = 0; i < n; ++i) {
        const double r = rng.uniform(0.30, 0.80, 0.001);
        const double az = rng.uniform(-180.0, 180.0, 0.1) * kPi / 180.0;
        const double x = std::round(r * std::cos(az) * 1000.0) / 1000.0;
        const double y = std::round(r * std::sin(az) * 1000.0) / 1000.0;
        obs.push_back({{"type", "sphere"},
                       {"centre", {x, y, rng.uniform(-0.10, 0.70, 0.001)}},
                       {"radius", rng.uniform(0.05, 0.20, 0.001)}});
    }
    auto joints = [&rng]() {
        const double a = rng.uniform(-180.0, 180.0, 0.1);
        const double s = rng.uniform(0.0, 150.0, 0.1);
        const double e = rng.uniform(-150.0, 120.0, 0.1);
        return nlohmann::json{{"joints_deg", {a >= 180.0 ? -180.0 : a, s, e}}};
    };
    const nlohmann::json start = joints();
    const nlohmann::json goal = joints();
    return {{"name", "random_" + std::to_string(seed)},
            {"description", "random sphere scene " + std::to_string(seed) + " (" + std::to_string(n) +
                                " sphere(s)), armsim::random_sphere_scene"},
            {"seed", seed},
            {"obstacles", obs},
            {"start", start},
            {"goal", goal},
            {"planner", {{"algorithm", "dijkstra"}, {"spacing_deg", 2}, {"map_method", "certified"}, {"shortcut", true}}},
            {"margin", {{"e_ss_deg", 2.0}, {"e_s_counts", 1}, {"e_l_m", 1.3e-05}, {"r_theta_m", 0.003}}},
            {"sil", {{"tolerance_deg", 2.0}, {"shaping", "lowpass"}, {"timeout_s", 120}}}};
}

}  // namespace armsim
