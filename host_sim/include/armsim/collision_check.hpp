/**
 * @file collision_check.hpp
 * @brief The independent exact collision checker: certifies that the arm,
 *        at a configuration, along a planned joint path or along an executed
 *        trajectory, keeps a required clearance from every obstacle and from
 *        itself.
 *
 * This is deliberately a separate code path from the planner's C-space map:
 * it never looks at a grid.  Each link is a capsule (the segment P0-P1,
 * P1-P2 or P2-Pf of forward_kinematics, radius ArmModel::link_radius) and
 * its clearance is the exact distance (geometry.hpp) from the segment to
 * every sphere, box, mesh triangle and point-cloud point, minus the radius.
 * Large meshes and point clouds are held in bounding-volume hierarchies whose
 * pruning is exact, so results equal a brute-force loop over every primitive.
 *
 * Sign conventions: clearances are in metres, positive when clear, 0 when
 * touching, negative when penetrating (spheres and boxes report how deep;
 * meshes and points have no inside and bottom out at -link_radius).
 *
 * Self-collision (ArmCheckOptions::self_collision): link 3 against link 1,
 * and link 3 against a base column, a vertical capsule standing on the base:
 * its axis runs from P0 - (0, 0, base_column_height_m) up to P0, its radius
 * is base_column_radius_m, so it covers joint 1's housing and the pedestal
 * below it (the thesis gives no base geometry; the defaults are an assumed
 * 80 mm diameter, 200 mm tall pedestal).  Link 2 is not checked against
 * anything of the arm: it shares joint 2 with link 1 and joint 3 with link 3,
 * so its capsule always overlaps theirs at the shared joint and a distance
 * would be <= 0 at every configuration; folding beyond the joint is what the
 * joint ranges (sigma <= 180 deg, eta >= -180 deg) stop, the links sitting
 * side by side at the joints.  Nor is link 2 checked against the column:
 * while base_column_radius_m + link_radius <= l1 (true for the defaults) the
 * pedestal is out of its reach, since below link 1's plane (sigma < 0) link 2
 * points away from the axis, and the column's top cap is joint 1's housing,
 * which link 2 only passes over folded back onto link 1 at its sigma = 180
 * deg stop.  Link 1 stands on the column (adjacent, not checked).
 *
 * Paths: between two configurations the arm moves along the straight
 * joint-space segment, alpha the short way round (|d alpha| <= pi).  Any
 * point of the arm moves by at most
 *     B(dq) = (l1 + l2 + l3)|d alpha| + (l2 + l3)|d sigma| + l3 |d eta|
 * (the lever arm of each joint times its rotation; 0.96, 0.87, 0.538 m per
 * rad with the default lengths, docs/arm_model.md section 7), so every clearance
 * above, self-clearances included (alpha rotates the whole arm and the
 * column is round about the same axis), is B-Lipschitz along a segment.
 * Sampling alone can miss a thin contact between samples; the checker is
 * therefore conservative: on an interval of motion bound h between samples
 * with margins m0, m1 (margin = clearance - required), the margin anywhere
 * inside is at least
 *     lb = (m0 + m1 - h) / 2   (or min(m0, m1) when |m0 - m1| >= h),
 * which is never below min(m0, m1) - h/2, the "sampled clearance minus the
 * half-step motion bound".  An interval whose lb is negative while both
 * ends are clear is bisected until it is certified or its motion bound is
 * below refine_motion_m.  A path is reported in collision exactly when the
 * certified lower bound is negative, i.e. when it cannot be proven clear;
 * "clear" is a proof, "collision" is either a sampled violation
 * (violated_at_sample) or an interval where the margin could not be resolved:
 * a sample there has a margin below refine_motion_m, and the true margin
 * there is no worse than -refine_motion_m / 2.
 *
 * Thread safety: an ArmChecker is immutable after construction; its const
 * methods may be called from several threads.
 */
#pragma once

#include <cstddef>
#include <limits>
#include <memory>
#include <vector>

#include "armsim/arm_model.hpp"
#include "armsim/eigen_types.hpp"
#include "armsim/obstacles.hpp"

