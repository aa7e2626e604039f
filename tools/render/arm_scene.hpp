/**
 * @file arm_scene.hpp
 * @brief What an arm picture shows (obstacles, the arm at one pose, ghost
 *        poses, planned and executed tip/elbow paths, markers) and its
 *        translation into a RenderScene with the report's palette.
 *
 * Palette (docs/reports.md explains it to readers):
 *   obstacles      translucent coral            0xe8704a
 *   point clouds   dark coral dots              0xc4512b
 *   arm links      steel blue capsules          0x2f6db5, joints dark slate
 *   ghost poses    the arm in pale blue (opaque, so depth order is exact)
 *   planned path   dark grey dashes, waypoints as dark beads
 *   executed path  magenta (tip) / pale magenta (elbow)
 *   start / goal   green / violet spheres at the tip positions
 */
#pragma once

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "armsim/arm_model.hpp"
#include "armsim/kinematics.hpp"
#include "armsim/obstacles.hpp"
#include "mesh_builder.hpp"
#include "osmesa_renderer.hpp"

namespace render {

/** Colours of the report's pictures (sRGB). */
struct Palette {
    Rgba obstacle = hex(0xe8704a, 0.34f);
    Rgba points = hex(0xc4512b);
    Rgba link = hex(0x2f6db5);
    Rgba joint = hex(0x2b3440);
    Rgba tip = hex(0x1c3f6e);
    Rgba base = hex(0x868e96);
    Rgba ghost = hex(0xb4c8e4);
    Rgba planned = hex(0x343a40);
    Rgba executed = hex(0xd6336c);
    Rgba executed_elbow = hex(0xe599b7);
    Rgba planned_elbow = hex(0x868e96);
    Rgba start = hex(0x2f9e44);
    Rgba goal = hex(0x7048e8);
};

/** Everything one picture of the arm shows; angles in radians. */
struct ArmSceneSpec {
    armsim::ArmModel arm;
    armsim::ObstacleSet obstacles;
    std::optional<armsim::JointVec> pose;          ///< the arm drawn solid
    std::vector<armsim::JointVec> ghosts;          ///< faint extra poses
    std::vector<std::vector<armsim::JointVec>> plans;  ///< planned joint waypoints, per plan sent
    std::vector<armsim::JointVec> executed;        ///< executed joint samples (in time order)
    std::optional<armsim::Vec3> start_tip;         ///< marker
    std::optional<armsim::Vec3> goal_tip;          ///< marker
    double base_column_radius_m = 0.03;
    double base_column_height_m = 0.0;             ///< 0: down to the ground
    bool show_planned = true;
    bool show_executed = true;
    bool show_elbow = true;
    bool show_ground = true;
    bool show_arm = true;
    Palette palette;
};

/** Axis-aligned bounds of the content, and their bounding sphere. */
struct Bounds {
    Vec3 lo{-1, -1, -1};
    Vec3 hi{1, 1, 1};
    Vec3 centre{0, 0, 0};
    double radius = 1.0;
    double z_min = 0.0;
    std::vector<Vec3> samples;  ///< points on the content, for framing (named_view)
    double iso_azimuth_rad = -2.17;  ///< camera azimuth for the iso view (see scene_bounds)
};

/**
 * Joint-space straight segments between consecutive waypoints, alpha taking
 * the short way round (the path the tracker is asked to follow), sampled
 * every step_rad or finer.
 */
inline std::vector<armsim::JointVec> densify_joint_path(const std::vector<armsim::JointVec>& wp,
                                                        double step_rad) {
    std::vector<armsim::JointVec> out;
    if (wp.empty()) return out;
    out.push_back(wp[0]);
    for (size_t i = 1; i < wp.size(); ++i) {
        armsim::JointVec d = wp[i] - wp[i - 1];
        d[0] = armsim::wrap_angle(d[0]);
        const int n = std::max(1, static_cast<int>(std::ceil(d.cwiseAbs().maxCoeff() / step_rad)));
        for (int k = 1; k <= n; ++k) out.push_back(wp[i - 1] + d * (static_cast<double>(k) / n));
    }
    return out;
}

/** Tip and elbow polylines of a joint path. */
inline void tip_and_elbow(const armsim::ArmModel& arm, const std::vector<armsim::JointVec>& q,
                          std::vector<Vec3>* tip, std::vector<Vec3>* elbow) {
    tip->clear();
    elbow->clear();
    tip->reserve(q.size());
    elbow->reserve(q.size());
    for (const auto& qi : q) {
        const armsim::ArmPoints p = armsim::forward_kinematics(arm, qi);
        tip->push_back(p.pf);
        elbow->push_back(p.p2);
    }
}

/** Keep at most max_points of a polyline, evenly by index, always the ends. */
inline std::vector<Vec3> thin_polyline(const std::vector<Vec3>& p, size_t max_points) {
    if (p.size() <= max_points || max_points < 2) return p;
    std::vector<Vec3> out;
    out.reserve(max_points);
    for (size_t k = 0; k < max_points; ++k) out.push_back(p[k * (p.size() - 1) / (max_points - 1)]);
    return out;
}

namespace detail {
inline void grow(Eigen::AlignedBox3d* b, const Vec3& p, double r = 0.0) {
    b->extend(p - Vec3::Constant(r));
    b->extend(p + Vec3::Constant(r));
}

inline void add_arm(TriBatch* b, const armsim::ArmModel& arm, const armsim::JointVec& q, const Palette& pal,
                    const Rgba* override_colour, double radius_scale = 1.0) {
    const armsim::ArmPoints p = armsim::forward_kinematics(arm, q);
    const double r = arm.link_radius * radius_scale;
    const Rgba link = override_colour ? *override_colour : pal.link;
    const Rgba joint = override_colour ? *override_colour : pal.joint;
    const Rgba tip = override_colour ? *override_colour : pal.tip;
    add_capsule(b, p.p0, p.p1, r, link, 20);
    add_capsule(b, p.p1, p.p2, r, link, 20);
    add_capsule(b, p.p2, p.pf, r, link, 20);
    add_sphere(b, p.p1, r * 1.6, joint, 20, 10);
    add_sphere(b, p.p2, r * 1.6, joint, 20, 10);
    add_sphere(b, p.pf, r * 1.3, tip, 20, 10);
}
}  // namespace detail

/** Bounds of everything the spec shows, with samples to frame the views by. */
inline Bounds scene_bounds(const ArmSceneSpec& s) {
    std::vector<Vec3> pts;
    auto ball = [&](const Vec3& c, double r) {
        // The 26 directions of a cube's faces, edges and corners: enough for
        // a framing within a few percent of the true silhouette.
        for (int i = -1; i <= 1; ++i)
            for (int j = -1; j <= 1; ++j)
                for (int k = -1; k <= 1; ++k)
                    if (i || j || k) pts.push_back(c + r * Vec3(i, j, k).normalized());
    };
    ball(s.arm.base, s.base_column_radius_m);
    for (const auto& sp : s.obstacles.spheres) ball(sp.centre, sp.radius);
    for (const auto& bx : s.obstacles.boxes)
        for (int i = 0; i < 8; ++i)
            pts.emplace_back((i & 1) ? bx.hi.x() : bx.lo.x(), (i & 2) ? bx.hi.y() : bx.lo.y(),
                             (i & 4) ? bx.hi.z() : bx.lo.z());
    for (const auto& m : s.obstacles.meshes) {
        const size_t step = std::max<size_t>(1, m.triangles.size() / 2000);
        for (size_t i = 0; i < m.triangles.size(); i += step) {
            pts.push_back(m.triangles[i].a);
            pts.push_back(m.triangles[i].b);
            pts.push_back(m.triangles[i].c);
        }
    }
    const size_t pstep = std::max<size_t>(1, s.obstacles.points.size() / 5000);
    for (size_t i = 0; i < s.obstacles.points.size(); i += pstep) pts.push_back(s.obstacles.points[i]);
    auto add_pose = [&](const armsim::JointVec& q) {
        const armsim::ArmPoints p = armsim::forward_kinematics(s.arm, q);
        for (const Vec3& v : {p.p0, p.p1, p.p2, p.pf}) ball(v, s.arm.link_radius * 2);
    };
    if (s.show_arm && s.pose) add_pose(*s.pose);
    for (const auto& q : s.ghosts) add_pose(q);
    for (const auto& plan : s.plans)
        for (const auto& q : plan) add_pose(q);
    const size_t estep = std::max<size_t>(1, s.executed.size() / 200);
    for (size_t i = 0; i < s.executed.size(); i += estep) add_pose(s.executed[i]);
    if (s.start_tip) ball(*s.start_tip, 0.02);
    if (s.goal_tip) ball(*s.goal_tip, 0.02);
    Eigen::AlignedBox3d box;
    for (const Vec3& p : pts) box.extend(p);
    Bounds b;
    b.lo = box.min();
    b.hi = box.max();
    b.centre = box.center();
    b.radius = std::max(0.2, 0.5 * box.diagonal().norm());
    b.z_min = box.min().z();
    b.samples = std::move(pts);
    // The iso camera looks from behind the arm at the obstacles: from the
    // side of the base opposite their centroid, turned 35 deg to the right,
    // so the arm is in front of what it avoids.  Without obstacles, from
    // behind the tip path.
    Vec3 toward = Vec3::Zero();
    for (const auto& sp : s.obstacles.spheres) toward += sp.centre - s.arm.base;
    for (const auto& bx : s.obstacles.boxes) toward += 0.5 * (bx.lo + bx.hi) - s.arm.base;
    for (const auto& m : s.obstacles.meshes)
        if (!m.triangles.empty()) toward += m.triangles.front().a - s.arm.base;
    if (!s.obstacles.points.empty()) toward += s.obstacles.points[s.obstacles.points.size() / 2] - s.arm.base;
    if (std::hypot(toward.x(), toward.y()) < 1e-6)
        for (size_t i = 0; i < s.executed.size(); i += estep)
            toward += armsim::forward_kinematics(s.arm, s.executed[i]).pf - s.arm.base;
    if (std::hypot(toward.x(), toward.y()) > 1e-6)
        b.iso_azimuth_rad = std::atan2(toward.y(), toward.x()) + M_PI - 35.0 * M_PI / 180.0;
    return b;
}

/** The scene for spec; `bounds` as returned by scene_bounds(spec). */
inline RenderScene build_arm_scene(const ArmSceneSpec& s, const Bounds& bounds) {
    RenderScene rs;
    const Palette& pal = s.palette;
    rs.ground = s.show_ground;
    rs.ground_z = bounds.z_min - 0.02;
    rs.ground_centre = Vec3(bounds.centre.x(), bounds.centre.y(), rs.ground_z);
    rs.ground_radius = bounds.radius * 2.2;

    // Obstacles: one transparent item each, so they sort among themselves.
    for (const auto& sp : s.obstacles.spheres) {
        DrawItem it;
        it.transparent = true;
        it.centroid = sp.centre;
        add_sphere(&it.tris, sp.centre, sp.radius, pal.obstacle, 72, 36);
        rs.items.push_back(std::move(it));
    }
    for (const auto& bx : s.obstacles.boxes) {
        DrawItem it;
        it.transparent = true;
        it.centroid = 0.5 * (bx.lo + bx.hi);
        add_box(&it.tris, bx.lo, bx.hi, pal.obstacle);
        rs.items.push_back(std::move(it));
    }
    for (const auto& m : s.obstacles.meshes) {
        DrawItem it;
        it.transparent = true;
        Vec3 c = Vec3::Zero();
        for (const auto& t : m.triangles) {
            it.tris.flat_tri(t.a, t.b, t.c, pal.obstacle);
            c += (t.a + t.b + t.c) / 3.0;
        }
        if (!m.triangles.empty()) c /= static_cast<double>(m.triangles.size());
        it.centroid = c;
        rs.items.push_back(std::move(it));
    }
    if (!s.obstacles.points.empty()) {
        // Unlit dots, shaded by height so the cloud's shape reads without
        // normals (a LIDAR return has none).
        const double zr = std::max(1e-6, 2.0 * bounds.radius);
        for (const auto& p : s.obstacles.points) {
            const float t = static_cast<float>(std::clamp((p.z() - bounds.z_min) / zr, 0.0, 1.0));
            const float k = 0.70f + 0.45f * t;
            rs.points.pos.insert(rs.points.pos.end(),
                                 {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
            rs.points.colour.insert(rs.points.colour.end(), {std::min(1.0f, pal.points.r * k),
                                                              std::min(1.0f, pal.points.g * k),
                                                              std::min(1.0f, pal.points.b * k), 1.0f});
        }
        rs.points.size_px = 1.6f;
    }

    // Base column down to the ground (or to its stated height).
    {
        DrawItem it;
        const Vec3 top = s.arm.base;
        const double h = s.base_column_height_m > 0 ? s.base_column_height_m : top.z() - rs.ground_z;
        const Vec3 bottom = top - Vec3(0, 0, std::max(0.0, h));
        add_cylinder_side(&it.tris, bottom, top, s.base_column_radius_m, pal.base, 40);
        add_disc(&it.tris, top, Vec3(0, 0, 1), s.base_column_radius_m, pal.base, 40);
        add_disc(&it.tris, bottom + Vec3(0, 0, 0.002), Vec3(0, 0, 1), s.base_column_radius_m * 2.2, pal.base, 40);
        rs.items.push_back(std::move(it));
    }

    if (s.show_arm && s.pose) {
        DrawItem it;
        detail::add_arm(&it.tris, s.arm, *s.pose, pal, nullptr);
        rs.items.push_back(std::move(it));
    }
    for (const auto& q : s.ghosts) {
        // A ghost where the solid arm is would hide it (equal depths).
        if (s.show_arm && s.pose && (q - *s.pose).cwiseAbs().maxCoeff() < 1.0 * armsim::kRadPerDeg) continue;
        // Opaque: translucent ghosts sorted against translucent obstacles by
        // centroid came out in the wrong order (links in front of a sphere
        // looked as if inside it); opaque ones are depth-tested exactly.
        DrawItem it;
        it.casts_shadow = false;
        const armsim::ArmPoints p = armsim::forward_kinematics(s.arm, q);
        it.centroid = (p.p1 + p.p2 + p.pf) / 3.0;
        // Thinner than the arm: a stroboscopic trace, not a second arm.
        detail::add_arm(&it.tris, s.arm, q, pal, &pal.ghost, 0.6);
        rs.items.push_back(std::move(it));
    }

    // Paths: thin tubes sized to the scene so they stay visible at any scale.
    const double tr = std::clamp(bounds.radius * 0.0042, 0.002, 0.01);
    std::vector<Vec3> tip, elbow;
    for (const auto& plan : s.plans) {
        if (!s.show_planned || plan.empty()) continue;
        tip_and_elbow(s.arm, densify_joint_path(plan, 0.5 * armsim::kRadPerDeg), &tip, &elbow);
        DrawItem it;
        it.casts_shadow = false;
        add_dashed_tube(&it.tris, tip, tr * 1.2, pal.planned, tr * 4.0, tr * 5.0);
        if (s.show_elbow) add_dashed_tube(&it.tris, elbow, tr * 0.9, pal.planned_elbow, tr * 6.0, tr * 4.0);
        for (const auto& q : plan) {
            const armsim::ArmPoints p = armsim::forward_kinematics(s.arm, q);
            add_sphere(&it.tris, p.pf, tr * 2.2, pal.planned, 16, 8);
        }
        rs.items.push_back(std::move(it));
    }
    if (s.show_executed && s.executed.size() >= 2) {
        tip_and_elbow(s.arm, s.executed, &tip, &elbow);
        DrawItem it;
        it.casts_shadow = true;
        add_tube(&it.tris, thin_polyline(tip, 1500), tr, pal.executed, 8);
        if (s.show_elbow) add_tube(&it.tris, thin_polyline(elbow, 1500), tr * 0.75, pal.executed_elbow, 6);
        rs.items.push_back(std::move(it));
    }
    if (s.start_tip || s.goal_tip) {
        DrawItem it;
        if (s.start_tip) add_sphere(&it.tris, *s.start_tip, tr * 4.0, pal.start, 32, 16);
        if (s.goal_tip) add_sphere(&it.tris, *s.goal_tip, tr * 4.0, pal.goal, 32, 16);
        rs.items.push_back(std::move(it));
    }
    return rs;
}

}  // namespace render
