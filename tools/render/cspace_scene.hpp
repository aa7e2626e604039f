/**
 * @file cspace_scene.hpp
 * @brief The C-space export (written by arm_cspace, read here and by
 *        tools/report/plots.py) and its 3-D picture: the blocked cells as
 *        translucent voxels, the planned and executed joint-space paths, and
 *        the bounding box of the joint ranges with ticks.
 *
 * Export format, directory DIR:
 *   DIR/cspace.json  {"spacing_deg": s, "lo_deg": [a0, s0, e0], "n": [na, ns, ne],
 *                     "wrap_alpha": true, "occupancy": "cspace_blocked.u8",
 *                     "blocked_cells": k, "method": "certified",
 *                     "plans_deg": [[[a, s, e], ...], ...],     planned waypoints per plan
 *                     "executed_deg": [[a, s, e], ...],         measured, thinned
 *                     "start_deg": [a, s, e] | null, "goal_deg": [a, s, e] | null}
 *   DIR/cspace_blocked.u8   na*ns*ne bytes, 1 = blocked, 0 = free, index
 *                            (ia * ns + is) * ne + ie, node value lo + i * s.
 *
 * World coordinates of the picture: (alpha, sigma, eta) in degrees / 100, so
 * the default ranges make a 3.6 x 2.2 x 3.2 box.
 */
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "mesh_builder.hpp"
#include "osmesa_renderer.hpp"

namespace render {

/** A C-space export in memory. Angles in degrees. */
struct CSpaceExport {
    std::string dir;
    double spacing_deg = 0;
    std::array<double, 3> lo_deg{};
    std::array<int, 3> n{};
    bool wrap_alpha = true;
    std::vector<uint8_t> blocked;  ///< 1 = blocked
    std::vector<std::vector<Vec3>> plans_deg;
    std::vector<Vec3> executed_deg;
    std::optional<Vec3> start_deg, goal_deg;

