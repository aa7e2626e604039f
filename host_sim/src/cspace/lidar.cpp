// Simulated ideal LIDAR (thesis section 6.1.1).  The thesis sampled spheres
// by stepping azimuth and elevation, which bunches points at the poles; a
// Fibonacci lattice gives the same count with near-uniform spacing, which is
// what "points about 3 mm apart" is meant to model.
#include "armsim/lidar.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>

namespace armsim {

namespace {

constexpr double kMaxPointsPerShape = 5e7;

void guard_count(double n, const char* what) {
    if (!(n <= kMaxPointsPerShape)) {
        throw std::invalid_argument(std::string("lidar_sample: a ") + what + " would need " +
                                    std::to_string(n) +
                                    " points (limit 5e7); is the spacing in metres?");
    }
}

// Number of equal steps of at most `spacing` covering length `len`.
long steps_for(double len, double spacing) {
    if (!(len > 0.0)) return 0;
    return std::max(1L, static_cast<long>(std::ceil(len / spacing - 1e-9)));
}

void sample_sphere(const Sphere& s, double spacing, std::vector<Vec3>& out) {
    // A hexagonal lattice of neighbour distance h has sqrt(3)/2 h^2 of area
    // per point; choosing N that way makes the nearest neighbours ~spacing apart.
    const double area = 4.0 * kPi * s.radius * s.radius;
    const double nd = std::round(area / (0.5 * std::sqrt(3.0) * spacing * spacing));
    guard_count(nd, "sphere");
    const long n = std::max(1L, static_cast<long>(nd));
    const double golden = kPi * (3.0 - std::sqrt(5.0));
    out.reserve(out.size() + static_cast<size_t>(n));
    for (long i = 0; i < n; ++i) {
        const double z = 1.0 - (2.0 * static_cast<double>(i) + 1.0) / static_cast<double>(n);
        const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
        // Reduce the angle before cos/sin so large i keeps full precision.
        const double phi = std::fmod(golden * static_cast<double>(i), 2.0 * kPi);
        out.push_back(s.centre + s.radius * Vec3(r * std::cos(phi), r * std::sin(phi), z));
    }
}

void sample_box(const Box& b, double spacing, std::vector<Vec3>& out) {
    const Vec3 len = b.hi - b.lo;
    std::array<long, 3> n{};
    for (int k = 0; k < 3; ++k) n[k] = steps_for(len[k], spacing);
    const double count = 2.0 * ((n[0] + 1.0) * (n[1] + 1.0) + (n[1] + 1.0) * (n[2] + 1.0) +
                                (n[0] + 1.0) * (n[2] + 1.0));
    guard_count(count, "box");
    auto coord = [&](int k, long i) {
        if (n[k] == 0) return b.lo[k];
        return i == n[k] ? b.hi[k] : b.lo[k] + len[k] * static_cast<double>(i) / static_cast<double>(n[k]);
    };
    // Face pair of axis f holds every grid point whose f-index is extreme;
    // later pairs skip indices already extreme on an earlier axis, so every
    // edge and corner is emitted once.  A flat axis (n = 0) has one face.
    for (int f = 0; f < 3; ++f) {
        const int u = (f + 1) % 3, v = (f + 2) % 3;
        for (long fi : {0L, n[f]}) {
            for (long iu = 0; iu <= n[u]; ++iu) {
                const bool u_extreme = iu == 0 || iu == n[u];
                if (u < f && u_extreme) continue;
                for (long iv = 0; iv <= n[v]; ++iv) {
                    const bool v_extreme = iv == 0 || iv == n[v];
                    if (v < f && v_extreme) continue;
                    Vec3 p;
                    p[f] = coord(f, fi);
                    p[u] = coord(u, iu);
                    p[v] = coord(v, iv);
                    out.push_back(p);
                }
            }
            if (n[f] == 0) break;
        }
    }
}

using Key = std::tuple<double, double, double>;
Key key_of(const Vec3& p) { return {p.x(), p.y(), p.z()}; }

void sample_mesh(const Mesh& m, double spacing, std::vector<Vec3>& out) {
    // Shared vertices and edges are emitted once so that neighbouring
    // triangles do not stack duplicate returns along their common edge.
    double count = 0.0;
    for (const Triangle& t : m.triangles) {
        const double l = std::max({(t.b - t.a).norm(), (t.c - t.b).norm(), (t.a - t.c).norm()});
        const double s = static_cast<double>(steps_for(l, spacing));
        count += 0.5 * (s + 1.0) * (s + 2.0);
    }
    guard_count(count, "mesh");

    std::map<Key, bool> vertices;
    std::map<std::pair<Key, Key>, bool> edges;
    for (const Triangle& t : m.triangles) {
        for (const Vec3* v : {&t.a, &t.b, &t.c}) {
            if (vertices.emplace(key_of(*v), true).second) out.push_back(*v);
        }
        const std::array<std::pair<const Vec3*, const Vec3*>, 3> es{
            {{&t.a, &t.b}, {&t.b, &t.c}, {&t.c, &t.a}}};
        for (const auto& e : es) {
            Key ka = key_of(*e.first), kb = key_of(*e.second);
            const Vec3* p = e.first;
            const Vec3* q = e.second;
            if (kb < ka) {
                std::swap(ka, kb);
                std::swap(p, q);
            }
            if (ka == kb || !edges.emplace(std::make_pair(ka, kb), true).second) continue;
            const long ne = steps_for((*q - *p).norm(), spacing);
            for (long i = 1; i < ne; ++i) {
                out.push_back(*p + (static_cast<double>(i) / static_cast<double>(ne)) * (*q - *p));
            }
        }
        const Vec3 ab = t.b - t.a, ac = t.c - t.a;
        if (!(ab.cross(ac).squaredNorm() > 0.0)) continue;  // no interior
        const long n = steps_for(std::max({ab.norm(), ac.norm(), (t.c - t.b).norm()}), spacing);
        const double inv = 1.0 / static_cast<double>(n);
        for (long i = 1; i < n; ++i) {
            for (long j = 1; i + j < n; ++j) {
                out.push_back(t.a + (static_cast<double>(i) * inv) * ab +
                              (static_cast<double>(j) * inv) * ac);
            }
        }
    }
}

// Box-Muller on mt19937_64 rather than std::normal_distribution, whose
// algorithm differs between standard libraries: the same seed must give the
// same bytes everywhere.
class Gaussian {
public:
    explicit Gaussian(std::uint64_t seed) : rng_(seed) {}
    double operator()() {
        if (has_spare_) {
            has_spare_ = false;
            return spare_;
        }
        const double u1 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53;
        const double u2 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53;
        const double r = std::sqrt(-2.0 * std::log(u1));
        spare_ = r * std::sin(2.0 * kPi * u2);
        has_spare_ = true;
        return r * std::cos(2.0 * kPi * u2);
    }

private:
    std::mt19937_64 rng_;
    double spare_ = 0.0;
    bool has_spare_ = false;
};

}  // namespace

std::vector<Vec3> lidar_sample(const ObstacleSet& obs, const LidarOptions& opt) {
    if (!(std::isfinite(opt.spacing_m) && opt.spacing_m > 0.0)) {
        throw std::invalid_argument("lidar_sample: spacing_m must be finite and > 0, got " +
                                    std::to_string(opt.spacing_m));
    }
    if (!(std::isfinite(opt.range_noise_sd_m) && opt.range_noise_sd_m >= 0.0)) {
        throw std::invalid_argument("lidar_sample: range_noise_sd_m must be finite and >= 0, got " +
                                    std::to_string(opt.range_noise_sd_m));
    }
    std::vector<Vec3> out;
    for (const Sphere& s : obs.spheres) sample_sphere(s, opt.spacing_m, out);
    for (const Box& b : obs.boxes) sample_box(b, opt.spacing_m, out);
    for (const Mesh& m : obs.meshes) sample_mesh(m, opt.spacing_m, out);
    if (opt.range_noise_sd_m > 0.0) {
        Gaussian g(opt.seed);
        for (Vec3& p : out) {
            const Vec3 ray = p - opt.sensor;
            const double r = ray.norm();
            const double e = g();
            if (r > 0.0) p += (opt.range_noise_sd_m * e / r) * ray;
        }
    }
    out.insert(out.end(), obs.points.begin(), obs.points.end());
    return out;
}

std::vector<Vec3> lidar_sample(const ObstacleSet& obs, double spacing_m, std::uint64_t seed) {
    LidarOptions opt;
    opt.spacing_m = spacing_m;
    opt.seed = seed;
    return lidar_sample(obs, opt);
}

}  // namespace armsim
