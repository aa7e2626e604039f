#include "obstacle_index.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

namespace armsim {

using cspace::Aabb;
using cspace::box_sdf;
using cspace::seg_aabb_d2;
using cspace::seg_point_d2;
using cspace::seg_tri_dist;

ObstacleIndex::ObstacleIndex(const ObstacleSet& obs, const Vec3& base) {
    for (const Sphere& s : obs.spheres) spheres_.push_back({s.centre - base, s.radius});
    for (const Box& b : obs.boxes) boxes_.push_back({b.lo - base, b.hi - base});
    for (const Mesh& m : obs.meshes) {
        TriSet ts;
        for (const Triangle& t : m.triangles) {
            Triangle u{t.a - base, t.b - base, t.c - base};
            Aabb bb;
            bb.add(u.a);
            bb.add(u.b);
            bb.add(u.c);
            ts.box.add(u.a);
            ts.box.add(u.b);
            ts.box.add(u.c);
            ts.tris.push_back(u);
            ts.tri_boxes.push_back(bb);
        }
        if (!ts.tris.empty()) meshes_.push_back(std::move(ts));
    }
    if (!obs.points.empty()) {
        std::vector<Vec3> p;
        p.reserve(obs.points.size());
        for (const Vec3& x : obs.points) p.push_back(x - base);
        build_points(p);
    }
}

void ObstacleIndex::build_points(const std::vector<Vec3>& pts) {
    // Two levels: 2 cm cells inside 16 cm groups, each with the exact
    // bounding box of its points, so a query skips whole groups whose box
    // is farther than the best distance so far.
    constexpr double kCell = 0.02, kGroup = 0.16;
    struct Key {
        long g[3], c[3];
        uint32_t i;
    };
    std::vector<Key> keys;
    keys.reserve(pts.size());
    for (uint32_t i = 0; i < pts.size(); ++i) {
        Key k;
        for (int j = 0; j < 3; ++j) {
            k.g[j] = static_cast<long>(std::floor(pts[i][j] / kGroup));
            k.c[j] = static_cast<long>(std::floor(pts[i][j] / kCell));
        }
        k.i = i;
        keys.push_back(k);
    }
    std::sort(keys.begin(), keys.end(), [](const Key& x, const Key& y) {
        for (int j = 0; j < 3; ++j)
            if (x.g[j] != y.g[j]) return x.g[j] < y.g[j];
        for (int j = 0; j < 3; ++j)
            if (x.c[j] != y.c[j]) return x.c[j] < y.c[j];
        return x.i < y.i;
    });
    for (size_t k = 0; k < keys.size(); ++k) {
        const bool new_group = k == 0 || keys[k].g[0] != keys[k - 1].g[0] ||
                               keys[k].g[1] != keys[k - 1].g[1] || keys[k].g[2] != keys[k - 1].g[2];
        const bool new_cell = new_group || keys[k].c[0] != keys[k - 1].c[0] ||
                              keys[k].c[1] != keys[k - 1].c[1] || keys[k].c[2] != keys[k - 1].c[2];
        if (new_group) groups_.push_back({Aabb{}, static_cast<uint32_t>(cells_.size()),
                                         static_cast<uint32_t>(cells_.size())});
        if (new_cell) {
            cells_.push_back({Aabb{}, static_cast<uint32_t>(points_.size()),
                             static_cast<uint32_t>(points_.size())});
            groups_.back().end++;
        }
        const Vec3& p = pts[keys[k].i];
        points_.push_back(p);
        cells_.back().end++;
        cells_.back().box.add(p);
        groups_.back().box.add(p);
    }
}

double ObstacleIndex::distance(const Vec3& a, const Vec3& b, double cap) const {
    double best = cap;
    for (const Sphere& s : spheres_) {
        const double d = std::sqrt(seg_point_d2(a, b, s.centre)) - s.radius;
        best = std::min(best, d);
    }
    return distance_others(a, b, best);
}

double ObstacleIndex::distance_others(const Vec3& a, const Vec3& b, double cap) const {
    double best = cap;
    for (const Box& bx : boxes_) {
        double t;
        const double d2 = seg_aabb_d2(a, b, bx.lo, bx.hi, &t);
        if (d2 > 0) {
            best = std::min(best, std::sqrt(d2));
        } else {
            const Vec3 dir = b - a;
            double in = box_sdf(a + t * dir, bx.lo, bx.hi);
            in = std::min(in, box_sdf(a + 0.5 * dir, bx.lo, bx.hi));
            in = std::min({in, box_sdf(a, bx.lo, bx.hi), box_sdf(b, bx.lo, bx.hi)});
            best = std::min(best, std::min(in, 0.0));
        }
    }
    for (const TriSet& m : meshes_) {
        if (std::sqrt(seg_aabb_d2(a, b, m.box.lo, m.box.hi, nullptr)) >= best) continue;
        for (size_t i = 0; i < m.tris.size(); ++i) {
            if (std::sqrt(seg_aabb_d2(a, b, m.tri_boxes[i].lo, m.tri_boxes[i].hi, nullptr)) >= best)
                continue;
            const Triangle& t = m.tris[i];
            best = std::min(best, seg_tri_dist(a, b, t.a, t.b, t.c));
        }
    }
    if (!points_.empty()) {
        double best2 = best > 0 ? best * best : 0.0;
        if (best > 0) {
            for (const Group& g : groups_) {
                if (seg_aabb_d2(a, b, g.box.lo, g.box.hi, nullptr) >= best2) continue;
                for (uint32_t c = g.begin; c < g.end; ++c) {
                    const Cell& cl = cells_[c];
                    if (seg_aabb_d2(a, b, cl.box.lo, cl.box.hi, nullptr) >= best2) continue;
                    for (uint32_t i = cl.begin; i < cl.end; ++i)
                        best2 = std::min(best2, seg_point_d2(a, b, points_[i]));
                }
            }
            best = std::min(best, std::sqrt(best2));
        }
    }
    return best;
}

}  // namespace armsim