    size_t index(int ia, int is, int ie) const { return (static_cast<size_t>(ia) * n[1] + is) * n[2] + ie; }
    bool is_blocked(int ia, int is, int ie) const { return blocked[index(ia, is, ie)] != 0; }
};

namespace detail {
inline Vec3 vec3_json(const nlohmann::json& j, const std::string& where) {
    if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
        throw std::runtime_error(where + ": expected [alpha, sigma, eta] in degrees");
    return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
}
}  // namespace detail

/** Read DIR/cspace.json and its occupancy file. @throws naming the file and field. */
inline CSpaceExport read_cspace_export(const std::string& dir) {
    namespace fs = std::filesystem;
    const std::string jpath = (fs::path(dir) / "cspace.json").string();
    std::ifstream jf(jpath);
    if (!jf) throw std::runtime_error(jpath + ": cannot open (write it with arm_cspace)");
    nlohmann::json j;
    try {
        jf >> j;
    } catch (const std::exception& e) {
        throw std::runtime_error(jpath + ": not valid JSON: " + e.what());
    }
    CSpaceExport c;
    c.dir = dir;
    try {
        c.spacing_deg = j.at("spacing_deg").get<double>();
        const Vec3 lo = detail::vec3_json(j.at("lo_deg"), jpath + ": lo_deg");
        c.lo_deg = {lo.x(), lo.y(), lo.z()};
        for (int k = 0; k < 3; ++k) c.n[k] = j.at("n").at(k).get<int>();
        c.wrap_alpha = j.value("wrap_alpha", true);
        for (const auto& plan : j.value("plans_deg", nlohmann::json::array())) {
            c.plans_deg.emplace_back();
            for (const auto& q : plan) c.plans_deg.back().push_back(detail::vec3_json(q, jpath + ": plans_deg"));
        }
        for (const auto& q : j.value("executed_deg", nlohmann::json::array()))
            c.executed_deg.push_back(detail::vec3_json(q, jpath + ": executed_deg"));
        if (j.contains("start_deg") && !j["start_deg"].is_null())
            c.start_deg = detail::vec3_json(j["start_deg"], jpath + ": start_deg");
        if (j.contains("goal_deg") && !j["goal_deg"].is_null())
            c.goal_deg = detail::vec3_json(j["goal_deg"], jpath + ": goal_deg");
    } catch (const nlohmann::json::exception& e) {
        throw std::runtime_error(jpath + ": " + e.what());
    }
    if (!(c.spacing_deg > 0) || c.n[0] <= 0 || c.n[1] <= 0 || c.n[2] <= 0)
        throw std::runtime_error(jpath + ": spacing_deg and n must be positive");
    const std::string opath = (fs::path(dir) / j.value("occupancy", "cspace_blocked.u8")).string();
    std::ifstream of(opath, std::ios::binary);
    if (!of) throw std::runtime_error(opath + ": cannot open");
    const size_t cells = static_cast<size_t>(c.n[0]) * c.n[1] * c.n[2];
    c.blocked.resize(cells);
    of.read(reinterpret_cast<char*>(c.blocked.data()), static_cast<std::streamsize>(cells));
    if (static_cast<size_t>(of.gcount()) != cells || of.peek() != EOF)
        throw std::runtime_error(opath + ": expected exactly " + std::to_string(cells) + " bytes (n from cspace.json)");
    return c;
}

/** World position of joint angles (deg) in the C-space picture (default: deg / 100). */
inline Vec3 cspace_world(const Vec3& q_deg) { return q_deg / 100.0; }

/**
 * Split a joint-space polyline (deg) where alpha jumps across +/-180 (the
 * short way), so the picture does not draw a line through the whole box.
 * Segments between consecutive points are straight in joint space.
 */
inline std::vector<std::vector<Vec3>> split_at_alpha_wrap(const std::vector<Vec3>& pts, double step_deg) {
    std::vector<std::vector<Vec3>> out;
    if (pts.empty()) return out;
    out.emplace_back();
    out.back().push_back(pts[0]);
    for (size_t i = 1; i < pts.size(); ++i) {
        Vec3 a = pts[i - 1];
        Vec3 d = pts[i] - a;
        d.x() = std::fmod(d.x() + 540.0, 360.0) - 180.0;  // short way
        const int steps = std::max(1, static_cast<int>(std::ceil(d.cwiseAbs().maxCoeff() / step_deg)));
        for (int k = 1; k <= steps; ++k) {
            Vec3 p = a + d * (static_cast<double>(k) / steps);
            double wrapped = std::fmod(p.x() + 180.0, 360.0);
            if (wrapped < 0) wrapped += 360.0;
            wrapped -= 180.0;
            const Vec3 prev = out.back().back();
            const Vec3 q(wrapped, p.y(), p.z());
            if (std::abs(q.x() - prev.x()) > 180.0) {
                // Crossed the seam: end this piece on the seam, start the next on the other side.
                const double seam = prev.x() > 0 ? 180.0 : -180.0;
                const double f = (seam - prev.x()) / ((q.x() + (seam > 0 ? 360.0 : -360.0)) - prev.x());
                const Vec3 mid = prev + f * (Vec3(q.x() + (seam > 0 ? 360.0 : -360.0), q.y(), q.z()) - prev);
                out.back().push_back(Vec3(seam, mid.y(), mid.z()));
                out.emplace_back();
                out.back().push_back(Vec3(-seam, mid.y(), mid.z()));
            }
            out.back().push_back(q);
        }
    }
    return out;
}

/** The part of the grid a C-space picture shows: node ranges [lo, hi) per axis. */
struct CSpaceRegion {
    std::array<int, 3> lo{0, 0, 0};
    std::array<int, 3> hi{0, 0, 0};
    Vec3 tick_deg{45.0, 45.0, 45.0};  ///< tick spacing of the box, per axis
    /// World = (deg - offset_deg) * scale per axis.  The full map uses deg /
    /// 100 (angles to scale); a zoomed region is stretched to a cube so a thin
    /// slab of C-space stays readable.
    Vec3 offset_deg{0, 0, 0};
    Vec3 scale{0.01, 0.01, 0.01};
    bool clip_faces = false;  ///< no faces on the region's own boundary (it cuts through obstacles)