namespace armsim {

/** What the checker demands and how finely it looks. */
struct ArmCheckOptions {
    /// Clearance (m) every link surface must keep from every obstacle: the
    /// planner's safety margin.  The link radius is already accounted for.
    double required_clearance_m = 0.0;
    /// Base column (see the file comment): radius (m, >= 0; 0 = no column).
    double base_column_radius_m = 0.04;
    /// Base column height below P0 (m, >= 0).
    double base_column_height_m = 0.20;
    /// Check link 3 against link 1 and the base column.
    bool self_collision = true;
    /// Clearance (m) link 3 must keep from link 1 and the column.
    double required_self_clearance_m = 0.0;
    /// check_joint_path samples each segment so that no arm point moves more
    /// than this between samples (m, > 0), in addition to max_step_rad.
    double max_sample_motion_m = 1e-3;
    /// Smallest motion bound (m, > 0) an uncertified interval is bisected
    /// down to before it is reported as a collision.
    double refine_motion_m = 1e-5;
};

/** Clearances of one configuration (m; +infinity when nothing to check). */
struct Clearance {
    double obstacle_m;  ///< min over links and obstacles of surface distance
    double self_m;      ///< min of link 3 vs link 1 and link 3 vs column
    int link;           ///< link (1..3) with the smallest obstacle_m; 0 if no obstacles
    /** The smaller of the two clearances. */
    double min_m() const { return obstacle_m < self_m ? obstacle_m : self_m; }
};

/** Result of a path or trajectory check. */
struct PathCheck {
    /// True unless the whole continuous motion is proven to keep
    /// obstacle_m >= required_clearance_m and self_m >= required_self_clearance_m.
    bool collision;
    /// Smallest Clearance::min_m() over all evaluated samples (m).
    double min_clearance_m;
    /// Where that sample is: j when it is input element j itself, i when it
    /// lies strictly inside the motion from element i to i + 1.
    size_t index_at_min;
    JointVec q_at_min;  ///< the configuration of that sample
    size_t samples;     ///< configurations evaluated, refinement included
    /// Proven lower bound (m) of the margin min(obstacle_m - required,
    /// self_m - required_self) over the continuous motion; collision == (this < 0).
    double margin_lower_bound_m;
    /// A sampled configuration itself violates the requirement (the
    /// collision is certain, not merely unproven).
    bool violated_at_sample;
};

/**
 * A checker prepared for one arm, one obstacle set and one set of options.
 * Construction copies the obstacles into bounding-volume hierarchies
 * (O(n log n) in the number of triangles and points); build it once and
 * reuse it for many queries.
 */
class ArmChecker {
public:
    /** @throws std::invalid_argument for negative or non-finite option values. */
    ArmChecker(const ArmModel& arm, const ObstacleSet& obs, const ArmCheckOptions& opt = ArmCheckOptions{});
    ~ArmChecker();
    ArmChecker(ArmChecker&&) noexcept;
    ArmChecker& operator=(ArmChecker&&) noexcept;
    ArmChecker(const ArmChecker&) = delete;
    ArmChecker& operator=(const ArmChecker&) = delete;

    /** Clearances at q (rad).  @throws std::invalid_argument if q is not finite. */
    Clearance clearance(const JointVec& q) const;

    /**
     * Check the straight joint-space segments between consecutive elements
     * of `path` (alpha the short way), sampled so that no joint steps more
     * than max_step_rad and no arm point moves more than
     * max_sample_motion_m between samples, then certified as in the file
     * comment.
     * @throws std::invalid_argument for an empty path, a non-finite element
     *         or max_step_rad not finite and > 0.
     */
    PathCheck check_joint_path(const std::vector<JointVec>& path, double max_step_rad) const;

    /**
     * Check an executed trajectory, one sample per control tick: every
     * sample, and the motion between consecutive samples taken as a straight
     * joint-space step (alpha the short way), certified as in the file
     * comment (intervals are bisected only where the bound requires it).
     * @throws std::invalid_argument for an empty or non-finite input.
     */
    PathCheck check_trajectory(const std::vector<JointVec>& samples) const;

    /** B(dq): bound (m) on any arm point's motion for joint change dq (rad). */
    double motion_bound(const JointVec& dq) const;

    const ArmCheckOptions& options() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

/** One-shot ArmChecker(arm, obs, opt).clearance(q); builds the hierarchies each call. */
Clearance arm_clearance(const ArmModel& arm, const ObstacleSet& obs, const JointVec& q,
                        const ArmCheckOptions& opt);

/** One-shot ArmChecker(arm, obs, opt).check_joint_path(path, max_step_rad). */
PathCheck check_joint_path(const ArmModel& arm, const ObstacleSet& obs, const std::vector<JointVec>& path,
                           double max_step_rad, const ArmCheckOptions& opt);

/** One-shot ArmChecker(arm, obs, opt).check_trajectory(samples). */
PathCheck check_trajectory(const ArmModel& arm, const ObstacleSet& obs, const std::vector<JointVec>& samples,
                           const ArmCheckOptions& opt);

}  // namespace armsim
