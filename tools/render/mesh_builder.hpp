/**
 * @file mesh_builder.hpp
 * @brief Tessellation of the scene primitives (spheres, capsules, cylinders,
 *        boxes, tubes along polylines, triangle meshes, voxel faces) into flat
 *        triangle batches ready for glDrawArrays.  No GL calls here.
 */
#pragma once

#include <Eigen/Dense>

#include <cmath>
#include <vector>

namespace render {

/** A linear-RGB-agnostic colour: components in [0, 1], sRGB encoded. */
struct Rgba {
    float r, g, b, a;
};

/** sRGB colour from a 0xRRGGBB literal. */
inline Rgba hex(unsigned rgb, float a = 1.0f) {
    return {((rgb >> 16) & 0xff) / 255.0f, ((rgb >> 8) & 0xff) / 255.0f, (rgb & 0xff) / 255.0f, a};
}

/** Triangles as parallel arrays (3 vertices per triangle). */
struct TriBatch {
    std::vector<float> pos;     ///< xyz per vertex
    std::vector<float> normal;  ///< xyz per vertex
    std::vector<float> colour;  ///< rgba per vertex

    size_t vertex_count() const { return pos.size() / 3; }
    bool empty() const { return pos.empty(); }

    void vertex(const Eigen::Vector3d& p, const Eigen::Vector3d& n, const Rgba& c) {
        pos.insert(pos.end(), {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
        normal.insert(normal.end(), {static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.z())});
        colour.insert(colour.end(), {c.r, c.g, c.b, c.a});
    }
    void tri(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Eigen::Vector3d& na,
             const Eigen::Vector3d& nb, const Eigen::Vector3d& nc, const Rgba& col) {
        vertex(a, na, col);
        vertex(b, nb, col);
        vertex(c, nc, col);
    }
    void flat_tri(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c, const Rgba& col) {
        Eigen::Vector3d n = (b - a).cross(c - a);
        const double len = n.norm();
        if (len < 1e-15) return;
        n /= len;
        tri(a, b, c, n, n, n, col);
    }
    void append(const TriBatch& o) {
        pos.insert(pos.end(), o.pos.begin(), o.pos.end());
        normal.insert(normal.end(), o.normal.begin(), o.normal.end());
        colour.insert(colour.end(), o.colour.begin(), o.colour.end());
    }
};

/** Two unit vectors completing axis (unit) to a right-handed frame. */
inline void orthonormal_basis(const Eigen::Vector3d& axis, Eigen::Vector3d* u, Eigen::Vector3d* v) {
    const Eigen::Vector3d helper =
        std::abs(axis.z()) < 0.9 ? Eigen::Vector3d(0, 0, 1) : Eigen::Vector3d(1, 0, 0);
    *u = axis.cross(helper).normalized();
    *v = axis.cross(*u);
}

/** UV sphere, `slices` around and `stacks` pole to pole. */
inline void add_sphere(TriBatch* b, const Eigen::Vector3d& c, double r, const Rgba& col, int slices = 48,
                       int stacks = 24) {
    auto p = [&](int i, int j) {
        const double th = M_PI * j / stacks, ph = 2.0 * M_PI * i / slices;
        return Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
    };
    for (int j = 0; j < stacks; ++j)
        for (int i = 0; i < slices; ++i) {
            const Eigen::Vector3d n00 = p(i, j), n10 = p(i + 1, j), n01 = p(i, j + 1), n11 = p(i + 1, j + 1);
            if (j != 0) b->tri(c + r * n00, c + r * n01, c + r * n10, n00, n01, n10, col);
            if (j != stacks - 1) b->tri(c + r * n10, c + r * n01, c + r * n11, n10, n01, n11, col);
        }
}

/** Open cylinder side between a and b (no caps). */
inline void add_cylinder_side(TriBatch* b, const Eigen::Vector3d& a, const Eigen::Vector3d& e, double r,
                              const Rgba& col, int slices = 32) {
    const Eigen::Vector3d d = e - a;
    if (d.norm() < 1e-12) return;
    Eigen::Vector3d u, v;
    orthonormal_basis(d.normalized(), &u, &v);
    for (int i = 0; i < slices; ++i) {
        const double p0 = 2.0 * M_PI * i / slices, p1 = 2.0 * M_PI * (i + 1) / slices;
        const Eigen::Vector3d n0 = std::cos(p0) * u + std::sin(p0) * v, n1 = std::cos(p1) * u + std::sin(p1) * v;
        b->tri(a + r * n0, a + r * n1, e + r * n1, n0, n1, n1, col);
        b->tri(a + r * n0, e + r * n1, e + r * n0, n0, n1, n0, col);
    }
}

/** Flat disc of radius r at c facing n. */
inline void add_disc(TriBatch* b, const Eigen::Vector3d& c, const Eigen::Vector3d& n, double r, const Rgba& col,
                     int slices = 32) {
    Eigen::Vector3d u, v;
    orthonormal_basis(n.normalized(), &u, &v);
    for (int i = 0; i < slices; ++i) {
        const double p0 = 2.0 * M_PI * i / slices, p1 = 2.0 * M_PI * (i + 1) / slices;
        b->tri(c, c + r * (std::cos(p0) * u + std::sin(p0) * v), c + r * (std::cos(p1) * u + std::sin(p1) * v), n,
               n, n, col);
    }
}

/** Hemisphere of radius r at c bulging towards `dir` (unit). */
inline void add_hemisphere(TriBatch* b, const Eigen::Vector3d& c, const Eigen::Vector3d& dir, double r,
                           const Rgba& col, int slices = 24, int stacks = 6) {
    Eigen::Vector3d u, v;
    orthonormal_basis(dir, &u, &v);
    auto n = [&](int i, int j) {
        const double th = 0.5 * M_PI * j / stacks, ph = 2.0 * M_PI * i / slices;
        return Eigen::Vector3d(std::cos(th) * dir + std::sin(th) * (std::cos(ph) * u + std::sin(ph) * v));
    };
    for (int j = 0; j < stacks; ++j)
        for (int i = 0; i < slices; ++i) {
            const Eigen::Vector3d n00 = n(i, j), n10 = n(i + 1, j), n01 = n(i, j + 1), n11 = n(i + 1, j + 1);
            if (j != 0) b->tri(c + r * n00, c + r * n01, c + r * n10, n00, n01, n10, col);
            b->tri(c + r * n10, c + r * n01, c + r * n11, n10, n01, n11, col);
        }
}

/** Capsule: cylinder a-b of radius r with hemispherical ends. */
inline void add_capsule(TriBatch* b, const Eigen::Vector3d& a, const Eigen::Vector3d& e, double r, const Rgba& col,
                        int slices = 32) {
    const Eigen::Vector3d d = e - a;
    if (d.norm() < 1e-12) {
        add_sphere(b, a, r, col, slices, slices / 2);
        return;
    }
    add_cylinder_side(b, a, e, r, col, slices);
    add_hemisphere(b, e, d.normalized(), r, col, slices, slices / 4);
    add_hemisphere(b, a, -d.normalized(), r, col, slices, slices / 4);
}

/** Closed axis-aligned box. */
inline void add_box(TriBatch* b, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Rgba& col) {
    const Eigen::Vector3d c[8] = {{lo.x(), lo.y(), lo.z()}, {hi.x(), lo.y(), lo.z()}, {hi.x(), hi.y(), lo.z()},
                                  {lo.x(), hi.y(), lo.z()}, {lo.x(), lo.y(), hi.z()}, {hi.x(), lo.y(), hi.z()},
                                  {hi.x(), hi.y(), hi.z()}, {lo.x(), hi.y(), hi.z()}};
    const int f[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {2, 3, 7, 6}, {1, 2, 6, 5}, {3, 0, 4, 7}};
    for (const auto& q : f) {
        b->flat_tri(c[q[0]], c[q[1]], c[q[2]], col);
        b->flat_tri(c[q[0]], c[q[2]], c[q[3]], col);
    }
}

/**
 * Tube of radius r along a polyline, with parallel-transported rings so it
 * does not twist, and spheres at the two ends.
 */
inline void add_tube(TriBatch* b, const std::vector<Eigen::Vector3d>& pts, double r, const Rgba& col,
                     int slices = 12, bool round_ends = true) {
    if (pts.size() < 2) {
        if (pts.size() == 1) add_sphere(b, pts[0], r, col, slices, slices / 2);
        return;
    }
    std::vector<Eigen::Vector3d> p;
    p.reserve(pts.size());
    for (const auto& q : pts)
        if (p.empty() || (q - p.back()).norm() > r * 0.05) p.push_back(q);
    if (p.size() < 2) {
        add_sphere(b, p[0], r, col, slices, slices / 2);
        return;
    }
    Eigen::Vector3d t = (p[1] - p[0]).normalized(), u, v;
    orthonormal_basis(t, &u, &v);
    std::vector<Eigen::Vector3d> prev(slices), cur(slices);
    auto ring = [&](const Eigen::Vector3d& c, std::vector<Eigen::Vector3d>* out) {
        for (int i = 0; i < slices; ++i) {
            const double ph = 2.0 * M_PI * i / slices;
            (*out)[i] = std::cos(ph) * u + std::sin(ph) * v;
        }
        (void)c;
    };
    ring(p[0], &prev);
    for (size_t k = 1; k < p.size(); ++k) {
        const Eigen::Vector3d tn =
            (k + 1 < p.size() ? (p[k + 1] - p[k - 1]) : (p[k] - p[k - 1])).normalized();
        // Parallel transport of u: rotate by the turn from t to tn.
        const Eigen::Vector3d axis = t.cross(tn);
        const double s = axis.norm();
        if (s > 1e-9) {
            const double ang = std::atan2(s, t.dot(tn));
            const Eigen::AngleAxisd rot(ang, axis / s);
            u = rot * u;
            v = rot * v;
        }
        t = tn;
        ring(p[k], &cur);
        for (int i = 0; i < slices; ++i) {
            const int j = (i + 1) % slices;
            b->tri(p[k - 1] + r * prev[i], p[k - 1] + r * prev[j], p[k] + r * cur[j], prev[i], prev[j], cur[j], col);
            b->tri(p[k - 1] + r * prev[i], p[k] + r * cur[j], p[k] + r * cur[i], prev[i], cur[j], cur[i], col);
        }
        prev = cur;
    }
    if (round_ends) {
        add_sphere(b, p.front(), r, col, slices, slices / 2);
        add_sphere(b, p.back(), r, col, slices, slices / 2);
    } else {
        add_disc(b, p.front(), p.front() - p[1], r, col, slices);
        add_disc(b, p.back(), p.back() - p[p.size() - 2], r, col, slices);
    }
}

/** Dashed tube: dash and gap lengths in metres along the polyline. */
inline void add_dashed_tube(TriBatch* b, const std::vector<Eigen::Vector3d>& pts, double r, const Rgba& col,
                            double dash, double gap, int slices = 10) {
    std::vector<Eigen::Vector3d> seg;
    double phase = 0.0;  // distance into the current dash+gap period
    bool on = true;
    for (size_t k = 0; k + 1 < pts.size(); ++k) {
        Eigen::Vector3d a = pts[k];
        const Eigen::Vector3d e = pts[k + 1];
        double len = (e - a).norm();
        while (len > 1e-12) {
            const double left = (on ? dash : gap) - phase;
            const double step = std::min(left, len);
            const Eigen::Vector3d m = a + (e - a) * (step / len);
            if (on) {
                if (seg.empty()) seg.push_back(a);
                seg.push_back(m);
            }
            phase += step;
            len -= step;
            a = m;
            if (phase >= (on ? dash : gap) - 1e-12) {
                if (on) {
                    // Flat caps: a dash is a few pixels long, round ends would
                    // triple its triangles for nothing visible.
                    add_tube(b, seg, r, col, slices, false);
                    seg.clear();
                }
                on = !on;
                phase = 0.0;
            }
        }
    }
    if (seg.size() >= 2) add_tube(b, seg, r, col, slices, false);
}

}  // namespace render