    Vec3 world(const Vec3& q_deg) const { return (q_deg - offset_deg).cwiseProduct(scale); }
};

/** The whole grid. */
inline CSpaceRegion cspace_full_region(const CSpaceExport& c) {
    CSpaceRegion r;
    r.hi = c.n;
    return r;
}

/**
 * The grid around the paths: their bounding box in joint space grown by a
 * quarter of its size (at least 20 deg) on each side, clipped to the grid.
 * A path that crosses alpha = +/-180 keeps the full alpha range.  Falls back
 * to the full grid when there are no paths.
 */
inline CSpaceRegion cspace_path_region(const CSpaceExport& c) {
    std::vector<Vec3> pts = c.executed_deg;
    for (const auto& p : c.plans_deg) pts.insert(pts.end(), p.begin(), p.end());
    if (c.start_deg) pts.push_back(*c.start_deg);
    if (c.goal_deg) pts.push_back(*c.goal_deg);
    CSpaceRegion r = cspace_full_region(c);
    if (pts.empty()) return r;
    Vec3 lo = pts[0], hi = pts[0];
    bool crosses = false;
    for (size_t i = 0; i < pts.size(); ++i) {
        lo = lo.cwiseMin(pts[i]);
        hi = hi.cwiseMax(pts[i]);
        if (i > 0 && std::abs(pts[i].x() - pts[i - 1].x()) > 180.0) crosses = true;
    }
    for (int k = 0; k < 3; ++k) {
        if (k == 0 && crosses) continue;
        const double grow = std::max(20.0, 0.25 * (hi[k] - lo[k]));
        r.lo[k] = std::max(0, static_cast<int>(std::floor((lo[k] - grow - c.lo_deg[k]) / c.spacing_deg)));
        r.hi[k] = std::min(c.n[k], static_cast<int>(std::ceil((hi[k] + grow - c.lo_deg[k]) / c.spacing_deg)) + 1);
    }
    for (int k = 0; k < 3; ++k) {
        // The finest of these steps that gives at most 8 ticks on the axis.
        const double extent = (r.hi[k] - r.lo[k]) * c.spacing_deg;
        for (double t : {1.0, 2.0, 5.0, 10.0, 15.0, 30.0, 45.0, 90.0}) {
            r.tick_deg[k] = t;
            if (extent / t <= 8.0) break;
        }
    }
    r.clip_faces = true;
    for (int k = 0; k < 3; ++k) {
        const double lo_deg = c.lo_deg[k] - c.spacing_deg / 2 + r.lo[k] * c.spacing_deg;
        const double ext = std::max(c.spacing_deg, (r.hi[k] - r.lo[k]) * c.spacing_deg);
        r.offset_deg[k] = lo_deg;
        r.scale[k] = 2.4 / ext;
    }
    return r;
}

/**
 * The 3-D C-space picture of `region`.  Blocked cells are drawn as the faces
 * between a blocked and a free (or outside) cell, on a display grid coarsened
 * so that it has at most max_cells cells (a display cell is blocked when at
 * least half of its map cells are).  `samples` receives points to frame the
 * view by (the region's corners).
 */
inline RenderScene build_cspace_scene(const CSpaceExport& c, const CSpaceRegion& region,
                                      std::vector<Vec3>* samples, size_t max_cells = 700000) {
    RenderScene rs;
    rs.ground = false;
    rs.bg_top = hex(0xf8f9fb);
    rs.bg_bottom = hex(0xe3e7ec);
    const std::array<int, 3> rn{region.hi[0] - region.lo[0], region.hi[1] - region.lo[1],
                                region.hi[2] - region.lo[2]};
    const size_t cells = static_cast<size_t>(rn[0]) * rn[1] * rn[2];
    int f = 1;
    while (cells / (static_cast<size_t>(f) * f * f) > max_cells) ++f;
    const std::array<int, 3> m{(rn[0] + f - 1) / f, (rn[1] + f - 1) / f, (rn[2] + f - 1) / f};
    std::vector<uint8_t> d(static_cast<size_t>(m[0]) * m[1] * m[2], 0);
    {
        std::vector<uint32_t> cnt(d.size(), 0), tot(d.size(), 0);
        for (int ia = 0; ia < rn[0]; ++ia)
            for (int is = 0; is < rn[1]; ++is)
                for (int ie = 0; ie < rn[2]; ++ie) {
                    const size_t k = (static_cast<size_t>(ia / f) * m[1] + is / f) * m[2] + ie / f;
                    ++tot[k];
                    cnt[k] += c.is_blocked(ia + region.lo[0], is + region.lo[1], ie + region.lo[2]) ? 1 : 0;
                }
        for (size_t k = 0; k < d.size(); ++k) d[k] = tot[k] > 0 && 2 * cnt[k] >= tot[k];
    }
    auto blocked = [&](int a, int s, int e) {
        if (a < 0 || s < 0 || e < 0 || a >= m[0] || s >= m[1] || e >= m[2]) return false;
        return d[(static_cast<size_t>(a) * m[1] + s) * m[2] + e] != 0;
    };
    auto outside = [&](int a, int s, int e) { return a < 0 || s < 0 || e < 0 || a >= m[0] || s >= m[1] || e >= m[2]; };
    // Node k's cell spans value +- spacing/2; a display cell spans f nodes.
    const Vec3 origin_deg =
        Vec3(c.lo_deg[0], c.lo_deg[1], c.lo_deg[2]) - Vec3::Constant(c.spacing_deg / 2) +
        Vec3(region.lo[0], region.lo[1], region.lo[2]) * c.spacing_deg;
    const Vec3 end_deg = origin_deg + Vec3(rn[0], rn[1], rn[2]) * c.spacing_deg;
    const Vec3 origin = region.world(origin_deg);
    const Vec3 range_lo = origin;
    const Vec3 range_hi = region.world(end_deg);
    const Vec3 cs = Vec3::Constant(c.spacing_deg * f).cwiseProduct(region.scale);  // display cell, world units
    const double span = (range_hi - range_lo).maxCoeff();

    DrawItem vox;
    vox.transparent = true;
    vox.sort_triangles = true;
    vox.casts_shadow = false;
    const int dirs[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    const double z_lo = range_lo.z(), z_span = std::max(1e-9, range_hi.z() - range_lo.z());
    for (int a = 0; a < m[0]; ++a)
        for (int s = 0; s < m[1]; ++s)
            for (int e = 0; e < m[2]; ++e) {
                if (!blocked(a, s, e)) continue;
                const Vec3 lo = origin + Vec3(a, s, e).cwiseProduct(cs);
                const Vec3 hi = (lo + cs).cwiseMin(range_hi);
                // Colour by eta, the voxels' height in the picture (a depth
                // cue): coral (0xe8704a) at the bottom to amber (0xf0b43c) at the top.
                const double t = ((lo.z() + hi.z()) * 0.5 - z_lo) / z_span;
                const Rgba col{static_cast<float>(0.91 + 0.03 * t), static_cast<float>(0.44 + 0.27 * t),
                               static_cast<float>(0.29 - 0.05 * t), 0.30f};
                for (const auto& dv : dirs) {
                    if (blocked(a + dv[0], s + dv[1], e + dv[2])) continue;
                    if (region.clip_faces && outside(a + dv[0], s + dv[1], e + dv[2])) continue;
                    const Vec3 n(dv[0], dv[1], dv[2]);
                    // The face on side dv: fix that coordinate, span the other two.
                    Vec3 p[4];
                    const int axis = dv[0] ? 0 : (dv[1] ? 1 : 2);
                    const int u = (axis + 1) % 3, v = (axis + 2) % 3;
                    for (int k = 0; k < 4; ++k) {
                        Vec3 q;
                        q[axis] = (dv[axis] > 0 ? hi : lo)[axis];
                        q[u] = ((k == 1 || k == 2) ? hi : lo)[u];
                        q[v] = ((k >= 2) ? hi : lo)[v];
                        p[k] = q;
                    }
                    vox.tris.tri(p[0], p[1], p[2], n, n, n, col);
                    vox.tris.tri(p[0], p[2], p[3], n, n, n, col);
                }
            }
    vox.centroid = 0.5 * (range_lo + range_hi);
    rs.items.push_back(std::move(vox));

    // The region's box with ticks every region.tick_deg, as thin dark tubes.
    {
        DrawItem box;
        box.casts_shadow = false;
        const double r = 0.0017 * span;
        const Rgba ink = hex(0x495057);
        const Vec3 L = range_lo, H = range_hi;
        for (int i = 0; i < 12; ++i) {
            // The 12 edges: 4 along each axis.
            const int axis = i / 4, b = i % 4;
            Vec3 a0 = L, a1 = L;
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            a0[u] = a1[u] = (b & 1) ? H[u] : L[u];
            a0[v] = a1[v] = (b & 2) ? H[v] : L[v];
            a0[axis] = L[axis];
            a1[axis] = H[axis];
            add_tube(&box.tris, {a0, a1}, r, ink, 8);
        }
        for (int axis = 0; axis < 3; ++axis) {
            const double tick = region.tick_deg[axis];
            const double first = std::ceil(origin_deg[axis] / tick - 1e-9) * tick;
            for (double deg = first; deg <= end_deg[axis] + 1e-9; deg += tick) {
                Vec3 p = L;
                p[axis] = (deg - region.offset_deg[axis]) * region.scale[axis];
                const int u = (axis + 1) % 3;
                Vec3 q = p;
                q[u] -= 0.017 * span;
                add_tube(&box.tris, {p, q}, r * 0.8, ink, 6);
            }
        }
        rs.items.push_back(std::move(box));
    }

    // Paths, clipped to the region (pieces outside it are dropped).
    {
        DrawItem paths;
        paths.casts_shadow = false;
        paths.xray_alpha = 0.45f;
        const double r = 0.005 * span;
        auto inside = [&](const Vec3& w) {
            return (w.array() >= range_lo.array() - 1e-9).all() && (w.array() <= range_hi.array() + 1e-9).all();
        };
        auto W = [&](const Vec3& q) { return region.world(q); };
        auto clip = [&](const std::vector<Vec3>& piece) {
            std::vector<std::vector<Vec3>> out(1);
            for (const auto& q : piece) {
                const Vec3 w = W(q);
                if (inside(w)) {
                    out.back().push_back(w);
                } else if (!out.back().empty()) {
                    out.emplace_back();
                }
            }
            return out;
        };
        for (const auto& plan : c.plans_deg)
            for (const auto& piece : split_at_alpha_wrap(plan, 1.0))
                for (const auto& w : clip(piece))
                    add_dashed_tube(&paths.tris, w, r * 1.3, hex(0x212529), 0.022 * span, 0.014 * span, 10);
        for (const auto& plan : c.plans_deg)
            for (const auto& q : plan)
                if (inside(W(q))) add_sphere(&paths.tris, W(q), r * 2.2, hex(0x212529), 16, 8);
        for (const auto& piece : split_at_alpha_wrap(c.executed_deg, 1.0))
            for (const auto& w : clip(piece)) add_tube(&paths.tris, w, r, hex(0xd6336c), 10);
        if (c.start_deg && inside(W(*c.start_deg)))
            add_sphere(&paths.tris, W(*c.start_deg), r * 4.0, hex(0x2f9e44), 24, 12);
        if (c.goal_deg && inside(W(*c.goal_deg)))
            add_sphere(&paths.tris, W(*c.goal_deg), r * 4.0, hex(0x7048e8), 24, 12);
        rs.items.push_back(std::move(paths));
    }
    if (samples) {
        samples->clear();
        for (int i = 0; i < 8; ++i)
            samples->emplace_back((i & 1) ? range_hi.x() : range_lo.x(), (i & 2) ? range_hi.y() : range_lo.y(),
                                  (i & 4) ? range_hi.z() : range_lo.z());
    }
    return rs;
}

/** The box (deg) a region spans, as drawn: cell bounds, lo and hi per axis. */
inline void cspace_region_box_deg(const CSpaceExport& c, const CSpaceRegion& r, Vec3* lo, Vec3* hi) {
    for (int k = 0; k < 3; ++k) {
        (*lo)[k] = c.lo_deg[k] - c.spacing_deg / 2 + r.lo[k] * c.spacing_deg;
        (*hi)[k] = c.lo_deg[k] - c.spacing_deg / 2 + r.hi[k] * c.spacing_deg;
    }
}

}  // namespace render
