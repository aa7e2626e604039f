// Throughput of the independent checker on the thesis's chapter-8 scenario 3
// (four r = 0.3 m spheres) given as shapes, as a 3 mm LIDAR cloud of those
// spheres (~580k points, the thesis's sensor model) and as a triangulated
// mesh of them: hierarchy build time, clearance queries per second, and a
// dense joint-path check.  Prints one line per case.
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "armsim/collision_check.hpp"
#include "armsim/lidar.hpp"

using namespace armsim;

namespace {

double now_s() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// UV sphere with n_lat x n_lon quads split into triangles.
Mesh uv_sphere(const Sphere& s, int n_lat, int n_lon) {
    Mesh m;
    auto p = [&](int i, int j) {
        const double th = kPi * i / n_lat, ph = 2 * kPi * j / n_lon;
        return Vec3(s.centre + s.radius * Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)));
    };
    for (int i = 0; i < n_lat; ++i) {
        for (int j = 0; j < n_lon; ++j) {
            m.triangles.push_back({p(i, j), p(i + 1, j), p(i + 1, j + 1)});
            m.triangles.push_back({p(i, j), p(i + 1, j + 1), p(i, j + 1)});
        }
    }
    return m;
}

void run_case(const char* name, const ObstacleSet& obs, size_t n_prims) {
    const ArmModel arm{};
    ArmCheckOptions opt;
    opt.required_clearance_m = 0.0;
    const double t0 = now_s();
    const ArmChecker ck(arm, obs, opt);
    const double t_build = now_s() - t0;

    std::mt19937_64 g(2016);
    std::uniform_real_distribution<double> ua(-kPi, kPi), us(-40 * kRadPerDeg, kPi), ue(-kPi, 140 * kRadPerDeg);
    const int n_q = 20000;
    std::vector<JointVec> qs(n_q);
    for (JointVec& q : qs) q = JointVec(ua(g), us(g), ue(g));
    volatile double sink = 0.0;  // keeps the queries from being optimised away
    const double t1 = now_s();
    for (const JointVec& q : qs) sink += ck.clearance(q).min_m();
    const double t_q = (now_s() - t1) / n_q;

    // A sweep over and around the spheres: 5 waypoints, 1 deg, 1 mm.
    const std::vector<JointVec> path{JointVec(-2.5, 1.4, -0.5), JointVec(-1.0, 1.2, 0.3), JointVec(0.0, 1.5, 0.5),
                                     JointVec(1.0, 1.2, 0.3), JointVec(2.5, 1.4, -0.5)};
    const double t2 = now_s();
    const PathCheck pc = ck.check_joint_path(path, kRadPerDeg);
    const double t_path = now_s() - t2;
    std::printf("%-22s prims %7zu  build %7.2f ms  clearance %7.2f us/query  path %5zu samples %7.2f ms (%s, min %.4f m)\n",
                name, n_prims, 1e3 * t_build, 1e6 * t_q, pc.samples, 1e3 * t_path,
                pc.collision ? "collision" : "clear", pc.min_clearance_m);
}

}  // namespace

int main() {
    ObstacleSet spheres;
    for (const Vec3& c : {Vec3(0.45, 0.36, 0.6), Vec3(0.45, -0.36, 0.6), Vec3(0.566, 0, 0), Vec3(0.566, 0, -0.2)}) {
        spheres.spheres.push_back({c, 0.3});
    }
    run_case("scenario3 spheres", spheres, spheres.spheres.size());

    ObstacleSet cloud;
    double t0 = now_s();
    cloud.points = lidar_sample(spheres, kLidarDefaultSpacingM, 1);
    std::printf("lidar_sample 3 mm: %zu points in %.1f ms\n", cloud.points.size(), 1e3 * (now_s() - t0));
    run_case("scenario3 LIDAR 3 mm", cloud, cloud.points.size());

    ObstacleSet mesh;
    for (const Sphere& s : spheres.spheres) mesh.meshes.push_back(uv_sphere(s, 60, 120));
    size_t n_tri = 0;
    for (const Mesh& m : mesh.meshes) n_tri += m.triangles.size();
    run_case("scenario3 mesh", mesh, n_tri);

    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    std::printf("peak RSS %.1f MB\n", static_cast<double>(ru.ru_maxrss) / 1024.0);
    return 0;
}
