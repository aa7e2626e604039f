/**
 * @file kinematics.hpp
 * @brief Forward and inverse kinematics of the 3-DoF arm (docs/arm_model.md section 2).
 *
 * Joint vector q = (alpha, sigma, eta) in radians: alpha is the yaw of link 1
 * about +Z from +X, sigma the elevation of link 2 above the horizontal, eta
 * the elbow angle of link 3 RELATIVE to link 2 (absolute elevation of link 3
 * is sigma + eta).  With u = (cos alpha, sin alpha, 0) and ez = (0, 0, 1):
 *
 *     P1 = P0 + l1 u
 *     P2 = P1 + l2 (cos(sigma) u + sin(sigma) ez)
 *     Pf = P2 + l3 (cos(sigma + eta) u + sin(sigma + eta) ez)
 *
 * P0 is ArmModel::base.  All functions are pure and thread-safe.
 */
#pragma once

#include <vector>

#include "armsim/arm_model.hpp"
#include "armsim/eigen_types.hpp"

namespace armsim {

/** The joints and the tip of the arm in the world frame (m). */
struct ArmPoints {
    Vec3 p0;  ///< base (joint 1 axis, start of link 1)
    Vec3 p1;  ///< shoulder: end of link 1, joint 2
    Vec3 p2;  ///< elbow: end of link 2, joint 3
    Vec3 pf;  ///< tip: end of link 3 (end effector)
};

/** Positions of base, shoulder, elbow and tip for joint angles q (rad). */
ArmPoints forward_kinematics(const ArmModel& arm, const JointVec& q);

/**
 * Point at fraction s along link `link` (1, 2 or 3): s = 0 is the link's
 * proximal joint, s = 1 its distal end.  s outside [0, 1] extrapolates.
 * @throws std::invalid_argument if link is not 1, 2 or 3.
 */
Vec3 point_on_link(const ArmModel& arm, const JointVec& q, int link, double s);

/**
 * Every joint configuration whose tip is at p (world frame) and that lies
 * inside the joint ranges arm.q_min..q_max (alpha is always returned wrapped
 * to [-pi, pi), sigma in (-pi, pi], eta in [-pi, pi)).
 *
 * Up to four solutions: the arm plane at alpha or alpha + pi (reaching
 * "backwards" over the base with sigma > 90 deg), each elbow up or down.
 * Coincident solutions (arm fully stretched or fully folded) are returned
 * once.  For a point on the base's Z axis every alpha is a solution; the
 * representatives alpha = 0 and alpha = -pi are returned.
 *
 * @return the solutions (no particular order); empty when p is out of reach
 *         or no solution is inside the joint ranges.
 */
std::vector<JointVec> inverse_kinematics(const ArmModel& arm, const Vec3& p);

/** Angle a (rad) wrapped to [-pi, pi). */
double wrap_angle(double a);

}  // namespace armsim
