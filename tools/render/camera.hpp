/**
 * @file camera.hpp
 * @brief Pinhole / orthographic camera, the named views (iso, top, side,
 *        front) and framing of a bounding sphere.
 *
 * Conventions (the same as OpenGL's gluLookAt / gluPerspective, so a test can
 * project a world point independently with the textbook formulas):
 *   view  = lookAt(eye, target, up)
 *   proj  = perspective(fov_y, aspect, near, far)   or   ortho(-h*aspect/2 .. , -h/2 .. h/2)
 *   pixel = ((ndc.x + 1) / 2 * W,  (1 - ndc.y) / 2 * H)   (origin top-left)
 */
#pragma once

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace render {

using Vec3 = Eigen::Vector3d;
using Mat4 = Eigen::Matrix4d;

/** A camera in the arm base frame (metres, +Z up). */
struct Camera {
    Vec3 eye{2.0, -2.0, 1.5};
    Vec3 target{0.0, 0.0, 0.0};
    Vec3 up{0.0, 0.0, 1.0};
    double fov_y_deg = 35.0;      ///< vertical field of view (perspective)
    bool ortho = false;
    double ortho_height = 2.0;    ///< visible height in metres (orthographic)
    double near_m = 0.05;
    double far_m = 50.0;
};

inline Mat4 look_at(const Vec3& eye, const Vec3& target, const Vec3& up) {
    const Vec3 f = (target - eye).normalized();
    Vec3 s = f.cross(up);
    if (s.norm() < 1e-9) throw std::runtime_error("camera: up vector is parallel to the view direction");
    s.normalize();
    const Vec3 u = s.cross(f);
    Mat4 m = Mat4::Identity();
    m.block<1, 3>(0, 0) = s.transpose();
    m.block<1, 3>(1, 0) = u.transpose();
    m.block<1, 3>(2, 0) = -f.transpose();
    m(0, 3) = -s.dot(eye);
    m(1, 3) = -u.dot(eye);
    m(2, 3) = f.dot(eye);
    return m;
}

inline Mat4 perspective(double fov_y_deg, double aspect, double n, double f) {
    const double t = 1.0 / std::tan(fov_y_deg * M_PI / 360.0);
    Mat4 m = Mat4::Zero();
    m(0, 0) = t / aspect;
    m(1, 1) = t;
    m(2, 2) = (f + n) / (n - f);
    m(2, 3) = 2.0 * f * n / (n - f);
    m(3, 2) = -1.0;
    return m;
}

inline Mat4 orthographic(double height, double aspect, double n, double f) {
    Mat4 m = Mat4::Identity();
    m(0, 0) = 2.0 / (height * aspect);
    m(1, 1) = 2.0 / height;
    m(2, 2) = -2.0 / (f - n);
    m(2, 3) = -(f + n) / (f - n);
    return m;
}

inline Mat4 view_matrix(const Camera& c) { return look_at(c.eye, c.target, c.up); }

inline Mat4 projection_matrix(const Camera& c, double aspect) {
    return c.ortho ? orthographic(c.ortho_height, aspect, c.near_m, c.far_m)
                   : perspective(c.fov_y_deg, aspect, c.near_m, c.far_m);
}

/** Pixel coordinates (x right, y down, origin at the top-left corner) of p. */
inline Eigen::Vector2d project_to_pixel(const Camera& c, int width, int height, const Vec3& p) {
    const Mat4 vp = projection_matrix(c, static_cast<double>(width) / height) * view_matrix(c);
    const Eigen::Vector4d h = vp * Eigen::Vector4d(p.x(), p.y(), p.z(), 1.0);
    return {(h.x() / h.w() + 1.0) * 0.5 * width, (1.0 - h.y() / h.w()) * 0.5 * height};
}

/**
 * A named view framing the points `content` (samples of the scene's visible
 * surfaces: sphere extremes, box corners, arm joints, path points):
 *   iso   from above at azimuth `iso_azimuth_rad` (angle of the camera
 *         from +X about +Z), 30 deg elevation, perspective (the default)
 *   top   looking straight down, +X to the right, +Y up (orthographic)
 *   side  from -Y, +X to the right, +Z up (orthographic)
 *   front from +X, looking back at the base, +Y to the left (orthographic)
 * The camera is moved back until every point is inside the picture with
 * `margin` (fraction of the half-size) to spare.
 * @throws std::runtime_error for an unknown name or no points.
 */
inline Camera named_view(const std::string& name, const std::vector<Vec3>& content, double aspect,
                         double margin = 0.06, double iso_azimuth_rad = -2.17) {
    if (content.empty()) throw std::runtime_error("view: nothing to frame");
    Camera c;
    Vec3 dir;
    if (name == "iso") {
        const double el = 30.0 * M_PI / 180.0;
        dir = Vec3(std::cos(el) * std::cos(iso_azimuth_rad), std::cos(el) * std::sin(iso_azimuth_rad), std::sin(el));
    } else if (name == "top") {
        dir = Vec3(0, 0, 1);
        c.up = Vec3(0, 1, 0);
        c.ortho = true;
    } else if (name == "side") {
        dir = Vec3(0, -1, 0);
        c.ortho = true;
    } else if (name == "front") {
        dir = Vec3(1, 0, 0);
        c.ortho = true;
    } else {
        throw std::runtime_error("view: unknown view '" + name + "' (expected iso, top, side or front)");
    }
    const Vec3 fwd = -dir;
    const Vec3 right = fwd.cross(c.up).normalized();
    const Vec3 up = right.cross(fwd);
    const std::vector<Vec3>& corners = content;
    Eigen::AlignedBox3d box;
    for (const Vec3& p : content) box.extend(p);
    const Vec3 lo = box.min(), hi = box.max();
    // Centre the picture on the content's extent across the view.
    double rmin = 1e300, rmax = -1e300, umin = 1e300, umax = -1e300;
    for (const Vec3& p : corners) {
        rmin = std::min(rmin, p.dot(right));
        rmax = std::max(rmax, p.dot(right));
        umin = std::min(umin, p.dot(up));
        umax = std::max(umax, p.dot(up));
    }
    const Vec3 mid = 0.5 * (lo + hi);
    c.target = mid + right * (0.5 * (rmin + rmax) - mid.dot(right)) + up * (0.5 * (umin + umax) - mid.dot(up));
    const double scale = 1.0 + margin;
    const double half_w = 0.5 * (rmax - rmin) * scale, half_h = 0.5 * (umax - umin) * scale;
    const double radius = 0.5 * (hi - lo).norm();
    if (c.ortho) {
        c.ortho_height = 2.0 * std::max(half_h, half_w / aspect);
        c.eye = c.target + dir * (radius * 3.0 + 1.0);
    } else {
        // Distance d along dir from the target such that every corner's
        // offset across the view fits the half field of view at its depth
        // (exact for the points, which is why they are samples, not a box).
        const double tv = std::tan(c.fov_y_deg * M_PI / 360.0), th = tv * aspect;
        double d = 0.0;
        for (const Vec3& p : corners) {
            const Vec3 q = p - c.target;
            const double depth = q.dot(fwd);  // towards the scene: eye sits at -d
            d = std::max(d, std::abs(q.dot(right)) * scale / th - depth);
            d = std::max(d, std::abs(q.dot(up)) * scale / tv - depth);
        }
        c.eye = c.target + dir * d;
    }
    const double dist = (c.eye - c.target).norm();
    c.near_m = std::max(0.01, dist - 2.0 * radius - 0.1);
    c.far_m = dist + 4.0 * radius + 1.0;
    return c;
}

}  // namespace render
