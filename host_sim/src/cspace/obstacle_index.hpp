/**
 * @file obstacle_index.hpp
 * @brief The obstacles of a ClearanceCertifier in the arm base frame, with
 *        the structures that make segment-distance queries cheap (private to
 *        host_sim/src/cspace).
 */
#pragma once

#include <cstdint>
#include <vector>

#include "armsim/eigen_types.hpp"
#include "armsim/obstacles.hpp"
#include "distance_kernels.hpp"

namespace armsim {

/**
 * Spheres, boxes and meshes as given (moved to the base frame), each mesh
 * with its triangles' bounding boxes; point clouds sorted into a two-level
 * grid (2 cm cells inside 16 cm groups).  Immutable after construction, so
 * it is shared by every thread of a map build.
 */
class ObstacleIndex {
public:
    /** The obstacles of obs, translated by -base (world -> arm base frame). */
    ObstacleIndex(const ObstacleSet& obs, const Vec3& base);

    /**
     * Signed distance from segment ab to the nearest obstacle surface.  Exact
     * when below cap; otherwise some value >= cap that is still <= the true
     * distance.  For a segment inside a box the value is <= 0 and at least
     * the true (most negative) signed distance along it.
     */
    double distance(const Vec3& a, const Vec3& b, double cap) const;

    /** distance() over everything but the spheres (same contract). */
    double distance_others(const Vec3& a, const Vec3& b, double cap) const;

    /** The spheres (the certifier's link-3 test tracks them one by one). */
    const std::vector<Sphere>& spheres() const { return spheres_; }

private:
    struct TriSet {
        cspace::Aabb box;
        std::vector<Triangle> tris;
        std::vector<cspace::Aabb> tri_boxes;
    };
    struct Cell {
        cspace::Aabb box;
        uint32_t begin, end;  // range in points
    };
    struct Group {
        cspace::Aabb box;
        uint32_t begin, end;  // range in cells
    };
    void build_points(const std::vector<Vec3>& pts);

    std::vector<Sphere> spheres_;
    std::vector<Box> boxes_;
    std::vector<TriSet> meshes_;
    std::vector<Vec3> points_;   // sorted by cell
    std::vector<Cell> cells_;    // sorted by group
    std::vector<Group> groups_;
};

}  // namespace armsim
