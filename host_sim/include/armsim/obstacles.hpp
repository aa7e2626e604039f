/**
 * @file obstacles.hpp
 * @brief Obstacle shapes in the arm base frame (metres).
 *
 * Plain value types shared by the planner, the independent collision checker,
 * the SIL nodes and the renderer.  Loading (JSON, OBJ, thesis n x 9 corner
 * matrices) and the simulated LIDAR live in obstacle_io.hpp and lidar.hpp.
 */
#pragma once

#include <vector>

#include "armsim/eigen_types.hpp"

namespace armsim {

struct Sphere {
    Vec3 centre;
    double radius;
};

/** Axis-aligned box. */
struct Box {
    Vec3 lo;
    Vec3 hi;
};

struct Triangle {
    Vec3 a, b, c;
};

/** A triangle mesh (a surface; it has no inside). */
struct Mesh {
    std::vector<Triangle> triangles;
};

/** Everything the arm must keep clear of. */
struct ObstacleSet {
    std::vector<Sphere> spheres;
    std::vector<Box> boxes;
    std::vector<Mesh> meshes;
    std::vector<Vec3> points;  ///< point cloud, e.g. LIDAR returns

    bool empty() const {
        return spheres.empty() && boxes.empty() && meshes.empty() && points.empty();
    }
};

/// Exact equality of shapes (the same numbers, the same order of triangles).
inline bool operator==(const Sphere& a, const Sphere& b) { return a.centre == b.centre && a.radius == b.radius; }
inline bool operator==(const Box& a, const Box& b) { return a.lo == b.lo && a.hi == b.hi; }
inline bool operator==(const Triangle& x, const Triangle& y) { return x.a == y.a && x.b == y.b && x.c == y.c; }
inline bool operator==(const Mesh& a, const Mesh& b) { return a.triangles == b.triangles; }
/// The same shapes in the same order.
inline bool operator==(const ObstacleSet& a, const ObstacleSet& b) {
    return a.spheres == b.spheres && a.boxes == b.boxes && a.meshes == b.meshes && a.points == b.points;
}

}  // namespace armsim
