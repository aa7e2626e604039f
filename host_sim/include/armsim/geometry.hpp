/**
 * @file geometry.hpp
 * @brief Exact Euclidean distances between a line segment and the obstacle
 *        primitives (point, sphere, axis-aligned box, triangle, segment).
 *
 * A link of the arm is a capsule: the segment between two joints swept by a
 * ball of the link radius.  The clearance of a capsule from a shape is the
 * segment's distance to the shape minus the radius, so every query here takes
 * the segment (a, b) of the capsule axis.
 *
 * All functions are pure, thread-safe and exact up to floating-point
 * rounding (no iteration, no sampling): each evaluates a finite set of
 * candidate point pairs that provably contains the closest pair, and every
 * candidate is itself a true segment-to-shape distance, so rounding can only
 * make a result too large by a few ulps of the coordinates, never wrong by a
 * geometric amount.
 *
 * Degenerate input is legal: a segment with a == b is a point, a box with
 * lo == hi on some axis is a flat rectangle (or an edge, or a point), and a
 * triangle with collinear or coincident corners is treated as its edges.
 * Parallel and coplanar configurations are handled without division by zero.
 * Inputs must be finite; NaN in gives NaN out.
 */
#pragma once

#include "armsim/eigen_types.hpp"
#include "armsim/obstacles.hpp"

namespace armsim {

/** Closest point of segment [a, b] to p (a itself when a == b). */
Vec3 closest_point_on_segment(const Vec3& a, const Vec3& b, const Vec3& p);

/** Distance (m, >= 0) from segment [a, b] to point p. */
double segment_point_distance(const Vec3& a, const Vec3& b, const Vec3& p);

/**
 * Signed distance (m) from segment [a, b] to the surface of sphere s:
 * (distance from the segment to the centre) - radius.  Negative when the
 * segment enters the ball; its minimum value -radius is reached when the
 * segment passes through the centre.
 */
double segment_sphere_distance(const Vec3& a, const Vec3& b, const Sphere& s);

/** Distance (m, >= 0) from point p to the solid box bx; 0 inside or on it. */
double point_box_distance(const Vec3& p, const Box& bx);

/**
 * Distance (m, >= 0) from segment [a, b] to the solid axis-aligned box bx;
 * 0 when the segment touches or enters the box.  Requires bx.lo <= bx.hi
 * component-wise.
 */
double segment_box_distance(const Vec3& a, const Vec3& b, const Box& bx);

/** The square of segment_box_distance, without the square root (for pruning). */
double segment_box_distance_squared(const Vec3& a, const Vec3& b, const Box& bx);

/**
 * Penetration-aware signed distance (m) from segment [a, b] to box bx:
 * equal to segment_box_distance when the segment stays outside; when it
 * enters, the most negative value along the segment of the box's signed
 * distance function, i.e. minus the depth of the segment's deepest point
 * below the nearest face.  Continuous across the surface (0 when touching),
 * so a clearance built from it degrades smoothly as a link sinks in.
 */
double segment_box_signed_distance(const Vec3& a, const Vec3& b, const Box& bx);

/** Distance (m, >= 0) from point p to triangle t (a surface, no inside). */
double point_triangle_distance(const Vec3& p, const Triangle& t);

/**
 * Distance (m, >= 0) from segment [a, b] to triangle t; 0 when the segment
 * touches or crosses it.  A triangle has no inside: a mesh is a surface.
 */
double segment_triangle_distance(const Vec3& a, const Vec3& b, const Triangle& t);

/** Distance (m, >= 0) between segments [a, b] and [c, d]. */
double segment_segment_distance(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

}  // namespace armsim
